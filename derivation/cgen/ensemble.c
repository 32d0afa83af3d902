/* Template: the ensemble loops of every generated variant (gearsym derive appends it to <v>.c
 * after runtime.c, whose static helpers GS_FN(finite) and the contact accumulator of
 * contact.c it uses, and before inputs.c). GS_FN(name) is <v>_name, GS_NAME <V>_NAME (see
 * runtime.c); the generated part provides GS_FN(excite_block), GS_FN(step_block) and
 * GS_FN(u_block) (u and du/dt of a block: u_core's statements), the
 * fused SIMD kernels of ensemble.py. This comment is not copied.
 */
/* ---------------------------------------------------------------- ensembles */
#define B_ GS_BLOCK
GEARSYM_FMA_CLONES
GEARSYM_WIDE static void GS_FN(block_run)(int64_t m0, int64_t n_members, double t0, double h,
                                          int64_t n_steps, int64_t every, double *x,
                                          const double *p, double *out, int64_t *status,
                                          int64_t n_cs, double *cs, int64_t cs_stride)
{
    double xb[GS_NX * B_];
    double ppb[GS_NPP_ * B_], phb0[GS_NPH_ * B_];
    double rotb[GS_NPH_ * B_], e0[GS_NE_ * B_];
    double pp[GS_NPP_], ph[GS_NPH_], rot[GS_NPH_];
    double ppm[B_][GS_NPP_], xm[GS_NX], em[GS_NE_], sigm[B_], u, du;
    GS_FN(cs_fast_t) fm[B_];
    /* the register state of every member's GS_FN(cs_fast_t), struct-of-arrays (see below) */
    double cpt[B_], cpu[B_], cpdu[B_], cd[B_], ctw[B_], ctol[B_], cside[B_];
    int64_t cn[B_], cfree[B_], cslow[B_], n_slow;
    /* the window: u, du/dt (wub[k][0..B_), wub[k][B_..2 B_)) and the time of the steps not yet
       tested, from step wn0 on (tested in the step loop, below) */
    double wub[GS_CS_BATCH][2 * B_], wt[GS_CS_BATCH];
    double wlo[B_], whi[B_], wv[B_], wprev[B_], wpdu[B_], wsum[B_];
    int64_t dstep[B_], wn0 = 0, nw = 0;
    int64_t alive[B_], n, row = 1, n_dead = 0;
    /* a member's rows in out: x0, every every-th state, and the state at the end when
       every does not divide n_steps */
    const int64_t ev = every < 1 ? 1 : every, rows = n_steps / ev + 1 + (n_steps % ev != 0);
    int b, i;
    if (every < 1) every = 1;
    for (b = 0; b < B_; ++b) {
        const int64_t m = (m0 + b < n_members) ? m0 + b : n_members - 1;
        GS_FN(prepare)(p + m * GS_NP, pp);
        GS_FN(rotations)(pp, 0.5 * h, rot);
        GS_FN(phasors)(t0, pp, ph);
        for (i = 0; i < GS_NPP; ++i) ppb[i * B_ + b] = pp[i];
        for (i = 0; i < GS_NPH; ++i) { phb0[i * B_ + b] = ph[i]; rotb[i * B_ + b] = rot[i]; }
        for (i = 0; i < GS_NX; ++i) xb[i * B_ + b] = x[m * GS_NX + i];
        alive[b] = (m0 + b < n_members) ? 1 : 0;
        dstep[b] = alive[b] ? INT64_MAX : -1;  /* the step a member stopped at (-1: padding) */
        if (m0 + b < n_members && out)
            memcpy(out + m * rows * GS_NX, x + m * GS_NX, sizeof(double) * GS_NX);
        memcpy(ppm[b], pp, sizeof pp);
        sigm[b] = p[m * GS_NP + GS_P_sigma];
    }
    GS_FN(excite_block)(t0, phb0, ppb, e0);
    /* the contact statistics of each member: its mesh deflection after every step */
#define GS_CS_MEMBER_(b_, t_)                                                           \
    do {                                                                                \
        for (i = 0; i < GS_NX; ++i) xm[i] = xb[i * B_ + (b_)];                          \
        for (i = 0; i < GS_NE; ++i) em[i] = e0[i * B_ + (b_)];                          \
        GS_FN(cs_u)(xm, ppm[b_], em, &u, &du);                                          \
    } while (0)
    /* A step the member's GS_FN(cs_fast_step) absorbs only advances its register state (pt, pu,
       pdu, n): the block keeps that state, and what the test reads (t_wait, -inf in mode 0;
       cfree: mode 1; side, tol), in arrays, tests every member at once (the test of
       GS_FN(cs_fast_step), vectorised) and sends only the members that fail it through
       GS_FN(cs_fast_step) (the state written to the member's struct before, read back after),
       a window of GS_CS_BATCH steps at a time (the whole window at once when a bound says that
       every member passes every step's test). The single run defers its steps in batches
       (GS_FN(cs_fast_push_x)) that take the same path step by step, so the blocks get the same
       values. */
#define GS_CS_GET_(b_)                                                                  \
    do {                                                                                \
        cpt[b_] = fm[b_].pt; cpu[b_] = fm[b_].pu; cpdu[b_] = fm[b_].pdu; cn[b_] = fm[b_].n; \
        ctw[b_] = fm[b_].mode == 0 ? -INFINITY : fm[b_].t_wait; /* mode 0: every step */ \
        ctol[b_] = fm[b_].tol; cside[b_] = (double)fm[b_].side;                         \
        cfree[b_] = fm[b_].mode == 1;                                                   \
        cd[b_] = GS_CS_DIST_(fm[b_].pu, sigm[b_], cside[b_]);                          \
    } while (0)
/* GS_FN(cs_min) as a select */
#define GS_CS_MIN_(x_, y_) ((((x_) < (y_)) | ((y_) != (y_))) ? (x_) : (y_))
/* the distance of u inside the side to its nearer boundary, as GS_FN(cs_far) writes it */
#define GS_CS_DIST_(u_, sig_, side_)                                                    \
    ((side_) == 1.0 ? (u_) - (sig_)                                                     \
     : ((side_) == -1.0 ? -((u_) + (sig_)) : GS_CS_MIN_(-((u_) - (sig_)), (u_) + (sig_))))
#define GS_CS_PUT_(b_)                                                                  \
    do {                                                                                \
        fm[b_].pt = cpt[b_]; fm[b_].pu = cpu[b_]; fm[b_].pdu = cpdu[b_]; fm[b_].n = cn[b_]; \
    } while (0)
    for (b = 0; b < B_; ++b) {  /* the padding members: alive 0, never tested */
        cpt[b] = cpu[b] = cpdu[b] = cd[b] = ctw[b] = ctol[b] = cside[b] = 0.0;
        cn[b] = cfree[b] = 0;
    }
    if (n_cs > 0)
        for (b = 0; b < B_ && m0 + b < n_members; ++b) {
            GS_CS_MEMBER_(b, t0);
            GS_FN(cs_fast_begin)(&fm[b], cs + (m0 + b) * cs_stride, n_cs, sigm[b], t0, u,
                                 du);
            GS_CS_GET_(b);
        }
    for (n = 0; n < n_steps; ++n) {
        const double t = t0 + (double)n * h;
        if (n % GS_RESYNC == 0 && n > 0) {
            for (b = 0; b < B_; ++b) {
                for (i = 0; i < GS_NPP; ++i) pp[i] = ppb[i * B_ + b];
                GS_FN(phasors)(t, pp, ph);
                for (i = 0; i < GS_NPH; ++i) phb0[i * B_ + b] = ph[i];
            }
            GS_FN(excite_block)(t, phb0, ppb, e0);
        }
        GS_FN(step_block)(xb, ppb, rotb, phb0, e0, t, h);
        {
            /* cheap vectorisable test first: any non-finite value in the block? */
            int bad = 0;
            for (i = 0; i < GS_NX * B_; ++i) bad |= !(fabs(xb[i]) <= DBL_MAX);
            if (bad || n_dead) {
                for (b = 0; b < B_; ++b) {
                    const int64_t m = m0 + b;
                    int ok = 1;
                    if (!alive[b]) continue;
                    for (i = 0; i < GS_NX; ++i) if (!isfinite(xb[i * B_ + b])) ok = 0;
                    if (!ok) {
                        alive[b] = 0;
                        dstep[b] = n;
                        ++n_dead;
                        status[m] = n;
                        for (i = 0; i < GS_NX; ++i) x[m * GS_NX + i] = xb[i * B_ + b];
                    }
                }
            }
            if (n_cs > 0) {
                /* the step's u, du/dt into the window; tested a window at a time */
                if (nw == 0) wn0 = n;
                wt[nw] = t0 + (double)(n + 1) * h;
                GS_FN(u_block)(xb, ppb, e0, wub[nw]);
                if (++nw == GS_CS_BATCH || n + 1 == n_steps) {
                    /* A window of nw steps. Every member's exact per-step test (below) passes
                       on each of them when a bound over the whole window does, which costs
                       each step's bow and the extremes of u instead of the test's selects and
                       updates: with W the largest bow of the window's chords (GS_FN(cs_bow),
                       the very values the test computes) and M the least distance inside the
                       side of its points and of the point before (the distance is monotone
                       in u: that of the window's extreme u), the test's d - bow >= tol holds
                       at every step when M - W >= tol (rounding is monotone), all points on
                       the member's side. When any member fails the bound (or stops inside the
                       window) the window goes through the exact test step by step, from its
                       stored u and du/dt: the same steps are absorbed either way, bit for
                       bit. */
                    int64_t fail = 0;
                    int j;
                    /* point j of the window after the point before it (wprev, wpdu): its u in
                       the extremes, its chord's bow (GS_FN(cs_bow) of the step h_, as the exact
                       test computes it) in the largest */
#define GS_CS_WIN_(j_, b_, h_)                                                          \
    do {                                                                                \
        const double uj = wub[j_][b_], vj = wub[j_][B_ + (b_)];                         \
        const double bw = GS_FN(cs_bow)(h_, wprev[b_], wpdu[b_], uj, vj);               \
        wsum[b_] += bw; /* inf or NaN when any u, du/dt of the window is: then no bound */ \
        wlo[b_] = uj < wlo[b_] ? uj : wlo[b_];                                          \
        whi[b_] = uj > whi[b_] ? uj : whi[b_];                                          \
        wv[b_] = bw > wv[b_] ? bw : wv[b_];                                             \
        wprev[b_] = uj;                                                                 \
        wpdu[b_] = vj;                                                                  \
    } while (0)
                    for (b = 0; b < B_; ++b) {
                        wlo[b] = INFINITY; whi[b] = -INFINITY; wv[b] = 0.0;
                        wprev[b] = cpu[b]; wpdu[b] = cpdu[b];
                        wsum[b] = 0.0;
                        GS_CS_WIN_(0, b, wt[0] - cpt[b]);
                    }
                    for (j = 1; j < nw; ++j) {
                        const double hj = wt[j] - wt[j - 1];
                        for (b = 0; b < B_; ++b) GS_CS_WIN_(j, b, hj);  /* vectorised */
                    }
#undef GS_CS_WIN_
                    for (b = 0; b < B_; ++b) {
                        const double sig = sigm[b], side = cside[b], lo = wlo[b], hi = whi[b];
                        const int64_t on_d = side == 1.0, on_b = side == -1.0, above = hi > sig;
                        const double wb = wv[b];  /* the largest bow */
                        const double dg = GS_CS_MIN_(-(hi - sig), lo + sig);
                        const double dm = GS_CS_MIN_(cd[b], on_d ? lo - sig
                                                              : (on_b ? -(hi + sig) : dg));
                        const int64_t on = on_d ? (lo > sig)
                                                : ((above ^ 1) & (on_b ? (hi < -sig)
                                                                       : !(lo < -sig)));
                        const double ts = nw > 1 ? wt[nw - 2] : cpt[b];  /* the last start */
                        const int64_t ok = (wsum[b] <= DBL_MAX) & (ts < ctw[b])
                                           & (cfree[b] | (on & !(dm - wb < ctol[b])));
                        fail |= (dstep[b] > wn0) & ((ok & alive[b]) ^ 1);
                    }
                    if (!fail)
                        for (b = 0; b < B_; ++b) {  /* every living member takes the window */
                            const double u1 = wub[nw - 1][b];
                            const int64_t take = alive[b];
                            cpt[b] = take ? wt[nw - 1] : cpt[b];
                            cpu[b] = take ? u1 : cpu[b];
                            cpdu[b] = take ? wub[nw - 1][B_ + b] : cpdu[b];
                            cd[b] = take ? GS_CS_DIST_(u1, sigm[b], cside[b]) : cd[b];
                            cn[b] += take * nw;
                        }
                    else
                        for (j = 0; j < nw; ++j) {
                            const double tb = wt[j], *ub = wub[j];
                            n_slow = 0;
                            for (b = 0; b < B_; ++b) {
                                /* GS_FN(cs_fast_step)'s test, branch-free: the side of u1
                                   (GS_FN(cs_side)) is the member's and GS_FN(cs_far) holds on
                                   it. cs_far's !(cs_min(x, y) - bow < tol) is
                                   !(x - bow < tol) & !(y - bow < tol) (x - bow rounds
                                   monotonically in x; a NaN compares false in both), so d0,
                                   d1: the distance inside the side of u0, u1 to its nearer
                                   boundary, written as cs_far writes it (on the gap, the
                                   cs_min of both); d0 kept from the step before (cd). A
                                   member counts while it runs (dstep). */
                                const double u1 = ub[b], du1 = ub[B_ + b], sig = sigm[b];
                                const double u0 = cpu[b], side = cside[b], tol = ctol[b];
                                const double bow = GS_FN(cs_bow)(tb - cpt[b], u0, cpdu[b], u1,
                                                                 du1);
                                const int64_t on_d = side == 1.0, on_b = side == -1.0;
                                const double d1 = GS_CS_DIST_(u1, sig, side), d0 = cd[b];
                                const int64_t above = u1 > sig;
                                const int64_t below = (above ^ 1) & (u1 < -sig);
                                const int64_t on = (on_d & above) | (on_b & below)
                                                   | ((on_d | on_b | above | below) ^ 1);
                                const int64_t ok = (cpt[b] < ctw[b])
                                    & (cfree[b] | (on & !(d0 - bow < tol)
                                                   & !(d1 - bow < tol)));
                                const int64_t live = dstep[b] > wn0 + j;
                                const int64_t take = ok & live;
                                cpt[b] = take ? tb : cpt[b];
                                cpu[b] = take ? u1 : cpu[b];
                                cpdu[b] = take ? du1 : cpdu[b];
                                cd[b] = take ? d1 : d0;  /* the side is kept */
                                cn[b] += take;
                                cslow[b] = (ok ^ 1) & live;
                                n_slow |= cslow[b];
                            }
                            if (n_slow)
                                for (b = 0; b < B_; ++b) {
                                    if (!cslow[b]) continue;
                                    GS_CS_PUT_(b);
                                    GS_FN(cs_fast_step)(&fm[b], tb, ub[b], ub[B_ + b]);
                                    GS_CS_GET_(b);
                                }
                        }
                    nw = 0;
                }
            }
            if (out && (n + 1) % every == 0)
                for (b = 0; b < B_; ++b) {
                    const int64_t m = m0 + b;
                    if (!alive[b]) continue;
                    for (i = 0; i < GS_NX; ++i)
                        out[(m * rows + row) * GS_NX + i] = xb[i * B_ + b];
                }
        }
        if ((n + 1) % every == 0) ++row;
    }
    if (n_cs > 0)  /* the dead members' pending runs too (as their single runs flush) */
        for (b = 0; b < B_ && m0 + b < n_members; ++b) {
            GS_CS_PUT_(b);
            GS_FN(cs_fast_end)(&fm[b], h, 0);  /* nothing pushed: the steps went one by one */
        }
    for (b = 0; b < B_; ++b) {
        const int64_t m = m0 + b;
        if (!alive[b]) continue;
        status[m] = n_steps;
        for (i = 0; i < GS_NX; ++i) x[m * GS_NX + i] = xb[i * B_ + b];
        if (out && row < rows)  /* the final row: every does not divide n_steps */
            for (i = 0; i < GS_NX; ++i)
                out[(m * rows + row) * GS_NX + i] = xb[i * B_ + b];
    }
}
#undef GS_CS_MEMBER_
#undef GS_CS_GET_
#undef GS_CS_PUT_
#undef GS_CS_MIN_
#undef GS_CS_DIST_
#undef B_

int64_t GS_FN(rk4_ensemble)(int64_t n_members, double t0, double h, int64_t n_steps,
                            int64_t every, double *x, const double *p, double *out,
                            int64_t *status, int64_t n_threads, int64_t n_cs, double *cs)
{
    int64_t blk, n_blocks = (n_members + GS_BLOCK - 1) / GS_BLOCK, ok = 0, m, k;
    int64_t stride = 0;  /* a member's accumulators: n_cs blocks, the same for every member */
    double *a = cs;
    if (!cs) n_cs = 0;
    for (k = 0; k < n_cs; ++k, a = GS_FN(cs_next)(a)) stride += GS_FN(cs_next)(a) - a;
#ifdef _OPENMP
    if (n_threads <= 0) n_threads = (int64_t)omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads((int)n_threads)
#endif
    for (blk = 0; blk < n_blocks; ++blk)
        GS_FN(block_run)(blk * GS_BLOCK, n_members, t0, h, n_steps, every, x, p, out, status,
                         n_cs, cs, stride);
    (void)n_threads;
    for (m = 0; m < n_members; ++m) if (status[m] == n_steps) ++ok;
    return ok;
}
