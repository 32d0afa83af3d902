"""Optimal control and NMPC timings: NLP solve compiled vs interpreted, NMPC per-interval
solve time (full IPOPT and real-time iteration) against the control interval.

    python benchmarks/ocp_timing.py [--quick]

The compiled NLP functions are cached (``$GEARSYM_CACHE/ocp``): the first run compiles them
(tens of seconds per NLP at -O1), later runs load them. Solve times are medians of repeated
solves from the same cold start; NMPC times per control interval over the closed loop.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

from gearsym.ocp import OCPSolver, Problem
from gearsym.ocp.mpc import run_mpc, run_reference


def nlp_times(pr: Problem, compiled: bool, repeat: int) -> dict:
    t = time.perf_counter()
    s = OCPSolver(pr, compiled=compiled)
    setup = time.perf_counter() - t
    times, sol = [], None
    for _ in range(repeat):
        sol = s.solve(verify=False)
        times.append(sol.stats["solve_s"])
    return {"setup_s": setup, "compile_s": s.compile_info["compile_s"],
            "solve_median_s": statistics.median(times), "iterations": sol.stats["iterations"],
            "cost": sol.cost, "status": sol.status}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, shorter closed loop")
    args = ap.parse_args()
    print(f"# OCP/NMPC timings, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
          f"{platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
          f"load {os.getloadavg()[0]:.2f}")
    pr = Problem.create("gear6", "table1", horizon=1.0, intervals=20, substeps=25)
    print("\n## Gust rejection NLP: gear6, Table 1, 1 s, 20 intervals x 25 RK4 steps, shooting")
    print("| functions | set-up s | compile s (now) | solve s (median) | iterations | cost |")
    print("|---|---:|---:|---:|---:|---:|")
    for compiled in (False, True):
        r = nlp_times(pr, compiled, 1 if args.quick else 3)
        print(f"| {'compiled' if compiled else 'interpreted'} | {r['setup_s']:.2f} | "
              f"{r['compile_s']:.1f} | {r['solve_median_s']:.3f} | {r['iterations']} | "
              f"{r['cost']:.6g} |")
    H = 0.05
    t_end = 1.0 if args.quick else 2.0
    print(f"\n## NMPC: gear6, Table 1, control interval {H * 1e3:g} ms, closed loop {t_end:g} s "
          f"on the exact plant (25 RK4 steps per interval)")
    print("| horizon | controller RK4 steps / interval | mode | functions | median ms | p95 ms | "
          "max ms | x real time (median solve) | x real time (whole loop) | speed RMS rad/s |")
    print("|---|---:|---|---|---:|---:|---:|---:|---:|---:|")
    for horizon, n, ss in ((0.5, 10, 10), (0.25, 5, 10), (0.25, 5, 6)):
        mp = Problem.create("gear6", "table1", horizon=horizon, intervals=n, substeps=ss)
        for compiled in (False, True):
            for rti in (False, True):
                r = run_mpc(mp, t_end, rti=rti, compiled=compiled, plant_substeps=25)
                tm = r.timing(H)
                print(f"| {horizon:g} s ({n}) | {ss} | {'RTI' if rti else 'IPOPT'} | "
                      f"{'compiled' if compiled else 'interpreted'} | "
                      f"{tm['median_s'] * 1e3:.2f} | {tm['p95_s'] * 1e3:.2f} | "
                      f"{tm['max_s'] * 1e3:.2f} | {tm['real_time_factor']:.1f} | "
                      f"{tm['loop_real_time_factor']:.1f} | {r.metrics['speed_rms']:.5f} |",
                      flush=True)
    c = run_reference(mp, t_end, "constant", plant_substeps=25)
    print(f"\nconstant torque: speed RMS {c.metrics['speed_rms']:.5f} rad/s")


if __name__ == "__main__":
    main()
