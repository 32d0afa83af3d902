"""The common form of every equation: ``J q̈ = Σ N_a a`` over the atoms ``a`` (states, the mesh
group ``F``, the loads ``T_t(t)``, ``T_m(t)``), for the printed equations, Lagrange's equations
and the paper's own procedure; the roles of the parameters; which coordinate each of the printed
eqs. (16)–(19) is the equation of."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import sympy as sp

from .. import backlash as bl
from .. import lagrange
from .. import paper as pp
from ..physics import Options, excitations
from ..symbols import COORDS6, P, t
from .formatting import L, eq_key

# ---------------------------------------------------------------------------------------------
# Roles of parameters (to classify a difference by what it involves)
# ---------------------------------------------------------------------------------------------
PARAM_ROLE: dict[str, str] = {
    **{n: "inertia" for n in ("I1", "I2", "I3", "I4", "m2", "m3")},
    "K_l": "shaft-stiffness", "K_h": "shaft-stiffness",
    "C_l": "shaft-damping", "C_h": "shaft-damping",
    "k2": "bearing-stiffness", "k3": "bearing-stiffness",
    "c2": "bearing-damping", "c3": "bearing-damping",
    "D_t": "ground-damping", "D_g": "ground-damping",
    "C_m": "mesh", "K_m0": "mesh", "K_0": "mesh", "f_m": "mesh", "sigma": "mesh",
    "e_0": "transmission-error", "f_e": "transmission-error",
    "T_1": "turbine-torque", "T_0": "turbine-torque", "f_i": "turbine-torque",
    "T_m0": "generator-torque", "T_j": "generator-torque", "w_j": "generator-torque",
}
#: the radii of the two gear wheels
RADII = (P["r2"], P["r3"])

# ---------------------------------------------------------------------------------------------
# The common form: J q̈ = Σ N_a a
# ---------------------------------------------------------------------------------------------
#: the atoms (name, expression): states, rates, the mesh group F, the loads
ATOMS: list[tuple[str, sp.Basic]] = (
    [(n, pp.S[n]) for n in COORDS6.names] + [(n + "_dot", pp.S[n + "_dot"]) for n in COORDS6.names]
    + [("F", pp.F), ("T_t", pp.T_t(t)), ("T_m", pp.T_m(t))])
ATOM = dict(ATOMS)
#: LaTeX of each atom ("1": the remainder, "J": the effective inertia)
ATOM_LATEX = {n: L(a) for n, a in ATOMS} | {"F": "F", "T_t": "T_t(t)", "T_m": "T_m(t)",
                                             "1": "1", "J": "J"}


def same(a: sp.Expr | None, b: sp.Expr | None) -> bool:
    """Whether two expressions are equal (rationally simplified; None only equals None)."""
    if a is None or b is None:
        return a is b
    return _same(a, b)


@functools.lru_cache(maxsize=4096)
def _same(a: sp.Expr, b: sp.Expr) -> bool:
    d = sp.expand(a) - sp.expand(b)
    return d == 0 or sp.cancel(sp.together(d)) == 0  # equal expansions settle it


def _coeffs(expr: sp.Expr) -> dict[str, sp.Expr]:
    """Coefficients of the atoms in an expression linear in them ('1': the remainder).

    Memoized on the expression: the repaired transcriptions the audit runs on share most of
    their equations (a new dict each call)."""
    return dict(_coeffs_of(expr))


@functools.lru_cache(maxsize=1024)
def _coeffs_of(expr: sp.Expr) -> dict[str, sp.Expr]:
    e = sp.expand(expr)
    out: dict[str, sp.Expr] = {}
    rest = e
    for name, a in ATOMS:
        c = sp.diff(e, a)
        if c != 0:
            c = sp.together(c)
            out[name] = c
            rest = rest - sp.expand(c * a)
    rest = sp.expand(rest)
    if rest != 0:
        out["1"] = rest
    return out


@dataclass
class Row:
    """One equation in the common form ``J q̈_coord = Σ N_a a`` (``J=None``: acceleration
    form only, ``N`` then holds the acceleration coefficients)."""

    coord: str
    J: sp.Expr | None
    N: dict[str, sp.Expr]

    def acc(self) -> dict[str, sp.Expr]:
        if self.J is None:
            return self.N
        return {k: sp.cancel(v / self.J) for k, v in self.N.items()}


def _torque_form(coord: str, acc: dict[str, sp.Expr]) -> Row:
    """Recover ``J`` as the common denominator of acceleration-form coefficients."""
    dens = {sp.fraction(sp.together(v))[1] for v in acc.values()}
    if len(dens) == 1:
        (J,) = dens
        return Row(coord, J, {k: sp.cancel(v * J) for k, v in acc.items()})
    return Row(coord, None, acc)


@functools.lru_cache(maxsize=512)
def printed_row(tr: pp.Transcription, label: str, coord: str | None = None) -> Row:
    """Printed equation ``label`` in the common form (coefficients substituted, mesh → F).

    Memoized per transcription (which hashes by identity) and on what it reads of it (the
    repaired transcriptions share most equations); do not mutate the result."""
    return _printed_row(tr.equations[label], tuple(tr.coefficients.items()), tr.mesh_group,
                        coord)


@functools.lru_cache(maxsize=512)
def _printed_row(eq: sp.Eq, coefficients: tuple[tuple[str, sp.Expr], ...],
                 mesh_group: sp.Expr, coord: str | None) -> Row:
    a, c = pp.acceleration_on_left(eq)
    rhs = eq.rhs.xreplace({pp.COEF[n]: e for n, e in coefficients})
    rhs = rhs.xreplace({mesh_group: pp.F})
    co = coord or a.name[:-5]
    N = _coeffs(rhs)
    if c == 1:
        return _torque_form(co, N)
    return Row(co, c, N)


def lagrange_rows(eom: lagrange.EquationsOfMotion) -> dict[str, Row]:
    """Lagrange's equations in the common form (mesh force → F, loads → T_t(t), T_m(t))."""
    exc = excitations(Options())
    load = {P["T_1"]: pp.T_t(t) - (exc["T_t"] - P["T_1"]),
            P["T_m0"]: pp.T_m(t) - (exc["T_m"] - P["T_m0"])}
    u = eom.outputs["u"]
    mf = eom.outputs["mesh_force"]
    M = eom.mass_matrix
    out: dict[str, Row] = {}
    n = len(eom.coordinates)
    for k, name in enumerate(eom.coordinates):
        if any(M[k, j] != 0 for j in range(n) if j != k):
            raise ValueError("mass matrix is not diagonal")
        q = eom.states[k]
        du = sp.diff(u, q)
        rest = sp.expand(eom.forcing[k] + du * mf)
        if rest.has(bl.f) or rest.has(bl.h):
            raise ValueError(f"the mesh does not enter row {name} through the mesh force only")
        out[name] = Row(name, M[k, k], _coeffs(rest.xreplace(load) - du * pp.F))
    return out


def procedure_rows(tr: pp.Transcription, proc: dict) -> dict[str, Row]:
    """The paper's procedure in the common form."""
    out: dict[str, Row] = {}
    for name, eq in proc["sums"].items():
        out[name] = Row(name, proc["inertia"][name],
                        _coeffs(eq.rhs.xreplace({tr.mesh_group: pp.F})))
    for lab in ("8", "11"):
        r = printed_row(tr, lab)
        out[r.coord] = r
    return out


def _atoms_of(row: Row) -> set[str]:
    return {k for k in row.N if k != "1"}


def assign_coordinates(tr: pp.Transcription) -> dict[str, tuple[str, float, str]]:
    """For eqs. (16)–(19): the coordinate each one is the equation of, by its right side.

    Each equation is matched to the printed 6-DOF equation (8)–(11) whose atoms it shares most
    (Jaccard index); returns label → (coordinate, index, matched label).
    """
    six = {lab: printed_row(tr, lab) for lab in ("8", "9", "10", "11")}
    out: dict[str, tuple[str, float, str]] = {}
    for lab in ("16", "17", "18", "19"):
        r = printed_row(tr, lab)
        a = _atoms_of(r)
        best = max(six.items(), key=lambda kv: (
            len(a & _atoms_of(kv[1])) / max(1, len(a | _atoms_of(kv[1]))), -eq_key(kv[0])[0]))
        b = _atoms_of(best[1])
        out[lab] = (best[1].coord, len(a & b) / max(1, len(a | b)), best[0])
    return out


def row_expr(r: Row) -> sp.Expr:
    """Right side ``Σ N_a a`` of a common-form row (torque form)."""
    return sp.Add(*[c * (ATOM[k] if k in ATOM else 1) for k, c in r.N.items()])
