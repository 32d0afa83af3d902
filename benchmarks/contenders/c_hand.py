"""Contender ``c-hand``: gear4's right-hand side and RK4 loop written by hand in C
(``hand_rk4.c``), compiled with the runtime's own flags (``gearsym.build.flags``).

Where the other C contenders measure what a generic tool chain gives, this one measures what
an author writing the kernel by hand reaches on the same compiler and flags: the limit that
gearsym's generated kernel is compared with (``benchmarks/targets.toml``).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from gearsym.bench.contender import BuildContext, Contender

from .c_loop import c_loop_contender

SOURCE = Path(__file__).with_name("hand_rk4.c")

#: the parameter vector of ``hand_rk4.c`` (its enum), by gearsym's parameter names
ORDER = ("I1", "I2", "I3", "I4", "m2", "m3", "r2", "r3", "beta", "K_l", "K_h", "k2", "k3",
         "C_l", "C_h", "c2", "c3", "C_m", "D_t", "D_g", "sigma", "K_m0", "K_0", "f_m", "e_0",
         "f_e", "T_1", "T_0", "f_i", "T_m0", "T_j", "w_j")


def hand_params(params: Mapping[str, float]) -> np.ndarray:
    """The physical parameters in ``hand_rk4.c``'s order."""
    return np.array([float(params[k]) for k in ORDER])


def runtime_flags() -> list[str]:
    """The flags gearsym compiles its generated C with, without the linking ones."""
    from gearsym import build

    return [f for f in build.flags(build.compiler()) if f not in ("-fPIC", "-shared")]


def build(ctx: BuildContext) -> Contender:
    from gearsym.bench.native import compile_shared

    flags = runtime_flags()
    lib = ctx.work / "c_hand.so"
    wall = compile_shared(SOURCE, lib, flags)
    return c_loop_contender(
        "c-hand", "hand-written C kernel and RK4 loop, the runtime's flags", lib,
        hand_params(ctx.params), {"compile": wall},
        f"the hand-written limit: {' '.join(flags)}")
