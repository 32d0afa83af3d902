/* Template: the C runtime that every generated variant repeats (gearsym derive appends it,
 * after the variant's generated functions, to <v>.c).
 *
 * GS_FN(name) is the variant's function <v>_name and GS_NAME its constant <V>_NAME: the
 * generator replaces both textually (gear4_rk4, GEAR4_NX), so the generated C names every
 * function plainly. This comment is not copied.
 *
 * What the generated part of <v>.c provides before this text:
 *   constants   GS_NX GS_NP GS_NY GS_NPP GS_NE GS_NPH GS_BLOCK GS_Y_U GS_P_sigma
 *               GS_ABI_VERSION (the header); GS_NPP_ GS_NE_ GS_NPH_ (the same, at least 1,
 *               for array sizes) and GS_RESYNC (the source); GEARSYM_WIDE (an attribute,
 *               prelude.c)
 *   public      GS_FN(prepare) GS_FN(phasors) GS_FN(excite) GS_FN(rhs_prepared)
 *               GS_FN(jac_prepared) GS_FN(out_prepared)
 *   static      GS_FN(prepare_rhs), GS_FN(phasors_rhs), GS_FN(excite_rhs): only what the
 *               right-hand side needs; GS_FN(rhs_core)(x, pp, e, dxdt);
 *               GS_FN(u_core)(x, pp, e, {u, du/dt}); GS_FN(rotations)(pp, half_h, rot): the
 *               phasor rotations by a*half_h; the ensemble kernels GS_FN(excite_block)(t, ph,
 *               pp, e) and GS_FN(step_block)(xb, pp, rot, ph0, e0, t, h) on a block of
 *               GS_BLOCK members laid out as struct-of-arrays
 */
/* ---------------------------------------------------------------- public simple calls */
void GS_FN(rhs)(double t, const double *x, const double *p, double *dxdt)
{
    /* only what the right-hand side needs (the prepared path shares the results) */
    double pp[GS_NPP_], ph[GS_NPH_], e[GS_NE_];
    GS_FN(prepare_rhs)(p, pp);
    GS_FN(phasors_rhs)(t, pp, ph);
    GS_FN(excite_rhs)(t, ph, pp, e);
    GS_FN(rhs_core)(x, pp, e, dxdt);
}

void GS_FN(jac)(double t, const double *x, const double *p, double *J)
{
    double pp[GS_NPP_], ph[GS_NPH_], e[GS_NE_];
    GS_FN(prepare)(p, pp);
    GS_FN(phasors)(t, pp, ph);
    GS_FN(excite)(t, ph, pp, e);
    GS_FN(jac_prepared)(x, pp, e, J);
}

void GS_FN(out)(double t, const double *x, const double *p, double *y)
{
    double pp[GS_NPP_], ph[GS_NPH_], e[GS_NE_];
    GS_FN(prepare)(p, pp);
    GS_FN(phasors)(t, pp, ph);
    GS_FN(excite)(t, ph, pp, e);
    GS_FN(out_prepared)(x, pp, e, y);
}

void GS_FN(out_n)(int64_t n, const double *t, const double *x, const double *p, double *y)
{
    double pp[GS_NPP_], ph[GS_NPH_], e[GS_NE_];
    int64_t i;
    GS_FN(prepare)(p, pp);
    for (i = 0; i < n; ++i) {
        GS_FN(phasors)(t[i], pp, ph);
        GS_FN(excite)(t[i], ph, pp, e);
        GS_FN(out_prepared)(x + i * GS_NX, pp, e, y + i * GS_NY);
    }
}

int64_t GS_FN(mesh_index)(void) { return GS_Y_U; }

int64_t GS_FN(abi_version)(void) { return GS_ABI_VERSION; }

/* ---------------------------------------------------------------- RK4 */
/* advance phasor pairs by the rotation (sin a, cos a): exact up to rounding */
static void GS_FN(rotate)(const double *ph, const double *rot, double *out)
{
    int k;
    for (k = 0; k + 1 < GS_NPH; k += 2) {
        const double s = ph[k], c = ph[k + 1];
        out[k] = s * rot[k + 1] + c * rot[k];
        out[k + 1] = c * rot[k + 1] - s * rot[k];
    }
    (void)ph; (void)rot; (void)out;
}

/* one RK4 step with the excitations at t, t+h/2, t+h given */
static void GS_FN(stages)(double *x, const double *pp, const double *e0, const double *eh,
                       const double *e1, double h)
{
    double k1[GS_NX], k2[GS_NX], k3[GS_NX], k4[GS_NX], xs[GS_NX];
    const double hh = 0.5 * h, h6 = h / 6.0;
    int i;
    GS_FN(rhs_core)(x, pp, e0, k1);
    for (i = 0; i < GS_NX; ++i) xs[i] = x[i] + hh * k1[i];
    GS_FN(rhs_core)(xs, pp, eh, k2);
    for (i = 0; i < GS_NX; ++i) xs[i] = x[i] + hh * k2[i];
    GS_FN(rhs_core)(xs, pp, eh, k3);
    for (i = 0; i < GS_NX; ++i) xs[i] = x[i] + h * k3[i];
    GS_FN(rhs_core)(xs, pp, e1, k4);
    for (i = 0; i < GS_NX; ++i) x[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

void GS_FN(rk4_step)(double t, double h, double *x, const double *p)
{
    double pp[GS_NPP_], ph[GS_NPH_], e0[GS_NE_], eh[GS_NE_], e1[GS_NE_];
    GS_FN(prepare)(p, pp);
    GS_FN(phasors)(t, pp, ph);
    GS_FN(excite)(t, ph, pp, e0);
    GS_FN(phasors)(t + 0.5 * h, pp, ph);
    GS_FN(excite)(t + 0.5 * h, ph, pp, eh);
    GS_FN(phasors)(t + h, pp, ph);
    GS_FN(excite)(t + h, ph, pp, e1);
    GS_FN(stages)(x, pp, e0, eh, e1, h);
}

static int GS_FN(finite)(const double *x)
{
    /* inf or NaN <=> all exponent bits set: integer tests without branches, vectorisable */
    int bad = 0, i;
    for (i = 0; i < GS_NX; ++i) {
        uint64_t b;
        memcpy(&b, x + i, sizeof b);
        bad |= (~b & UINT64_C(0x7ff0000000000000)) == 0;
    }
    return !bad;
}

int64_t GS_FN(rk4)(double t0, double h, int64_t n_steps, int64_t every, double *x,
                   const double *p, double *out)
{
    double pp[GS_NPP_], rot[GS_NPH_], phA[GS_NPH_], phh[GS_NPH_], phB[GS_NPH_];
    double eA[GS_NE_], eh[GS_NE_], eB[GS_NE_];
    double *ph0 = phA, *ph1 = phB, *e0 = eA, *e1 = eB, *swap;  /* swapped, not copied */
    int64_t n, row = 1;
    if (every < 1) every = 1;
    GS_FN(prepare)(p, pp);
    GS_FN(rotations)(pp, 0.5 * h, rot);
    GS_FN(phasors)(t0, pp, ph0);
    GS_FN(excite_rhs)(t0, ph0, pp, e0);
    if (out) memcpy(out, x, sizeof(double) * GS_NX);
    for (n = 0; n < n_steps; ++n) {
        const double t = t0 + (double)n * h;
        if (n % GS_RESYNC == 0 && n > 0) {
            GS_FN(phasors)(t, pp, ph0);
            GS_FN(excite_rhs)(t, ph0, pp, e0);
        }
        GS_FN(rotate)(ph0, rot, phh);
        GS_FN(excite_rhs)(t + 0.5 * h, phh, pp, eh);
        GS_FN(rotate)(phh, rot, ph1);
        GS_FN(excite_rhs)(t + h, ph1, pp, e1);
        GS_FN(stages)(x, pp, e0, eh, e1, h);
        if (!GS_FN(finite)(x)) return n;
        swap = ph0; ph0 = ph1; ph1 = swap;
        swap = e0; e0 = e1; e1 = swap;
        if (out && (n + 1) % every == 0) {
            memcpy(out + row * GS_NX, x, sizeof(double) * GS_NX);
            ++row;
        }
    }
    return n_steps;
}

/* ------------------------------------------------ RK4 with the backlash events located */
static double GS_FN(mesh_u)(const double *x, const double *pp, const double *e)
{
    double u[2];
    GS_FN(u_core)(x, pp, e, u);
    return u[0];
}

/* the mesh deflection u and its rate du/dt */
static void GS_FN(mesh_u2)(const double *x, const double *pp, const double *e, double *u,
                        double *du)
{
    double w[2];
    GS_FN(u_core)(x, pp, e, w);
    *u = w[0];
    *du = w[1];
}

/* Does u cross the level c inside a step although both ends lie on the same side of it (a
   contact lost and regained, or a gap crossed and left, within one step)? The test is on the
   cubic Hermite of u through its values a, b and rates da, db (per unit s = (t - ta)/h, so
   h du/dt) at the ends: returns the first s in (0, 1) where that cubic turns back beyond c,
   or 0 when it does not. */
static double GS_FN(dip)(double a, double da, double b, double db, double c)
{
    /* p(s) = a + da s + B2 s^2 + B3 s^3, p'(s) = 3 B3 s^2 + 2 B2 s + da */
    const double B2 = 3.0 * (b - a) - 2.0 * da - db, B3 = da + db - 2.0 * (b - a);
    const double qa = 3.0 * B3, qb = 2.0 * B2, qc = da;
    double r[2];
    int nr = 0, k;
    if ((a - c) * (b - c) <= 0.0) return 0.0;  /* not this case (or touching at an end) */
    /* p departs from its chord a + (b - a) s by h10 (da - (b - a)) + h11 (db - (b - a)) with
       |h10|, |h11| <= 4/27, and the chord comes closest to c at an end: when even that bound
       cannot reach c there is no crossing (the usual case, decided without a division) */
    if ((4.0 / 27.0) * (fabs(da - (b - a)) + fabs(db - (b - a)))
        < fmin(fabs(a - c), fabs(b - c))) return 0.0;
    if (fabs(qa) <= 1e-14 * (fabs(qb) + fabs(qc))) {
        if (qb != 0.0) r[nr++] = -qc / qb;
    } else {
        const double disc = qb * qb - 4.0 * qa * qc;
        if (disc >= 0.0) {
            const double q = -0.5 * (qb + copysign(sqrt(disc), qb));
            r[nr++] = q / qa;
            if (q != 0.0) r[nr++] = qc / q;
        }
    }
    if (nr == 2 && r[1] < r[0]) { const double tmp = r[0]; r[0] = r[1]; r[1] = tmp; }
    for (k = 0; k < nr; ++k) {
        const double sx = r[k];
        if (sx > 0.0 && sx < 1.0) {
            const double px = a + sx * (da + sx * (B2 + sx * B3));
            if ((px - c) * (a - c) < 0.0) return sx;
        }
    }
    return 0.0;
}

/* the state along a step from its cubic Hermite interpolant */
static void GS_FN(hermite)(const double *x0, const double *f0, const double *x1, const double *f1,
                        double h, double s, double *xs)
{
    const double s2 = s * s, s3 = s2 * s;
    const double h00 = 2.0 * s3 - 3.0 * s2 + 1.0, h10 = s3 - 2.0 * s2 + s;
    const double h01 = -2.0 * s3 + 3.0 * s2, h11 = s3 - s2;
    int i;
    for (i = 0; i < GS_NX; ++i)
        xs[i] = h00 * x0[i] + h10 * h * f0[i] + h01 * x1[i] + h11 * h * f1[i];
}

/* one RK4 substep of length h from (t, x) with exact sin/cos */
static void GS_FN(substep)(double t, double h, double *x, const double *pp)
{
    double ph[GS_NPH_], e0[GS_NE_], eh[GS_NE_], e1[GS_NE_];
    GS_FN(phasors)(t, pp, ph);
    GS_FN(excite)(t, ph, pp, e0);
    GS_FN(phasors)(t + 0.5 * h, pp, ph);
    GS_FN(excite)(t + 0.5 * h, ph, pp, eh);
    GS_FN(phasors)(t + h, pp, ph);
    GS_FN(excite)(t + h, ph, pp, e1);
    GS_FN(stages)(x, pp, e0, eh, e1, h);
}

/* root of u(s) - c on the Hermite interpolant, s in (0, shi) with u(shi) = uhi on the other
   side of c; returns the bracket end past the crossing, so that the substep lands just
   beyond the threshold */
static double GS_FN(event_root)(double ta, double hs, const double *xa, const double *fa,
                             const double *xb, const double *fb, const double *pp,
                             double ua, double shi, double uhi, double c)
{
    double ph[GS_NPH_], e[GS_NE_], xs[GS_NX];
    double lo = 0.0, hi = shi, glo = ua - c, ghi = uhi - c;
    int k, side = 0;
    for (k = 0; k < 100 && (hi - lo) * hs > 1e-13 * hs + 1e-300; ++k) {
        double s = (lo * ghi - hi * glo) / (ghi - glo), g;
        if (!(s > lo && s < hi)) s = 0.5 * (lo + hi);
        GS_FN(hermite)(xa, fa, xb, fb, hs, s, xs);
        GS_FN(phasors)(ta + s * hs, pp, ph);
        GS_FN(excite)(ta + s * hs, ph, pp, e);
        g = GS_FN(mesh_u)(xs, pp, e) - c;
        if (g == 0.0) return s;
        if ((g < 0.0) == (glo < 0.0)) {
            lo = s; glo = g;
            if (side == -1) ghi *= 0.5;  /* Illinois */
            side = -1;
        } else {
            hi = s; ghi = g;
            if (side == +1) glo *= 0.5;
            side = +1;
        }
    }
    return hi;
}

/* the rest of one step, from (ta, xa) to t1, split at every crossing of +-sigma (exact
   sin/cos in the substeps); returns the number of events located */
static int64_t GS_FN(event_step)(double ta, double t1, double *xa, const double *pp, double sig)
{
    double ph[GS_NPH_], e[GS_NE_];
    double xb[GS_NX], fa[GS_NX], fb[GS_NX], xs[GS_NX];
    const double h0 = t1 - ta;
    double last_c = 0.0, c_ev = 0.0;
    int64_t nev = 0;
    int guard, side, have_last = 0;
    for (guard = 0; guard < 16 && ta < t1; ++guard) {
        const double hs = t1 - ta;
        double ua, dua, ub, dub, s = 1.0;
        int found = 0;
        memcpy(xb, xa, sizeof xb);
        GS_FN(substep)(ta, hs, xb, pp);
        GS_FN(phasors)(ta, pp, ph); GS_FN(excite)(ta, ph, pp, e);
        GS_FN(mesh_u2)(xa, pp, e, &ua, &dua);
        GS_FN(rhs_core)(xa, pp, e, fa);
        GS_FN(phasors)(t1, pp, ph); GS_FN(excite)(t1, ph, pp, e);
        GS_FN(mesh_u2)(xb, pp, e, &ub, &dub);
        GS_FN(rhs_core)(xb, pp, e, fb);
        for (side = 0; side < 2; ++side) {
            const double c = side == 0 ? sig : -sig;
            double shi = 1.0, uhi = ub, sr;
            if (!((ua - c) * (ub - c) < 0.0)) {
                /* both ends on one side: look for a crossing and return inside the step */
                shi = GS_FN(dip)(ua, hs * dua, ub, hs * dub, c);
                if (shi <= 0.0) continue;
                GS_FN(hermite)(xa, fa, xb, fb, hs, shi, xs);
                GS_FN(phasors)(ta + shi * hs, pp, ph); GS_FN(excite)(ta + shi * hs, ph, pp, e);
                uhi = GS_FN(mesh_u)(xs, pp, e);
                if (!((ua - c) * (uhi - c) < 0.0)) continue;  /* the cubic of u misled */
            }
            sr = GS_FN(event_root)(ta, hs, xa, fa, xb, fb, pp, ua, shi, uhi, c);
            if (sr < s) { s = sr; c_ev = c; }
            found = 1;
        }
        if (!found) {
            memcpy(xa, xb, sizeof xb);
            return nev;
        }
        /* the substep to an event lands on the crossing of the interpolant, and the
           recomputed state may lie a hair short of it: the same crossing found again at once
           is stepped over (a tiny substep) but is not a new event */
        if (!(have_last && c_ev == last_c && s * hs <= 1e-3 * h0)) ++nev;
        if (s >= 1.0) {
            memcpy(xa, xb, sizeof xb);
            return nev;
        }
        GS_FN(substep)(ta, s * hs, xa, pp);
        ta = ta + s * hs;
        last_c = c_ev;
        have_last = 1;
    }
    if (ta < t1) GS_FN(substep)(ta, t1 - ta, xa, pp);  /* more than 16 substeps in one step */
    return nev;
}

int64_t GS_FN(rk4_events)(double t0, double h, int64_t n_steps, int64_t every, double *x,
                          const double *p, double *out, int64_t *n_events)
{
    /* the plain RK4 loop (phasor recurrences, excitations the RHS needs) with the mesh
       deflection checked at the end of each step; only a step in which u crosses +-sigma is
       redone with its events located */
    double pp[GS_NPP_], rot[GS_NPH_], ph0[GS_NPH_], phh[GS_NPH_], ph1[GS_NPH_];
    double e0[GS_NE_], eh[GS_NE_], e1[GS_NE_], xb[GS_NX];
    const double sig = p[GS_P_sigma];
    double ua, dua, ub, dub;
    int64_t n, row = 1, nev = 0;
    if (every < 1) every = 1;
    GS_FN(prepare)(p, pp);
    GS_FN(rotations)(pp, 0.5 * h, rot);
    GS_FN(phasors)(t0, pp, ph0);
    GS_FN(excite_rhs)(t0, ph0, pp, e0);
    GS_FN(mesh_u2)(x, pp, e0, &ua, &dua);
    if (out) memcpy(out, x, sizeof(double) * GS_NX);
    for (n = 0; n < n_steps; ++n) {
        const double t = t0 + (double)n * h;
        if (n % GS_RESYNC == 0 && n > 0) {
            GS_FN(phasors)(t, pp, ph0);
            GS_FN(excite_rhs)(t, ph0, pp, e0);
        }
        GS_FN(rotate)(ph0, rot, phh);
        GS_FN(excite_rhs)(t + 0.5 * h, phh, pp, eh);
        GS_FN(rotate)(phh, rot, ph1);
        GS_FN(excite_rhs)(t + h, ph1, pp, e1);
        memcpy(xb, x, sizeof xb);
        GS_FN(stages)(xb, pp, e0, eh, e1, h);
        GS_FN(mesh_u2)(xb, pp, e1, &ub, &dub);
        if ((ua - sig) * (ub - sig) < 0.0 || (ua + sig) * (ub + sig) < 0.0
            || GS_FN(dip)(ua, h * dua, ub, h * dub, sig) > 0.0
            || GS_FN(dip)(ua, h * dua, ub, h * dub, -sig) > 0.0) {
            nev += GS_FN(event_step)(t, t0 + (double)(n + 1) * h, x, pp, sig);
            GS_FN(mesh_u2)(x, pp, e1, &ub, &dub);
        } else {
            memcpy(x, xb, sizeof xb);
        }
        ua = ub;
        dua = dub;
        if (!GS_FN(finite)(x)) { if (n_events) *n_events = nev; return n; }
        memcpy(ph0, ph1, sizeof ph0);
        memcpy(e0, e1, sizeof e0);
        if (out && (n + 1) % every == 0) {
            memcpy(out + row * GS_NX, x, sizeof(double) * GS_NX);
            ++row;
        }
    }
    if (n_events) *n_events = nev;
    return n_steps;
}

/* the mesh deflection along a trajectory on the step grid t0 + i h (phasors advanced by
   rotation, resynchronised as in the RK4 loop): what contact statistics need of every step */
void GS_FN(mesh_u_n)(int64_t n, double t0, double h, const double *x, const double *p,
                     double *u)
{
    double pp[GS_NPP_], rot[GS_NPH_], ph[GS_NPH_], ph1[GS_NPH_], e[GS_NE_];
    int64_t i;
    GS_FN(prepare)(p, pp);
    GS_FN(rotations)(pp, h, rot);  /* rotation by a*h (the argument is the angle's time) */
    GS_FN(phasors)(t0, pp, ph);
    for (i = 0; i < n; ++i) {
        const double t = t0 + (double)i * h;
        if (i % GS_RESYNC == 0 && i > 0) GS_FN(phasors)(t, pp, ph);
        GS_FN(excite_rhs)(t, ph, pp, e);
        u[i] = GS_FN(mesh_u)(x + i * GS_NX, pp, e);
        GS_FN(rotate)(ph, rot, ph1);
        memcpy(ph, ph1, sizeof ph);
    }
}

/* ---------------------------------------------------------------- ensembles */
#define B_ GS_BLOCK
GEARSYM_WIDE static void GS_FN(block_run)(int64_t m0, int64_t n_members, double t0, double h,
                                          int64_t n_steps, int64_t every, double *x,
                                          const double *p, double *out, int64_t *status)
{
    double xb[GS_NX * B_];
    double ppb[GS_NPP_ * B_], phb0[GS_NPH_ * B_];
    double rotb[GS_NPH_ * B_], e0[GS_NE_ * B_];
    double pp[GS_NPP_], ph[GS_NPH_], rot[GS_NPH_];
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
    }
    GS_FN(excite_block)(t0, phb0, ppb, e0);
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
    for (b = 0; b < B_; ++b) {
        const int64_t m = m0 + b;
        if (!alive[b]) continue;
        status[m] = n_steps;
        for (i = 0; i < GS_NX; ++i) x[m * GS_NX + i] = xb[i * B_ + b];
    }
}
#undef B_

int64_t GS_FN(rk4_ensemble)(int64_t n_members, double t0, double h, int64_t n_steps,
                            int64_t every, double *x, const double *p, double *out,
                            int64_t *status, int64_t n_threads)
{
    int64_t blk, n_blocks = (n_members + GS_BLOCK - 1) / GS_BLOCK, ok = 0, m;
#ifdef _OPENMP
    if (n_threads <= 0) n_threads = (int64_t)omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads((int)n_threads)
#endif
    for (blk = 0; blk < n_blocks; ++blk)
        GS_FN(block_run)(blk * GS_BLOCK, n_members, t0, h, n_steps, every, x, p, out, status);
    (void)n_threads;
    for (m = 0; m < n_members; ++m) if (status[m] == n_steps) ++ok;
    return ok;
}

/* ------------------------------------------------------- variational equations (Floquet) */
static void GS_FN(var_rhs)(const double *z, const double *pp, const double *e, double *dz)
{
    double J[GS_NX * GS_NX];
    int i, j, k;
    GS_FN(rhs_prepared)(z, pp, e, dz);
    GS_FN(jac_prepared)(z, pp, e, J);
    for (i = 0; i < GS_NX; ++i)
        for (j = 0; j < GS_NX; ++j) {
            double s = 0.0;
            for (k = 0; k < GS_NX; ++k) s += J[i * GS_NX + k] * z[GS_NX + k * GS_NX + j];
            dz[GS_NX + i * GS_NX + j] = s;
        }
}

int64_t GS_FN(rk4_monodromy)(double t0, double period, int64_t n_steps, double *x,
                             const double *p, double *M)
{
    enum { NZ = GS_NX + GS_NX * GS_NX };
    double pp[GS_NPP_], ph[GS_NPH_], e0[GS_NE_], eh[GS_NE_], e1[GS_NE_];
    double z[NZ], zs[NZ], k1[NZ], k2[NZ], k3[NZ], k4[NZ];
    const double h = period / (double)n_steps, hh = 0.5 * h, h6 = h / 6.0;
    int64_t n;
    int i;
    GS_FN(prepare)(p, pp);
    memcpy(z, x, sizeof(double) * GS_NX);
    for (i = 0; i < GS_NX * GS_NX; ++i) z[GS_NX + i] = 0.0;
    for (i = 0; i < GS_NX; ++i) z[GS_NX + i * GS_NX + i] = 1.0;
    for (n = 0; n < n_steps; ++n) {
        const double t = t0 + (double)n * h;
        GS_FN(phasors)(t, pp, ph); GS_FN(excite)(t, ph, pp, e0);
        GS_FN(phasors)(t + hh, pp, ph); GS_FN(excite)(t + hh, ph, pp, eh);
        GS_FN(phasors)(t + h, pp, ph); GS_FN(excite)(t + h, ph, pp, e1);
        GS_FN(var_rhs)(z, pp, e0, k1);
        for (i = 0; i < NZ; ++i) zs[i] = z[i] + hh * k1[i];
        GS_FN(var_rhs)(zs, pp, eh, k2);
        for (i = 0; i < NZ; ++i) zs[i] = z[i] + hh * k2[i];
        GS_FN(var_rhs)(zs, pp, eh, k3);
        for (i = 0; i < NZ; ++i) zs[i] = z[i] + h * k3[i];
        GS_FN(var_rhs)(zs, pp, e1, k4);
        for (i = 0; i < NZ; ++i) z[i] = z[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        for (i = 0; i < NZ; ++i) if (!isfinite(z[i])) return n;
    }
    memcpy(x, z, sizeof(double) * GS_NX);
    memcpy(M, z + GS_NX, sizeof(double) * GS_NX * GS_NX);
    return n_steps;
}
