"""Dimension findings: every sum of every printed equation and coefficient definition checked
for homogeneity (:mod:`gearsym.derivation.dimensions`), with ``f'(u)`` read both ways."""

from __future__ import annotations

import re

import sympy as sp

from .. import lagrange
from .. import paper as pp
from ..dimensions import FPRIME_READINGS, DimensionChecker, Inhomogeneous, paper_dimensions
from ..physics import Options, excitations
from ..symbols import P, t
from .context import Context
from .finding import Finding
from .formatting import L, eq_key, eq_list, plain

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
                         key=eq_key) for n in tr.coefficients}
    for reading in FPRIME_READINGS:
        dims, rules = paper_dimensions(tr.coefficients, reading)
        ch = DimensionChecker(dims, rules)
        res = []
        for n, e in tr.coefficients.items():
            ch.issues = []
            ch.check(e, n)
            res += [(n, ",".join(used_in[n]), i) for i in ch.issues]
        for lab in sorted(tr.equations, key=eq_key):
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


def dimension_findings(ctx: Context) -> list[Finding]:
    """One finding per inhomogeneous sum (grouped over places and readings of f'(u))."""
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
            out.append(Finding(gid, "", "dimension", "changes-results", ""))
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
        labels = sorted(g["labels"] - {""}, key=eq_key)
        eqfield = eq_list(labels) if labels else locs
        if gid == "dim-mesh-fprime":
            sev, title = "inconsistent", ("C_m f'(u) + K_m(t) f(u): homogeneous only if f'(u) is the "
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
            sev = "changes-results"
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
