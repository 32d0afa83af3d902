/* Template: the ensemble loops of every generated variant (gearsym derive appends it to <v>.c
 * after runtime.c, whose static helpers GS_FN(finite) and the contact accumulator of
 * contact.c it uses, and before inputs.c). GS_FN(name) is <v>_name, GS_NAME <V>_NAME (see
 * runtime.c); the generated part provides GS_FN(excite_block) and GS_FN(step_block), the
 * fused SIMD kernels of ensemble.py. This comment is not copied.
 */
/* ---------------------------------------------------------------- ensembles */
#define B_ GS_BLOCK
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
    int64_t alive[B_], n, row = 1, n_dead = 0;
    const int64_t rows = n_steps / (every < 1 ? 1 : every) + 1;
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
    if (n_cs > 0)
        for (b = 0; b < B_ && m0 + b < n_members; ++b) {
            GS_CS_MEMBER_(b, t0);
            GS_FN(cs_fast_begin)(&fm[b], cs + (m0 + b) * cs_stride, n_cs, sigm[b], t0, u,
                                 du);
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
                        ++n_dead;
                        status[m] = n;
                        for (i = 0; i < GS_NX; ++i) x[m * GS_NX + i] = xb[i * B_ + b];
                    }
                }
            }
            if (n_cs > 0)
                for (b = 0; b < B_; ++b) {
                    if (!alive[b]) continue;
                    GS_CS_MEMBER_(b, t + h);
                    GS_FN(cs_fast_push)(&fm[b], h, n + 1, u, du);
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
        for (b = 0; b < B_ && m0 + b < n_members; ++b)
            GS_FN(cs_fast_end)(&fm[b], h, alive[b] ? n_steps : status[m0 + b]);
    for (b = 0; b < B_; ++b) {
        const int64_t m = m0 + b;
        if (!alive[b]) continue;
        status[m] = n_steps;
        for (i = 0; i < GS_NX; ++i) x[m * GS_NX + i] = xb[i * B_ + b];
    }
}
#undef GS_CS_MEMBER_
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
