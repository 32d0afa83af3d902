"""Co-Simulation step cost of the FMU through FMPy against ``gearsym simulate``, same case.

Case: gear4, Table 1 with the torque ripples off (the FMU's inputs replace the built-in torque
signals and are held at T_1, T_m0), from rest, classic RK4 with h = 1e-3 s for ``T_END``
seconds. Contenders (medians over rounds, interleaved):

- ``gearsym.simulate`` (C RK4 loop, one call; every 10th state stored);
- the FMU driven by FMPy's ``FMU2Slave`` in a Python master loop: ``doStep`` + ``getReal`` of
  the states per communication step, with a communication step of h (one RK4 step per call:
  the cost of the FMI boundary per step) and of 10 h (ten internal steps per call);
- FMPy's ``simulate_fmu`` (its own master loop and recorder), communication step 10 h.

Before timing, the FMU's trajectory is checked against gearsym's RK4 (1e-10 of each state's
range). No assertion on times.

    python benchmarks/fmu_cosim.py [--quick]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import gearsym
from gearsym.fmu import build_fmu

H = 1e-3


def _median_time(fn, rounds: int) -> float:
    ts = []
    for _ in range(rounds):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1 s of simulated time, 3 rounds")
    ap.add_argument("--model", default="gear4", help="model variant (default gear4)")
    args = ap.parse_args()
    t_end, rounds = (1.0, 3) if args.quick else (10.0, 7)
    n = round(t_end / H)

    from fmpy import extract, read_model_description, simulate_fmu
    from fmpy.fmi2 import FMU2Slave

    model = gearsym.load_model(args.model)
    params = gearsym.load_params("table1").replace(T_0=0.0, T_j=0.0)
    with tempfile.TemporaryDirectory() as tmp:
        path = build_fmu(model, params, Path(tmp) / f"{args.model}.fmu", kinds=("cs",),
                         step=H)
        unzip = extract(str(path), str(Path(tmp) / "x"))
        md = read_model_description(unzip)
        vr = {v.name: v.valueReference for v in md.modelVariables}
        ix = [vr[s] for s in model.state_names]

        def master(comm: float) -> np.ndarray:
            f = FMU2Slave(guid=md.guid, unzipDirectory=unzip,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName="b")
            f.instantiate()
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
            f.exitInitializationMode()
            steps = round(t_end / comm)
            x = np.empty((steps, model.nx))
            for k in range(steps):
                f.doStep(k * comm, comm)
                x[k] = f.getReal(ix)
            f.terminate()
            f.freeInstance()
            return x

        ref = gearsym.simulate(model, params, t_end=t_end, dt=H, every=10)
        x10 = master(10 * H)
        scale = np.ptp(ref.x, axis=0)
        err = np.max(np.abs(x10 - ref.x[1:]) / np.where(scale > 0, scale, 1.0))
        assert err < 1e-10, f"the FMU differs from gearsym's RK4 by {err:.2e} of a range"

        timings = {
            "gearsym.simulate (C RK4 loop)": _median_time(
                lambda: gearsym.simulate(model, params, t_end=t_end, dt=H, every=10), rounds),
            "FMPy FMU2Slave loop, comm. step h (1 RK4 step per doStep)": _median_time(
                lambda: master(H), rounds),
            "FMPy FMU2Slave loop, comm. step 10 h": _median_time(lambda: master(10 * H),
                                                                  rounds),
            "FMPy simulate_fmu, comm. step 10 h": _median_time(
                lambda: simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=t_end,
                                     output_interval=10 * H), rounds),
        }
    base = timings["gearsym.simulate (C RK4 loop)"]
    print(f"{args.model}, Table 1, RK4 h = {H:g} s, {n} steps, median of {rounds}; FMU vs "
          f"gearsym RK4: {err:.1e} of a state's range\n")
    print("| contender | wall [ms] | per RK4 step [ns] | ÷ gearsym |")
    print("|---|---:|---:|---:|")
    for name, t in timings.items():
        print(f"| {name} | {t * 1e3:.2f} | {t / n * 1e9:.0f} | {t / base:.0f} |")


if __name__ == "__main__":
    main()
