"""Tests of the IEC 61400-1 ed. 3 wind inputs.

References: the standard's formulas evaluated here with plain arithmetic (hand-computed
points), the extremes of the EOG shape found by a numerical optimiser, the normalisation
∫ S1 df = σ1² of the Kaimal spectrum by quadrature, SciPy's periodogram for the spectrum of
the synthesised wind, and the statistics of its sample variance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize_scalar
from scipy.signal import periodogram

from gearsym.errors import InputError
from gearsym.inputs.wind import ecd, eog, iec_site, kaimal_samples, kaimal_spectrum, kaimal_wind

SITE = iec_site("I", "A", z_hub=90.0, diameter=126.0)     # NREL 5-MW-like, class IA


def test_site_quantities() -> None:
    assert (SITE.v_ref, SITE.i_ref, SITE.lambda1, SITE.L1) == (50.0, 0.16, 42.0, 8.1 * 42.0)
    assert SITE.v_e1 == pytest.approx(0.8 * 1.4 * 50.0)
    low = iec_site("III", "C", z_hub=50.0, diameter=40.0)
    assert (low.v_ref, low.i_ref, low.lambda1) == (37.5, 0.12, 35.0)
    assert iec_site("ii", "b", z_hub=60.0, diameter=1.0).lambda1 == pytest.approx(42.0)
    assert SITE.sigma1(10.0) == pytest.approx(0.16 * (7.5 + 5.6))
    custom = iec_site("S", "S", z_hub=80.0, diameter=100.0, v_ref=45.0, i_ref=0.2)
    assert (custom.v_ref, custom.i_ref) == (45.0, 0.2)
    with pytest.raises(InputError, match=r"unknown turbine class 'IV'.*unknown turbulence "
                                         r"category 'D'.*z_hub = -1"):
        iec_site("IV", "D", z_hub=-1.0, diameter=10.0)
    with pytest.raises(InputError, match="v_ref is required for class/category S"):
        iec_site("S", "A", z_hub=80.0, diameter=100.0)


def test_eog_hand_computed() -> None:
    # class IA, z_hub 90 m (Λ1 = 42 m), D = 126 m, V_hub = 11.4 m/s
    sigma1 = 0.16 * (0.75 * 11.4 + 5.6)                  # 2.264 m/s
    v_gust = min(1.35 * (0.8 * 1.4 * 50.0 - 11.4), 3.3 * sigma1 / (1 + 0.1 * 126.0 / 42.0))
    assert v_gust == pytest.approx(5.7470769230769, rel=1e-12)  # the turbulence branch
    g = eog(11.4, SITE, t_start=20.0)
    assert g.amplitude == pytest.approx(v_gust, rel=1e-15) and g.duration == 10.5
    tau = 0.3 * 10.5
    expected = 11.4 - 0.37 * v_gust * math.sin(3 * math.pi * 0.3) * (1 - math.cos(2 * math.pi * 0.3))
    assert g(20.0 + tau) == pytest.approx(expected, rel=1e-14)
    assert g(20.0 + 5.25) == pytest.approx(11.4 + 0.74 * v_gust, rel=1e-14)  # sin(3π/2)·2 = −2
    assert g(19.99) == g(30.51) == g(20.0) == 11.4
    assert g(30.5) == pytest.approx(11.4, abs=1e-13)
    # near V_e1 the extreme-wind branch is the smaller one: class III, V_e1 = 42 m/s
    g3 = eog(40.0, iec_site("III", "A", z_hub=90.0, diameter=126.0))
    assert g3.amplitude == pytest.approx(1.35 * (0.8 * 1.4 * 37.5 - 40.0), rel=1e-14)
    with pytest.raises(InputError, match=r"v_hub < V_e1 = 56"):
        eog(56.0, SITE)


def test_eog_extremes_found_numerically() -> None:
    g = eog(11.4, SITE, t_start=5.0)
    shape = lambda x: math.sin(3 * math.pi * x) * (1 - math.cos(2 * math.pi * x))  # noqa: E731
    dip = minimize_scalar(lambda x: -shape(x), bounds=(0.0, 1.0 / 3.0), method="bounded",
                          options={"xatol": 1e-12})
    rise = minimize_scalar(shape, bounds=(1.0 / 3.0, 2.0 / 3.0), method="bounded",
                           options={"xatol": 1e-12})
    tt = np.linspace(0.0, 30.0, 300_001)
    v = g(tt)
    assert v.min() == pytest.approx(11.4 - 0.37 * g.amplitude * -dip.fun, abs=1e-8)
    assert v.max() == pytest.approx(11.4 - 0.37 * g.amplitude * rise.fun, abs=1e-8)
    # the two dips are symmetric about the middle: shape(1 − x) = shape(x)
    assert g(5.0 + 10.5 * dip.x) == pytest.approx(g(5.0 + 10.5 * (1 - dip.x)), abs=1e-12)
    table = g.table(0.0, 30.0, dt=0.05)
    assert {5.0, 15.5} <= set(table.breakpoints.tolist())
    assert np.max(np.abs(table(tt) - v)) < 2e-7
    assert np.all(table(tt[tt <= 5.0]) == 11.4)


def test_ecd_hand_computed() -> None:
    g = ecd(10.0, SITE, t_start=3.0)
    assert (g.amplitude, g.duration) == (15.0, 10.0)
    assert g(2.0) == 10.0 and g(3.0) == 10.0
    assert g(8.0) == pytest.approx(10.0 + 7.5, rel=1e-15)
    assert g(3.0 + 2.5) == pytest.approx(10.0 + 0.5 * 15 * (1 - math.cos(math.pi / 4)), rel=1e-14)
    assert g(13.0) == g(50.0) == 25.0
    assert g.direction_change == pytest.approx(math.radians(72.0))   # 720°/V_hub
    assert ecd(3.0, SITE).direction_change == pytest.approx(math.pi)  # 180° below 4 m/s
    with pytest.raises(InputError, match="v_hub <= V_ref = 50"):
        ecd(51.0, SITE)
    table = g.table(0.0, 20.0, dt=0.1)
    tt = np.linspace(0.0, 20.0, 2001)
    assert np.max(np.abs(table(tt) - g(tt))) < 1e-6
    assert np.all(table(tt[tt >= 13.0]) == 25.0)


def test_kaimal_spectrum_integrates_to_sigma1_squared() -> None:
    v = 12.0
    total, _ = quad(lambda f: float(kaimal_spectrum(f, v, SITE)), 0.0, np.inf, limit=200)
    assert total == pytest.approx(SITE.sigma1(v) ** 2, rel=1e-8)
    a = SITE.L1 / v
    assert kaimal_spectrum(0.0, v, SITE) == pytest.approx(4 * SITE.sigma1(v) ** 2 * a)


def test_kaimal_standard_deviation_random_phase() -> None:
    """Random phases: the variance is that of the spectrum between the lowest resolved
    frequency and Nyquist (a closed-form band integral), close to σ1² for an hour."""
    v, dt, span = 10.0, 0.1, 3600.0
    t, w = kaimal_samples(v, SITE, 0.0, span, dt, seed=7)
    sigma1, a = SITE.sigma1(v), SITE.L1 / v
    df, k_max = 1.0 / span, (int(round(span / dt)) - 1) // 2
    band = (1 + 6 * a * 0.5 * df) ** (-2 / 3) - (1 + 6 * a * (k_max + 0.5) * df) ** (-2 / 3)
    var = np.var(w[:-1])
    assert var == pytest.approx(sigma1**2 * band, rel=0.01)
    assert math.sqrt(var) == pytest.approx(sigma1, rel=0.03)
    assert abs(np.mean(w[:-1]) - v) < 1e-12
    assert w[-1] == w[0] and t[-1] == pytest.approx(span)


def test_kaimal_periodogram_random_phase_is_the_target() -> None:
    v, dt, span = 8.0, 0.2, 1200.0
    _, w = kaimal_samples(v, SITE, 0.0, span, dt, seed=11)
    f, pxx = periodogram(w[:-1], fs=1 / dt, window="boxcar", detrend=False, scaling="density")
    inner = slice(1, len(f) - 1)
    np.testing.assert_allclose(pxx[inner], kaimal_spectrum(f[inner], v, SITE), rtol=1e-9)


def test_kaimal_random_amplitude_statistics() -> None:
    """Random amplitudes: periodograms averaged over seeds and bands of bins match the target
    within their sampling error (each bin is exponential, relative sd 1/sqrt(count)), and the
    mean sample variance is the band variance within its standard error."""
    v, dt, span, seeds = 14.0, 0.25, 600.0, 24
    n = int(round(span / dt))
    spectra, variances = [], []
    for seed in range(seeds):
        _, w = kaimal_samples(v, SITE, 0.0, span, dt, seed=seed, method="random-amplitude")
        f, pxx = periodogram(w[:-1], fs=1 / dt, window="boxcar", detrend=False)
        spectra.append(pxx)
        variances.append(np.var(w[:-1]))
    mean = np.mean(spectra, axis=0)
    target = kaimal_spectrum(f, v, SITE)
    width = 30
    for lo in range(1, (n - 1) // 2 - width, width):
        ratio = np.mean(mean[lo:lo + width] / target[lo:lo + width])
        assert abs(ratio - 1) < 5 / math.sqrt(seeds * width), (lo, ratio)
    k = np.arange(1, (n - 1) // 2 + 1)
    s_k = kaimal_spectrum(k / span, v, SITE) / span      # variance of each harmonic
    expected, sd = s_k.sum(), math.sqrt(np.sum(s_k**2) / seeds)
    assert abs(np.mean(variances) - expected) < 4 * sd


def test_kaimal_reproducible_from_seed() -> None:
    a = kaimal_wind(11.0, SITE, 0.0, 100.0, 0.05, seed=42)
    b = kaimal_wind(11.0, SITE, 0.0, 100.0, 0.05, seed=42)
    c = kaimal_wind(11.0, SITE, 0.0, 100.0, 0.05, seed=43)
    d = kaimal_wind(11.0, SITE, 0.0, 100.0, 0.05, seed=42, method="random-amplitude")
    assert a == b and a.digest() == b.digest()
    assert len({a.digest(), c.digest(), d.digest()}) == 3
    assert a.name == "v_wind" and a.degree == 1
    a.check_covers(0.0, 100.0)
    shifted = kaimal_wind(11.0, SITE, 50.0, 150.0, 0.05, seed=42)
    # the same samples on a shifted grid (the slopes differ by the rounding of the times)
    np.testing.assert_array_equal(shifted.coefficients[:, 0], a.coefficients[:, 0])
    np.testing.assert_allclose(shifted.coefficients[:, 1], a.coefficients[:, 1], rtol=1e-10)
    assert shifted.t_start == 50.0


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"seed": -1}, "seed = -1 must be a non-negative integer"),
    ({"seed": 1.5}, "seed = 1.5"),
    ({"method": "veers"}, "unknown synthesis method 'veers'"),
    ({"dt": 0.0}, "dt = 0.0 must be a positive"),
    ({"t_end": 0.5}, "at least 8 steps"),
])
def test_kaimal_bad_input(kwargs: dict, message: str) -> None:
    args = {"v_hub": 10.0, "site": SITE, "t0": 0.0, "t_end": 100.0, "dt": 0.1, "seed": 1,
            **kwargs}
    with pytest.raises(InputError, match=message):
        kaimal_wind(**args)
