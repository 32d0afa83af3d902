"""Parameter sweeps of the gearsym models on Dask, with checkpoint and resume.

>>> from gearsym.sweep import grid_design, load_sweep, run_sweep
>>> design = grid_design(["beta=0.1:0.8:8", "T_1=10:80:8"])
>>> res = run_sweep(design, model="gear4", params="table1", t_end=20.0, dt=1e-3,
...                 every=10, discard=10.0, out="plane.nc")            # doctest: +SKIP
>>> load_sweep("plane.nc")["regime"]                                   # doctest: +SKIP

Modules: :mod:`~gearsym.sweep.design` (grids and samples), :mod:`~gearsym.sweep.metrics`
(what is measured at each point; on request :mod:`~gearsym.sweep.dynamics`, the Lyapunov
exponent and the response class, :mod:`~gearsym.sweep.loads`, damage-equivalent loads, and
:mod:`~gearsym.sweep.twin`, grazing sensitivity), :mod:`~gearsym.sweep.engine` (chunks on Dask or serially),
:mod:`~gearsym.sweep.checkpoint` (one atomic file per finished chunk),
:mod:`~gearsym.sweep.result` (the xarray Dataset, netCDF/Zarr, the tidy table) and
:mod:`~gearsym.sweep.plot`.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "Axis": "design", "SweepDesign": "design", "grid_design": "design",
    "sample_design": "design", "check_design": "design",
    "MetricSpec": "metrics",
    "run_sweep": "engine", "SweepOutcome": "engine",
    "load_sweep": "result", "save_dataset": "result", "to_table": "result",
    "plot_sweep": "plot", "sweep_plots": "plot",
}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    mod = _LAZY.get(name)
    if mod is None:
        raise AttributeError(f"module 'gearsym.sweep' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{mod}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return __all__
