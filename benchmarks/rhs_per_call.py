"""Per-call cost of gear4's right-hand side: gearsym's C vs a plain CSE-only SymPy C print.

One C program (``rhs_per_call.c``), one process: the SymPy print (``sympy.cse`` + ``sympy.ccode`` of the same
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

from contenders.sympy_c import sympy_c_rhs

import gearsym
from gearsym import _manifest, build
from gearsym.derivation.spec import build_spec, lower
from gearsym.derivation.symbols import t as T

HERE = Path(__file__).parent


def main() -> None:
    spec = build_spec("gear4")
    lo = lower(spec)
    src, _ = sympy_c_rhs(lo.rhs_plain, spec.states, spec.params, T)
    gen = _manifest.generated_dir()
    cc = build.compiler()
    fl = [f for f in build.flags(cc) if f not in ("-fPIC", "-shared")]
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "sympy_rhs.c").write_text(src)
        objs = []
        for name, path, flags in (("sympy", HERE / "rhs_per_call_sympy.c",
                                   ["-std=c99", "-O2", f"-I{d}"]),
                                  ("gear4", gen / "gear4.c", fl),
                                  ("drv", HERE / "rhs_per_call.c", ["-std=c99", "-O2", f"-I{gen}"])):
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
