"""Deterministic text for the findings: numbers, plain-text titles, equation lists, LaTeX."""

from __future__ import annotations

import re
from collections.abc import Iterable

import sympy as sp

from .. import paper as pp

#: LaTeX of an expression with dotted state names
L = pp.latex


def num(x: object, sig: int = 4) -> str:
    """A number with ``sig`` significant digits (deterministic text)."""
    v = float(sp.N(x)) if not isinstance(x, float | int) else float(x)
    if v == 0:
        return "0"
    s = f"{v:.{sig}g}"
    if "e" in s:
        m, e = s.split("e")
        return f"{m}e{int(e)}"
    return s


_PLAIN = [(r"\bbeta(\d)\b", "β\\1"), (r"\balpha(\d)\b", "α\\1"), (r"\bdelta(\d)\b", "δ\\1"),
          (r"\*\*2\b", "²"), (r"\*\*3\b", "³"), (r"\*", " "), (r"\bbeta\b", "β"),
          (r"\bsigma\b", "σ"), (r"\bpi\b", "π"), (r"\btheta(\d)_ddot\b", "θ̈\\1"),
          (r"\btheta(\d)_dot\b", "θ̇\\1"), (r"\btheta(\d)\b", "θ\\1"), (r"\bx(\d)_dot\b", "ẋ\\1")]


def plain(expr: object) -> str:
    """A short plain-text (Unicode) rendering of an expression or a state name, for titles."""
    s = expr if isinstance(expr, str) else sp.sstr(expr)
    for pat, rep in _PLAIN:
        s = re.sub(pat, rep, s)
    return s


def eq_list(labels: Iterable[str]) -> str:
    """Equation labels, deduplicated and in equation order, comma-separated."""
    return ", ".join(sorted(set(labels), key=eq_key))


def eq_key(label: str) -> tuple:
    """Sort key of an equation label (its first number, then the label)."""
    m = re.search(r"\d+", label)
    return (int(m.group()) if m else 999, label)


def aligned(lines: list[str]) -> str:
    """One LaTeX line, or several in an ``aligned`` environment."""
    if len(lines) == 1:
        return lines[0]
    return r"\begin{aligned}" + r" \\ ".join(lines) + r"\end{aligned}"


def idsafe(name: str) -> str:
    """A name reduced to the characters allowed in a finding id."""
    return re.sub(r"[^A-Za-z0-9_]+", "", name.replace("(", "").replace(")", ""))
