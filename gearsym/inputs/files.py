"""Tabulated input series from files: CSV, NPZ and (through :mod:`.openfast`) OpenFAST ``.out``.

Selection syntax (one input)::

    NAME=FILE[:COLUMN]        e.g.  T_t=measured.csv   T_m=run.npz:torque   T_t=sim.out:RotTorq

``NAME`` is the input (``T_t``, ``T_m``, ``v_wind``); ``COLUMN`` defaults to ``NAME``.

- CSV: optional ``#`` comment lines, then a header row naming the columns, one of them the
  time ``t`` or ``time`` (any case) in seconds; comma-separated numbers below. Values are
  taken as they are (SI units expected).
- NPZ: a 1-D array ``t`` (or ``time``) and 1-D arrays named like the columns.
- ``.out``: OpenFAST text output; units are converted to SI from its units row.

Every problem is one line naming the file (and line and column for data errors): a missing
column lists the columns that exist; non-numeric cells, NaN and times that do not increase
strictly are refused.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError
from .table import PiecewisePolynomial, from_samples

__all__ = ["InputSpec", "TIME_COLUMNS", "load_input", "parse_input_spec", "read_series"]

#: accepted names of the time column (compared case-insensitively)
TIME_COLUMNS = ("t", "time")
_SUFFIXES = (".csv", ".npz", ".out")


@dataclass(frozen=True)
class InputSpec:
    """One ``NAME=FILE[:COLUMN]`` selection."""

    name: str
    path: Path
    column: str

    def __str__(self) -> str:
        return f"{self.name}={self.path}:{self.column}"


def parse_input_spec(text: str) -> InputSpec:
    """Parse ``NAME=FILE[:COLUMN]`` (the column defaults to ``NAME``).

    A ``:COLUMN`` suffix is recognised only after a file name ending in ``.csv``, ``.npz`` or
    ``.out``, so paths with colons (``C:\\data\\x.csv``) still work.
    """
    name, sep, rest = text.partition("=")
    name = name.strip()
    if not sep or not name or not rest:
        raise InputError(f"input {text!r}: expected NAME=FILE[:COLUMN], e.g. T_t=wind.csv:torque")
    if not name.isidentifier():
        raise InputError(f"input {text!r}: {name!r} is not an input name")
    path, column = rest, name
    head, colon, tail = rest.rpartition(":")
    if colon and head.lower().endswith(_SUFFIXES) and tail and not any(c in tail for c in "/\\"):
        path, column = head, tail
    return InputSpec(name, Path(path), column)


def _check_file(path: Path) -> None:
    if path.is_dir():
        raise InputError(f"{path} is a directory, not an input file")
    if not path.is_file():
        raise InputError(f"no such input file: {path}")


def _is_time(label: str) -> bool:
    return label.strip().lower() in TIME_COLUMNS


def _read_csv(path: Path, column: str) -> tuple[np.ndarray, np.ndarray]:
    with open(path, newline="") as fh:
        rows = enumerate(csv.reader(fh), start=1)
        header: list[str] | None = None
        for line_no, row in rows:
            if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
                continue
            header, header_line = [h.strip() for h in row], line_no
            break
        if header is None:
            raise InputError(f"{path}: no header row (expected column names, one of them t)")
        times = [i for i, h in enumerate(header) if _is_time(h)]
        if len(times) != 1:
            what = "no time column" if not times else "more than one time column"
            raise InputError(f"{path} line {header_line}: {what} "
                             f"(name exactly one column t or time; columns: {', '.join(header)})")
        if column not in header:
            others = [h for i, h in enumerate(header) if i != times[0]]
            raise InputError(f"{path}: no column {column!r} (columns: {', '.join(others)})")
        it, iy = times[0], header.index(column)
        t_list: list[float] = []
        y_list: list[float] = []
        line_nos: list[int] = []
        for line_no, row in rows:
            if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
                continue
            if len(row) != len(header):
                raise InputError(f"{path} line {line_no}: {len(row)} fields, the header has "
                                 f"{len(header)}")
            for idx, out in ((it, t_list), (iy, y_list)):
                cell = row[idx].strip()
                try:
                    value = float(cell)
                except ValueError:
                    raise InputError(f"{path} line {line_no}, column {header[idx]!r}: "
                                     f"{cell!r} is not a number") from None
                if not math.isfinite(value):
                    raise InputError(f"{path} line {line_no}, column {header[idx]!r}: "
                                     f"{cell} is not a finite number")
                out.append(value)
            line_nos.append(line_no)
    t, y = np.array(t_list), np.array(y_list)
    _check_time(path, t, line_nos)
    return t, y


def _check_time(path: Path, t: np.ndarray, lines: list[int] | None = None) -> None:
    if len(t) < 2:
        raise InputError(f"{path}: {len(t)} sample(s); an input needs at least 2")
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        i = int(np.flatnonzero(steps <= 0.0)[0])
        where = f"line {lines[i + 1]}" if lines else f"sample #{i + 1}"
        raise InputError(f"{path}: time does not increase strictly at {where} "
                         f"(t = {t[i + 1]:.10g} s after {t[i]:.10g} s)")


def _read_npz(path: Path, column: str) -> tuple[np.ndarray, np.ndarray]:
    try:
        z = np.load(path, allow_pickle=False)
    except (ValueError, OSError) as err:
        raise InputError(f"{path}: not a readable .npz file ({err})") from None
    with z:
        names = list(z.files)
        times = [n for n in names if _is_time(n)]
        if len(times) != 1:
            raise InputError(f"{path}: needs exactly one time array t or time "
                             f"(arrays: {', '.join(names)})")
        if column not in names:
            others = [n for n in names if n != times[0]]
            raise InputError(f"{path}: no array {column!r} (arrays: {', '.join(others)})")
        arrays = {}
        for key in (times[0], column):
            a = z[key]
            if a.ndim != 1 or a.dtype.kind not in "fiu":
                raise InputError(f"{path}: array {key!r} must be a 1-D array of numbers "
                                 f"(it is {a.dtype} with shape {a.shape})")
            a = a.astype(float)
            bad = np.flatnonzero(~np.isfinite(a))
            if len(bad):
                raise InputError(f"{path}: array {key!r} has {float(a[bad[0]])!r} at index "
                                 f"{int(bad[0])} (not finite)")
            arrays[key] = a
    t, y = arrays[times[0]], arrays[column]
    if len(t) != len(y):
        raise InputError(f"{path}: {times[0]!r} has {len(t)} samples, {column!r} has {len(y)}")
    _check_time(path, t)
    return t, y


def read_series(path: str | os.PathLike[str], column: str) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] and values of one column of a ``.csv``, ``.npz`` or OpenFAST ``.out`` file
    (``.out`` values converted to SI units). Raises InputError."""
    path = Path(path)
    _check_file(path)
    suffix = path.suffix.lower()
    if suffix == ".csv":
        return _read_csv(path, column)
    if suffix == ".npz":
        return _read_npz(path, column)
    if suffix == ".out":
        from .openfast import read_openfast

        return read_openfast(path).channel(column)
    raise InputError(f"{path}: unknown input file type {path.suffix!r} "
                     f"(known: {', '.join(_SUFFIXES)})")


def load_input(spec: str | InputSpec, kind: str = "linear") -> PiecewisePolynomial:
    """Read ``NAME=FILE[:COLUMN]`` into a table named ``NAME`` (interpolation ``kind``:
    ``zoh``, ``linear`` or ``cubic``)."""
    if isinstance(spec, str):
        spec = parse_input_spec(spec)
    t, y = read_series(spec.path, spec.column)
    return from_samples(t, y, kind, name=spec.name)
