"""Tests of gearsym.inputs.table against closed forms and independent arithmetic.

References: the interpolation error orders of zero-order hold (O(h)), linear (O(h²)) and
cubic spline (O(h⁴)) interpolation of a smooth function; exact reproduction of polynomials
(linear: lines, not-a-knot cubic spline: cubics); the documented Horner evaluation redone in
plain Python floats; SciPy's own spline evaluation.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from gearsym.errors import InputError
from gearsym.inputs.table import PiecewisePolynomial, from_function, from_samples


def smooth(t: np.ndarray) -> np.ndarray:
    return np.sin(2 * np.pi * 0.7 * t) + 0.3 * np.cos(3.0 * t)


def max_error(kind: str, n: int) -> float:
    t = np.linspace(0.0, 4.0, n + 1)
    table = from_samples(t, smooth(t), kind)
    tt = np.linspace(0.0, 4.0, 40_001)
    return float(np.max(np.abs(table(tt) - smooth(tt))))


@pytest.mark.parametrize(("kind", "ratio", "window"),
                         [("zoh", 2.0, 0.15), ("linear", 4.0, 0.3), ("cubic", 16.0, 3.0)])
def test_interpolation_order(kind: str, ratio: float, window: float) -> None:
    errors = [max_error(kind, n) for n in (40, 80, 160)]
    ratios = [a / b for a, b in zip(errors[:-1], errors[1:], strict=True)]
    for r in ratios:
        assert ratio - window < r < ratio + window, (kind, errors, ratios)


def test_polynomials_reproduced() -> None:
    t = np.array([0.0, 0.3, 0.7, 1.6, 2.0, 3.1])
    tt = np.linspace(0.0, 3.1, 301)
    line = from_samples(t, 2.0 - 0.5 * t, "linear")
    np.testing.assert_allclose(line(tt), 2.0 - 0.5 * tt, rtol=0, atol=1e-14)
    cubic = lambda x: 1.0 - 2.0 * x + 0.7 * x**2 - 0.25 * x**3  # noqa: E731
    spline = from_samples(t, cubic(t), "cubic")
    np.testing.assert_allclose(spline(tt), cubic(tt), rtol=0, atol=1e-12)


def test_horner_arithmetic_bit_for_bit() -> None:
    """__call__ (vectorised) equals the documented scalar recipe in plain Python floats."""
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.01, 0.3, 40))
    table = from_samples(t, rng.normal(size=40), "cubic")
    bp, c = table.breakpoints.tolist(), table.coefficients.tolist()
    for tq in np.concatenate([rng.uniform(t[0], t[-1], 500), t]).tolist():
        k = max(i for i in range(len(c)) if bp[i] <= tq) if tq < bp[-1] else len(c) - 1
        s = tq - bp[k]
        y = c[k][3] * s + c[k][2]
        y = y * s + c[k][1]
        y = y * s + c[k][0]
        assert table(tq) == y
    assert np.array_equal(table(t), np.array([table(v) for v in t.tolist()]))


def test_cubic_is_scipys_spline_with_exact_local_coefficients() -> None:
    t = np.linspace(0.0, 2.0, 17) ** 1.3
    y = smooth(t)
    table = from_samples(t, y, "cubic")
    assert np.array_equal(table.coefficients[:, 0], y[:-1])     # c0 = y_k exactly
    tt = np.linspace(t[0], t[-1], 2001)
    np.testing.assert_allclose(table(tt), CubicSpline(t, y)(tt), rtol=0, atol=1e-14)


def test_cubic_is_c2_at_breakpoints() -> None:
    t = np.sort(np.random.default_rng(1).uniform(0.0, 5.0, 30))
    table = from_samples(t, smooth(t), "cubic")
    c, h = table.coefficients, np.diff(t)
    left = [c[:-1, 0] + h[:-1] * (c[:-1, 1] + h[:-1] * (c[:-1, 2] + h[:-1] * c[:-1, 3])),
            c[:-1, 1] + h[:-1] * (2 * c[:-1, 2] + 3 * h[:-1] * c[:-1, 3]),
            2 * c[:-1, 2] + 6 * h[:-1] * c[:-1, 3]]
    right = [c[1:, 0], c[1:, 1], 2 * c[1:, 2]]
    for order, (lv, rv) in enumerate(zip(left, right, strict=True)):
        np.testing.assert_allclose(lv, rv, rtol=1e-9, atol=1e-9, err_msg=f"C{order}")
    # the derivative table agrees with a central finite difference between breakpoints
    d = table.derivative()
    tm = 0.5 * (t[:-1] + t[1:])
    eps = 1e-6
    np.testing.assert_allclose(d(tm), (table(tm + eps) - table(tm - eps)) / (2 * eps),
                               rtol=0, atol=1e-7)


def test_zoh_and_linear_semantics() -> None:
    t, y = np.array([0.0, 1.0, 2.5]), np.array([3.0, -1.0, 7.0])
    zoh = from_samples(t, y, "zoh")
    assert zoh.degree == 0
    assert [zoh(0.0), zoh(0.999), zoh(1.0), zoh(2.4), zoh(2.5)] == [3.0, 3.0, -1.0, -1.0, -1.0]
    lin = from_samples(t, y, "linear")
    assert lin.degree == 1
    assert lin(0.5) == 1.0 and lin(1.0) == -1.0 and lin(1.75) == 3.0


def test_piece_of_a_step_and_clamping() -> None:
    # an RK4 step [t, t + h] evaluates its stages on the piece of its middle: a step ending on
    # a breakpoint sees the left limit there, one starting an ulp below it the right limit
    zoh = from_samples([0.0, 0.3, 0.6], [3.0, -1.0, -1.0], "zoh")
    h = 0.1
    t = 0.1 + 0.1                      # 0.2: the step [0.2, 0.3] ends on the breakpoint
    assert zoh(t + h) == -1.0 and zoh(t + h, piece_of=t + h / 2) == 3.0
    below = np.nextafter(0.3, 0.0)     # a step time an ulp below the breakpoint
    assert zoh(below) == 3.0 and zoh(below, piece_of=below + h / 2) == -1.0
    lin = from_samples([0.0, 1.0, 2.0], [0.0, 2.0, 0.0], "linear")
    assert lin(1.5, piece_of=0.5) == 3.0    # the first piece's line, continued
    assert lin(np.array([0.5, 1.5]), piece_of=1.2).tolist() == [3.0, 1.0]
    # clamp: a rounding outside the span stays in the end pieces instead of raising
    assert lin(2.0 + 1e-12, clamp=True) == pytest.approx(-2e-12, abs=1e-15)
    assert lin(-1e-12, clamp=True) == pytest.approx(-2e-12, abs=1e-15)
    with pytest.raises(InputError, match="outside"):
        lin(1.0, piece_of=2.5)
    with pytest.raises(InputError, match="outside"):
        lin(math.nan, clamp=True)


def test_coverage_and_no_extrapolation() -> None:
    table = from_samples([0.0, 1.0, 2.0], [0.0, 1.0, 0.0], name="T_t")
    table.check_covers(0.0, 2.0)
    table.check_covers(0.5, 1.5)
    with pytest.raises(InputError, match=r"'T_t' covers \[0, 2\] s but the run needs "
                                         r"\[0, 5\] s: nothing given on \[2, 5\] s"):
        table.check_covers(0.0, 5.0)
    with pytest.raises(InputError, match=r"\[-1, 0\] s and \[2, 3\] s"):
        table.check_covers(-1.0, 3.0)
    for bad in (-1e-12, 2.0 + 1e-12, math.nan):
        with pytest.raises(InputError, match="outside"):
            table(bad)
    with pytest.raises(InputError, match="outside"):
        table(np.array([0.5, 3.0]))


@pytest.mark.parametrize(("t", "y", "kind", "message"), [
    ([0.0, 1.0, 1.0], [1, 2, 3], "linear", r"increase strictly \(sample #2"),
    ([0.0, 2.0, 1.0], [1, 2, 3], "zoh", "increase strictly"),
    ([0.0, 1.0, 2.0], [1, math.nan, 3], "linear", "value #1 is nan"),
    ([0.0, math.inf], [1, 2], "linear", "time #1 is inf"),
    ([0.0], [1.0], "linear", "at least 2 samples"),
    ([0.0, 1.0, 2.0], [1, 2, 3], "cubic", "at least 4 samples"),
    ([0.0, 1.0], [1, 2, 3], "linear", "equal length"),
    ([0.0, 1.0], [1, 2], "spline", "unknown interpolation 'spline'"),
])
def test_bad_samples(t: list, y: list, kind: str, message: str) -> None:
    with pytest.raises(InputError, match=message):
        from_samples(t, y, kind)


def test_digest_and_round_trip() -> None:
    t = np.linspace(0, 1, 9)
    a = from_samples(t, smooth(t), "cubic", name="T_m")
    b = PiecewisePolynomial.from_dict(json.loads(a.to_json()))
    assert a == b and a.digest() == b.digest() and b.name == "T_m" and b.degree == 3
    y = smooth(t)
    y[4] = np.nextafter(y[4], 2.0)
    assert from_samples(t, y, "cubic").digest() != a.digest()
    data = a.to_dict()
    data["coefficients"][0][0] += 1.0
    with pytest.raises(InputError, match="sha256"):
        PiecewisePolynomial.from_dict(data)
    with pytest.raises(AttributeError):
        a.name = "x"  # type: ignore[misc]
    assert not a.coefficients.flags.writeable


def test_constructor_checks() -> None:
    with pytest.raises(InputError, match=r"shape \(2, 4\)"):
        PiecewisePolynomial([0, 1, 2], np.zeros((2, 3)))
    with pytest.raises(InputError, match="increase strictly"):
        PiecewisePolynomial([0, 1, 1], np.zeros((2, 4)))
    with pytest.raises(InputError, match="degree 1 does not fit"):
        PiecewisePolynomial([0, 1], [[0.0, 0.0, 1.0, 0.0]], degree=1)
    assert PiecewisePolynomial([0, 1], [[1.0, 2.0, 0.0, 0.0]]).degree == 1


def test_from_function_breaks_keep_kinks_and_constants() -> None:
    """|t − 1| sampled across its kink is first order; cut at the kink, exact (piecewise
    linear); a function constant on one piece stays exactly constant there."""
    f = lambda t: np.abs(np.asarray(t) - 1.0) + 2.0  # noqa: E731
    tt = np.linspace(0.0, 3.0, 3001)
    plain = from_function(f, 0.0, 3.0, 0.07, "cubic")
    cut = from_function(f, 0.0, 3.0, 0.07, "cubic", breaks=[1.0])
    assert np.max(np.abs(plain(tt) - f(tt))) > 1e-3
    assert np.max(np.abs(cut(tt) - f(tt))) < 1e-12
    assert 1.0 in cut.breakpoints.tolist()
    step = lambda t: np.where(np.asarray(t) < 2.0, 5.0, 5.0 + np.sin(np.asarray(t) - 2.0))  # noqa: E731
    table = from_function(step, 0.0, 4.0, 0.1, "cubic", breaks=[2.0])
    before = tt[tt < 2.0]
    assert np.all(table(before) == 5.0)
    assert table.t_start == 0.0 and table.t_end == 4.0
    assert np.all(np.diff(table.breakpoints) <= 0.1 + 1e-12)
