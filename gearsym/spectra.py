"""Amplitude spectra of sampled signals, their peaks and scalar spectral measures.

Model-independent: everything here works on a uniformly sampled 1-D signal (a state, a mesh
deflection, a torque). The conventions are those of an *amplitude* spectrum:

- one-sided, for a real signal;
- corrected for the window's coherent gain, so that a sinusoid ``A·sin(2π f t)`` shows a peak
  of height ≈ ``A`` at ``f`` (exactly ``A`` when ``f`` falls on a bin; within the window's
  scalloping loss otherwise — 0.11 % for ``"flattop"``, 15 % for ``"hann"``);
- frequencies in Hz (``dt`` in seconds).

Frequency *resolution* is ``1/(n·dt)`` with ``n`` the number of samples analysed; zero padding
(``pad_to``) samples the same spectrum more densely but does not resolve closer peaks. Widths of
a window's main lobe are therefore measured in *resolution bins* of ``1/(n·dt)``.

Example
-------
>>> import numpy as np
>>> from gearsym.spectra import amplitude_spectrum, find_peaks
>>> dt = 1e-3
>>> t = np.arange(8192) * dt
>>> spec = amplitude_spectrum(2.0 * np.sin(2 * np.pi * 50.3 * t), dt, window="flattop")
>>> [(round(p.freq_hz, 1), round(p.amplitude, 2)) for p in find_peaks(spec)]
[(50.3, 2.0)]
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
import scipy.signal

from .errors import InputError
from .fileio import save_figure

__all__ = [
    "Spectrum",
    "Peak",
    "HarmonicDistortion",
    "amplitude_spectrum",
    "find_peaks",
    "count_distinct_peaks",
    "broadband_level",
    "spectral_centroid",
    "spectral_spread",
    "spectral_entropy",
    "harmonic_distortion",
    "thd",
    "window_properties",
    "WindowProperties",
]

WindowSpec = str | tuple[Any, ...]

_WINDOW_ALIASES = {"rect": "boxcar", "rectangular": "boxcar", "none": "boxcar"}


def _scipy_window_name(window: WindowSpec) -> WindowSpec:
    if isinstance(window, str):
        return _WINDOW_ALIASES.get(window.lower(), window.lower())
    if isinstance(window, tuple) and window and isinstance(window[0], str):
        return (_WINDOW_ALIASES.get(window[0].lower(), window[0].lower()), *window[1:])
    raise InputError(f"window must be a name or a (name, parameter…) tuple, not {window!r}")


@functools.lru_cache(maxsize=32)
def _window_array(window: WindowSpec, n: int) -> np.ndarray:
    try:
        w = scipy.signal.get_window(_scipy_window_name(window), n, fftbins=True)
    except (ValueError, TypeError) as err:
        raise InputError(f"unknown window {window!r}: {err}") from err
    w = np.asarray(w, dtype=float)
    if not np.all(np.isfinite(w)) or w.sum() <= 0.0:
        raise InputError(f"window {window!r} has a non-positive sum; it cannot correct amplitudes")
    w.setflags(write=False)
    return w


@dataclass(frozen=True)
class WindowProperties:
    """Properties of a window of ``n`` samples, measured on its transform.

    Attributes
    ----------
    coherent_gain : float
        ``mean(w)``; the amplitude spectrum divides by it.
    enbw_bins : float
        Equivalent noise bandwidth, in resolution bins: ``n·Σw² / (Σw)²``.
    mainlobe_halfwidth_bins : float
        Distance from the main-lobe centre to its first null (first local minimum of the
        kernel), in resolution bins: 1 for rect, 2 for hann, 3 for blackman, ≈5 for flattop.
    scalloping_loss : float
        Kernel value half a bin off centre (the worst-case amplitude ratio of an unpadded
        spectrum for cosine-sum windows): 0.637 rect, 0.849 hann, 0.9989 flattop.
    """

    coherent_gain: float
    enbw_bins: float
    mainlobe_halfwidth_bins: float
    scalloping_loss: float


_KERNEL_OVERSAMPLE = 8


@functools.lru_cache(maxsize=16)
def _window_kernel(window: WindowSpec, n: int) -> tuple[np.ndarray, WindowProperties]:
    """Leakage envelope of the window and its properties.

    Returns ``(envelope, props)``: ``envelope[i]`` bounds the normalised kernel
    ``|W(ν)|/W(0)`` for every ``|ν| ≥ i/_KERNEL_OVERSAMPLE`` resolution bins (a running maximum
    from the far end, so it is non-increasing).
    """
    w = _window_array(window, n)
    os_ = _KERNEL_OVERSAMPLE
    kernel = np.abs(np.fft.rfft(w, n * os_)) / w.sum()
    # first null: first local minimum, or where the kernel has become negligible
    interior = (kernel[1:-1] <= kernel[:-2]) & (kernel[1:-1] <= kernel[2:])
    candidates = np.flatnonzero(interior) + 1
    negligible = np.flatnonzero(kernel < 1e-5)
    first = [c[0] for c in (candidates, negligible) if c.size]
    null_index = min(first) if first else kernel.size - 1
    # scalloping loss from the exact DTFT half a bin off centre
    k = np.arange(n)
    half_bin = abs(np.dot(w, np.exp(-1j * np.pi * k / n))) / w.sum()
    props = WindowProperties(
        coherent_gain=float(w.mean()),
        enbw_bins=float(n * np.sum(w**2) / w.sum() ** 2),
        mainlobe_halfwidth_bins=null_index / os_,
        scalloping_loss=float(half_bin),
    )
    envelope = np.maximum.accumulate(kernel[::-1])[::-1]
    envelope.setflags(write=False)
    return envelope, props


def window_properties(window: WindowSpec, n: int) -> WindowProperties:
    """Coherent gain, noise bandwidth, main-lobe half width and scalloping loss of a window.

    Parameters
    ----------
    window : str or tuple
        Any window :func:`scipy.signal.get_window` knows (``"rect"`` is an alias of
        ``"boxcar"``), e.g. ``"hann"``, ``"flattop"``, ``("kaiser", 8.0)``.
    n : int
        Window length in samples (periodic, "DFT-even" window as used for spectra).
    """
    if int(n) < 2:
        raise InputError("window length must be at least 2")
    return _window_kernel(_normalise_window(window), int(n))[1]


def _normalise_window(window: WindowSpec) -> WindowSpec:
    if isinstance(window, list):
        window = tuple(window)
    _scipy_window_name(window)  # validates the type
    return window


@dataclass(frozen=True)
class Spectrum:
    """One-sided amplitude spectrum of a real signal.

    Attributes
    ----------
    freq_hz : ndarray, shape (n_fft // 2 + 1,)
        Frequencies, from 0 to the Nyquist frequency, spaced ``1/(n_fft·dt)``.
    amplitude : ndarray, same shape
        Amplitude, corrected for the window's coherent gain (a sinusoid of amplitude ``A``
        peaks at ≈ ``A``; the DC bin holds the mean).
    dt : float
        Sampling interval [s].
    window : str or tuple
        The window, as given.
    n_samples : int
        Number of samples analysed (after ``discard``), which sets the resolution.
    n_fft : int
        FFT length (``n_samples`` unless zero padded).
    """

    freq_hz: np.ndarray
    amplitude: np.ndarray
    dt: float
    window: WindowSpec
    n_samples: int
    n_fft: int

    @property
    def resolution_hz(self) -> float:
        """Frequency resolution ``1/(n_samples·dt)`` [Hz] (one resolution bin)."""
        return 1.0 / (self.n_samples * self.dt)

    @property
    def bin_hz(self) -> float:
        """Spacing of ``freq_hz`` ``1/(n_fft·dt)`` [Hz] (finer than the resolution if padded)."""
        return 1.0 / (self.n_fft * self.dt)

    @property
    def window_properties(self) -> WindowProperties:
        """Properties of the window used (see :func:`window_properties`)."""
        return _window_kernel(self.window, self.n_samples)[1]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (arrays as lists)."""
        return {
            "freq_hz": self.freq_hz.tolist(),
            "amplitude": self.amplitude.tolist(),
            "dt": float(self.dt),
            "window": self.window if isinstance(self.window, str) else list(self.window),
            "n_samples": int(self.n_samples),
            "n_fft": int(self.n_fft),
        }

    def plot(
        self,
        path: str | None = None,
        ax: Any = None,
        *,
        peaks: Sequence[Peak] | None = None,
        log: bool = True,
        signal: str | None = None,
    ) -> Any:
        """Plot amplitude against frequency; mark ``peaks`` if given. Returns the Axes.

        Parameters
        ----------
        path : str, optional
            Save the figure there.
        ax : matplotlib Axes, optional
            Draw into it instead of a new figure.
        peaks : list of Peak, optional
            Peaks to mark (e.g. ``find_peaks(spec)``).
        log : bool
            Logarithmic amplitude axis (default).
        signal : str, optional
            Name of the analysed signal (a state or model output): titles the plot and gives
            the amplitude its unit.
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(7, 3.5))
        else:
            fig = ax.figure
        amp = self.amplitude
        if log:
            positive = amp[amp > 0]
            floor = positive.min() if positive.size else 1.0
            ax.semilogy(self.freq_hz, np.maximum(amp, floor), lw=0.8)
        else:
            ax.plot(self.freq_hz, amp, lw=0.8)
        if peaks:
            ax.plot([p.freq_hz for p in peaks], [p.amplitude for p in peaks], "rv", ms=5)
        ax.set_xlabel("frequency [Hz]")
        if signal:
            from .units import unit

            u = unit(signal)
            ax.set_ylabel(f"amplitude of {signal}" + (f" [{u}]" if u else ""))
        else:
            ax.set_ylabel("amplitude")
        ax.set_title(f"amplitude spectrum{' of ' + signal if signal else ''} "
                     f"({self.window}, n = {self.n_samples})")
        ax.grid(True, which="both", alpha=0.3)
        if path is not None:
            save_figure(fig, path, dpi=120, bbox_inches="tight")
        return ax


class Peak(NamedTuple):
    """A spectral peak: interpolated frequency [Hz] and amplitude."""

    freq_hz: float
    amplitude: float


def amplitude_spectrum(
    signal: np.ndarray,
    dt: float,
    *,
    discard: float = 0.0,
    window: WindowSpec = "hann",
    detrend: str | None = "mean",
    pad_to: int | None = None,
) -> Spectrum:
    """One-sided amplitude spectrum of a uniformly sampled real signal.

    Parameters
    ----------
    signal : array_like, shape (n,)
        Samples ``x(k·dt)``.
    dt : float
        Sampling interval [s], > 0.
    discard : float
        Seconds of transient to drop from the start (samples with ``k·dt < discard``).
    window : str or tuple
        Window name for :func:`scipy.signal.get_window` (``"hann"``, ``"rect"``,
        ``"flattop"``, ``"blackman"``, ``("kaiser", 8.0)``…). Use ``"flattop"`` for accurate
        amplitudes, ``"hann"`` for a compromise, ``"rect"`` for Parseval and resolution.
    detrend : {"mean", "linear", None}
        Remove the mean or a least-squares line before windowing.
    pad_to : int, optional
        Zero-pad to this FFT length (≥ the number of samples kept).

    Returns
    -------
    Spectrum
        ``amplitude[k] = c_k·|Σ w_j x_j e^{-2πi jk/n_fft}| / Σ w_j`` with ``c_k = 2`` except at
        DC (and Nyquist for even ``n_fft``), where ``c_k = 1``.
    """
    x = np.asarray(signal, dtype=float)
    if x.ndim != 1:
        raise InputError(f"signal must be one-dimensional, got shape {x.shape}")
    if not (np.isfinite(dt) and dt > 0):
        raise InputError(f"dt must be a positive finite number, got {dt!r}")
    if not (np.isfinite(discard) and discard >= 0):
        raise InputError(f"discard must be a non-negative number of seconds, got {discard!r}")
    n0 = int(np.ceil(discard / dt - 1e-9))
    x = x[n0:]
    n = x.size
    if n < 8:
        raise InputError(
            f"only {n} samples left after discarding {discard} s; at least 8 are needed"
        )
    if not np.all(np.isfinite(x)):
        raise InputError("signal contains non-finite values")
    if detrend == "mean":
        x = x - x.mean()
    elif detrend == "linear":
        x = scipy.signal.detrend(x, type="linear")
    elif detrend is not None:
        raise InputError(f"detrend must be 'mean', 'linear' or None, not {detrend!r}")
    window = _normalise_window(window)
    w = _window_array(window, n)
    n_fft = n if pad_to is None else int(pad_to)
    if n_fft < n:
        raise InputError(f"pad_to={pad_to} is shorter than the {n} samples analysed")
    spec = np.abs(np.fft.rfft(w * x, n_fft)) / w.sum()
    spec[1:] *= 2.0
    if n_fft % 2 == 0:
        spec[-1] /= 2.0
    freq = np.fft.rfftfreq(n_fft, dt)
    return Spectrum(
        freq_hz=freq, amplitude=spec, dt=float(dt), window=window, n_samples=n, n_fft=n_fft
    )


def _noise_floor(amp: np.ndarray, block: int) -> np.ndarray:
    """Running median level: medians of blocks, interpolated (geometrically) between them."""
    nb = amp.size
    if nb <= 2 * block:
        return np.full(nb, np.median(amp))
    edges = np.linspace(0, nb, nb // block + 1).astype(int)
    centres = 0.5 * (edges[:-1] + edges[1:])
    meds = np.array([np.median(amp[a:b]) for a, b in zip(edges[:-1], edges[1:], strict=True)])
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
