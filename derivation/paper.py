"""The paper as printed: a symbol-for-symbol transcription, its own reduction, and gear4-paper.

Source: Arreyndip, Dikande, Joseph, *Nonlinear Multi-Frequency Dynamics of Wind Turbine
Components with a Single-Mesh Helical Gear Train*, Math. Comput. Appl. 23(1):12, 2018
(``paper/000_ece8fad16e579f5d.txt``).

What is here
------------
:class:`Transcription`
    everything the audit reads: eqs. (1)–(20) exactly as printed (eq. 7 with the printed
    ``x1, x2``; eqs. 12–15 with ``x2, x3``), the coefficient definitions under eq. (19), the
    statements of meaning in the text and the glossary, Tables 1 and 2 (printed names and the
    row each value sits in), the parameter values of the figure captions and of the text of
    §3, and the claims of the text that can be checked against the equations. A transcription
    is immutable; ``with_changes`` / ``with_equation`` / ``with_coefficient`` return perturbed
    copies (the audit tests perturb and repair it).
:func:`paper_procedure`
    the paper's own reduction to four degrees of freedom, carried out literally.
:func:`gear4_paper`
    the explicit right-hand side of the ``gear4-paper`` variant: eqs. (16)–(19) as printed, with
    every printed error kept but individually switchable (:data:`REPAIRS`).

Printed symbols
---------------
Where a printed symbol denotes a binding parameter it *is* the symbol ``symbols.P[name]``
(``K_l``, ``D_t``, ``T_m0`` …; the printed ``K_m(0)`` is ``P["K_m0"]``, the printed ``v`` is
``P["v_wind"]``). Printed names without a binding parameter have their own symbols
(``x1, m1, m4, r1, r4, w_i, omega, tau, u, u_i``). The printed time functions ``K_m(t)``,
``T_t(t)``, ``T_m(t)``, ``e_i(t)`` are undefined functions defined by eqs. (1), (3), (5), (2).
The printed ``f'(u)`` is its own undefined function :class:`fp`, so that its two readings
(the derivative ``df/du``, or the rate ``d/dt f(u) = h(u) u̇``) can both be checked.
State symbols are those of :func:`lagrange.state_symbols` (``theta1 … x3``, ``theta1_dot …``)
plus ``*_ddot`` for accelerations.

The generator-torque sign
-------------------------
Eq. (19) prints ``+T_m/I4``, eq. (11) ``-T_m``. With eq. (7)'s sign convention θ4 runs negative
when the turbine drives θ1 positive, so ``+T_m`` (T_m > 0) opposes the rotation and the
generator absorbs power; ``-T_m`` makes it a motor (the audit computes the steady power flow
of both). gear4-paper keeps eq. (19)'s ``+T_m``, which is what ``lagrange`` uses
(``Drivetrain.generator_sign = +1``); eq. (11)'s ``-T_m`` is an audit finding.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace

import sympy as sp

from . import backlash as bl
from .lagrange import EquationsOfMotion, state_symbols
from .physics import Options
from .symbols import COORDS4, COORDS6, P, t

# ---------------------------------------------------------------------------------------------
# Symbols
# ---------------------------------------------------------------------------------------------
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


# ---------------------------------------------------------------------------------------------
# Records of the text
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Statement:
    """A statement of meaning: the text says printed ``name`` denotes ``referent``.

    ``referent`` is a binding name (``"x2"`` = axial displacement of gear wheel 1, ``"r3"`` …)
    or a tag for a quantity without one (``"pressure angle"``). ``follows`` names the
    equations a "where …" clause belongs to (empty for glossary, tables, captions).
    """

    name: str
    referent: str
    where: str
    quote: str
    follows: tuple[str, ...] = ()


@dataclass(frozen=True)
class TableEntry:
    """One printed value of Table 1 or 2: the row it sits in and its printed name."""

    table: str
    row: str
    name: str
    value: sp.Expr
    unit: str | None = None


@dataclass(frozen=True)
class FigureValue:
    """A parameter value given by a figure caption (``source="caption"``) or by §3's text."""

    figure: str
    panels: str
    name: str
    value: sp.Expr
    source: str = "caption"
    unit: str | None = None


@dataclass(frozen=True)
class FigureTable:
    """"The other parameters … are presented in Table n" (caption) or a table's title."""

    figure: str
    table: str
    source: str


@dataclass(frozen=True)
class Scaling:
    """"In (c,d) the damping and torsional terms have been increased by a factor of 10"."""

    figure: str
    panels: str
    factor: sp.Expr
    rows: tuple[str, ...]  # the table rows the phrase covers (our reading)
    quote: str


@dataclass(frozen=True)
class Claim:
    """A claim of the text that can be checked against the printed equations.

    kind
        ``"average"`` (``subject`` is the time average of ``signal``), ``"frequency"`` /
        ``"angular frequency"`` (``subject`` is the cyclic / angular frequency of ``signal``),
        ``"depends on"`` (``signal`` depends on ``subject``), ``"constant"`` (``subject`` is a
        constant), ``"influence"`` (the results rank the influence of the ``subject`` symbols).
    """

    kind: str
    equation: str
    subject: tuple[sp.Basic, ...]
    signal: sp.Basic | None
    where: str
    quote: str


# ---------------------------------------------------------------------------------------------
# The transcription
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class Transcription:
    """The paper as printed (see the module docstring). Treat as immutable.

    Instances compare and hash by identity (they key the caches of :func:`gear4_paper`).

    Attributes
    ----------
    equations
        ``"1"`` … ``"20"`` → ``sympy.Eq`` exactly as printed.
    coefficients
        the definitions under eq. (19): ``"beta1"`` … ``"delta2"`` → expression.
    mesh_group
        the printed mesh group ``C_m f'(u) + K_m(t) f(u)``.
    statements, tables, figures, figure_tables, scalings, claims
        the text, see :class:`Statement`, :class:`TableEntry`, :class:`FigureValue`,
        :class:`FigureTable`, :class:`Scaling`, :class:`Claim`.
    name_map
        printed name → binding parameter name (None: no binding parameter), our reading of
        the tables, captions and glossary (``D_r → D_g``, ``T(0) → T_1``, ``K_2 → k2``, ``ω_i →
        f_i`` …).
    readings
        place-specific readings ``(place, printed name) → binding referent`` where the name map
        does not apply (eq. 7's ``x1, x2`` are the binding ``x2, x3``; eq. 2's ``w_i`` is
        ``2π f_e``; §3's ``w_i`` is the gust frequency ``f_i``).
    """

    equations: dict[str, sp.Eq]
    coefficients: dict[str, sp.Expr]
    mesh_group: sp.Expr
    statements: tuple[Statement, ...]
    tables: tuple[TableEntry, ...]
    table_titles: dict[str, tuple[str, ...]]
    figures: tuple[FigureValue, ...]
    figure_tables: tuple[FigureTable, ...]
    scalings: tuple[Scaling, ...]
    claims: tuple[Claim, ...]
    name_map: dict[str, str | None]
    readings: dict[tuple[str, str], str] = field(default_factory=dict)

    def with_changes(self, **changes: object) -> Transcription:
        """A copy with some fields replaced (``dataclasses.replace``)."""
        return replace(self, **changes)

    def with_equation(self, label: str, eq: sp.Eq) -> Transcription:
        """A copy with printed equation ``label`` replaced."""
        return replace(self, equations={**self.equations, label: eq})

    def with_coefficient(self, name: str, expr: sp.Expr) -> Transcription:
        """A copy with coefficient ``name`` (``"beta2"`` …) defined as ``expr``."""
        if name not in self.coefficients:
            raise KeyError(f"unknown coefficient {name!r}; one of {', '.join(self.coefficients)}")
        return replace(self, coefficients={**self.coefficients, name: expr})

    def eq(self, label: str) -> sp.Eq:
        """Printed equation ``label``."""
        return self.equations[label]

    def referent(self, place: str, name: str) -> str:
        """The binding referent of printed ``name`` at ``place`` (falls back to the name)."""
        if (place, name) in self.readings:
            return self.readings[(place, name)]
        mapped = self.name_map.get(name)
        return mapped if mapped else name

    def binding_values(self, table: str) -> dict[str, sp.Expr]:
        """Values of a table under the name map (binding name → value; unmapped names dropped)."""
        out: dict[str, sp.Expr] = {}
        for e in self.tables:
            if e.table == table and self.name_map.get(e.name):
                out[self.name_map[e.name]] = e.value  # type: ignore[index]
        return out


def _eq(lhs: sp.Expr, rhs: sp.Expr) -> sp.Eq:
    return sp.Eq(lhs, rhs, evaluate=False)


def _printed_equations() -> tuple[dict[str, sp.Eq], sp.Expr]:
    p, s = P, S
    b = p["beta"]
    cb, sb = sp.cos(b), sp.sin(b)
    G = p["C_m"] * fp(u) + K_m(t) * bl.f(u)
    th1, th2, th3, th4 = (s[f"theta{i}"] for i in range(1, 5))
    d1, d2, d3, d4 = (s[f"theta{i}_dot"] for i in range(1, 5))
    a1, a2, a3, a4 = (s[f"theta{i}_ddot"] for i in range(1, 5))
    C = COEF
    eqs = {
        "1": _eq(K_m(t), p["K_m0"] + p["K_0"] * sp.sin(2 * sp.pi * p["f_m"] * t) ** 2),
        "2": _eq(e_i(t), p["e_0"] * sp.sin(w_i * t)),
        "3": _eq(T_t(t), p["T_1"] + p["T_0"] * sp.sin(2 * sp.pi * p["f_i"] * t)),
        "4": _eq(p["T_1"], p["rho_air"] * sp.pi * r1**2 * p["v_wind"] ** 3 * p["C_p"] / (2 * d1)),
        "5": _eq(T_m(t), p["T_m0"] + p["T_j"] * sp.sin(p["w_j"] * t)),
        "6": _eq(bl.f(u_i), sp.Piecewise((u_i - p["sigma"], u_i > p["sigma"]),
                                         (0, (-p["sigma"] < u_i) & (u_i < p["sigma"])),
                                         (u_i + p["sigma"], u_i < -p["sigma"]))),
        "7": _eq(u, th2 * p["r2"] * cb + th3 * p["r3"] * cb + x1 * sb - s["x2"] * sb),
        "8": _eq(p["I1"] * a1, T_t(t) - p["K_l"] * (th1 - th2) - p["C_l"] * (d1 - d2) - p["D_t"] * d1),
        "9": _eq(p["I2"] * a2, p["K_l"] * (th1 - th2) + p["C_l"] * (d1 - d2) - p["r2"] * G * cb),
        "10": _eq(p["I3"] * a3, -p["K_h"] * (th3 - th4) - p["C_h"] * (d3 - d4) - p["r3"] * G * cb),
        "11": _eq(p["I4"] * a4, -T_m(t) + p["K_h"] * (th3 - th4) + p["C_h"] * (d3 - d4) - p["D_t"] * d4),
        "12": _eq(p["m2"] * s["x2_ddot"], -p["k2"] * s["x2"] - p["c2"] * s["x2_dot"] - p["r2"] * G * sb),
        "13": _eq(p["m3"] * s["x3_ddot"], -p["k3"] * s["x3"] - p["c3"] * s["x3_dot"] + p["r3"] * G * sb),
        "14": _eq(s["x2"], p["r2"] * th2),
        "15": _eq(s["x3"], p["r3"] * th3),
        "16": _eq(a1, T_t(t) / p["I1"] - p["K_l"] / p["I1"] * (th1 - th2)
                  - p["C_l"] / p["I1"] * (d1 - d2) - p["D_t"] / p["I1"] * d1),
        "17": _eq(a2, C["beta1"] * th1 - C["beta2"] * th2 + C["alpha1"] * d1 - C["alpha2"] * d2
                  - C["delta1"] * G * (cb + sb)),
        "18": _eq(a3, C["beta3"] * th4 - C["beta4"] * th3 + C["alpha3"] * d4 - C["alpha4"] * d3
                  - C["delta2"] * G * (cb + sb)),
        "19": _eq(a1, T_m(t) / p["I4"] - p["K_h"] / p["I4"] * (th4 - th3)
                  - p["C_h"] / p["I4"] * (d4 - d3) - p["D_g"] / p["I4"] * d1),
        "20": _eq(tau, omega * t),
    }
    return eqs, G


def _printed_coefficients() -> dict[str, sp.Expr]:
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


_COORD_LIST = "§2, the generalised coordinates (θ1, θ2, θ3, θ4, x1, x2)"


def _statements() -> tuple[Statement, ...]:
    st: list[Statement] = []

    def add(where: str, follows: tuple[str, ...], *items: tuple[str, str, str]) -> None:
        for name, ref, quote in items:
            st.append(Statement(name, ref, where, quote, follows))

    add(_COORD_LIST, (),
        ("theta1", "theta1", "θ1 … the angular positions of the turbine"),
        ("theta2", "theta2", "θ2 … first gear wheel"),
        ("theta3", "theta3", "θ3 … second gear wheel"),
        ("theta4", "theta4", "θ4 … and generator, respectively"),
        ("x1", "x2", "x1 and x2 are the axial displacements of the first and second gear wheels"),
        ("x2", "x3", "x1 and x2 are the axial displacements of the first and second gear wheels"))
    add("§2.1, after eq. (1)", ("1",),
        ("K_m(0)", "K_m0", "K_m(0) is the mesh average stiffness"),
        ("K_0", "K_0", "K_0 is the amplitude of the fluctuating term"),
        ("f_m", "f_m", "f_m the mesh frequency"))
    add("§2.1, after eq. (2)", ("2",),
        ("e_0", "e_0", "e_0 is the small amplitude of the static transmission error"),
        ("w_i", "f_e", "w_i its frequency"))
    add("§2.2, after eq. (3)", ("3",),
        ("T_0", "T_0", "T_0 and f_i are the amplitude and frequency of the external excitation"),
        ("f_i", "f_i", "T_0 and f_i are the amplitude and frequency of the external excitation"),
        ("T_1", "T_1", "T_1 is the average torque due to incoming wind"))
    add("§2.2, after eq. (4)", ("4",),
        ("rho_air", "rho_air", "ρ_air is the air density"),
        ("r1", "R_blade", "r1 the radius of wind blades"),
        ("v", "v_wind", "v incoming wind speed"),
        ("C_p", "C_p", "C_p power coefficient"),
        ("theta1_dot", "theta1_dot", "θ̇1 the rotational speed of the wind turbine"))
    add("§2.3, after eq. (5)", ("5",),
        ("T_m0", "T_m0", "T_m0 is the average generator torque"),
        ("T_j", "T_j", "T_j is the amplitude"),
        ("w_j", "w_j", "w_j is the angular frequency of the induced back EMF"))
    add("§2.4, after eq. (6)", ("6",),
        ("u_i", "u", "u_i is the mesh displacement"),
        ("sigma", "sigma", "σ is the half backlash between the contact teeth"))
    add("§2.4, after eq. (7)", ("7",),
        ("theta1", "theta2", "θ1 and θ2 are the angular positions of the first and second gear wheels"),
        ("theta2", "theta3", "θ1 and θ2 are the angular positions of the first and second gear wheels"),
        ("r1", "r2", "r1 and r2 are the radii of the first and second gear wheels"),
        ("r2", "r3", "r1 and r2 are the radii of the first and second gear wheels"),
        ("beta", "helix or pressure angle", "β is the helical or pressure angle"))
    add("§2.5, after eq. (11)", ("8", "9", "10", "11"),
        *[(f"I{i}", f"I{i}", "I1, I2, I3 and I4 are the moment of inertias of the turbine, "
           "first and second gear wheels and generator") for i in range(1, 5)],
        ("T_t", "T_t", "T_t(t) is the time-varying external torque"),
        ("T_m", "T_m", "T_m(t) is the time-varying generator torque"),
        ("D_t", "D_t", "D_t and D_g are turbine and generator damping"),
        ("D_g", "D_g", "D_t and D_g are turbine and generator damping"),
        ("K_l", "K_l", "K_l and C_l are low speed shaft torsional and damping constants"),
        ("C_l", "C_l", "K_l and C_l are low speed shaft torsional and damping constants"),
        ("K_h", "K_h", "K_h and C_h are high speed shaft torsional and damping constants"),
        ("C_h", "C_h", "K_h and C_h are high speed shaft torsional and damping constants"),
        ("K_m", "K_m", "K_m(t) and C_m time-varying mesh stiffness and damping constants"),
        ("C_m", "C_m", "K_m(t) and C_m time-varying mesh stiffness and damping constants"))
    add("§2.6, after eq. (15)", ("12", "13", "14", "15"),
        ("x2", "x2", "x2, x3 are the axial displacements (of the first and second gear wheels, "
         "whose translational equations are (12) and (13) respectively)"),
        ("x3", "x3", "x2, x3 are the axial displacements"),
        ("r2", "r2", "r2 and r3 are the radii of the first and second gear wheels"),
        ("r3", "r3", "r2 and r3 are the radii of the first and second gear wheels"),
        ("k2", "k2", "k2 and c2 are the bearing stiffness and damping constants for the first gear wheel"),
        ("c2", "c2", "k2 and c2 are the bearing stiffness and damping constants for the first gear wheel"),
        ("k3", "k3", "k3 and c3 are the bearing stiffness and damping constants for the second gear wheel"),
        ("c3", "c3", "k3 and c3 are the bearing stiffness and damping constants for the second gear wheel"))
    add("Abbreviations", (),
        ("T_t", "T_t", "T_t, T_m the turbine and generator torques"),
        ("T_m", "T_m", "T_t, T_m the turbine and generator torques"),
        ("K_l", "K_l", "K_l, K_h, K_2, K_3 the low speed shaft torsional stiffness, …"),
        ("K_h", "K_h", "… high speed shaft torsional stiffness …"),
        ("K_2", "k2", "… and bearing stiffness for Gear 1 and Gear 2, respectively"),
        ("K_3", "k3", "… and bearing stiffness for Gear 1 and Gear 2, respectively"),
        ("C_l", "C_l", "C_l, C_h, C_2, C_3 the low speed shaft damping, …"),
        ("C_h", "C_h", "… high speed shaft damping …"),
        ("C_2", "c2", "… and bearing damping for Gear 1 and Gear 2, respectively"),
        ("C_3", "c3", "… and bearing damping for Gear 1 and Gear 2, respectively"),
        ("beta", "helix or pressure angle", "β the helical or pressure angle"),
        ("C_m", "C_m", "C_m and K_m the mesh damping and stiffness, respectively"),
        ("K_m", "K_m", "C_m and K_m the mesh damping and stiffness, respectively"))
    add("Table 1, row 'Pressure angle'", (),
        ("beta", "pressure angle", "Pressure angle β = π/6"))
    add("Figs. 7, 8 captions", (),
        ("beta", "beta", "The effect of a bigger helical angle … β = π/6 … β = π/12"))
    add("Fig. 9 caption", (), ("omega_m", "f_m", "the mesh frequency has been set to ω_m = 0.5"))
    add("§3, discussion of Fig. 9", (), ("w_m", "f_m", "w_m = 0.05 Hz … w_m = 0.5 Hz"))
    add("Fig. 10 caption", (),
        ("omega_i", "f_i", "The effect of external excitation frequency … ω_i = 0.02 … ω_i = 0.2"))
    add("§3, discussion of Fig. 10", (),
        ("w_i", "f_i", "the frequency of the external excitation … w_i = 0.02 Hz … w_i = 0.2 Hz"))
    return tuple(st)


def _tables() -> tuple[TableEntry, ...]:
    out: list[TableEntry] = []
    f = sp.Float
    for tab in ("Table 1", "Table 2"):
        for i in range(1, 5):
            out.append(TableEntry(tab, "Inertia (Kgm2)", f"I{i}", f("0.09"), "Kgm2"))
        for i in range(1, 5):
            out.append(TableEntry(tab, "mass", f"m{i}", f("2.0")))
        for n, v in (("r1", "1.0"), ("r2", "1.0"), ("r3", "0.2"), ("r4", "0.2")):
            out.append(TableEntry(tab, "Radius", n, f(v)))
        if tab == "Table 1":
            out.append(TableEntry(tab, "Pressure angle", "beta", sp.pi / 6))
        def val(x: str, tab: str = tab) -> sp.Float:
            return f(x) if tab == "Table 1" else f(str(sp.Float(x) * 10))

        out.append(TableEntry(tab, "Torsional stiffness", "K_l", val("1.0")))
        out.append(TableEntry(tab, "Torsional stiffness", "K_h", val("0.01")))
        out.append(TableEntry(tab, "Damping", "K_2", val("0.005")))
        out.append(TableEntry(tab, "Damping", "K_3", val("0.005")))
        out.append(TableEntry(tab, "Damping", "C_l", val("0.05")))
        out.append(TableEntry(tab, "Damping", "C_h", val("0.009")))
        out.append(TableEntry(tab, "Damping", "C_2", val("0.01")))
        out.append(TableEntry(tab, "Damping", "C_3", val("0.01")))
        out.append(TableEntry(tab, "Damping", "C_m", val("0.001")))
        out.append(TableEntry(tab, "Damping", "D_t", val("0.01")))
        out.append(TableEntry(tab, "Damping", "D_r", val("0.009")))
        out.append(TableEntry(tab, "Torque", "T(0)", f("50.0")))
        out.append(TableEntry(tab, "Torque", "T_m(0)", f("5.0")))
        out.append(TableEntry(tab, "Excitation frequencies", "omega_i", f("0.2")))
        out.append(TableEntry(tab, "Excitation frequencies", "omega_m", f("0.5")))
    return tuple(out)


def _figures() -> tuple[FigureValue, ...]:
    f = sp.Float
    low = (("K_l", "1.0"), ("K_h", "0.01"), ("K_2", "0.005"), ("K_3", "0.005"), ("C_l", "0.05"),
           ("C_h", "0.009"), ("C_2", "0.01"), ("C_3", "0.01"), ("C_m", "0.001"), ("D_t", "0.01"),
           ("D_g", "0.009"))
    out: list[FigureValue] = []
    for fig in ("Fig. 5", "Fig. 6"):
        out += [FigureValue(fig, "a,b", n, f(v)) for n, v in low]
        out.append(FigureValue(fig, "a,b", "beta", sp.pi / 6))
    for fig in ("Fig. 7", "Fig. 8"):
        out.append(FigureValue(fig, "a,b", "beta", sp.pi / 6))
        out.append(FigureValue(fig, "c,d", "beta", sp.pi / 12))
    out.append(FigureValue("Fig. 7", "a,b", "beta", sp.pi / 6, "text"))
    out.append(FigureValue("Fig. 7", "c,d", "beta", sp.pi / 12, "text"))
    out.append(FigureValue("Fig. 9", "a,b", "omega_m", f("0.05")))
    out.append(FigureValue("Fig. 9", "c,d", "omega_m", f("0.5")))
    out.append(FigureValue("Fig. 9", "a,b", "w_m", f("0.05"), "text", "Hz"))
    out.append(FigureValue("Fig. 9", "c,d", "w_m", f("0.5"), "text", "Hz"))
    out.append(FigureValue("Fig. 10", "a", "omega_i", f("0.02")))
    out.append(FigureValue("Fig. 10", "b", "omega_i", f("0.2")))
    out.append(FigureValue("Fig. 10", "a", "w_i", f("0.02"), "text", "Hz"))
    out.append(FigureValue("Fig. 10", "b", "w_i", f("0.2"), "text", "Hz"))
    return tuple(out)


def _figure_tables() -> tuple[FigureTable, ...]:
    out = [FigureTable("Fig. 5", "Table 1", "Table 1 title"),
           FigureTable("Fig. 6", "Table 1", "Table 1 title"),
           FigureTable("Fig. 6", "Table 1", "caption")]
    for fig in ("Fig. 7", "Fig. 8", "Fig. 9", "Fig. 10"):
        out.append(FigureTable(fig, "Table 2", "Table 2 title"))
        out.append(FigureTable(fig, "Table 2", "caption"))
    return tuple(out)


def _claims() -> tuple[Claim, ...]:
    p = P
    return (
        Claim("average", "1", (p["K_m0"],), K_m(t), "§2.1", "K_m(0) is the mesh average stiffness"),
        Claim("frequency", "1", (p["f_m"],), K_m(t), "§2.1", "f_m the mesh frequency"),
        Claim("frequency", "2", (w_i,), e_i(t), "§2.1",
              "e_0 is the small amplitude of the static transmission error and w_i its frequency"),
        Claim("average", "3", (p["T_1"],), T_t(t), "§2.2",
              "T_1 is the average torque due to incoming wind"),
        Claim("frequency", "3", (p["f_i"],), T_t(t), "§2.2",
              "T_0 and f_i are the amplitude and frequency of the external excitation"),
        Claim("constant", "4", (p["T_1"],), None, "§2.2",
              "T_1 is the average torque due to incoming wind given by (4)"),
        Claim("average", "5", (p["T_m0"],), T_m(t), "§2.3", "T_m0 is the average generator torque"),
        Claim("angular frequency", "5", (p["w_j"],), T_m(t), "§2.3",
              "w_j is the angular frequency of the induced back EMF"),
        Claim("depends on", "5", (S["theta4"],), T_m(t), "§2.3",
              "we consider it to be periodically varying with the generator angular position"),
        Claim("influence", "conclusions", (p["T_0"], p["e_0"], p["K_0"], p["T_j"]), None,
              "Abstract; §4 Conclusions",
              "the external excitation due to wind gust has a greater influence on the "
              "nonlinearity of the wind turbine dynamics as compared to the internal excitations "
              "due to static transmission errors, time varying mesh stiffness and the generator "
              "back EMF"),
    )


_NAME_MAP: dict[str, str | None] = {
    **{f"I{i}": f"I{i}" for i in range(1, 5)},
    "m1": None, "m2": "m2", "m3": "m3", "m4": None,
    "r1": None, "r2": "r2", "r3": "r3", "r4": None,
    "beta": "beta", "K_l": "K_l", "K_h": "K_h", "K_2": "k2", "K_3": "k3",
    "C_l": "C_l", "C_h": "C_h", "C_2": "c2", "C_3": "c3", "C_m": "C_m",
    "D_t": "D_t", "D_r": "D_g", "D_g": "D_g",
    "T(0)": "T_1", "T_m(0)": "T_m0", "omega_i": "f_i", "omega_m": "f_m", "w_m": "f_m",
    "K_m(0)": "K_m0", "v": "v_wind", "u_i": "u",
    "x1": None, "w_i": None, "omega": None, "tau": None,
}

_READINGS: dict[tuple[str, str], str] = {
    ("7", "x1"): "x2",  # by the coordinate list: x1 is the axial displacement of wheel 1 …
    ("7", "x2"): "x3",  # … and x2 that of wheel 2 (eqs. 12-15 call them x2 and x3)
    ("2", "w_i"): "f_e",  # w_i = 2π f_e: the transmission-error frequency
    ("§3, discussion of Fig. 10", "w_i"): "f_i",  # the text's w_i is the gust frequency
}


@functools.lru_cache(maxsize=1)
def transcription() -> Transcription:
    """The paper as printed (a fresh, shared, immutable instance)."""
    eqs, G = _printed_equations()
    return Transcription(
        equations=eqs,
        coefficients=_printed_coefficients(),
        mesh_group=G,
        statements=_statements(),
        tables=_tables(),
        table_titles={"Table 1": ("Fig. 5", "Fig. 6"),
                      "Table 2": ("Fig. 7", "Fig. 8", "Fig. 9", "Fig. 10")},
        figures=_figures(),
        figure_tables=_figure_tables(),
        scalings=tuple(Scaling(fig, "c,d", sp.Integer(10), ("Torsional stiffness", "Damping"),
                               "In (c,d), the damping and torsional terms have been increased "
                               "by a factor of 10.") for fig in ("Fig. 5", "Fig. 6")),
        claims=_claims(),
        name_map=dict(_NAME_MAP),
        readings=dict(_READINGS),
    )


# ---------------------------------------------------------------------------------------------
# Helpers on printed equations
# ---------------------------------------------------------------------------------------------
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


# ---------------------------------------------------------------------------------------------
# The paper's own reduction (text after eq. 15)
# ---------------------------------------------------------------------------------------------
def paper_procedure(tr: Transcription | None = None, *, virtual_work: bool = False) -> dict:
    """Carry out the paper's reduction to 4 DOF on the printed equations.

    "Differentiating Equations (14) and (15) twice, substituting into Equations (12) and (13)
    and adding the results with Equations (9) and (10)": literally, without multiplying the
    force equations (12)–(13) by the radius (``virtual_work=True`` multiplies each by
    ``∂x/∂θ = r`` first, as the virtual work ``δx = r δθ`` requires). Eqs. (8) and (11) stay the
    θ1 and θ4 equations. The constraint is substituted into ``u`` of eq. (7) with eq. (7)'s
    coordinates read by their meaning (x1 → wheel 1, x2 → wheel 2, see :func:`eq7_reading`).

    Returns
    -------
    dict
        ``constraint`` {x2: r2 θ2, x3: r3 θ3, and the rates and accelerations},
        ``axial`` {"12": eq. (12) after substitution, "13": …},
        ``sums`` {"theta2": (9)+(12), "theta3": (10)+(13)} as ``Eq(J θ̈, rhs)``,
        ``inertia`` {"theta2": J2, "theta3": J3},
        ``accelerations`` {"theta1": …, …, "theta4": …} (θ̈ solved; the mesh group kept),
        ``u`` eq. (7) with the constraint, read by meaning; ``u_literal`` the constraint
        substituted into eq. (7) by printed names (x2 := r2 θ2 although eq. 7's x2 is wheel 2's).
    """
    tr = tr or transcription()
    E = tr.equations
    cons: dict[sp.Symbol, sp.Expr] = {}
    pairs: list[tuple[str, str, sp.Symbol, sp.Expr]] = []  # (θ eq, x eq, θ, ∂x/∂θ)
    lhs_of = {lab: acceleration_on_left(E[lab])[0] for lab in ("8", "9", "10", "11", "12", "13")}
    for lab in ("14", "15"):
        x, rhs = E[lab].lhs, E[lab].rhs
        cons[x] = rhs
        cons[S[x.name + "_dot"]] = ddt(rhs)
        cons[S[x.name + "_ddot"]] = ddt(ddt(rhs))
        (theta,) = [s for s in rhs.free_symbols if s.name.startswith("theta")]
        x_eq = next(k for k, a in lhs_of.items() if a == S[x.name + "_ddot"])
        th_eq = next(k for k, a in lhs_of.items() if a == S[theta.name + "_ddot"])
        pairs.append((th_eq, x_eq, theta, sp.diff(rhs, theta)))
    axial: dict[str, sp.Eq] = {}
    sums: dict[str, sp.Eq] = {}
    inertia: dict[str, sp.Expr] = {}
    acc: dict[str, sp.Expr] = {}
    for th_eq, x_eq, theta, dxdth in pairs:
        w = dxdth if virtual_work else sp.Integer(1)
        ax = E[x_eq]
        axs = _eq(w * ax.lhs.xreplace(cons), w * ax.rhs.xreplace(cons))
        axial[x_eq] = axs
        a = S[theta.name + "_ddot"]
        lhs = sp.collect(sp.expand(E[th_eq].lhs + axs.lhs), a)
        J = sp.diff(lhs, a)
        rhs = E[th_eq].rhs + axs.rhs
        sums[theta.name] = _eq(J * a, rhs)
        inertia[theta.name] = J
        acc[theta.name] = rhs / J
    for lab in ("8", "11"):
        a, c = acceleration_on_left(E[lab])
        acc[a.name[:-5]] = E[lab].rhs / c
    reading = eq7_reading(tr)
    u7 = E["7"].rhs
    return {
        "constraint": cons,
        "axial": axial,
        "sums": sums,
        "inertia": inertia,
        "accelerations": {k: acc[k] for k in sorted(acc)},
        "u": u7.xreplace(reading).xreplace(cons),
        "u_literal": u7.xreplace(cons),
        "mesh_group": tr.mesh_group,
    }


# ---------------------------------------------------------------------------------------------
# Repairs (switches of gear4-paper)
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Repair:
    """One printed error of eqs. (16)–(19) and the switch that repairs it.

    ``apply(tr, s)`` returns the transcription with the printed form blended with the repaired
    one: ``s = 1`` → as printed, ``s = 0`` → repaired. ``id`` is the id of the audit finding.
    """

    id: str
    switch: str
    equation: str
    description: str
    apply: Callable[[Transcription, sp.Expr], Transcription] = field(repr=False, compare=False)


def _blend_radius(pairs: tuple[tuple[str, str], ...]) -> Callable[[Transcription, sp.Expr],
                                                                  Transcription]:
    def apply(tr: Transcription, s: sp.Expr) -> Transcription:
        rep = {P[a] * P[r]: P[a] * P[r] * (s + (1 - s) * P[r]) for a, r in pairs}
        return tr.with_changes(coefficients={k: v.xreplace(rep)
                                             for k, v in tr.coefficients.items()})
    return apply


def _repair_helix18(tr: Transcription, s: sp.Expr) -> Transcription:
    b = P["beta"]
    eq = tr.equations["18"]
    rhs = eq.rhs.xreplace({sp.cos(b) + sp.sin(b): sp.cos(b) + (2 * s - 1) * sp.sin(b)})
    return tr.with_equation("18", _eq(eq.lhs, rhs))


def _repair_dg19(tr: Transcription, s: sp.Expr) -> Transcription:
    eq = tr.equations["19"]
    d1, d4 = S["theta1_dot"], S["theta4_dot"]
    terms = [a.xreplace({d1: s * d1 + (1 - s) * d4}) if P["D_g"] in a.free_symbols else a
             for a in sp.Add.make_args(eq.rhs)]
    return tr.with_equation("19", _eq(eq.lhs, sp.Add(*terms)))


def _repair_ste(tr: Transcription, s: sp.Expr) -> Transcription:
    eq = tr.equations["7"]
    return tr.with_equation("7", _eq(eq.lhs, eq.rhs - (1 - s) * e_i(t)))


#: the printed errors of eqs. (16)–(19) that gear4-paper keeps, each behind a switch
REPAIRS: tuple[Repair, ...] = (
    Repair("effective-inertia", "err_mr", "17, 18",
           "effective inertias I2 + m2 r2, I3 + m3 r3 → I2 + m2 r2², I3 + m3 r3² "
           "(β1…β4, α1…α4, δ1, δ2)", _blend_radius((("m2", "r2"), ("m3", "r3")))),
    Repair("bearing-stiffness", "err_kr", "17, 18",
           "bearing stiffness k2 r2, k3 r3 → k2 r2², k3 r3² (β2, β4)",
           _blend_radius((("k2", "r2"), ("k3", "r3")))),
    Repair("bearing-damping", "err_cr", "17, 18",
           "bearing damping c2 r2, c3 r3 → c2 r2², c3 r3² (α2, α4)",
           _blend_radius((("c2", "r2"), ("c3", "r3")))),
    Repair("eq18-helix", "err_helix18", "18",
           "helix factor of the mesh term of eq. (18): cos β + sin β → cos β − sin β",
           _repair_helix18),
    Repair("eq19-ground-damping", "err_dg19", "19",
           "generator damping of eq. (19): D_g θ̇1 → D_g θ̇4", _repair_dg19),
    Repair("transmission-error", "err_ste", "7",
           "mesh deflection of eq. (7): u → u − e(t) (the transmission error of eq. 2)",
           _repair_ste),
)

SWITCHES: tuple[str, ...] = tuple(r.switch for r in REPAIRS)


def switch_symbols() -> dict[str, sp.Symbol]:
    """The switch symbols of gear4-paper (1 = as printed, 0 = repaired), in REPAIRS order."""
    return {n: sp.Symbol(n, real=True) for n in SWITCHES}


def apply_repairs(tr: Transcription, values: Mapping[str, sp.Expr]) -> Transcription:
    """Apply the repairs named by switch in ``values`` (switch → symbol or number)."""
    unknown = set(values) - set(SWITCHES)
    if unknown:
        raise KeyError(f"unknown switches {sorted(unknown)}; known: {', '.join(SWITCHES)}")
    for r in REPAIRS:
        if r.switch in values:
            tr = r.apply(tr, sp.sympify(values[r.switch]))
    return tr


# ---------------------------------------------------------------------------------------------
# gear4-paper
# ---------------------------------------------------------------------------------------------
def _loads(tr: Transcription, opts: Options) -> dict[sp.Basic, sp.Expr]:
    """K_m(t), T_t(t), T_m(t), e_i(t) from eqs. (1), (3), (5), (2) under the options."""
    E = tr.equations
    tt = E["3"].rhs
    if opts.turbine == "aero":
        # eq. (4) with r1 read as the blade radius and the same regularisation near θ̇1 = 0 as
        # lagrange (the printed eq. 4 is singular at θ̇1 = 0; omega_reg = 0 gives it back)
        d1 = S["theta1_dot"]
        t1 = E["4"].rhs.xreplace({r1: P["R_blade"]}).xreplace(
            {d1: sp.sqrt(d1**2 + P["omega_reg"] ** 2)})
        tt = tt.xreplace({P["T_1"]: t1})
    tm = E["5"].rhs
    if opts.generator == "position":
        tm = tm.xreplace({t: S["theta4"]})
    return {K_m(t): E["1"].rhs, T_t(t): tt, T_m(t): tm,
            e_i(t): E["2"].rhs.xreplace({w_i: 2 * sp.pi * P["f_e"]})}


def _u4(tr: Transcription) -> sp.Expr:
    """Eq. (7) read by meaning with the constraint of eqs. (14)–(15) substituted."""
    E = tr.equations
    cons = {E["14"].lhs: E["14"].rhs, E["15"].lhs: E["15"].rhs}
    return E["7"].rhs.xreplace(eq7_reading(tr)).xreplace(cons)


@functools.lru_cache(maxsize=32)
def _gear4_paper_cached(tr: Transcription, opts: Options, switches: bool) -> EquationsOfMotion:
    sw = switch_symbols()
    if switches:
        tr = apply_repairs(tr, sw)
    q, qd = state_symbols(COORDS4.names)
    loads = _loads(tr, opts)
    u_expr = _u4(tr).xreplace(loads)
    u_dot = ddt(u_expr)
    how = opts.mesh_damping
    coef = {COEF[n]: e for n, e in tr.coefficients.items()}
    acc: list[sp.Expr] = []
    for label in ("16", "17", "18", "19"):
        eq = tr.equations[label]
        # The one unavoidable repair: the k-th equation is the k-th acceleration (eq. 19 prints
        # θ̈1 on its left; it is the generator equation, θ̈4).
        _, c = acceleration_on_left(eq)
        rhs = (eq.rhs / c).xreplace(coef)
        rhs = mesh_reading(rhs, u_expr, u_dot, how).xreplace(loads)
        acc.append(rhs)
    mesh = mesh_reading(tr.mesh_group, u_expr, u_dot, how).xreplace(loads)
    acc_m = sp.Matrix(acc)
    outs = {"u": u_expr, "u_dot": u_dot, "mesh_force": mesh, "K_m": loads[K_m(t)],
            "T_t": loads[T_t(t)], "T_m": loads[T_m(t)]}
    return EquationsOfMotion(COORDS4.names, q + qd, sp.eye(4), acc_m,
                             sp.Matrix([*qd, *acc]), outs)


def gear4_paper(tr: Transcription | None = None, opts: Options = Options(),
                switches: bool = True) -> EquationsOfMotion:
    """The ``gear4-paper`` variant: eqs. (16)–(19) as printed, as an explicit ODE.

    The one unavoidable repair is made (eq. 19's left side is θ̈4). ``u`` is eq. (7) with the
    constraint (14)–(15) substituted; ``f'(u)`` is read as ``d/dt f(u) = h(u) u̇`` for
    ``opts.mesh_damping="gated"`` and as ``u̇`` for ``"always"``; ``K_m, T_t, T_m`` are eqs. (1),
    (3), (5). Every other printed error is kept behind a switch symbol (:data:`REPAIRS`,
    ``err_*``: 1 = as printed, 0 = repaired); with all switches 0 the right-hand side equals
    ``lagrange.gear4(opts)``. ``switches=False`` returns the purely printed model.

    The form is explicit: ``mass_matrix`` is the identity and ``forcing`` the accelerations.
    """
    return _gear4_paper_cached(tr or transcription(), opts, switches)
