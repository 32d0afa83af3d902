"""Conventions are choices: the two readings of eq. (15), the two senses of the generator
angle, and the modelling choices the "derived" columns contain.

Eq. (15) as printed (x3 = r3 θ3) and eq. (18)'s helix factor cos β + sin β cannot both follow
from eq. (7): each reading is derived (``lagrange.gear4`` with ``Options(constraint=…)``) and
its consequences computed — the speed ratio that keeps the mesh closed, the symmetry of the
printed mesh stiffness under that reading's mesh deflection, and which printed equations of
motion agree with it term by term. The generator-torque sign is treated the same way: θ3 and
θ4 counted in θ1's sense (eq. 7's convention) or each in its own sense of rotation.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import sympy as sp

from .. import lagrange
from .. import paper as pp
from ..physics import Options
from ..symbols import P
from .compare import compare_rows, helix_split
from .context import Context
from .finding import Finding
from .formatting import L, eq_list, num, plain
from .forms import ATOM_LATEX, Row, lagrange_rows, printed_row, same

#: the readings of eq. (15): option value → (x3 in terms of θ3, its description)
READINGS: dict[str, str] = {
    "printed": "x3 = r3 θ3 (eq. 15 as printed)",
    "mirrored": "x3 = −r3 θ3 (wheel 2's angle counted in its own sense)",
}
#: the option value gearsym's gear4 uses (Options().constraint)
GEAR4_READING = Options().constraint


@dataclass(frozen=True)
class Reading:
    """The consequences of one reading of eq. (15), computed."""

    name: str
    u: sp.Expr  # the mesh deflection under the constraint (no transmission error)
    ratio: sp.Expr  # θ̇3/θ̇2 with u̇ = 0
    singular: tuple[sp.Expr, ...]  # helix angles in (0, π/2) where the ratio diverges
    printed_mesh_asym: sp.Expr  # K23 − K32 of the printed eqs. 17-18 mesh stiffness
    disagree: tuple[tuple[str, str], ...]  # (printed eq., atom) that differ from Lagrange
    helix18: sp.Expr  # Lagrange's helix factor of the θ3 mesh term
    axial_ratio: sp.Expr  # ẋ3/ẋ2 in rolling (u̇ = 0): > 0 the wheels move axially in one sense


@functools.lru_cache(maxsize=4)
def _rows4(reading: str) -> tuple[lagrange.EquationsOfMotion, dict[str, Row]]:
    eom = lagrange.gear4(Options(constraint=reading))
    return eom, lagrange_rows(eom)


def reading_consequences(ctx: Context, reading: str) -> Reading:
    """Derive gear4 under one reading of eq. (15) and compute what follows from it."""
    eom, rows = _rows4(reading)
    S = pp.S
    b = P["beta"]
    u = eom.outputs["u"].xreplace({P["e_0"]: 0})
    ratio = sp.factor(sp.cancel(-sp.diff(u, S["theta2"]) / sp.diff(u, S["theta3"])))
    dth3 = sp.factor(sp.diff(u, S["theta3"]))
    sing = tuple(x for x in sp.solve(sp.Eq(dth3, 0), b)
                 if x.is_real and 0 < float(x) < float(sp.pi / 2))
    km = sp.Symbol("K_m")
    prow = {}
    for lab in ("17", "18"):
        coord = ctx.assign[lab][0]
        prow[coord] = printed_row(ctx.tr, lab, coord)
    asym = sp.Integer(0)
    if all(r.J is not None for r in prow.values()):
        cs = sorted(prow)
        K = [[-prow[a].N.get("F", 0) * km * sp.diff(u, S[c]) for c in cs] for a in cs]
        asym = sp.factor(sp.expand(K[0][1] - K[1][0]))
    dis: list[tuple[str, str]] = []
    for lab in ("16", "17", "18", "19"):
        coord = ctx.assign[lab][0]
        for c in compare_rows(lab, printed_row(ctx.tr, lab, coord), rows[coord], None):
            if not c.agrees:
                dis.append((lab, c.atom))
    _, h18 = helix_split(rows["theta3"].acc().get("F", sp.Integer(0)))
    s3 = 1 if reading == "printed" else -1  # x3 = s3 r3 θ3 (x2 = r2 θ2)
    axial = sp.factor(s3 * P["r3"] * ratio / P["r2"])
    return Reading(reading, u, ratio, sing, asym, tuple(dis), h18, axial)


def _disagree_text(r: Reading) -> str:
    by: dict[str, list[str]] = {}
    for lab, atom in r.disagree:
        by.setdefault(lab, []).append(f"${ATOM_LATEX[atom]}$")
    return "; ".join(f"eq. ({lab}): {', '.join(a)}" for lab, a in by.items()) or "none"


def _helix_disagrees(r: Reading) -> bool:
    return any(lab == "18" and atom == "F" for lab, atom in r.disagree)


def eq15_reading_findings(ctx: Context) -> list[Finding]:
    """Eq. (15) read both ways: which printed equation is the error depends on the reading."""
    rs = {k: reading_consequences(ctx, k) for k in READINGS}
    h18 = helix_split(printed_row(ctx.tr, "18", ctx.assign["18"][0]).N.get("F", 0))[1]
    consistent = [k for k, r in rs.items() if not _helix_disagrees(r)]
    if "printed" in consistent:
        return []  # eq. (18) follows from eq. (15) as printed: nothing to choose
    b = P["beta"]
    vals = {b: ctx.values["Table 1"][b]}
    lines = ["| reading | mesh deflection u (e = 0) | speed ratio θ̇3/θ̇2 at u̇ = 0 | at β = π/6 "
             "| diverges at | printed eqs. (17)–(18) mesh stiffness | Lagrange's helix factor "
             "of the θ3 mesh term | printed terms of eqs. (16)–(19) that differ from Lagrange |",
             "|---|---|---|---|---|---|---|---|"]
    for k, r in rs.items():
        lines.append(
            f"| `{k}`: {READINGS[k]} | ${L(sp.factor(r.u))}$ | ${L(r.ratio)}$ | "
            f"{num(float(r.ratio.xreplace(vals).xreplace(ctx.values['Table 1'])))} | "
            f"{', '.join(plain(x) for x in r.singular) or '—'} | "
            + ("symmetric (conservative)" if r.printed_mesh_asym == 0 else
               f"not symmetric: $K_{{23}} - K_{{32}} = {L(r.printed_mesh_asym)}$")
            + f" | ${L(r.helix18)}$ | {_disagree_text(r)} |")
    other = [k for k in READINGS if k != "printed"]
    mirrored = rs[other[0]]
    ok = same(h18, mirrored.helix18)
    gr = rs[GEAR4_READING]
    return [Finding(
        "eq15-eq18-reading", "7, 15, 18", "symbolic", "inconsistent",
        "Eqs. (15) and (18) contradict each other under eq. (7): x3 = r3 θ3 gives the helix factor "
        f"{plain(rs['printed'].helix18)}, eq. (18)'s {plain(h18)} needs x3 = −r3 θ3",
        rf"x_3 = r_3\theta_3\ (\text{{eq. 15}}),\quad \text{{eq. (18) helix factor }} {L(h18)}",
        r"\begin{aligned}" + r" \\ ".join(
            rf"\text{{{k}: }} \partial u/\partial\theta_3 = {L(sp.factor(sp.diff(r.u, pp.S['theta3'])))}"
            for k, r in rs.items()) + r"\end{aligned}",
        "gear4 derived under each reading of eq. (15) (`lagrange.gear4(Options(constraint=…))`), "
        "eq. (7)'s sign convention kept:\n\n" + "\n".join(lines) + "\n\n"
        + " ".join(
            f"Under `{k}` the wheels move axially in "
            + ("the same sense" if ctx.v(r.axial_ratio) > 0 else "opposite senses")
            + f" (ẋ3/ẋ2 = ${L(r.axial_ratio)}$ = {num(ctx.v(r.axial_ratio))} when they roll) and "
            + ("eq. (18) is the printed error." if _helix_disagrees(r) else
               f"eq. (18)'s helix factor {'equals' if ok else 'differs from'} Lagrange's: eq. "
               "(15) is the printed error.") for k, r in rs.items())
        + " Eq. (11)'s −T_m (the generator angle counted in its own sense, see "
        "`generator-sign-convention`) points the same way as the mirrored reading.",
        f"gearsym's `gear4` uses the `{GEAR4_READING}` reading (`Options().constraint`): eqs. "
        "(14)–(15) are the paper's stated modelling assumption, and the audit reads an "
        "assumption as printed and an equation derived from it as the thing to check. With it "
        f"the gear ratio is {plain(gr.ratio)} ({'β-dependent' if gr.singular else 'fixed'}) "
        "and the printed mesh stiffness is not conservative (`eq18-helix`, "
        "`eq18-mesh-nonconservative`, `constraint-gear-ratio`). The other reading is "
        f"`load_model('gear4', options={{'constraint': '{other[0]}'}})`: ratio "
        f"{plain(mirrored.ratio)}, printed eqs. (17)–(18) conservative, eq. (18) consistent. "
        "Neither reading restores the rigid-body mode (`constraint-bearing-springs`); "
        "`gear4-torsional` (x2 = x3 = 0) does not need the choice.")]


# ---------------------------------------------------------------------------------------------
# the generator-torque sign
# ---------------------------------------------------------------------------------------------
_FLIP = ("theta3", "theta4")


def _flipped(rows: dict[str, Row]) -> dict[str, Row]:
    """Rows in coordinates θ3' = −θ3, θ4' = −θ4 (each wheel's angle in its own sense)."""
    out = {}
    for name, r in rows.items():
        N = {}
        for k, c in r.N.items():
            base = k.removesuffix("_dot")
            N[k] = -c if base in _FLIP else c
        if name in _FLIP:
            N = {k: -c for k, c in N.items()}
        out[name] = Row(name, r.J, N)
    return out


def _flip_u(u: sp.Expr) -> sp.Expr:
    S = pp.S
    return u.xreplace({S[n]: -S[n] for n in _FLIP})


@dataclass(frozen=True)
class SenseConvention:
    """One convention for the senses of θ3, θ4, and what follows (computed)."""

    name: str
    description: str
    theta4_dot: sp.Expr  # steady θ̇4 per unit θ̇1 (rigid-body mode, u̇ = 0, ẋ = 0)
    tm_coefficient: sp.Expr  # coefficient of T_m in Lagrange's θ4 equation
    agree: tuple[str, ...]  # printed eqs. among 7, 10, 11, 19 whose every term agrees
    disagree: tuple[tuple[str, str], ...]


def sense_conventions(ctx: Context) -> list[SenseConvention]:
    """Lagrange's gear6/gear4 in both angle conventions against the printed eqs. 7, 10, 11, 19."""
    S = pp.S
    u6 = ctx.g6.outputs["u"].xreplace({P["e_0"]: 0})
    u7 = ctx.tr.equations["7"].rhs.xreplace(pp.eq7_reading(ctx.tr))
    out = []
    for name, desc, flip in (("eq7", "θ3, θ4 counted in θ1's sense (eq. 7)", False),
                             ("own", "θ3, θ4 each counted in its own sense of rotation", True)):
        r6 = _flipped(ctx.rows6) if flip else ctx.rows6
        r4 = _flipped(ctx.rows4) if flip else ctx.rows4
        u = _flip_u(u6) if flip else u6
        rho = sp.cancel(-sp.diff(u, S["theta2"]) / sp.diff(u, S["theta3"]))
        agree, dis = [], []
        if same(u7, u):
            agree.append("7")
        else:
            dis.append(("7", "u"))
        for lab, rows in (("10", r6), ("11", r6), ("19", r4)):
            coord = ctx.assign[lab][0] if lab == "19" else printed_row(ctx.tr, lab).coord
            cs = compare_rows(lab, printed_row(ctx.tr, lab, coord), rows[coord], None)
            bad = [(lab, c.atom) for c in cs if not c.agrees]
            (dis.extend(bad) if bad else agree.append(lab))
        out.append(SenseConvention(name, desc, rho, r6["theta4"].N.get("T_m", sp.Integer(0)),
                                   tuple(agree), tuple(dis)))
    return out


_SIGN_ATOMS = ("u", "F", "T_m")


def _sign_agree(c: SenseConvention) -> list[str]:
    """Printed equations whose sign-carrying terms (u, F, T_m) agree with convention ``c``."""
    labs = ["7", "10", "11", "19"]
    bad = {lab for lab, atom in c.disagree if atom in _SIGN_ATOMS}
    return [lab for lab in labs if lab not in bad]


def generator_sign_findings(ctx: Context) -> list[Finding]:
    """The sign of T_m on θ4 in both angle conventions (which printed equations agree)."""
    cv = sense_conventions(ctx)
    tm11 = printed_row(ctx.tr, "11").N.get("T_m", sp.Integer(0))
    tm19 = printed_row(ctx.tr, "19", ctx.assign["19"][0]).acc().get("T_m", sp.Integer(0))
    if ctx.v(tm11) * ctx.v(tm19) > 0:  # the same sign: nothing to choose
        return []
    vals = ctx.values["Table 1"]
    lines = ["| convention | steady θ̇4/θ̇1 | T_m on θ4 that absorbs power (Lagrange) | printed "
             "equations that agree term by term | printed terms that differ |", "|---|---|---|---|---|"]
    for c in cv:
        by: dict[str, list[str]] = {}
        for lab, atom in c.disagree:
            by.setdefault(lab, []).append("u" if atom == "u" else f"${ATOM_LATEX[atom]}$")
        lines.append(f"| {c.description} | {num(float(c.theta4_dot.xreplace(vals)))} | "
                     f"${L(c.tm_coefficient * pp.T_m(sp.Symbol('t')))}$ | "
                     f"{eq_list(c.agree) if c.agree else 'none'} | "
                     + ("; ".join(f"eq. ({k}): {', '.join(v)}" for k, v in by.items()) or "none")
                     + " |")
    eq7 = next(c for c in cv if c.name == "eq7")
    return [Finding(
        "generator-sign-convention", "7, 10, 11, 19", "physics", "inconsistent",
        "The sign of T_m is a convention: eq. (11)'s −T_m is right if θ4 is counted in its own "
        "sense, eq. (19)'s +T_m if it is counted in θ1's sense as eqs. (7) and (10) do",
        rf"\text{{eq. (11): }} {L(tm11)}\,T_m,\quad \text{{eq. (19): }} {L(tm19)}\,T_m/I_4",
        r"\text{Lagrange, eq. 7's convention: } " + L(eq7.tm_coefficient) + r"\,T_m",
        "Lagrange's gear6 (eqs. 7–13) and gear4 (eq. 19) written in both conventions (the "
        "second by θ3 → −θ3', θ4 → −θ4'), compared with the printed equations term by term:\n\n"
        + "\n".join(lines) + "\n\nIn either convention the generator absorbs power. The printed "
        "set mixes them: the sign-carrying terms (u, F, T_m) of "
        + "; ".join(f"eq{'s' if len(v) > 1 else ''}. ({', '.join(v)}) follow "
                    f"{c.description}" for c, v in
                    ((c, _sign_agree(c)) for c in cv) if v) + ".",
        "gearsym keeps eq. (7)'s convention (it fixes the mesh deflection, the one equation every "
        "other one is derived from) and therefore +T_m on θ4 (`Drivetrain.generator_sign = +1`, "
        "eq. 19): with eq. (11)'s −T_m in that convention the generator motors "
        "(`eq11-generator-torque`).")]


# ---------------------------------------------------------------------------------------------
# modelling choices in the derived columns
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Choice:
    """A modelling choice that a derived form contains (not forced by the derivation)."""

    id: str
    gearsym: str
    alternative: str
    why: str
    #: whether a finding's derived form contains this choice
    applies: Callable[[Finding], bool]


CHOICES: tuple[Choice, ...] = (
    Choice("generator-sign", "+T_m on θ4 (eq. 19)", "−T_m (eq. 11) with θ3, θ4 in their own sense",
           "follows from eq. (7)'s convention (see `generator-sign-convention`)",
           lambda f: f.root_cause == "generator-torque-sign"),
    Choice("transmission-error-sign", "u = … − e(t)", "u = … + e(t)",
           "the paper never uses e(t); its sign only shifts the phase of a harmonic input",
           lambda f: "e_{0}" in f.derived),
    Choice("mesh-damping", "C_m h(u) u̇ (gated: zero in the backlash)", "C_m u̇ (option "
           "mesh_damping='always')", "the paper's C_m f'(u) is homogeneous only as a rate "
           "(`dim-mesh-fprime`); gated is its literal reading",
           lambda f: f.id == "dim-mesh-fprime" or r"h{\left(" in f.derived),
    Choice("frequencies-in-hz", "sin(2π f t), every f_* in Hz", "sin(w t), w in rad/s",
           "eqs. (1), (3) print 2π f, eqs. (2), (5) print w t; the text gives 'Hz'",
           lambda f: r"2 \pi f" in f.derived),
    Choice("constraint-reading", "x3 = r3 θ3 (eq. 15 as printed)", "x3 = −r3 θ3 (option "
           "constraint='mirrored')", "see `eq15-eq18-reading`",
           lambda f: f.root_cause == "helix-sign-convention" and f.id != "eq15-eq18-reading"),
)


def choices_of(f: Finding) -> list[str]:
    """Ids of the modelling choices a finding's derived form contains."""
    return [c.id for c in CHOICES if f.derived and c.applies(f)]


def choices_table() -> str:
    """Markdown table of the modelling choices."""
    out = ["| choice | gearsym | the other choice | why |", "|---|---|---|---|"]
    out += [f"| `{c.id}` | {c.gearsym} | {c.alternative} | {c.why} |" for c in CHOICES]
    return "\n".join(out)
