"""Contender ``numba``: a hand-written right-hand side and RK4 loop compiled by numba's ``@njit``.

Skipped, with a message, when numba is not installed (``pip install -e '.[bench]'``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from gearsym.bench.config import DT, NX
from gearsym.bench.contender import BuildContext, Contender, ContenderUnavailable


def numba_constants(params: Mapping[str, float]) -> np.ndarray:
    """The constants vector of the hand-written numba kernel (derived once from ``params``)."""
    g = {k: float(params[k]) for k in params}
    sb, cb = math.sin(g["beta"]), math.cos(g["beta"])
    r2, r3 = g["r2"], g["r3"]
    return np.array([
        g["I1"], g["I2"] + g["m2"] * r2 * r2, g["I3"] + g["m3"] * r3 * r3, g["I4"],
        r2 * (cb + sb), r3 * (cb - sb),
        g["K_l"], g["K_h"], g["C_l"], g["C_h"],
        g["k2"] * r2 * r2, g["k3"] * r3 * r3, g["c2"] * r2 * r2, g["c3"] * r3 * r3,
        g["C_m"], g["D_t"], g["D_g"], g["sigma"], g["K_m0"], g["K_0"], g["e_0"],
        2 * math.pi * g["f_m"], 2 * math.pi * g["f_e"], 2 * math.pi * g["f_i"],
        g["T_1"], g["T_0"], g["T_m0"], g["T_j"], g["w_j"]])


def numba_kernel() -> Callable[..., Any]:
    """``rk4(t0, h, n_steps, every, x, c, out) -> None`` compiled by numba (lazily, on first call).

    Raises
    ------
    ImportError
        numba is not installed.
    """
    import numba

    @numba.njit(cache=False, fastmath=False)
    def rhs(t: float, x: np.ndarray, c: np.ndarray, dx: np.ndarray) -> None:  # pragma: no cover
        I1, M2, M3, I4, a2, a3 = c[0], c[1], c[2], c[3], c[4], c[5]
        K_l, K_h, C_l, C_h, kb2, kb3, cb2, cb3 = c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13]
        C_m, D_t, D_g, sigma, K_m0, K_0, e_0 = c[14], c[15], c[16], c[17], c[18], c[19], c[20]
        w_m, w_e, w_i, T_1, T_0, T_m0, T_j, w_j = (c[21], c[22], c[23], c[24], c[25], c[26],
                                                  c[27], c[28])
        u = a2 * x[1] + a3 * x[2] - e_0 * math.sin(w_e * t)
        ud = a2 * x[5] + a3 * x[6] - e_0 * w_e * math.cos(w_e * t)
        F = 0.0
        if u > sigma:
            s = math.sin(w_m * t)
            F = (K_m0 + K_0 * s * s) * (u - sigma) + C_m * ud
        elif u < -sigma:
            s = math.sin(w_m * t)
            F = (K_m0 + K_0 * s * s) * (u + sigma) + C_m * ud
        elif sigma <= 0.0:  # no backlash: always in contact (u = 0 here, so f(u) = 0)
            F = C_m * ud
        T_l = K_l * (x[0] - x[1]) + C_l * (x[4] - x[5])
        T_h = K_h * (x[3] - x[2]) + C_h * (x[7] - x[6])
        dx[0] = x[4]
        dx[1] = x[5]
        dx[2] = x[6]
        dx[3] = x[7]
        dx[4] = (T_1 + T_0 * math.sin(w_i * t) - T_l - D_t * x[4]) / I1
        dx[5] = (T_l - kb2 * x[1] - cb2 * x[5] - a2 * F) / M2
        dx[6] = (T_h - kb3 * x[2] - cb3 * x[6] - a3 * F) / M3
        dx[7] = (T_m0 + T_j * math.sin(w_j * t) - T_h - D_g * x[7]) / I4

    @numba.njit(cache=False, fastmath=False)
    def rk4(t0: float, h: float, n_steps: int, every: int, x: np.ndarray, c: np.ndarray,
            out: np.ndarray) -> None:  # pragma: no cover - compiled
        n = x.shape[0]
        k1 = np.empty(n)
        k2 = np.empty(n)
        k3 = np.empty(n)
        k4 = np.empty(n)
        xs = np.empty(n)
        hh = 0.5 * h
        h6 = h / 6.0
        row = 1
        if every > 0:
            out[0, :] = x
        for s in range(n_steps):
            t = t0 + s * h
            rhs(t, x, c, k1)
            for i in range(n):
                xs[i] = x[i] + hh * k1[i]
            rhs(t + hh, xs, c, k2)
            for i in range(n):
                xs[i] = x[i] + hh * k2[i]
            rhs(t + hh, xs, c, k3)
            for i in range(n):
                xs[i] = x[i] + h * k3[i]
            rhs(t + h, xs, c, k4)
            for i in range(n):
                x[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if every > 0 and (s + 1) % every == 0:
                out[row, :] = x
                row += 1

    return rk4


def numba_contender(params: Mapping[str, float]) -> Contender:
    """The numba contender (JIT-compiled here). Raises ImportError when numba is absent."""
    kernel = numba_kernel()
    c = numba_constants(params)
    empty = np.empty((1, NX))
    t0 = time.perf_counter()
    kernel(0.0, DT, 1, 0, np.zeros(NX), c, empty)   # JIT compilation
    jit = time.perf_counter() - t0

    def run(n: int) -> None:
        kernel(0.0, DT, n, 0, np.zeros(NX), c, empty)

    def traj(n: int, every: int) -> np.ndarray:
        out = np.empty((n // every + 1, NX))
        kernel(0.0, DT, n, every, np.zeros(NX), c, out)
        return out

    return Contender("numba", "numba @njit RHS and RK4 loop (by hand)", run, traj,
                     setup_s={"derive": 0.0, "codegen": 0.0, "compile": jit},
                     note="compile = JIT of the first call")


def build(ctx: BuildContext) -> Contender:
    try:
        return numba_contender(ctx.params)
    except ImportError as err:
        raise ContenderUnavailable(f"numba is not installed ({err})") from err
