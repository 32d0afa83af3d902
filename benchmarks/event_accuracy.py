"""Plain vs event-accurate RK4 on an impacting case, at equal cost, against DOP853.

Table 1 with a larger backlash (sigma = 0.01 m): from rest the mesh impacts, separates and
re-impacts. The reference is DOP853 at rtol 1e-12. For each step size the event run's cost
(wall time, median of 5) is measured, and the plain run is given the step that costs at least
as much (the cost ratio rounded up).

    python benchmarks/event_accuracy.py
"""

from __future__ import annotations

import statistics
import time

import numpy as np

import gearsym
from gearsym.simulation import simulate, solve_reference

T_END, DT_OUT = 10.0, 0.05


def timed(fn, n=5):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        r = fn()
        ts.append(time.perf_counter() - t0)
    return r, statistics.median(ts)


def main() -> None:
    m = gearsym.load_model("gear4")
    p = gearsym.load_params("table1").replace(sigma=0.01)
    ref = solve_reference(m, p, t_end=T_END, dt_out=DT_OUT, rtol=1e-12, atol=1e-14)
    print("| dt (events) | events | err events | cost events [ms] | dt (plain, same cost) "
          "| err plain | ratio |")
    print("|---|---|---|---|---|---|---|")
    for dt in (0.005, 0.0025, 0.00125, 0.000625):
        ev, c_ev = timed(lambda dt=dt: simulate(m, p, t_end=T_END, dt=dt,
                                                every=int(round(DT_OUT / dt)),
                                                method="rk4-events"))
        pl1, c_pl1 = timed(lambda dt=dt: simulate(m, p, t_end=T_END, dt=dt,
                                                  every=int(round(DT_OUT / dt))))
        # plain RK4 given at least the same wall time: a step smaller by the cost ratio,
        # rounded up (in favour of plain RK4) to an integer so that the output grid is kept
        k = max(1, int(np.ceil(c_ev / c_pl1)))
        dtp = dt / k
        pl = simulate(m, p, t_end=T_END, dt=dtp, every=int(round(DT_OUT / dtp)))
        e_ev = float(np.max(np.abs(ev.x - ref.x)))
        e_pl = float(np.max(np.abs(pl.x - ref.x)))
        print(f"| {dt:g} | {ev.stats['n_events']} | {e_ev:.2e} | {c_ev * 1e3:.2f} | {dtp:g} "
              f"| {e_pl:.2e} | {e_pl / e_ev:.1f} |")


if __name__ == "__main__":
    main()
