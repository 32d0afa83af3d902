"""Lagrange's equations of the drivetrain: independent cross-checks of derivation/lagrange.py.

* gear6 against ``sympy.physics.mechanics.LagrangesMethod`` built here from scratch: rigid bodies
  in reference frames for the kinetic energy, the potential energy typed again, and every
  dissipative and external load as a force or torque on a Point or Frame (the mesh damping as a
  force along a point that moves with the mesh deflection u, so its generalised force comes
  from LagrangesMethod's partial velocities, not from a Rayleigh function);
* the two 4-DOF derivations (substitution, multipliers) agree symbolically;
* gear4 is gear6 projected on the constraint manifold (virtual displacements δq6 = W δq4);
* the multipliers agree with ``LagrangesMethod(hol_coneqs=...)``.

Comparisons use expand/cancel on the abstract backlash functions f, h, G (no simplify).
"""

from __future__ import annotations

import functools

import pytest
import sympy as sp
from sympy.physics.mechanics import (
    LagrangesMethod,
    Lagrangian,
    Point,
    ReferenceFrame,
    RigidBody,
    dynamicsymbols,
    inertia,
)

from gearsym.derivation import backlash as bl
from gearsym.derivation import lagrange as Lg
from gearsym.derivation.symbols import P, t

p = P


def _zero(e: sp.Expr) -> bool:
    return sp.cancel(sp.expand(e)) == 0


@functools.lru_cache(maxsize=1)
def _mechanics_model() -> tuple:
    """The 6-DOF drivetrain written for LagrangesMethod (independent of physics.py)."""
    q = dynamicsymbols("theta1 theta2 theta3 theta4 x2 x3")
    th1, th2, th3, th4, x2, x3 = q
    N = ReferenceFrame("N")
    O = Point("O")
    O.set_vel(N, 0)
    frames = []
    for i, th in enumerate((th1, th2, th3, th4), start=1):
        A = ReferenceFrame(f"A{i}")
        A.orient_axis(N, N.z, th)
        frames.append(A)
    A1, A2, A3, A4 = frames
    C1, C4 = O.locatenew("C1", 0), O.locatenew("C4", 0)
    C1.set_vel(N, 0)
    C4.set_vel(N, 0)
    C2, C3 = O.locatenew("C2", x2 * N.x), O.locatenew("C3", x3 * N.x)
    C2.set_vel(N, x2.diff(t) * N.x)
    C3.set_vel(N, x3.diff(t) * N.x)
    bodies = [RigidBody("turbine", C1, A1, 0, (inertia(A1, 0, 0, p["I1"]), C1)),
              RigidBody("wheel1", C2, A2, p["m2"], (inertia(A2, 0, 0, p["I2"]), C2)),
              RigidBody("wheel2", C3, A3, p["m3"], (inertia(A3, 0, 0, p["I3"]), C3)),
              RigidBody("generator", C4, A4, 0, (inertia(A4, 0, 0, p["I4"]), C4))]
    # loads, typed from docs/ARCHITECTURE.md (eqs. 1, 2, 3, 5)
    Km = p["K_m0"] + p["K_0"] * sp.sin(2 * sp.pi * p["f_m"] * t) ** 2
    e = p["e_0"] * sp.sin(2 * sp.pi * p["f_e"] * t)
    Tt = p["T_1"] + p["T_0"] * sp.sin(2 * sp.pi * p["f_i"] * t)
    Tm = p["T_m0"] + p["T_j"] * sp.sin(p["w_j"] * t)
    b = p["beta"]
    u = p["r2"] * sp.cos(b) * th2 + p["r3"] * sp.cos(b) * th3 + sp.sin(b) * (x2 - x3) - e
    V = (p["K_l"] * (th1 - th2) ** 2 + p["K_h"] * (th3 - th4) ** 2 + p["k2"] * x2**2
         + p["k3"] * x3**2) / 2 + Km * bl.G(u)
    L = Lagrangian(N, *bodies) - V
    mesh = O.locatenew("mesh", u * N.y)  # moves with the mesh deflection along N.y
    mesh.set_vel(N, u.diff(t) * N.y)
    w = [a.diff(t) for a in (th1, th2, th3, th4)]
    forces = [
        (A1, (Tt - p["C_l"] * (w[0] - w[1]) - p["D_t"] * w[0]) * N.z),
        (A2, p["C_l"] * (w[0] - w[1]) * N.z),
        (A3, -p["C_h"] * (w[2] - w[3]) * N.z),
        (A4, (Tm + p["C_h"] * (w[2] - w[3]) - p["D_g"] * w[3]) * N.z),  # +T_m: generator_sign
        (C2, -p["c2"] * x2.diff(t) * N.x),
        (C3, -p["c3"] * x3.diff(t) * N.x),
        (mesh, -p["C_m"] * bl.h(u) * u.diff(t) * N.y),  # gated mesh damping
    ]
    return q, L, forces, N


def _conv(q: list, expr: sp.Expr) -> sp.Expr:
    six = Lg.gear6()
    qd = [a.diff(t) for a in q]
    return Lg.to_states(expr, q, qd, six.states[:6], six.states[6:])


def test_gear6_equals_lagranges_method() -> None:
    q, L, forces, N = _mechanics_model()
    lm = LagrangesMethod(L, q, forcelist=forces, frame=N)
    lm.form_lagranges_equations()
    six = Lg.gear6()
    M = lm.mass_matrix.applyfunc(lambda e: _conv(q, e))
    F = lm.forcing.applyfunc(lambda e: _conv(q, e))
    assert all(_zero(a - b) for a, b in zip(M, six.mass_matrix, strict=True))
    assert all(_zero(a - b) for a, b in zip(F, six.forcing, strict=True))


def test_gear4_two_derivations_agree() -> None:
    four = Lg.gear4()
    mult = Lg.multipliers()
    for a, b in zip(four.accelerations, mult.accelerations, strict=True):
        assert _zero(a - b)


def test_gear4_is_gear6_on_the_constraint_manifold() -> None:
    """gear4's M, F are W^T M6 W, W^T F6 with δq6 = W δq4 (x2 = r2 θ2, x3 = r3 θ3)."""
    six, four = Lg.gear6(), Lg.gear4()
    q6, qd6 = six.states[:6], six.states[6:]
    q4, qd4 = four.states[:4], four.states[4:]
    assert [s.name for s in q4] == [s.name for s in q6[:4]]
    x_of = sp.Matrix([*q4, p["r2"] * q4[1], p["r3"] * q4[2]])
    W = x_of.jacobian(q4)
    on = {q6[4]: p["r2"] * q4[1], q6[5]: p["r3"] * q4[2],
          qd6[4]: p["r2"] * qd4[1], qd6[5]: p["r3"] * qd4[2]}
    M = (W.T * six.mass_matrix * W).applyfunc(sp.expand)
    F = (W.T * six.forcing.xreplace(on)).applyfunc(sp.expand)
    assert all(_zero(a - b) for a, b in zip(M, four.mass_matrix, strict=True))
    assert all(_zero(a - b) for a, b in zip(F, four.forcing, strict=True))
    # the constraint does what the audit says: bearing springs become k r^2 on θ2, θ3
    assert _zero(four.mass_matrix[1, 1] - (p["I2"] + p["m2"] * p["r2"] ** 2))
    assert _zero(sp.diff(four.forcing[1], q4[1]).xreplace({bl.f: 0}).subs(
        {p["K_m0"]: 0, p["K_0"]: 0, p["C_m"]: 0}).doit() + p["K_l"] + p["k2"] * p["r2"] ** 2)


def test_multipliers_equal_lagranges_method_hol_coneqs() -> None:
    """λ of lagrange.multipliers() (M q̈ = F + Φ_qᵀ λ, Φ = x − r θ) are the axial forces.

    sympy writes M q̈ = F + lam_coeffsᵀ λ with lam_coeffs = −Φ_q, so its λ is −ours.
    """
    q, L, forces, N = _mechanics_model()
    th2, th3, x2, x3 = q[1], q[2], q[4], q[5]
    lm = LagrangesMethod(L, q, hol_coneqs=[x2 - p["r2"] * th2, x3 - p["r3"] * th3],
                         forcelist=forces, frame=N)
    lm.form_lagranges_equations()
    sol = lm.solve_multipliers(sol_type="dict")
    ours = Lg.multipliers().lam
    qd = [a.diff(t) for a in q]
    on_rates = {qd[4]: p["r2"] * qd[1], qd[5]: p["r3"] * qd[2]}
    on = {x2: p["r2"] * th2, x3: p["r3"] * th3}
    for lam, ref in zip(lm.lam_vec, ours, strict=True):
        e = _conv(q, sol[lam].subs(on_rates).subs(on))
        assert _zero(e + ref)


@pytest.mark.parametrize("row", [1, 2])
def test_multiplier_is_the_axial_force_balance(row: int) -> None:
    """On the manifold λ = m ẍ + k x + c ẋ ± F sin β (the x-equation of gear6 solved for λ)."""
    four = Lg.gear4()
    lam = Lg.multipliers().lam[row - 1]
    th, thd = four.states[row], four.states[4 + row]
    r = p["r2"] if row == 1 else p["r3"]
    m, k, c = (p["m2"], p["k2"], p["c2"]) if row == 1 else (p["m3"], p["k3"], p["c3"])
    sign = 1 if row == 1 else -1  # ∂u/∂x2 = +sin β, ∂u/∂x3 = −sin β
    xdd = r * four.accelerations[row]
    expected = m * xdd + k * r * th + c * r * thd + sign * sp.sin(p["beta"]) * four.outputs[
        "mesh_force"]
    assert _zero(lam - expected)
