/* gs_model.h — the model side of gearsym's FMU wrapper (included once, by fmi2.c): the
 * per-instance data, the model evaluated with its inputs, the contact state, and the RK4
 * steps of Co-Simulation (the generated <prefix>_rk4_in loop with the inputs held, and the
 * event-accurate step). Part of gearsym; copied verbatim into every FMU's sources/.
 * Needs "gearsym_fmu_model.h" (the GS_* bindings) included before it.
 */
#ifndef GEARSYM_GS_MODEL_H
#define GEARSYM_GS_MODEL_H

#include <math.h>
#include <stdint.h>
#include <string.h>

typedef struct {
    double t;
    double x[GS_NX];
    double p[GS_NP];
    double w[GS_NW];
    double h;               /* internal RK4 step; 0: one step per communication step */
    int events;             /* Co-Simulation: split RK4 steps at the crossings of +-sigma */
    long long n_events;     /* crossings located so far */
    int contact;
    int state;
    int start_set;          /* fmi2SetupExperiment was called */
} gs_data;

/* ------------------------------------------------------------------ model evaluation */

static double gs_mesh_u(const gs_data *d, double *u_dot)
{
    double y[GS_NY];
    GS_OUT_IN(d->t, d->x, d->w, d->p, y);
    if (u_dot != NULL) {
        *u_dot = y[GS_Y_U_DOT];
    }
    return y[GS_Y_U];
}

/* +1 drive side, 0 gap, -1 back side; at the boundary itself the side u is moving to */
static int gs_contact_of(const gs_data *d)
{
    double u_dot = 0.0;
    double u = gs_mesh_u(d, &u_dot);
    double s = d->p[GS_P_SIGMA];
    double tol = 1e-12 * (fabs(s) + fabs(u));
    if (u - s > tol) return 1;
    if (u + s < -tol) return -1;
    if (fabs(u - s) <= tol) return u_dot > 0.0 ? 1 : 0;
    if (fabs(u + s) <= tol) return u_dot < 0.0 ? -1 : 0;
    return 0;
}

/* one classic RK4 step of length h with the inputs held (the generated rk4_step rule) */
static int gs_rk4(gs_data *d, double t, double h)
{
    double k1[GS_NX], k2[GS_NX], k3[GS_NX], k4[GS_NX], xs[GS_NX];
    int i;
    GS_RHS_IN(t, d->x, d->w, d->p, k1);
    for (i = 0; i < GS_NX; i++) xs[i] = d->x[i] + 0.5 * h * k1[i];
    GS_RHS_IN(t + 0.5 * h, xs, d->w, d->p, k2);
    for (i = 0; i < GS_NX; i++) xs[i] = d->x[i] + 0.5 * h * k2[i];
    GS_RHS_IN(t + 0.5 * h, xs, d->w, d->p, k3);
    for (i = 0; i < GS_NX; i++) xs[i] = d->x[i] + h * k3[i];
    GS_RHS_IN(t + h, xs, d->w, d->p, k4);
    for (i = 0; i < GS_NX; i++) {
        xs[i] = d->x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        if (!isfinite(xs[i])) return 0;
    }
    memcpy(d->x, xs, sizeof xs);
    return 1;
}

/* n classic RK4 steps of length h by the generated loop, the inputs held (constant sources) */
static int gs_rk4_n(gs_data *d, double t, double h, long long n)
{
    int64_t src[GS_NSRC];
    int k;
    for (k = 0; k < GS_NSRC; k++) src[k] = 0;
    for (k = 0; k < GS_NW; k++) {
        src[3 * k] = GS_SRC_CONST;
        src[3 * k + 1] = k;
    }
    return GS_RK4_IN(t, h, (int64_t)n, (int64_t)n, d->x, d->p, src, d->w, NULL, NULL, 0, NULL)
           == (int64_t)n;
}

/* ------------------------------------------------------------------ event-accurate RK4
 * The rule of gearsym's event RK4 before its one-sided right-hand sides (<prefix>_rhs_side),
 * with the inputs held: a step in which u
 * crosses +-sigma (or crosses and returns, judged on the cubic Hermite of u) is redone in
 * substeps that end at the crossings, located on the step's cubic Hermite interpolant of the
 * state (Illinois regula falsi). */

static void gs_u2(const gs_data *d, double t, const double *x, double *u, double *du)
{
    double y[GS_NY];
    GS_OUT_IN(t, x, d->w, d->p, y);
    *u = y[GS_Y_U];
    *du = y[GS_Y_U_DOT];
}

/* first s in (0, 1) where the cubic Hermite of u (values a, b, rates da, db per unit s) turns
   back beyond c although both ends lie on one side of it; 0 when it does not */
static double gs_dip(double a, double da, double b, double db, double c)
{
    const double B2 = 3.0 * (b - a) - 2.0 * da - db, B3 = da + db - 2.0 * (b - a);
    const double qa = 3.0 * B3, qb = 2.0 * B2, qc = da;
    double r[2];
    int nr = 0, k;
    if ((a - c) * (b - c) <= 0.0) return 0.0;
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

static void gs_hermite(const double *x0, const double *f0, const double *x1, const double *f1,
                       double h, double s, double *xs)
{
    const double s2 = s * s, s3 = s2 * s;
    const double h00 = 2.0 * s3 - 3.0 * s2 + 1.0, h10 = s3 - 2.0 * s2 + s;
    const double h01 = -2.0 * s3 + 3.0 * s2, h11 = s3 - s2;
    int i;
    for (i = 0; i < GS_NX; ++i)
        xs[i] = h00 * x0[i] + h10 * h * f0[i] + h01 * x1[i] + h11 * h * f1[i];
}

/* root of u - c on the interpolant, s in (0, shi); the bracket end past the crossing */
static double gs_event_root(const gs_data *d, double ta, double hs, const double *xa,
                            const double *fa, const double *xb, const double *fb, double ua,
                            double shi, double uhi, double c)
{
    double xs[GS_NX], lo = 0.0, hi = shi, glo = ua - c, ghi = uhi - c, du;
    int k, side = 0;
    for (k = 0; k < 100 && (hi - lo) * hs > 1e-13 * hs + 1e-300; ++k) {
        double s = (lo * ghi - hi * glo) / (ghi - glo), g;
        if (!(s > lo && s < hi)) s = 0.5 * (lo + hi);
        gs_hermite(xa, fa, xb, fb, hs, s, xs);
        gs_u2(d, ta + s * hs, xs, &g, &du);
        g -= c;
        if (g == 0.0) return s;
        if ((g < 0.0) == (glo < 0.0)) {
            lo = s; glo = g;
            if (side == -1) ghi *= 0.5;
            side = -1;
        } else {
            hi = s; ghi = g;
            if (side == +1) glo *= 0.5;
            side = +1;
        }
    }
    return hi;
}

/* one RK4 step from (t, d->x) to t + h, split at every crossing of +-sigma */
static int gs_rk4_events(gs_data *d, double t, double h)
{
    double xa[GS_NX], xb[GS_NX], fa[GS_NX], fb[GS_NX], xs[GS_NX];
    const double sig = d->p[GS_P_SIGMA], t1 = t + h;
    double ta = t, last_c = 0.0, c_ev = 0.0;
    int guard, side, have_last = 0;
    memcpy(xa, d->x, sizeof xa);
    for (guard = 0; guard < 16 && ta < t1; ++guard) {
        const double hs = t1 - ta;
        double ua, dua, ub, dub, s = 1.0;
        int found = 0;
        memcpy(d->x, xa, sizeof xa);
        if (!gs_rk4(d, ta, hs)) return 0;
        memcpy(xb, d->x, sizeof xb);
        gs_u2(d, ta, xa, &ua, &dua);
        GS_RHS_IN(ta, xa, d->w, d->p, fa);
        gs_u2(d, t1, xb, &ub, &dub);
        GS_RHS_IN(t1, xb, d->w, d->p, fb);
        for (side = 0; side < 2; ++side) {
            const double c = side == 0 ? sig : -sig;
            double shi = 1.0, uhi = ub, sr, du;
            if (!((ua - c) * (ub - c) < 0.0)) {
                shi = gs_dip(ua, hs * dua, ub, hs * dub, c);
                if (shi <= 0.0) continue;
                gs_hermite(xa, fa, xb, fb, hs, shi, xs);
                gs_u2(d, ta + shi * hs, xs, &uhi, &du);
                if (!((ua - c) * (uhi - c) < 0.0)) continue;
            }
            sr = gs_event_root(d, ta, hs, xa, fa, xb, fb, ua, shi, uhi, c);
            if (sr < s) { s = sr; c_ev = c; }
            found = 1;
        }
        if (!found) return 1;  /* d->x holds xb */
        if (!(have_last && c_ev == last_c && s * hs <= 1e-3 * h)) d->n_events++;
        if (s >= 1.0) return 1;
        memcpy(d->x, xa, sizeof xa);
        if (!gs_rk4(d, ta, s * hs)) return 0;
        memcpy(xa, d->x, sizeof xa);
        ta = ta + s * hs;
        last_c = c_ev;
        have_last = 1;
    }
    memcpy(d->x, xa, sizeof xa);
    if (ta < t1 && !gs_rk4(d, ta, t1 - ta)) return 0;
    return 1;
}

#endif
