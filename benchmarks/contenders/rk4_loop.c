/* The RK4 loop shared by the C contenders of `gearsym bench` (c_loop.py compiles it).

   The contender's right-hand side
       static void bench_rhs(double t, const double *x, const double *p, double *dx);
   comes from the file named by the macro BENCH_RHS (-DBENCH_RHS='"sympy_rhs.c"'), included
   into this translation unit so that the compiler may inline it, as gearsym's own loop does.
   bench_rk4 integrates n_steps classic RK4 steps of size h from t0, x in place; with out
   non-null it stores x0 and every `every`-th state (rows of BENCH_NX). Returns n_steps. */
#include <math.h>
#include <stdint.h>
#include <string.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define BENCH_NX 8

#include BENCH_RHS

int64_t bench_rk4(double t0, double h, int64_t n_steps, int64_t every, double *x,
                  const double *p, double *out)
{
    double k1[BENCH_NX], k2[BENCH_NX], k3[BENCH_NX], k4[BENCH_NX], xs[BENCH_NX];
    const double hh = 0.5 * h, h6 = h / 6.0;
    int64_t n, row = 1;
    int i;
    if (every < 1) every = 1;
    if (out) memcpy(out, x, sizeof(double) * BENCH_NX);
    for (n = 0; n < n_steps; ++n) {
        const double t = t0 + (double)n * h;
        bench_rhs(t, x, p, k1);
        for (i = 0; i < BENCH_NX; ++i) xs[i] = x[i] + hh * k1[i];
        bench_rhs(t + hh, xs, p, k2);
        for (i = 0; i < BENCH_NX; ++i) xs[i] = x[i] + hh * k2[i];
        bench_rhs(t + hh, xs, p, k3);
        for (i = 0; i < BENCH_NX; ++i) xs[i] = x[i] + h * k3[i];
        bench_rhs(t + h, xs, p, k4);
        for (i = 0; i < BENCH_NX; ++i)
            x[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        if (out && (n + 1) % every == 0) {
            memcpy(out + row * BENCH_NX, x, sizeof(double) * BENCH_NX);
            ++row;
        }
    }
    return n_steps;
}
