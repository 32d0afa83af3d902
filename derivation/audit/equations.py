"""Symbolic findings of the equation comparison: the disagreeing comparisons grouped by what
they involve, one finding per group (effective inertia, bearing stiffness and damping, helix
factor, damping to ground, generator torque, radius on the axial mesh force, or generic)."""

from __future__ import annotations

import re
from collections.abc import Callable

import sympy as sp

from .. import paper as pp
from ..symbols import P
from .compare import Cmp, classify, group_id, helix_split
from .context import Context
from .finding import Finding
from .formatting import L, aligned, eq_key, eq_list, num, plain
from .forms import ATOM, ATOM_LATEX, PARAM_ROLE, printed_row, procedure_rows, row_expr, same
from .physics import steady_power_flow


def _coef_names(tr: pp.Transcription, label: str, atom: str) -> list[str]:
    """The printed coefficient symbols multiplying ``atom`` in eq. ``label`` (β2, δ1 …)."""
    eq = tr.equations[label]
    rhs = eq.rhs.xreplace({tr.mesh_group: pp.F})
    if atom == "J":
        return []
    c = sp.diff(sp.expand(rhs), ATOM[atom]) if atom in ATOM else sp.Integer(0)
    return sorted((s.name for s in c.free_symbols if s in pp.COEF.values()),
                  key=pp.COEFFICIENT_NAMES.index)


def _coef_latex(name: str) -> str:
    return L(pp.COEF[name])


def _cmp_line(c: Cmp, which: str) -> str:
    e = {"printed": c.printed, "derived": c.derived, "procedure": c.procedure}[which]
    if c.atom == "J":
        return rf"\text{{eq. ({c.label}): }} J_{{{c.coord[-1]}}} = {L(e)}"
    return rf"\text{{eq. ({c.label}): }} [{ATOM_LATEX[c.atom]}]\; {L(e)}"


def symbolic_findings(ctx: Context) -> list[Finding]:
    """One finding per group of disagreeing comparisons (printed vs Lagrange)."""
    groups: dict[str, list[Cmp]] = {}
    for c in ctx.cmps:
        if not c.agrees:
            groups.setdefault(group_id(c), []).append(c)
    out: list[Finding] = []
    for gid in sorted(groups):
        cs = groups[gid]
        if ctx.brief:
            out.append(Finding(gid, "", "symbolic", "changes-results", ""))
            continue
        maker = _MAKERS.get(gid) or _MAKERS.get(re.sub(r"^eq\d+-", "eq*-", gid))
        out.append((maker or _generic_symbolic)(ctx, gid, cs))
    return out


def _generic_symbolic(ctx: Context, gid: str, cs: list[Cmp]) -> Finding:
    labels = sorted({c.label for c in cs}, key=eq_key)
    ref = "Lagrange's equations (gear6)" if int(labels[0]) <= 13 else "Lagrange's equations (gear4)"
    ev = []
    for c in cs:
        diff = sp.cancel(sp.together(sp.expand(c.printed - c.derived)))
        ev.append(rf"\text{{eq. ({c.label}), }} [{ATOM_LATEX[c.atom]}]:\;"
                  rf" \text{{printed}} - \text{{Lagrange}} = {L(diff)}")
        if c.procedure is not None:
            ev[-1] += (r"\quad(\text{procedure } " + ("=" if same(c.procedure, c.printed)
                                                      else r"\neq") + r" \text{ printed})")
    atoms = ", ".join(sorted({c.atom for c in cs}))
    return Finding(
        gid, eq_list(labels), "symbolic", "changes-results",
        f"eq. ({', '.join(labels)}): the {classify(cs[0])[0].replace('-', ' ')} term(s) "
        f"[{atoms}] differ from {ref}",
        aligned([_cmp_line(c, "printed") for c in cs]),
        aligned([_cmp_line(c, "derived") for c in cs]),
        "$$" + aligned(ev) + "$$\n\nForm compared: " + cs[0].form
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
                        ok &= same(pr.J, lr.J)
                    else:
                        ok &= same(pr.N.get(a, 0), lr.N.get(a, 0))
                parts.append(("✓ " if ok else "✗ ") + nm)
            same_printed = all(same(rows[f"theta{i}"].J, printed_row(tr, lab, f"theta{i}").J)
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
    labels = sorted({c.label for c in Js}, key=eq_key)
    names = {lab: [n for n in pp.COEFFICIENT_NAMES
                   if n in {s.name for s in ctx.tr.equations[lab].rhs.free_symbols}]
             for lab in labels}
    ev = []
    for c in Js:
        ev.append(rf"\text{{eq. ({c.label}): }} {L(c.printed)} - \left({L(c.derived)}\right) = "
                  rf"{L(sp.factor(sp.expand(c.printed - c.derived)))},\quad"
                  + (r"\text{procedure} = \text{printed}" if same(c.procedure, c.printed)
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
        gid, eq_list(labels), "symbolic", "changes-results",
        "Effective inertia of the gear wheels: I + m r printed where the constraint gives I + m r²",
        aligned([_cmp_line(c, "printed") for c in Js]),
        aligned([_cmp_line(c, "derived") for c in Js]),
        "$$" + aligned(ev) + "$$\n\nThe printed denominators of " + coefs + " are the "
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
    labels = sorted({c.label for c in cs}, key=eq_key)
    pl, dl, ev, cons = [], [], [], []
    for c in cs:
        names = _coef_names(ctx.tr, c.label, c.atom)
        Jd = ctx.rows4[c.coord].J
        sign = -1 if c.printed.could_extract_minus_sign() else 1
        for n in names:
            pl.append(rf"{_coef_latex(n)} = {L(ctx.tr.coefficients[n])}")
            dl.append(rf"{_coef_latex(n)} = {L(sign * c.derived / Jd)}")
        diff = sp.factor(sp.expand(c.printed - c.derived))
        ev.append(rf"\text{{eq. ({c.label}), }} [{ATOM_LATEX[c.atom]}]:\; {L(c.printed)} - "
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
        gid, eq_list(labels), "symbolic", "changes-results",
        f"Bearing {what} referred to the wheel rotation: {sym} r printed where the constraint "
        f"gives {sym} r²",
        aligned(pl), aligned(dl),
        "$$" + aligned(ev) + "$$\n\nTorque-form coefficients (J θ̈ = Σ N·atom). Under x = r θ "
        f"the bearing {'potential ½ k x²' if what == 'stiffness' else 'dissipation ½ c ẋ²'} "
        f"becomes ½ {sym} r² θ{'²' if what == 'stiffness' else '̇²'}: a torsional "
        f"{what} {sym} r² to ground. The printed {sym} r is a "
        f"{'force' if what == 'stiffness' else 'force per speed'}, added to the shaft "
        f"{what} (a torque per rad): the sum is inhomogeneous. Same cause as "
        "`effective-inertia` (the axial equation added to the torsional one without the factor r).",
        f"At Table 1 values ({unit}): " + "; ".join(cons) + ".")


def _helix_finding(ctx: Context, gid: str, cs: list[Cmp]) -> Finding:
    (c,) = [x for x in cs if x.atom == "F"]
    dp, hp = helix_split(c.printed)
    dd, hd = helix_split(c.derived)
    dq, hq = helix_split(c.procedure) if c.procedure is not None else (None, None)
    names = _coef_names(ctx.tr, c.label, "F")
    b = P["beta"]
    vals = {b: ctx.values["Table 1"][b]}
    a1, a2 = float(hp.xreplace(vals)), float(hd.xreplace(vals))
    other = [x for x in ctx.cmps if x.label != c.label and x.atom == "F" and x.label in
             ("16", "17", "18", "19")]
    ok_other = [x.label for x in other if x.agrees or same(helix_split(x.printed)[1],
                                                           helix_split(x.derived)[1])]
    u4 = ctx.proc["u"]
    du = sp.factor_terms(sp.diff(u4, pp.S[c.coord]))
    return Finding(
        gid, c.label, "symbolic", "changes-results",
        f"Helix factor of the mesh term of eq. ({c.label}): {plain(hp)} printed where the "
        f"constraint gives {plain(hd)}",
        rf"{', '.join(_coef_latex(n) for n in names)}\,F\,\left({L(hp)}\right)",
        rf"{', '.join(_coef_latex(n) for n in names)}\,F\,\left({L(hd)}\right)",
        "$$" + aligned([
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
        "`eq18-mesh-nonconservative`). This holds for eq. (15) as printed; with x3 = −r3 θ3 "
        "this factor is right and eq. (15) is the misprint (`eq15-eq18-reading`).")


def _ground_damping_finding(ctx: Context, gid: str, cs: list[Cmp]) -> Finding:
    lab = cs[0].label
    ev = []
    for c in cs:
        ev.append(rf"[{ATOM_LATEX[c.atom]}]:\; \text{{printed }} {L(c.printed)},\;"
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
        gid, "11 vs 19" if lab == "11" else lab, "symbolic", "changes-results", title,
        aligned([_cmp_line(c, "printed") for c in cs]),
        aligned([_cmp_line(c, "derived") for c in cs]),
        "$$" + aligned(ev) + "$$" + note, cons)


def _eq11_19_comparison(ctx: Context) -> str:
    """Markdown table: eq. (11)/I4 vs eq. (19) vs Lagrange, atom by atom."""
    r11 = printed_row(ctx.tr, "11").acc()
    coord19 = ctx.assign["19"][0]
    r19 = printed_row(ctx.tr, "19", coord19).acc()
    rl = ctx.rows4[coord19].acc()
    keys = sorted(set(r11) | set(r19) | set(rl), key=lambda k: list(ATOM).index(k)
                  if k in ATOM else 99)
    z = sp.Integer(0)
    lines = ["| atom | eq. (11) / I4 | eq. (19) | Lagrange |", "|---|---|---|---|"]
    for k in keys:
        a, b, c = r11.get(k, z), r19.get(k, z), rl.get(k, z)
        if same(a, b) and same(b, c):
            continue
        lines.append(f"| ${ATOM_LATEX[k]}$ | ${L(a)}$ | ${L(b)}$ | ${L(c)}$ |")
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
        gid, "11 vs 19", "physics", "changes-results",
        "Sign of the generator torque: eq. (11) prints −T_m, eq. (19) +T_m; with −T_m the "
        "generator motors" if motoring else "Sign of the generator torque in eq. (11) differs "
        "from eq. (19) and Lagrange",
        rf"\text{{eq. (11): }} {L(ctx.tr.equations['11'])}",
        aligned([rf"\text{{eq. (19): }} {L(ctx.tr.equations['19'].rhs)}",
                 rf"\text{{Lagrange: }} I_4 \ddot\theta_4 = {L(row_expr(ctx.rows6['theta4']))}"]),
        "Power-flow check: steady rotation of the 6-DOF model under the mean loads (the rigid-body "
        "mode, θ̇1 = θ̇2 = Ω, θ̇3 = θ̇4 = −(r2/r3) Ω, all accelerations zero), solved from the "
        "printed eqs. (8)–(13) and from Lagrange's gear6:\n\n" + table + "\n\n"
        "Eq. (11) against eq. (19) atom by atom:\n\n" + _eq11_19_comparison(ctx),
        (f"With eq. (11) the generator torque feeds {num(pf_p['P_generator'])} W into the drivetrain "
         "(a motor): turbine and generator both drive, and all power is dissipated in the dampers. "
         f"With +T_m the generator absorbs {num(-pf_l['P_generator'])} W. gear6/gear4 and "
         "gear4-paper use +T_m (eq. 19)." if motoring else
         "The sign differs from eq. (19)."))


def _axial_radius_finding(ctx: Context, gid: str, cs: list[Cmp]) -> Finding:
    labels = sorted({c.label for c in cs}, key=eq_key)
    ev = [rf"\text{{eq. ({c.label}): }} {L(c.printed)} \,/\, \left({L(c.derived)}\right) = "
          rf"{L(sp.cancel(c.printed / c.derived))}" for c in cs]
    cons = "; ".join(f"eq. ({c.label}): × {num(ctx.v(sp.cancel(c.printed / c.derived)))}"
                     for c in cs)
    return Finding(
        gid, eq_list(labels), "symbolic", "changes-results",
        "Eqs. (12)–(13): a radius multiplies the axial mesh force in a force balance",
        aligned([_cmp_line(c, "printed") for c in cs]),
        aligned([_cmp_line(c, "derived") for c in cs]),
        "$$" + aligned(ev) + "$$\n\nThe axial component of the mesh force is F sin β "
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
