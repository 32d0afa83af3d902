"""Contender ``sympy-c``: a plain ``sympy.cse`` + ``sympy.ccode`` print of gear4's right-hand
side (no hoisting), compiled with ``-O2`` inside the C RK4 loop (``rk4_loop.c``).

The set-up probe (``gearsym.bench.setup_timing.setup_probe``) times :func:`sympy_c_rhs` in a
fresh interpreter and writes its output, ``sympy_rhs.c``, into the work directory.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from gearsym.bench.contender import BuildContext, Contender
from gearsym.bench.flops import sympy_op_counts

from .c_loop import c_loop_contender, compile_contender

FLAGS = ("-O2",)


def sympy_c_rhs(rhs_plain: Sequence[Any], states: Sequence[Any], params: Sequence[Any],
                t: Any) -> tuple[str, dict[str, int]]:
    """A plain CSE-only C print of ``rhs_plain``: ``sympy.cse`` then ``sympy.ccode``.

    Returns
    -------
    source, ops
        the C function ``static void bench_rhs(t, x, p, dx)`` and the operation counts of the
        CSE'd expressions (``sympy.count_ops``, visual, by kind).
    """
    import sympy as sp

    names = {s: sp.Symbol(f"x[{i}]") for i, s in enumerate(states)}
    names.update({s: sp.Symbol(f"p[{i}]") for i, s in enumerate(params)})
    names[t] = sp.Symbol("t")
    exprs = [sp.sympify(e).xreplace(names) for e in rhs_plain]
    reps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("c"))
    lines = ["static void bench_rhs(double t, const double *x, const double *p, double *dx)",
             "{"]
    for sym, e in reps:
        ctype = "int" if isinstance(e, sp.logic.boolalg.Boolean) else "double"
        lines.append(f"    const {ctype} {sym} = {sp.ccode(e, strict=True)};")
    for i, e in enumerate(reduced):
        lines.append(f"    dx[{i}] = {sp.ccode(e, strict=True)};")
    lines += ["    (void)t;", "}"]
    return "\n".join(lines) + "\n", sympy_op_counts([e for _, e in reps] + list(reduced))


def build(ctx: BuildContext) -> Contender:
    wall = compile_contender(ctx.work / "sympy_c.so", "sympy_rhs.c", FLAGS, include=[ctx.work])
    return c_loop_contender(
        "sympy-c", f"SymPy cse + ccode (no hoisting), {' '.join(FLAGS)}, C RK4 loop",
        ctx.work / "sympy_c.so", ctx.p,
        {"derive": ctx.probe["derive_s"], "codegen": ctx.probe["sympy_codegen_s"],
         "compile": wall}, "codegen includes lower() (backlash made concrete)")
