"""The equation audit: the paper as printed vs. its own procedure vs. Lagrange's equations.

Every finding is the outcome of a check that runs on a :class:`~.paper.Transcription`:

* **symbolic** — the printed eqs. (8)–(13) against ``lagrange.gear6()`` and the printed
  eqs. (16)–(19) against the paper's own reduction (:func:`paper.paper_procedure`) and against
  ``lagrange.gear4()``. All three are brought to one form: the mesh group
  ``C_m f'(u) + K_m(t) f(u)`` (Lagrange: the mesh force ``K_m f(u) + C_m h(u) u̇``) is one
  symbol ``F``, the loads are the atoms ``T_t(t)``, ``T_m(t)``, and each equation is written
  ``J q̈ = Σ N_a · a`` over the atoms ``a`` (states, ``F``, ``T_t``, ``T_m``), with ``J`` the
  effective inertia (for eqs. 16–19: the common denominator of the printed coefficients).
  ``J`` and every ``N_a`` are compared; each mesh coefficient is split (``as_independent``)
  into its β-free factor and its helix factor. Differences are classified by the parameters
  they involve (inertia, bearing stiffness, …) and by their pattern (``m r`` for ``m r²``, a
  spurious radius, the helix sign, a sign flip).
* **dimension** — every sum of every printed equation and coefficient definition is checked
  for homogeneity (:mod:`.dimensions`), with ``f'(u)`` read both ways.
* **physics** — numeric and symbolic checks of consequences: the steady power flow of the
  6-DOF model (which sign of ``T_m`` makes the generator absorb power), the rigid-body mode,
  what the no-slip constraint does to the bearing springs, the symmetry of the printed mesh
  stiffness, the singularity of eq. (4).
* **consistency** — the text, glossary, tables and captions: names with two meanings, a
  quantity spelled two ways, a "where …" clause describing symbols its equation lacks, symbols
  used and never given a value, values given and never used, table rows whose quantity has
  another dimension, caption values vs tables, claims of the text (averages, frequencies,
  dependences, rankings) vs the equations.

:func:`run_audit` returns the findings; :func:`write_reports` writes ``AUDIT.md`` and
``audit.json`` deterministically.
"""

from __future__ import annotations

import functools
import json
import re
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import sympy as sp

from . import backlash as bl
from . import lagrange
from . import paper as pp
from .dimensions import FPRIME_READINGS, Dim, DimensionChecker, Inhomogeneous, paper_dimensions
from .physics import Options, excitations
from .symbols import COORDS4, COORDS6, DIMENSION, P, t

SEVERITIES = ("error", "warning", "info")
KINDS = ("symbolic", "dimension", "physics", "consistency")


@dataclass(frozen=True)
class Finding:
    """One result of the audit.

    Attributes
    ----------
    id
        stable slug (``"effective-inertia"``, ``"eq18-helix"`` …).
    equation
        where: ``"18"``, ``"11 vs 19"``, ``"17, 18"``, ``"Table 1"`` …
    kind
        ``"symbolic" | "dimension" | "physics" | "consistency"``.
    severity
        ``"error" | "warning" | "info"``.
    title
        one line.
    printed, derived
        the printed form and the derived (Lagrange / consistent) form, LaTeX.
    evidence
        what the check computed (LaTeX and text; Markdown tables allowed).
    consequence
        what it changes, with numbers at Table 1 / Table 2 values where it helps.
    switch
        the gear4-paper switch that repairs it (``err_*``), or None.
    """

    id: str
    equation: str
    kind: str
    severity: str
    title: str
    printed: str = ""
    derived: str = ""
    evidence: str = ""
    consequence: str = ""
    switch: str | None = None

    def to_dict(self) -> dict:
        return asdict(self)


# ---------------------------------------------------------------------------------------------
# Formatting
# ---------------------------------------------------------------------------------------------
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


def _eqs(labels: Iterable[str]) -> str:
    return ", ".join(sorted(set(labels), key=_eqkey))


def _eqkey(label: str) -> tuple:
    m = re.search(r"\d+", label)
    return (int(m.group()) if m else 999, label)


def _aligned(lines: list[str]) -> str:
    if len(lines) == 1:
        return lines[0]
    return r"\begin{aligned}" + r" \\ ".join(lines) + r"\end{aligned}"


def _text(s: str) -> str:
    return r"\text{" + s.replace("_", r"\_") + "}"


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
_GEOMETRY = {P["r2"], P["r3"], P["beta"]}
_RADII = (P["r2"], P["r3"])

# ---------------------------------------------------------------------------------------------
# The common form: J q̈ = Σ N_a a
# ---------------------------------------------------------------------------------------------
_ATOMS: list[tuple[str, sp.Basic]] = (
    [(n, pp.S[n]) for n in COORDS6.names] + [(n + "_dot", pp.S[n + "_dot"]) for n in COORDS6.names]
    + [("F", pp.F), ("T_t", pp.T_t(t)), ("T_m", pp.T_m(t))])
_ATOM = dict(_ATOMS)
_ATOM_LATEX = {n: L(a) for n, a in _ATOMS} | {"F": "F", "T_t": "T_t(t)", "T_m": "T_m(t)",
                                              "1": "1", "J": "J"}


def _same(a: sp.Expr | None, b: sp.Expr | None) -> bool:
    if a is None or b is None:
        return a is b
    return sp.cancel(sp.together(sp.expand(a) - sp.expand(b))) == 0


def _coeffs(expr: sp.Expr) -> dict[str, sp.Expr]:
    """Coefficients of the atoms in an expression linear in them ('1': the remainder)."""
    e = sp.expand(expr)
    out: dict[str, sp.Expr] = {}
    rest = e
    for name, a in _ATOMS:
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

    Memoized per transcription (which hashes by identity); do not mutate the result."""
    eq = tr.equations[label]
    a, c = pp.acceleration_on_left(eq)
    rhs = eq.rhs.xreplace({pp.COEF[n]: e for n, e in tr.coefficients.items()})
    rhs = rhs.xreplace({tr.mesh_group: pp.F})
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
            len(a & _atoms_of(kv[1])) / max(1, len(a | _atoms_of(kv[1]))), -_eqkey(kv[0])[0]))
        b = _atoms_of(best[1])
        out[lab] = (best[1].coord, len(a & b) / max(1, len(a | b)), best[0])
    return out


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
        return _same(self.printed, self.derived)


def _compare_rows(label: str, pr: Row, lr: Row, qr: Row | None) -> list[Cmp]:
    out: list[Cmp] = []
    if pr.J is not None:
        out.append(Cmp(label, pr.coord, "J", pr.J, lr.J, qr.J if qr else None, "torque"))
        P_, D_, Q_, form = pr.N, lr.N, (qr.N if qr else None), "torque"
    else:
        P_, D_, Q_, form = pr.N, lr.acc(), (qr.acc() if qr else None), "acceleration"
    keys = sorted(set(P_) | set(D_) | (set(Q_) if Q_ else set()),
                  key=lambda k: [n for n, _ in _ATOMS + [("1", 0)]].index(k))
    z = sp.Integer(0)
    for k in keys:
        out.append(Cmp(label, pr.coord, k, P_.get(k, z), D_.get(k, z),
                       Q_.get(k, z) if Q_ is not None else None, form))
    return out


# ---------------------------------------------------------------------------------------------
# Context: everything the checks share
# ---------------------------------------------------------------------------------------------
@dataclass
class Context:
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
        return float(sp.N(sp.sympify(expr).xreplace(self.values[table])))


@functools.lru_cache(maxsize=1)
def _lagrange() -> tuple[lagrange.EquationsOfMotion, lagrange.EquationsOfMotion,
                         lagrange.ConstrainedResult, dict[str, Row], dict[str, Row]]:
    g6, g4, mult = lagrange.gear6(), lagrange.gear4(), lagrange.multipliers()
    return g6, g4, mult, lagrange_rows(g6), lagrange_rows(g4)


def _context(tr: pp.Transcription, brief: bool = False) -> Context:
    g6, g4, mult, rows6, rows4 = _lagrange()
    proc = pp.paper_procedure(tr)
    rowsP = procedure_rows(tr, proc)
    assign = assign_coordinates(tr)
    cmps: list[Cmp] = []
    for lab in ("8", "9", "10", "11", "12", "13"):
        pr = printed_row(tr, lab)
        cmps += _compare_rows(lab, pr, rows6[pr.coord], None)
    for lab in ("16", "17", "18", "19"):
        coord = assign[lab][0]
        pr = printed_row(tr, lab, coord)
        cmps += _compare_rows(lab, pr, rows4[coord], rowsP[coord])
    values = {}
    for tab in ("Table 1", "Table 2"):
        vals = {P[k]: (sp.Rational(str(v)) if v.is_Float else v)
                for k, v in tr.binding_values(tab).items()}
        vals.setdefault(P["beta"], sp.pi / 6)  # Table 2 has no β: Figs. 7-8 use π/6 first
        values[tab] = vals
    return Context(tr, g6, g4, mult, proc, rows6, rows4, rowsP, assign, cmps, values, brief)


# ---------------------------------------------------------------------------------------------
# Symbolic comparison → findings
# ---------------------------------------------------------------------------------------------
def _radius_pattern(printed: sp.Expr, derived: sp.Expr) -> bool:
    """printed is derived with each r² replaced by r (the paper's missing factor r)."""
    d = sp.expand(derived)
    return not _same(printed, derived) and _same(
        printed, d.xreplace({r**2: r for r in _RADII}))


def _helix_split(c: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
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
            if ratio in _RADII or (1 / ratio) in _RADII:
                return "mesh", "radius"
            dp, hp = _helix_split(c.printed)
            dd, hd = _helix_split(c.derived)
            if _same(dp, dd) and not _same(hp, hd):
                return "mesh", "helix"
        return "mesh", "other"
    if c.atom in ("T_t", "T_m"):
        role = "turbine-torque" if c.atom == "T_t" else "generator-torque"
        return role, ("sign" if _same(c.printed, -c.derived) else "other")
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


def _group_id(c: Cmp) -> str:
    role, pattern = classify(c)
    if (role, pattern) in _CROSS:
        return _CROSS[(role, pattern)]
    if role == "mesh" and pattern == "helix":
        return f"eq{c.label}-helix"
    return f"eq{c.label}-{role}"


def _coef_names(tr: pp.Transcription, label: str, atom: str) -> list[str]:
    """The printed coefficient symbols multiplying ``atom`` in eq. ``label`` (β2, δ1 …)."""
    eq = tr.equations[label]
    rhs = eq.rhs.xreplace({tr.mesh_group: pp.F})
    if atom == "J":
        return []
    c = sp.diff(sp.expand(rhs), _ATOM[atom]) if atom in _ATOM else sp.Integer(0)
    return sorted((s.name for s in c.free_symbols if s in pp.COEF.values()),
                  key=pp.COEFFICIENT_NAMES.index)


def _coef_latex(name: str) -> str:
    return L(pp.COEF[name])


def _cmp_line(c: Cmp, which: str) -> str:
    e = {"printed": c.printed, "derived": c.derived, "procedure": c.procedure}[which]
    if c.atom == "J":
        return rf"\text{{eq. ({c.label}): }} J_{{{c.coord[-1]}}} = {L(e)}"
    return rf"\text{{eq. ({c.label}): }} [{_ATOM_LATEX[c.atom]}]\; {L(e)}"


def _symbolic_findings(ctx: Context) -> list[Finding]:
    groups: dict[str, list[Cmp]] = {}
    for c in ctx.cmps:
        if not c.agrees:
            groups.setdefault(_group_id(c), []).append(c)
    out: list[Finding] = []
    for gid in sorted(groups):
        cs = groups[gid]
        if ctx.brief:
            out.append(Finding(gid, "", "symbolic", "error", ""))
            continue
        maker = _MAKERS.get(gid) or _MAKERS.get(re.sub(r"^eq\d+-", "eq*-", gid))
        out.append((maker or _generic_symbolic)(ctx, gid, cs))
    return out


def _generic_symbolic(ctx: Context, gid: str, cs: list[Cmp]) -> Finding:
    labels = sorted({c.label for c in cs}, key=_eqkey)
    ref = "Lagrange's equations (gear6)" if int(labels[0]) <= 13 else "Lagrange's equations (gear4)"
    ev = []
    for c in cs:
        diff = sp.cancel(sp.together(sp.expand(c.printed - c.derived)))
        ev.append(rf"\text{{eq. ({c.label}), }} [{_ATOM_LATEX[c.atom]}]:\;"
                  rf" \text{{printed}} - \text{{Lagrange}} = {L(diff)}")
        if c.procedure is not None:
            ev[-1] += (r"\quad(\text{procedure } " + ("=" if _same(c.procedure, c.printed)
                                                      else r"\neq") + r" \text{ printed})")
    atoms = ", ".join(sorted({c.atom for c in cs}))
    return Finding(
        gid, _eqs(labels), "symbolic", "error",
        f"eq. ({', '.join(labels)}): the {classify(cs[0])[0].replace('-', ' ')} term(s) "
        f"[{atoms}] differ from {ref}",
        _aligned([_cmp_line(c, "printed") for c in cs]),
        _aligned([_cmp_line(c, "derived") for c in cs]),
        "$$" + _aligned(ev) + "$$\n\nForm compared: " + cs[0].form
        + " form (J q̈ = Σ N·atom; [a] is the coefficient of atom a).",
        "The printed equation does not follow from the energies, dissipation and loads of "
        "the model; results computed from it differ by these terms.")


def _procedure_table(ctx: Context) -> str:
    """The four ways of adding (12)–(13) to (9)–(10): which parts agree with Lagrange."""
    tr = ctx.tr
    g6 = ctx.rows6
    repaired = tr
    for lab in ("12", "13"):
        eq = tr.equations[lab]
        rhs = eq.rhs.xreplace({tr.mesh_group: pp.F})
        cF = sp.diff(rhs, pp.F)
        coord = pp.acceleration_on_left(eq)[0].name[:-5]
        rhs = sp.expand(rhs - cF * pp.F + g6[coord].N.get("F", 0) * pp.F)
        repaired = repaired.with_equation(lab, pp.make_eq(eq.lhs, rhs.xreplace({pp.F: tr.mesh_group})))
    cells = {}
    for vw in (False, True):
        for rep in (False, True):
            proc = pp.paper_procedure(repaired if rep else tr, virtual_work=vw)
            rows = procedure_rows(tr, proc)
            parts = []
            for nm, atom_of in (("inertia", lambda i: "J"), ("bearing stiffness", lambda i: f"theta{i}"),
                                ("bearing damping", lambda i: f"theta{i}_dot"), ("mesh", lambda i: "F")):
                ok = True
                for i in (2, 3):
                    co = f"theta{i}"
                    a = atom_of(i)
                    pr, lr = rows[co], ctx.rows4[co]
                    if a == "J":
                        ok &= _same(pr.J, lr.J)
                    else:
                        ok &= _same(pr.N.get(a, 0), lr.N.get(a, 0))
                parts.append(("✓ " if ok else "✗ ") + nm)
            same_printed = all(_same(rows[f"theta{i}"].J, printed_row(tr, lab, f"theta{i}").J)
                               for i, lab in ((2, "17"), (3, "18")))
            cells[(vw, rep)] = ", ".join(parts) + (" — the printed J" if same_printed else "")
    head = ("| (12)–(13) added to (9)–(10) … | (12)–(13) as printed (r·F·sin β) "
            "| (12)–(13) with Lagrange's axial force (F·sin β) |\n|---|---|---|\n")
    return head + "\n".join(
        f"| {name} | {cells[(vw, False)]} | {cells[(vw, True)]} |"
        for vw, name in ((False, "literally (as the text says)"),
                         (True, "× r first (virtual work δx = r δθ)")))


def _inertia_finding(ctx: Context, gid: str, cs: list[Cmp]) -> Finding:
    Js = [c for c in cs if c.atom == "J"]
    labels = sorted({c.label for c in Js}, key=_eqkey)
    names = {lab: [n for n in pp.COEFFICIENT_NAMES
                   if n in {s.name for s in ctx.tr.equations[lab].rhs.free_symbols}]
             for lab in labels}
    ev = []
    for c in Js:
        ev.append(rf"\text{{eq. ({c.label}): }} {L(c.printed)} - \left({L(c.derived)}\right) = "
                  rf"{L(sp.factor(sp.expand(c.printed - c.derived)))},\quad"
                  + (r"\text{procedure} = \text{printed}" if _same(c.procedure, c.printed)
                     else r"\text{procedure} \neq \text{printed}"))
    cons = []
    for c in Js:
        a, b = ctx.v(c.printed), ctx.v(c.derived)
        r = a / b
        s = (f"eq. ({c.label}): printed {num(a)} kg m² vs {num(b)} kg m²"
             + (" — identical at these values (the radius is 1 m, so r = r² hides the error)"
                if abs(r - 1) < 1e-12 else
                f" — a factor {num(r)} too large: the wheel's accelerations come out "
                f"{num(1 / r)} of Lagrange's and its natural frequencies (∝ 1/√J) a factor "
                f"{num(r ** 0.5)} too low"))
        cons.append(s)
    coefs = "; ".join(f"eq. ({lab}): " + ", ".join(f"${_coef_latex(n)}$" for n in names[lab])
                      for lab in labels)
    return Finding(
        gid, _eqs(labels), "symbolic", "error",
        "Effective inertia of the gear wheels: I + m r printed where the constraint gives I + m r²",
        _aligned([_cmp_line(c, "printed") for c in Js]),
        _aligned([_cmp_line(c, "derived") for c in Js]),
        "$$" + _aligned(ev) + "$$\n\nThe printed denominators of " + coefs + " are the "
        "effective inertias. The paper's own procedure reproduces them; Lagrange's equations "
        "under x = r θ give I + m r² (the kinetic energy ½ m ẋ² = ½ m r² θ̇²). The sums "
        "I + m r are not dimensionally homogeneous (kg m² + kg m, see the dimension findings). "
        "Why the procedure gives them — which of the four ways of adding the axial equations "
        "to the torsional ones reproduces Lagrange:\n\n" + _procedure_table(ctx) + "\n\n"
        "The paper adds a force equation (N) to a torque equation (N m) without the factor r "
        "that the virtual work δx = r δθ requires, and eqs. (12)–(13) carry a spurious r in "
        "front of the axial mesh force: the two errors cancel in the mesh term but not in the "
        "inertia, stiffness and damping terms.",
        "At Table 1 values: " + "; ".join(cons) + ".")


def _bearing_finding(ctx: Context, gid: str, cs: list[Cmp]) -> Finding:
    what = "stiffness" if "stiffness" in gid else "damping"
    sym = "k" if what == "stiffness" else "c"
    labels = sorted({c.label for c in cs}, key=_eqkey)
    pl, dl, ev, cons = [], [], [], []
    for c in cs:
        names = _coef_names(ctx.tr, c.label, c.atom)
        Jd = ctx.rows4[c.coord].J
        sign = -1 if c.printed.could_extract_minus_sign() else 1
        for n in names:
            pl.append(rf"{_coef_latex(n)} = {L(ctx.tr.coefficients[n])}")
            dl.append(rf"{_coef_latex(n)} = {L(sign * c.derived / Jd)}")
        diff = sp.factor(sp.expand(c.printed - c.derived))
        ev.append(rf"\text{{eq. ({c.label}), }} [{_ATOM_LATEX[c.atom]}]:\; {L(c.printed)} - "
                  rf"\left({L(c.derived)}\right) = {L(diff)}")
        bp = sp.expand(c.printed - ctx.rowsP[c.coord].N.get(c.atom, 0))
        ev[-1] += (r",\quad \text{procedure} = \text{printed}" if bp == 0
                   else r",\quad \text{procedure} \neq \text{printed}")
        term_p = [a for a in sp.Add.make_args(sp.expand(-c.printed))
                  if any(s.name.startswith(sym) and s.name[1:] in "23" for s in a.free_symbols)]
        term_d = [a for a in sp.Add.make_args(sp.expand(-c.derived))
                  if any(s.name.startswith(sym) and s.name[1:] in "23" for s in a.free_symbols)]
        if term_p and term_d:
            a, b = ctx.v(term_p[0]), ctx.v(term_d[0])
            cons.append(f"eq. ({c.label}): ${L(term_p[0])}$ = {num(a)} vs ${L(term_d[0])}$ = "
                        f"{num(b)}" + (" (identical: r = 1 m)" if abs(a - b) < 1e-15 else
                                       f" ({num(a / b)}× too large)"))
    unit = "N m/rad" if what == "stiffness" else "N m s/rad"
    return Finding(
        gid, _eqs(labels), "symbolic", "error",
        f"Bearing {what} referred to the wheel rotation: {sym} r printed where the constraint "
        f"gives {sym} r²",
        _aligned(pl), _aligned(dl),
        "$$" + _aligned(ev) + "$$\n\nTorque-form coefficients (J θ̈ = Σ N·atom). Under x = r θ "
        f"the bearing {'potential ½ k x²' if what == 'stiffness' else 'dissipation ½ c ẋ²'} "
        f"becomes ½ {sym} r² θ{'²' if what == 'stiffness' else '̇²'}: a torsional "
        f"{what} {sym} r² to ground. The printed {sym} r is a "
        f"{'force' if what == 'stiffness' else 'force per speed'}, added to the shaft "
        f"{what} (a torque per rad): the sum is inhomogeneous. Same cause as "
        "`effective-inertia` (the axial equation added to the torsional one without the factor r).",
        f"At Table 1 values ({unit}): " + "; ".join(cons) + ".")


def _helix_finding(ctx: Context, gid: str, cs: list[Cmp]) -> Finding:
    (c,) = [x for x in cs if x.atom == "F"]
    dp, hp = _helix_split(c.printed)
    dd, hd = _helix_split(c.derived)
    dq, hq = _helix_split(c.procedure) if c.procedure is not None else (None, None)
    names = _coef_names(ctx.tr, c.label, "F")
    b = P["beta"]
    vals = {b: ctx.values["Table 1"][b]}
    a1, a2 = float(hp.xreplace(vals)), float(hd.xreplace(vals))
    other = [x for x in ctx.cmps if x.label != c.label and x.atom == "F" and x.label in
             ("16", "17", "18", "19")]
    ok_other = [x.label for x in other if x.agrees or _same(_helix_split(x.printed)[1],
                                                           _helix_split(x.derived)[1])]
    u4 = ctx.proc["u"]
    du = sp.factor_terms(sp.diff(u4, pp.S[c.coord]))
    return Finding(
        gid, c.label, "symbolic", "error",
        f"Helix factor of the mesh term of eq. ({c.label}): {plain(hp)} printed where the "
        f"constraint gives {plain(hd)}",
        rf"{', '.join(_coef_latex(n) for n in names)}\,F\,\left({L(hp)}\right)",
        rf"{', '.join(_coef_latex(n) for n in names)}\,F\,\left({L(hd)}\right)",
        "$$" + _aligned([
            rf"\text{{printed: }} [F] = {L(c.printed)},\quad \beta\text{{-free}} = {L(dp)},\;"
            rf" \text{{helix}} = {L(hp)}",
            rf"\text{{Lagrange: }} [F] = {L(c.derived)},\quad \beta\text{{-free}} = {L(dd)},\;"
            rf" \text{{helix}} = {L(hd)}",
            (rf"\text{{procedure: }} \beta\text{{-free}} = {L(dq)},\; \text{{helix}} = {L(hq)}"
             if dq is not None else r"\text{procedure: n/a}"),
            rf"\partial u/\partial {L(pp.S[c.coord])} = {L(du)}\;\text{{(eq. 7 with x = r}}\theta)",
        ]) + "$$\n\nThe β-free factors agree; the helix factor is the derivative of the mesh "
        "deflection u with respect to this wheel's angle (the virtual work of the mesh force), "
        "and both Lagrange and the paper's own procedure (eq. 13's +r3 F sin β added to eq. 10's "
        "−r3 F cos β) give " + f"${L(hd)}$" + ". "
        + (f"The other wheel's factor (eq. {', '.join(ok_other)}) is right." if ok_other else ""),
        f"At β = π/6 (Table 1): printed {num(a1)} vs {num(a2)} — the mesh torque on gear wheel 2 "
        f"is {num(a1 / a2)}× too large. The printed mesh torque is no longer the virtual work of "
        "one mesh force, so the mesh stiffness matrix becomes non-symmetric (see "
        "`eq18-mesh-nonconservative`).")


def _ground_damping_finding(ctx: Context, gid: str, cs: list[Cmp]) -> Finding:
    lab = cs[0].label
    ev = []
    for c in cs:
        ev.append(rf"[{_ATOM_LATEX[c.atom]}]:\; \text{{printed }} {L(c.printed)},\;"
                  rf" \text{{Lagrange }} {L(c.derived)}"
                  + (rf",\; \text{{procedure }} {L(c.procedure)}" if c.procedure is not None else ""))
    other, note, cons = _eq11_19_comparison(ctx), "", ""
    if lab in ("11", "19"):
        note = "\n\nThe two printed generator equations, eq. (11)/I4 against eq. (19):\n\n" + other
    prm = sorted({s.name for c in cs for s in sp.expand(c.printed - c.derived).free_symbols
                  if PARAM_ROLE.get(s.name) == "ground-damping"})
    if lab == "19":
        u4 = ctx.proc["u"]
        ratio = sp.factor(sp.cancel(-sp.diff(u4, pp.S["theta2"]) / sp.diff(u4, pp.S["theta3"])))
        rho = abs(ctx.v(ratio))
        title = "Eq. (19): the generator damping acts on the turbine speed θ̇1 instead of θ̇4"
        cons = (f"With the mesh in contact (u̇ ≈ 0) the 4-DOF kinematics give θ̇3/θ̇2 = {plain(ratio)} "
                f"(= {num(ctx.v(ratio))} at Table 1, see `constraint-gear-ratio`) and θ̇4 ≈ θ̇3, "
                f"θ̇1 ≈ θ̇2: the printed torque −D_g θ̇1 then has the opposite sign of −D_g θ̇4 "
                f"and 1/{num(rho)} of its size. Instead of damping the generator it drives it "
                "with a torque proportional to the turbine speed.")
    elif lab == "11":
        title = "Eq. (11): the generator damping is printed as D_t (the turbine's) instead of D_g"
        v1 = ctx.values["Table 1"]
        cons = (f"D_t = {num(v1[P['D_t']])} vs D_g = {num(v1[P['D_g']])} at Table 1: numerically "
                "close, but eq. (11) then has no generator damping parameter at all and D_g "
                "(defined in the text after eq. 11) is used in none of eqs. (8)–(11).")
    else:
        title = f"Eq. ({lab}): damping to ground differs from Lagrange ({', '.join(prm)})"
        cons = "The ground damping of this equation does not follow from the dissipation function."
    return Finding(
        gid, "11 vs 19" if lab == "11" else lab, "symbolic", "error", title,
        _aligned([_cmp_line(c, "printed") for c in cs]),
        _aligned([_cmp_line(c, "derived") for c in cs]),
        "$$" + _aligned(ev) + "$$" + note, cons)


def _eq11_19_comparison(ctx: Context) -> str:
    """Markdown table: eq. (11)/I4 vs eq. (19) vs Lagrange, atom by atom."""
    r11 = printed_row(ctx.tr, "11").acc()
    coord19 = ctx.assign["19"][0]
    r19 = printed_row(ctx.tr, "19", coord19).acc()
    rl = ctx.rows4[coord19].acc()
    keys = sorted(set(r11) | set(r19) | set(rl), key=lambda k: list(_ATOM).index(k)
                  if k in _ATOM else 99)
    z = sp.Integer(0)
    lines = ["| atom | eq. (11) / I4 | eq. (19) | Lagrange |", "|---|---|---|---|"]
    for k in keys:
        a, b, c = r11.get(k, z), r19.get(k, z), rl.get(k, z)
        if _same(a, b) and _same(b, c):
            continue
        lines.append(f"| ${_ATOM_LATEX[k]}$ | ${L(a)}$ | ${L(b)}$ | ${L(c)}$ |")
    return "\n".join(lines)


def _generator_torque_finding(ctx: Context, gid: str, cs: list[Cmp]) -> Finding:
    (c,) = [x for x in cs if x.atom == "T_m"]
    pf_p = steady_power_flow(ctx, "printed")
    pf_l = steady_power_flow(ctx, "lagrange")

    def row(name: str, pf: dict) -> str:
        return (f"| {name} | {num(pf['omega'])} | {num(pf['theta4_dot'])} | {num(pf['P_turbine'])} "
                f"| {num(pf['P_generator'])} | {num(pf['P_dissipated'])} |")

    table = ("| model (Table 1, mean loads T_1 = T(0), T_m0 = T_m(0)) | θ̇1 [rad/s] | θ̇4 [rad/s] "
             "| turbine power T_t θ̇1 [W] | power of the T_m term on θ4 [W] | dissipated [W] |\n"
             "|---|---|---|---|---|---|\n" + row("printed eqs. (8)–(13)", pf_p) + "\n"
             + row("Lagrange gear6 (+T_m on θ4)", pf_l))
    motoring = pf_p["P_generator"] > 0
    return Finding(
        gid, "11 vs 19", "physics", "error",
        "Sign of the generator torque: eq. (11) prints −T_m, eq. (19) +T_m; with −T_m the "
        "generator motors" if motoring else "Sign of the generator torque in eq. (11) differs "
        "from eq. (19) and Lagrange",
        rf"\text{{eq. (11): }} {L(ctx.tr.equations['11'])}",
        _aligned([rf"\text{{eq. (19): }} {L(ctx.tr.equations['19'].rhs)}",
                  rf"\text{{Lagrange: }} I_4 \ddot\theta_4 = {L(_row_expr(ctx.rows6['theta4']))}"]),
        "Power-flow check: steady rotation of the 6-DOF model under the mean loads (the rigid-body "
        "mode, θ̇1 = θ̇2 = Ω, θ̇3 = θ̇4 = −(r2/r3) Ω, all accelerations zero), solved from the "
        "printed eqs. (8)–(13) and from Lagrange's gear6:\n\n" + table + "\n\n"
        "Eq. (11) against eq. (19) atom by atom:\n\n" + _eq11_19_comparison(ctx),
        (f"With eq. (11) the generator torque feeds {num(pf_p['P_generator'])} W into the drivetrain "
         "(a motor): turbine and generator both drive, and all power is dissipated in the dampers. "
         f"With +T_m the generator absorbs {num(-pf_l['P_generator'])} W. gear6/gear4 and "
         "gear4-paper use +T_m (eq. 19)." if motoring else
         "The sign differs from eq. (19)."))


def _row_expr(r: Row) -> sp.Expr:
    """Right side ``Σ N_a a`` of a common-form row (torque form)."""
    return sp.Add(*[c * (_ATOM[k] if k in _ATOM else 1) for k, c in r.N.items()])


def _axial_radius_finding(ctx: Context, gid: str, cs: list[Cmp]) -> Finding:
    labels = sorted({c.label for c in cs}, key=_eqkey)
    ev = [rf"\text{{eq. ({c.label}): }} {L(c.printed)} \,/\, \left({L(c.derived)}\right) = "
          rf"{L(sp.cancel(c.printed / c.derived))}" for c in cs]
    cons = "; ".join(f"eq. ({c.label}): × {num(ctx.v(sp.cancel(c.printed / c.derived)))}"
                     for c in cs)
    return Finding(
        gid, _eqs(labels), "symbolic", "error",
        "Eqs. (12)–(13): a radius multiplies the axial mesh force in a force balance",
        _aligned([_cmp_line(c, "printed") for c in cs]),
        _aligned([_cmp_line(c, "derived") for c in cs]),
        "$$" + _aligned(ev) + "$$\n\nThe axial component of the mesh force is F sin β "
        "(∂u/∂x = ±sin β); a radius turns it into a torque (N m) in an equation of forces (N) "
        "— see the dimension findings.",
        f"At Table 1 values the axial mesh force is scaled by {cons} (wheel 1 unaffected because "
        "r2 = 1 m). In the 4-DOF reduction this r cancels against the missing r of the "
        "addition (see `effective-inertia`), so eqs. (17)–(18)'s mesh terms come out right "
        "by accident.")


_MAKERS: dict[str, Callable[[Context, str, list[Cmp]], Finding]] = {
    "effective-inertia": _inertia_finding,
    "bearing-stiffness": _bearing_finding,
    "bearing-damping": _bearing_finding,
    "axial-mesh-radius": _axial_radius_finding,
    "eq*-helix": _helix_finding,
    "eq*-ground-damping": _ground_damping_finding,
    "eq*-generator-torque": _generator_torque_finding,
}


def printed_model_symbols(tr: pp.Transcription) -> set[sp.Symbol]:
    """Free symbols of the printed 4-DOF model (eqs. 16–19 and every definition they use).

    Closure over the definitions: the coefficients under eq. (19), the time functions of
    eqs. (1), (2), (3), (5), the mesh displacement of eq. (7) and the constraint (14)–(15).
    Eq. (4) is not used (the tables give T_1 as T(0)). States and t are excluded.
    """
    defs: dict[sp.Basic, sp.Expr] = {pp.COEF[n]: e for n, e in tr.coefficients.items()}
    for lab in ("1", "2", "3", "5", "7", "14", "15"):
        eq = tr.equations[lab]
        defs[eq.lhs] = eq.rhs
    defs[pp.u] = tr.equations["7"].rhs.xreplace(pp.eq7_reading(tr))
    todo = [tr.equations[lab].rhs for lab in ("16", "17", "18", "19")]
    seen: set[sp.Basic] = set()
    syms: set[sp.Symbol] = set()
    while todo:
        e = todo.pop()
        for a in pp.printed_atoms(e):
            if a in seen:
                continue
            seen.add(a)
            if a in defs:
                todo.append(defs[a])
            elif isinstance(a, bl.f):  # the dead zone of eq. (6)
                todo.append(tr.equations["6"].rhs)
            elif isinstance(a, sp.Symbol):
                syms.add(a)
    states = set(pp.S.values()) | {pp.x1, pp.u, pp.u_i, t}
    return syms - states


def _lhs_findings(ctx: Context) -> list[Finding]:
    """Eqs. (16)–(19) must have θ̈1 … θ̈4 on their left, one each."""
    out = []
    for lab in ("16", "17", "18", "19"):
        a, _ = pp.acceleration_on_left(ctx.tr.equations[lab])
        coord, jac, matched = ctx.assign[lab]
        if a.name != coord + "_ddot":
            same = [k for k in ("16", "17", "18", "19") if k != lab and
                    pp.acceleration_on_left(ctx.tr.equations[k])[0] == a]
            lhs = {pp.acceleration_on_left(ctx.tr.equations[k])[0].name for k in
                   ("16", "17", "18", "19")}
            missing = sorted({f"theta{i}_ddot" for i in range(1, 5)} - lhs)
            out.append(Finding(
                f"eq{lab}-lhs", lab, "symbolic", "error",
                f"Eq. ({lab}) has {plain(a.name)} on its left; it is the equation of {plain(coord)}",
                rf"{L(a)} = \ldots", rf"{L(pp.S[coord + '_ddot'])} = \ldots",
                f"The left sides of eqs. (16)–(19) are {', '.join(plain(x) for x in sorted(lhs))}: "
                + (f"eq. ({', '.join(same)}) already has ${L(a)}$; " if same else "")
                + (f"no equation has {', '.join(plain(x) for x in missing)}. " if missing else "")
                + f"Eq. ({lab})'s right side shares {num(jac, 3)} of its atoms (Jaccard index) "
                f"with eq. ({matched}), the printed equation of {plain(coord)}.",
                "As printed, (16)–(19) is not an ODE system (two equations for one acceleration, "
                "none for another). gear4-paper makes this one unavoidable repair."))
    return out


def _u_findings(ctx: Context) -> list[Finding]:
    """Mesh deflection: printed eq. (7) (read by meaning) vs Lagrange's u."""
    tr = ctx.tr
    u7 = tr.equations["7"].rhs.xreplace(pp.eq7_reading(tr))
    u7 = u7.xreplace({pp.e_i(t): tr.equations["2"].rhs.xreplace({pp.w_i: 2 * sp.pi * P["f_e"]})})
    d6 = sp.expand(u7 - ctx.g6.outputs["u"])
    u4 = ctx.proc["u"].xreplace(
        {pp.e_i(t): tr.equations["2"].rhs.xreplace({pp.w_i: 2 * sp.pi * P["f_e"]})})
    d4 = sp.expand(u4 - ctx.g4.outputs["u"])
    if d6 == 0 and d4 == 0:
        return []
    roles = sorted({PARAM_ROLE.get(s.name, "coefficient") for s in (d6 + d4).free_symbols
                    if s != t and s.name in PARAM_ROLE})
    if roles != ["transmission-error"]:
        return [Finding("eq7-mesh-deflection", "7", "symbolic", "error",
                        "Eq. (7): the mesh deflection differs from Lagrange's",
                        L(u7), L(ctx.g6.outputs["u"]), f"$$u_{{printed}} - u = {L(d6)}$$",
                        "The mesh force acts on another deflection than the model's.")]
    if ctx.brief:
        return [Finding("transmission-error", "", "symbolic", "error", "")]
    dep = P["e_0"] in printed_model_symbols(tr)
    users = sorted(lab for lab, eq in tr.equations.items()
                   if lab != "2" and eq.has(pp.e_i(t)))
    return [Finding(
        "transmission-error", "2, 7", "symbolic", "error",
        "The static transmission error e(t) of eq. (2) never enters the mesh deflection u of "
        "eq. (7)",
        rf"u = {L(tr.equations['7'].rhs)}",
        rf"u = {L(ctx.g6.outputs['u'])}",
        "$$" + _aligned([rf"u_{{\text{{eq. 7}}}} - u_{{\text{{Lagrange}}}} = {L(d6)}",
                         rf"u_{{\text{{procedure, 4-DOF}}}} - u_{{\text{{gear4}}}} = {L(d4)}"])
        + "$$\n\nEq. (2)'s e_i(t) is used by " + (", ".join(f"eq. ({x})" for x in users)
                                                 if users else "no other equation")
        + "; ∂(printed 4-DOF right-hand side)/∂e_0 " + ("≢ 0." if dep else "≡ 0."),
        "In the printed model e_0 cannot influence anything, yet the abstract and the "
        "conclusions rank the static transmission error among the internal excitations "
        "(see `claim-influence-e_0`). gear6/gear4 include it (u − e(t)).")]


# ---------------------------------------------------------------------------------------------
# Coefficient table and agreements (info)
# ---------------------------------------------------------------------------------------------
def _coefficient_findings(ctx: Context) -> list[Finding]:
    tr = ctx.tr
    head = ["| coefficient | printed | paper's procedure | Lagrange (gear4) | printed = Lagrange |",
            "|---|---|---|---|---|"]
    entries: list[tuple[int, str]] = []
    for lab in ("17", "18"):
        coord = ctx.assign[lab][0]
        eq = tr.equations[lab]
        rhs = sp.expand(eq.rhs.xreplace({tr.mesh_group: pp.F}))
        lr, qr = ctx.rows4[coord].acc(), ctx.rowsP[coord].acc()
        for name, a in _ATOMS:
            cu = sp.diff(rhs, a)
            cs = [s for s in cu.free_symbols if s in pp.COEF.values()]
            if len(cs) != 1:
                continue
            (cs_,) = cs
            n = cs_.name
            factor = sp.cancel(cu / cs_)
            if name == "F":
                sgn = -1 if factor.could_extract_minus_sign() else 1
                d_l, h_l = _helix_split(lr.get("F", 0))
                d_q, h_q = _helix_split(qr.get("F", 0))
                _, h_p = _helix_split(factor)
                vl, vq = sgn * d_l, sgn * d_q
                pv = tr.coefficients[n]
                k = 2 * pp.COEFFICIENT_NAMES.index(n)
                entries.append((k, f"| ${L(cs_)}$ | ${L(pv)}$ | ${L(vq)}$ | ${L(vl)}$ | "
                               f"{'yes' if _same(pv, vl) else 'no'} |"))
                entries.append((k + 1, f"| helix factor of ${L(cs_)}$ | ${L(h_p)}$ | ${L(h_q)}$ "
                               f"| ${L(h_l)}$ | {'yes' if _same(h_p, h_l) else 'no'} |"))
            else:
                vl = sp.cancel(lr.get(name, 0) / factor)
                vq = sp.cancel(qr.get(name, 0) / factor)
                pv = tr.coefficients[n]
                entries.append((2 * pp.COEFFICIENT_NAMES.index(n),
                                f"| ${L(cs_)}$ | ${L(pv)}$ | ${L(vq)}$ | ${L(vl)}$ | "
                                f"{'yes' if _same(pv, vl) else 'no'} |"))
    lines = head + [line for _, line in sorted(entries)]
    agree = []
    for lab in ("8", "9", "10", "11", "12", "13", "16", "17", "18", "19"):
        cs = [c for c in ctx.cmps if c.label == lab]
        if cs and all(c.agrees for c in cs):
            agree.append(lab)
    n_ok = sum(1 for line in lines[2:] if line.endswith("yes |"))
    return [
        Finding("coefficients", "17, 18", "symbolic", "info",
                "The coefficients under eq. (19), one by one: printed vs the paper's own "
                "procedure vs Lagrange",
                "", "",
                "Acceleration-form coefficients (each mesh coefficient split into its β-free "
                "factor δ and its helix factor):\n\n" + "\n".join(lines),
                f"{n_ok} of {len(lines) - 2} entries agree with Lagrange's equations."),
        Finding("agreements", _eqs(agree) if agree else "—", "symbolic", "info",
                "Printed equations that agree with Lagrange's equations term by term",
                "", "",
                ("Eqs. " + ", ".join(f"({x})" for x in agree) + " agree exactly with gear6 / "
                 "gear4 in the common form (J, and the coefficient of every atom)."
                 if agree else "No printed equation of motion agrees exactly.")
                + " Eq. (7)'s sign convention (u = r2 cos β θ2 + r3 cos β θ3 + sin β x2 − sin β "
                "x3) is binding, so the mesh terms of eqs. (9)–(10) agree with Lagrange.",
                "These equations can be used as printed.")]


# ---------------------------------------------------------------------------------------------
# Dimension findings
# ---------------------------------------------------------------------------------------------
#: u̇ as one symbol (display only)
_UDOT = sp.Symbol(r"\dot{u}", real=True)


def _mesh_force_in_u(eom: lagrange.EquationsOfMotion) -> sp.Expr:
    """Lagrange's mesh force with u, u̇ and K_m(t) as symbols: K_m(t) f(u) + C_m h(u) u̇."""
    exc = excitations(Options())
    udot = _UDOT
    mf = eom.outputs["mesh_force"].xreplace({eom.outputs["u_dot"]: udot})
    mf = mf.xreplace({eom.outputs["u"]: pp.u}).xreplace({exc["K_m"]: pp.K_m(t)})
    if mf.has(pp.S["theta2"]) or mf.has(P["K_0"]):
        raise ValueError(f"cannot write the mesh force in u, u̇: {mf}")
    return mf


def _dimension_issues(tr: pp.Transcription) -> dict[str, list[tuple[str, str, Inhomogeneous]]]:
    """All inhomogeneities under both readings of f'(u): reading → [(location, eq, issue)]."""
    out: dict[str, list[tuple[str, str, Inhomogeneous]]] = {}
    used_in = {n: sorted((lab for lab, eq in tr.equations.items() if eq.has(pp.COEF[n])),
                         key=_eqkey) for n in tr.coefficients}
    for reading in FPRIME_READINGS:
        dims, rules = paper_dimensions(tr.coefficients, reading)
        ch = DimensionChecker(dims, rules)
        res = []
        for n, e in tr.coefficients.items():
            ch.issues = []
            ch.check(e, n)
            res += [(n, ",".join(used_in[n]), i) for i in ch.issues]
        for lab in sorted(tr.equations, key=_eqkey):
            ch.issues = []
            ch.check(tr.equations[lab], lab)
            res += [(f"eq. ({lab})", lab, i) for i in ch.issues]
        if ch.missing:
            raise KeyError(f"undeclared dimensions: {sorted(ch.missing)}")
        out[reading] = res
    return out


def _slug(expr: sp.Basic) -> str:
    terms = sorted(re.sub(r"[^A-Za-z0-9]", "", sp.sstr(a)).lower() for a in sp.Add.make_args(expr))
    return "-".join(terms)[:40]


def _dimension_findings(ctx: Context) -> list[Finding]:
    tr = ctx.tr
    issues = _dimension_issues(tr)
    groups: dict[str, dict] = {}
    for reading, lst in issues.items():
        for loc, lab, iss in lst:
            if any(isinstance(a, pp.fp) for term in iss.terms for a in sp.Mul.make_args(term)):
                gid = "dim-mesh-fprime"
            elif loc.startswith("eq.") and (iss.expr == tr.equations[lab].rhs
                                            or iss.expr == tr.equations[lab]):
                gid = f"dim-eq{lab}"
            else:
                gid = "dim-" + _slug(iss.expr)
            g = groups.setdefault(gid, {"locs": [], "labels": set(), "issue": iss,
                                        "readings": set()})
            if loc not in g["locs"]:
                g["locs"].append(loc)
            g["labels"] |= set(lab.split(",")) if lab else set()
            g["readings"].add(reading)
    out = []
    for gid in sorted(groups):
        g = groups[gid]
        if ctx.brief:
            out.append(Finding(gid, "", "dimension", "error", ""))
            continue
        iss: Inhomogeneous = g["issue"]
        terms = ", ".join(f"${L(a)}$ [{d}]" for a, d in zip(iss.terms, iss.dims, strict=True))
        derived = r",\; ".join(rf"[{L(a)}] = {d.latex()}" for a, d in
                               zip(iss.terms, iss.dims, strict=True))
        scale = ", ".join(f"${L(a)}$ × 10^{int(3 * d.length)}" for a, d in
                          zip(iss.terms, iss.dims, strict=True))
        readings = sorted(g["readings"])
        reading_note = ""
        if set(readings) != set(FPRIME_READINGS):
            reading_note = (" Found only when f'(u) is read as "
                            + ("the derivative df/du." if readings == ["du"] else
                               "the rate d/dt f(u) (under df/du the mesh group itself is "
                               "already inhomogeneous)."))
        locs = ", ".join(g["locs"])
        labels = sorted(g["labels"] - {""}, key=_eqkey)
        eqfield = _eqs(labels) if labels else locs
        if gid == "dim-mesh-fprime":
            sev, title = "warning", ("C_m f'(u) + K_m(t) f(u): homogeneous only if f'(u) is the "
                                     "rate d/dt f(u), not the derivative df/du")
            mf = _mesh_force_in_u(ctx.g6)
            udot = _UDOT
            grp_du = pp.mesh_reading(tr.mesh_group, pp.u, udot, "du")
            grp_dt = pp.mesh_reading(tr.mesh_group, pp.u, udot, "gated")
            extra = ("\n\nSymbolically, against Lagrange's mesh force "
                     f"${L(mf)}$ (u and u̇ kept as symbols): with f'(u) = df/du = h(u) the "
                     f"difference printed − Lagrange is ${L(sp.factor_terms(sp.expand(grp_du - mf)))}$;"
                     f" with f'(u) = d/dt f(u) = h(u) u̇ it is ${L(sp.expand(grp_dt - mf))}$.")
            cons = ("Read as df/du the damping term is a force per speed added to a force. gearsym "
                    "reads f'(u) as d/dt f(u) = h(u) u̇ (mesh_damping='gated': no damping inside "
                    "the backlash), or C_m u̇ (mesh_damping='always').")
        else:
            sev = "error"
            if gid.startswith("dim-eq"):
                title = f"Eq. ({labels[0]}) is not dimensionally homogeneous"
            else:
                title = (f"{plain(iss.expr)} is not dimensionally homogeneous "
                         f"({', '.join(plain(x) for x in g['locs'])})")
            extra = ""
            cons = ("The sum has no unit-independent meaning: with lengths in mm instead of m its "
                    f"terms scale by {scale}, so the relative weight of the terms, and every result "
                    "computed from them, depends on the unit system.")
        out.append(Finding(
            gid, eqfield, "dimension", sev, title,
            L(iss.expr), derived,
            f"Terms and their SI dimensions: {terms}. Location: {locs}.{reading_note}{extra}",
            cons))
    return out


# ---------------------------------------------------------------------------------------------
# Physics findings
# ---------------------------------------------------------------------------------------------
def steady_power_flow(ctx: Context, which: str) -> dict[str, float]:
    """Steady rotation of the 6-DOF model under the mean loads at Table 1 values.

    ``which="printed"``: eqs. (8)–(13) as printed; ``"lagrange"``: gear6. The rotation follows
    the rigid-body mode (θ̇1 = θ̇2 = Ω, θ̇3 = θ̇4 = −ρ Ω, ρ from u so that u̇ = 0, ẋ = 0); the
    unknowns Ω, the shaft twists, the axial positions and the mesh force solve the six
    equations with zero accelerations.
    """
    if which == "printed":
        rows = {}
        for lab in ("8", "9", "10", "11", "12", "13"):
            r = printed_row(ctx.tr, lab)
            rows[r.coord] = r
        u = ctx.tr.equations["7"].rhs.xreplace(pp.eq7_reading(ctx.tr))
    else:
        rows, u = ctx.rows6, ctx.g6.outputs["u"]
    S = pp.S
    rho = sp.cancel(sp.diff(u, S["theta2"]) / sp.diff(u, S["theta3"]))
    Om, d12, d34, X2, X3, Fs, a2, a3 = sp.symbols("Om d12 d34 X2 X3 Fs a2 a3")
    val = {"theta1": a2 + d12, "theta2": a2, "theta3": a3, "theta4": a3 - d34,
           "x2": X2, "x3": X3, "theta1_dot": Om, "theta2_dot": Om, "theta3_dot": -rho * Om,
           "theta4_dot": -rho * Om, "x2_dot": 0, "x3_dot": 0, "F": Fs,
           "T_t": P["T_1"], "T_m": P["T_m0"], "1": 1}
    vals = ctx.values["Table 1"]
    eqs = []
    for name in COORDS6.names:
        r = rows[name]
        e = sp.expand(sum((c * val[k] for k, c in r.N.items()), sp.Integer(0)))
        e = e.xreplace(vals).xreplace({P["T_0"]: 0, P["T_j"]: 0, P["e_0"]: 0})
        if sp.expand(e).has(a2) or sp.expand(e).has(a3):
            raise ValueError("no steady rotation: the equations depend on absolute angles")
        eqs.append(sp.expand(e))
    unknowns = [Om, d12, d34, X2, X3, Fs]
    A, b = sp.linear_eq_to_matrix(eqs, unknowns)
    sol = A.LUsolve(b)
    s = dict(zip(unknowns, sol, strict=True))
    om = float(s[Om])
    th4d = float((-rho * Om).xreplace(vals).xreplace(s))
    cT = rows["theta1"].N.get("T_t", 0)
    cM = rows["theta4"].N.get("T_m", 0)
    p_t = float((cT * P["T_1"] * Om).xreplace(vals).xreplace(s))
    p_g = float((cM * P["T_m0"]).xreplace(vals) * th4d)
    return {"omega": om, "theta4_dot": th4d, "P_turbine": p_t, "P_generator": p_g,
            "P_dissipated": p_t + p_g, "F": float(s[Fs])}


def _stiffness(forcing: sp.Matrix, q: list[sp.Symbol], qd: list[sp.Symbol]) -> sp.Matrix:
    """Tangent stiffness −∂F/∂q at rest, mesh in contact (h = 1), mean mesh stiffness."""
    Jq = -forcing.jacobian(q)
    rest = {s: 0 for s in qd} | {P["e_0"]: 0, P["K_0"]: 0, P["T_0"]: 0, P["T_j"]: 0}
    Jq = Jq.xreplace(rest)
    Jq = Jq.applyfunc(lambda e: e.replace(bl.h, lambda a: sp.Integer(1)).replace(
        bl.f, lambda a: sp.Integer(0)).doit())
    return Jq.applyfunc(sp.expand)


def _poly_latex(p: sp.Expr, x: sp.Symbol) -> str:
    """A polynomial in ``x`` with each coefficient factored."""
    poly = sp.Poly(sp.expand(p), x)
    terms = []
    for (k,), c in sorted(poly.terms(), key=lambda kc: kc[0]):
        c = sp.factor(c)
        terms.append(L(c) if k == 0 else rf"\left({L(c)}\right) {L(x**k)}")
    return " + ".join(terms) if terms else "0"


@functools.lru_cache(maxsize=1)
def _lagrange_stiffness() -> tuple[sp.Matrix, sp.Matrix, sp.Expr, sp.Expr, sp.Matrix, sp.Expr]:
    """K6, its candidate null vector v, det K6, ρ, K4, det K4 (they do not depend on the paper)."""
    g6, g4, *_ = _lagrange()
    K6 = _stiffness(g6.forcing, g6.states[:6], g6.states[6:])
    u = g6.outputs["u"]
    rho = sp.cancel(sp.diff(u, pp.S["theta2"]) / sp.diff(u, pp.S["theta3"]))
    v = sp.Matrix([1, 1, -rho, -rho, 0, 0])
    det6 = sp.expand(K6.det(method="berkowitz"))
    K4 = _stiffness(g4.forcing, g4.states[:4], g4.states[4:])
    return K6, v, det6, rho, K4, sp.expand(K4.det(method="berkowitz"))


def _rigid_body_findings(ctx: Context) -> list[Finding]:
    K6, v, det6, rho, K4, det4 = _lagrange_stiffness()
    Kv = (K6 * v).applyfunc(sp.expand)
    if not (det6 == 0 and all(x == 0 for x in Kv)):
        return []
    q4, qd4 = ctx.g4.states[:4], ctx.g4.states[4:]
    gp = pp.gear4_paper(ctx.tr, switches=False)
    Kp = _stiffness(gp.forcing, q4, qd4)
    detp_n, detp_d = sp.fraction(sp.together(Kp.det(method="berkowitz")))
    vals = ctx.values["Table 1"]
    km = P["K_m0"]
    d4v = sp.expand(det4.xreplace(vals))
    dpv = sp.expand(detp_n.xreplace(vals) / detp_d.xreplace(vals))
    rank6 = K6.xreplace(vals).xreplace({km: sp.Integer(1000)}).rank(simplify=True)
    return [Finding(
        "rigid-body-mode", "14, 15", "physics", "error",
        "The no-slip constraint removes the drivetrain's rigid-body mode: gear6 can rotate, "
        "gear4 and the printed 4-DOF model cannot",
        rf"\det K_{{\text{{printed 4-DOF}}}} = \frac{{{_poly_latex(detp_n, km)}}}{{{L(sp.factor(detp_d))}}}",
        rf"\det K_6 = 0,\quad K_6\,v = 0,\; v = {L(v.T)};\qquad \det K_4 = {_poly_latex(det4, km)}",
        "Tangent stiffness K = −∂F/∂q at rest, mesh in contact (h = 1), mean mesh stiffness "
        f"K_m0 (K_0 = 0), no transmission error. Lagrange's gear6:\n\n$$K_6 = {L(K6)}$$\n\n"
        "The null vector v follows from eq. (7): equal shaft ends and u̇ = 0 (θ̇3/θ̇2 = "
        f"${L(-rho)}$); rank K_6 = {rank6} at Table 1 values (K_m0 = 1000). gear4 (Lagrange "
        "with the constraint) and the printed eqs. (16)–(19) have determinants that are "
        "polynomials in the unknown mesh stiffness K_m0; at Table 1 values "
        f"det K_4 = {_num_poly(d4v, km)} and det K_printed = {_num_poly(dpv, km)} (acceleration "
        "form), "
        f"coefficients {'all positive' if _positive_poly(d4v, km) and _positive_poly(dpv, km) else 'of mixed sign'}: "
        "neither vanishes for K_m0 ≥ 0.",
        "A wind-turbine drivetrain must turn continuously: gear6 has the zero-frequency mode v "
        "(steady rotation at the speed where turbine torque, generator torque and damping "
        "balance, see `eq11-generator-torque`). gear4 and the printed model have no such mode: "
        "every motion is an oscillation about a static equilibrium (see "
        "`constraint-bearing-springs`).")]


def _num_poly(p: sp.Expr, x: sp.Symbol) -> str:
    """A polynomial in ``x`` with numeric coefficients, as Markdown math."""
    poly = sp.Poly(sp.expand(p), x)
    terms = []
    for (k,), c in sorted(poly.terms(), key=lambda kc: kc[0]):
        cs = num(c)
        terms.append(cs if k == 0 else f"{cs}\\,{L(x)}" + (f"^{k}" if k > 1 else ""))
    return "$" + " + ".join(terms) + "$"


def _positive_poly(p: sp.Expr, x: sp.Symbol) -> bool:
    poly = sp.Poly(p, x)
    return all(float(c) > 0 for c in poly.coeffs())


def _constraint_findings(ctx: Context) -> list[Finding]:
    S = pp.S
    q4, qd4 = ctx.g4.states[:4], ctx.g4.states[4:]
    K4 = _stiffness(ctx.g4.forcing, q4, qd4)
    K4b = K4.xreplace({P["k2"]: 0, P["k3"]: 0})
    dK = (K4 - K4b).applyfunc(sp.expand)
    vals = ctx.values["Table 1"]
    # static equilibrium under the mean loads, rigid mesh without backlash (u = 0)
    r = ctx.rows4
    Fs = sp.Symbol("Fs")
    val = {n: S[n] for n in COORDS4.names} | {n + "_dot": 0 for n in COORDS4.names} | {
        "F": Fs, "T_t": P["T_1"], "T_m": P["T_m0"], "1": 1}
    eqs = [sp.expand(sum((c * val[k] for k, c in r[n].N.items()), sp.Integer(0)))
           for n in COORDS4.names]
    u4 = ctx.g4.outputs["u"].xreplace({P["e_0"]: 0})
    eqs.append(u4)
    unknowns = [S[n] for n in COORDS4.names] + [Fs]
    eqs_v = [e.xreplace(vals).xreplace({P["T_0"]: 0, P["T_j"]: 0}) for e in eqs]
    A, b = sp.linear_eq_to_matrix(eqs_v, unknowns)
    sol = dict(zip(unknowns, A.LUsolve(b), strict=True))
    lam = ctx.mult.lam
    st = {s: 0 for s in qd4} | {P["e_0"]: 0, P["K_0"]: 0, P["T_0"]: 0, P["T_j"]: 0}
    lam_v = []
    for e in lam:
        e = e.xreplace(st)
        e = e.replace(bl.f, lambda a: Fs / P["K_m0"]).replace(bl.h, lambda a: sp.Integer(1))
        e = e.xreplace({t: 0}).xreplace(vals).xreplace(sol)
        lam_v.append(float(sp.N(sp.cancel(e))))
    th = [float(sol[S[n]]) for n in COORDS4.names]
    v1 = vals
    tw_l = th[0] - th[1]
    tw_h = th[2] - th[3]
    diag = [dK[i, i] for i in range(4)]
    offdiag = all(dK[i, j] == 0 for i in range(4) for j in range(4) if i != j)
    pr = ctx.assign
    printed_k = []
    for lab in ("17", "18"):
        coord = pr[lab][0]
        c = [x for x in ctx.cmps if x.label == lab and x.atom == coord]
        if c:
            shaft = ctx.rows4[coord].N.get(coord, 0).xreplace({P["k2"]: 0, P["k3"]: 0})
            printed_k.append(sp.expand(-(c[0].printed - shaft)))
    return [Finding(
        "constraint-bearing-springs", "14, 15", "physics", "error",
        "The constraint x = r θ turns the axial bearing springs into torsional springs to ground "
        f"({', '.join(plain(d) for d in diag if d != 0)}): the 4-DOF drivetrain cannot rotate",
        (r"\text{printed (eqs. 17, 18): } " + ",\\;".join(L(x) for x in printed_k)
         if printed_k else ""),
        rf"K_4 - K_4\big|_{{k_2 = k_3 = 0}} = \operatorname{{diag}}\left({', '.join(L(d) for d in diag)}\right)"
        + ("" if offdiag else r"\;(\text{plus off-diagonal terms})"),
        "The bearings resist the axial displacement x = r θ, i.e. the rotation itself. Static "
        "equilibrium of gear4 under the mean loads T_1 = T(0), T_m0 = T_m(0) at Table 1 values, "
        "rigid mesh without backlash (u = 0; K_m0 and σ are not given, so this is the stiff-mesh "
        "limit): " + ", ".join(f"θ{i + 1} = {num(x)} rad" for i, x in enumerate(th))
        + f"; shaft twists θ1 − θ2 = {num(tw_l)} rad, θ3 − θ4 = {num(tw_h)} rad; mesh force "
        f"F = {num(sol[Fs])} N. Axial constraint forces from lagrange.multipliers() at this "
        f"equilibrium: λ2 = {num(lam_v[0])} N, λ3 = {num(lam_v[1])} N (the mesh force's "
        f"axial share F sin β is {num(ctx.v(sol[Fs] * sp.sin(P['beta'])))} N).",
        "Under constant loads the 4-DOF models come to rest at such a twisted equilibrium: they "
        "cannot reach the steady rotation of a turbine, and their 'rotational speeds' θ̇1, θ̇4 "
        f"oscillate about zero (here the turbine ends {num(abs(th[0]) / (2 * 3.141592653589793))} "
        f"turns {'backwards' if th[0] < 0 else 'forwards'} from its start). A steady rotation "
        "θ2 = Ω t would need x2 = r2 Ω t, an axial displacement growing without bound against "
        "the bearing spring: the no-slip assumption x = r θ is not a small restriction of the "
        "6-DOF model. "
        f"(Bearing stiffnesses at Table 1: k2 = {num(v1[P['k2']])}, k3 = {num(v1[P['k3']])}.)"),
        *_gear_ratio_findings(ctx)]


def _gear_ratio_findings(ctx: Context) -> list[Finding]:
    """The speed ratio θ̇3/θ̇2 that keeps the mesh deflection constant, with and without x = r θ."""
    S = pp.S
    b = P["beta"]
    u6 = ctx.g6.outputs["u"]
    u4 = ctx.g4.outputs["u"]
    r6 = sp.cancel(-sp.diff(u6, S["theta2"]) / sp.diff(u6, S["theta3"]))
    r4 = sp.factor(sp.cancel(-sp.diff(u4, S["theta2"]) / sp.diff(u4, S["theta3"])))
    if _same(r6, r4):
        return []
    dth3 = sp.diff(u4, S["theta3"])
    sing = [x for x in sp.solve(sp.Eq(dth3, 0), b) if x.is_real and 0 < float(x) < float(sp.pi / 2)]
    figs = sorted({f.value for f in ctx.tr.figures if f.name == "beta"}, key=float)
    rows = "; ".join(f"β = {plain(x)}: {num(ctx.v(r4.xreplace({b: x})))} (radius ratio "
                     f"{num(ctx.v(r6))})" for x in figs)
    return [Finding(
        "constraint-gear-ratio", "7, 14, 15", "physics", "error",
        "Under x = r θ the speed ratio of the gear pair depends on the helix angle and diverges "
        + (f"at β = {plain(sing[0])}" if sing else ""),
        rf"\dot\theta_3/\dot\theta_2\big|_{{\dot u = 0}} = {L(r4)}\;\text{{(4-DOF)}}",
        rf"\dot\theta_3/\dot\theta_2\big|_{{\dot u = 0,\,\dot x = 0}} = {L(r6)}\;\text{{(6-DOF)}}",
        f"With the constraint, u = ${L(u4)}$ (eq. 7 with x = r θ). A mesh that neither opens nor "
        "compresses (u̇ = 0) then forces the speed ratio above; in the 6-DOF model it is the "
        "radius ratio. ∂u/∂θ3 = "
        f"${L(sp.factor(dth3))}$" + (f" vanishes at β = ${L(sing[0])}$." if sing else "."),
        f"At the helix angles of Figs. 5–8: {rows}. The constraint changes the transmission "
        "ratio with β"
        + (f", makes the mesh unable to drive gear wheel 2 at β = {plain(sing[0])} and reverses "
           "its sense of rotation beyond (impossible for an external gear pair)" if sing else "")
        + ": the helix-angle study of Figs. 7–8 (β = π/6 vs π/12) compares two different gear "
        "ratios as much as two helix angles.")]


def _nonconservative_findings(ctx: Context) -> list[Finding]:
    """The mesh stiffness of the printed 4-DOF model (torque form) must be symmetric."""
    tr = ctx.tr
    u4 = ctx.proc["u"]
    out = []
    rows = {}
    for lab in ("17", "18"):
        coord = ctx.assign[lab][0]
        rows[coord] = printed_row(tr, lab, coord)
    if any(r.J is None for r in rows.values()):
        return []
    coords = sorted(rows)
    km = sp.Symbol("K_m")
    # mesh stiffness in torque form: N_F · K_m ∂u/∂q_j (linear contact, f(u) = u)
    K = sp.Matrix([[sp.factor(-rows[a].N.get("F", 0) * km * sp.diff(u4, pp.S[b]))
                    for b in coords] for a in coords])
    asym = sp.factor(sp.expand(K[0, 1] - K[1, 0]))
    if asym == 0:
        return []
    vals = ctx.values["Table 1"]
    ratio = abs(float((asym / (K[0, 1] + K[1, 0])).xreplace(vals)))
    out.append(Finding(
        "eq18-mesh-nonconservative", "17, 18", "physics", "error",
        "The printed mesh stiffness is not symmetric: the mesh force of eqs. (17)–(18) is not "
        "conservative",
        rf"K_{{\text{{mesh}}}} = {L(K)}",
        rf"K_{{\text{{mesh}}}} = K_m \nabla u\,\nabla u^T = {L(sp.Matrix([[sp.factor(km * sp.diff(u4, pp.S[a]) * sp.diff(u4, pp.S[b])) for b in coords] for a in coords]))}",
        "Torque form (effective inertia times the printed eqs. 17–18), linear contact f(u) = u, "
        f"u from eq. (7) with the constraint. $K_{{23}} - K_{{32}} = {L(asym)}$.",
        "A non-symmetric stiffness is a circulatory force: over a closed cycle in (θ2, θ3) the "
        "printed mesh does net work, so it can feed energy into the drivetrain (flutter-type "
        f"self-excitation) that the model's mesh — a spring along the line of action — cannot. At β = π/6 the antisymmetric part is "
        f"{num(ratio)}× the symmetric coupling.")
    )
    return out


def _aero_t1() -> sp.Expr:
    """The regularised aerodynamic torque of physics.excitations (turbine='aero'), gust removed."""
    exc = excitations(Options(turbine="aero"), omega1=pp.S["theta1_dot"])
    return sp.expand(exc["T_t"]).xreplace({P["T_0"]: 0})


def _eq4_findings(ctx: Context) -> list[Finding]:
    eq = ctx.tr.equations["4"]
    d1 = pp.S["theta1_dot"]
    if not eq.rhs.has(d1):
        return []
    lim = sp.limit(eq.rhs.xreplace({s: sp.Symbol(s.name, positive=True) for s in
                                    eq.rhs.free_symbols if s != d1}), d1, 0, "+")
    power = sp.simplify(eq.rhs * d1)
    claim = [c for c in ctx.tr.claims if c.kind == "constant" and c.equation == "4"]
    dT = sp.diff(eq.rhs, d1)
    if lim not in (sp.oo, -sp.oo) and not claim:
        return []
    return [Finding(
        "eq4-singular", "3, 4", "physics", "warning",
        "Eq. (4): the 'average torque' T_1 depends on the turbine speed and is infinite at "
        "standstill",
        rf"T_1 = {L(eq.rhs)}",
        rf"T_1 = {L(_aero_t1())}\;\text{{(gearsym, turbine='aero')}}",
        rf"$\lim_{{\dot\theta_1\to 0^+}} T_1 = {L(lim)}$; $T_1\dot\theta_1 = {L(power)}$ "
        rf"(a constant power law); $\partial T_1/\partial\dot\theta_1 = {L(dT)} \neq 0$, "
        + (f"while the text calls T_1 '{claim[0].quote}'." if claim else ""),
        "Eq. (4) cannot start the turbine from rest, and it turns eq. (3) into a state-dependent "
        "torque whose slope −∂T_1/∂θ̇1 = T_1/θ̇1 acts as an aerodynamic damping that grows "
        "without bound as θ̇1 → 0. Tables 1–2 give T(0) = 50 instead, "
        "so the figures presumably used a constant T_1. gearsym offers eq. (4) only regularised "
        "(omega_reg > 0).")]


# ---------------------------------------------------------------------------------------------
# Consistency findings
# ---------------------------------------------------------------------------------------------
def _meaning_findings(ctx: Context) -> list[Finding]:
    tr = ctx.tr
    by_name: dict[str, dict[str, list[pp.Statement]]] = {}
    for s in tr.statements:
        by_name.setdefault(s.name, {}).setdefault(s.referent, []).append(s)
    out = []
    for name in sorted(by_name):
        refs = by_name[name]
        if len(refs) < 2:
            continue
        parts = []
        for ref in sorted(refs):
            places = "; ".join(f"{s.where}: “{s.quote}”" for s in refs[ref])
            desc = _referent_text(ref)
            parts.append(f"- **{desc}** — {places}")
        extra = ""
        if name == "x2" and "x2" in {s.name for s in tr.equations["7"].rhs.free_symbols}:
            lit = ctx.proc["u_literal"]
            extra = ("\n\nSubstituting eq. (14) (x2 = r2 θ2) into eq. (7) by the printed names "
                     f"gives $u = {L(lit)}$: x1 is not eliminated and wheel 1's helix factor "
                     "turns into cos β − sin β; only reading eq. (7)'s (x1, x2) as eqs. (12)–(15)'s "
                     f"(x2, x3) gives the 4-DOF $u = {L(ctx.proc['u'])}$ that eqs. (17)–(18) "
                     "imply.")
        out.append(Finding(
            f"meaning-{_idsafe(name)}", _where_eqs(refs), "consistency", "warning",
            f"The name {_pretty(name)} is given {len(refs)} meanings",
            "", "",
            "\n".join(parts) + extra,
            f"A reader cannot tell from the text which quantity {_pretty(name)} denotes in "
            "each place; gearsym uses the binding names (DESIGN.md) and the reading recorded "
            "in derivation/paper.py."))
    return out


def _idsafe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]+", "", name.replace("(", "").replace(")", ""))


def _pretty(name: str) -> str:
    return f"`{name}`"


def _where_eqs(refs: dict[str, list[pp.Statement]]) -> str:
    wheres = [f"eq. ({f})" for lst in refs.values() for s in lst for f in s.follows]
    wheres += [s.where for lst in refs.values() for s in lst if not s.follows]
    return _places(wheres)


def _referent_text(ref: str) -> str:
    from .symbols import DESCRIPTION
    coord = {"theta1": "turbine angle θ1", "theta2": "gear wheel 1 angle (binding θ2)",
             "theta3": "gear wheel 2 angle (binding θ3)", "theta4": "generator angle θ4",
             "x2": "axial displacement of gear wheel 1 (binding x2)",
             "x3": "axial displacement of gear wheel 2 (binding x3)",
             "theta1_dot": "turbine speed", "u": "mesh displacement u", "T_t": "turbine torque",
             "T_m": "generator torque", "K_m": "mesh stiffness K_m(t)"}
    if ref in coord:
        return coord[ref]
    if ref in DESCRIPTION:
        return f"{ref}: {DESCRIPTION[ref].split(' [')[0]}"
    return ref


def _normal(name: str) -> str:
    return re.sub(r"[^a-z0-9]", "", name.lower())


def _spelling_findings(ctx: Context) -> list[Finding]:
    tr = ctx.tr
    by_ref: dict[str, dict[str, set[str]]] = {}

    def add(ref: str, name: str, where: str) -> None:
        by_ref.setdefault(ref, {}).setdefault(name, set()).add(where)

    for s in tr.statements:
        add(s.referent, s.name, s.where.split(",")[0])
    for e in tr.tables:
        add(tr.referent(e.table, e.name), e.name, e.table)
    for f in tr.figures:
        add(tr.referent(f"§3, discussion of {f.figure}" if f.source == "text" else f.figure,
                        f.name), f.name, f"{f.figure} {f.source}")
    for lab, eq in tr.equations.items():
        for a in pp.printed_atoms(eq):
            n = pp.printed_name(a)
            add(tr.referent(lab, n), n, f"eq. ({lab})")
    multi = {n for n, refs in _names_to_refs(tr).items() if len(refs) > 1}
    variants, out = [], []
    known = set(P) | set(COORDS6.names)
    for ref in sorted(by_ref):
        if ref not in known and ref not in ("u",):
            continue
        names = {n: w for n, w in by_ref[ref].items() if n not in multi}
        if len(names) < 2:
            continue
        norm = {_normal(n) for n in names}
        desc = "; ".join(f"`{n}` ({', '.join(sorted(w, key=_eqkey))})" for n, w in sorted(names.items()))
        if len(norm) == 1:
            variants.append(f"- {ref}: {desc}")
            continue
        extra = ""
        for n in sorted(names):
            clash = [m for m in known - {ref} if _normal(m) == _normal(n)]
            if clash:
                eq = [lab for lab, e in tr.equations.items() if P.get(clash[0]) is not None
                      and e.has(P[clash[0]])]
                extra += (f" The printed `{n}` also reads as `{clash[0]}`"
                          f" ({_referent_text(clash[0])}{', eq. (' + ', '.join(eq) + ')' if eq else ''}).")
                if n == "T(0)":
                    tt0 = tr.equations["3"].rhs.xreplace({t: 0})
                    extra += f" Eq. (3) at t = 0 gives T_t(0) = {sp.sstr(tt0)}: read as T_t(0) it is T_1."
        out.append(Finding(
            f"spelling-{_idsafe(ref)}", _table_or_eq(names), "consistency",
            "warning" if extra else "info",
            f"One quantity, several names: {_referent_text(ref)}",
            "", "", desc + "." + extra,
            (f"gearsym's parameter files use the binding name `{ref}` (DESIGN.md) and record the "
             "printed name in their provenance." if ref in P else
             f"The transcription reads all of them as one quantity, `{ref}`.")))
    if variants:
        out.append(Finding(
            "spelling-variants", "Tables 1, 2; Abbreviations", "consistency", "info",
            "Names printed in two forms that differ only in case, underscores or parentheses",
            "", "", "\n".join(variants),
            "Harmless once noticed; K_2/C_2 (tables, glossary) are the equations' k2/c2."))
    return out


def _names_to_refs(tr: pp.Transcription) -> dict[str, set[str]]:
    out: dict[str, set[str]] = {}
    for s in tr.statements:
        out.setdefault(s.name, set()).add(s.referent)
    return out


def _places(wheres: Iterable[str]) -> str:
    """Short 'where' field: the equation numbers, then the kinds of other places."""
    eqs, kinds = set(), set()
    for w in wheres:
        m = re.fullmatch(r"eq\. \((\d+)\)", w.strip())
        if m:
            eqs.add(m.group(1))
        elif w.startswith("Table"):
            kinds.add("tables")
        elif w.startswith("Fig") and "text" in w:
            kinds.add("text")
        elif w.startswith("Fig"):
            kinds.add("captions")
        elif w.startswith("Abbrev"):
            kinds.add("glossary")
        else:
            kinds.add("text")
    order = ["text", "glossary", "tables", "captions"]
    return "; ".join(filter(None, [_eqs(eqs) if eqs else "",
                                   ", ".join(k for k in order if k in kinds)]))


def _table_or_eq(names: dict[str, set[str]]) -> str:
    return _places(w for ws in names.values() for w in ws)


def _shift(name: str) -> str:
    """The name with its trailing index raised by one (θ1 → θ2); unchanged without index."""
    return re.sub(r"(\d)$", lambda m: str(int(m.group(1)) + 1), name)


def _where_findings(ctx: Context) -> list[Finding]:
    """A "where …" clause must describe symbols of the equations it follows."""
    tr = ctx.tr
    groups: dict[tuple[str, tuple[str, ...]], list[pp.Statement]] = {}
    for s in tr.statements:
        if s.follows:
            groups.setdefault((s.where, s.follows), []).append(s)
    out = []
    for (where, follows), sts in sorted(groups.items(), key=lambda kv: _eqkey(kv[0][1][0])):
        names: set[str] = set()
        for lab in follows:
            names |= {pp.printed_name(a) for a in pp.printed_atoms(tr.equations[lab])}
        described = {s.name for s in sts}
        absent = sorted(described - names)
        if not absent:
            continue
        indexed = sorted(n for n in described if re.search(r"\d$", n))
        shifted = [_shift(n) for n in indexed]
        shift = bool(indexed) and all(re.search(r"\d$", n) for n in absent) and set(shifted) <= names
        lab = f"{follows[0]}-{follows[-1]}" if len(follows) > 1 else follows[0]
        plural = len(follows) > 1
        ev = (f"{where}: " + "; ".join(f"“{s.quote}”" for s in sts if s.name in absent)
              + f". Printed symbols of eq{'s' if plural else ''}. ({', '.join(follows)}): "
              + ", ".join(plain(n) for n in sorted(names) if not n.endswith("_ddot")) + ".")
        if shift:
            ev += (f" Shifted by one index, the clause's {', '.join(plain(n) for n in indexed)} "
                   f"become {', '.join(plain(n) for n in shifted)}, which are symbols of eq. "
                   f"({follows[0]}).")
            elsewhere = []
            for n in absent:
                others = sorted({_referent_text(x.referent) for x in tr.statements
                                 if x.name == n and x.where != where})
                if others:
                    elsewhere.append(f"{plain(n)} ({'; '.join(others)} elsewhere)")
            cons = ("The description is off by one index; read literally it redefines "
                    + (", ".join(elsewhere) if elsewhere else ", ".join(absent))
                    + ". The equations, not the clause, fix the meaning.")
        else:
            cons = ("The clause defines a quantity that the equations it describes do not use; "
                    "the equations use another symbol in its place (see the symbolic findings).")
        out.append(Finding(
            f"where-eq{lab}", ", ".join(follows), "consistency", "warning",
            f"The clause after eq. ({follows[-1]}) describes {', '.join(plain(n) for n in absent)}, "
            f"which eq{'s' if plural else ''}. ({', '.join(follows)}) do{'' if plural else 'es'} "
            "not contain",
            "", "", ev, cons))
    return out


_MODEL_EQS = tuple(str(i) for i in range(1, 21))


def _model_symbols(tr: pp.Transcription) -> dict[str, set[str]]:
    """Referent → equations using it (parameters only; states and defined symbols excluded)."""
    defined = {pp.printed_name(tr.equations[lab].lhs) if not isinstance(tr.equations[lab].lhs, sp.Mul)
               else "" for lab in tr.equations}
    states = set(pp.S) | {"x1", "u", "u_i", "tau"}
    out: dict[str, set[str]] = {}
    for lab in _MODEL_EQS:
        eq = tr.equations[lab]
        for a in pp.printed_atoms(eq) | {s for c in tr.coefficients.values() for s in c.free_symbols
                                          if eq.has(*[pp.COEF[n] for n in tr.coefficients])}:
            n = pp.printed_name(a)
            if n in states or isinstance(a, sp.core.function.AppliedUndef) or n in pp.COEF:
                continue
            if n in defined and lab == next((k for k, e in tr.equations.items()
                                             if pp.printed_name(e.lhs) == n), None):
                continue
            out.setdefault(tr.referent(lab, n), set()).add(lab)
    for name, c in tr.coefficients.items():
        labs = [lab for lab, eq in tr.equations.items() if eq.has(pp.COEF[name])]
        for s in c.free_symbols:
            out.setdefault(tr.referent(labs[0] if labs else "19", pp.printed_name(s)), set()).update(
                labs or ["19"])
    return out


def _given(tr: pp.Transcription) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for e in tr.tables:
        out.setdefault(tr.referent(e.table, e.name), []).append(f"{e.table} ({e.name})")
    for f in tr.figures:
        place = f"§3, discussion of {f.figure}" if f.source == "text" else f.figure
        out.setdefault(tr.referent(place, f.name), []).append(f"{f.figure} {f.source} ({f.name})")
    return out


def _usage_findings(ctx: Context) -> list[Finding]:
    tr = ctx.tr
    used = _model_symbols(tr)
    given = _given(tr)
    defined = {pp.printed_name(eq.lhs): lab for lab, eq in tr.equations.items()
               if not isinstance(eq.lhs, sp.Mul)}
    never_given = sorted((r for r in used if r not in given and r not in defined
                          and r not in ("t",)), key=lambda r: (_eqkey(sorted(used[r], key=_eqkey)[0]), r))
    out = []
    if never_given:
        lines = [f"- `{r}` ({_referent_text(r)}): eq. {', '.join(sorted(used[r], key=_eqkey))}"
                 for r in never_given]
        out.append(Finding(
            "used-never-given", _eqs({x for r in never_given for x in used[r]}), "consistency",
            "warning", f"{len(never_given)} symbols are used in the equations and given no value "
            "anywhere (tables, captions, text)",
            "", "", "\n".join(lines),
            "The figures cannot be reproduced from the paper: the mesh stiffness, the backlash, "
            "the transmission error, the gust amplitude and the back-EMF ripple of every run are "
            "unknown (gearsym's parameter sets mark its choices 'assumed').")
        )
    never_used = sorted(r for r in given if r not in used and r not in defined)
    if never_used:
        lines = [f"- `{r}`: {', '.join(sorted(set(given[r])))}" for r in never_used]
        out.append(Finding(
            "given-never-used", "Tables 1, 2", "consistency", "info",
            f"{len(never_used)} values are given and used in no equation",
            "", "", "\n".join(lines),
            "Harmless for the model, but they suggest a model with turbine and generator "
            "masses and radii that the equations do not contain."))
    # defined by an equation and used by no other
    for lab, eq in sorted(tr.equations.items(), key=lambda kv: _eqkey(kv[0])):
        lhs = eq.lhs
        if isinstance(lhs, sp.Mul) or lab in ("6", "14", "15"):
            continue
        if lhs in pp.S.values() and lhs.name.endswith("_ddot"):
            continue
        n = pp.printed_name(lhs)
        users = [k for k, e in tr.equations.items() if k != lab and (e.rhs.has(lhs) or
                 (e.lhs.has(lhs) and k != lab))]
        if users or n in ("T_1",):
            continue
        free = printed_model_symbols(tr)
        lost = sorted(s.name for s in eq.rhs.free_symbols - free - {t})
        out.append(Finding(
            f"unused-eq{lab}", lab, "consistency", "warning",
            f"Eq. ({lab}) defines {n}, which no other equation uses",
            rf"{L(eq)}", "",
            f"{n} appears in no equation other than eq. ({lab}). Symbols of eq. ({lab}) absent from "
            f"the printed 4-DOF model: {', '.join(lost) if lost else 'none'}.",
            ("The nondimensionalisation τ = ω t is never applied: the equations stay in t with "
             "dots as d/dt, ω is given no value and no reference scales (time, angle, torque) are "
             "named, so the tables' numbers cannot be told apart from SI values."
             if n == "tau" else
             f"In the printed model {', '.join(lost) or n} cannot influence any result.")))
    return out


def _row_dimensions() -> dict[str, tuple[tuple[str, Dim], ...]]:
    """What each table row holds (its label read literally): (quantity, SI dimension)."""
    from sympy.physics.units import length, mass, time

    from .symbols import FORCE, INERTIA, TORQUE
    return {
        "Inertia (Kgm2)": (("inertia", Dim.of(INERTIA)),),
        "mass": (("mass", Dim.of(mass)),),
        "Radius": (("length", Dim.of(length)),),
        "Pressure angle": (("angle", Dim.of(1)),),
        "Torsional stiffness": (("torsional stiffness", Dim.of(TORQUE)),),
        "Damping": (("torsional damping", Dim.of(TORQUE * time)),
                    ("axial damping", Dim.of(FORCE * time / length))),
        "Torque": (("torque", Dim.of(TORQUE)),),
        "Excitation frequencies": (("frequency", Dim.of(1 / time)),),
    }


def _quantity(ref: str) -> str:
    """Name of the kind of quantity a binding parameter is, from its description."""
    from .symbols import DESCRIPTION
    return DESCRIPTION[ref].split(" [")[0]


def _table_findings(ctx: Context) -> list[Finding]:
    tr = ctx.tr
    out = []
    rows = _row_dimensions()
    wrong: dict[str, list[str]] = {}
    for e in tr.tables:
        ref = tr.referent(e.table, e.name)
        if ref not in DIMENSION or e.row not in rows:
            continue
        d = Dim.of(DIMENSION[ref])
        if all(d != rd for _, rd in rows[e.row]):
            wrong.setdefault(e.row, []).append(
                f"{e.table}: {e.name} = {num(e.value)} ({ref}, {_quantity(ref)}, [{d}])")
    for row, items in sorted(wrong.items()):
        held = ", ".join(f"{q} [{d}]" for q, d in rows[row])
        out.append(Finding(
            f"table-row-{_idsafe(row.split()[0].lower())}", "Tables 1, 2", "consistency", "info",
            f"Tables 1–2 print values in the row '{row}' that are not {' or '.join(q for q, _ in rows[row])}",
            "", "", "; ".join(items) + f". The row '{row}' read literally holds {held}.",
            "A reader taking the row label at its word would use these values as another kind "
            "of constant (here: the bearing stiffness as a damping constant)."))
    units = [e for e in tr.tables if e.unit]
    rows = sorted({e.row for e in tr.tables})
    unit_rows = sorted({e.row for e in units})
    if len(unit_rows) < len(rows):
        out.append(Finding(
            "table-units", "Tables 1, 2", "consistency", "info",
            f"Only {len(unit_rows)} of {len(rows)} table rows state a unit",
            "", "", f"Rows with a unit: {', '.join(unit_rows)}; without: "
            f"{', '.join(r for r in rows if r not in unit_rows)}. The text gives Hz for w_m and "
            "w_i only.",
            "Together with the unspecified nondimensionalisation (eq. 20) the values cannot be "
            "checked for physical plausibility; gearsym treats them as SI."))
    # β in the tables
    for tab, figs in sorted(tr.table_titles.items()):
        have = {tr.referent(tab, e.name) for e in tr.tables if e.table == tab}
        need = {r for r in _model_symbols(tr)} & {"beta"}
        for r in sorted(need - have):
            figs_no = []
            for fig in figs:
                caption = {tr.referent(fig, f.name) for f in tr.figures if f.figure == fig}
                if r not in caption:
                    figs_no.append(fig)
            if figs_no:
                out.append(Finding(
                    f"figure-missing-{r}", ", ".join(figs_no), "consistency", "warning",
                    f"{tab} has no {r}, and {', '.join(figs_no)} (which take their parameters "
                    f"from {tab}) do not give it",
                    "", "", f"{tab} lists {len(have)} quantities but not {r}; the captions of "
                    f"{', '.join(figs_no)} give {', '.join(sorted({f.name for f in tr.figures if f.figure in figs_no})) or 'nothing'}.",
                    f"{', '.join(figs_no)} cannot be reproduced without guessing {r} "
                    "(gearsym's parameter sets take π/6 from Table 1 and say so)."))
    return out


def _caption_findings(ctx: Context) -> list[Finding]:
    tr = ctx.tr
    lines: list[str] = []
    bad: list[str] = []
    tabvals: dict[str, dict[str, sp.Expr]] = {}
    rowof: dict[str, dict[str, str]] = {}
    for e in tr.tables:
        tabvals.setdefault(e.table, {})[tr.referent(e.table, e.name)] = e.value
        rowof.setdefault(e.table, {})[tr.referent(e.table, e.name)] = e.row
    for tab, figs in sorted(tr.table_titles.items()):
        for fig in figs:
            vals = [f for f in tr.figures if f.figure == fig and f.source == "caption"]
            base = [f for f in vals if f.panels in ("a,b", "a")]
            for f in base:
                ref = tr.referent(fig, f.name)
                if ref in tabvals[tab] and len([g for g in vals if g.name == f.name]) == 1:
                    ok = _same(f.value, tabvals[tab][ref])
                    (lines if ok else bad).append(
                        f"{fig} ({f.panels}) {f.name} = {num(f.value)} vs {tab} {ref} = "
                        f"{num(tabvals[tab][ref])}")
    for sc in tr.scalings:
        tabs = [ft.table for ft in tr.figure_tables if ft.figure == sc.figure]
        base_tab = tabs[0] if tabs else None
        others = [t_ for t_ in tabvals if t_ != base_tab]
        for f in [f for f in tr.figures if f.figure == sc.figure and f.source == "caption"]:
            ref = tr.referent(sc.figure, f.name)
            row = rowof.get(base_tab or "", {}).get(ref)
            if row not in sc.rows:
                continue
            scaled = f.value * sc.factor
            for ot in others:
                if ref in tabvals[ot]:
                    ok = _same(scaled, tabvals[ot][ref])
                    (lines if ok else bad).append(
                        f"{sc.figure} ({sc.panels}) {f.name} × {sc.factor} = {num(scaled)} vs "
                        f"{ot} {ref} = {num(tabvals[ot][ref])}")
    out = []
    if lines and not bad:
        groups: dict[str, list[str]] = {}
        for line in lines:
            m = re.match(r"(Fig\. \d+) \(([a-d,]+)\) (\S+)(?: × \S+)? = .* vs (Table \d)", line)
            key = f"{m.group(1)} ({m.group(2)}) vs {m.group(4)}" if m else "other"
            groups.setdefault(key, []).append(m.group(3) if m else line)
        summary = "; ".join(f"{k}: {', '.join(v)}" for k, v in groups.items())
        out.append(Finding(
            "captions-tables", "Figs. 5, 6; Tables 1, 2", "consistency", "info",
            "The values of the Fig. 5/6 captions equal Table 1, and their ×10 values equal Table 2",
            "", "", f"{len(lines)} comparisons, all equal ({summary}); the (c,d) values are the "
            f"captions' values × {', '.join(sorted({sp.sstr(sc.factor) for sc in tr.scalings}))} "
            f"for the rows {', '.join(sorted({r for sc in tr.scalings for r in sc.rows}))}.",
            "Consistent: Table 2 (Figs. 7–10) is the high-damping set of Fig. 5(c,d)/6(c,d). The "
            "captions write D_g where the tables write D_r."))
    if bad:
        out.append(Finding(
            "captions-tables-mismatch", "Figs. 5, 6; Tables 1, 2", "consistency", "warning",
            f"{len(bad)} caption values disagree with the tables", "", "",
            "; ".join(bad) + "." + (f" Equal: {'; '.join(lines)}." if lines else ""),
            "It is unclear which values the figures used."))
    return out


def _claim_findings(ctx: Context) -> list[Finding]:
    from sympy.simplify.fu import TR8
    tr = ctx.tr
    out = []
    defs = {eq.lhs: eq.rhs for eq in tr.equations.values()}
    for c in tr.claims:
        if c.kind == "average":
            sig = defs[c.signal]
            e = sp.expand(TR8(sig))
            mean = sp.Add(*[a for a in sp.Add.make_args(e) if not a.has(t)])
            if not _same(mean, c.subject[0]):
                out.append(Finding(
                    f"eq{c.equation}-average", c.equation, "consistency", "warning",
                    f"Eq. ({c.equation}): the time average of {pp.printed_name(c.signal)} is "
                    f"{sp.sstr(mean)}, not {pp.printed_name(c.subject[0])}",
                    rf"\overline{{{L(c.signal)}}} = {L(c.subject[0])}\;\text{{(text)}}",
                    rf"\overline{{{L(c.signal)}}} = {L(mean)}",
                    f"{c.where}: “{c.quote}”. Eq. ({c.equation}) written as a Fourier sum: "
                    f"${L(e)}$; its constant part is ${L(mean)}$.",
                    f"The mean mesh stiffness is {sp.sstr(mean)}: a parameter set that takes "
                    f"K_m(0) from a measured mean stiffness overestimates it by K_0/2."))
        elif c.kind in ("frequency", "angular frequency"):
            sig = defs[c.signal]
            e = sp.expand(TR8(sig))
            freqs = set()
            for fn in e.atoms(sp.sin, sp.cos):
                arg = fn.args[0]
                if arg.has(t):
                    w = sp.cancel(arg / t)
                    freqs.add(w if c.kind == "angular frequency" else sp.cancel(w / (2 * sp.pi)))
            if freqs and not any(_same(f, c.subject[0]) for f in freqs):
                fr = sorted(freqs, key=sp.default_sort_key)
                out.append(Finding(
                    f"eq{c.equation}-frequency", c.equation, "consistency",
                    "warning" if c.equation != "2" else "info",
                    f"Eq. ({c.equation}): {pp.printed_name(c.signal)} oscillates at "
                    f"{', '.join(sp.sstr(f) for f in fr)}, not at the {c.kind} "
                    f"{pp.printed_name(c.subject[0])} the text names",
                    rf"{L(sig)}",
                    (rf"{L(e)}" if e != sig else "") + (r",\quad " if e != sig else "")
                    + r",\;".join((r"f = " if c.kind == "frequency" else r"\omega = ") + L(f)
                                   for f in fr),
                    f"{c.where}: “{c.quote}”. As a Fourier sum eq. ({c.equation}) is ${L(e)}$: "
                    f"{c.kind} {', '.join(f'${L(f)}$' for f in fr)}.",
                    ("sin²(2π f_m t) = ½ − ½ cos(4π f_m t): the mesh stiffness varies at twice the "
                     "stated mesh frequency, so every statement about 'the mesh frequency' (Fig. 9: "
                     "w_m = 0.05 Hz, 0.5 Hz) is about a stiffness varying at 0.1 Hz, 1 Hz."
                     if c.equation == "1" else
                     "w_i is called a frequency but enters without 2π (eqs. 1 and 3 write 2π f t): "
                     "either it is an angular frequency or the factor 2π is missing; moot while e(t) "
                     "enters no equation.")))
        elif c.kind == "depends on":
            sig = defs[c.signal]
            if not sig.has(c.subject[0]):
                out.append(Finding(
                    f"eq{c.equation}-dependence", c.equation, "consistency", "warning",
                    f"Eq. ({c.equation}) varies with {', '.join(plain(x) for x in sorted(str(s) for s in sig.free_symbols) if x in ('t', 'theta1', 'theta2', 'theta3', 'theta4'))}, "
                    f"not with {plain(str(c.subject[0]))} as the text says",
                    rf"{L(c.signal)} = {L(sig)}",
                    rf"{L(c.signal)} = {L(sig.xreplace({t: c.subject[0]}))}\;\text{{(as described)}}",
                    f"{c.where}: “{c.quote}”. The free symbols of eq. ({c.equation}) are "
                    f"{', '.join(sorted(s.name for s in sig.free_symbols))}.",
                    "A back-EMF ripple locked to the rotor position has a frequency proportional "
                    "to the generator speed; the printed T_j sin(w_j t) has a fixed frequency. "
                    "gearsym offers both (generator='time' as printed, 'position' as described)."))
        elif c.kind == "influence":
            free = printed_model_symbols(tr)
            for s in c.subject:
                if s not in free:
                    out.append(Finding(
                        f"claim-influence-{s.name}", "conclusions", "consistency", "error",
                        f"The conclusions rank the influence of {s.name}, which the printed model "
                        "does not contain",
                        "", "",
                        f"{c.where}: “{c.quote}”. ∂(right-hand side of the printed 4-DOF model, "
                        f"eqs. 16–19 with eqs. 1–7)/∂{s.name} ≡ 0: {s.name} is absent from it.",
                        f"A simulation of the printed equations cannot show any effect of {s.name}; "
                        "the ranking cannot come from the printed model."))
    return out


def _eq6_findings(ctx: Context) -> list[Finding]:
    eq = ctx.tr.equations["6"]
    pw = eq.rhs
    if not isinstance(pw, sp.Piecewise):
        return []
    x = pp.u_i
    s = P["sigma"]
    holes = []
    one = {s: sp.Integer(1)}
    eps = sp.Rational(1, 10**9)
    for point in (s, -s):
        p0 = point.xreplace(one)
        val = pw.xreplace(one).xreplace({x: p0})
        if val is sp.nan or (isinstance(val, sp.Piecewise) and not val.args):
            left = pw.xreplace(one).xreplace({x: p0 - eps})
            right = pw.xreplace(one).xreplace({x: p0 + eps})
            holes.append((p0, left, right))
    if not holes:
        return []
    cont = all(abs(float(a - b)) <= 2 * eps for _, a, b in holes)
    return [Finding(
        "eq6-boundary", "6", "consistency", "info",
        "Eq. (6) leaves f(u) undefined at u = ±σ (strict inequalities)"
        + ("; f is continuous there, so it is harmless" if cont else ""),
        L(pw), L(sp.Piecewise((x - s, x > s), (x + s, x < -s), (0, True))),
        "At σ = 1: " + "; ".join(f"f({sp.sstr(p)}) is undefined, f({sp.sstr(p)} ∓ 1e-9) = "
                                f"{num(a)}, {num(b)}" for p, a, b in holes) + ".",
        "None for the dynamics (a set of measure zero, f continuous); a code generator must "
        "still assign the boundary to one branch (gearsym: the gap).")]


# ---------------------------------------------------------------------------------------------
# Running the audit
# ---------------------------------------------------------------------------------------------
_CHECKS: tuple[Callable[[Context], list[Finding]], ...] = (
    _symbolic_findings, _lhs_findings, _u_findings, _coefficient_findings,
    _dimension_findings,
    _rigid_body_findings, _constraint_findings, _nonconservative_findings, _eq4_findings,
    _meaning_findings, _spelling_findings, _where_findings, _usage_findings, _table_findings,
    _caption_findings, _claim_findings, _eq6_findings,
)

#: checks whose outcome can change under a repair of eqs. (7), (16)–(19) (used to link findings
#: to switches); the others do not read those equations' printed errors
_LINK_CHECKS = (_symbolic_findings, _u_findings, _dimension_findings, _nonconservative_findings,
                _usage_findings, _claim_findings)

_SEV = {s: i for i, s in enumerate(SEVERITIES)}
_KIND = {k: i for i, k in enumerate(KINDS)}


def _run_checks(tr: pp.Transcription, checks: Iterable[Callable[[Context], list[Finding]]],
                brief: bool = False) -> list[tuple[str, Finding]]:
    """(name of the producing check, finding) for every finding of ``checks``."""
    ctx = _context(tr, brief)
    out: list[tuple[str, Finding]] = []
    for chk in checks:
        out += [(chk.__name__, f) for f in chk(ctx)]
    ids = [f.id for _, f in out]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise RuntimeError(f"duplicate finding ids: {dup}")
    return out


def run_audit(tr: pp.Transcription | None = None, *,
              link_switches: bool = True) -> list[Finding]:
    """Run every check on the transcription (default: the paper as printed).

    Each finding's ``switch`` is the gear4-paper switch whose repair (applied at 0 to the
    transcription, :data:`paper.REPAIRS`) makes the finding disappear, determined by re-running
    the checks that read the repaired equations (``link_switches=False`` skips this and leaves
    every ``switch`` None). Findings are ordered by severity, then kind, then equation, then id.
    The result is memoized per transcription (``_audit.cache_clear()`` forgets it).
    """
    return list(_audit(tr or pp.transcription(), link_switches))


@functools.lru_cache(maxsize=8)
def _audit(tr: pp.Transcription, link_switches: bool) -> tuple[Finding, ...]:
    found = _run_checks(tr, _CHECKS)
    link_names = {c.__name__ for c in _LINK_CHECKS}
    switch_of: dict[str, str] = {}
    for rep in (pp.REPAIRS if link_switches else ()):
        after = {f.id for _, f in _run_checks(rep.apply(tr, sp.Integer(0)), _LINK_CHECKS,
                                              brief=True)}
        for producer, f in found:
            if producer in link_names and f.id not in after:
                switch_of.setdefault(f.id, rep.switch)
    out = [Finding(**{**f.to_dict(), "switch": switch_of.get(f.id)}) for _, f in found]
    return tuple(sorted(out, key=lambda f: (_SEV[f.severity], _KIND[f.kind], _eqkey(f.equation),
                                            f.id)))


# ---------------------------------------------------------------------------------------------
# Reports
# ---------------------------------------------------------------------------------------------
def findings_json(findings: Iterable[Finding]) -> str:
    """The findings as deterministic JSON (sorted keys, stable order)."""
    return json.dumps([f.to_dict() for f in findings], sort_keys=True, indent=2,
                      ensure_ascii=False) + "\n"


_METHOD = """\
## Method

Three forms of the equations of motion are compared, equation by equation and term by term:

1. **printed** — the paper's eqs. (1)–(20) and the coefficient definitions under eq. (19),
   transcribed symbol for symbol (`derivation/paper.py`);
2. **the paper's own procedure** — its reduction to four degrees of freedom carried out
   literally on the printed eqs. (8)–(15): differentiate (14)–(15) twice, substitute into
   (12)–(13), add the results to (9)–(10);
3. **Lagrange** — Lagrange's equations of the model's kinetic energy, potential energy,
   Rayleigh dissipation and loads (`derivation/lagrange.py`): `gear6` for eqs. (8)–(13),
   `gear4` (no-slip constraint x2 = r2 θ2, x3 = r3 θ3 substituted, checked against the
   multiplier derivation) for eqs. (16)–(19).

All three are brought to one form: the mesh group $C_m f'(u) + K_m(t) f(u)$ (Lagrange: the mesh
force $K_m(t) f(u) + C_m h(u)\\dot u$) becomes one symbol $F$, the loads are the atoms $T_t(t)$,
$T_m(t)$, and each equation reads $J\\,\\ddot q = \\sum_a N_a\\,a$ over the atoms $a$ (states,
$F$, $T_t$, $T_m$). $J$ is the effective inertia (for eqs. 16–19 the common denominator of the
printed coefficients) and $[a]$ denotes the coefficient $N_a$. Each mesh coefficient is split into
its β-free factor and its helix factor. Eq. (7)'s sign convention is binding (DESIGN.md).

Every sum of every printed equation is also checked for dimensional homogeneity
(`derivation/dimensions.py`, SI dimensions from `sympy.physics.units`, angles dimensionless),
with $f'(u)$ read both as the derivative $df/du$ and as the rate $d f(u)/dt$. Physics checks
(steady power flow, rigid-body mode, the constraint's effect on the bearings, symmetry of the
mesh stiffness) and consistency checks of the text, glossary, tables and captions complete the
audit. Every finding below is produced by a check that runs on the transcription; the tests
perturb the transcription and see findings appear and disappear.

The *switch* column names the `gear4-paper` switch (`err_*`, 1 = as printed, 0 = repaired) whose
repair removes the finding; `gear4-paper` with every switch at 0 is `gear4`.
"""


def _where_label(equation: str) -> str:
    return f"eq. {equation}" if equation[:1].isdigit() else equation


def _md_escape(s: str) -> str:
    return s.replace("|", r"\|")


def audit_markdown(findings: list[Finding]) -> str:
    """AUDIT.md: summary table, method, one section per finding (deterministic)."""
    n = {s: sum(1 for f in findings if f.severity == s) for s in SEVERITIES}
    out = ["# Audit of the printed equations", "",
           "Arreyndip, Dikande, Joseph, *Nonlinear Multi-Frequency Dynamics of Wind Turbine "
           "Components with a Single-Mesh Helical Gear Train*, Math. Comput. Appl. 23(1):12, 2018.",
           "",
           "Generated by `gearsym derive` from `derivation/audit.py`; do not edit. "
           f"{len(findings)} findings: {n['error']} errors, {n['warning']} warnings, "
           f"{n['info']} notes.", "",
           "## Summary", "",
           "| id | eq. | kind | severity | switch | finding |", "|---|---|---|---|---|---|"]
    for f in findings:
        out.append(f"| [`{f.id}`](#{f.id}) | {_md_escape(f.equation)} | {f.kind} | {f.severity} | "
                   f"{'`' + f.switch + '`' if f.switch else ''} | {_md_escape(f.title)} |")
    out += ["", _METHOD, "## Findings", ""]
    for f in findings:
        out += [f'<a id="{f.id}"></a>', f"### `{f.id}` — {f.title}", "",
                f"*{_where_label(f.equation)} · {f.kind} · {f.severity}"
                + (f" · switch `{f.switch}`" if f.switch else "") + "*", ""]
        if f.printed:
            out += ["**Printed**", "", f"$$\n{f.printed}\n$$", ""]
        if f.derived:
            out += ["**Derived**", "", f"$$\n{f.derived}\n$$", ""]
        if f.evidence:
            out += ["**Evidence**", "", f.evidence, ""]
        if f.consequence:
            out += ["**Consequence**", "", f.consequence, ""]
    return "\n".join(out).rstrip() + "\n"


def write_reports(findings: list[Finding], outdir: str | Path) -> list[Path]:
    """Write ``AUDIT.md`` and ``audit.json`` into ``outdir``; return the paths written."""
    d = Path(outdir)
    d.mkdir(parents=True, exist_ok=True)
    md, js = d / "AUDIT.md", d / "audit.json"
    md.write_text(audit_markdown(list(findings)), encoding="utf-8")
    js.write_text(findings_json(findings), encoding="utf-8")
    return [md, js]
