"""The printed equations as a system: the symbols the printed 4-DOF model contains, which
acceleration each of eqs. (16)–(19) determines, the mesh deflection of eq. (7), the
coefficients one by one, the equations that agree, and eq. (6)'s boundaries."""

from __future__ import annotations

import sympy as sp

from .. import backlash as bl
from .. import paper as pp
from ..symbols import P, t
from .compare import helix_split
from .context import Context
from .finding import Finding
from .formatting import L, aligned, eq_list, num, plain
from .forms import ATOMS, PARAM_ROLE, same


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


def lhs_findings(ctx: Context) -> list[Finding]:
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
                f"eq{lab}-lhs", lab, "symbolic", "changes-results",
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


def u_findings(ctx: Context) -> list[Finding]:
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
        return [Finding("eq7-mesh-deflection", "7", "symbolic", "changes-results",
                        "Eq. (7): the mesh deflection differs from Lagrange's",
                        L(u7), L(ctx.g6.outputs["u"]), f"$$u_{{printed}} - u = {L(d6)}$$",
                        "The mesh force acts on another deflection than the model's.")]
    if ctx.brief:
        return [Finding("transmission-error", "", "symbolic", "changes-results", "")]
    dep = P["e_0"] in printed_model_symbols(tr)
    users = sorted(lab for lab, eq in tr.equations.items()
                   if lab != "2" and eq.has(pp.e_i(t)))
    return [Finding(
        "transmission-error", "2, 7", "symbolic", "changes-results",
        "The static transmission error e(t) of eq. (2) never enters the mesh deflection u of "
        "eq. (7)",
        rf"u = {L(tr.equations['7'].rhs)}",
        rf"u = {L(ctx.g6.outputs['u'])}",
        "$$" + aligned([rf"u_{{\text{{eq. 7}}}} - u_{{\text{{Lagrange}}}} = {L(d6)}",
                        rf"u_{{\text{{procedure, 4-DOF}}}} - u_{{\text{{gear4}}}} = {L(d4)}"])
        + "$$\n\nEq. (2)'s e_i(t) is used by " + (", ".join(f"eq. ({x})" for x in users)
                                                 if users else "no other equation")
        + "; ∂(printed 4-DOF right-hand side)/∂e_0 " + ("≢ 0." if dep else "≡ 0."),
        "In the printed model e_0 cannot influence anything, yet the abstract and the "
        "conclusions rank the static transmission error among the internal excitations "
        "(see `claim-influence-e_0`). gear6/gear4 include it (u − e(t)).")]


def coefficient_findings(ctx: Context) -> list[Finding]:
    """The coefficient table (printed vs procedure vs Lagrange) and the agreeing equations."""
    tr = ctx.tr
    head = ["| coefficient | printed | paper's procedure | Lagrange (gear4) | printed = Lagrange |",
            "|---|---|---|---|---|"]
    entries: list[tuple[int, str]] = []
    for lab in ("17", "18"):
        coord = ctx.assign[lab][0]
        eq = tr.equations[lab]
        rhs = sp.expand(eq.rhs.xreplace({tr.mesh_group: pp.F}))
        lr, qr = ctx.rows4[coord].acc(), ctx.rowsP[coord].acc()
        for name, a in ATOMS:
            cu = sp.diff(rhs, a)
            cs = [s for s in cu.free_symbols if s in pp.COEF.values()]
            if len(cs) != 1:
                continue
            (cs_,) = cs
            n = cs_.name
            factor = sp.cancel(cu / cs_)
            if name == "F":
                sgn = -1 if factor.could_extract_minus_sign() else 1
                d_l, h_l = helix_split(lr.get("F", 0))
                d_q, h_q = helix_split(qr.get("F", 0))
                _, h_p = helix_split(factor)
                vl, vq = sgn * d_l, sgn * d_q
                pv = tr.coefficients[n]
                k = 2 * pp.COEFFICIENT_NAMES.index(n)
                entries.append((k, f"| ${L(cs_)}$ | ${L(pv)}$ | ${L(vq)}$ | ${L(vl)}$ | "
                               f"{'yes' if same(pv, vl) else 'no'} |"))
                entries.append((k + 1, f"| helix factor of ${L(cs_)}$ | ${L(h_p)}$ | ${L(h_q)}$ "
                               f"| ${L(h_l)}$ | {'yes' if same(h_p, h_l) else 'no'} |"))
            else:
                vl = sp.cancel(lr.get(name, 0) / factor)
                vq = sp.cancel(qr.get(name, 0) / factor)
                pv = tr.coefficients[n]
                entries.append((2 * pp.COEFFICIENT_NAMES.index(n),
                                f"| ${L(cs_)}$ | ${L(pv)}$ | ${L(vq)}$ | ${L(vl)}$ | "
                                f"{'yes' if same(pv, vl) else 'no'} |"))
    lines = head + [line for _, line in sorted(entries)]
    agree = []
    for lab in ("8", "9", "10", "11", "12", "13", "16", "17", "18", "19"):
        cs = [c for c in ctx.cmps if c.label == lab]
        if cs and all(c.agrees for c in cs):
            agree.append(lab)
    n_ok = sum(1 for line in lines[2:] if line.endswith("yes |"))
    return [
        Finding("coefficients", "17, 18", "symbolic", "notation",
                "The coefficients under eq. (19), one by one: printed vs the paper's own "
                "procedure vs Lagrange",
                "", "",
                "Acceleration-form coefficients (each mesh coefficient split into its β-free "
                "factor δ and its helix factor):\n\n" + "\n".join(lines),
                f"{n_ok} of {len(lines) - 2} entries agree with Lagrange's equations."),
        Finding("agreements", eq_list(agree) if agree else "—", "symbolic", "notation",
                "Printed equations that agree with Lagrange's equations term by term",
                "", "",
                ("Eqs. " + ", ".join(f"({x})" for x in agree) + " agree exactly with gear6 / "
                 "gear4 in the common form (J, and the coefficient of every atom)."
                 if agree else "No printed equation of motion agrees exactly.")
                + " Eq. (7)'s sign convention (u = r2 cos β θ2 + r3 cos β θ3 + sin β x2 − sin β "
                "x3) is binding, so the mesh terms of eqs. (9)–(10) agree with Lagrange.",
                "These equations can be used as printed.")]


def eq6_findings(ctx: Context) -> list[Finding]:
    """Eq. (6): points where the printed dead zone is undefined."""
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
        "eq6-boundary", "6", "consistency", "notation",
        "Eq. (6) leaves f(u) undefined at u = ±σ (strict inequalities)"
        + ("; f is continuous there, so it is harmless" if cont else ""),
        L(pw), L(sp.Piecewise((x - s, x > s), (x + s, x < -s), (0, True))),
        "At σ = 1: " + "; ".join(f"f({sp.sstr(p)}) is undefined, f({sp.sstr(p)} ∓ 1e-9) = "
                                f"{num(a)}, {num(b)}" for p, a, b in holes) + ".",
        "None for the dynamics (a set of measure zero, f continuous); a code generator must "
        "still assign the boundary to one branch (gearsym: the gap; with σ = 0 there is no "
        "gap: f(u) = u, and the gated damping's h(u) is 1 at u = 0 too).")]
