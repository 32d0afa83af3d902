"""The compiler-flag sweep: gearsym's generated gear4 C compiled and timed under each flag set."""

from __future__ import annotations

import ctypes
import functools
import os
import statistics
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import BuildError
from .agreement import trajectory_error
from .config import DT, ENSEMBLE_MEMBERS, NX, Settings
from .contender import Contender
from .native import arg, compile_shared, ptr
from .timing import calibrate, time_rounds

#: compiler flag sets measured on the generated gear4 C (all add BASE_FLAGS)
BASE_FLAGS = ("-std=c99", "-fno-math-errno", "-fPIC", "-shared")
FLAG_SETS: dict[str, tuple[str, ...]] = {
    "O2": ("-O2", "-ffp-contract=off"),
    "O2-native": ("-O2", "-march=native", "-ffp-contract=off"),
    "O3": ("-O3", "-ffp-contract=off"),
    "O3-native": ("-O3", "-march=native", "-ffp-contract=off"),
    "O3-native-noslp": ("-O3", "-march=native", "-fno-tree-slp-vectorize", "-ffp-contract=off"),
    "O3-native-fma": ("-O3", "-march=native", "-ffp-contract=fast"),
    "O3-native-noslp-fma": ("-O3", "-march=native", "-fno-tree-slp-vectorize",
                            "-ffp-contract=fast"),
    "O3-native-noslp-zmm": ("-O3", "-march=native", "-fno-tree-slp-vectorize",
                            "-mprefer-vector-width=512", "-ffp-contract=off"),
    # the instruction-set levels, whatever the machine: AVX2 and FMA, AVX-512
    "x86-64-v3": ("-O3", "-march=x86-64-v3", "-ffp-contract=off", "-fno-trapping-math"),
    "x86-64-v4": ("-O3", "-march=x86-64-v4", "-ffp-contract=off", "-fno-trapping-math"),
}
#: the CPU flags (/proc/cpuinfo) a set's code needs to run: without them it is compiled, not run
REQUIRES: dict[str, tuple[str, ...]] = {
    "x86-64-v3": ("avx2", "fma"),
    "x86-64-v4": ("avx512f", "avx512dq", "avx512bw", "avx512vl"),
}


def _like(lib: ctypes.CDLL, model: Any, suffix: str) -> Any:
    """``<prefix>_<suffix>`` of ``lib``, with the signature the loaded model declares for it."""
    ref = model.cfunc(suffix)
    f = getattr(lib, f"{model.prefix}_{suffix}")
    f.argtypes, f.restype = ref.argtypes, ref.restype
    return f


def lacking(name: str, isa: set[str] | list[str]) -> list[str]:
    """The CPU flags flag set ``name`` needs (:data:`REQUIRES`) that ``isa`` lacks: the set
    is then compiled and reported "not measured" (an AVX2 CPU and the x86-64-v4 set)."""
    return [f for f in REQUIRES.get(name, ()) if f not in isa]


def measure_flags(model: Any, p: np.ndarray, workdir: Path, settings: Settings,
                  sets: Mapping[str, Sequence[str]] | None = None,
                  progress: Callable[[str], None] | None = None,
                  source: Path | None = None) -> dict[str, Any]:
    """Single-trajectory and ensemble (1 and 2 threads) cost of the generated C per flag set.

    Each set is compiled from ``source`` (default ``generated/gear4.c``) into ``workdir`` (with
    ``-fopenmp``), plus the set the runtime uses (``runtime``: ``build.flags()``); the sets are
    timed interleaved in rounds. Also reports whether the ensemble's first member equals the
    single run bit for bit, and the deviation from the first set's result.
    """
    from .. import build
    from .machine import cpu_identity

    default = sets is None
    sets = dict(FLAG_SETS if sets is None else sets)
    runtime = [f for f in build.flags(build.compiler())
               if f not in ("-fPIC", "-shared", "-fopenmp")]
    sets["runtime"] = tuple(f for f in runtime if f not in BASE_FLAGS[:2])
    isa = set(cpu_identity()["isa"])
    if default:
        # the runtime's build without -march (GEARSYM_PORTABLE: the loops compiled once per
        # x86-64 level, the loader choosing), the FMU's, and on an AVX-512 CPU the runtime's
        # build limited to AVX2 (what an AVX2 machine gets)
        sets["portable"] = tuple(f for f in sets["runtime"] if f != "-march=native")
        from ..fmu.package import _CFLAGS as FMU_FLAGS

        # (its code generation; the FMU leaves the ensemble out, the sweep times it too)
        sets["fmu"] = tuple(f for f in FMU_FLAGS if f not in ("-fPIC", "-shared")
                            and f not in BASE_FLAGS[:2] and f != "-DGEARSYM_NO_ENSEMBLES")
        if "avx512f" in isa and "-march=native" in sets["runtime"]:
            sets["runtime-avx2"] = (*sets["runtime"], "-mno-avx512f")
    src = model.c_source if source is None else source
    omp = ["-fopenmp"] if build._openmp_works(tuple(build.compiler())) else []
    libs: dict[str, Any] = {}
    info: dict[str, dict[str, Any]] = {}
    nm = ENSEMBLE_MEMBERS
    P = np.ascontiguousarray(np.repeat(p[None, :], nm, 0))
    n_check = 2000
    ref = None
    for name, fl in sets.items():
        full = [*BASE_FLAGS[:2], *fl, *omp]
        lib_path = workdir / f"gear4_{name}.so"
        try:
            wall = compile_shared(src, lib_path, [*full], include=[src.parent])
        except BuildError as err:
            info[name] = {"flags": " ".join(full), "error": str(err).splitlines()[0]}
            continue
        lacks = lacking(name, isa)
        if lacks:
            info[name] = {"flags": " ".join(full), "compile_s": wall,
                          "not_measured": f"compiled; not run: the CPU lacks {' '.join(lacks)}"}
            continue
        lib = ctypes.CDLL(str(lib_path))
        rk4, ens = _like(lib, model, "rk4"), _like(lib, model, "rk4_ensemble")
        xs = np.zeros(NX)
        rk4(0.0, DT, n_check, 1, ptr(xs), ptr(p), None, 0, None)
        X = np.zeros((nm, NX))
        st = np.zeros(nm, dtype=np.int64)
        ens(nm, 0.0, DT, n_check, 1, ptr(X), ptr(P), None, arg(ens, 8, st), 1, 0, None)
        if ref is None:
            ref = xs.copy()
        info[name] = {"flags": " ".join(full), "compile_s": wall,
                      "ensemble_equals_single": bool(np.array_equal(X[0], xs)),
                      "deviation_from_first_set": trajectory_error(xs[None, :], ref[None, :])}

        def run_single(n: int, rk4: Any = rk4) -> None:
            x = np.zeros(NX)
            rk4(0.0, DT, n, 1, ptr(x), ptr(p), None, 0, None)

        def run_ens(n: int, ens: Any = ens, threads: int = 1) -> None:
            X = np.zeros((nm, NX))
            s = np.zeros(nm, dtype=np.int64)
            ens(nm, 0.0, DT, n, 1, ptr(X), ptr(P), None, arg(ens, 8, s), threads, 0, None)

        libs[name] = (lib, run_single, run_ens)
        if progress:
            progress(f"flags: compiled {name}")
    if not libs:
        return {"sets": info}
    cs, steps = [], {}
    tmp = Settings(fixed_steps=settings.fixed_steps, target_s=settings.flag_target_s,
                   cpu=settings.cpu)
    # two threads where there are two cores and OpenMP (timed by the wall clock)
    two = bool(omp) and (os.cpu_count() or 1) >= 2
    for name, (_lib, rs, re_) in libs.items():
        kinds = [("single", rs, 1, 1), ("ensemble", re_, nm, 1)]
        if two:
            kinds.append(("ensemble2", functools.partial(re_, threads=2), nm, 2))
        for kind, fn, members, nt in kinds:
            c = Contender(f"{name}|{kind}", name, fn, lambda n, e: np.empty(0), members=members,
                          threads=nt)
            cs.append(c)
            steps[c.key] = calibrate(c, tmp)
    # with --cpu, the single-threaded ones by the thread's CPU time as the contenders
    samples = time_rounds(cs, steps, settings.flag_rounds, cpu=settings.cpu)
    for key, s in samples.items():
        name, kind = key.split("|")
        info[name][f"{kind}_ns"] = {"median": statistics.median(s), "min": min(s),
                                    "max": max(s), "n": len(s)}
    valid = {k: v for k, v in info.items() if "single_ns" in v}
    best_single = min(valid, key=lambda k: valid[k]["single_ns"]["median"])
    best_ens = min(valid, key=lambda k: valid[k]["ensemble_ns"]["median"])
    exact = {k: v for k, v in valid.items() if v["ensemble_equals_single"]} or valid
    return {"sets": info, "fastest_single": best_single, "fastest_ensemble": best_ens,
            "fastest_single_exact": min(exact, key=lambda k: exact[k]["single_ns"]["median"]),
            "fastest_ensemble_exact": min(exact,
                                          key=lambda k: exact[k]["ensemble_ns"]["median"]),
            "base_flags": " ".join(BASE_FLAGS[:2]) + (" -fopenmp" if omp else ""),
            "runtime_default": " ".join(build.flags(build.compiler()))}
