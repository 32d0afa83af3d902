/* The plain SymPy print for rhs_per_call.py, as an external function sympy_rhs (its own
   translation unit, compiled with -O2, so that it is not inlined into the driver).
   sympy_rhs.c (static void bench_rhs, from contenders/sympy_c.py) is in the work directory. */
#define _XOPEN_SOURCE 700
#include <math.h>

#include "sympy_rhs.c"

void sympy_rhs(double t, const double *x, const double *p, double *dx);

void sympy_rhs(double t, const double *x, const double *p, double *dx)
{
    bench_rhs(t, x, p, dx);
}
