"""Figures of the reproduction: every axis with its unit, the run's settings in the title.

Spectra are drawn on log-log axes from two resolution bins to the Nyquist frequency of the
output grid (where the sampled band ends; :func:`gearsym.reproduce.studies.band_check`
measures that it is free of aliasing and draws the spectra up to the mesh mode). Peak markers
sit on the peaks that :meth:`Runner.peaks` counts (above the measured floor, side lobes
excluded); the floor itself — the same spectrum of the run without excitations — is drawn in
grey. Bar charts whose bars span decades have a log axis.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..fileio import save_figure
from ..params import Params, load_params
from ..simulation import simulate
from ..spectra import amplitude_spectrum, find_peaks
from ..units import unit
from .runner import Runner
from .settings import ROTATING, VARIANTS

SYMBOL = {"theta1_dot": "θ̇1 (turbine speed)", "theta4_dot": "θ̇4 (generator speed)"}


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _light_log(ax: Any, top: float, decades: float = 12.0) -> None:
    """Few major ticks, no minor ones, ``decades`` below ``top``: log axes stay cheap."""
    from matplotlib.ticker import LogLocator, NullLocator

    for axis in (ax.xaxis, ax.yaxis):
        if axis.get_scale() == "log":
            axis.set_major_locator(LogLocator(numticks=5))
            axis.set_minor_locator(NullLocator())
    if top > 0:
        ax.set_ylim(top * 10.0 ** -decades, top * 3)


def _layout(fig: Any, height_in: float, top_in: float = 0.9) -> None:
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.5 / height_in,
                        top=1 - top_in / height_in, hspace=0.75, wspace=0.3)


def run_options(r: Runner) -> str:
    """The switches and options of the runs, for titles."""
    m = r.models["gear4-paper"]
    sw = ", ".join(f"{s}={m.switch_info[i]['default']:g}" for i, s in enumerate(m.switch_names))
    opts = ", ".join(f"{k}={v}" for k, v in sorted(r.models["gear4"].options.items()))
    k = max(r.s.substeps(v) for v in ROTATING)
    return (f"RK4 dt={r.s.dt:g} s ({'/'.join(ROTATING)}: dt/{k}), sampled every "
            f"{r.s.dt_out:g} s, t=0-{r.s.t_end:g} s, transient {r.s.discard:g} s, "
            f"{r.s.window} window\noptions: {opts}; gear4-paper switches: {sw}")


def _spectrum_axes(ax: Any, r: Runner, v: str, params: Params, signal: str) -> int:
    ch = r.s.choices()[0]
    spec = r.spectrum(v, params, signal, ch)
    floor = r.quiet_spectrum(v, params, signal, ch)
    peaks = r.peaks(v, params, signal, ch)
    lo = 2 * spec.resolution_hz
    sel = spec.freq_hz >= lo
    tiny = np.finfo(float).tiny
    ax.loglog(floor.freq_hz[sel], np.maximum(floor.amplitude[sel], tiny), color="0.6", lw=0.6,
              label="no excitation (floor)")
    ax.loglog(spec.freq_hz[sel], np.maximum(spec.amplitude[sel], tiny), lw=0.7, label="run")
    top = float(spec.amplitude[sel].max())
    ax.axhline(ch.rel_height * float(spec.amplitude.max()), color="r", ls=":", lw=0.6,
               label=f"peak threshold ({ch.rel_height:g} of the largest line)")
    if peaks:
        ax.loglog([p.freq_hz for p in peaks], [p.amplitude for p in peaks], "rv", ms=4,
                  label="counted peaks (also 10x above the floor)")
    ax.set_xlim(lo, r.s.nyquist_hz)
    _light_log(ax, max(top, float(floor.amplitude[sel].max())))
    ax.set_xlabel(f"frequency [Hz] (band ends at Nyquist {r.s.nyquist_hz:g} Hz)", fontsize=7)
    ax.set_ylabel(f"amplitude [{unit(signal)}]", fontsize=7)
    return len(peaks)


def study_figure(r: Runner, cases: list[tuple[str, str]], signal: str, title: str,
                 path: Path, time_series: bool = True) -> Path:
    """Each case (rows) on each model (columns): time series and spectrum of ``signal``."""
    plt = _plt()
    fig = build_study_figure(r, cases, signal, title, time_series)
    save_figure(fig, path, dpi=100)
    plt.close(fig)
    return path


def build_study_figure(r: Runner, cases: list[tuple[str, str]], signal: str, title: str,
                       time_series: bool = True) -> Any:
    """The figure of :func:`study_figure`, not saved (a matplotlib Figure)."""
    plt = _plt()
    per = 2 if time_series else 1
    rows = len(cases) * per
    fig, axes = plt.subplots(rows, len(VARIANTS), figsize=(15, 2.4 * rows + 1.0),
                             squeeze=False)
    for j, v in enumerate(VARIANTS):
        for i, (label, name) in enumerate(cases):
            params = load_params(name)
            row = i * per
            if time_series:
                rec = r.record(v, params)
                ax = axes[row, j]
                ax.plot(rec.t, rec.signals[signal], lw=0.5)
                ax.set_title(f"{v}: {label}", fontsize=8)
                ax.set_xlabel("t [s]", fontsize=7)
                ax.set_ylabel(f"{signal} [{unit(signal)}]", fontsize=7)
                row += 1
            ax = axes[row, j]
            n = _spectrum_axes(ax, r, v, params, signal)
            ax.set_title(f"{v}: {label} — {n} peaks", fontsize=8)
            if i == 0 and j == 0:
                ax.legend(fontsize=6, loc="lower left")
    fig.suptitle(f"{title}: {SYMBOL[signal]}\n{run_options(r)}", fontsize=8)
    _layout(fig, 2.4 * rows + 1.0)
    return fig


def excitations_figure(r: Runner, path3: Path, path4: Path) -> list[Path]:
    """Figs. 3 and 4: the mesh stiffness and the turbine torque with their spectra."""
    plt = _plt()
    run = simulate(r.models["gear4"], load_params("table1"), t_end=r.s.t_end, dt=r.s.dt,
                   every=r.s.every)
    out = []
    for name, label, path in (("K_m", "mesh stiffness K_m(t) (eq. 1)", path3),
                              ("T_t", "turbine torque T_t(t) (eq. 3)", path4)):
        y = run.signal(name)
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3.2))
        sel = run.t <= 40.0
        a1.plot(run.t[sel], y[sel], lw=0.8)
        a1.set_xlabel("t [s]")
        a1.set_ylabel(f"{name} [{unit(name)}]")
        a1.set_title(label, fontsize=9)
        spec = amplitude_spectrum(y, r.s.dt_out, window="flattop")
        peaks = find_peaks(spec)
        a2.semilogy(spec.freq_hz, np.maximum(spec.amplitude, np.finfo(float).tiny), lw=0.8)
        a2.semilogy([p.freq_hz for p in peaks], [p.amplitude for p in peaks], "rv", ms=5)
        _light_log(a2, float(spec.amplitude.max()))
        a2.set_ylabel(f"amplitude of {name} [{unit(name)}]")
        a2.set_xlim(0, r.s.nyquist_hz)
        a2.set_xlabel(f"frequency [Hz] (band ends at Nyquist {r.s.nyquist_hz:g} Hz)")
        a2.set_title("spectrum (flattop window)", fontsize=9)
        fig.suptitle(f"gear4, Table 1; sampled every {r.s.dt_out:g} s", fontsize=8)
        fig.tight_layout()
        save_figure(fig, path, dpi=100)
        plt.close(fig)
        out.append(path)
    return out


def speeds_figure(r: Runner, path: Path) -> Path:
    """Turbine and generator speed of every model (Table 1): which ones rotate."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(VARIANTS), figsize=(15, 3.2), squeeze=False)
    p = load_params("table1")
    for j, v in enumerate(VARIANTS):
        rec = r.record(v, p)
        ax = axes[0, j]
        for s in ("theta1_dot", "theta4_dot"):
            ax.plot(rec.t, rec.signals[s], lw=0.6, label=s)
        ax.set_title(f"{v}{' (rotates)' if v in ROTATING else ' (tied to ground)'}",
                     fontsize=8)
        ax.set_xlabel("t [s]", fontsize=7)
        ax.set_ylabel("speed [rad/s]", fontsize=7)
        ax.legend(fontsize=6)
    fig.suptitle(f"Table 1: turbine and generator speed\n{run_options(r)}", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
    plt.close(fig)
    return path


def band_figure(r: Runner, bands: dict[str, dict[str, Any]], path: Path) -> Path:
    """theta4_dot sampled at every integration step: the spectrum up to the mesh mode."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(VARIANTS), figsize=(15, 3.4), squeeze=False)
    for j, v in enumerate(VARIANTS):
        b = bands[v]
        spec = b["spectrum"]
        ax = axes[0, j]
        sel = spec.freq_hz >= 2 * spec.resolution_hz
        ax.loglog(spec.freq_hz[sel], np.maximum(spec.amplitude[sel], np.finfo(float).tiny),
                  lw=0.6)
        ax.axvline(r.s.nyquist_hz, color="k", ls="--", lw=0.8, label="output-grid Nyquist")
        ax.axvline(b["highest_mode_hz"], color="g", ls=":", lw=1.0,
                   label=f"highest mode {b['highest_mode_hz']:.1f} Hz")
        if b["strongest_line_above_grid_hz"] is not None:
            ax.loglog([b["strongest_line_above_grid_hz"]], [b["its_amplitude"]], "rv", ms=5,
                      label=f"strongest line {b['strongest_line_above_grid_hz']:.1f} Hz")
        ax.set_xlim(2 * spec.resolution_hz, b["nyquist_step_hz"])
        _light_log(ax, float(spec.amplitude[sel].max()), decades=18.0)
        ax.set_xlabel("frequency [Hz]", fontsize=7)
        ax.set_ylabel("amplitude of theta4_dot [rad/s]", fontsize=7)
        ax.set_title(f"{v}: h = {b['step_s']:g} s, "
                     f"{'aliasing-free' if b['aliasing_free'] else 'ALIASING'} below "
                     f"{r.s.nyquist_hz:g} Hz", fontsize=8)
        ax.legend(fontsize=6)
    fig.suptitle(f"Table 1, theta4_dot sampled at every step (up to the step's Nyquist "
                 f"frequency)\n{run_options(r)}", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
    plt.close(fig)
    return path


def bar_figure(path: Path, title: str, data: dict[str, dict[str, float]], ylabel: str,
               floor: dict[str, float] | None = None) -> Path:
    """Grouped bars (series = keys of ``data``); log axis if the bars span > 1 decade."""
    plt = _plt()
    keys = list(next(iter(data.values())).keys())
    fig, ax = plt.subplots(figsize=(10, 3.8))
    w = 0.8 / len(data)
    vals = [x for d in data.values() for x in d.values() if x > 0]
    for i, (series, d) in enumerate(data.items()):
        bars = ax.bar(np.arange(len(keys)) + i * w, [d[k] for k in keys], w, label=series)
        if floor and series in floor:
            ax.hlines(floor[series], -0.4, len(keys), colors=bars[0].get_facecolor(),
                      linestyles=":", lw=1)
    if vals and max(vals) / min(vals) > 10:
        ax.set_yscale("log")
    ax.set_xticks(np.arange(len(keys)) + 0.4 - w / 2)
    ax.set_xticklabels(keys, rotation=12, fontsize=8)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    save_figure(fig, path, dpi=100)
    plt.close(fig)
    return path
