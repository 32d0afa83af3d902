"""The effective core clock, measured (``clock.c``: a dependent ``imul`` chain)."""

from __future__ import annotations

import ctypes
import math
from pathlib import Path

from ..errors import BuildError
from .native import compile_shared

SOURCE = Path(__file__).with_name("clock.c")


def measure_clock_ghz(workdir: Path, seconds: float = 0.01, repeats: int = 30) -> float:
    """The effective clock [GHz] from a dependent ``imul`` chain: the best of ``repeats``
    short runs (the least disturbed on a shared machine); NaN where not measurable."""
    try:
        compile_shared(SOURCE, workdir / "bench_clock.so", ["-O2"])
        lib = ctypes.CDLL(str(workdir / "bench_clock.so"))
    except (BuildError, OSError):
        return math.nan
    f = lib.bench_clock_ghz
    f.argtypes, f.restype = [ctypes.c_long, ctypes.c_int], ctypes.c_double
    n = max(1, int(seconds * 4e9 / 300))
    ghz = f(n, repeats)
    return ghz if ghz > 0 else math.nan
