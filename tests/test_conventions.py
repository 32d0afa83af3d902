"""Conventions are choices: eq. (15) read both ways, the generator-torque sign both ways.

Independent arguments: the mesh deflection, its gradient and the gear ratio under each reading
are written out by hand from eq. (7); the mirrored gear4 is checked against its second
derivation (Lagrange multipliers); the printed eq. (18) is compared term by term.
"""

from __future__ import annotations

import pytest
import sympy as sp

from gearsym.derivation import audit as A
from gearsym.derivation import lagrange as Lg
from gearsym.derivation import paper as pp
from gearsym.derivation.audit import conventions as C
from gearsym.derivation.audit.forms import lagrange_rows, printed_row
from gearsym.derivation.physics import Options
from gearsym.derivation.symbols import P

p, S = P, pp.S
b, r2, r3 = p["beta"], p["r2"], p["r3"]
MIRRORED = Options(constraint="mirrored")
TR = pp.transcription()


def _zero(e: sp.Expr) -> bool:
    return sp.simplify(sp.expand(e)) == 0


@pytest.fixture(scope="module")
def ctx() -> A.Context:
    return A._context(TR)


def test_default_gear4_is_the_printed_reading() -> None:
    assert Options().constraint == "printed" == C.GEAR4_READING
    u = Lg.gear4().outputs["u"].xreplace({p["e_0"]: 0})
    # x2 = r2 θ2, x3 = r3 θ3 in eq. (7): u = r2 (c + s) θ2 + r3 (c − s) θ3
    assert _zero(u - (r2 * (sp.cos(b) + sp.sin(b)) * S["theta2"]
                      + r3 * (sp.cos(b) - sp.sin(b)) * S["theta3"]))


def test_mirrored_reading_by_hand_and_by_multipliers() -> None:
    four = Lg.gear4(MIRRORED)
    u = four.outputs["u"].xreplace({p["e_0"]: 0})
    # x3 = −r3 θ3: u = (c + s)(r2 θ2 + r3 θ3)
    assert _zero(u - (sp.cos(b) + sp.sin(b)) * (r2 * S["theta2"] + r3 * S["theta3"]))
    # gear ratio θ̇3/θ̇2 at u̇ = 0: −r2/r3, independent of β
    ratio = sp.cancel(-sp.diff(u, S["theta2"]) / sp.diff(u, S["theta3"]))
    assert _zero(ratio + r2 / r3) and not ratio.has(b)
    # the second derivation (multipliers on gear6) agrees
    mult = Lg.multipliers(MIRRORED)
    for a, c in zip(four.accelerations, mult.accelerations, strict=True):
        assert _zero(a - c)


def test_printed_eq18_mesh_term_equals_the_mirrored_derivation_term_by_term() -> None:
    """Torque form J θ̈3 = Σ N_a a: the printed eq. (18) mesh coefficient N_F = −r3 (c + s)
    is Lagrange's under x3 = −r3 θ3, and not under x3 = r3 θ3 (where it is −r3 (c − s))."""
    pr = printed_row(TR, "18", "theta3")
    mir = lagrange_rows(Lg.gear4(MIRRORED))["theta3"]
    prt = lagrange_rows(Lg.gear4())["theta3"]
    hand = -r3 * (sp.cos(b) + sp.sin(b))
    assert _zero(pr.N["F"] - hand) and _zero(mir.N["F"] - hand)
    assert _zero(prt.N["F"] + r3 * (sp.cos(b) - sp.sin(b)))
    assert not _zero(pr.N["F"] - prt.N["F"])
    # the wheel-1 mesh term (eq. 17) is the same under both readings
    for rows in (lagrange_rows(Lg.gear4(MIRRORED)), lagrange_rows(Lg.gear4())):
        assert _zero(printed_row(TR, "17", "theta2").N["F"] - rows["theta2"].N["F"])


def test_reading_consequences(ctx: A.Context) -> None:
    prt, mir = C.reading_consequences(ctx, "printed"), C.reading_consequences(ctx, "mirrored")
    assert prt.singular == (sp.pi / 4,) and mir.singular == ()
    assert prt.printed_mesh_asym != 0 and mir.printed_mesh_asym == 0  # conservative if mirrored
    assert ("18", "F") in prt.disagree and ("18", "F") not in mir.disagree
    # rolling (u̇ = 0): ẋ3/ẋ2 = (x3/θ3)(θ̇3/θ̇2)/(x2/θ2): −(c + s)/(c − s) as printed, +1 mirrored
    assert _zero(prt.axial_ratio + (sp.cos(b) + sp.sin(b)) / (sp.cos(b) - sp.sin(b)))
    assert mir.axial_ratio == 1
    f = {x.id: x for x in A.run_audit()}["eq15-eq18-reading"]
    assert f.root_cause == "helix-sign-convention"
    assert "-18.66" in f.evidence and "| -5 |" in f.evidence  # 5·1.366/0.366 and r2/r3 = 5


def test_generator_sign_in_both_conventions(ctx: A.Context) -> None:
    eq7, own = C.sense_conventions(ctx)
    assert eq7.tm_coefficient == 1 and own.tm_coefficient == -1
    # eq. 7's convention: eqs. 7 and 10 agree, eq. 11's T_m does not; the own-sense convention:
    # eq. 11's T_m agrees, eqs. 7 and 10 do not
    assert {"7", "10"} <= set(eq7.agree) and ("11", "T_m") in eq7.disagree
    assert ("11", "T_m") not in own.disagree and ("7", "u") in own.disagree
    assert ("10", "F") in own.disagree
    # steady rotation θ̇4/θ̇1 = ∓ r2/r3: the T_m term opposes the rotation in both
    v = ctx.values["Table 1"]
    for c in (eq7, own):
        assert float((c.tm_coefficient * c.theta4_dot).xreplace(v)) < 0


def test_derived_forms_name_their_modelling_choices() -> None:
    f = {x.id: x for x in A.run_audit()}
    assert "transmission-error-sign" in C.choices_of(f["transmission-error"])
    assert "generator-sign" in C.choices_of(f["eq11-generator-torque"])
    assert "constraint-reading" in C.choices_of(f["eq18-helix"])
    assert C.choices_of(f["effective-inertia"]) == []  # I + m r² is forced by the derivation
