"""Why the event RK4's error on the impacting case falls faster than x16 per halving at the
larger steps (the impacting table of ``event_accuracy.py``): the terms of the error.

Case: gear4, Table 1 with sigma = 0.01 m (mean torque on), 10 s from rest. Against the same
event-located DOP853 reference as ``event_accuracy.py`` it prints

1. the steps that hold more than one crossing of +-sigma of the reference, per dt;
2. the local error: from the reference state at the start of a short window, the event RK4
   over the window (a shallow separation, a deep one, contact only) against the reference at
   its end, and the ratio per halving;
3. the propagation of an error through the shallow separations: the reference from the
   reference state plus lambda times the event RK4's error there, for lambda = 1, 1/2, 1/4,
   1/16 (a gain independent of lambda: linear, no grazing nonlinearity at these error sizes);
4. the signed global error divided by dt^4 at t = 3.25 s and t = 10 s for the largest
   component (constant only where the dt^4 term dominates) and its straight-line fit
   c4 + c5 dt: the dt^4 and dt^5 terms of the error.

    python benchmarks/event_expansion.py
"""

from __future__ import annotations

import numpy as np
from event_accuracy import DT_OUT, reference
from scipy.integrate import solve_ivp

import gearsym
from gearsym.simulation import simulate

T_END = 10.0
DTS = (2.5e-3, 1.25e-3, 6.25e-4, 3.125e-4, 1.5625e-4, 7.8125e-5)


def main() -> None:
    m = gearsym.load_model("gear4")
    p = gearsym.load_params("table1").replace(sigma=0.01)
    pv = m.pack(p)
    iu = m.output_names.index("u")
    sig = p["sigma"]
    exits = {1: [(sig, -1, 0)], -1: [(-sig, 1, 0)], 0: [(sig, 1, 1), (-sig, -1, -1)]}

    def event(level, direction):
        def g(t, y):
            return m.out(t, y, pv)[iu] - level
        g.terminal, g.direction = True, direction
        return g

    def side_of(t, y):
        u = m.out(t, y, pv)[iu]
        return 1 if u > sig else (-1 if u < -sig else 0)

    def flow(t, y, t1):
        """DOP853 restarted at every crossing from (t, y) to t1: (state, crossing times)."""
        side, times = side_of(t, y), []
        while True:
            r = solve_ivp(lambda t, y: m.rhs(t, y, pv), (t, t1), y, method="DOP853",
                          rtol=1e-13, atol=1e-15,
                          events=[event(c, d) for c, d, _ in exits[side]])
            if r.status != 1:
                return r.y[:, -1], times
            k = next(i for i, te in enumerate(r.t_events) if len(te))
            t, y, side = float(r.t_events[k][0]), r.y_events[k][0], exits[side][k][2]
            times.append(t)

    ref, n_ref = reference(m, p, T_END)
    rng = np.ptp(ref, axis=0)
    _, times = flow(0.0, np.zeros(m.nx), T_END)
    print(f"{n_ref} crossings; shortest time between two: "
          f"{np.min(np.diff(times)) * 1e3:.2f} ms")
    print("\n1. steps holding more than one crossing")
    for dt in (5e-3, *DTS[:3]):
        steps = np.floor(np.array(times) / dt).astype(int)
        print(f"   dt = {dt:g} s: {int(np.sum(np.bincount(steps) > 1))}")

    def run(t0, t1, dt, x0):
        return simulate(m, p, t0=t0, t_end=t1, dt=dt, every=int(round((t1 - t0) / dt)),
                        x0=x0, method="rk4-events")

    print("\n2. local error over a window from the reference state (÷ per halving)")
    windows = {"shallow separation, 3.4 ms (1.467 s)": (1.455, 1.48),
               "separation, 10 ms (1.523 s)": (1.515, 1.54),
               "shallow separation, 2.9 ms (4.163 s)": (4.155, 4.175),
               "contact only": (1.0, 1.025)}
    for name, (ta, tb) in windows.items():
        xa, _ = flow(0.0, np.zeros(m.nx), ta)
        xb, _ = flow(ta, xa, tb)
        errs = [float(np.max(np.abs(run(ta, tb, dt, xa).x[-1] - xb) / rng)) for dt in DTS[:5]]
        print(f"   {name}: " + " ".join(f"{e:.1e}" for e in errs) + " | ÷ "
              + " ".join(f"{a / b:.1f}" for a, b in zip(errs, errs[1:], strict=False)))

    print("\n3. an error propagated through the shallow separations (gain per lambda)")
    for ta, tb in ((1.40, 1.60), (3.25, 3.45), (4.12, 4.30)):
        xa, _ = flow(0.0, np.zeros(m.nx), ta)
        xb, _ = flow(ta, xa, tb)
        d = run(0.0, ta, DTS[0], np.zeros(m.nx)).x[-1] - xa
        gains = [float(np.max(np.abs(flow(ta, xa + lam * d, tb)[0] - xb) / rng)) / lam
                 for lam in (1.0, 0.5, 0.25, 1 / 16)]
        print(f"   [{ta}, {tb}] s, the error of dt = {DTS[0]:g} s: "
              + " ".join(f"{g:.3e}" for g in gains))

    print("\n4. signed global error / dt^4 (largest component at the finest step)")
    errs = {dt: (simulate(m, p, t_end=T_END, dt=dt, every=int(round(DT_OUT / dt)),
                          method="rk4-events").x - ref) / rng for dt in DTS}
    for tm in (3.25, 10.0):
        i = int(round(tm / DT_OUT))
        j = int(np.argmax(np.abs(errs[DTS[-1]][i])))
        q = np.array([errs[dt][i, j] / dt**4 for dt in DTS])
        c5, c4 = np.polyfit(np.array(DTS), q, 1)  # q = c4 + c5 dt: E = c4 dt^4 + c5 dt^5
        fit = np.max(np.abs(c4 + c5 * np.array(DTS) - q)) / np.max(np.abs(q))
        print(f"   t = {tm} s, {m.state_names[j]}: " + " ".join(f"{v:+.2e}" for v in q))
        print(f"      = c4 + c5 dt: c4 = {c4:+.2e}, c5 = {c5:+.2e} (largest misfit {fit:.0%}); "
              f"|c5 dt| = |c4| at dt = {abs(c4 / c5):.2e} s")


if __name__ == "__main__":
    main()
