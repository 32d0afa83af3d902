"""The RK4 step rule (gearsym.rk4_steps) against RK4's stability function and RK4 itself.

References: the amplification factor of classic RK4 on y' = λy, R(z) = 1 + z + z²/2 + z³/6 +
z⁴/24 (written out here), evaluated on a dense polar grid of the left half-plane; the exact
decay exp(λT) of a damped oscillator; and the generic Floquet tool's RK4 (gearsym.floquet)
run on that oscillator at step counts just inside and just outside the limit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import gearsym
from gearsym.errors import InputError
from gearsym.floquet import monodromy
from gearsym.rk4_steps import (
    H_LAMBDA_TARGET,
    MIN_STEPS_PER_PERIOD,
    RK4_STABLE_IMAGINARY,
    RK4_STABLE_RADIUS,
    RK4_STABLE_REAL,
    check_steps,
    default_steps,
)


def R(z):
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


def oscillator(r: float, angle: float) -> np.ndarray:
    """Real 2x2 matrix with the eigenvalues r·exp(±i·angle)."""
    a, b = r * math.cos(angle), r * math.sin(angle)
    return np.array([[a, -b], [b, a]])


def test_limits_on_the_axes():
    assert abs(R(1j * RK4_STABLE_IMAGINARY)) == pytest.approx(1.0, abs=1e-14)
    assert abs(R(1j * RK4_STABLE_IMAGINARY * (1 - 1e-6))) < 1
    assert R(-RK4_STABLE_REAL) == pytest.approx(1.0, abs=1e-14)
    assert R(-RK4_STABLE_REAL * (1 - 1e-6)) < 1 < R(-RK4_STABLE_REAL * (1 + 1e-6))


def test_radius_is_the_largest_stable_half_disc():
    theta = np.linspace(np.pi / 2, np.pi, 20001)
    r = np.linspace(0.0, 1.0, 401)[:, None] * RK4_STABLE_RADIUS * (1 - 1e-9)
    assert np.abs(R(r * np.exp(1j * theta))).max() <= 1.0 + 1e-12
    outside = np.abs(R(RK4_STABLE_RADIUS * (1 + 1e-6) * np.exp(1j * theta)))
    assert outside.max() > 1.0
    # the closest boundary point is neither on the real nor on the imaginary axis
    assert 120 < np.degrees(theta[np.argmax(outside)]) < 125
    assert RK4_STABLE_RADIUS < min(RK4_STABLE_REAL, RK4_STABLE_IMAGINARY)


def test_default_and_checked_step_counts():
    assert default_steps(1.0, 1.0) == MIN_STEPS_PER_PERIOD == 200
    assert default_steps(2.0, 50.0) == math.ceil(2.0 * 50.0 / H_LAMBDA_TARGET) == 5000
    assert check_steps(39, 1.0, 100.0) == 39  # h λ = 2.56 < 2.6156
    with pytest.raises(InputError, match="too few.*use at least 39 steps.*the default, 5000"):
        check_steps(38, 1.0, 100.0)  # h λ = 2.63
    with pytest.raises(InputError, match="at least 1"):
        check_steps(0, 1.0, 1.0)


@pytest.mark.parametrize("angle_deg", [95.0, 122.7, 150.0, 180.0])
def test_the_fewest_accepted_steps_are_stable_and_fewer_are_refused(angle_deg):
    """A decaying oscillation with |λ| = 10 over T = 2: the monodromy of RK4 at the fewest
    steps the rule accepts stays bounded (|μ| ≤ 1, the exact one is exp(λT), decaying);
    one step fewer is refused."""
    T, r = 2.0, 10.0
    A = oscillator(r, math.radians(angle_deg))
    need = math.ceil(T * r / RK4_STABLE_RADIUS)
    mu = np.abs(np.linalg.eigvals(monodromy(lambda t: A, T, n_steps=need)))
    assert mu.max() <= 1.0
    with pytest.raises(InputError, match="too few"):
        monodromy(lambda t: A, T, n_steps=need - 1)


def test_a_limit_of_2_8_would_accept_a_growing_rk4_solution():
    """At the damping ratio where the stability region is narrowest (≈ 0.54), h|λ| = 2.75
    (below the imaginary-axis and the real-axis limits) makes RK4 grow although the exact
    solution decays: the rule refuses it."""
    angle = math.radians(122.7)
    z = 2.75 * np.exp(1j * angle)
    assert abs(R(z)) > 1.0
    with pytest.raises(InputError, match="stability limit"):
        monodromy(lambda t: oscillator(2.75, angle), 1.0, n_steps=1)


def test_model_floquet_uses_the_same_rule():
    """|λ|max from the model's Jacobian at 16 instants of the period (numpy here): the default
    is max(200, ⌈T|λ|max/0.02⌉) steps, ⌈T|λ|max/2.6156⌉ are accepted, one fewer refused."""
    from gearsym import linear

    model, params = gearsym.load_model("gear4"), gearsym.load_params("table1")
    op = linear.operating_point(model, params)
    pp = linear.periodic_parameters(model, params)
    T = 1.0 / (2.0 * params["f_m"])
    lam = max(np.abs(np.linalg.eigvals(model.jac(t, op.x, pp))).max()
              for t in T * np.arange(16) / 16)
    assert gearsym.model_floquet(model, params).n_steps == \
        max(200, math.ceil(T * lam / H_LAMBDA_TARGET))
    need = math.ceil(T * lam / RK4_STABLE_RADIUS)
    assert gearsym.model_floquet(model, params, n_steps=need).n_steps == need
    with pytest.raises(InputError, match=f"too few.*use at least {need} steps"):
        gearsym.model_floquet(model, params, n_steps=need - 1)
