"""The bench's user-path ratios alone: ``gearsym.simulate`` and ``gearsym.simulate_ensemble``
against the raw loops, with the bench's own contenders, interleaved in rounds.

    python benchmarks/user_path_ratios.py [--rounds 15] [--cpu] [--steps N] [--ens-steps N]

The contenders are those of ``gearsym bench`` (:mod:`gearsym.bench.contender`): the raw
``<v>_rk4`` and ``<v>_rk4_ensemble`` (256 members, 1 thread), which store and accumulate
nothing, and what a user calls, end to end (``every=10``), plus ``simulate`` with ``every`` =
the steps and 1. The steps are calibrated to the ``--quick`` call length (20 ms of the raw
loop) unless given; every round runs every contender once, the order rotated; the report gives
medians and minima (ns per step, per member-step for the ensembles) and the ratios of the
medians. To compare two checkouts, run it alternately in each with the same ``--steps`` and
``--ens-steps``. The machine may be shared: quote the ratios and the load (printed).
"""

from __future__ import annotations

import argparse
import os
import statistics

import gearsym
from gearsym.bench.config import DT, ENSEMBLE_MEMBERS, Settings
from gearsym.bench.contender import Contender, gearsym_contenders, user_contenders
from gearsym.bench.timing import calibrate, time_rounds


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--cpu", action="store_true", help="time the thread's CPU time")
    ap.add_argument("--steps", type=int, help="steps of the single runs (default: calibrated)")
    ap.add_argument("--ens-steps", type=int, help="steps of the ensembles (default: calibrated)")
    a = ap.parse_args()
    m = gearsym.load_model("gear4")
    par = gearsym.load_params("table1")
    raw, ens = gearsym_contenders(m, m.pack(par), {}, [1])
    user = {c.key: c for c in user_contenders(m, par, {}, ["gearsym-simulate",
                                                           "gearsym-simulate-ens1"], 10)}
    quick = Settings.quick()
    n = a.steps or calibrate(raw, quick)
    ne = a.ens_steps or calibrate(ens, quick)
    nm = ENSEMBLE_MEMBERS

    def sim(every: int | None):
        return lambda k: gearsym.simulate(m, par, t_end=k * DT, dt=DT, every=every or k)

    def timed(key: str, run, members: int = 1) -> Contender:
        return Contender(key, key, run, lambda k, e: None, members=members)

    # (contender, steps, index of the contender its ratio is to)
    todo = [(timed("raw gear4_rk4", raw.run), n, None),
            (timed("simulate every=N", sim(None)), n, 0),
            (timed("simulate every=10", user["gearsym-simulate"].run), n, 0),
            (timed("simulate every=1", sim(1)), n, 0),
            (timed("raw ensemble", ens.run, nm), ne, None),
            (timed("simulate_ensemble", user["gearsym-simulate-ens1"].run, nm), ne, 4)]
    print(f"steps {n} (single), {ne} x {nm} members (ensemble); load average "
          f"{os.getloadavg()[0]:.2f}; {'CPU time' if a.cpu else 'wall clock'}")
    res = time_rounds([c for c, _, _ in todo], {c.key: k for c, k, _ in todo}, a.rounds,
                      cpu=a.cpu)
    for c, _, base in todo:
        med = statistics.median(res[c.key])
        ref = statistics.median(res[todo[base][0].key]) if base is not None else med
        print(f"{c.key:20s} median {med:7.2f} ns  min {min(res[c.key]):7.2f}  "
              f"ratio {med / ref:.3f}")
    print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
