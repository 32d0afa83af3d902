"""Step limits of classic fixed-step RK4: the one rule for default and requested step counts.

RK4 advances ``y' = λ y`` by ``y ← R(hλ) y`` with ``R(z) = 1 + z + z²/2 + z³/6 + z⁴/24``; the
step is stable where ``|R(z)| ≤ 1``. On the boundary of that region:

* the imaginary axis (an undamped oscillation) is crossed at ``|z| = 2√2 ≈ 2.83``
  (:data:`RK4_STABLE_IMAGINARY`);
* the negative real axis (an overdamped decay) at ``|z| ≈ 2.785``, the real root of
  ``z³ + 4z² + 12z + 24`` (:data:`RK4_STABLE_REAL`);
* in between the boundary comes closer to the origin: ``|z| ≈ 2.616`` at ``arg z ≈ 122.7°``
  (``z ≈ −1.41 + 2.20i``, damping ratio ≈ 0.54). Every ``z`` of the left half-plane with
  ``|z|`` below it is stable (:data:`RK4_STABLE_RADIUS`).

The checks here know only ``|λ|max`` (the largest eigenvalue modulus of the Jacobian), not
its direction, so a requested step count is refused when ``h·|λ|max`` exceeds
:data:`RK4_STABLE_RADIUS`. Default step counts aim at accuracy, far inside that limit:
``h·|λ|max ≤`` :data:`H_LAMBDA_TARGET` (a local error of about ``0.02⁵/120 ≈ 3e-11`` a step)
and at least :data:`MIN_STEPS_PER_PERIOD` steps per period (the period's own time dependence,
``h·2π/T ≤ 0.03``, is then resolved too).

Nothing here imports NumPy (the command line reads the numbers for its help texts).
"""

from __future__ import annotations

import math

from .errors import InputError

__all__ = ["RK4_STABLE_IMAGINARY", "RK4_STABLE_REAL", "RK4_STABLE_RADIUS", "H_LAMBDA_TARGET",
           "MIN_STEPS_PER_PERIOD", "default_steps", "min_stable_steps", "check_steps"]

#: |hλ| where RK4's stability region meets the imaginary axis: 2√2
RK4_STABLE_IMAGINARY = 2.0 * math.sqrt(2.0)
#: |hλ| where it meets the negative real axis (real root of z³ + 4z² + 12z + 24)
RK4_STABLE_REAL = 2.785293563405282
#: radius of the largest half-disc of the left half-plane inside the region (arg z ≈ 122.7°)
RK4_STABLE_RADIUS = 2.6155876882352938
#: accuracy target of the default step counts: h·|λ|max ≤ 0.02
H_LAMBDA_TARGET = 0.02
#: fewest steps per period of a default step count
MIN_STEPS_PER_PERIOD = 200


def default_steps(period: float, lam_max: float) -> int:
    """RK4 steps per period that keep ``h·|λ|max ≤`` :data:`H_LAMBDA_TARGET`, at least
    :data:`MIN_STEPS_PER_PERIOD`.

    Parameters
    ----------
    period
        The period ``T`` > 0 (or the interval the steps cover).
    lam_max
        The largest eigenvalue modulus of the Jacobian over the period.
    """
    return max(MIN_STEPS_PER_PERIOD, math.ceil(period * lam_max / H_LAMBDA_TARGET))


def min_stable_steps(period: float, lam_max: float) -> int:
    """The fewest steps with ``h·|λ|max ≤`` :data:`RK4_STABLE_RADIUS` (at least 1)."""
    return max(1, math.ceil(period * lam_max / RK4_STABLE_RADIUS))


def check_steps(n_steps: int, period: float, lam_max: float) -> int:
    """Validate a requested number of RK4 steps per period.

    Returns
    -------
    int
        ``n_steps`` as an int.

    Raises
    ------
    InputError
        ``n_steps < 1``, or so few steps that ``h·|λ|max`` exceeds RK4's stability limit
        :data:`RK4_STABLE_RADIUS` (the result would be meaningless); the message says how
        many steps are needed and what the default would be.
    """
    n = int(n_steps)
    if n < 1:
        raise InputError(f"n_steps must be at least 1, got {n}")
    need = min_stable_steps(period, lam_max)
    if n < need:
        raise InputError(
            f"{n} RK4 steps per period are too few: h |lambda|max = {period * lam_max / n:.3g} "
            f"is beyond RK4's stability limit {RK4_STABLE_RADIUS:.3f} and the result would be "
            f"meaningless; use at least {need} steps (the default, "
            f"{default_steps(period, lam_max)}, keeps h |lambda|max <= {H_LAMBDA_TARGET:g})")
    return n
