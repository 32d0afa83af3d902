"""Exact Jacobians of the model's outputs (CasADi algorithmic differentiation of ``out``)."""

from __future__ import annotations

import weakref
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ..model import Model

_OUT_JAC: weakref.WeakKeyDictionary[Any, Any] = weakref.WeakKeyDictionary()


def output_jacobian_function(model: Model) -> Any:
    """CasADi function ``(t, x, p) -> (y, ∂y/∂x, ∂y/∂p)`` of the model's outputs.

    Built once per model from ``model.casadi_functions()["out"]`` with ``casadi.jacobian`` on
    symbolic inputs (algorithmic differentiation: exact, no finite differences).
    """
    f = _OUT_JAC.get(model)
    if f is None:
        import casadi as ca

        out = model.casadi_functions()["out"]
        t = ca.SX.sym("t")
        x = ca.SX.sym("x", model.nx)
        p = ca.SX.sym("p", model.np)
        y = out(t, x, p)
        f = ca.Function("out_jac", [t, x, p], [y, ca.jacobian(y, x), ca.jacobian(y, p)],
                        ["t", "x", "p"], ["y", "dy_dx", "dy_dp"])
        _OUT_JAC[model] = f
    return f


def _out_jac(model: Model, t: float, x: np.ndarray, p: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    y, jx, jp = output_jacobian_function(model)(t, x, p)
    return (np.asarray(y, dtype=float).ravel(), np.asarray(jx, dtype=float),
            np.asarray(jp, dtype=float))


_OUT_JAC_W: weakref.WeakKeyDictionary[Any, Any] = weakref.WeakKeyDictionary()


def _out_jac_w(model: Model, t: float, x: np.ndarray, w: np.ndarray,
               p: np.ndarray) -> np.ndarray:
    """∂y/∂w of the outputs with inputs (CasADi ``out_in``, algorithmic differentiation)."""
    f = _OUT_JAC_W.get(model)
    if f is None:
        import casadi as ca

        out = model.casadi_functions()["out_in"]
        ts, xs = ca.SX.sym("t"), ca.SX.sym("x", model.nx)
        ws, ps = ca.SX.sym("w", model.nw), ca.SX.sym("p", model.np)
        f = ca.Function("out_jac_w", [ts, xs, ws, ps], [ca.jacobian(out(ts, xs, ws, ps), ws)])
        _OUT_JAC_W[model] = f
    return np.asarray(f(t, x, w, p), dtype=float)
