"""Plain vs event-accurate RK4 at equal cost, against an event-located DOP853 reference.

Two cases of gear4 from rest, both with the default gated mesh damping:

* impacting: Table 1 with a larger backlash (sigma = 0.01 m, mean torque on), 10 s: the mesh
  impacts, separates and re-impacts on the drive side;
* rattling: Table 1 with a soft mesh (K_m0 = 1, K_0 = 0.2), sigma = 0.05 m, C_m = 0.01 and no
  mean torque (T_1 = T_m0 = 0), 20 s: the teeth cross the backlash both ways.

The reference is DOP853 (rtol 1e-13) on the model's right-hand side, stopped at every crossing
of u = +-sigma that leaves the current side and restarted there. The error is the largest
difference over samples every 0.05 s as a fraction of each state's range. For each step size
the event run's cost (wall time, median of 5) is measured, and the plain run is given the step
that costs at least as much (the cost ratio rounded up).

    python benchmarks/event_accuracy.py
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from scipy.integrate import solve_ivp

import gearsym
from gearsym.simulation import simulate

DT_OUT = 0.05


def timed(fn, n=5):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        r = fn()
        ts.append(time.perf_counter() - t0)
    return r, statistics.median(ts)


def reference(m, p, t_end: float, rtol: float = 1e-13) -> tuple[np.ndarray, int]:
    """DOP853 restarted at every contact event: (states every DT_OUT, crossings)."""
    pv = m.pack(p)
    iu = m.output_names.index("u")
    sig = p["sigma"]
    exits = {1: [(sig, -1, 0)], -1: [(-sig, 1, 0)], 0: [(sig, 1, 1), (-sig, -1, -1)]}

    def event(level, direction):
        def g(t, y):
            return m.out(t, y, pv)[iu] - level
        g.terminal, g.direction = True, direction
        return g

    marks = np.arange(int(round(t_end / DT_OUT)) + 1) * DT_OUT
    out = np.full((len(marks), m.nx), np.nan)
    t, y, side, n_ev = 0.0, np.zeros(m.nx), 0, 0
    while True:
        r = solve_ivp(lambda t, y: m.rhs(t, y, pv), (t, t_end), y, method="DOP853", rtol=rtol,
                      atol=1e-15, dense_output=True,
                      events=[event(c, d) for c, d, _ in exits[side]])
        sel = (marks >= t) & (marks <= r.t[-1])
        if sel.any():
            out[sel] = r.sol(marks[sel]).T
        if r.status != 1:
            return out, n_ev
        k = next(i for i, te in enumerate(r.t_events) if len(te))
        t, y, side = float(r.t_events[k][0]), r.y_events[k][0], exits[side][k][2]
        n_ev += 1


def table(name: str, m, p, t_end: float, dts: tuple[float, ...]) -> None:
    ref, n_ref = reference(m, p, t_end)
    rng = np.ptp(ref, axis=0)
    print(f"\n{name}: {n_ref} crossings of +-sigma in the reference\n")
    print("| dt (events) | events | err events | ÷ per halving | cost events [ms] "
          "| dt (plain, same cost) | err plain | plain ÷ events |")
    print("|---|---|---|---|---|---|---|---|")
    prev = None
    for dt in dts:
        every = int(round(DT_OUT / dt))
        ev, c_ev = timed(lambda dt=dt, every=every: simulate(
            m, p, t_end=t_end, dt=dt, every=every, method="rk4-events"))
        _, c_pl1 = timed(lambda dt=dt, every=every: simulate(m, p, t_end=t_end, dt=dt,
                                                             every=every))
        # plain RK4 given at least the same wall time: a step smaller by the cost ratio,
        # rounded up (in favour of plain RK4) to an integer so that the output grid is kept
        k = max(1, int(np.ceil(c_ev / c_pl1)))
        dtp = dt / k
        pl = simulate(m, p, t_end=t_end, dt=dtp, every=int(round(DT_OUT / dtp)))
        e_ev = float(np.max(np.abs(ev.x - ref) / rng))
        e_pl = float(np.max(np.abs(pl.x - ref) / rng))
        ratio = "" if prev is None else f"{prev / e_ev:.1f}"
        prev = e_ev
        print(f"| {dt:g} | {ev.stats['n_events']} | {e_ev:.1e} | {ratio} | {c_ev * 1e3:.2f} "
              f"| {dtp:g} | {e_pl:.1e} | {e_pl / e_ev:.2g} |")


def main() -> None:
    m = gearsym.load_model("gear4")
    t1 = gearsym.load_params("table1")
    table("impacting (sigma = 0.01 m, 10 s)", m, t1.replace(sigma=0.01), 10.0,
          (0.005, 0.0025, 0.00125, 0.000625))
    table("rattling (soft mesh, sigma = 0.05 m, C_m = 0.01, no mean torque, 20 s)", m,
          t1.replace(K_m0=1.0, K_0=0.2, sigma=0.05, C_m=0.01, T_1=0.0, T_m0=0.0), 20.0,
          (0.01, 0.005, 0.0025, 0.00125))


if __name__ == "__main__":
    main()
