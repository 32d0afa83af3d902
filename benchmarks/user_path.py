"""What the user path costs over the raw C kernel, per RK4 step, interleaved in rounds.

    python benchmarks/user_path.py [--model gear4] [--steps 1000000] [--rounds 7] [--raw-only]

Every contender integrates the same model (Table 1, dt = 0.01 s, from rest) for ``--steps``
steps; the contenders run interleaved, round after round, and the report gives each one's
median and minimum ns per step and the ratio of the medians to the raw kernel's:

- ``raw``: ``<v>_rk4`` alone (one output row at the end, no accumulator);
- ``raw+acc``: the same with one contact-statistics accumulator block (what ``simulate`` feeds);
- ``sim every=N``: :func:`gearsym.simulate` with ``every`` = the steps, 10 and 1;
- then, against ``raw e1`` (``<v>_rk4`` storing every step): ``raw+acc e1`` and ``sim every=1``.

``--cpu`` times the process's CPU time instead of the wall clock. ``--raw-only`` times only ``raw`` (to compare two checkouts' kernels: run it alternately in
each, e.g. ``for i in 1 2 3; do (cd A && python .../user_path.py --raw-only); (cd B && ...);
done``). The machine may be shared: quote the ratios and the load (printed), not the times.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from collections.abc import Callable

import numpy as np

import gearsym

DT = 0.01
CLOCK = time.perf_counter


def contenders(model: str, n: int) -> tuple[dict[str, Callable[[], float]],
                                             dict[str, Callable[[], float]]]:
    """The timed calls (each returns its seconds): against ``raw``, and against ``raw e1``."""
    m = gearsym.load_model(model)
    par = gearsym.load_params("table1")
    p = m.pack(par)

    def raw(cs: np.ndarray | None = None, every: int = n) -> float:
        x = np.zeros(m.nx)
        out = np.empty((n // every + 2, m.nx))
        t = CLOCK()
        if cs is None:
            m.backend.rk4(0.0, DT, n, every, x, p, out)
        else:
            m.backend.rk4(0.0, DT, n, every, x, p, out, cs)
        return CLOCK() - t

    def acc(every: int = n) -> float:
        from gearsym.backend import cstats  # not in checkouts before the accumulator

        return raw(cstats.allocate([0.0], 0.02, cstats.DEFAULT_CAP, members=1)[0], every)

    def sim(every: int) -> float:
        t = CLOCK()
        gearsym.simulate(m, par, t_end=n * DT, dt=DT, every=every)
        return CLOCK() - t

    first = {"raw": raw, "raw+acc": acc, f"sim every={n:.0e}": lambda: sim(n),
             "sim every=10": lambda: sim(10), "sim every=1": lambda: sim(1)}
    second = {"raw e1": lambda: raw(None, 1), "raw+acc e1": lambda: acc(1),
              "sim every=1": lambda: sim(1)}
    return first, second


def table(fs: dict[str, Callable[[], float]], rounds: int, n: int) -> None:
    """Run the contenders interleaved and print median, min (ns/step) and median ratios."""
    res: dict[str, list[float]] = {k: [] for k in fs}
    for _ in range(rounds):
        for k, f in fs.items():
            res[k].append(f() / n * 1e9)
    base = statistics.median(next(iter(res.values())))
    for k, v in res.items():
        med = statistics.median(v)
        print(f"{k:16s} median {med:6.1f} ns/step  min {min(v):6.1f}  ratio {med / base:.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="gear4")
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--raw-only", action="store_true")
    ap.add_argument("--cpu", action="store_true",
                    help="time the process's CPU time (not the wall clock): on a shared "
                         "machine it leaves out the time the process waited for a core")
    a = ap.parse_args()
    global CLOCK
    CLOCK = time.process_time if a.cpu else time.perf_counter
    first, second = contenders(a.model, a.steps)
    clock = "CPU time" if a.cpu else "wall clock"
    print(f"load average {os.getloadavg()[0]:.2f} at the start; {clock}")
    if a.raw_only:
        table({"raw": first["raw"]}, a.rounds, a.steps)
    else:
        table(first, a.rounds, a.steps)
        print("--- storing every step")
        table(second, max(3, a.rounds - 2), a.steps)
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
