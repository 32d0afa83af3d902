"""Timing: calibrated calls, interleaved in rounds with a rotating order."""

from __future__ import annotations

import gc
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from .config import Settings
from .contender import Contender


def timed(fn: Callable[[int], Any], n: int, cpu: bool = False) -> float:
    """Time [ns] of ``fn(n)`` with the garbage collector off: the wall clock, or with ``cpu``
    the calling thread's CPU time (which a shared machine's other processes do not inflate;
    only for work done on the calling thread)."""
    clock = time.thread_time_ns if cpu else time.perf_counter_ns
    enabled = gc.isenabled()
    gc.disable()
    try:
        t0 = clock()
        fn(n)
        return float(clock() - t0)
    finally:
        if enabled:
            gc.enable()


def calibrate(c: Contender, settings: Settings) -> int:
    """Steps per timed call so that one call lasts about ``settings.target_s``."""
    if settings.fixed_steps is not None:
        return settings.fixed_steps
    if c.kind == "adaptive":
        return settings.scipy_steps
    n = 16
    while True:
        ns = timed(c.run, n)
        if ns > 2e7:  # a 20 ms probe is enough to extrapolate, unless it was disturbed: the
            # least of three (one slow call, e.g. the OS compacting memory for a fresh array,
            # would otherwise leave every round with a call of a few steps)
            ns = min(ns, timed(c.run, n), timed(c.run, n))
        if ns > 2e7 or n >= 1 << 26:
            break
        n *= 4
    per = ns / n
    return max(1, int(settings.target_s * 1e9 / per))


def time_rounds(contenders: Sequence[Contender], steps: Mapping[str, int], rounds: int,
                progress: Callable[[str], None] | None = None,
                cpu: bool = False) -> dict[str, list[float]]:
    """Interleaved timing: every round runs every contender once, the order rotated.

    With ``cpu``, the single-threaded contenders are timed by the calling thread's CPU time,
    the multi-threaded ones (``threads > 1``) still by the wall clock.

    Returns ns per step (per member-step for ensembles), one sample per round.
    """
    samples: dict[str, list[float]] = {c.key: [] for c in contenders}
    k = len(contenders)
    for r in range(rounds):
        order = [contenders[(i + r) % k] for i in range(k)]
        for c in order:
            n = steps[c.key]
            samples[c.key].append(timed(c.run, n, cpu and c.threads == 1) / (n * c.members))
        if progress:
            progress(f"timing round {r + 1}/{rounds}")
    return samples
