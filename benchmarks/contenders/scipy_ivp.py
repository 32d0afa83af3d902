"""Contenders ``scipy-rk45`` and ``scipy-dop853``: ``solve_ivp`` with the pure-Python RHS.

Adaptive methods (rtol 1e-8, atol 1e-10) over the same time span as the RK4 contenders; their
cost is reported per RK4-step equivalent, with the number of evaluations.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from gearsym.bench.config import DT, NX
from gearsym.bench.contender import BuildContext, Contender

from .python_rk4 import make_python_rhs

SCIPY_RTOL = 1e-8
SCIPY_ATOL = 1e-10


def scipy_contender(method: str, params: Mapping[str, float]) -> Contender:
    """``solve_ivp`` with ``method`` (``RK45`` or ``DOP853``) on the pure-Python RHS."""
    from scipy.integrate import solve_ivp

    rhs = make_python_rhs(params)
    stats: dict[str, Any] = {}

    def solve(n: int, t_eval: np.ndarray | None) -> Any:
        r = solve_ivp(rhs, (0.0, n * DT), np.zeros(NX), method=method, rtol=SCIPY_RTOL,
                      atol=SCIPY_ATOL, t_eval=t_eval)
        stats.update({"nfev": int(r.nfev), "span_s": n * DT, "success": bool(r.success)})
        return r

    def traj(n: int, every: int) -> np.ndarray:
        return solve(n, DT * every * np.arange(n // every + 1)).y.T

    name = {"RK45": "rk45", "DOP853": "dop853"}[method]
    c = Contender(f"scipy-{name}", f"SciPy solve_ivp {method} (rtol {SCIPY_RTOL:g}), "
                  "Python RHS", lambda n: solve(n, None), traj, kind="adaptive",
                  setup_s={"derive": 0.0, "codegen": 0.0, "compile": 0.0},
                  note="ns per RK4-step equivalent of the span (wall / (span / dt))")
    c.stats = stats
    return c


def build_rk45(ctx: BuildContext) -> Contender:
    return scipy_contender("RK45", ctx.params)


def build_dop853(ctx: BuildContext) -> Contender:
    return scipy_contender("DOP853", ctx.params)
