"""A whole benchmark run: build, check and time the contenders; measure the set-up costs, the
flop counts, the clock and the compiler flags; judge the targets."""

from __future__ import annotations

import math
import os
import shutil
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ..errors import InputError
from . import checkout
from .agreement import check_agreement, reference_trajectories
from .clock import measure_clock_ghz
from .config import ALL_CONTENDERS, DT, MODEL, PARAMS, PARTS, USER_REFERENCES, Settings
from .contender import (
    BuildContext,
    Contender,
    ContenderUnavailable,
    gearsym_contenders,
    user_contenders,
)
from .flags import measure_flags
from .flops import contender_flops, flop_analysis
from .machine import loadavg, machine_info
from .native import compile_shared
from .report import BenchReport, ContenderResult
from .setup_timing import run_setup_probe, time_cli, time_derive
from .targets import TargetSpec, evaluate_targets, load_targets
from .timing import calibrate, time_rounds


def _stderr_progress(msg: str) -> None:
    print(f"gearsym bench: {msg}", file=sys.stderr, flush=True)


def run_bench(settings: Settings | None = None, contenders: Sequence[str] | None = None,
              skip: Sequence[str] = (), command: str = "gearsym bench",
              progress: Callable[[str], None] | None = _stderr_progress,
              workdir: str | os.PathLike | None = None) -> BenchReport:
    """Build, check and time the contenders; measure the CLI, the derivation and the flags.

    Parameters
    ----------
    settings
        :class:`~gearsym.bench.config.Settings` (default :meth:`Settings.full`).
    contenders
        keys of :data:`~gearsym.bench.config.ALL_CONTENDERS` to run (default all);
        ``gearsym`` is always run (it is the reference).
    skip
        parts of :data:`~gearsym.bench.config.PARTS` not to measure.
    command
        the command line recorded in the report.
    progress
        called with one line per stage (default: stderr).
    workdir
        where the contenders' C is written and compiled (default: a temporary directory,
        removed afterwards).

    Returns
    -------
    BenchReport

    Raises
    ------
    InputError
        an unknown contender or part.
    CheckoutMissing
        the package is not in a source checkout (the contenders and the targets live in its
        ``benchmarks/`` directory).
    """
    settings = settings or Settings.full()
    keys = list(ALL_CONTENDERS if not contenders else contenders)
    unknown = sorted(set(keys) - set(ALL_CONTENDERS))
    if unknown:
        raise InputError(f"unknown contender(s) {', '.join(unknown)} "
                         f"(known: {', '.join(ALL_CONTENDERS)})")
    bad = sorted(set(skip) - set(PARTS))
    if bad:
        raise InputError(f"unknown part(s) to skip {', '.join(bad)} (known: {', '.join(PARTS)})")
    if "gearsym" not in keys:
        keys.append("gearsym")
    for user, ref in USER_REFERENCES.items():  # a user path is timed with its reference
        if user in keys and ref not in keys:
            keys.append(ref)
    builders = checkout.contenders().BUILDERS
    targets = load_targets(checkout.targets_file())
    say = progress or (lambda _m: None)
    t_start = time.perf_counter()
    if workdir is None:
        with tempfile.TemporaryDirectory(prefix="gearsym-bench-") as d:
            return _run(settings, keys, skip, command, say, Path(d), t_start, builders, targets)
    return _run(settings, keys, skip, command, say, Path(workdir), t_start, builders, targets)


def _run(settings: Settings, keys: list[str], skip: Sequence[str], command: str,
         say: Callable[[str], None], work: Path, t_start: float,
         builders: dict[str, Callable[[BuildContext], Contender]],
         targets: list[TargetSpec]) -> BenchReport:
    from .. import build
    from ..model import load_model
    from ..params import load_params

    machine = machine_info()
    clock = machine["cpu_mhz"] / 1000.0 if math.isfinite(machine["cpu_mhz"]) else math.nan
    params = load_params(PARAMS)
    say("loading gearsym's gear4 (compile cache)")
    model = load_model(MODEL, backend="c")
    p = model.pack(params)
    # the generated C as loaded (others may regenerate it while the benchmark runs)
    snap = work / "snapshot"
    snap.mkdir(exist_ok=True)
    c_src = Path(shutil.copy2(model.c_source, snap))
    shutil.copy2(model.c_source.with_suffix(".h"), snap)
    skipped: dict[str, str] = {}
    failed: dict[str, str] = {}

    say("set-up probe: derivation and code generation in a fresh interpreter")
    probe = run_setup_probe(work)
    # gearsym's own compile, with the runtime's flags, into the work dir
    cc = build.compiler()
    gflags = build.flags(cc)
    g_compile = compile_shared(c_src, work / "gear4_runtime.so",
                               [f for f in gflags if f not in ("-fPIC", "-shared")],
                               include=[snap])
    g_setup = {"derive": probe["derive_s"], "codegen": probe["gearsym_codegen_s"],
               "compile": g_compile}

    ctx = BuildContext(params, model, p, work, probe)
    built: list[Contender] = []
    for key in keys:
        say(f"building {key}")
        if key not in builders:   # gearsym's own, built below
            continue
        try:
            built.append(builders[key](ctx))
        except ContenderUnavailable as why:
            skipped[key] = str(why)
        except Exception as err:  # noqa: BLE001 - one broken contender must not stop the run
            failed[key] = f"{type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''}"
    threads = [int(k[len("gearsym-ens"):]) for k in keys if k.startswith("gearsym-ens")]
    built = (gearsym_contenders(model, p, g_setup, threads)
             + user_contenders(model, params, g_setup, keys) + built)

    # --- agreement before timing
    every = max(1, settings.check_steps // 100)
    say(f"agreement check over {settings.check_steps} steps ({settings.check_steps * DT:g} s)")
    refs = reference_trajectories(model, p, settings.check_steps, every)
    agreements = {a.key: a for a in check_agreement(built, refs, settings.check_steps, every)}
    timed = []
    for c in built:
        a = agreements[c.key]
        if a.ok:
            timed.append(c)
        else:
            failed[c.key] = (f"disagrees with {a.reference}: error {a.error:.3g} > "
                             f"tolerance {a.tolerance:.0e}; not timed")

    # --- timing
    say("calibrating")
    steps = {c.key: calibrate(c, settings) for c in timed}
    samples = time_rounds(timed, steps, settings.rounds, say, cpu=settings.cpu)

    say("measuring the effective clock (dependent imul chain)")
    measured_clock = measure_clock_ghz(work)
    machine["measured_clock_ghz"] = measured_clock
    flops = flop_analysis(probe, ctx.op_counts.get("casadi-c"), clock, measured_clock)
    results = [ContenderResult(c.key, c.label, c.unit, samples.get(c.key, []),
                               steps.get(c.key, 0), c.setup_s, contender_flops(c.key, flops),
                               c.note, agreements.get(c.key), dict(c.stats)) for c in built]

    system: dict[str, Any] = {"setup_probe": probe}
    if "cli" in skip:
        skipped["cli"] = "skipped (--skip cli)"
    else:
        say("timing gearsym --help and gearsym simulate (subprocesses)")
        system["cli"] = time_cli(settings)
    if "derive" in skip:
        skipped["derive"] = "skipped (--skip derive)"
    else:
        say("timing build_artifacts() (every variant) in a subprocess")
        system["derive"] = time_derive(settings)
    flag_info: dict[str, Any] = {}
    if "flags" in skip:
        skipped["flags"] = "skipped (--skip flags)"
    else:
        say("compiler flags: compiling generated gear4.c with each flag set")
        flag_info = measure_flags(model, p, work, settings, progress=say, source=c_src)

    report = BenchReport(machine, command, settings.to_dict(), results, skipped, failed,
                         flops, system, flag_info, [])
    report.machine["loadavg_end"] = loadavg()
    report.targets = evaluate_targets(report, targets)
    report.wall_s = time.perf_counter() - t_start
    return report
