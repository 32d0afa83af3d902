"""Plots of a sweep: a metric against one parameter, or a map over two.

``regime`` is categorical: its map has one colour per Kahraman–Singh regime (and one for the
failed points) with a legend; the other metrics get a continuous colour bar. ``peak_freq_hz``
and ``peak_amplitude`` plot the strongest peak. Axes of log-spaced grids are logarithmic.
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from ..errors import InputError
from .design import SweepDesign

__all__ = ["REGIMES", "plot_sweep", "plottable"]

#: the regimes in a fixed order (the colours do not change from one sweep to the next)
REGIMES = ("no impact", "single-sided impacts", "double-sided impacts", "never in contact",
           "failed")
_COLOURS = ("#4c72b0", "#dd8452", "#c44e52", "#8c8c8c", "#000000")


def plottable(design: SweepDesign, metric: str | None) -> None:
    """Refuse, before a sweep runs, a plot that :func:`plot_sweep` could not draw."""
    from .metrics import scalar_metric_names

    known = scalar_metric_names() + ("peak_freq_hz", "peak_amplitude", "regime", "failed")
    problems = []
    if metric is not None and metric not in known:
        problems.append(f"unknown --plot-metric {metric!r} (known: {', '.join(known)})")
    if len(design.axes) > 2:
        problems.append(f"--plot shows one or two swept parameters, not {len(design.axes)}")
    if problems:
        raise InputError("; ".join(problems))


def _values(ds: Any, metric: str, dims: tuple[str, ...]) -> tuple[np.ndarray, str]:
    if metric not in ds.data_vars:
        known = ", ".join(n for n in ds.data_vars if n not in ("message", "status"))
        raise InputError(f"unknown metric {metric!r} to plot (known: {known})")
    var = ds[metric]
    if "peak" in var.dims:
        var = var.isel(peak=0)
    var = var.transpose(*dims)
    if metric == "regime":
        reg = np.where(ds["failed"].transpose(*dims).values, "failed", var.values.astype(str))
        return np.vectorize(REGIMES.index, otypes=[float])(reg), "regime"
    if var.dtype.kind not in "fiub":
        raise InputError(f"metric {metric!r} is not numeric and cannot be plotted")
    units = var.attrs.get("units", "")
    return var.values.astype(float), metric + (f" [{units}]" if units else "")


def _label(ds: Any, name: str) -> str:
    units = ds[name].attrs.get("units", "")
    return name + (f" [{units}]" if units else "")


def plot_sweep(ds: Any, metric: str | None = None,
               path: str | os.PathLike[str] | None = None) -> Any:
    """Plot ``metric`` (default ``regime`` over two parameters, ``rms_theta4_dot`` over one).

    Returns the matplotlib Figure (saved to ``path`` if given).

    Raises
    ------
    InputError
        An unknown or non-numeric metric, or a sweep over more than two parameters.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    design = SweepDesign.from_dict(json.loads(ds.attrs["definition"]))
    if design.kind == "grid":   # the dimensions left (a selection may have dropped some)
        names = tuple(d for d in ds["failed"].dims if d != "peak")
        log = tuple(ds[d].attrs.get("spacing") == "log" for d in names)
    else:
        names, log = design.names, tuple(a.log for a in design.axes)
    if len(names) not in (1, 2):
        raise InputError(f"a plot shows one or two swept parameters, this sweep has "
                         f"{len(names)} ({', '.join(names)}): select some with .sel/.isel")
    metric = metric or ("regime" if len(names) == 2 else "rms_theta4_dot")
    z, zlabel = _values(ds, metric, names if design.kind == "grid" else ("point",))
    categorical = metric == "regime"
    cmap = ListedColormap(_COLOURS) if categorical else plt.get_cmap("viridis")
    norm = BoundaryNorm(np.arange(len(REGIMES) + 1) - 0.5, len(REGIMES)) if categorical \
        else None
    fig, ax = plt.subplots(figsize=(7, 4.5))
    if len(names) == 1:
        x = ds[names[0]].values
        order = np.argsort(x, kind="stable")
        if categorical:
            ax.scatter(x, z, c=z, cmap=cmap, norm=norm, s=25)
            ax.set_yticks(range(len(REGIMES)), REGIMES)
        else:
            ax.plot(x[order], z[order], "o-", ms=3, lw=1)
            ax.set_ylabel(zlabel)
        ax.set_xlabel(_label(ds, names[0]))
        if log[0]:
            ax.set_xscale("log")
        ax.grid(alpha=0.3)
    else:
        xa, ya = names
        if design.kind == "grid":
            # rows: first parameter on the y axis, columns: the second on the x axis
            im = ax.pcolormesh(ds[ya].values, ds[xa].values, z, cmap=cmap, norm=norm,
                               shading="nearest")
        else:
            im = ax.scatter(ds[ya].values, ds[xa].values, c=z, cmap=cmap, norm=norm, s=25)
        ax.set_xlabel(_label(ds, ya))
        ax.set_ylabel(_label(ds, xa))
        if log[1]:
            ax.set_xscale("log")
        if log[0]:
            ax.set_yscale("log")
        if categorical:
            present = sorted({int(v) for v in z.ravel()})
            ax.legend(handles=[Patch(color=_COLOURS[k], label=REGIMES[k]) for k in present],
                      loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
        else:
            fig.colorbar(im, ax=ax, label=zlabel)
    ax.set_title(f"{ds.attrs.get('model', '')}: {metric}")
    fig.tight_layout()
    if path is not None:
        from ..fileio import save_figure

        save_figure(fig, path, dpi=120)
        plt.close(fig)
    return fig
