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
 *
 * Integrators (classic fixed-step RK4):
 *   GS_FN(rk4_step)(t, h, x, p)
 *       one step in place (sin/cos evaluated directly)
 *   GS_FN(rk4)(t0, h, n_steps, every, x, p, out)
 *       n_steps steps from x (in/out), storing x0 and every every-th state in out
 *       (1 + n_steps/every rows of NX; out may be NULL); returns the number of steps
 *       completed: less than n_steps when the state became non-finite (x then holds that
 *       state).
 *   GS_FN(rk4_events)(t0, h, n_steps, every, x, p, out, n_events)
 *       as GS_FN(rk4), but a step in which the mesh deflection crosses +-sigma
 *       is split at the crossing (located by bisection-safeguarded secant on the step's cubic
 *       Hermite interpolant) so that accuracy does not collapse at contact loss or impact; a step
 *       whose ends lie on one side is also split when the cubic Hermite of u (values and
 *       rates at the ends) crosses and returns inside it (a brief separation or contact).
 *       *n_events (if n_events is not NULL) is the number of crossings located.
 *   GS_FN(rk4_ensemble)(n_members, t0, h, n_steps, every, x, p, out, status, n_threads)
 *       n_members independent runs (x: n_members x NX, p: n_members x NP, out: n_members x
 *       rows x NX, status[m] = steps completed); blocks of BLOCK members are integrated as
 *       struct-of-arrays (vectorised) on n_threads OpenMP threads (0 = default); every member
 *       is bit-identical to the same run through GS_FN(rk4). Returns the number
 *       of members that completed every step.
 *   GS_FN(rk4_monodromy)(t0, period, n_steps, x, p, M)
 *       integrates the state and the variational equations dPhi/dt = J Phi, Phi(t0) = I,
 *       over one period with RK4; M (NX x NX, row-major) is the monodromy matrix. Returns
 *       the number of steps completed (less than n_steps: non-finite).
 */
