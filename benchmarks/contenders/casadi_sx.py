"""Contenders ``casadi-c`` and ``casadi-py``: the gear4 equations written by hand as a CasADi SX
function; its C from ``casadi.CodeGenerator`` compiled with ``-O3`` inside the C RK4 loop
(``rk4_loop.c`` around ``casadi_rhs.c``), and the same function interpreted from Python.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gearsym.bench.config import DT, NX
from gearsym.bench.contender import BuildContext, Contender
from gearsym.bench.flops import casadi_op_counts

from .c_loop import c_loop_contender, compile_contender

FLAGS = ("-O3",)


def casadi_rhs_function(param_names: Sequence[str]) -> Any:
    """The hand-written gear4 equations as a CasADi SX ``Function`` ``rhs(t, x[8], p[np])``.

    ``p`` follows ``param_names`` (the manifest order, so that the function takes gearsym's
    packed parameter vector). Nothing is hoisted: what a CasADi user writes.
    """
    import casadi as ca

    t = ca.SX.sym("t")
    x = ca.SX.sym("x", NX)
    p = ca.SX.sym("p", len(param_names))
    P = {n: p[i] for i, n in enumerate(param_names)}
    sb, cb = ca.sin(P["beta"]), ca.cos(P["beta"])
    a2 = P["r2"] * (cb + sb)
    a3 = P["r3"] * (cb - sb)
    u = a2 * x[1] + a3 * x[2] - P["e_0"] * ca.sin(2 * ca.pi * P["f_e"] * t)
    ud = a2 * x[5] + a3 * x[6] - P["e_0"] * 2 * ca.pi * P["f_e"] * ca.cos(2 * ca.pi * P["f_e"] * t)
    K_m = P["K_m0"] + P["K_0"] * ca.sin(2 * ca.pi * P["f_m"] * t) ** 2
    sig = P["sigma"]
    f = ca.if_else(u > sig, u - sig, ca.if_else(u < -sig, u + sig, 0))
    # the damping gate: in contact, or no backlash at all (sigma = 0: no gap)
    gate = ca.if_else(ca.logic_or(ca.logic_or(u > sig, u < -sig), sig <= 0), 1, 0)
    F = K_m * f + P["C_m"] * gate * ud
    T_l = P["K_l"] * (x[0] - x[1]) + P["C_l"] * (x[4] - x[5])
    T_h = P["K_h"] * (x[3] - x[2]) + P["C_h"] * (x[7] - x[6])
    T_t = P["T_1"] + P["T_0"] * ca.sin(2 * ca.pi * P["f_i"] * t)
    T_m = P["T_m0"] + P["T_j"] * ca.sin(P["w_j"] * t)
    M2 = P["I2"] + P["m2"] * P["r2"] ** 2
    M3 = P["I3"] + P["m3"] * P["r3"] ** 2
    acc = [(T_t - T_l - P["D_t"] * x[4]) / P["I1"],
           (T_l - P["k2"] * P["r2"] ** 2 * x[1] - P["c2"] * P["r2"] ** 2 * x[5] - a2 * F) / M2,
           (T_h - P["k3"] * P["r3"] ** 2 * x[2] - P["c3"] * P["r3"] ** 2 * x[6] - a3 * F) / M3,
           (T_m - T_h - P["D_g"] * x[7]) / P["I4"]]
    return ca.Function("bench_casadi_rhs", [t, x, p], [ca.vertcat(x[4:], *acc)])


def casadi_py_rk4(fn: Any, t0: float, h: float, n_steps: int, x: np.ndarray, p: np.ndarray,
                  every: int = 0) -> tuple[Any, list[np.ndarray]]:
    """RK4 in Python with CasADi's interpreted function (DM arithmetic)."""
    import casadi as ca

    xd, pd = ca.DM(x), ca.DM(p)
    rows = [np.asarray(xd).ravel()] if every > 0 else []
    hh, h6 = 0.5 * h, h / 6.0
    for n in range(n_steps):
        t = t0 + n * h
        k1 = fn(t, xd, pd)
        k2 = fn(t + hh, xd + hh * k1, pd)
        k3 = fn(t + hh, xd + hh * k2, pd)
        k4 = fn(t + h, xd + h * k3, pd)
        xd = xd + h6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if every > 0 and (n + 1) % every == 0:
            rows.append(np.asarray(xd).ravel())
    return xd, rows


def casadi_codegen(fn: Any, workdir: Path) -> list[str]:
    """Write ``bench_casadi.c`` (CasADi's ``CodeGenerator``) for ``fn`` into ``workdir``.

    Returns
    -------
    list of str
        the defines ``casadi_rhs.c`` needs (sizes of the argument and work arrays).
    """
    import casadi as ca

    if fn.name() != "bench_casadi_rhs":
        raise ValueError(f"casadi_rhs.c calls bench_casadi_rhs, not {fn.name()}")
    cg = ca.CodeGenerator("bench_casadi.c", {"with_header": False})
    cg.add(fn)
    cg.generate(str(workdir) + os.sep)
    return [f"BENCH_CASADI_SZ_ARG={max(fn.sz_arg(), 3)}",
            f"BENCH_CASADI_SZ_RES={max(fn.sz_res(), 1)}",
            f"BENCH_CASADI_SZ_IW={max(fn.sz_iw(), 1)}",
            f"BENCH_CASADI_SZ_W={max(fn.sz_w(), 1)}"]


def compile_c(fn: Any, workdir: Path) -> tuple[Path, float, float]:
    """``fn`` as C in the RK4 loop, compiled into ``workdir/casadi_c.so``.

    Returns
    -------
    library, codegen_s, compile_s
    """
    t0 = time.perf_counter()
    defines = casadi_codegen(fn, workdir)
    cg = time.perf_counter() - t0
    lib = workdir / "casadi_c.so"
    wall = compile_contender(lib, "casadi_rhs.c", FLAGS, include=[workdir], defines=defines)
    return lib, cg, wall


def casadi_py_contender(fn: Any, p: np.ndarray, setup_s: dict[str, float]) -> Contender:
    """The CasADi function ``fn`` interpreted, in a Python RK4 loop."""
    x0 = np.zeros(NX)

    def traj(n: int, every: int) -> np.ndarray:
        return np.array(casadi_py_rk4(fn, 0.0, DT, n, x0, p, every)[1])

    return Contender("casadi-py", "CasADi Function (interpreted) in a Python RK4 loop",
                     lambda n: casadi_py_rk4(fn, 0.0, DT, n, x0, p), traj, setup_s=setup_s)


def _function(ctx: BuildContext) -> tuple[Any, float]:
    """The SX function, built once per run (its build time is the contenders' "derive")."""
    if "casadi" not in ctx.shared:
        t0 = time.perf_counter()
        fn = casadi_rhs_function(ctx.model.param_names)
        ctx.shared["casadi"] = (fn, time.perf_counter() - t0)
        ctx.op_counts["casadi-c"] = casadi_op_counts(fn)
    return ctx.shared["casadi"]


def build_c(ctx: BuildContext) -> Contender:
    fn, built = _function(ctx)
    lib, cg, wall = compile_c(fn, ctx.work)
    return c_loop_contender(
        "casadi-c", f"CasADi CodeGenerator C, {' '.join(FLAGS)}, C RK4 loop", lib, ctx.p,
        {"derive": built, "codegen": cg, "compile": wall},
        "derive = building the hand-written SX graph")


def build_py(ctx: BuildContext) -> Contender:
    fn, built = _function(ctx)
    return casadi_py_contender(fn, ctx.p, {"derive": built, "codegen": 0.0, "compile": 0.0})
