"""Points per second of a sweep: serial, on a LocalCluster of 1 and 2 workers, and the cost of
one point against one ``gearsym.simulate`` call of the same case.

    python benchmarks/sweep_scaling.py [--grid beta=0.2:0.8:8 --grid T_1=30:70:8] [--t-end 20]

The sweep is gear4, Table 1, a helix-angle x mean-torque grid, RK4 dt = 1e-3 s, every 10
steps, metrics after a transient of half the span. Each configuration runs ``--repeats``
times; medians are printed (the machine is shared: quote ratios). On a multi-node cluster the
same sweep runs unchanged: start ``dask scheduler`` on one node and ``dask worker
tcp://HOST:8786 --nthreads 1 --nworkers N`` on each node (gearsym installed on every node),
then pass ``--scheduler tcp://HOST:8786`` to ``gearsym sweep``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import gearsym
from gearsym.sweep import grid_design, run_sweep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", action="append", default=None)
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    grids = a.grid or ["beta=0.2:0.8:8", "T_1=30:70:8"]
    design = grid_design(grids)
    n = design.n_points
    kw = dict(model="gear4", params="table1", t_end=a.t_end, dt=1e-3, every=10,
              discard=a.t_end / 2, progress=False, chunk=8)
    rows = {}
    for label, extra in (("serial", {"serial": True}),
                         ("LocalCluster, 1 worker", {"workers": 1}),
                         ("LocalCluster, 2 workers", {"workers": 2})):
        times = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            run_sweep(design, **kw, **extra)
            times.append(time.perf_counter() - t0)
        rows[label] = statistics.median(times)
    m = gearsym.load_model("gear4")
    p = gearsym.load_params("table1")
    one = []
    for _ in range(5):
        t0 = time.perf_counter()
        r = gearsym.simulate(m, p, t_end=a.t_end, dt=1e-3, every=10)
        r.contact(discard=a.t_end / 2)
        one.append(time.perf_counter() - t0)
    t_one = statistics.median(one)
    print(f"sweep of {n} points ({' x '.join(grids)}), {a.t_end:g} s each, medians of "
          f"{a.repeats}:")
    for label, t in rows.items():
        print(f"  {label:26s} {t:7.2f} s  {n / t:7.1f} points/s  per point {t / n * 1e3:6.1f} ms"
              f" = {t / n / t_one:.2f} x one simulate call ({t_one * 1e3:.1f} ms)")
    eff = rows["LocalCluster, 1 worker"] / rows["LocalCluster, 2 workers"] / 2
    print(f"  scaling efficiency, 2 workers vs 1: {eff:.0%}")


if __name__ == "__main__":
    main()
