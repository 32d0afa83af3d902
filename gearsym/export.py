"""Tabular files and data frames of a simulated run: CSV with a JSON sidecar, Parquet, pandas.

CSV (``run.csv``): one header row ``t,<states>,<outputs>`` and one row per sample, every value
printed with ``repr`` (round-trips exactly), nothing else — ``pandas.read_csv("run.csv")``
reads it without options. The metadata (model, parameter set with provenance, method, step,
statistics, the unit of every column) is the JSON sidecar ``run.csv.json``. :func:`read_csv`
also reads the CSV of earlier gearsym versions (a ``# gearsym run {json}`` first line).

Parquet (``run.parquet``, needs pandas and pyarrow): the data frame of :func:`to_dataframe`
with the same metadata in the file's key-value metadata (``gearsym``).

Data frames (pandas): index ``t`` [s], columns the states and the chosen outputs; units in
``df.attrs["units"]`` (column → unit), the metadata in ``df.attrs["gearsym"]``.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import InputError
from .fileio import atomic_write

if TYPE_CHECKING:  # pragma: no cover
    import pandas

    from .run import Run

__all__ = ["SIDECAR_SUFFIX", "read_csv", "read_parquet", "sidecar", "to_dataframe",
           "write_csv", "write_parquet"]

#: the JSON sidecar of ``FILE.csv`` is ``FILE.csv.json``
SIDECAR_SUFFIX = ".json"
_OLD_HEADER = "# gearsym run "
_PARQUET_KEY = b"gearsym"


def sidecar(path: str | Path) -> Path:
    """The metadata file of a CSV run: ``FILE.csv`` → ``FILE.csv.json``."""
    path = Path(path)
    return path.with_name(path.name + SIDECAR_SUFFIX)


def _columns(run: Run, outputs: Sequence[str]) -> list[str]:
    outputs = list(dict.fromkeys(outputs))
    known = run.signal_names
    bad = [o for o in outputs if o not in known or o in run.state_names]
    if bad:
        raise InputError(f"unknown output(s) {', '.join(bad)} (outputs: "
                         f"{', '.join(n for n in known if n not in run.state_names)}; the "
                         "states are always written)")
    return outputs


def _input_columns(run: Run, outs: list[str]) -> list[str]:
    """The inputs a driven run saw (``run.w``), written so that they read back."""
    if getattr(run, "w", None) is None:
        return []
    return [n for n in run.model.input_names if n not in outs]


def _table(run: Run, outputs: Sequence[str]) -> tuple[list[str], np.ndarray]:
    outs = _columns(run, outputs)
    outs += _input_columns(run, outs)
    cols = [run.t[:, None], run.x] + [np.asarray(run.signal(o), dtype=float)[:, None]
                                      for o in outs]
    return ["t", *run.state_names, *outs], np.hstack(cols)


def _meta(run: Run, names: Sequence[str]) -> dict[str, Any]:
    from .units import unit

    meta = run.file_meta()
    meta["columns"] = list(names)
    meta["units"] = {n: ("s" if n == "t" else unit(n)) for n in names}
    if getattr(run, "w", None) is not None:
        meta["input_columns"] = list(run.model.input_names)  # the columns that hold run.w
    return meta


def _w(meta: dict[str, Any], names: Sequence[str], data: np.ndarray) -> np.ndarray | None:
    cols = meta.get("input_columns")
    if not cols:
        return None
    missing = [c for c in cols if c not in names]
    if missing:
        raise InputError(f"the input column(s) {', '.join(missing)} of the metadata are missing")
    return data[:, [list(names).index(c) for c in cols]]


def write_csv(run: Run, path: str | Path, outputs: Sequence[str] = ()) -> Path:
    """Write ``run`` as a plain CSV and its JSON sidecar (both atomically).

    Parameters
    ----------
    run
        the run.
    path
        ``FILE.csv``; the sidecar is ``FILE.csv.json``.
    outputs
        signals written after the states (``u``, ``mesh_force``, ``T_t``, ``lambda2``,
        ``contact``, …: :attr:`Run.signal_names`); a driven run also gets the inputs it saw
        (``run.w``), so that they read back.
    """
    path = Path(path)
    names, data = _table(run, outputs)
    meta = _meta(run, names)
    with atomic_write(sidecar(path)) as tmp:
        tmp.write_text(json.dumps(meta, indent=1) + "\n")
    with atomic_write(path) as tmp, open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(names)
        for row in data:
            w.writerow([repr(float(v)) for v in row])
    return path


def read_csv(path: Path) -> tuple[dict[str, Any], np.ndarray, np.ndarray, np.ndarray | None]:
    """``(meta, t, x, w)`` of a CSV run: the plain CSV with its sidecar, or the commented CSV of
    earlier versions. Output columns are not read back (they are recomputed from the states);
    ``w`` is the inputs a driven run saw (None otherwise).
    """
    side = sidecar(path)
    with open(path, newline="") as fh:
        first = fh.readline()
        if first.startswith(_OLD_HEADER):
            meta = json.loads(first[len(_OLD_HEADER):])
            data = np.loadtxt(fh, delimiter=",", skiprows=1, ndmin=2)
            return meta, data[:, 0], data[:, 1:], None
        if not side.is_file():
            raise InputError(f"{path} is not a gearsym run file (no metadata file {side.name} "
                             "next to it)")
        meta = json.loads(side.read_text())
        header = next(csv.reader([first]))
        nx = len(meta["state_names"])
        if header[: nx + 1] != ["t", *meta["state_names"]]:
            raise InputError(f"{path}: the columns {header[: nx + 1]} are not t and the states "
                             f"of its metadata file")
        data = np.loadtxt(fh, delimiter=",", ndmin=2)
    return meta, data[:, 0], data[:, 1: nx + 1], _w(meta, header, data)


def to_dataframe(run: Run, outputs: Sequence[str] = (), inputs: bool = False
                 ) -> pandas.DataFrame:
    """The run as a :class:`pandas.DataFrame` (``pip install 'gearsym[pandas]'``).

    Parameters
    ----------
    outputs
        signals added as columns after the states (see :func:`write_csv`).
    inputs
        also add the model's input signals (``T_t``, ``T_m``; with the aerodynamic turbine
        ``T_t`` is the aerodynamic torque) if not among ``outputs``.

    Returns
    -------
    DataFrame
        index ``t`` [s]; ``df.attrs["units"]`` maps each column to its unit and
        ``df.attrs["gearsym"]`` holds the run's metadata (model, parameters, method, …).
    """
    try:
        import pandas as pd
    except ImportError as err:
        raise ImportError("to_dataframe() needs pandas: pip install 'gearsym[pandas]'") from err
    outs = list(outputs)
    if inputs:
        outs += [w for w in ("T_t", "T_m") if w in run.signal_names and w not in outs]
    names, data = _table(run, outs)
    df = pd.DataFrame(data[:, 1:], columns=names[1:],
                      index=pd.Index(data[:, 0], name="t"))
    meta = _meta(run, names)
    df.attrs["units"] = meta["units"]
    df.attrs["gearsym"] = meta
    return df


def write_parquet(run: Run, path: str | Path, outputs: Sequence[str] = ()) -> Path:
    """Write ``run`` as Parquet (needs pandas and pyarrow), the metadata in the file."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as err:
        raise InputError("writing .parquet needs pyarrow: pip install 'gearsym[parquet]'"
                         ) from err
    df = to_dataframe(run, outputs)
    table = pa.Table.from_pandas(df.reset_index(), preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[_PARQUET_KEY] = json.dumps(df.attrs["gearsym"]).encode()
    table = table.replace_schema_metadata(meta)
    path = Path(path)
    with atomic_write(path) as tmp:
        pq.write_table(table, tmp)
    return path


def read_parquet(path: Path) -> tuple[dict[str, Any], np.ndarray, np.ndarray, np.ndarray | None]:
    """``(meta, t, x, w)`` of a Parquet run written by :func:`write_parquet`."""
    try:
        import pyarrow.parquet as pq
    except ImportError as err:
        raise InputError("reading .parquet needs pyarrow: pip install 'gearsym[parquet]'"
                         ) from err
    table = pq.read_table(path)
    raw = (table.schema.metadata or {}).get(_PARQUET_KEY)
    if raw is None:
        raise InputError(f"{path} is not a gearsym run file (no gearsym metadata)")
    meta = json.loads(raw)
    cols = ["t", *meta["state_names"]]
    missing = [c for c in cols if c not in table.column_names]
    if missing:
        raise InputError(f"{path}: columns {', '.join(missing)} missing")
    data = np.column_stack([table.column(c).to_numpy() for c in cols]).astype(float)
    names = table.column_names
    full = np.column_stack([table.column(c).to_numpy() for c in names]).astype(float)
    return meta, data[:, 0], data[:, 1:], _w(meta, names, full)
