"""Consistency of the tables and captions: symbols used and never given a value, values given
and never used, table rows whose quantity has another dimension, missing units, caption values
against the tables."""

from __future__ import annotations

import re

import sympy as sp

from .. import paper as pp
from ..dimensions import Dim
from ..symbols import DESCRIPTION, DIMENSION, FORCE, INERTIA, TORQUE, t
from .context import Context
from .finding import Finding
from .formatting import L, eq_key, eq_list, idsafe, num
from .forms import same
from .system import printed_model_symbols
from .text import referent_text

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


def usage_findings(ctx: Context) -> list[Finding]:
    """Symbols used and never given, values given and never used, definitions never used."""
    tr = ctx.tr
    used = _model_symbols(tr)
    given = _given(tr)
    defined = {pp.printed_name(eq.lhs): lab for lab, eq in tr.equations.items()
               if not isinstance(eq.lhs, sp.Mul)}
    never_given = sorted((r for r in used if r not in given and r not in defined
                          and r not in ("t",)), key=lambda r: (eq_key(sorted(used[r], key=eq_key)[0]), r))
    out = []
    if never_given:
        lines = [f"- `{r}` ({referent_text(r)}): eq. {', '.join(sorted(used[r], key=eq_key))}"
                 for r in never_given]
        out.append(Finding(
            "used-never-given", eq_list({x for r in never_given for x in used[r]}), "consistency",
            "inconsistent", f"{len(never_given)} symbols are used in the equations and given no value "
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
            "given-never-used", "Tables 1, 2", "consistency", "notation",
            f"{len(never_used)} values are given and used in no equation",
            "", "", "\n".join(lines),
            "Harmless for the model, but they suggest a model with turbine and generator "
            "masses and radii that the equations do not contain."))
    # defined by an equation and used by no other
    for lab, eq in sorted(tr.equations.items(), key=lambda kv: eq_key(kv[0])):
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
            f"unused-eq{lab}", lab, "consistency", "inconsistent",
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
    return DESCRIPTION[ref].split(" [")[0]


def table_findings(ctx: Context) -> list[Finding]:
    """Table rows holding another kind of quantity, missing units, β missing from a table."""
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
            f"table-row-{idsafe(row.split()[0].lower())}", "Tables 1, 2", "consistency", "notation",
            f"Tables 1–2 print values in the row '{row}' that are not {' or '.join(q for q, _ in rows[row])}",
            "", "", "; ".join(items) + f". The row '{row}' read literally holds {held}.",
            "A reader taking the row label at its word would use these values as another kind "
            "of constant (here: the bearing stiffness as a damping constant)."))
    units = [e for e in tr.tables if e.unit]
    rows = sorted({e.row for e in tr.tables})
    unit_rows = sorted({e.row for e in units})
    if len(unit_rows) < len(rows):
        out.append(Finding(
            "table-units", "Tables 1, 2", "consistency", "notation",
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
                    f"figure-missing-{r}", ", ".join(figs_no), "consistency", "inconsistent",
                    f"{tab} has no {r}, and {', '.join(figs_no)} (which take their parameters "
                    f"from {tab}) do not give it",
                    "", "", f"{tab} lists {len(have)} quantities but not {r}; the captions of "
                    f"{', '.join(figs_no)} give {', '.join(sorted({f.name for f in tr.figures if f.figure in figs_no})) or 'nothing'}.",
                    f"{', '.join(figs_no)} cannot be reproduced without guessing {r} "
                    "(gearsym's parameter sets take π/6 from Table 1 and say so)."))
    return out


def caption_findings(ctx: Context) -> list[Finding]:
    """Caption values against the tables (and the ×10 scaling of Figs. 5–6 c,d)."""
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
                    ok = same(f.value, tabvals[tab][ref])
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
                    ok = same(scaled, tabvals[ot][ref])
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
            "captions-tables", "Figs. 5, 6; Tables 1, 2", "consistency", "notation",
            "The values of the Fig. 5/6 captions equal Table 1, and their ×10 values equal Table 2",
            "", "", f"{len(lines)} comparisons, all equal ({summary}); the (c,d) values are the "
            f"captions' values × {', '.join(sorted({sp.sstr(sc.factor) for sc in tr.scalings}))} "
            f"for the rows {', '.join(sorted({r for sc in tr.scalings for r in sc.rows}))}.",
            "Consistent: Table 2 (Figs. 7–10) is the high-damping set of Fig. 5(c,d)/6(c,d). The "
            "captions write D_g where the tables write D_r."))
    if bad:
        out.append(Finding(
            "captions-tables-mismatch", "Figs. 5, 6; Tables 1, 2", "consistency", "inconsistent",
            f"{len(bad)} caption values disagree with the tables", "", "",
            "; ".join(bad) + "." + (f" Equal: {'; '.join(lines)}." if lines else ""),
            "It is unclear which values the figures used."))
    return out
