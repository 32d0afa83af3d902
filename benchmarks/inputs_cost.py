"""Per-step cost of the model inputs in the C loop, against the open-loop RK4, in one run.

    python benchmarks/inputs_cost.py [--model gear4] [--steps 200000] [--rounds 9]

Every contender integrates the same model (Table 1, dt = 1e-3 s, from rest, nothing stored)
in one C call; the contenders run interleaved in rounds; the report gives the median ns per
step and the ratio to the open-loop ``<v>_rk4`` (the built-in signals). Contenders:
``rk4`` (open loop, built-in signals), ``rk4_in`` with every input built in, with T_m from a
table (zero-order hold, linear, cubic: 1 ms samples of the built-in signal), and with each
built-in controller (kw2, pi, pi+damper) closing the loop at a 10 ms control interval.
The machine is shared: quote the ratios, not the absolute times.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import gearsym
from gearsym.backend.c import ptr
from gearsym.inputs.sources import resolve
from gearsym.inputs.table import from_samples

DT = 1e-3

CONTROLLERS = {
    "kw2": {"type": "kw2", "dt": 0.01, "k": 2e-4, "T_min": 0.0, "T_max": 20.0},
    "pi": {"type": "pi", "dt": 0.01, "kp": 0.5, "ki": 0.5, "omega_ref": 100.0,
           "T_min": 0.0, "T_max": 20.0},
    "pi+damper": {"type": "pi+damper", "dt": 0.01, "kp": 0.5, "ki": 0.5, "omega_ref": 100.0,
                  "T_min": 0.0, "T_max": 20.0, "f_d": 0.5, "zeta_d": 0.3, "K_d": 0.1},
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="gear4")
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--rounds", type=int, default=9)
    a = ap.parse_args()
    m = gearsym.load_model(a.model)
    params = gearsym.load_params("table1")
    p = m.pack(params)
    n = a.steps
    t_end = n * DT
    ts = np.arange(0.0, t_end + 2e-3, 1e-3)
    tm = np.array([m.backend.inputs_builtin(t, np.zeros(m.nx), p)[1] for t in ts])
    plans = {"rk4_in, built in": {}}
    for kind in ("zoh", "linear", "cubic"):
        plans[f"rk4_in, T_m table ({kind})"] = {
            "inputs": {"T_m": from_samples(ts, tm, kind=kind)}}
    for key, c in CONTROLLERS.items():
        plans[f"rk4_in, controller {key}"] = {"controller": c}
    calls = {}

    rk4 = m.cfunc("rk4")

    def open_loop() -> None:
        x = np.zeros(m.nx)
        rk4(0.0, DT, n, n, ptr(x), ptr(p), None, 0, None)

    calls["rk4 (open loop, built-in signals)"] = open_loop
    f = m.cfunc("rk4_in")
    for label, spec in plans.items():
        plan = resolve(m.input_names, spec.get("inputs"), spec.get("controller"), None, 0.0,
                       t_end, DT)
        src = plan.flat()

        def closed(src=src) -> None:
            x = np.zeros(m.nx)
            f(0.0, DT, n, n, ptr(x), ptr(p), ptr(src.src), ptr(src.tab), None, None, 0, None)

        calls[label] = closed
    samples: dict[str, list[float]] = {k: [] for k in calls}
    for c in calls.values():
        c()  # warm up
    for r in range(a.rounds):
        order = list(calls)[r % len(calls):] + list(calls)[:r % len(calls)]
        for k in order:
            t0 = time.perf_counter()
            calls[k]()
            samples[k].append((time.perf_counter() - t0) / n * 1e9)
    base = statistics.median(samples["rk4 (open loop, built-in signals)"])
    print(f"{m.name}, Table 1, dt = {DT:g} s, {n} steps per call, medians of {a.rounds} "
          "interleaved rounds")
    print(f"| {'contender':44s} | ns/step | ÷ open loop |")
    print(f"|{'-' * 46}|--------:|------------:|")
    for k, v in samples.items():
        med = statistics.median(v)
        print(f"| {k:44s} | {med:7.1f} | {med / base:11.2f} |")


if __name__ == "__main__":
    main()
