"""Contender ``numpy``: RK4 on NumPy arrays, the right-hand side in matrix form, by hand."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping

import numpy as np

from gearsym.bench.config import DT, NX
from gearsym.bench.contender import BuildContext, Contender

ArrayRhs = Callable[[float, np.ndarray], np.ndarray]


def make_numpy_rhs(params: Mapping[str, float]) -> ArrayRhs:
    """The gear4 right-hand side in NumPy's matrix form (hand-written).

    ``M q̈ = T(t) − K q − C q̇ − a F(u, u̇)``, with diagonal ``M``, the shaft and bearing
    stiffness and damping matrices ``K``, ``C``, the mesh direction ``a = ∂u/∂q`` and the
    mesh force ``F`` as in :func:`python_rk4.make_python_rhs`.
    """
    g = {k: float(params[k]) for k in params}
    sb, cb = math.sin(g["beta"]), math.cos(g["beta"])
    r2, r3 = g["r2"], g["r3"]
    a = np.array([0.0, r2 * (cb + sb), r3 * (cb - sb), 0.0])
    minv = 1.0 / np.array([g["I1"], g["I2"] + g["m2"] * r2 ** 2, g["I3"] + g["m3"] * r3 ** 2,
                           g["I4"]])

    def shafts(kl: float, kh: float, d1: float, d2: float, d3: float, d4: float) -> np.ndarray:
        return np.array([[kl + d1, -kl, 0.0, 0.0],
                         [-kl, kl + d2, 0.0, 0.0],
                         [0.0, 0.0, kh + d3, -kh],
                         [0.0, 0.0, -kh, kh + d4]])

    K = shafts(g["K_l"], g["K_h"], 0.0, g["k2"] * r2 ** 2, g["k3"] * r3 ** 2, 0.0)
    C = shafts(g["C_l"], g["C_h"], g["D_t"], g["c2"] * r2 ** 2, g["c3"] * r3 ** 2, g["D_g"])
    w = 2.0 * np.pi * np.array([g["f_m"], g["f_e"], g["f_i"]])
    sigma, e_0, C_m = g["sigma"], g["e_0"], g["C_m"]
    K_m0, K_0 = g["K_m0"], g["K_0"]
    T_1, T_0, T_m0, T_j, w_j = g["T_1"], g["T_0"], g["T_m0"], g["T_j"], g["w_j"]

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        q, qd = x[:4], x[4:]
        s = np.sin(w * t)
        u = a @ q - e_0 * s[1]
        ud = a @ qd - e_0 * w[1] * np.cos(w[1] * t)
        f = np.where(u > sigma, u - sigma, np.where(u < -sigma, u + sigma, 0.0))
        # the damping gate: in contact, or no backlash at all (sigma = 0: no gap)
        F = (K_m0 + K_0 * s[0] ** 2) * f + C_m * ((abs(u) > sigma) or (sigma <= 0.0)) * ud
        load = np.array([T_1 + T_0 * s[2], 0.0, 0.0, T_m0 + T_j * np.sin(w_j * t)])
        return np.concatenate((qd, minv * (load - K @ q - C @ qd - a * F)))

    return rhs


def numpy_rk4(rhs: ArrayRhs, t0: float, h: float, n_steps: int, x: np.ndarray,
              every: int = 0) -> tuple[np.ndarray, list[np.ndarray]]:
    """Classic RK4 on NumPy arrays; returns the final state and the stored rows."""
    x = np.array(x, dtype=float)
    rows = [x.copy()] if every > 0 else []
    hh, h6 = 0.5 * h, h / 6.0
    for n in range(n_steps):
        t = t0 + n * h
        k1 = rhs(t, x)
        k2 = rhs(t + hh, x + hh * k1)
        k3 = rhs(t + hh, x + hh * k2)
        k4 = rhs(t + h, x + h * k3)
        x = x + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if every > 0 and (n + 1) % every == 0:
            rows.append(x)
    return x, rows


def numpy_contender(params: Mapping[str, float]) -> Contender:
    rhs = make_numpy_rhs(params)
    x0 = np.zeros(NX)

    def traj(n: int, every: int) -> np.ndarray:
        return np.array(numpy_rk4(rhs, 0.0, DT, n, x0, every)[1])

    return Contender("numpy", "NumPy-array RK4, matrix-form RHS (by hand)",
                     lambda n: numpy_rk4(rhs, 0.0, DT, n, x0), traj,
                     setup_s={"derive": 0.0, "codegen": 0.0, "compile": 0.0})


def build(ctx: BuildContext) -> Contender:
    return numpy_contender(ctx.params)
