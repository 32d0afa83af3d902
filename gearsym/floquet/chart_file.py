"""The ``.npz`` file of a (partial) stability chart: atomic write, read, resume check."""

from __future__ import annotations

import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError

_CHART_FORMAT = "gearsym-stability-chart-1"


def _write_chart(path: Path, key: str, xs: np.ndarray, ys: np.ndarray, rho: np.ndarray,
                 done: np.ndarray, failed: np.ndarray, tol: float, x_label: str,
                 y_label: str, reasons: np.ndarray | None = None) -> None:
    """Write a (partial) chart atomically: a temporary file in the same folder, renamed."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as fh:
            np.savez(fh, format=np.array(_CHART_FORMAT), key=np.array(key),
                     x_values=xs, y_values=ys, spectral_radius=rho, done=done, failed=failed,
                     tol=np.array(float(tol)), x_label=np.array(x_label),
                     y_label=np.array(y_label),
                     reasons=np.asarray(reasons if reasons is not None
                                        else np.full(rho.shape, ""), dtype=str))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _read_chart(path: Path) -> dict[str, Any]:
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        why = "pickled objects" if "pickled" in str(err) else " ".join(str(err).split())
        raise InputError(f"{path} is not a readable stability chart ({why})") from None
    if str(data.get("format", "")) != _CHART_FORMAT:
        raise InputError(f"{path} is not a gearsym stability chart")
    return data


def _resume_chart(path: Path, key: str, shape: tuple[int, int]
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    data = _read_chart(path)
    if str(data["key"]) != key or data["spectral_radius"].shape != shape:
        raise InputError(f"{path} holds a different chart (grid, model, parameters or settings); "
                         "remove it or choose another file to start afresh")
    return (data["spectral_radius"].astype(float), data["done"].astype(bool),
            data["failed"].astype(bool), reasons_of(data, shape))


def reasons_of(data: dict[str, Any], shape: tuple[int, ...]) -> np.ndarray:
    """Why each failed point failed ("" for the others; files without the field: "")."""
    r = data.get("reasons")
    out = np.full(shape, "", dtype=object)
    if r is not None and r.shape == shape:
        out[...] = r.astype(str)
    return out
