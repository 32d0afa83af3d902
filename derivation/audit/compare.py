"""Coefficient comparisons: printed vs Lagrange (vs the paper's procedure) term by term, and
the classification of each disagreement by the parameters it involves and by its pattern."""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..symbols import P
from .forms import ATOMS, PARAM_ROLE, RADII, Row, same


@dataclass
class Cmp:
    """One compared quantity: ``J`` or the coefficient ``N_a`` of one atom."""

    label: str
    coord: str
    atom: str
    printed: sp.Expr
    derived: sp.Expr
    procedure: sp.Expr | None
    form: str  # "torque" | "acceleration"

    @property
    def agrees(self) -> bool:
        return same(self.printed, self.derived)


def compare_rows(label: str, pr: Row, lr: Row, qr: Row | None) -> list[Cmp]:
    """The comparisons of one equation: ``J`` (torque form) and every atom's coefficient."""
    out: list[Cmp] = []
    if pr.J is not None:
        out.append(Cmp(label, pr.coord, "J", pr.J, lr.J, qr.J if qr else None, "torque"))
        P_, D_, Q_, form = pr.N, lr.N, (qr.N if qr else None), "torque"
    else:
        P_, D_, Q_, form = pr.N, lr.acc(), (qr.acc() if qr else None), "acceleration"
    keys = sorted(set(P_) | set(D_) | (set(Q_) if Q_ else set()),
                  key=lambda k: [n for n, _ in ATOMS + [("1", 0)]].index(k))
    z = sp.Integer(0)
    for k in keys:
        out.append(Cmp(label, pr.coord, k, P_.get(k, z), D_.get(k, z),
                       Q_.get(k, z) if Q_ is not None else None, form))
    return out


def _radius_pattern(printed: sp.Expr, derived: sp.Expr) -> bool:
    """printed is derived with each r² replaced by r (the paper's missing factor r)."""
    d = sp.expand(derived)
    return not same(printed, derived) and same(
        printed, d.xreplace({r**2: r for r in RADII}))


def helix_split(c: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """Split a mesh coefficient into (β-free factor, helix factor with cos β coefficient > 0)."""
    n, d = sp.fraction(sp.together(c))
    n = sp.factor_terms(sp.expand(n))
    indep, dep = n.as_independent(P["beta"], as_Add=False)
    if sp.expand(dep).coeff(sp.cos(P["beta"])).could_extract_minus_sign():
        indep, dep = -indep, sp.expand(-dep)
    return sp.cancel(indep / d), sp.expand(dep)


def classify(c: Cmp) -> tuple[str, str]:
    """(role, pattern) of a disagreeing comparison."""
    if c.atom == "J":
        return "inertia", ("radius-power" if _radius_pattern(c.printed, c.derived) else "other")
    if c.atom == "F":
        if c.derived != 0 and c.printed != 0:
            ratio = sp.cancel(c.printed / c.derived)
            if ratio in RADII or (1 / ratio) in RADII:
                return "mesh", "radius"
            dp, hp = helix_split(c.printed)
            dd, hd = helix_split(c.derived)
            if same(dp, dd) and not same(hp, hd):
                return "mesh", "helix"
        return "mesh", "other"
    if c.atom in ("T_t", "T_m"):
        role = "turbine-torque" if c.atom == "T_t" else "generator-torque"
        return role, ("sign" if same(c.printed, -c.derived) else "other")
    diff = sp.expand(c.printed - c.derived)
    params = sorted({PARAM_ROLE[s.name] for s in diff.free_symbols if s.name in PARAM_ROLE}
                    - ({"inertia"} if c.form == "acceleration" else set()))
    role = params[0] if len(params) == 1 else "coefficient"
    return role, ("radius-power" if _radius_pattern(c.printed, c.derived) else "other")


#: (role, pattern) groups that span equations, and their ids
_CROSS: dict[tuple[str, str], str] = {
    ("inertia", "radius-power"): "effective-inertia",
    ("bearing-stiffness", "radius-power"): "bearing-stiffness",
    ("bearing-damping", "radius-power"): "bearing-damping",
    ("mesh", "radius"): "axial-mesh-radius",
}


def group_id(c: Cmp) -> str:
    """The id of the finding a disagreeing comparison belongs to."""
    role, pattern = classify(c)
    if (role, pattern) in _CROSS:
        return _CROSS[(role, pattern)]
    if role == "mesh" and pattern == "helix":
        return f"eq{c.label}-helix"
    return f"eq{c.label}-{role}"
