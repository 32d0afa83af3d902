"""The printed errors of eqs. (7), (16)–(19) that gear4-paper keeps, each with the switch that
repairs it (``err_*``: 1 = as printed, 0 = repaired)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import sympy as sp

from ..symbols import P, t
from .equations import make_eq
from .notation import S, e_i
from .transcription import Transcription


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
    return tr.with_equation("18", make_eq(eq.lhs, rhs))


def _repair_dg19(tr: Transcription, s: sp.Expr) -> Transcription:
    eq = tr.equations["19"]
    d1, d4 = S["theta1_dot"], S["theta4_dot"]
    terms = [a.xreplace({d1: s * d1 + (1 - s) * d4}) if P["D_g"] in a.free_symbols else a
             for a in sp.Add.make_args(eq.rhs)]
    return tr.with_equation("19", make_eq(eq.lhs, sp.Add(*terms)))


def _repair_ste(tr: Transcription, s: sp.Expr) -> Transcription:
    eq = tr.equations["7"]
    return tr.with_equation("7", make_eq(eq.lhs, eq.rhs - (1 - s) * e_i(t)))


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
