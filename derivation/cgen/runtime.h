/* Entry points (all thread-safe: no globals, no allocation; arrays are caller-owned; every
 * count, step count, status and index is int64_t; GS_ABI_VERSION names this ABI and
 * GS_FN(abi_version)() returns the version the library was built with). The array
 * sizes below are named by their suffix: NX for GS_NX, NPP for GS_NPP, BLOCK for GS_BLOCK.
 *
 *   GS_FN(rhs)(t, x, p, dxdt)
 *       dx/dt at (t, x) for parameters p (binding ABI)
 *   GS_FN(jac)(t, x, p, J)
 *       J = d(dx/dt)/dx, NX x NX, row-major (binding ABI)
 *   GS_FN(out)(t, x, p, y)
 *       derived outputs y (mesh deflection, force, energies, ...)
 *   GS_FN(out_n)(n, t, x, p, y)
 *       the outputs at n points (t[n], x: n x NX, y: n x NY), the parameters prepared once
 *   GS_FN(mesh_u_n)(n, t0, h, x, p, u)
 *       the mesh deflection u at the n states x (n x NX) of a trajectory on the grid t0 + i h
 *   GS_FN(mesh_index)()
 *       the index of the mesh deflection u in y (GS_Y_U)
 *
 * Fast path (what the integrators use): parameters are prepared once, time signals once per
 * distinct time, from phasors (sin, cos pairs) that a fixed-step loop advances by rotation:
 *   GS_FN(prepare)(p, pp)
 *       pp[NPP] <- parameter-only subexpressions
 *   GS_FN(phasors)(t, pp, ph)
 *       ph[NPH] <- sin/cos of every a*t + b in the model
 *   GS_FN(excite)(t, ph, pp, e)
 *       e[NE] <- excitation signals
 *   GS_FN(rhs_prepared)(x, pp, e, dxdt), GS_FN(jac_prepared)(x, pp, e, J),
 *   GS_FN(out_prepared)(x, pp, e, y)
 *       as GS_FN(rhs), GS_FN(jac), GS_FN(out), from the prepared values
 *   GS_FN(rhs_side)(x, pp, e, side, dxdt)
 *       as GS_FN(rhs_prepared) with the backlash branch chosen by side instead of by the
 *       state: +1 drive-side contact (u > sigma), -1 back-side contact (u < -sigma), 0 the
 *       gap (f(u) = 0 and, with the gated damping, no mesh damping); each side's right-hand
 *       side continued beyond its boundary. GS_SWITCHED is 0 when the sides do not differ
 *       (a smooth backlash).
 *
 * Model inputs w[NW] (GS_W_*: T_t or v_wind, then T_m), each replacing its whole built-in
 * signal (T_t: T_1 + T_0 sin(2 pi f_i t); v_wind: the parameter v_wind, the gust staying in
 * T_t; T_m: T_m0 + T_j sin(w_j t), or sin(w_j th4) with generator=position):
 *   GS_FN(inputs_builtin)(t, x, p, w)
 *       w <- the built-in signals at (t, x); GS_FN(rhs) is GS_FN(rhs_in) fed with them,
 *       bit for bit
 *   GS_FN(rhs_in)(t, x, w, p, dxdt), GS_FN(out_in)(t, x, w, p, y)
 *       as GS_FN(rhs), GS_FN(out), with the inputs w
 *   GS_FN(rhs_side_in)(t, x, w, p, side, dxdt)
 *       as GS_FN(rhs_in) with the backlash branch chosen by side (as GS_FN(rhs_side)): the
 *       right-hand side of the event RK4 with inputs
 *   GS_FN(jac_in)(t, x, w, p, J), GS_FN(jacw_in)(t, x, w, p, B)
 *       J = d(dx/dt)/dx at fixed w (NX x NX), B = d(dx/dt)/dw (NX x NW), row-major, exact
 *   GS_FN(out_in_n)(n, t, x, w, p, y)
 *       the outputs at n points with their inputs (w: n x NW)
 *
 * Integrators (classic fixed-step RK4):
 *   GS_FN(rk4_step)(t, h, x, p)
 *       one step in place (sin/cos evaluated directly)
 *   GS_FN(rk4)(t0, h, n_steps, every, x, p, out, n_cs, cs)
 *       n_steps steps from x (in/out), storing x0 and every every-th state in out
 *       (1 + n_steps/every rows of NX; out may be NULL); returns the number of steps
 *       completed: less than n_steps when the state became non-finite (x then holds that
 *       state). cs (may be NULL, then n_cs is ignored): n_cs contact-statistics accumulators,
 *       consecutive blocks of doubles, each GS_CS_HEAD header values (the GS_CS_* enum; the
 *       caller zeroes a block and sets GS_CS_T_START, the start of its analysed span,
 *       GS_CS_GRAZE_TOL, a fraction of sigma, and GS_CS_CAP) followed by 7 buffers of
 *       GS_CS_CAP values: impact times, sides, du/dt; separation times, sides; graze times,
 *       depths. Fed u and du/dt after every step (u linear between steps for the time on
 *       each side and the crossings; the cubic Hermite of u for the grazes), in constant
 *       memory; counts exact, a buffer keeps its first GS_CS_CAP entries. The running state
 *       is in the header, so a run split into several calls accumulates as one. The same
 *       n_cs, cs in every loop below (per member in the ensembles: member m's blocks follow
 *       member m-1's, all of one layout).
 *   GS_FN(rk4_in)(t0, h, n_steps, every, x, p, src, tab, out, wout, n_cs, cs)
 *       as GS_FN(rk4), every stage's inputs from their sources. src[NSRC] (int64) holds per
 *       input k the triple src[3k..3k+2] = (kind, offset into tab, n intervals): kind
 *       GS_SRC_BUILTIN (the built-in signal), GS_SRC_CONST (the value tab[offset]),
 *       GS_SRC_TABLE (a piecewise polynomial: n + 1 increasing breakpoints from tab[offset],
 *       then n x 4 local coefficients c0..c3 per interval, y = ((c3 s + c2) s + c1) s + c0,
 *       s = t - t_k, t_k <= t < t_k+1, t_n in the last interval; no extrapolation: the
 *       caller checks the span), GS_SRC_CONTROLLER (the built-in controller's command);
 *       then src[3 NW..3 NW+2] = (controller type GS_CTL_*, offset of its parameters in tab,
 *       anti-windup 0 conditional / 1 back-calculation). Controller parameters: KW2: dt k
 *       T_min T_max; PI: dt omega_ref kp ki T_min T_max I_0 tracking_time; PI_DAMPER: those
 *       of PI, then the band-pass b0 b1 b2 a1 a2. The controller samples the generator speed
 *       -x[GS_X_THETA4_DOT] at the start of the first step at or after each instant
 *       t0 + j dt (j = floor((t - t0)/dt + 1e-9)) and holds its command (zero-order hold);
 *       the recurrences are those of gearsym.inputs.controllers. wout (may be NULL) receives
 *       the inputs at the stored rows and at t0 + n_steps h (1 + n_steps/every rows of NW,
 *       one more when every does not divide n_steps: the inputs applied from each row's
 *       time on). With every source built in this is GS_FN(rk4) bit for bit. Returns
 *       as GS_FN(rk4), or -1 when src is malformed.
 *   GS_FN(rk4_in_ensemble)(n_members, t0, h, n_steps, every, x, p, src, tab, out, wout,
 *                          status, n_threads, n_cs, cs)
 *       n_members runs of GS_FN(rk4_in) on OpenMP threads (x, p, src, out, wout per member,
 *       the offsets of every member's src into one tab; status[m] as GS_FN(rk4_in) returns),
 *       each bit-identical to the same run alone. out: n_members x rows x NX and wout:
 *       n_members x rows x NW, rows as in GS_FN(rk4_ensemble) (the final state's row of out
 *       written as there). Returns the members that completed.
 *   GS_FN(rk4_events)(t0, h, n_steps, every, x, p, out, n_events, n_cs, cs)
 *       as GS_FN(rk4), but every step and substep is integrated with the right-hand side of
 *       the side of +-sigma it is on (GS_FN(rhs_side)), and a step in which the mesh
 *       deflection leaves that side is split at the crossing, so that neither the kink of
 *       f nor the jump of the gated mesh damping at impact and separation costs order. A
 *       crossing is bracketed on the cubic Hermite of u (values and rates at the substep's
 *       ends, which also finds a separation or contact that begins and ends inside one step)
 *       and landed on by Newton's method along the RK4 substep. *n_events (if n_events is
 *       not NULL) is the number of crossings located. With sigma <= 0 (no gap: f(u) = u and
 *       the gate 1 on both sides) or when GS_SWITCHED is 0 nothing switches: no event is
 *       located and the run is GS_FN(rk4)'s, bit for bit. Its accumulators take the time of
 *       each substep for the side it was integrated on and the located crossings (du/dt
 *       there as the impact velocity).
 *   GS_FN(rk4_events_in)(t0, h, n_steps, every, x, p, src, tab, out, wout, n_events,
 *                        n_cs, cs)
 *       GS_FN(rk4_events) with the input sources of GS_FN(rk4_in) (src, tab, wout as
 *       there): every stage's inputs, in the steps and in the substeps that end on a
 *       crossing, from their sources at the stage's time, the built-in controller's command
 *       sampled at the start of a step and held over it. The event step is the one of
 *       GS_FN(rk4_events). With every source built in, or constant at values equal to the
 *       built-in signals, it is GS_FN(rk4_events) bit for bit; when nothing switches it is
 *       GS_FN(rk4_in) bit for bit (*n_events = 0). Returns as GS_FN(rk4_in); accumulators
 *       as GS_FN(rk4_events).
 *   GS_FN(rk4_ensemble)(n_members, t0, h, n_steps, every, x, p, out, status, n_threads,
 *                       n_cs, cs)
 *       n_members independent runs (x: n_members x NX, p: n_members x NP, out: n_members x
 *       rows x NX or NULL, status[m] = steps completed); blocks of BLOCK members are
 *       integrated as struct-of-arrays (vectorised) on n_threads OpenMP threads (0 =
 *       default); every member is bit-identical to the same run through GS_FN(rk4). A
 *       member's rows: GS_FN(rk4)'s 1 + n_steps/every, then, when every does not divide
 *       n_steps, one more, its final state (the x it ends with), so rows = 1 + n_steps/every
 *       + (n_steps % every != 0). A member that stops early (non-finite) writes its rows up
 *       to its last finite stored state and leaves the rest, the final row included,
 *       untouched. Returns the number of members that completed every step.
 *   GS_FN(rk4_monodromy)(t0, period, n_steps, x, p, M)
 *       integrates the state and the variational equations dPhi/dt = J Phi, Phi(t0) = I,
 *       over one period with RK4; M (NX x NX, row-major) is the monodromy matrix. Returns
 *       the number of steps completed (less than n_steps: non-finite). It locates no contact
 *       events and needs none: the Floquet analysis uses it on periodic orbits that stay in
 *       contact (on one side of +-sigma, where the right-hand side and its Jacobian are
 *       smooth) and rejects an orbit that leaves contact.
 */
