"""Printed symbols of the paper: states, the symbols without a binding parameter, the printed
time functions, ``f'(u)``, the coefficient symbols of eqs. (17)–(18), and their printed names and
LaTeX.

Where a printed symbol denotes a binding parameter it *is* the symbol ``symbols.P[name]``
(``K_l``, ``D_t``, ``T_m0`` …; the printed ``K_m(0)`` is ``P["K_m0"]``, the printed ``v`` is
``P["v_wind"]``). Printed names without a binding parameter have their own symbols
(``x1, m1, m4, r1, r4, w_i, omega, tau, u, u_i``). The printed time functions ``K_m(t)``,
``T_t(t)``, ``T_m(t)``, ``e_i(t)`` are undefined functions defined by eqs. (1), (3), (5), (2).
The printed ``f'(u)`` is its own undefined function :class:`fp`, so that its two readings
(the derivative ``df/du``, or the rate ``d/dt f(u) = h(u) u̇``) can both be checked.
State symbols are those of :func:`lagrange.state_symbols` (``theta1 … x3``, ``theta1_dot …``)
plus ``*_ddot`` for accelerations.
"""

from __future__ import annotations

import re
from collections.abc import Mapping

import sympy as sp

from ..lagrange import state_symbols
from ..symbols import COORDS6, P, t

_Q6, _QD6 = state_symbols(COORDS6.names)
#: state symbols by name: theta1..x3, theta1_dot..x3_dot, theta1_ddot..x3_ddot
S: dict[str, sp.Symbol] = {s.name: s for s in _Q6 + _QD6}
S |= {n + "_ddot": sp.Symbol(n + "_ddot", real=True) for n in COORDS6.names}

#: printed symbols that have no binding parameter
x1 = sp.Symbol("x1", real=True)  # eq. (7) and the coordinate list: axial displacement, wheel 1
m1, m4 = sp.symbols("m1 m4", real=True)  # Tables 1, 2 (never used)
r1, r4 = sp.symbols("r1 r4", real=True)  # eq. (4) blade radius; Tables (r4 never used)
w_i = sp.Symbol("w_i", real=True)  # eq. (2): frequency of the static transmission error
omega = sp.Symbol("omega", real=True)  # eq. (20)
tau = sp.Symbol("tau", real=True)  # eq. (20)
u = sp.Symbol("u", real=True)  # eq. (7): mesh displacement
u_i = sp.Symbol("u_i", real=True)  # eq. (6): mesh displacement, printed with a subscript
F = sp.Symbol("F", real=True)  # the mesh group as one symbol (audit comparisons only)

K_m = sp.Function("K_m", real=True)  # eq. (1)
T_t = sp.Function("T_t", real=True)  # eq. (3)
T_m = sp.Function("T_m", real=True)  # eq. (5)
e_i = sp.Function("e_i", real=True)  # eq. (2)


class fp(sp.Function):
    """The printed ``f'(u)`` (abstract; deliberately *not* the derivative of ``f``)."""

    nargs = 1

    def _latex(self, printer: object) -> str:
        return r"f'\left(" + printer._print(self.args[0]) + r"\right)"  # type: ignore[attr-defined]

    def _sympystr(self, printer: object) -> str:
        return "f'(" + printer._print(self.args[0]) + ")"  # type: ignore[attr-defined]


COEFFICIENT_NAMES = ("beta1", "beta2", "alpha1", "alpha2", "delta1",
                     "beta3", "beta4", "alpha3", "alpha4", "delta2")
#: the coefficient symbols of eqs. (17)–(18)
COEF: dict[str, sp.Symbol] = {n: sp.Symbol(n, real=True) for n in COEFFICIENT_NAMES}

#: printed name of a symbol where it differs from the symbol's name
PRINTED_NAME: dict[sp.Basic, str] = {P["K_m0"]: "K_m(0)", P["v_wind"]: "v"}

_LATEX: dict[sp.Symbol, str] = {}
for _n in COORDS6.names:
    _m = re.fullmatch(r"([a-z]+)(\d+)", _n)
    assert _m is not None
    _base = sp.latex(sp.Symbol(_m.group(1)))
    _LATEX[S[_n + "_dot"]] = rf"\dot{{{_base}}}_{{{_m.group(2)}}}"
    _LATEX[S[_n + "_ddot"]] = rf"\ddot{{{_base}}}_{{{_m.group(2)}}}"
_LATEX |= {P["K_m0"]: "K_{m}(0)", P["v_wind"]: "v", P["rho_air"]: r"\rho_{air}",
           P["T_m0"]: "T_{m0}", P["sigma"]: r"\sigma", omega: r"\omega", tau: r"\tau"}
LATEX_NAMES: Mapping[sp.Symbol, str] = _LATEX


def latex(expr: object) -> str:
    """LaTeX of an expression with dotted state names (``\\dot{\\theta}_{1}``)."""
    if isinstance(expr, str):
        return expr
    return sp.latex(expr, symbol_names=dict(LATEX_NAMES))


def printed_name(obj: sp.Basic) -> str:
    """The printed name of a symbol or of an applied undefined function."""
    if isinstance(obj, sp.core.function.AppliedUndef):
        return "f'" if isinstance(obj, fp) else type(obj).__name__
    return PRINTED_NAME.get(obj, getattr(obj, "name", str(obj)))


def printed_atoms(expr: sp.Basic) -> set[sp.Basic]:
    """Symbols (except ``t``) and applied undefined functions of ``expr``."""
    out: set[sp.Basic] = {s for s in expr.free_symbols if s != t}
    out |= set(expr.atoms(sp.core.function.AppliedUndef))
    return out
