"""What the module docstring of gearsym.nonlinear.lyapunov says about backlash, checked.

A one-mass backlash oscillator (m = k = 1, half gap σ), state (u, v):

    u' = v,   v' = F0 + F cos(Ω t) − k f(u) − damping,   f(u) = u ∓ σ outside |u| ≤ σ, else 0,

with damping c·v in contact only (*gated*: the vector field jumps at u = ±σ) or everywhere
(*always*: the vector field is continuous, only its Jacobian jumps). From u = 0, v = 1 the
mass crosses into contact once before t = 1.5.

Reference: the derivative of the flow map by central finite differences of an
event-accurate DOP853 solution (each smooth piece integrated alone, restarted at the
crossing; rtol 1e-13),
independent of the tangent integrator. Expected (saltation matrix for a field jumping by
Δf = −(0, c u̇) when entering contact, n = (1, 0), nᵀf⁻ = u̇): S = I − C, C = [[0, 0], [c, 0]];
Φ = Φ_contact · S · Φ_gap with Φ_gap = [[1, t1], [0, 1]] and Φ_contact = expm(J (t − t1)).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
from scipy.integrate import solve_ivp

from gearsym.nonlinear.lyapunov import rk4_tangent_step

SIG, C, F0, F, OM, T_END = 0.5, 0.3, 0.2, 0.5, 1.7, 1.5


def field(gated: bool):
    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        u, v = x
        contact = abs(u) > SIG
        spring = (u - np.sign(u) * SIG) if contact else 0.0
        damp = C * v if (contact or not gated) else 0.0
        return np.array([v, F0 + F * np.cos(OM * t) - spring - damp])

    def jac(t: float, x: np.ndarray) -> np.ndarray:
        contact = abs(x[0]) > SIG
        return np.array(
            [[0.0, 1.0], [-1.0 if contact else 0.0, -C if (contact or not gated) else 0.0]]
        )

    return rhs, jac


def flow(x0: np.ndarray, gated: bool) -> tuple[np.ndarray, float]:
    """Event-accurate reference: the gap's smooth field up to the crossing of u = σ, then the
    contact's smooth field (neither is switched inside a step)."""

    def gap(t, x):
        return np.array([x[1], F0 + F * np.cos(OM * t) - (C * x[1] if not gated else 0.0)])

    def contact(t, x):
        return np.array([x[1], F0 + F * np.cos(OM * t) - (x[0] - SIG) - C * x[1]])

    def hit(t, x):
        return x[0] - SIG

    hit.terminal, hit.direction = True, 1
    kw = dict(method="DOP853", rtol=1e-13, atol=1e-15)
    a = solve_ivp(gap, (0.0, T_END), x0, events=hit, **kw)
    t1 = float(a.t_events[0][0])
    b = solve_ivp(contact, (t1, T_END), a.y_events[0][0], **kw)
    assert np.all(b.y[0] >= SIG - 1e-12)  # exactly one crossing in the span
    return b.y[:, -1], t1


def fd_derivative(x0: np.ndarray, gated: bool, eps: float = 1e-5) -> np.ndarray:
    D = np.empty((2, 2))
    for i in range(2):
        e = np.zeros(2)
        e[i] = eps
        D[:, i] = (flow(x0 + e, gated)[0] - flow(x0 - e, gated)[0]) / (2 * eps)
    return D


X0 = np.array([0.0, 1.0])


def rk4_tangent(gated: bool, h: float) -> np.ndarray:
    rhs, jac = field(gated)
    return rk4_tangent_step(rhs, jac, h)(0.0, X0, np.eye(2), T_END)[1]


def test_gated_damping_needs_the_saltation_matrix() -> None:
    D = fd_derivative(X0, gated=True)
    _, t1 = flow(X0, gated=True)
    J = np.array([[0.0, 1.0], [-1.0, -C]])
    gap = np.array([[1.0, t1], [0.0, 1.0]])
    S = np.eye(2) - np.array([[0.0, 0.0], [C, 0.0]])
    contact = scipy.linalg.expm(J * (T_END - t1))
    np.testing.assert_allclose(contact @ S @ gap, D, atol=1e-6)  # the docstring's S
    missing = np.max(np.abs(contact @ gap - D))  # the error without S: O(c)
    assert missing > 0.1
    for h in (1e-2, 1e-3, 1e-4):
        # the pointwise Jacobian misses S whatever the step: the error stays the missing S
        err = np.max(np.abs(rk4_tangent(True, h) - D))
        assert abs(err - missing) < h


def test_continuous_field_needs_no_correction() -> None:
    D = fd_derivative(X0, gated=False)
    for h in (1e-2, 1e-3, 1e-4):
        # S = I: only RK4's first-order error in the step over the kink, which depends on
        # where in the step the crossing falls: at most h·|ΔJ| (|ΔJ| = k = 1) propagated
        assert np.max(np.abs(rk4_tangent(False, h) - D)) < h
