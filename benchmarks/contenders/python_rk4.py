"""Contender ``python``: pure-Python RK4 with a scalar ``math`` right-hand side written by hand.

An oracle: the gear4 equations transcribed by hand from ``lagrange.gear4().rhs``, independent
of gearsym's generated code (the SciPy contenders use the same right-hand side).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np

from gearsym.bench.config import DT, NX
from gearsym.bench.contender import BuildContext, Contender

Rhs = Callable[[float, Sequence[float]], list[float]]


def make_python_rhs(params: Mapping[str, float]) -> Rhs:
    """The gear4 right-hand side as plain Python with ``math`` (hand-written).

    Transcribed from ``lagrange.gear4().rhs``: with the mesh deflection
    ``u = r2 (cos β + sin β) θ2 + r3 (cos β − sin β) θ3 − e(t)``, the mesh force
    ``F = K_m(t) f(u) + C_m h(u) u̇`` (``f`` the backlash, ``h`` its gate), the shaft torques
    ``T_l = K_l (θ1 − θ2) + C_l (θ̇1 − θ̇2)``, ``T_h = K_h (θ4 − θ3) + C_h (θ̇4 − θ̇3)``::

        I1 θ̈1 = T_t(t) − T_l − D_t θ̇1
        (I2 + m2 r2²) θ̈2 = T_l − k2 r2² θ2 − c2 r2² θ̇2 − r2 (cos β + sin β) F
        (I3 + m3 r3²) θ̈3 = T_h − k3 r3² θ3 − c3 r3² θ̇3 − r3 (cos β − sin β) F
        I4 θ̈4 = T_m(t) − T_h − D_g θ̇4

    The parameters are bound once (as a careful author would: sin β, cos β and the effective
    inertias computed outside the function); everything else is evaluated at every call.

    Parameters
    ----------
    params
        parameter mapping by name (e.g. ``load_params("table1")``).

    Returns
    -------
    callable
        ``rhs(t, x) -> list`` of the 8 state derivatives.
    """
    g = {k: float(params[k]) for k in params}
    I1, I4 = g["I1"], g["I4"]
    r2, r3 = g["r2"], g["r3"]
    K_l, K_h, C_l, C_h = g["K_l"], g["K_h"], g["C_l"], g["C_h"]
    k2, k3, c2, c3 = g["k2"], g["k3"], g["c2"], g["c3"]
    C_m, D_t, D_g, sigma = g["C_m"], g["D_t"], g["D_g"], g["sigma"]
    K_m0, K_0, e_0 = g["K_m0"], g["K_0"], g["e_0"]
    T_1, T_0, T_m0, T_j, w_j = g["T_1"], g["T_0"], g["T_m0"], g["T_j"], g["w_j"]
    sb, cb = math.sin(g["beta"]), math.cos(g["beta"])
    a2 = r2 * (cb + sb)            # du/dθ2
    a3 = r3 * (cb - sb)            # du/dθ3
    M2 = g["I2"] + g["m2"] * r2 * r2
    M3 = g["I3"] + g["m3"] * r3 * r3
    w_m = 2.0 * math.pi * g["f_m"]
    w_e = 2.0 * math.pi * g["f_e"]
    w_i = 2.0 * math.pi * g["f_i"]
    sin, cos = math.sin, math.cos

    def rhs(t: float, x: Sequence[float]) -> list[float]:
        th1, th2, th3, th4, w1, w2, w3, w4 = x
        u = a2 * th2 + a3 * th3 - e_0 * sin(w_e * t)
        ud = a2 * w2 + a3 * w3 - e_0 * w_e * cos(w_e * t)
        if u > sigma:
            F = (K_m0 + K_0 * sin(w_m * t) ** 2) * (u - sigma) + C_m * ud
        elif u < -sigma:
            F = (K_m0 + K_0 * sin(w_m * t) ** 2) * (u + sigma) + C_m * ud
        elif sigma <= 0.0:  # no backlash: always in contact (u = 0 here, so f(u) = 0)
            F = C_m * ud
        else:
            F = 0.0
        T_l = K_l * (th1 - th2) + C_l * (w1 - w2)
        T_h = K_h * (th4 - th3) + C_h * (w4 - w3)
        T_t = T_1 + T_0 * sin(w_i * t)
        T_m = T_m0 + T_j * sin(w_j * t)
        return [w1, w2, w3, w4,
                (T_t - T_l - D_t * w1) / I1,
                (T_l - k2 * r2 * r2 * th2 - c2 * r2 * r2 * w2 - a2 * F) / M2,
                (T_h - k3 * r3 * r3 * th3 - c3 * r3 * r3 * w3 - a3 * F) / M3,
                (T_m - T_h - D_g * w4) / I4]

    return rhs


def python_rk4(rhs: Rhs, t0: float, h: float, n_steps: int, x: Sequence[float],
               every: int = 0) -> tuple[list[float], list[list[float]]]:
    """Classic RK4 in pure Python (lists of floats).

    Returns
    -------
    x, rows
        the final state and, if ``every > 0``, ``x0`` and every ``every``-th state.
    """
    x = list(x)
    rows = [list(x)] if every > 0 else []
    hh, h6 = 0.5 * h, h / 6.0
    for n in range(n_steps):
        t = t0 + n * h
        k1 = rhs(t, x)
        k2 = rhs(t + hh, [a + hh * b for a, b in zip(x, k1, strict=True)])
        k3 = rhs(t + hh, [a + hh * b for a, b in zip(x, k2, strict=True)])
        k4 = rhs(t + h, [a + h * b for a, b in zip(x, k3, strict=True)])
        x = [a + h6 * (b + 2.0 * c + 2.0 * d + e)
             for a, b, c, d, e in zip(x, k1, k2, k3, k4, strict=True)]
        if every > 0 and (n + 1) % every == 0:
            rows.append(x)
    return x, rows


def python_contender(params: Mapping[str, float]) -> Contender:
    rhs = make_python_rhs(params)
    x0 = [0.0] * NX

    def traj(n: int, every: int) -> np.ndarray:
        return np.array(python_rk4(rhs, 0.0, DT, n, x0, every)[1])

    return Contender("python", "pure Python RK4, scalar math RHS (by hand)",
                     lambda n: python_rk4(rhs, 0.0, DT, n, x0), traj,
                     setup_s={"derive": 0.0, "codegen": 0.0, "compile": 0.0},
                     note="RHS transcribed by hand from lagrange.gear4().rhs")


def build(ctx: BuildContext) -> Contender:
    return python_contender(ctx.params)
