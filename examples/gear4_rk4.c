/* gear4_rk4.c -- integrate the gear4 drivetrain model with the generated RK4, in plain C.
 *
 * Needs only generated/gear4.c, generated/gear4.h and the C standard library (no Python,
 * no CasADi, no OpenMP). Build and run from this directory:
 *
 *     cc -std=c99 -O2 -I../generated gear4_rk4.c ../generated/gear4.c -lm -o gear4_rk4
 *     ./gear4_rk4 [t_end [dt [every]]] > gear4.csv
 *
 * (or `make` / `make run`). Defaults: t_end = 20 s, dt = 1e-3 s, every = 10; t_end must be a
 * whole number of steps of dt (t_end = 1, dt = 0.3 is refused, not cut short at 0.9 s).
 * Output: CSV on stdout, header "t,theta1,...,theta4_dot" (the state names of gear4.h), then
 * the initial state and the state after every `every` steps (and at t_end). Exit status 1
 * with a message on stderr if the state becomes non-finite (dt too large), 2 on bad usage.
 * Every count of the generated ABI is an int64_t (<stdint.h>); GEAR4_ABI_VERSION is checked
 * against the library's gear4_abi_version().
 *
 * The model: gearsym's gear4 variant, Lagrange's equations of the single-mesh helical gear
 * drivetrain of Arreyndip, Dikande & Joseph, Math. Comput. Appl. 23(1):12 (2018) with the
 * no-slip constraint; states and parameters are documented in gear4.h. SI units throughout.
 */
#include <inttypes.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "gear4.h"

/* Table 1 of the paper (Figs. 5 and 6), completed where the paper gives no value by the
 * assumptions documented in gearsym's parameter set `table1` (`gearsym params table1`).
 * Every parameter is set by its GEAR4_P_* index, never by position. */
static void table1_parameters(double p[GEAR4_NP])
{
    int i;
    for (i = 0; i < GEAR4_NP; ++i) p[i] = NAN; /* anything left unset is caught below */

    p[GEAR4_P_I1] = 0.09;        /* turbine inertia [kg m^2]              Table 1 */
    p[GEAR4_P_I2] = 0.09;        /* gear wheel 1 inertia [kg m^2]         Table 1 */
    p[GEAR4_P_I3] = 0.09;        /* gear wheel 2 inertia [kg m^2]         Table 1 */
    p[GEAR4_P_I4] = 0.09;        /* generator inertia [kg m^2]            Table 1 */
    p[GEAR4_P_m2] = 2.0;         /* gear wheel 1 mass [kg]                Table 1 */
    p[GEAR4_P_m3] = 2.0;         /* gear wheel 2 mass [kg]                Table 1 */
    p[GEAR4_P_r2] = 1.0;         /* gear wheel 1 base radius [m]          Table 1 */
    p[GEAR4_P_r3] = 0.2;         /* gear wheel 2 base radius [m]          Table 1 */
    p[GEAR4_P_beta] = 0.5235987755982988; /* helix angle pi/6 [rad]       Table 1 */
    p[GEAR4_P_K_l] = 1.0;        /* low-speed shaft stiffness [N m/rad]   Table 1 */
    p[GEAR4_P_K_h] = 0.01;       /* high-speed shaft stiffness [N m/rad]  Table 1 */
    p[GEAR4_P_k2] = 0.005;       /* bearing 1 axial stiffness [N/m]       Table 1 */
    p[GEAR4_P_k3] = 0.005;       /* bearing 2 axial stiffness [N/m]       Table 1 */
    p[GEAR4_P_C_l] = 0.05;       /* low-speed shaft damping [N m s/rad]   Table 1 */
    p[GEAR4_P_C_h] = 0.009;      /* high-speed shaft damping [N m s/rad]  Table 1 */
    p[GEAR4_P_c2] = 0.01;        /* bearing 1 axial damping [N s/m]       Table 1 */
    p[GEAR4_P_c3] = 0.01;        /* bearing 2 axial damping [N s/m]       Table 1 */
    p[GEAR4_P_C_m] = 0.001;      /* mesh damping [N s/m]                  Table 1 */
    p[GEAR4_P_D_t] = 0.01;       /* turbine damping [N m s/rad]           Table 1 */
    p[GEAR4_P_D_g] = 0.009;      /* generator damping [N m s/rad]         Table 1 (D_r) */
    p[GEAR4_P_sigma] = 1.0e-3;   /* half backlash [m]                     assumed */
    p[GEAR4_P_K_m0] = 1.0e4;     /* mean mesh stiffness [N/m]             assumed */
    p[GEAR4_P_K_0] = 2.0e3;      /* mesh stiffness fluctuation [N/m]      assumed (20 % of K_m0) */
    p[GEAR4_P_f_m] = 0.5;        /* mesh frequency [Hz]                   Table 1 */
    p[GEAR4_P_e_0] = 1.0e-4;     /* transmission error amplitude [m]      assumed (10 % of sigma) */
    p[GEAR4_P_f_e] = 0.5;        /* transmission error frequency [Hz]     assumed (= f_m) */
    p[GEAR4_P_T_1] = 50.0;       /* mean turbine torque [N m]             Table 1 */
    p[GEAR4_P_T_0] = 5.0;        /* gust torque amplitude [N m]           assumed (10 % of T_1) */
    p[GEAR4_P_f_i] = 0.2;        /* gust frequency [Hz]                   Table 1 */
    p[GEAR4_P_T_m0] = 5.0;       /* mean generator torque [N m]           Table 1 */
    p[GEAR4_P_T_j] = 0.5;        /* back-EMF torque ripple [N m]          assumed (10 % of T_m0) */
    p[GEAR4_P_w_j] = 1.0;        /* back-EMF angular frequency [rad/s]    assumed */
}

static void print_row(double t, const double x[GEAR4_NX])
{
    int i;
    printf("%.17g", t);
    for (i = 0; i < GEAR4_NX; ++i) printf(",%.17g", x[i]);
    printf("\n");
}

int main(int argc, char **argv)
{
    double p[GEAR4_NP];
    double x[GEAR4_NX] = {0.0}; /* start at rest: every angle and rate zero */
    double t_end = 20.0, dt = 1e-3;
    double span;
    int64_t every = 10, n_steps, n;
    int i, bad = argc > 4;
    char *end = NULL;

    /* a number must be the whole argument ("abc" or "2x" is an error, not 0) */
    if (argc > 1) { t_end = strtod(argv[1], &end); bad |= end == argv[1] || *end != '\0'; }
    if (argc > 2) { dt = strtod(argv[2], &end); bad |= end == argv[2] || *end != '\0'; }
    if (argc > 3) { every = strtoll(argv[3], &end, 10); bad |= end == argv[3] || *end != '\0'; }
    if (bad || !(t_end >= 0.0) || !(dt > 0.0) || every < 1) {
        fprintf(stderr, "usage: %s [t_end [dt [every]]]  (t_end >= 0, dt > 0, every >= 1)\n",
                argv[0]);
        return 2;
    }
    table1_parameters(p);
    for (i = 0; i < GEAR4_NP; ++i) {
        if (isnan(p[i])) {
            fprintf(stderr, "parameter %s is not set\n", gear4_param_names[i]);
            return 2;
        }
    }
    /* t_end must be a whole number of steps: n_steps * dt == t_end up to rounding */
    span = t_end / dt;
    if (!(span < 1e15)) {
        fprintf(stderr, "t_end / dt = %g steps is too many\n", span);
        return 2;
    }
    n_steps = (int64_t)(span + 0.5);
    if (fabs(span - (double)n_steps) > 1e-9 * (span > 1.0 ? span : 1.0)) {
        fprintf(stderr, "t_end = %g s is not a whole number of steps of dt = %g s "
                "(%.6g steps)\n", t_end, dt, span);
        return 2;
    }
    if (gear4_abi_version() != GEAR4_ABI_VERSION) {
        fprintf(stderr, "gear4.c has ABI version %" PRId64 ", gear4.h %d: rebuild both\n",
                gear4_abi_version(), GEAR4_ABI_VERSION);
        return 2;
    }

    printf("t");
    for (i = 0; i < GEAR4_NX; ++i) printf(",%s", gear4_state_names[i]);
    printf("\n");
    print_row(0.0, x);
    /* gear4_rk4 integrates `chunk` steps in place (x is in/out); with out = NULL it stores
     * nothing (and with n_cs = 0, cs = NULL it accumulates no contact statistics), so the
     * trajectory streams out one row per chunk with no buffer to allocate */
    for (n = 0; n < n_steps; n += every) {
        const int64_t chunk = (n_steps - n < every) ? n_steps - n : every;
        const int64_t done = gear4_rk4((double)n * dt, dt, chunk, chunk, x, p, NULL, 0, NULL);
        if (done < chunk) {
            fprintf(stderr, "state became non-finite at t = %g s (step %" PRId64 "): "
                    "dt too large?\n", (double)(n + done + 1) * dt, n + done + 1);
            return 1;
        }
        print_row((double)(n + chunk) * dt, x);
    }
    return 0;
}
