/* main() around one RK4 loop, for profile_hot_loop.py (callgrind). RK4_LOOP names the loop
   (-DRK4_LOOP=gear4_rk4, or bench_rk4 of a C contender); the arguments are the number of
   steps, then the packed parameter vector. Integrates from rest with dt = PROF_DT and prints
   the steps done and two final states. A gearsym loop (-DGEARSYM_ABI) takes the C ABI's
   contact-statistics buffer too; it is given none (n_cs = 0, cs = NULL: the raw loop). */
#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#define MAX_NP 256
#ifndef PROF_DT
#define PROF_DT 0.01  /* the step (-DPROF_DT=1e-5 for gear6, whose axial modes need it) */
#endif
#ifndef PROF_NX
#define PROF_NX 8  /* states of the model (-DPROF_NX=12 for gear6) */
#endif

#ifdef GEARSYM_ABI
int64_t RK4_LOOP(double t0, double h, int64_t n_steps, int64_t every, double *x,
                 const double *p, double *out, int64_t n_cs, double *cs);
#define LOOP_ARGS(n) 0.0, PROF_DT, (n), (n), x, p, 0, 0, 0
#else
int64_t RK4_LOOP(double t0, double h, int64_t n_steps, int64_t every, double *x,
                 const double *p, double *out);
#define LOOP_ARGS(n) 0.0, PROF_DT, (n), (n), x, p, 0
#endif

int main(int argc, char **argv)
{
    static double p[MAX_NP];
    double x[PROF_NX] = {0};
    int64_t n, done;
    int i;
    if (argc < 2 || argc - 2 > MAX_NP) {
        fprintf(stderr, "usage: %s N_STEPS P0 P1 ...\n", argv[0]);
        return 2;
    }
    n = (int64_t)strtoll(argv[1], NULL, 10);
    for (i = 2; i < argc; ++i) p[i - 2] = strtod(argv[i], NULL);
    done = RK4_LOOP(LOOP_ARGS(n));
    printf("%" PRId64 " %.17g %.17g\n", done, x[0], x[PROF_NX - 1]);
    return 0;
}
