/* bench_rhs of the casadi-c contender (included by rk4_loop.c): calls the C that CasADi's
   CodeGenerator wrote for the hand-written SX function (bench_casadi.c, in the work
   directory). casadi_sx.py passes the sizes of the argument and work arrays as
   BENCH_CASADI_SZ_ARG, _RES, _IW, _W. */
#include "bench_casadi.c"

static void bench_rhs(double t, const double *x, const double *p, double *dx)
{
    const casadi_real *arg[BENCH_CASADI_SZ_ARG] = {&t, x, p};
    casadi_real *res[BENCH_CASADI_SZ_RES] = {dx};
    casadi_int iw[BENCH_CASADI_SZ_IW];
    casadi_real w[BENCH_CASADI_SZ_W];
    bench_casadi_rhs(arg, res, iw, w, 0);
}
