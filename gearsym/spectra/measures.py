"""Scalar measures of a spectrum: broadband level, centroid, spread, entropy, distortion."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from .peaks import Peak, _interpolate, find_peaks
from .spectrum import Spectrum


def _band_mask(spectrum: Spectrum, band: tuple[float, float] | None) -> np.ndarray:
    f = spectrum.freq_hz
    if band is None:
        mask = f > 0
    else:
        lo, hi = band
        if not lo < hi:
            raise InputError(f"band must be (f_low, f_high) with f_low < f_high, got {band!r}")
        mask = (f >= lo) & (f <= hi)
    if not np.any(mask):
        raise InputError(f"no frequency bins in band {band!r}")
    return mask


def broadband_level(
    spectrum: Spectrum,
    *,
    exclude_peaks: Sequence[Peak] | Sequence[float] | None = None,
    exclude_width_hz: float | None = None,
) -> float:
    """Median amplitude away from the peaks: a measure of the broadband ("noise") level.

    Parameters
    ----------
    spectrum : Spectrum
    exclude_peaks : list of Peak or of frequencies [Hz], optional
        Peaks whose neighbourhoods are left out. Default: ``find_peaks(spectrum)``; pass
        ``[]`` to use every bin.
    exclude_width_hz : float, optional
        Half width of each excluded neighbourhood. Default: twice the window's main-lobe
        half width. Bins closer than this to 0 Hz are excluded too (detrending residue).

    Returns
    -------
    float
        For white noise of standard deviation ``s`` this is
        ``2 s √(ln 2 · Σw²) / Σw`` (the median of a Rayleigh-distributed bin amplitude).
    """
    if exclude_peaks is None:
        exclude_peaks = find_peaks(spectrum)
    props = spectrum.window_properties
    if exclude_width_hz is None:
        exclude_width_hz = 2.0 * props.mainlobe_halfwidth_bins * spectrum.resolution_hz
    f = spectrum.freq_hz
    keep = f >= exclude_width_hz
    for p in exclude_peaks:
        fp = p.freq_hz if isinstance(p, Peak) else float(p)
        keep &= np.abs(f - fp) > exclude_width_hz
    if not np.any(keep):
        raise InputError("no bins left once the peaks are excluded")
    return float(np.median(spectrum.amplitude[keep]))


def spectral_centroid(spectrum: Spectrum, *, band: tuple[float, float] | None = None) -> float:
    """Power-weighted mean frequency ``Σ f A² / Σ A²`` [Hz] (DC excluded unless in ``band``)."""
    mask = _band_mask(spectrum, band)
    p = spectrum.amplitude[mask] ** 2
    if p.sum() == 0:
        raise InputError("the spectrum is zero in the band")
    return float(np.sum(spectrum.freq_hz[mask] * p) / p.sum())


def spectral_spread(spectrum: Spectrum, *, band: tuple[float, float] | None = None) -> float:
    """Power-weighted standard deviation of frequency about the centroid [Hz].

    Like :func:`spectral_centroid`, over the bins above 0 Hz unless ``band`` says otherwise.
    """
    mask = _band_mask(spectrum, band)
    p = spectrum.amplitude[mask] ** 2
    if p.sum() == 0:
        raise InputError("the spectrum is zero in the band")
    f = spectrum.freq_hz[mask]
    c = np.sum(f * p) / p.sum()
    return float(np.sqrt(np.sum((f - c) ** 2 * p) / p.sum()))


def spectral_entropy(
    spectrum: Spectrum, *, band: tuple[float, float] | None = None, normalized: bool = True
) -> float:
    """Shannon entropy of the normalised power distribution ``p = A²/ΣA²``.

    ``normalized=True`` divides by ``ln(number of bins)``: 1 for a flat spectrum, near 0 for a
    single tone. Low entropy ↔ periodic, high ↔ broadband (chaotic or noisy). Bins above
    0 Hz unless ``band = (f_low, f_high)`` is given.
    """
    mask = _band_mask(spectrum, band)
    p = spectrum.amplitude[mask] ** 2
    total = p.sum()
    if total == 0:
        raise InputError("the spectrum is zero in the band")
    p = p / total
    nz = p[p > 0]
    h = float(-np.sum(nz * np.log(nz)))
    if normalized:
        return h / np.log(p.size) if p.size > 1 else 0.0
    return h


@dataclass(frozen=True)
class HarmonicDistortion:
    """Amplitudes of a fundamental and its harmonics.

    Attributes
    ----------
    fundamental_hz : float
        Frequency of the fundamental (interpolated).
    harmonic_numbers : ndarray of int
        1, 2, …, the harmonics that lie below the Nyquist frequency.
    amplitudes : ndarray
        Largest bin amplitude within a main-lobe half width of ``k·fundamental_hz`` (for an
        absent harmonic: the local noise or leakage level, so THD has a noise floor).
    thd : float
        ``sqrt(Σ_{k≥2} A_k²) / A_1``.
    """

    fundamental_hz: float
    harmonic_numbers: np.ndarray
    amplitudes: np.ndarray
    thd: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (arrays as lists)."""
        return {
            "fundamental_hz": float(self.fundamental_hz),
            "harmonic_numbers": self.harmonic_numbers.tolist(),
            "amplitudes": self.amplitudes.tolist(),
            "thd": float(self.thd),
        }


def harmonic_distortion(
    spectrum: Spectrum,
    fundamental_hz: float | None = None,
    *,
    n_harmonics: int | None = None,
) -> HarmonicDistortion:
    """Harmonic content relative to a fundamental.

    Parameters
    ----------
    spectrum : Spectrum
    fundamental_hz : float, optional
        Approximate fundamental; refined to the largest bin within a main-lobe half width.
        Default: the strongest peak of :func:`find_peaks`.
    n_harmonics : int, optional
        Highest harmonic number considered (default: all below Nyquist).

    Returns
    -------
    HarmonicDistortion
    """
    props = spectrum.window_properties
    half = props.mainlobe_halfwidth_bins * spectrum.resolution_hz
    amp = spectrum.amplitude
    f = spectrum.freq_hz

    def peak_near(f0: float) -> Peak:
        sel = np.flatnonzero(np.abs(f - f0) <= half)
        if sel.size == 0:
            sel = np.array([int(np.argmin(np.abs(f - f0)))])
        k = int(sel[np.argmax(amp[sel])])
        return _interpolate(amp, k, spectrum.bin_hz)

    if fundamental_hz is None:
        peaks = find_peaks(spectrum)
        if not peaks:
            raise InputError("no peak found to serve as the fundamental")
        fundamental = max(peaks, key=lambda p: p.amplitude)
    else:
        if not (np.isfinite(fundamental_hz) and 0 < fundamental_hz < f[-1]):
            raise InputError(f"fundamental_hz must lie in (0, {f[-1]}) Hz, got {fundamental_hz}")
        fundamental = peak_near(float(fundamental_hz))
    f1 = fundamental.freq_hz
    if f1 <= 0:
        raise InputError("the fundamental lies at 0 Hz")
    k_max = int(np.floor((f[-1] - half) / f1))
    if n_harmonics is not None:
        if n_harmonics < 1:
            raise InputError("n_harmonics must be at least 1")
        k_max = min(k_max, int(n_harmonics))
    k_max = max(k_max, 1)
    ks = np.arange(1, k_max + 1)
    amps = np.array([fundamental.amplitude] + [peak_near(k * f1).amplitude for k in ks[1:]])
    if amps[0] <= 0:
        raise InputError("the fundamental has zero amplitude")
    value = float(np.sqrt(np.sum(amps[1:] ** 2)) / amps[0])
    return HarmonicDistortion(
        fundamental_hz=float(f1), harmonic_numbers=ks, amplitudes=amps, thd=value
    )


def thd(
    spectrum: Spectrum,
    fundamental_hz: float | None = None,
    *,
    n_harmonics: int | None = None,
) -> float:
    """Total harmonic distortion ``sqrt(Σ_{k≥2} A_k²)/A_1``; see :func:`harmonic_distortion`."""
    return harmonic_distortion(spectrum, fundamental_hz, n_harmonics=n_harmonics).thd
