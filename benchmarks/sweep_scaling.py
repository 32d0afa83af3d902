"""Points per second of a sweep: serial, on a LocalCluster of 1 and 2 workers, and the cost of
one point against one ``gearsym.simulate`` call of the same case.

    python benchmarks/sweep_scaling.py [--grid beta=0.2:0.8:16 --grid T_1=30:70:16]
                                       [--t-end 20] [--chunk 32] [--repeats 3]

The sweep is gear4, Table 1, a helix-angle x mean-torque grid, RK4 dt = 1e-3 s, every 10
steps, metrics after a transient of half the span. Each configuration runs ``--repeats``
times; medians are printed (the machine is shared: quote ratios, and the load averages
printed with them). Each LocalCluster is started once and reused through its address, so its
start-up (printed apart) is not in the per-point cost; connecting a client to it, shipping the
chunks and collecting the results are (what ``gearsym sweep --scheduler`` pays once per
sweep), so a small sweep shows them. One more serial row adds the opt-in
metrics (Lyapunov exponent, response class at a 1 s section period, DELs, a twin per point).

On a multi-node cluster the same sweep runs unchanged: start ``dask scheduler`` on one node and
``dask worker tcp://HOST:8786 --nthreads 1 --nworkers N`` on each node (gearsym installed on
every node), then pass ``--scheduler tcp://HOST:8786`` to ``gearsym sweep``.
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import time

import gearsym
from gearsym.sweep import grid_design, run_sweep


def _median_time(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    from distributed import LocalCluster

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grid", action="append", default=None)
    ap.add_argument("--t-end", type=float, default=20.0)
    ap.add_argument("--chunk", type=int, default=32)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    grids = a.grid or ["beta=0.2:0.8:16", "T_1=30:70:16"]
    design = grid_design(grids)
    n = design.n_points
    kw = dict(model="gear4", params="table1", t_end=a.t_end, dt=1e-3, every=10,
              discard=a.t_end / 2, progress=False, chunk=a.chunk)
    load_before = os.getloadavg()
    run_sweep(design, serial=True, **kw)   # warm: imports, compiled model, caches
    rows = {"serial": _median_time(lambda: run_sweep(design, serial=True, **kw), a.repeats)}
    startup = {}
    for workers in (1, 2):
        t0 = time.perf_counter()
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          dashboard_address=None, silence_logs=logging.ERROR) as cluster:
            startup[workers] = time.perf_counter() - t0
            addr = cluster.scheduler_address
            run_sweep(design, scheduler=addr, **kw)   # warm the workers
            rows[f"LocalCluster, {workers} worker{'s' if workers > 1 else ''}"] = \
                _median_time(lambda addr=addr: run_sweep(design, scheduler=addr, **kw),
                             a.repeats)
    extra = dict(lyapunov=True, response_class=True, period=1.0, wohler=4.0, twin=1e-6)
    rows["serial, + Lyapunov, class, DELs, twin"] = _median_time(
        lambda: run_sweep(design, serial=True, **kw, **extra), a.repeats)
    m = gearsym.load_model("gear4")
    p = gearsym.load_params("table1")

    def one() -> None:
        r = gearsym.simulate(m, p, t_end=a.t_end, dt=1e-3, every=10)
        r.contact(discard=a.t_end / 2)

    one()
    t_one = _median_time(one, 9)
    load_after = os.getloadavg()
    print(f"sweep of {n} points ({' x '.join(grids)}), {a.t_end:g} s each, chunks of "
          f"{a.chunk}, medians of {a.repeats}; {os.cpu_count()} cores, load average "
          f"(1, 5, 15 min) {', '.join(f'{v:.2f}' for v in load_before)} before, "
          f"{', '.join(f'{v:.2f}' for v in load_after)} after:")
    for label, t in rows.items():
        print(f"  {label:38s} {t:7.2f} s  {n / t:8.1f} points/s  per point {t / n * 1e3:7.2f} ms"
              f" = {t / n / t_one:5.2f} x one simulate call ({t_one * 1e3:.2f} ms)")
    print(f"  LocalCluster start-up (not included above): 1 worker {startup[1]:.2f} s, "
          f"2 workers {startup[2]:.2f} s")
    lc1, lc2 = rows["LocalCluster, 1 worker"], rows["LocalCluster, 2 workers"]
    print(f"  scaling efficiency, 2 workers vs 1: {lc1 / lc2 / 2:.0%}; 2 workers vs serial: "
          f"{rows['serial'] / lc2 / 2:.0%}")


if __name__ == "__main__":
    main()
