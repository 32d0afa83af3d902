"""The C contenders' RK4 loop (``rk4_loop.c``): compiling it around a right-hand side, and its
ctypes declaration (the only one of the contenders' own C)."""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gearsym.bench.config import DT, NX
from gearsym.bench.contender import Contender
from gearsym.bench.native import DP, compile_shared, ptr

LOOP_SOURCE = Path(__file__).with_name("rk4_loop.c")


def loop_options(rhs: str, include: Sequence[Path] = (), defines: Sequence[str] = ()) -> list[str]:
    """Compiler arguments building ``rk4_loop.c`` around the right-hand side in file ``rhs``
    (found next to ``rk4_loop.c`` or in ``include``): defines, include paths, the source."""
    return [f'-DBENCH_RHS="{rhs}"', *(f"-D{d}" for d in defines),
            *(f"-I{d}" for d in include), str(LOOP_SOURCE)]


def compile_contender(library: Path, rhs: str, flags: Sequence[str],
                      include: Sequence[Path] = (), defines: Sequence[str] = ()) -> float:
    """Compile the loop around ``rhs`` into the shared ``library``; the compile wall time [s]."""
    return compile_shared(LOOP_SOURCE, library, flags, include=include,
                          defines=[f'BENCH_RHS="{rhs}"', *defines])


def load_rk4_loop(library: Path) -> Any:
    """``bench_rk4`` of a compiled C contender, with its ctypes signature."""
    lib = ctypes.CDLL(str(library))
    f = lib.bench_rk4
    d, L = ctypes.c_double, ctypes.c_int64
    f.argtypes = [d, d, L, L, DP, DP, DP]
    f.restype = L
    f._lib = lib   # keep the library alive
    return f


def c_loop_contender(key: str, label: str, library: Path, p: np.ndarray,
                     setup_s: dict[str, float], note: str) -> Contender:
    """A contender running the compiled loop ``library`` with the parameter vector ``p``."""
    f = load_rk4_loop(library)
    pc = np.ascontiguousarray(p, dtype=float)

    def run(n: int) -> None:
        x = np.zeros(NX)
        f(0.0, DT, n, 1, ptr(x), ptr(pc), None)

    def traj(n: int, every: int) -> np.ndarray:
        x = np.zeros(NX)
        out = np.empty((n // every + 1, NX))
        f(0.0, DT, n, every, ptr(x), ptr(pc), ptr(out))
        return out

    return Contender(key, label, run, traj, setup_s=setup_s, note=note)
