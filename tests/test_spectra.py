"""Tests of gearsym.spectra against closed forms and direct evaluations.

References used:
- the DFT written out as a sum (independent of numpy's FFT);
- Parseval's theorem for the rectangular window;
- scalloping loss of the Hann window, |W(1/2)|/W(0) = 8/(3π) (Harris, Proc. IEEE 66(1), 1978);
- the median of a Rayleigh-distributed bin amplitude for white Gaussian noise.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.signal

from gearsym.errors import InputError
from gearsym.spectra import (
    Peak,
    Spectrum,
    amplitude_spectrum,
    broadband_level,
    count_distinct_peaks,
    find_peaks,
    harmonic_distortion,
    spectral_centroid,
    spectral_entropy,
    spectral_spread,
    thd,
    window_properties,
)

DT = 0.005
N = 2**14
T = np.arange(N) * DT
RES = 1.0 / (N * DT)  # one resolution bin [Hz]
F0 = 7.3137  # not on a bin: 599.1 bins
HARMONIC_AMPS = [1.0, 0.5, 0.3, 0.2, 0.1]
HANN_SCALLOPING = 8.0 / (3.0 * np.pi)  # 0.8488


def harmonics(n_harm: int, rng: np.random.Generator | None = None) -> np.ndarray:
    phases = np.linspace(0.3, 2.9, 5) if rng is None else rng.uniform(0, 2 * np.pi, 5)
    return sum(
        HARMONIC_AMPS[k] * np.sin(2 * np.pi * (k + 1) * F0 * T + phases[k]) for k in range(n_harm)
    )


@pytest.mark.parametrize(
    ("window", "rtol"),
    [
        # cosine-sum windows vanish at every other integer bin: no leakage from the image at -f
        ("rect", 1e-10),
        ("hann", 1e-10),
        ("flattop", 1e-10),
        ("blackman", 1e-10),
        # kaiser does not: its side lobe 800 bins away (the image) is ~2e-8
        (("kaiser", 8.0), 1e-7),
    ],
)
def test_on_bin_sinusoid_has_exact_amplitude(window, rtol):
    f = 400 * RES
    x = 1.7 * np.cos(2 * np.pi * f * T + 0.4)
    spec = amplitude_spectrum(x, DT, window=window)
    assert spec.freq_hz[400] == pytest.approx(f, rel=1e-12)
    assert spec.amplitude[400] == pytest.approx(1.7, rel=rtol)


def test_window_properties_match_literature():
    # Harris (1978), Table I: ENBW 1.00 / 1.50 / 1.73 bins, first null at 1 / 2 / 3 bins
    for name, enbw, null in [("rect", 1.0, 1.0), ("hann", 1.5, 2.0), ("blackman", 1.7268, 3.0)]:
        props = window_properties(name, 4096)
        assert props.enbw_bins == pytest.approx(enbw, abs=1e-4)
        assert props.mainlobe_halfwidth_bins == pytest.approx(null, abs=1.0 / 8)
    assert window_properties("hann", 4096).scalloping_loss == pytest.approx(
        HANN_SCALLOPING, rel=1e-5
    )
    assert window_properties("rect", 4096).scalloping_loss == pytest.approx(2 / np.pi, rel=1e-5)


def test_hann_recovers_harmonics_within_scalloping_bound():
    spec = amplitude_spectrum(harmonics(5), DT, window="hann")
    peaks = find_peaks(spec)
    assert len(peaks) == 5
    for k, p in enumerate(peaks):
        # log-parabolic interpolation is good to a few hundredths of a bin for hann
        assert abs(p.freq_hz - (k + 1) * F0) < 0.03 * RES
        assert HANN_SCALLOPING * HARMONIC_AMPS[k] * (1 - 1e-6) <= p.amplitude
        assert p.amplitude <= HARMONIC_AMPS[k] * (1 + 1e-6)


def test_flattop_gives_tight_amplitudes():
    spec = amplitude_spectrum(harmonics(5), DT, window="flattop")
    peaks = find_peaks(spec)
    assert len(peaks) == 5
    for k, p in enumerate(peaks):
        assert abs(p.freq_hz - (k + 1) * F0) < 0.2 * RES
        # flattop: scalloping loss 0.11 % (0.01 dB), ripple of the flat top below 0.03 %
        assert p.amplitude == pytest.approx(HARMONIC_AMPS[k], rel=1.2e-3)


def test_amplitude_error_bounded_over_all_bin_offsets():
    n = 4096
    t = np.arange(n) * DT
    res = 1.0 / (n * DT)
    for offset in np.linspace(0.0, 1.0, 21):
        f = (300 + offset) * res
        spec = amplitude_spectrum(2.0 * np.cos(2 * np.pi * f * t), DT, window="hann")
        (p,) = find_peaks(spec)
        assert abs(p.freq_hz - f) < 0.02 * res
        assert 2.0 * HANN_SCALLOPING * (1 - 1e-6) <= p.amplitude <= 2.0 * (1 + 1e-9)


@pytest.mark.parametrize("window", ["hann", "rect", "flattop", "blackman"])
@pytest.mark.parametrize("n_harm", [1, 3, 5])
def test_counts_harmonics_in_noise(window, n_harm):
    rng = np.random.default_rng(100 * n_harm + len(str(window)))
    x = harmonics(n_harm, rng) + 0.05 * rng.standard_normal(N)
    spec = amplitude_spectrum(x, DT, window=window)
    peaks = find_peaks(spec)
    assert len(peaks) == n_harm
    assert count_distinct_peaks(spec) == n_harm
    for k, p in enumerate(peaks):
        assert abs(p.freq_hz - (k + 1) * F0) < 0.5 * RES


def test_side_lobes_are_not_counted():
    # a single non-bin tone, rectangular window: side lobes decay only as 1/(π·k)
    x = np.sin(2 * np.pi * F0 * T)
    # zero padding makes the side lobes visible as local maxima
    spec = amplitude_spectrum(x, DT, window="rect", pad_to=4 * N)
    raw, _ = scipy.signal.find_peaks(spec.amplitude, height=1e-3 * spec.amplitude.max())
    assert raw.size > 50  # the naive count is badly wrong …
    assert count_distinct_peaks(spec) == 1  # … the leakage-aware one is not


def test_close_tones_resolved_down_to_the_main_lobe():
    base = 3000.3 * RES
    for gap_bins, expected in [(6.0, 2), (3.0, 2), (0.7, 1)]:
        x = np.sin(2 * np.pi * base * T) + 0.8 * np.sin(2 * np.pi * (base + gap_bins * RES) * T)
        assert count_distinct_peaks(amplitude_spectrum(x, DT, window="hann")) == expected


def test_max_peaks_and_rel_height():
    spec = amplitude_spectrum(harmonics(5), DT, window="hann")
    strongest = find_peaks(spec, max_peaks=2)
    assert [round(p.freq_hz / F0) for p in strongest] == [1, 2]
    assert len(find_peaks(spec, rel_height=0.25)) == 3  # 1, 0.5, 0.3 (hann loses ≤ 15 %)


@pytest.mark.parametrize("n", [1000, 1001])
def test_parseval_with_rect_window(n):
    rng = np.random.default_rng(7)
    x = rng.standard_normal(n) + 0.3
    spec = amplitude_spectrum(x, DT, window="rect", detrend=None)
    a = spec.amplitude
    # one-sided amplitudes: DC and (even n) Nyquist carry their full power, others half
    power = a[0] ** 2 + np.sum(a[1:] ** 2) / 2
    if n % 2 == 0:
        power += a[-1] ** 2 / 2
    assert power == pytest.approx(np.mean(x**2), rel=1e-12)
    # direct DFT sums at a few bins (independent of the FFT)
    j = np.arange(n)
    for k in [0, 1, 17, n // 2]:
        direct = abs(np.sum(x * np.exp(-2j * np.pi * j * k / n))) / n
        factor = 1.0 if k == 0 or (n % 2 == 0 and k == n // 2) else 2.0
        assert a[k] == pytest.approx(factor * direct, rel=1e-10)


def test_discard_drops_the_transient():
    burst = 0.5 * np.sin(2 * np.pi * 3.1 * T) * (T < 20.0)
    x = burst + np.sin(2 * np.pi * F0 * T)
    with_transient = amplitude_spectrum(x, DT, window="hann")
    assert any(abs(p.freq_hz - 3.1) < 0.1 for p in find_peaks(with_transient))
    spec = amplitude_spectrum(x, DT, discard=25.0, window="hann")
    n0 = int(round(25.0 / DT))
    assert spec.n_samples == N - n0
    same = amplitude_spectrum(x[n0:], DT, window="hann")
    np.testing.assert_array_equal(spec.amplitude, same.amplitude)
    peaks = find_peaks(spec)
    assert len(peaks) == 1 and abs(peaks[0].freq_hz - F0) < 0.05 * spec.resolution_hz


def test_zero_padding_samples_the_same_spectrum():
    x = np.sin(2 * np.pi * F0 * T)
    spec = amplitude_spectrum(x, DT, window="hann")
    padded = amplitude_spectrum(x, DT, window="hann", pad_to=4 * N)
    np.testing.assert_allclose(padded.amplitude[::4], spec.amplitude, rtol=1e-9, atol=1e-15)
    assert padded.resolution_hz == spec.resolution_hz
    assert padded.bin_hz == pytest.approx(spec.resolution_hz / 4)
    (p,) = find_peaks(padded)
    assert p.amplitude == pytest.approx(1.0, rel=0.02)  # quarter-bin scalloping is small
    assert abs(p.freq_hz - F0) < 0.01 * RES


def test_linear_detrend_removes_a_ramp():
    ramp = 3.0 + 0.2 * T
    spec = amplitude_spectrum(ramp, DT, window="hann", detrend="linear")
    assert np.max(spec.amplitude) < 1e-10
    spec_mean = amplitude_spectrum(ramp, DT, window="hann", detrend="mean")
    assert np.max(spec_mean.amplitude) > 0.1


def test_broadband_level_of_white_noise():
    rng = np.random.default_rng(3)
    sd = 0.1
    noise = sd * rng.standard_normal(N)
    tones = np.sin(2 * np.pi * F0 * T) + 0.3 * np.sin(2 * np.pi * 3 * F0 * T)
    for window in ["hann", "flattop"]:
        w = scipy.signal.get_window(window, N)
        expected = 2 * sd * np.sqrt(np.log(2) * np.sum(w**2)) / np.sum(w)
        spec = amplitude_spectrum(noise + tones, DT, window=window)
        # sample median of ~8000 correlated Rayleigh bins: a few per cent
        assert broadband_level(spec) == pytest.approx(expected, rel=0.04)
    clean = amplitude_spectrum(tones, DT, window="hann")
    assert broadband_level(clean) < 1e-6 * broadband_level(spec)


def _spectrum(freq, amp):
    freq = np.asarray(freq, float)
    return Spectrum(
        freq_hz=freq,
        amplitude=np.asarray(amp, float),
        dt=0.5 / freq[-1],
        window="rect",
        n_samples=2 * (freq.size - 1),
        n_fft=2 * (freq.size - 1),
    )


def test_scalar_measures_on_constructed_spectra():
    f = np.linspace(0.0, 10.0, 101)
    flat = _spectrum(f, np.ones_like(f))
    assert spectral_entropy(flat) == pytest.approx(1.0, abs=1e-12)
    assert spectral_centroid(flat) == pytest.approx(np.mean(f[1:]))
    one = np.zeros_like(f)
    one[30] = 2.0
    single = _spectrum(f, one)
    assert spectral_entropy(single) == 0.0
    assert spectral_centroid(single) == pytest.approx(3.0)
    assert spectral_spread(single) == 0.0
    two = np.zeros_like(f)
    two[[20, 60]] = 1.0
    pair = _spectrum(f, two)
    assert spectral_centroid(pair) == pytest.approx(4.0)
    assert spectral_spread(pair) == pytest.approx(2.0)
    assert spectral_entropy(pair, normalized=False) == pytest.approx(np.log(2))
    assert spectral_centroid(pair, band=(0.0, 3.0)) == pytest.approx(2.0)


def test_entropy_separates_tone_from_noise():
    rng = np.random.default_rng(11)
    tone = amplitude_spectrum(np.sin(2 * np.pi * F0 * T), DT)
    noise = amplitude_spectrum(rng.standard_normal(N), DT)
    assert spectral_entropy(tone) < 0.2
    assert spectral_entropy(noise) > 0.9


def test_thd_of_known_harmonics():
    x = (
        np.sin(2 * np.pi * F0 * T)
        + 0.1 * np.sin(2 * np.pi * 2 * F0 * T + 1.0)
        + 0.05 * np.sin(2 * np.pi * 3 * F0 * T + 2.0)
    )
    spec = amplitude_spectrum(x, DT, window="flattop")
    expected = np.hypot(0.1, 0.05)
    assert thd(spec) == pytest.approx(expected, rel=3e-3)
    hd = harmonic_distortion(spec, fundamental_hz=7.3, n_harmonics=4)
    assert hd.fundamental_hz == pytest.approx(F0, abs=0.2 * RES)
    np.testing.assert_array_equal(hd.harmonic_numbers, [1, 2, 3, 4])
    np.testing.assert_allclose(hd.amplitudes[:3], [1.0, 0.1, 0.05], rtol=1.2e-3)
    assert hd.amplitudes[3] < 1e-6
    assert json.loads(json.dumps(hd.to_dict()))["thd"] == pytest.approx(hd.thd)


def test_bad_input_is_rejected():
    x = np.sin(T)
    with pytest.raises(InputError):
        amplitude_spectrum(x, DT, window="no-such-window")
    with pytest.raises(InputError):
        amplitude_spectrum(np.ones((10, 2)), DT)
    with pytest.raises(InputError):
        amplitude_spectrum(x, DT, discard=N * DT)
    with pytest.raises(InputError):
        amplitude_spectrum(x, DT, pad_to=N - 1)
    with pytest.raises(InputError):
        amplitude_spectrum(x, DT, detrend="quadratic")
    with pytest.raises(InputError):
        amplitude_spectrum(x, -DT)
    with pytest.raises(ValueError):  # InputError refines ValueError
        amplitude_spectrum(np.r_[x[:-1], np.nan], DT)


def test_to_dict_and_plot(tmp_path):
    spec = amplitude_spectrum(harmonics(3), DT, discard=1.0, pad_to=N)
    d = json.loads(json.dumps(spec.to_dict()))
    assert d["n_samples"] == N - 200 and d["n_fft"] == N and len(d["freq_hz"]) == N // 2 + 1
    path = tmp_path / "spec.png"
    ax = spec.plot(path=str(path), peaks=find_peaks(spec))
    assert path.stat().st_size > 0
    assert len(ax.lines) == 2
    assert isinstance(find_peaks(spec)[0], Peak)


def test_block_medians_equal_numpy_median_bit_for_bit():
    from gearsym.spectra.peaks import _medians

    rng = np.random.default_rng(0)
    for n in (1, 2, 3, 64, 99, 100, 101):
        a = np.abs(rng.standard_normal((7, n))) * 10.0 ** rng.uniform(-10, 10, (7, 1))
        assert _medians(a).tobytes() == np.median(a, axis=1).tobytes(), n
