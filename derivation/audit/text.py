"""Consistency of the text and the glossary: names with two meanings, a quantity spelled two
ways, "where …" clauses describing symbols their equation lacks, and the claims of the text
(averages, frequencies, dependences, rankings) against the equations."""

from __future__ import annotations

import re
from collections.abc import Iterable

import sympy as sp

from .. import paper as pp
from ..symbols import COORDS6, DESCRIPTION, P, t
from .context import Context
from .finding import Finding
from .formatting import L, eq_key, eq_list, idsafe, plain
from .forms import same
from .system import printed_model_symbols


def meaning_findings(ctx: Context) -> list[Finding]:
    """Printed names that the text gives more than one meaning."""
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
            desc = referent_text(ref)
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
            f"meaning-{idsafe(name)}", _where_eqs(refs), "consistency", "inconsistent",
            f"The name {_pretty(name)} is given {len(refs)} meanings",
            "", "",
            "\n".join(parts) + extra,
            f"A reader cannot tell from the text which quantity {_pretty(name)} denotes in "
            "each place; gearsym uses the binding names (docs/ARCHITECTURE.md) and the reading "
            "recorded in derivation/paper/text.py."))
    return out


def _pretty(name: str) -> str:
    return f"`{name}`"


def _where_eqs(refs: dict[str, list[pp.Statement]]) -> str:
    wheres = [f"eq. ({f})" for lst in refs.values() for s in lst for f in s.follows]
    wheres += [s.where for lst in refs.values() for s in lst if not s.follows]
    return _places(wheres)


def referent_text(ref: str) -> str:
    """A short description of a referent (coordinate or binding parameter)."""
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


def spelling_findings(ctx: Context) -> list[Finding]:
    """Quantities printed under several names."""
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
        desc = "; ".join(f"`{n}` ({', '.join(sorted(w, key=eq_key))})" for n, w in sorted(names.items()))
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
                          f" ({referent_text(clash[0])}{', eq. (' + ', '.join(eq) + ')' if eq else ''}).")
                if n == "T(0)":
                    tt0 = tr.equations["3"].rhs.xreplace({t: 0})
                    extra += f" Eq. (3) at t = 0 gives T_t(0) = {sp.sstr(tt0)}: read as T_t(0) it is T_1."
        out.append(Finding(
            f"spelling-{idsafe(ref)}", _table_or_eq(names), "consistency",
            "inconsistent" if extra else "notation",
            f"One quantity, several names: {referent_text(ref)}",
            "", "", desc + "." + extra,
            (f"gearsym's parameter files use the binding name `{ref}` (docs/ARCHITECTURE.md) "
             "and record the printed name in their provenance." if ref in P else
             f"The transcription reads all of them as one quantity, `{ref}`.")))
    if variants:
        out.append(Finding(
            "spelling-variants", "Tables 1, 2; Abbreviations", "consistency", "notation",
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
    return "; ".join(filter(None, [eq_list(eqs) if eqs else "",
                                   ", ".join(k for k in order if k in kinds)]))


def _table_or_eq(names: dict[str, set[str]]) -> str:
    return _places(w for ws in names.values() for w in ws)


def _shift(name: str) -> str:
    """The name with its trailing index raised by one (θ1 → θ2); unchanged without index."""
    return re.sub(r"(\d)$", lambda m: str(int(m.group(1)) + 1), name)


def where_findings(ctx: Context) -> list[Finding]:
    """A "where …" clause must describe symbols of the equations it follows."""
    tr = ctx.tr
    groups: dict[tuple[str, tuple[str, ...]], list[pp.Statement]] = {}
    for s in tr.statements:
        if s.follows:
            groups.setdefault((s.where, s.follows), []).append(s)
    out = []
    for (where, follows), sts in sorted(groups.items(), key=lambda kv: eq_key(kv[0][1][0])):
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
                others = sorted({referent_text(x.referent) for x in tr.statements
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
            f"where-eq{lab}", ", ".join(follows), "consistency", "inconsistent",
            f"The clause after eq. ({follows[-1]}) describes {', '.join(plain(n) for n in absent)}, "
            f"which eq{'s' if plural else ''}. ({', '.join(follows)}) do{'' if plural else 'es'} "
            "not contain",
            "", "", ev, cons))
    return out


def claim_findings(ctx: Context) -> list[Finding]:
    """Claims of the text (averages, frequencies, dependences, rankings) vs the equations."""
    from sympy.simplify.fu import TR8
    tr = ctx.tr
    out = []
    defs = {eq.lhs: eq.rhs for eq in tr.equations.values()}
    for c in tr.claims:
        if c.kind == "average":
            sig = defs[c.signal]
            e = sp.expand(TR8(sig))
            mean = sp.Add(*[a for a in sp.Add.make_args(e) if not a.has(t)])
            if not same(mean, c.subject[0]):
                out.append(Finding(
                    f"eq{c.equation}-average", c.equation, "consistency", "inconsistent",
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
            if freqs and not any(same(f, c.subject[0]) for f in freqs):
                fr = sorted(freqs, key=sp.default_sort_key)
                out.append(Finding(
                    f"eq{c.equation}-frequency", c.equation, "consistency",
                    "inconsistent" if c.equation != "2" else "notation",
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
                    f"eq{c.equation}-dependence", c.equation, "consistency", "inconsistent",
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
                        f"claim-influence-{s.name}", "conclusions", "consistency", "changes-results",
                        f"The conclusions rank the influence of {s.name}, which the printed model "
                        "does not contain",
                        "", "",
                        f"{c.where}: “{c.quote}”. ∂(right-hand side of the printed 4-DOF model, "
                        f"eqs. 16–19 with eqs. 1–7)/∂{s.name} ≡ 0: {s.name} is absent from it.",
                        f"A simulation of the printed equations cannot show any effect of {s.name}; "
                        "the ranking cannot come from the printed model."))
    return out


_BASE = re.compile(r"^([A-Za-z]+?)(?:_|\(|\d|$)")


def printed_name_dimensions(tr: pp.Transcription) -> dict[str, object]:
    """Printed name → its dimension (:class:`~gearsym.derivation.dimensions.Dim`), for every
    parameter-like name of the equations, the coefficients and the tables (states, t and
    inhomogeneous definitions excluded)."""
    from ..dimensions import Dim, dimension_of, paper_dimensions
    from ..symbols import DIMENSION

    dims, rules = paper_dimensions(tr.coefficients)
    # a coefficient whose printed definition is inhomogeneous gets the dimension its place in
    # the equation requires: dim(θ̈) / dim(what it multiplies)
    for lab in ("16", "17", "18", "19"):
        eq = tr.equations[lab]
        rhs = sp.expand(eq.rhs.xreplace({tr.mesh_group: pp.F}))
        for n in tr.coefficients:
            c = pp.COEF[n]
            if dims.get(c) is None and rhs.has(c):
                other = sp.diff(rhs, c)
                d_lhs = dimension_of(eq.lhs, dims, rules)
                d_other = dimension_of(other, dims, rules)
                if d_lhs is not None and d_other is not None:
                    dims[c] = d_lhs * d_other ** -1
    states = set(pp.S.values()) | {t, pp.x1, pp.u, pp.u_i, pp.tau}
    out: dict[str, object] = {}
    syms: set[sp.Basic] = {s for e in tr.equations.values() for s in e.free_symbols}
    syms |= {pp.COEF[n] for n in tr.coefficients}
    for s in syms - states:
        d = dims.get(s)
        if d is not None:
            out[pp.printed_name(s)] = d if isinstance(d, Dim) else Dim.of(d)
    for e in tr.tables:
        ref = tr.name_map.get(e.name)
        if ref in DIMENSION:
            out.setdefault(e.name, Dim.of(DIMENSION[ref]))
    return out


def collisions(dims: dict[str, object]) -> dict[str, dict[object, list[str]]]:
    """Letters whose subscripted names denote quantities of different dimensions:
    letter → {dimension: [names]} (only letters with two or more dimensions)."""
    groups: dict[str, dict[object, list[str]]] = {}
    for name, d in sorted(dims.items()):
        m = _BASE.match(name)
        if m:
            groups.setdefault(m.group(1), {}).setdefault(d, []).append(name)
    return {k: v for k, v in sorted(groups.items()) if len(v) > 1}


def collision_findings(ctx: Context) -> list[Finding]:
    """One letter, subscripted, for quantities of different kinds (β and β1…β4, K, C …)."""
    col = collisions(printed_name_dimensions(ctx.tr))
    if not col:
        return []
    lines = []
    for letter, by in col.items():
        parts = [f"{', '.join(f'`{n}`' for n in names)} [{_unit(d)}]" for d, names in by.items()]
        lines.append(f"| {plain(letter)} | " + "; ".join(parts) + " |")
    return [Finding(
        "notation-collisions", "1–19; tables", "consistency", "notation",
        f"{len(col)} letters name quantities of different kinds under different subscripts: "
        + ", ".join(plain(k) for k in col),
        "", "",
        "Printed names grouped by their letter (the name without its subscript), with the "
        "dimension of each (declared, or from its definition):\n\n| letter | names [unit] |\n"
        "|---|---|\n" + "\n".join(lines),
        "A reader cannot tell a stiffness per radian from one per metre, or the helix angle from "
        "a stiffness ratio, by its name; the coefficient β1…β4 sits next to the helix angle β "
        "in eqs. (17)–(18).")]


def _unit(d: object) -> str:
    parts = []
    for k, sym in (("mass", "kg"), ("length", "m"), ("time", "s")):
        e = getattr(d, k)
        if e:
            parts.append(sym if e == 1 else f"{sym}^{e}")
    return " ".join(parts) or "1"
