"""The printed equations: eqs. (1)–(20) symbol for symbol (eq. 7 with the printed ``x1, x2``;
eqs. 12–15 with ``x2, x3``), the coefficient definitions under eq. (19), and helpers that read
printed equations (time derivative, the acceleration on the left, eq. 7's coordinates, the two
readings of ``f'(u)``)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import sympy as sp

from .. import backlash as bl
from ..symbols import COORDS6, P, t
from .notation import COEF, K_m, S, T_m, T_t, e_i, fp, omega, r1, tau, u, u_i, w_i, x1

if TYPE_CHECKING:
    from .transcription import Transcription


def make_eq(lhs: sp.Expr, rhs: sp.Expr) -> sp.Eq:
    """``Eq(lhs, rhs)`` unevaluated (a printed equation keeps its printed form)."""
    return sp.Eq(lhs, rhs, evaluate=False)


def printed_equations() -> tuple[dict[str, sp.Eq], sp.Expr]:
    """Eqs. (1)–(20) as printed, and the printed mesh group ``C_m f'(u) + K_m(t) f(u)``."""
    p, s = P, S
    b = p["beta"]
    cb, sb = sp.cos(b), sp.sin(b)
    G = p["C_m"] * fp(u) + K_m(t) * bl.f(u)
    th1, th2, th3, th4 = (s[f"theta{i}"] for i in range(1, 5))
    d1, d2, d3, d4 = (s[f"theta{i}_dot"] for i in range(1, 5))
    a1, a2, a3, a4 = (s[f"theta{i}_ddot"] for i in range(1, 5))
    C = COEF
    eqs = {
        "1": make_eq(K_m(t), p["K_m0"] + p["K_0"] * sp.sin(2 * sp.pi * p["f_m"] * t) ** 2),
        "2": make_eq(e_i(t), p["e_0"] * sp.sin(w_i * t)),
        "3": make_eq(T_t(t), p["T_1"] + p["T_0"] * sp.sin(2 * sp.pi * p["f_i"] * t)),
        "4": make_eq(p["T_1"], p["rho_air"] * sp.pi * r1**2 * p["v_wind"] ** 3 * p["C_p"] / (2 * d1)),
        "5": make_eq(T_m(t), p["T_m0"] + p["T_j"] * sp.sin(p["w_j"] * t)),
        "6": make_eq(bl.f(u_i), sp.Piecewise((u_i - p["sigma"], u_i > p["sigma"]),
                                         (0, (-p["sigma"] < u_i) & (u_i < p["sigma"])),
                                         (u_i + p["sigma"], u_i < -p["sigma"]))),
        "7": make_eq(u, th2 * p["r2"] * cb + th3 * p["r3"] * cb + x1 * sb - s["x2"] * sb),
        "8": make_eq(p["I1"] * a1, T_t(t) - p["K_l"] * (th1 - th2) - p["C_l"] * (d1 - d2) - p["D_t"] * d1),
        "9": make_eq(p["I2"] * a2, p["K_l"] * (th1 - th2) + p["C_l"] * (d1 - d2) - p["r2"] * G * cb),
        "10": make_eq(p["I3"] * a3, -p["K_h"] * (th3 - th4) - p["C_h"] * (d3 - d4) - p["r3"] * G * cb),
        "11": make_eq(p["I4"] * a4, -T_m(t) + p["K_h"] * (th3 - th4) + p["C_h"] * (d3 - d4) - p["D_t"] * d4),
        "12": make_eq(p["m2"] * s["x2_ddot"], -p["k2"] * s["x2"] - p["c2"] * s["x2_dot"] - p["r2"] * G * sb),
        "13": make_eq(p["m3"] * s["x3_ddot"], -p["k3"] * s["x3"] - p["c3"] * s["x3_dot"] + p["r3"] * G * sb),
        "14": make_eq(s["x2"], p["r2"] * th2),
        "15": make_eq(s["x3"], p["r3"] * th3),
        "16": make_eq(a1, T_t(t) / p["I1"] - p["K_l"] / p["I1"] * (th1 - th2)
                  - p["C_l"] / p["I1"] * (d1 - d2) - p["D_t"] / p["I1"] * d1),
        "17": make_eq(a2, C["beta1"] * th1 - C["beta2"] * th2 + C["alpha1"] * d1 - C["alpha2"] * d2
                  - C["delta1"] * G * (cb + sb)),
        "18": make_eq(a3, C["beta3"] * th4 - C["beta4"] * th3 + C["alpha3"] * d4 - C["alpha4"] * d3
                  - C["delta2"] * G * (cb + sb)),
        "19": make_eq(a1, T_m(t) / p["I4"] - p["K_h"] / p["I4"] * (th4 - th3)
                  - p["C_h"] / p["I4"] * (d4 - d3) - p["D_g"] / p["I4"] * d1),
        "20": make_eq(tau, omega * t),
    }
    return eqs, G


def printed_coefficients() -> dict[str, sp.Expr]:
    """The coefficient definitions under eq. (19), as printed."""
    p = P
    j2 = p["I2"] + p["m2"] * p["r2"]
    j3 = p["I3"] + p["m3"] * p["r3"]
    return {
        "beta1": p["K_l"] / j2,
        "beta2": (p["K_l"] + p["k2"] * p["r2"]) / j2,
        "alpha1": p["C_l"] / j2,
        "alpha2": (p["C_l"] + p["c2"] * p["r2"]) / j2,
        "delta1": p["r2"] / j2,
        "beta3": p["K_h"] / j3,
        "beta4": (p["K_h"] + p["k3"] * p["r3"]) / j3,
        "alpha3": p["C_h"] / j3,
        "alpha4": (p["C_h"] + p["c3"] * p["r3"]) / j3,
        "delta2": p["r3"] / j3,
    }



def ddt(expr: sp.Expr) -> sp.Expr:
    """Total time derivative of an expression in state symbols (parameters constant)."""
    out = sp.diff(expr, t)
    for n in COORDS6.names + ("x1",):
        q = S.get(n, x1)
        qd = S.get(n + "_dot", sp.Symbol(n + "_dot", real=True))
        qdd = S.get(n + "_ddot", sp.Symbol(n + "_ddot", real=True))
        out += sp.diff(expr, q) * qd + sp.diff(expr, qd) * qdd
    return out


def acceleration_on_left(eq: sp.Eq) -> tuple[sp.Symbol, sp.Expr]:
    """The acceleration symbol on the left of ``eq`` and its coefficient (``lhs = c · q̈``)."""
    accs = [a for a in eq.lhs.free_symbols if a.name.endswith("_ddot")]
    if len(accs) != 1:
        raise ValueError(f"left side {eq.lhs} does not hold exactly one acceleration")
    a = accs[0]
    c = sp.diff(eq.lhs, a)
    if sp.expand(eq.lhs - c * a) != 0 or a in c.free_symbols:
        raise ValueError(f"left side {eq.lhs} is not linear in {a}")
    return a, c


def eq7_reading(tr: Transcription) -> dict[sp.Symbol, sp.Symbol]:
    """Eq. (7)'s printed coordinates → the state symbols they denote (x1 → x2, x2 → x3)."""
    out: dict[sp.Symbol, sp.Symbol] = {}
    for sym in tr.equations["7"].rhs.free_symbols:
        ref = tr.readings.get(("7", sym.name))
        if ref is not None:
            out[sym] = S[ref]
    return out


def mesh_reading(expr: sp.Expr, u_expr: sp.Expr, u_dot: sp.Expr, how: str) -> sp.Expr:
    """Replace ``f'(u)`` by ``h(u)·u̇`` (``how="gated"``), ``u̇`` (``"always"``) or ``h(u)``
    (``"du"``: the derivative with respect to u), then ``u`` by ``u_expr``."""
    rep = {"gated": bl.h(u) * sp.Symbol("__udot"), "always": sp.Symbol("__udot"),
           "du": bl.h(u)}[how]
    out = expr.replace(fp, lambda a: rep.xreplace({u: a}))
    return out.xreplace({u: u_expr}).xreplace({sp.Symbol("__udot"): u_dot})
