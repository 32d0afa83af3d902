"""Tests of gearsym.nonlinear.poincare.

References:
- the driven damped linear oscillator x'' + 2ζω x' + ω² x = F cos(Ω t): the steady response
  X cos(Ω t − φ), X = F/√((ω² − Ω²)² + (2ζωΩ)²), tan φ = 2ζωΩ/(ω² − Ω²), is T = 2π/Ω
  periodic: one section point, at the closed form; the trajectory itself comes from SciPy's
  DOP853 at rtol 1e-11 (independent of gearsym);
- signals with subharmonics Ω/2 and Ω/3: 2 and 3 points; an incommensurate frequency √2 Ω:
  no recurrence, points on a closed curve.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gearsym.errors import InputError
from gearsym.nonlinear.poincare import (
    count_distinct_points,
    period_multiple,
    plot_phase,
    plot_poincare,
    stroboscopic_section,
)

ZETA, W, F, OMEGA = 0.1, 1.0, 1.0, 1.3
T_DRIVE = 2 * np.pi / OMEGA


def oscillator(t: float, y: np.ndarray) -> np.ndarray:
    return np.array([y[1], F * np.cos(OMEGA * t) - 2 * ZETA * W * y[1] - W**2 * y[0]])


def steady_state(t: np.ndarray) -> np.ndarray:
    X = F / np.hypot(W**2 - OMEGA**2, 2 * ZETA * W * OMEGA)
    phase = np.arctan2(2 * ZETA * W * OMEGA, W**2 - OMEGA**2)
    return np.column_stack([X * np.cos(OMEGA * t - phase), -X * OMEGA * np.sin(OMEGA * t - phase)])


@pytest.fixture(scope="module")
def driven() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # 0.1 time units between samples: T_drive/dt = 48.3…, not on the grid
    t = np.arange(0.0, 300.0 + 1e-9, 0.1)
    sol = solve_ivp(
        oscillator, (0, 300), [1.0, 0.0], method="DOP853", t_eval=t, rtol=1e-11, atol=1e-12
    )
    x = sol.y.T
    xdot = np.array([oscillator(ti, yi) for ti, yi in zip(t, x, strict=True)])
    return t, x, xdot


def test_driven_oscillator_section_is_one_point_at_the_closed_form(driven) -> None:
    t, x, xdot = driven
    # transient e^{-ζω·150} = 3e-7 of the initial offset: well inside rtol = 1e-3
    herm = stroboscopic_section(t, x, T_DRIVE, discard=150.0, xdot=xdot, names=("x", "v"))
    lin = stroboscopic_section(t, x, T_DRIVE, discard=150.0)
    assert herm.method == "hermite" and lin.method == "linear"
    assert herm.times[0] >= 150.0 and herm.times[-1] <= 300.0
    np.testing.assert_allclose(herm.times / T_DRIVE, np.round(herm.times / T_DRIVE), atol=1e-12)
    ref = steady_state(herm.times)
    err_h = np.max(np.abs(herm.points - ref))
    err_l = np.max(np.abs(lin.points - ref))
    assert err_h < 1e-5  # cubic Hermite: O(dt⁴) ≈ 1e-6 of the amplitude, plus the transient
    assert err_l < 5e-3 and err_l > 10 * err_h  # linear: O(dt²)
    assert herm.period_multiple() == 1 and herm.n_distinct() == 1
    assert lin.period_multiple() == 1 and lin.n_distinct() == 1
    np.testing.assert_allclose(herm.extent, np.ptp(steady_state(t[t >= 150]), axis=0), rtol=0.02)


def test_exact_sampling_when_the_period_is_on_the_grid() -> None:
    dt = T_DRIVE / 64
    t = np.arange(4000) * dt
    x = steady_state(t)
    sec = stroboscopic_section(t, x, T_DRIVE, t0=2 * dt)
    assert sec.method == "exact"
    idx = np.arange(2, 4000, 64)
    np.testing.assert_array_equal(sec.points, x[idx])
    np.testing.assert_array_equal(sec.times, t[idx])


@pytest.mark.parametrize("k", [2, 3])
def test_subharmonic_signal_has_its_multiple_of_points(k: int) -> None:
    t = np.linspace(0.0, 60 * T_DRIVE, 60 * 50 + 1)  # 50 samples per drive period
    w = OMEGA
    x = np.column_stack(
        [
            np.cos(w * t) + 0.4 * np.cos(w * t / k + 0.3),
            -w * np.sin(w * t) - 0.4 * w / k * np.sin(w * t / k + 0.3),
        ]
    )
    sec = stroboscopic_section(t, x, T_DRIVE)
    assert sec.method == "exact" and len(sec.points) == 61
    assert sec.period_multiple() == k and sec.n_distinct() == k
    # the same signal seen at 2 T (k = 2) or 3 T (k = 3) is period 1
    assert stroboscopic_section(t, x, k * T_DRIVE).period_multiple() == 1


def test_quasi_periodic_signal_does_not_recur_and_does_not_chain() -> None:
    t = np.arange(0.0, 2000.0, 0.05)
    x = np.column_stack(
        [np.cos(OMEGA * t) + np.cos(np.sqrt(2) * OMEGA * t), -np.sin(np.sqrt(2) * OMEGA * t)]
    )
    xdot = np.column_stack(
        [
            -OMEGA * np.sin(OMEGA * t) - np.sqrt(2) * OMEGA * np.sin(np.sqrt(2) * OMEGA * t),
            -np.sqrt(2) * OMEGA * np.cos(np.sqrt(2) * OMEGA * t),
        ]
    )
    sec = stroboscopic_section(t, x, T_DRIVE, xdot=xdot)
    assert sec.period_multiple() is None
    # ~400 points on a circle: complete linkage keeps nearly all apart
    assert sec.n_distinct() > 0.9 * len(sec.points)


def test_counting_functions_directly() -> None:
    pts = np.array([[0.0, 0.0], [1.0, 5.0], [2e-4, 5e-4], [1.0 - 1e-4, 5.0 + 1e-3]] * 3)
    ext = np.array([1.0, 5.0])
    assert count_distinct_points(pts, ext) == 2
    assert period_multiple(pts, ext) == 2
    assert count_distinct_points(pts, ext, rtol=1e-5) == 4
    assert period_multiple(pts, ext, rtol=1e-5) == 4
    assert period_multiple(pts, ext, rtol=1e-5, max_period=3) is None
    assert count_distinct_points(pts[:1], ext) == 1
    # a straight line of close points: single linkage would chain it into one cluster
    line = np.linspace(0.0, 1.0, 1001)[:, None]
    assert count_distinct_points(line, np.array([1.0]), rtol=1e-2) > 50


def test_to_dict_and_plots(tmp_path, driven) -> None:
    t, x, xdot = driven
    sec = stroboscopic_section(t, x, T_DRIVE, discard=100.0, xdot=xdot, names=("x", "v"))
    d = json.loads(json.dumps(sec.to_dict()))
    assert d["method"] == "hermite" and d["names"] == ["x", "v"]
    assert len(d["points"]) == len(sec.times)
    ax = plot_phase(x[:, 0], x[:, 1], xlabel="x", ylabel="v")
    ax = sec.plot(path=str(tmp_path / "p.png"), ax=ax)
    assert ax.get_xlabel() == "x" and (tmp_path / "p.png").stat().st_size > 0
    one = stroboscopic_section(t, x[:, 0], T_DRIVE)
    assert plot_poincare(one).get_ylabel() == "x0 (j+1)"


@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        ((np.arange(5.0), np.ones(4), 1.0), {}, "one row per time"),
        ((np.array([0.0, 2.0, 1.0]), np.ones(3), 1.0), {}, "increasing"),
        ((np.arange(5.0), np.ones(5), -1.0), {}, "period"),
        ((np.arange(5.0), np.ones(5), 1.0), {"discard": -1.0}, "discard"),
        ((np.arange(5.0), np.ones(5), 10.0), {"t0": 5.0}, "no section time"),
        ((np.arange(5.0), np.ones(5), 1.5), {"xdot": np.ones(4)}, "xdot"),
        ((np.arange(5.0), np.ones((5, 2)), 1.0), {"names": ("a",)}, "names"),
    ],
)
def test_bad_input(args, kwargs, match) -> None:
    with pytest.raises(InputError, match=match):
        stroboscopic_section(*args, **kwargs)
