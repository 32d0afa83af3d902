"""Per-call cost of gear4's right-hand side: gearsym's C vs a plain CSE-only SymPy C print.

One C program, one process: the SymPy print (``sympy.cse`` + ``sympy.ccode`` of the same
expressions, compiled with -O2) and gearsym's generated ``gear4.c`` (compiled with the
runtime's flags) are called alternately, 15 repeats of 200 000 calls each at varying (t, x);
medians reported. Three gearsym entry points: ``gear4_rhs`` (the simple call: prepares the
parameters and evaluates sin/cos on every call), ``gear4_phasors + gear4_excite +
gear4_rhs_prepared`` (parameters prepared once, excitations per call), and
``gear4_rhs_prepared`` alone (excitations fixed, the state-level work only).

    python benchmarks/rhs_per_call.py
"""

from __future__ import annotations

import subprocess
import tempfile
from pathlib import Path

import gearsym
from gearsym import _manifest, build
from gearsym.bench import sympy_c_rhs
from gearsym.derivation.spec import build_spec, lower
from gearsym.derivation.symbols import t as T

DRIVER = r"""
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
"""


def main() -> None:
    spec = build_spec("gear4")
    lo = lower(spec)
    src, _ = sympy_c_rhs(lo.rhs_plain, spec.states, spec.params, T)
    src = ("#define _XOPEN_SOURCE 700\n#include <math.h>\n"
           + src.replace("static void bench_rhs", "void sympy_rhs"))
    gen = _manifest.generated_dir()
    cc = build.compiler()
    fl = [f for f in build.flags(cc) if f not in ("-fPIC", "-shared")]
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "sympy_rhs.c").write_text(src)
        (d / "drv.c").write_text(DRIVER)
        objs = []
        for name, path, flags in (("sympy", d / "sympy_rhs.c", ["-std=c99", "-O2"]),
                                  ("gear4", gen / "gear4.c", fl),
                                  ("drv", d / "drv.c", ["-std=c99", "-O2", f"-I{gen}"])):
            o = d / f"{name}.o"
            subprocess.run([*cc, *flags, f"-I{gen}", "-c", str(path), "-o", str(o)], check=True)
            objs.append(str(o))
        exe = d / "drv"
        subprocess.run([*cc, *objs, "-o", str(exe), "-lm", "-fopenmp"], check=True)
        p = gearsym.load_model("gear4").pack(gearsym.load_params("table1"))
        out = subprocess.run([str(exe), *map(repr, p.tolist())], capture_output=True,
                             text=True, check=True).stdout.split()
    s, simple, exc, core = map(float, out[:4])
    print("| gear4 right-hand side, one call | median ns | vs SymPy C -O2 |")
    print("|---|---:|---:|")
    print(f"| plain CSE-only SymPy C print, -O2 | {s:.1f} | 1 |")
    print(f"| gearsym `gear4_rhs` (prepares parameters, sin/cos every call) | {simple:.1f} | "
          f"{s / simple:.2f}x |")
    print(f"| gearsym `gear4_phasors` + `gear4_excite` + `gear4_rhs_prepared` | {exc:.1f} | "
          f"{s / exc:.2f}x |")
    print(f"| gearsym `gear4_rhs_prepared` (state level only) | {core:.1f} | {s / core:.2f}x |")
    print(f"flags: SymPy -std=c99 -O2; gearsym {' '.join(fl)}")


if __name__ == "__main__":
    main()
