"""Compiling the harness's C and handing NumPy arrays to C functions through ctypes.

The C functions of gearsym's generated code are taken from the loaded model
(``model.cfunc(...)``), which declares their signatures; :func:`arg` converts an array to the
pointer type such a function declares for an argument, so nothing here repeats the generated
ABI (the integer widths in particular).
"""

from __future__ import annotations

import ctypes
import shlex
import subprocess
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import BuildError

DP = ctypes.POINTER(ctypes.c_double)


def ptr(a: np.ndarray | None) -> Any:
    """``a`` as ``double *`` (``None`` as a null pointer)."""
    return None if a is None else a.ctypes.data_as(DP)


def arg(f: Any, index: int, a: np.ndarray) -> Any:
    """``a`` as the pointer type that the ctypes function ``f`` declares for argument ``index``."""
    return a.ctypes.data_as(f.argtypes[index])


def compile_shared(source: Path, library: Path, flags: Sequence[str],
                   include: Sequence[Path] = (), link: Sequence[str] = ("-lm",),
                   defines: Sequence[str] = ()) -> float:
    """Compile ``source`` into a shared library; return the compile wall time [s].

    ``defines`` are passed as ``-D`` options (``NAME`` or ``NAME=VALUE``).

    Raises
    ------
    BuildError
        the compiler failed (the message carries the command and its stderr).
    """
    from .. import build

    cmd = [*build.compiler(), *flags, "-fPIC", "-shared", *(f"-D{d}" for d in defines),
           *(f"-I{d}" for d in include), str(source), "-o", str(library), *link]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise BuildError(f"compiling {source.name} failed: {shlex.join(cmd)}\n{r.stderr}")
    return wall
