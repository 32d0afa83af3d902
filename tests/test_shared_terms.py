"""The mesh force computed once (``derivation/shared_terms.py``).

Oracle: the rows as Lagrange's equations (or the paper's transcription) give them, not
shared — the rewritten rows with the shared terms put back must equal them exactly (polynomial
cancellation, no floating point), and bring in no new denominator. The generated C is checked
against the derivation's expressions in ``test_codegen.py`` (NumPy and mpmath oracles).
"""

from __future__ import annotations

import pytest
import sympy as sp

from gearsym.derivation import backlash as bl
from gearsym.derivation.physics import Options
from gearsym.derivation.shared_terms import share_backlash_terms
from gearsym.derivation.spec import BACKLASH_FUNCS, build_spec

#: variant, options, the rows (accelerations) the mesh force enters
CASES = [
    ("gear4", Options(), ["theta2_dot", "theta3_dot"]),
    ("gear4", Options(backlash="smooth"), ["theta2_dot", "theta3_dot"]),
    ("gear6", Options(), ["theta2_dot", "theta3_dot", "x2_dot", "x3_dot"]),
    ("gear4-torsional", Options(), ["theta2_dot", "theta3_dot"]),
    ("gear4-paper", Options(), ["theta2_dot", "theta3_dot"]),
    # the rotating mesh: K_m and e follow z2 theta2, so the shared force depends on theta2
    # through sin/cos, not polynomially
    ("gear6", Options(mesh="rotation"), ["theta2_dot", "theta3_dot", "x2_dot", "x3_dot"]),
]


def _has_backlash(e: sp.Expr) -> bool:
    return any(e.has(fn) for fn in BACKLASH_FUNCS)


@pytest.mark.parametrize(("variant", "opts", "rows"), CASES,
                         ids=[f"{v}-{o.backlash}-{o.mesh}" for v, o, _ in CASES])
def test_rows_with_the_shared_terms_put_back_are_the_rows(variant, opts, rows):
    spec = build_spec(variant, opts)
    new, defs = share_backlash_terms(spec.rhs_in, spec.states, spec.inputs, spec.params,
                                     BACKLASH_FUNCS)
    # one shared term, the mesh force, used by exactly the rows it enters, and by no other
    assert len(defs) == 1
    sym, value, used = defs[0]
    assert [spec.state_names[i] for i in used] == rows
    assert _has_backlash(value) and not value.has(*spec.inputs)
    for i, (row, orig) in enumerate(zip(new, spec.rhs_in, strict=True)):
        assert not _has_backlash(row), (i, row)       # the backlash is in the shared term only
        assert row.has(sym) == (i in used)
        assert sp.cancel(sp.together(sp.expand(row.xreplace({sym: value}) - orig))) == 0, i


def test_nothing_is_shared_when_the_rows_are_not_proportional():
    """Two rows whose backlash parts are not one vector times a scalar keep their own terms."""
    a, b, k1, k2, c1, c2 = sp.symbols("a b k1 k2 c1 c2", positive=True)
    u = sp.Symbol("u", real=True)
    rows = [k1 * bl.f(u) + c1 * bl.h(u) * b, k2 * bl.f(u) + c1 * bl.h(u) * b]
    new, defs = share_backlash_terms(rows, [u, b], [], [k1, k2, c1, c2, a], BACKLASH_FUNCS)
    assert defs == []
    assert [sp.expand(n - r) for n, r in zip(new, rows, strict=True)] == [0, 0]
    # proportional rows are shared, the factor taken out of the stiffness column
    rows = [a * k1 * bl.f(u) + a * c1 * bl.h(u) * b, -k1 * bl.f(u) - c1 * bl.h(u) * b]
    new, defs = share_backlash_terms(rows, [u, b], [], [k1, c1, a], BACKLASH_FUNCS)
    assert len(defs) == 1 and defs[0][2] == [0, 1]
    s, v, _ = defs[0]
    assert [sp.expand(n.xreplace({s: v}) - r) for n, r in zip(new, rows, strict=True)] == [0, 0]


def _denominator_factors(e: sp.Expr) -> set:
    den = sp.fraction(sp.together(e))[1]
    return {f for f, _ in sp.factor_list(den)[1]}


@pytest.mark.parametrize(("variant", "opts", "rows"), CASES,
                         ids=[f"{v}-{o.backlash}-{o.mesh}" for v, o, _ in CASES])
def test_sharing_divides_by_nothing_the_rows_did_not(variant, opts, rows):
    """No new division: a factor taken out of the rows (say r2 (sin beta + cos beta), which
    vanishes at the admissible beta = -pi/4) must never end up in a denominator, or the
    generated code would divide by zero where the equations are regular."""
    spec = build_spec(variant, opts)
    new, defs = share_backlash_terms(spec.rhs_in, spec.states, spec.inputs, spec.params,
                                     BACKLASH_FUNCS)
    sym, value, used = defs[0]
    allowed = set().union(*[_denominator_factors(spec.rhs_in[i]) for i in used])
    assert _denominator_factors(value) <= allowed
    for i in used:
        g = sp.expand(new[i]).coeff(sym)
        assert g != 0 and g.free_symbols <= set(spec.params)
        assert _denominator_factors(g) <= _denominator_factors(spec.rhs_in[i]), (i, g)
