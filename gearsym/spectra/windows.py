"""Windows of the amplitude spectra: names, arrays, leakage kernels and properties."""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.signal

from ..errors import InputError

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
