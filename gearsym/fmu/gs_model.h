/* gs_model.h — the model side of gearsym's FMU wrapper (included once, by fmi2.c): the
 * per-instance data, the model evaluated with its inputs, the contact state, and the RK4
 * steps of Co-Simulation (the generated loops <prefix>_rk4_in and, event-accurate,
 * <prefix>_rk4_events_in, with the inputs held). Part of gearsym; copied verbatim into every FMU's sources/.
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

/* every input a constant source, its value in d->w: the inputs held over the step */
static void gs_held_sources(int64_t *src)
{
    int k;
    for (k = 0; k < GS_NSRC; k++) src[k] = 0;
    for (k = 0; k < GS_NW; k++) {
        src[3 * k] = GS_SRC_CONST;
        src[3 * k + 1] = k;
    }
}

/* n classic RK4 steps of length h by the generated loop <prefix>_rk4_in, the inputs held;
   returns the steps completed (fewer: the state became non-finite) */
static long long gs_rk4_n(gs_data *d, double t, double h, long long n)
{
    int64_t src[GS_NSRC];
    gs_held_sources(src);
    return (long long)GS_RK4_IN(t, h, (int64_t)n, (int64_t)n, d->x, d->p, src, d->w, NULL,
                                NULL, 0, NULL);
}

/* n event-located RK4 steps of length h by the generated <prefix>_rk4_events_in, the inputs
   held: gearsym's rk4-events with the inputs constant over the step (one-sided right-hand
   sides, each step that leaves its side split at the crossings of +-sigma, landed on by
   Newton's method), the crossings added to d->n_events; returns the steps completed */
static long long gs_rk4_events_n(gs_data *d, double t, double h, long long n)
{
    int64_t src[GS_NSRC], nev = 0, done;
    gs_held_sources(src);
    done = GS_RK4_EVENTS_IN(t, h, (int64_t)n, (int64_t)n, d->x, d->p, src, d->w, NULL, NULL,
                            &nev, 0, NULL);
    d->n_events += (long long)nev;
    return (long long)done;
}

#endif
