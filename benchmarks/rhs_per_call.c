/* The driver of rhs_per_call.py: calls sympy_rhs (rhs_per_call_sympy.c) and gearsym's gear4
   entry points alternately, 15 repeats of 200 000 calls each at varying (t, x), and prints the
   medians in ns per call of the four loops. The arguments are the packed parameter vector. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include "gear4.h"
void sympy_rhs(double t, const double *x, const double *p, double *dx);
static double now(void) { struct timespec a; clock_gettime(CLOCK_MONOTONIC, &a);
    return a.tv_sec + 1e-9 * a.tv_nsec; }
static int cmp(const void *a, const void *b) { double d = *(const double *)a - *(const double *)b;
    return (d > 0) - (d < 0); }
int main(int argc, char **argv) {
    double p[GEAR4_NP], x[GEAR4_NX], dx[GEAR4_NX], pp[GEAR4_NPP + 1], ph[GEAR4_NPH + 1],
        e[GEAR4_NE + 1], sink = 0.0, r[4][15];
    const long n = 200000;
    int i, k, rep;
    if (argc != GEAR4_NP + 1) return 2;
    for (i = 0; i < GEAR4_NP; ++i) p[i] = atof(argv[i + 1]);
    for (i = 0; i < GEAR4_NX; ++i) x[i] = 1e-3 * (i + 1);
    gear4_prepare(p, pp);
    gear4_phasors(0.3, pp, ph);
    gear4_excite(0.3, ph, pp, e);
    for (rep = 0; rep < 15; ++rep) {
        double t0;
        long j;
        t0 = now();
        for (j = 0; j < n; ++j) { x[1] = 1e-6 * j; sympy_rhs(1e-5 * j, x, p, dx); sink += dx[5]; }
        r[0][rep] = (now() - t0) / n * 1e9;
        t0 = now();
        for (j = 0; j < n; ++j) { x[1] = 1e-6 * j; gear4_rhs(1e-5 * j, x, p, dx); sink += dx[5]; }
        r[1][rep] = (now() - t0) / n * 1e9;
        t0 = now();
        for (j = 0; j < n; ++j) {
            x[1] = 1e-6 * j; gear4_phasors(1e-5 * j, pp, ph); gear4_excite(1e-5 * j, ph, pp, e);
            gear4_rhs_prepared(x, pp, e, dx); sink += dx[5]; }
        r[2][rep] = (now() - t0) / n * 1e9;
        t0 = now();
        for (j = 0; j < n; ++j) { x[1] = 1e-6 * j; gear4_rhs_prepared(x, pp, e, dx); sink += dx[5]; }
        r[3][rep] = (now() - t0) / n * 1e9;
    }
    for (k = 0; k < 4; ++k) qsort(r[k], 15, sizeof(double), cmp);
    printf("%.2f %.2f %.2f %.2f %g\n", r[0][7], r[1][7], r[2][7], r[3][7], sink);
    return 0;
}
