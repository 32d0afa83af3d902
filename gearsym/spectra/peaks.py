"""Peaks of an amplitude spectrum: leakage-aware detection and interpolation."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from ..errors import InputError
from .spectrum import Spectrum
from .windows import _KERNEL_OVERSAMPLE, _window_kernel


class Peak(NamedTuple):
    """A spectral peak: interpolated frequency [Hz] and amplitude."""

    freq_hz: float
    amplitude: float


def _medians(blocks: np.ndarray) -> np.ndarray:
    """Row medians of a finite 2-D array, as :func:`numpy.median` computes them (the middle
    element, or the mean of the two middle ones) without its per-call overhead."""
    n = blocks.shape[1]
    k = n // 2
    if n % 2:
        return np.partition(blocks, k, axis=1)[:, k]
    part = np.partition(blocks, (k - 1, k), axis=1)
    return (part[:, k - 1] + part[:, k]) / 2.0


def _noise_floor(amp: np.ndarray, block: int) -> np.ndarray:
    """Running median level: medians of blocks, interpolated (geometrically) between them."""
    nb = amp.size
    if nb <= 2 * block:
        return np.full(nb, np.median(amp))
    edges = np.linspace(0, nb, nb // block + 1).astype(int)
    centres = 0.5 * (edges[:-1] + edges[1:])
    sizes = np.diff(edges)
    meds = np.empty(sizes.size)
    for size in set(sizes.tolist()):   # the blocks of one size at once (at most two sizes)
        which = np.flatnonzero(sizes == size)
        meds[which] = _medians(amp[edges[which][:, None] + np.arange(size)])
    tiny = np.finfo(float).tiny
    return np.exp(np.interp(np.arange(nb), centres, np.log(np.maximum(meds, tiny))))


def _interpolate(amp: np.ndarray, k: int, bin_hz: float) -> Peak:
    """Frequency from a parabola through the log amplitudes of bins k-1, k, k+1.

    The amplitude is the bin maximum itself: never above the true amplitude of an isolated
    tone, and below it by at most the window's scalloping loss (unpadded). The log-parabola
    height would overshoot for hann by up to 4 %.
    """
    if k <= 0 or k >= amp.size - 1:
        return Peak(k * bin_hz, float(amp[k]))
    tiny = np.finfo(float).tiny
    a, b, c = np.log(np.maximum(amp[k - 1 : k + 2], tiny))
    denom = a - 2.0 * b + c
    p = 0.5 * (a - c) / denom if denom < 0 else 0.0
    p = float(np.clip(p, -0.5, 0.5))
    return Peak((k + p) * bin_hz, float(amp[k]))


_LEAKAGE_MARGIN = 2.0


def find_peaks(
    spectrum: Spectrum,
    *,
    rel_height: float = 1e-3,
    min_separation_hz: float | None = None,
    max_peaks: int | None = None,
    min_snr: float | None = 10.0,
) -> list[Peak]:
    """Distinct peaks of an amplitude spectrum, strongest first selected, sorted by frequency.

    A local maximum is a peak if

    1. it is at least ``rel_height`` times the largest amplitude;
    2. it is at least ``min_snr`` times the local noise floor (a running median of the
       spectrum over blocks of ≈ 50 main-lobe widths);
    3. it is at least ``min_separation_hz`` from every stronger peak (main lobe of one tone);
    4. it rises above twice the leakage of the stronger peaks: the window's side-lobe envelope
       scaled by their amplitudes (and their mirror images at −f and 2·f_Nyquist − f), so
       side lobes of a strong tone are not counted as tones.

    The 0 Hz and Nyquist bins act as leakage sources (the windowed mean that detrending
    leaves) but are never reported. A weak tone hidden under a strong tone's side lobes is,
    by design, not reported: choose a window with lower side lobes to see it.

    Parameters
    ----------
    spectrum : Spectrum
        From :func:`amplitude_spectrum`.
    rel_height : float
        Minimum height relative to the largest amplitude.
    min_separation_hz : float, optional
        Minimum distance to a stronger peak. Default: the window's main-lobe half width
        (centre to first null; 2 resolution bins for hann), the closest two tones can be and
        still be told apart.
    max_peaks : int, optional
        Keep only the strongest ``max_peaks``.
    min_snr : float or None
        Minimum ratio to the local noise floor; ``None`` switches the test off.

    Returns
    -------
    list of Peak
        ``(freq_hz, amplitude)``: the frequency from a parabola through the log amplitudes
        of the three bins around the maximum (within a few hundredths of a resolution bin
        for hann, a fifth for rect); the amplitude is the bin maximum, low by at most the
        window's scalloping loss (use ``"flattop"`` or ``pad_to`` for accurate amplitudes).
    """
    amp = np.asarray(spectrum.amplitude, dtype=float)
    if rel_height < 0:
        raise InputError("rel_height must be non-negative")
    if max_peaks is not None and max_peaks < 0:
        raise InputError("max_peaks must be non-negative")
    if amp.size < 3 or not np.any(amp > 0):
        return []
    envelope, props = _window_kernel(spectrum.window, spectrum.n_samples)
    bins_per_res = spectrum.n_fft / spectrum.n_samples  # padded bins per resolution bin
    if min_separation_hz is None:
        min_separation_hz = props.mainlobe_halfwidth_bins * spectrum.resolution_hz
    threshold = np.full(amp.size, rel_height * amp.max())
    if min_snr is not None:
        block = max(64, int(50 * props.mainlobe_halfwidth_bins * bins_per_res))
        threshold = np.maximum(threshold, min_snr * _noise_floor(amp, block))
    is_max = np.zeros(amp.size, dtype=bool)
    is_max[1:-1] = (amp[1:-1] > amp[:-2]) & (amp[1:-1] >= amp[2:])
    candidates = np.flatnonzero(is_max & (amp >= threshold))
    candidates = candidates[np.argsort(-amp[candidates], kind="stable")]

    freq = spectrum.freq_hz
    even = spectrum.n_fft % 2 == 0
    f_nyq = freq[-1] if even else 0.5 / spectrum.dt
    scale = _KERNEL_OVERSAMPLE / spectrum.resolution_hz

    def leak(dist_hz: np.ndarray) -> np.ndarray:
        idx = np.minimum((np.abs(dist_hz) * scale).astype(int), envelope.size - 1)
        return envelope[idx]

    # Leakage sources (frequency, upper bound of the amplitude in one-sided units). The DC
    # and Nyquist bins are not doubled, so a constant c leaks 2·c·K(f) into the other bins.
    src_f = [0.0] + ([f_nyq] if even else [])
    src_a = [2.0 * amp[0]] + ([2.0 * amp[-1]] if even else [])
    peaks: list[Peak] = []
    for k in candidates:
        if max_peaks is not None and len(peaks) >= max_peaks:
            break   # the rest are weaker than the ones kept
        f_k = freq[k]
        if peaks and min(abs(p.freq_hz - f_k) for p in peaks) < min_separation_hz:
            continue
        f_s = np.asarray(src_f)
        leakage = np.asarray(src_a) * np.maximum(
            leak(f_k - f_s), np.maximum(leak(f_k + f_s), leak(2.0 * f_nyq - f_k - f_s))
        )
        if amp[k] <= _LEAKAGE_MARGIN * leakage.sum():
            continue
        peak = _interpolate(amp, int(k), spectrum.bin_hz)
        peaks.append(peak)
        src_f.append(peak.freq_hz)
        src_a.append(amp[k] / props.scalloping_loss)  # bin maximum ≥ SL·(true amplitude)
    reported = peaks if max_peaks is None else peaks[:max_peaks]
    return sorted(reported, key=lambda p: p.freq_hz)


def count_distinct_peaks(spectrum: Spectrum, **kwargs: Any) -> int:
    """Number of distinct peaks, ``len(find_peaks(spectrum, **kwargs))``."""
    return len(find_peaks(spectrum, **kwargs))
