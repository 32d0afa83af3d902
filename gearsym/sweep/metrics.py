"""Metrics of one sweep point, computed on the record after a transient ``discard`` [s].

Per point (a member of an ensemble run, see :func:`gearsym.simulate_ensemble`):

* ``rms_<s>`` and ``p2p_<s>`` for ``s`` in θ̇1, θ̇4 and the mesh force: the root mean square
  ``sqrt(mean(s²))`` (not about the mean: a steady speed counts) and the peak-to-peak range
  ``max(s) − min(s)`` of the stored samples with ``t >= t0 + discard``;
* ``peak_freq_hz`` and ``peak_amplitude`` (dimension ``peak``, strongest first): the ``k``
  strongest distinct peaks of the amplitude spectrum of one signal
  (:func:`gearsym.spectra.find_peaks` on :meth:`Run.spectrum`), NaN where fewer were found;
* the contact statistics of :meth:`Run.contact`: ``fraction_drive``, ``fraction_gap``,
  ``fraction_back``, ``impacts_drive``, ``impacts_back``, ``separations_drive``,
  ``separations_back`` and the Kahraman–Singh ``regime``;
* ``status`` (steps completed), ``failed`` and ``message``.

A point whose state became non-finite (``status < n_steps``), or whose metrics cannot be
computed, is *failed*: its metrics are NaN (``regime`` empty) and ``message`` says why. An
ensemble member has only its stored samples, so the contact statistics see every
``every``-th step: use ``every=1`` to count every impact.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import GearsymError, InputError

__all__ = ["CONTACT_METRICS", "METRIC_SIGNALS", "MetricSpec", "ensemble_metrics",
           "scalar_metric_names"]

#: signals whose RMS and peak-to-peak are metrics
METRIC_SIGNALS = ("theta1_dot", "theta4_dot", "mesh_force")
#: contact statistics kept (attributes of :class:`gearsym.contact.ContactStats`)
CONTACT_METRICS = ("fraction_drive", "fraction_gap", "fraction_back", "impacts_drive",
                   "impacts_back", "separations_drive", "separations_back")


@dataclass(frozen=True)
class MetricSpec:
    """What to measure at each point.

    Attributes
    ----------
    discard : float
        Transient [s] dropped from the start of every record.
    peak_signal : str
        Signal whose spectral peaks are reported (a state or model output).
    n_peaks : int
        Number of peaks kept (strongest first).
    """

    discard: float = 0.0
    peak_signal: str = "theta4_dot"
    n_peaks: int = 3

    def to_dict(self) -> dict[str, Any]:
        return {"discard": self.discard, "peak_signal": self.peak_signal,
                "n_peaks": self.n_peaks}


def scalar_metric_names() -> tuple[str, ...]:
    """Names of the float metrics with one value per point (peaks and regime excluded)."""
    sig = tuple(f"{kind}_{s}" for s in METRIC_SIGNALS for kind in ("rms", "p2p"))
    return sig + CONTACT_METRICS


def check_spec(spec: MetricSpec, signal_names: Sequence[str], t_span: float,
               sample_dt: float) -> None:
    """Refuse a spec that cannot work on records of ``t_span`` seconds sampled every
    ``sample_dt`` (InputError, every problem listed)."""
    problems = []
    if not (np.isfinite(spec.discard) and spec.discard >= 0):
        problems.append(f"--discard {spec.discard!r} must be a non-negative time")
    elif t_span - spec.discard < 8 * sample_dt:
        problems.append(f"--discard {spec.discard:g} s leaves fewer than 8 samples of the "
                        f"{t_span:g} s record (sampled every {sample_dt:g} s)")
    if spec.peak_signal not in signal_names:
        problems.append(f"unknown --peak-signal {spec.peak_signal!r} "
                        f"(known: {', '.join(signal_names)})")
    if isinstance(spec.n_peaks, bool) or not isinstance(spec.n_peaks, int) or spec.n_peaks < 0:
        problems.append(f"--peaks {spec.n_peaks!r} must be a whole number >= 0")
    if problems:
        raise InputError("; ".join(problems))


def _empty(n: int, k: int) -> dict[str, np.ndarray]:
    out = {name: np.full(n, np.nan) for name in scalar_metric_names()}
    out["peak_freq_hz"] = np.full((n, k), np.nan)
    out["peak_amplitude"] = np.full((n, k), np.nan)
    out["regime"] = np.array([""] * n, dtype=object)
    out["message"] = np.array([""] * n, dtype=object)
    out["failed"] = np.zeros(n, dtype=bool)
    out["status"] = np.zeros(n, dtype=np.int64)
    return out


def ensemble_metrics(ens: Any, spec: MetricSpec) -> dict[str, np.ndarray]:
    """The metrics of every member of an :class:`~gearsym.run.EnsembleRun`.

    Returns
    -------
    dict of ndarray
        One array per metric, first axis the member; ``peak_*`` have a second axis of length
        ``spec.n_peaks``; ``regime`` and ``message`` are object arrays of str.
    """
    n = ens.x.shape[0]
    out = _empty(n, spec.n_peaks)
    n_steps = int(ens.stats["n_steps"])
    out["status"][:] = ens.status
    for i in range(n):
        if ens.status[i] < n_steps:
            step = int(ens.status[i]) + 1
            out["failed"][i] = True
            out["message"][i] = (
                f"diverged: the state became non-finite at step {step} "
                f"(t = {float(ens.t[0]) + step * ens.dt:.6g} s); fixed-step RK4 is unstable "
                "when dt times the fastest natural angular frequency exceeds 2.8")
            continue
        try:
            _member(ens.member(i), spec, out, i)
        except (GearsymError, ValueError, FloatingPointError) as err:
            for arr in out.values():
                if arr.dtype.kind == "f":
                    arr[i] = np.nan
            out["regime"][i] = ""
            out["failed"][i] = True
            out["message"][i] = "metrics failed: " + " ".join(str(err).split())
    return out


def _member(run: Any, spec: MetricSpec, out: dict[str, np.ndarray], i: int) -> None:
    keep = run.t >= run.t[0] + spec.discard
    for s in METRIC_SIGNALS:
        y = run.signal(s)[keep]
        out[f"rms_{s}"][i] = np.sqrt(np.mean(np.square(y)))
        out[f"p2p_{s}"][i] = np.max(y) - np.min(y)
    if spec.n_peaks:
        from ..spectra import find_peaks

        peaks = find_peaks(run.spectrum(spec.peak_signal, discard=spec.discard),
                           max_peaks=spec.n_peaks)
        peaks = sorted(peaks, key=lambda p: -p.amplitude)
        for j, p in enumerate(peaks):
            out["peak_freq_hz"][i, j] = p.freq_hz
            out["peak_amplitude"][i, j] = p.amplitude
    c = run.contact(discard=spec.discard)
    for name in CONTACT_METRICS:
        out[name][i] = float(getattr(c, name))
    out["regime"][i] = c.regime
