"""Tests of gearsym.contact against closed forms for u = a + b·sin(ωt).

For u = a + b·sin(ωt), b > 0, over whole periods:
- time fraction with u > σ:  1/2 − arcsin((σ − a)/b)/π   (if |σ − a| < b)
- time fraction with u < −σ: 1/2 + arcsin((−σ − a)/b)/π  (if |σ + a| < b)
- each threshold inside (a − b, a + b) is crossed once upwards and once downwards a period;
  the upward crossing of level c is at ωt = arcsin((c − a)/b) (mod 2π), with du/dt =
  b·ω·sqrt(1 − ((c − a)/b)²).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from gearsym.contact import (
    BACK,
    DOUBLE_SIDED,
    DRIVE,
    GAP,
    NO_CONTACT,
    NO_IMPACT,
    SINGLE_SIDED,
    contact_diagnostics,
    contact_state,
    plot_contact,
)
from gearsym.errors import InputError

SIGMA = 0.1
OMEGA = 2 * np.pi * 3.0  # 3 Hz
PERIOD = 2 * np.pi / OMEGA
N_PERIODS = 20


def sinusoid(a, b, samples_per_period=400, n_periods=N_PERIODS):
    t = np.linspace(0.0, n_periods * PERIOD, n_periods * samples_per_period + 1)
    return t, a + b * np.sin(OMEGA * t)


def closed_form_fractions(a, b, sigma=SIGMA):
    def above(level):  # fraction of time with u > level
        s = (level - a) / b
        return 0.0 if s >= 1 else 1.0 if s <= -1 else 0.5 - np.arcsin(s) / np.pi

    drive = above(sigma)
    back = 1.0 - above(-sigma)
    return drive, 1.0 - drive - back, back


def test_contact_state_and_its_boundaries():
    u = np.array([0.2, SIGMA, 0.05, 0.0, -SIGMA, -0.2, np.nextafter(SIGMA, 1.0)])
    np.testing.assert_array_equal(contact_state(u, SIGMA), [DRIVE, GAP, GAP, GAP, GAP, BACK, DRIVE])
    assert contact_state(u, SIGMA).dtype == np.int8
    assert contact_state(u.reshape(7, 1), SIGMA).shape == (7, 1)


CASES = [
    # a, b, regime, drive crossings?, back crossings?
    (0.25, 0.1, NO_IMPACT, False, False),  # u in [0.15, 0.35]: always drive contact
    (0.1, 0.15, SINGLE_SIDED, True, False),  # u in [-0.05, 0.25]
    (0.05, 0.3, DOUBLE_SIDED, True, True),  # u in [-0.25, 0.35]
    (0.02, 0.05, NO_CONTACT, False, False),  # u in [-0.03, 0.07]: floats in the gap
    (-0.12, 0.1, SINGLE_SIDED, False, True),  # reverse torque: back-side rattle only
]


@pytest.mark.parametrize(("a", "b", "regime", "drive_x", "back_x"), CASES)
def test_sinusoid_fractions_counts_and_regime(a, b, regime, drive_x, back_x):
    t, u = sinusoid(a, b)
    stats = contact_diagnostics(t, u, SIGMA)
    drive, gap, back = closed_form_fractions(a, b)
    # linear interpolation of the crossings: O(dt²) error, ~1e-5 at 400 samples a period
    assert stats.fraction_drive == pytest.approx(drive, abs=2e-5)
    assert stats.fraction_gap == pytest.approx(gap, abs=2e-5)
    assert stats.fraction_back == pytest.approx(back, abs=2e-5)
    assert stats.fraction_drive + stats.fraction_gap + stats.fraction_back == pytest.approx(1.0)
    n_drive = N_PERIODS if drive_x else 0
    n_back = N_PERIODS if back_x else 0
    assert (stats.impacts_drive, stats.separations_drive) == (n_drive, n_drive)
    assert (stats.impacts_back, stats.separations_back) == (n_back, n_back)
    assert stats.regime == regime
    assert stats.impacts == stats.impact_times.size == n_drive + n_back
    assert stats.impact_rate == pytest.approx((n_drive + n_back) / (N_PERIODS * PERIOD))


def test_fraction_error_is_second_order_in_dt():
    a, b = 0.05, 0.3
    exact = closed_form_fractions(a, b)[0]
    errors = []
    for spp in (50, 100, 200):
        t, u = sinusoid(a, b, samples_per_period=spp)
        errors.append(abs(contact_diagnostics(t, u, SIGMA).fraction_drive - exact))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    # order 2 (ratio 4); the errors at the up- and down-crossing partly cancel, so the ratio
    # wanders about 4 rather than converging to it from one side
    assert np.all((ratios > 3.0) & (ratios < 5.5)), ratios


def test_impact_times_and_velocities_match_closed_form():
    a, b = 0.05, 0.3
    spp = 1000
    t, u = sinusoid(a, b, samples_per_period=spp)
    stats = contact_diagnostics(t, u, SIGMA)
    k = np.arange(N_PERIODS)
    s_drive = (SIGMA - a) / b
    s_back = (-SIGMA - a) / b
    # linear interpolation error h²·max|u''|/8, divided by the slope |u'| at the crossing
    h = PERIOD / spp
    tol_drive = 1.05 * h**2 * OMEGA / (8 * np.sqrt(1 - s_drive**2))
    tol_back = 1.05 * h**2 * OMEGA / (8 * np.sqrt(1 - s_back**2))
    # drive impact: upward crossing of +σ; back impact: downward crossing of −σ
    t_drive = (np.arcsin(s_drive) + 2 * np.pi * k) / OMEGA
    t_back = (np.pi - np.arcsin(s_back) + 2 * np.pi * k) / OMEGA
    drive = stats.impact_sides == DRIVE
    back = stats.impact_sides == BACK
    np.testing.assert_allclose(stats.impact_times[drive], t_drive, rtol=0, atol=tol_drive)
    np.testing.assert_allclose(stats.impact_times[back], t_back, rtol=0, atol=tol_back)
    np.testing.assert_array_equal(stats.impact_sides[:4], [DRIVE, BACK, DRIVE, BACK])
    v_drive = b * OMEGA * np.sqrt(1 - s_drive**2)
    v_back = -b * OMEGA * np.sqrt(1 - s_back**2)
    # slope of the chord through the crossing: first order in dt
    np.testing.assert_allclose(
        stats.impact_velocities[stats.impact_sides == DRIVE], v_drive, rtol=5e-3
    )
    np.testing.assert_allclose(
        stats.impact_velocities[stats.impact_sides == BACK], v_back, rtol=5e-3
    )
    # separations: downward crossing of +σ, upward crossing of −σ
    t_sep_drive = (np.pi - np.arcsin(s_drive) + 2 * np.pi * k) / OMEGA
    np.testing.assert_allclose(
        stats.separation_times[stats.separation_sides == DRIVE], t_sep_drive, rtol=0, atol=tol_drive
    )


def test_non_uniform_time_grid_is_time_weighted():
    rng = np.random.default_rng(5)
    a, b = 0.1, 0.15
    n = N_PERIODS * 400
    steps = rng.uniform(0.2, 1.8, n)
    t = np.concatenate([[0.0], np.cumsum(steps)])
    t *= N_PERIODS * PERIOD / t[-1]
    u = a + b * np.sin(OMEGA * t)
    stats = contact_diagnostics(t, u, SIGMA)
    drive, gap, _ = closed_form_fractions(a, b)
    assert stats.fraction_drive == pytest.approx(drive, abs=1e-4)
    assert stats.fraction_gap == pytest.approx(gap, abs=1e-4)
    # counting samples instead of time would be biased by the grid: check it is not used
    assert stats.impacts_drive == N_PERIODS


def test_jump_across_the_gap_counts_separation_then_impact():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    u = np.array([0.3, -0.3, -0.3, 0.3])  # crosses the whole gap within one step, twice
    stats = contact_diagnostics(t, u, SIGMA)
    assert (stats.separations_drive, stats.impacts_back) == (1, 1)
    assert (stats.separations_back, stats.impacts_drive) == (1, 1)
    # the first step crosses +σ at t = 1/3 and −σ at t = 2/3
    np.testing.assert_allclose(stats.separation_times, [1 / 3, 2 + 1 / 3])
    np.testing.assert_allclose(stats.impact_times, [2 / 3, 2 + 2 / 3])
    np.testing.assert_array_equal(stats.impact_sides, [BACK, DRIVE])
    assert stats.fraction_gap == pytest.approx((1 / 3 + 1 / 3) / 3)
    assert stats.regime == DOUBLE_SIDED


def test_discard_removes_the_transient():
    t = np.linspace(0.0, 10.0, 20001)
    # rattling (double-sided) for t < 5, then steady drive-side contact
    u = np.where(t < 5.0, 0.3 * np.sin(OMEGA * t), 0.3 + 0.05 * np.sin(OMEGA * t))
    assert contact_diagnostics(t, u, SIGMA).regime == DOUBLE_SIDED
    stats = contact_diagnostics(t, u, SIGMA, discard=5.0)
    assert stats.regime == NO_IMPACT
    assert stats.t_start == pytest.approx(5.0)
    assert stats.fraction_drive == 1.0 and stats.impacts == 0


def test_zero_backlash():
    t, u = sinusoid(0.0, 1.0)
    stats = contact_diagnostics(t, u, 0.0)
    assert stats.fraction_gap == pytest.approx(0.0, abs=1e-12)
    assert stats.fraction_drive == pytest.approx(0.5, abs=1e-9)
    assert stats.regime == DOUBLE_SIDED


def test_bad_input_is_rejected():
    t, u = sinusoid(0.0, 1.0)
    with pytest.raises(InputError):
        contact_diagnostics(t, u, -0.1)
    with pytest.raises(InputError):
        contact_diagnostics(t[::-1], u, SIGMA)
    with pytest.raises(InputError):
        contact_diagnostics(t, u[:-1], SIGMA)
    with pytest.raises(InputError):
        contact_diagnostics(t, np.where(t > 0.1, np.nan, u), SIGMA)
    with pytest.raises(InputError):
        contact_diagnostics(t, u, SIGMA, discard=2 * t[-1])
    with pytest.raises(ValueError):
        contact_state(u, np.inf)


def test_to_dict_and_plot(tmp_path):
    t, u = sinusoid(0.05, 0.3)
    stats = contact_diagnostics(t, u, SIGMA)
    d = json.loads(json.dumps(stats.to_dict()))
    assert d["regime"] == DOUBLE_SIDED
    assert d["impacts_drive"] == N_PERIODS and len(d["impact_times"]) == 2 * N_PERIODS
    path = tmp_path / "contact.png"
    plot_contact(t, u, SIGMA, path=str(path))
    assert path.stat().st_size > 0


def test_contact_counts_of_many_records_equal_contact_diagnostics_row_by_row():
    """Every regime (never in contact, no impact, single- and double-sided, back side only)
    on a non-uniform time grid: the batch equals the single-record function bit for bit."""
    from gearsym.contact import contact_counts

    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.5e-3, 1.5e-3, 4000))
    wave = np.sin(2 * np.pi * 3.0 * t) + 0.3 * np.sin(2 * np.pi * 7.1 * t)
    rows = [(0.0, 0.2, 0.5), (2.0, 0.5, 0.5), (1.0, 0.9, 0.5), (0.0, 2.0, 0.5),
            (-2.0, 0.5, 0.5), (-1.0, 0.9, 0.5), (1.0, 1.0, 0.0), (0.5, 0.5, 1.0)]
    U = np.array([a + b * wave for a, b, _ in rows])
    sigma = np.array([s for _, _, s in rows])
    got = contact_counts(t, U, sigma)
    regimes = set()
    for i in range(len(rows)):
        ref = contact_diagnostics(t, U[i], sigma[i])
        regimes.add(ref.regime)
        assert got["regime"][i] == ref.regime
        for name in ("fraction_drive", "fraction_gap", "fraction_back", "impacts_drive",
                     "impacts_back", "separations_drive", "separations_back"):
            assert got[name][i] == getattr(ref, name), (i, name)
    assert len(regimes) == 4
    with pytest.raises(InputError, match="must be finite"):
        contact_counts(t, np.where(U > 3, np.nan, U) + np.inf, sigma)
