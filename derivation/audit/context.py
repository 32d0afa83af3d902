"""What every check shares: the transcription, Lagrange's models, the procedure, the rows in
the common form, the comparisons and the table values."""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import sympy as sp

from .. import lagrange
from .. import paper as pp
from ..symbols import P
from .compare import Cmp, compare_rows
from .forms import Row, assign_coordinates, lagrange_rows, printed_row, procedure_rows


@dataclass
class Context:
    """Everything the checks share (``brief``: findings need only their ids)."""

    tr: pp.Transcription
    g6: lagrange.EquationsOfMotion
    g4: lagrange.EquationsOfMotion
    mult: lagrange.ConstrainedResult
    proc: dict
    rows6: dict[str, Row]
    rows4: dict[str, Row]
    rowsP: dict[str, Row]
    assign: dict[str, tuple[str, float, str]]
    cmps: list[Cmp]
    values: dict[str, dict[sp.Symbol, sp.Expr]] = field(default_factory=dict)
    #: only the ids matter (linking findings to switches): skip the evidence texts
    brief: bool = False

    def v(self, expr: sp.Expr, table: str = "Table 1") -> float:
        """``expr`` evaluated at the values of ``table``."""
        return float(sp.N(sp.sympify(expr).xreplace(self.values[table])))


@functools.lru_cache(maxsize=1)
def lagrange_models() -> tuple[lagrange.EquationsOfMotion, lagrange.EquationsOfMotion,
                               lagrange.ConstrainedResult, dict[str, Row], dict[str, Row]]:
    """gear6, gear4, the multipliers and their rows (independent of the paper; cached)."""
    g6, g4, mult = lagrange.gear6(), lagrange.gear4(), lagrange.multipliers()
    return g6, g4, mult, lagrange_rows(g6), lagrange_rows(g4)


def build_context(tr: pp.Transcription, brief: bool = False) -> Context:
    """The :class:`Context` of a transcription."""
    g6, g4, mult, rows6, rows4 = lagrange_models()
    proc = pp.paper_procedure(tr)
    rowsP = procedure_rows(tr, proc)
    assign = assign_coordinates(tr)
    cmps: list[Cmp] = []
    for lab in ("8", "9", "10", "11", "12", "13"):
        pr = printed_row(tr, lab)
        cmps += compare_rows(lab, pr, rows6[pr.coord], None)
    for lab in ("16", "17", "18", "19"):
        coord = assign[lab][0]
        pr = printed_row(tr, lab, coord)
        cmps += compare_rows(lab, pr, rows4[coord], rowsP[coord])
    values = {}
    for tab in ("Table 1", "Table 2"):
        vals = {P[k]: (sp.Rational(str(v)) if v.is_Float else v)
                for k, v in tr.binding_values(tab).items()}
        vals.setdefault(P["beta"], sp.pi / 6)  # Table 2 has no β: Figs. 7-8 use π/6 first
        values[tab] = vals
    return Context(tr, g6, g4, mult, proc, rows6, rows4, rowsP, assign, cmps, values, brief)
