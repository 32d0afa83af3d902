"""The transcription of the paper, its own reduction, and the gear4-paper variant.

Expected forms are typed here from the paper's text (and from a hand derivation where said),
never produced by the code under test.
"""

from __future__ import annotations

import dataclasses

import pytest
import sympy as sp

from gearsym.derivation import backlash as bl
from gearsym.derivation import lagrange as Lg
from gearsym.derivation import paper as pp
from gearsym.derivation.physics import Options
from gearsym.derivation.symbols import P, t

p, S = P, pp.S
b = p["beta"]
cb, sb = sp.cos(b), sp.sin(b)


def _zero(e: sp.Expr) -> bool:
    return sp.cancel(sp.expand(e)) == 0


@pytest.fixture(scope="module")
def tr() -> pp.Transcription:
    return pp.transcription()


def test_every_equation_is_transcribed(tr: pp.Transcription) -> None:
    assert sorted(tr.equations, key=int) == [str(i) for i in range(1, 21)]
    assert set(tr.coefficients) == set(pp.COEFFICIENT_NAMES)


def test_printed_errors_are_kept_verbatim(tr: pp.Transcription) -> None:
    """Spot checks against the printed page."""
    E = tr.equations
    assert E["19"].lhs == S["theta1_ddot"]  # eq. (19) prints θ̈1 on its left
    assert E["19"].rhs.has(p["D_g"] * S["theta1_dot"] / p["I4"])  # and D_g θ̇1
    assert E["18"].rhs.has(cb + sb)  # eq. (18): (cos β + sin β)
    assert E["11"].rhs.has(-pp.T_m(t)) and E["11"].rhs.has(p["D_t"] * S["theta4_dot"])
    assert E["12"].rhs.has(p["r2"] * tr.mesh_group * sb)  # radius in front of the axial force
    assert E["7"].rhs.free_symbols >= {pp.x1, S["x2"]}  # eq. (7) uses x1, x2
    assert not E["7"].rhs.has(pp.e_i(t))  # no transmission error in u
    assert tr.coefficients["beta2"] == (p["K_l"] + p["k2"] * p["r2"]) / (p["I2"] + p["m2"] * p["r2"])
    assert tr.coefficients["delta2"] == p["r3"] / (p["I3"] + p["m3"] * p["r3"])
    assert tr.mesh_group == p["C_m"] * pp.fp(pp.u) + pp.K_m(t) * bl.f(pp.u)


def test_tables_as_printed(tr: pp.Transcription) -> None:
    t1 = tr.binding_values("Table 1")
    assert float(t1["D_g"]) == 0.009 and float(t1["T_1"]) == 50.0 and float(t1["k2"]) == 0.005
    assert float(t1["f_i"]) == 0.2 and float(t1["f_m"]) == 0.5 and t1["beta"] == sp.pi / 6
    rows = {(e.table, e.name): e.row for e in tr.tables}
    assert rows[("Table 1", "K_2")] == "Damping"  # printed in the damping row
    assert "beta" not in tr.binding_values("Table 2")  # Table 2 has no β
    assert tr.name_map["D_r"] == "D_g" and tr.name_map["T(0)"] == "T_1"


def test_copies_are_independent(tr: pp.Transcription) -> None:
    other = tr.with_coefficient("beta3", p["K_h"])
    assert other.coefficients["beta3"] == p["K_h"] and tr.coefficients["beta3"] != p["K_h"]
    assert dataclasses.replace(tr, claims=()).claims == () and tr.claims
    with pytest.raises(KeyError):
        tr.with_coefficient("gamma1", 1)


def test_paper_procedure_reproduces_eq17_and_fixes_the_helix_of_eq18(tr) -> None:
    """By hand, from the text: (12) with x2 = r2 θ2 is m2 r2 θ̈2 = −k2 r2 θ2 − c2 r2 θ̇2 − r2 G sin β;
    added to (9): (I2 + m2 r2) θ̈2 = K_l(θ1−θ2) + C_l(θ̇1−θ̇2) − k2 r2 θ2 − c2 r2 θ̇2
    − r2 (cos β + sin β) G. Likewise (13)+(10) gives −r3 (cos β − sin β) G."""
    G = tr.mesh_group
    th1, th2, th3, th4 = (S[f"theta{i}"] for i in range(1, 5))
    d1, d2, d3, d4 = (S[f"theta{i}_dot"] for i in range(1, 5))
    proc = pp.paper_procedure(tr)
    J2 = p["I2"] + p["m2"] * p["r2"]
    J3 = p["I3"] + p["m3"] * p["r3"]
    rhs2 = (p["K_l"] * (th1 - th2) + p["C_l"] * (d1 - d2) - p["k2"] * p["r2"] * th2
            - p["c2"] * p["r2"] * d2 - p["r2"] * (cb + sb) * G)
    rhs3 = (-p["K_h"] * (th3 - th4) - p["C_h"] * (d3 - d4) - p["k3"] * p["r3"] * th3
            - p["c3"] * p["r3"] * d3 - p["r3"] * (cb - sb) * G)
    assert _zero(proc["inertia"]["theta2"] - J2) and _zero(proc["inertia"]["theta3"] - J3)
    assert _zero(proc["sums"]["theta2"].rhs - rhs2)
    assert _zero(proc["sums"]["theta3"].rhs - rhs3)
    coef = {pp.COEF[n]: e for n, e in tr.coefficients.items()}
    # the printed eq. (17) is exactly the procedure; eq. (18) differs in the helix factor only
    assert _zero(tr.equations["17"].rhs.xreplace(coef) - proc["accelerations"]["theta2"])
    d18 = sp.expand(tr.equations["18"].rhs.xreplace(coef) - proc["accelerations"]["theta3"])
    assert _zero(d18 + 2 * p["r3"] * sb * G / J3)
    # θ1, θ4 are eqs. (8), (11) divided by the inertia
    assert _zero(proc["accelerations"]["theta4"] - tr.equations["11"].rhs / p["I4"])


def test_constraint_in_u_by_meaning_and_literally(tr) -> None:
    proc = pp.paper_procedure(tr)
    th2, th3 = S["theta2"], S["theta3"]
    assert _zero(proc["u"] - (p["r2"] * (cb + sb) * th2 + p["r3"] * (cb - sb) * th3))
    # eq. (14) substituted by printed names: x1 stays, wheel 1 gets (cos β − sin β)
    assert _zero(proc["u_literal"] - (p["r2"] * (cb - sb) * th2 + p["r3"] * cb * th3 + pp.x1 * sb))


def test_correct_reduction_of_correct_axial_equations_is_lagrange(tr) -> None:
    """Axial equations without the spurious r, multiplied by r before adding (δx = r δθ):
    the procedure then gives Lagrange's gear4 (with the printed group read as d/dt f(u))."""
    G = tr.mesh_group
    fixed = tr.with_equation("12", sp.Eq(p["m2"] * S["x2_ddot"], -p["k2"] * S["x2"]
                                         - p["c2"] * S["x2_dot"] - G * sb, evaluate=False))
    fixed = fixed.with_equation("13", sp.Eq(p["m3"] * S["x3_ddot"], -p["k3"] * S["x3"]
                                            - p["c3"] * S["x3_dot"] + G * sb, evaluate=False))
    proc = pp.paper_procedure(fixed, virtual_work=True)
    four = Lg.gear4()
    u4, ud4 = four.outputs["u"], four.outputs["u_dot"]
    for k, name in ((1, "theta2"), (2, "theta3")):
        acc = pp.mesh_reading(proc["accelerations"][name], u4, ud4, "gated")
        acc = acc.xreplace({pp.K_m(t): p["K_m0"] + p["K_0"] * sp.sin(2 * sp.pi * p["f_m"] * t) ** 2})
        assert _zero(acc - four.accelerations[k])


@pytest.mark.parametrize("opts", [Options(), Options(mesh_damping="always", generator="position",
                                                     turbine="aero", backlash="smooth")])
def test_gear4_paper_with_all_switches_off_is_gear4(opts: Options) -> None:
    gp = pp.gear4_paper(opts=opts)
    zero = {s: 0 for s in pp.switch_symbols().values()}
    four = Lg.gear4(opts)
    for a, c in zip(gp.rhs, four.rhs, strict=True):
        assert _zero(a.xreplace(zero) - c)


def test_gear4_paper_with_all_switches_on_is_the_printed_model() -> None:
    gp, printed = pp.gear4_paper(), pp.gear4_paper(switches=False)
    one = {s: 1 for s in pp.switch_symbols().values()}
    assert all(_zero(a.xreplace(one) - c) for a, c in zip(gp.rhs, printed.rhs, strict=True))
    names = {s.name for e in printed.rhs for s in e.free_symbols}
    assert not any(n.startswith("err_") for n in names)
    assert list(printed.rhs[:4]) == printed.states[4:]


def test_each_switch_matters() -> None:
    """With one switch at 1 and the others at 0 the model is not gear4: no switch is inert."""
    gp, four = pp.gear4_paper(), Lg.gear4()
    sw = pp.switch_symbols()
    for name in pp.SWITCHES:
        vals = {s: (1 if n == name else 0) for n, s in sw.items()}
        assert not all(_zero(a.xreplace(vals) - c) for a, c in zip(gp.rhs, four.rhs, strict=True)), name


def test_printed_model_specifics() -> None:
    """The printed model itself: e_0 absent, generator damping on θ̇1, +T_m on θ4."""
    printed = pp.gear4_paper(switches=False)
    acc4 = printed.accelerations[3]
    assert not any(a.has(p["e_0"]) for a in printed.accelerations)
    assert _zero(sp.diff(acc4, S["theta1_dot"]) + p["D_g"] / p["I4"])
    assert _zero(sp.diff(acc4, p["T_m0"]) - 1 / p["I4"])
    u = printed.outputs["u"]
    assert _zero(u - (p["r2"] * (cb + sb) * S["theta2"] + p["r3"] * (cb - sb) * S["theta3"]))


def test_repairs_are_named_for_audit_findings() -> None:
    assert len({r.switch for r in pp.REPAIRS}) == len(pp.REPAIRS)
    for r in pp.REPAIRS:
        assert r.switch.startswith("err_") and r.switch.isidentifier() and r.id and r.description
    with pytest.raises(KeyError):
        pp.apply_repairs(pp.transcription(), {"err_nope": 0})
