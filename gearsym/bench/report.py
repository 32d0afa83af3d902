"""The report of a run: its results (``to_dict`` for JSON) and the markdown text."""

from __future__ import annotations

import math
import statistics
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from .agreement import Agreement
from .config import ALL_CONTENDERS, DT, MODEL, PARAMS, PARTS
from .targets import Target


@dataclass
class ContenderResult:
    """Timings of one contender (ns per RK4 step, or per member-step for ensembles)."""

    key: str
    label: str
    unit: str
    samples_ns: list[float]
    steps_per_call: int
    setup_s: dict[str, float]
    flops: dict[str, Any] | None
    note: str
    agreement: Agreement | None
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def median_ns(self) -> float:
        return statistics.median(self.samples_ns) if self.samples_ns else math.nan

    @property
    def min_ns(self) -> float:
        return min(self.samples_ns) if self.samples_ns else math.nan

    @property
    def max_ns(self) -> float:
        return max(self.samples_ns) if self.samples_ns else math.nan

    def to_dict(self) -> dict[str, Any]:
        return {"key": self.key, "label": self.label, "unit": self.unit,
                "median_ns": self.median_ns, "min_ns": self.min_ns, "max_ns": self.max_ns,
                "samples_ns": self.samples_ns, "steps_per_call": self.steps_per_call,
                "setup_s": self.setup_s, "flops": self.flops, "note": self.note,
                "agreement": self.agreement.to_dict() if self.agreement else None,
                "stats": self.stats}


@dataclass
class BenchReport:
    """Everything one ``gearsym bench`` run measured (``to_dict`` for JSON, ``to_markdown``)."""

    machine: dict[str, Any]
    command: str
    settings: dict[str, Any]
    contenders: list[ContenderResult]
    skipped: dict[str, str]
    failed: dict[str, str]
    flops: dict[str, Any]
    system: dict[str, Any]
    flags: dict[str, Any]
    targets: list[Target]
    wall_s: float = math.nan

    def result(self, key: str) -> ContenderResult | None:
        for c in self.contenders:
            if c.key == key:
                return c
        return None

    def to_dict(self) -> dict[str, Any]:
        """The report as JSON data; every figure (contender, target, flag set) names the CPU
        it was measured on (``cpu``: :func:`~gearsym.bench.machine.cpu_label`)."""
        cpu = self.machine.get("cpu_label", self.machine.get("cpu", "unknown"))
        flags = dict(self.flags)
        if flags.get("sets"):
            flags["sets"] = {k: {**v, "cpu": cpu} for k, v in flags["sets"].items()}
        return {"machine": self.machine, "command": self.command, "settings": self.settings,
                "contenders": [{**c.to_dict(), "cpu": cpu} for c in self.contenders],
                "skipped": self.skipped, "failed": self.failed, "flops": self.flops,
                "system": self.system, "flags": flags,
                "targets": [{**t.to_dict(), "cpu": cpu} for t in self.targets],
                "wall_s": self.wall_s}

    def to_markdown(self) -> str:
        return format_markdown(self)


def _ns(v: float) -> str:
    if not math.isfinite(v):
        return "—"
    if v >= 1e6:
        return f"{v / 1e6:.2f} ms"
    if v >= 1e4:
        return f"{v / 1e3:.1f} µs"
    if v >= 1e3:
        return f"{v / 1e3:.2f} µs"
    return f"{v:.1f}"


def _s(v: float | None) -> str:
    if v is None or not math.isfinite(v):
        return "—"
    if v == 0:
        return "0"
    return f"{v:.3g}"


def _flops_cell(key: str, fl: Mapping[str, Any] | None) -> str:
    if not fl:
        return "—"
    rhs = fl["rhs"]
    cell = f"{rhs['arith']} (+{rhs['transcendental']} sin/cos)"
    if key.startswith("gearsym"):
        cell = f"{rhs['arith']} state-level, 0 sin/cos"
    return cell


def format_markdown(r: BenchReport) -> str:
    """The report as markdown: machine, table, flops, targets, system timings, flags."""
    m = r.machine
    cpu = m.get("cpu_label", m.get("cpu", "unknown"))
    isa = " ".join(m.get("cpu_id", {}).get("isa", m.get("simd", [])))
    lines = [f"### gearsym bench — {m['date']}", "",
             f"- CPU: {cpu}; {m['cpu_mhz']:.0f} MHz per /proc/cpuinfo; {isa}; "
             f"{m['compiler']}; Python {m['python']}. Every figure below was measured on "
             "this CPU.",
             f"- command: `{r.command}`; model `{MODEL}`, parameters `{PARAMS}`, RK4 dt = {DT}, "
             f"from rest; {r.settings['rounds']} interleaved rounds; total wall "
             f"{r.wall_s:.0f} s",
             "- versions: " + ", ".join(f"{k} {v}" for k, v in m["versions"].items()),
             f"- gearsym's runtime flags: `{m.get('runtime_flags', '')}`; load average "
             f"{m.get('loadavg_start', math.nan):.2f} at the start, "
             f"{m.get('loadavg_end', math.nan):.2f} at the end (the machine is shared)",
             *([f"- **tiny mode** (`--steps {r.settings['fixed_steps']}`): the per-call overhead "
                "dominates; these numbers test the harness, they are not a benchmark"]
               if r.settings.get("fixed_steps") else []),
             "",
             "| contender | ns/step median | min | max | ÷ gearsym (medians) | ÷ gearsym (minima) "
             "| set-up s (derive / codegen / compile) | RHS flops | agrees (error) |",
             "|---|---:|---:|---:|---:|---:|---|---|---|"]
    g = r.result("gearsym")
    g_med = g.median_ns if g is not None else math.nan
    g_min = g.min_ns if g is not None else math.nan
    for c in r.contenders:
        ratio = c.median_ns / g_med if math.isfinite(g_med) and c.samples_ns else math.nan
        ratio_min = c.min_ns / g_min if math.isfinite(g_min) and c.samples_ns else math.nan
        su = c.setup_s
        setup = " / ".join(_s(su.get(k)) for k in ("derive", "codegen", "compile"))
        agree = "—"
        if c.agreement is not None:
            agree = f"{'yes' if c.agreement.ok else 'NO'} ({c.agreement.error:.1e})"
        label = c.label
        if c.unit != "step":
            label += " [ns per member-step]"
        if c.key.startswith("scipy") and c.stats:
            label += f" [nfev {c.stats.get('nfev')} over {c.stats.get('span_s'):g} s]"
        lines.append(f"| {label} | {_ns(c.median_ns)} | {_ns(c.min_ns)} | {_ns(c.max_ns)} | "
                     f"{ratio:.3g} | {ratio_min:.3g} | {setup} | {_flops_cell(c.key, c.flops)} | "
                     f"{agree} |"
                     if math.isfinite(ratio) else
                     f"| {label} | — | — | — | — | — | {setup} | {_flops_cell(c.key, c.flops)} | "
                     f"{agree} |")
    for key, why in r.skipped.items():
        if key in ALL_CONTENDERS:
            lines.append(f"| {key}: skipped — {why} | | | | | | | | |")
    for key, why in r.failed.items():
        lines.append(f"| {key}: FAILED — {why} | | | | | | | | |")
    clock = ("the calling thread's CPU time (--cpu; multi-threaded ensembles: wall time)"
             if r.settings.get("cpu") else "wall time")
    lines += ["", f"ns/step: {clock} of one call / steps (ensembles: / steps / members; SciPy: "
              "/ (span / dt)). ÷ gearsym: this row's median (minimum) over gearsym's single-"
              "trajectory median (minimum); the minima are the least disturbed rounds. "
              "Set-up: derive = the equations (SymPy, cold subprocess; CasADi: building the SX "
              "graph), codegen = printing C (and CasADi), compile = C compiler or numba JIT. "
              "RHS flops: arithmetic operations of one right-hand side (count_ops of the CSE'd "
              "SymPy expressions; CasADi's SX instructions for the hand-written formulas; '—' for "
              "the hand-written Python/NumPy/numba right-hand sides, which use the CasADi row's "
              "formulas with the parameter-only terms computed once)."]
    fl = r.flops
    if fl:
        lines += ["", "#### Arithmetic per RK4 step and the scalar limit", ""]
        lines.append(f"Assumptions: {fl['flops_per_cycle']} scalar double FP instructions per "
                     "cycle (two FMA-capable ports, one add, multiply or fused multiply-add "
                     "each: a fused multiply-add is two flops in one instruction, and only "
                     "gearsym's C has them, written out; the compiler contracts nothing; no "
                     "SIMD; a core with a third FP-add port could do up to 1.5x better); clock "
                     f"{fl['clock_ghz']:.2f} GHz from /proc/cpuinfo ('cpu MHz', nominal in "
                     f"this VM) and {fl['measured_clock_ghz']:.2f} GHz measured (a chain of "
                     "dependent imul, 3 cycles each: the clock the code really runs at); "
                     "4 RHS evaluations + "
                     f"{fl['rk4_combination_flops']} flops of RK4 combination per step; "
                     "transcendental calls, compares, selects, loads and stores are not counted.")
        lines += ["", "| code | flops / RHS | sin/cos / RHS | flops / step | cycles / step | "
                  "limit ns/step (cpuinfo clock) | limit ns/step (measured clock) | "
                  "measured ÷ limit (measured clock) |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|"]
        for key, name in (("gearsym", "gearsym (state level + excitations + rotations)"),
                          ("sympy-c", "SymPy CSE C (plain)"),
                          ("casadi-c", "CasADi SX (hand-written)")):
            if key not in fl:
                continue
            e = fl[key]
            res = r.result(key)
            lim = e["limit_ns_measured"] if math.isfinite(e["limit_ns_measured"]) else \
                e["limit_ns"]
            meas = res.median_ns / lim if res is not None and res.samples_ns else math.nan
            lines.append(f"| {name} | {e['rhs']['arith']} | {e['rhs']['transcendental']} | "
                         f"{e['per_step_arith']} | {e['limit_cycles']:.0f} | "
                         f"{e['limit_ns']:.1f} | {e['limit_ns_measured']:.1f} | {_s(meas)} |")
        ge = fl.get("gearsym")
        if ge:
            lines.append("")
            lines.append(f"gearsym per step: 4 × {ge['rhs']['arith']} (state level) + 2 × "
                         f"{ge['excitation']['arith']} (excitations at t+h/2, t+h) + 2 × "
                         f"{ge['rotation_flops']} (phasor rotations) + "
                         f"{fl['rk4_combination_flops']} = {ge['per_step_arith']} flops, "
                         f"{ge.get('per_step_fma', 0)} of them fused multiply-adds (so "
                         f"{ge['per_step_arith'] - ge.get('per_step_fma', 0)} FP instructions), "
                         "no sin/cos (the phasors are rotated, resynchronised every 256 steps); "
                         "an 8-wide (AVX-512) ensemble has the floor "
                         f"{ge['limit_ns_ensemble_avx512_measured']:.1f} ns per member-step at "
                         "the measured clock. The plain and CasADi codes also call "
                         "sin/cos 4 × 7 times per step.")
    lines += ["", "#### Targets", "", "Verdicts on the medians; the minima over the "
              "rounds are shown for comparison (on a loaded machine they are the fairer "
              "estimate).", "",
              "| target | measured (medians) | on minima | required | verdict |",
              "|---|---:|---:|---:|---|"]
    for t in r.targets:
        meas = f"{t.measured:.3g} {t.unit}" if math.isfinite(t.measured) else "—"
        mmin = f"{t.measured_min:.3g} {t.unit}" if math.isfinite(t.measured_min) else "—"
        req = f"{'≥' if t.higher_is_better else '<'} {t.target:g} {t.unit}"
        lines.append(f"| {t.name} | {meas} | {mmin} | {req} | {t.verdict} |")
    sysd = r.system
    lines += ["", "#### Command line and derivation", ""]
    cli = sysd.get("cli")
    if cli:
        h = cli.get("help_s", {})
        lines.append(f"- `{cli['command']} --help`: median {_s(h.get('median'))} s "
                     f"(min {_s(h.get('min'))}, max {_s(h.get('max'))}, n = {h.get('n')})")
        s = cli.get("simulate_s")
        if s:
            lines.append(f"- `{s['command']}` (warm cache): median {_s(s['median'])} s "
                         f"(min {_s(s['min'])}, max {_s(s['max'])}, n = {s['n']}; first run "
                         f"{_s(s['first_s'])} s)")
        elif "simulate_error" in cli:
            lines.append(f"- gearsym simulate FAILED: {cli['simulate_error']}")
    der = sysd.get("derive")
    if der:
        if "build_artifacts_s" in der:
            cpu = (f", {_s(der['build_artifacts_cpu_s'])} CPU s with the pool's workers"
                   if "build_artifacts_cpu_s" in der else "")
            lines.append(f"- `build_artifacts()` (every variant, C, CasADi, audit; "
                         f"PYTHONHASHSEED=0): {_s(der['wall_s'])} s wall in a fresh "
                         f"interpreter ({_s(der['build_artifacts_s'])} s in the call{cpu}, "
                         f"{der.get('n_files')} files)")
            if "grc750_s" in der:
                lines.append(f"- grc750, the three-stage gearbox (22 states, 8 meshes), "
                             f"derived on demand after it: {_s(der['grc750_s'])} s wall, "
                             f"{_s(der['grc750_cpu_s'])} CPU s")
            elif "grc750_error" in der:
                lines.append(f"- grc750 derivation FAILED: {der['grc750_error']}")
        elif "error" in der and "model_jobs_s" in der:
            lines.append(f"- `build_artifacts()` FAILED ({der['error']}); the model jobs alone "
                         f"({der['n_models']} shipped models, serially): "
                         f"{_s(der['model_jobs_s'])} s, {_s(der['wall_s'])} s wall with "
                         "interpreter start")
        elif "error" in der:
            lines.append(f"- derivation FAILED: {der['error']}")
    pr = sysd.get("setup_probe")
    if pr:
        lines.append(f"- set-up probe (gear4, cold interpreter): importing SymPy and the "
                     f"derivation {_s(pr['import_s'])} s (not in the table), Lagrange's "
                     f"equations {_s(pr['derive_s'])} s, gearsym codegen (lower + C + CasADi) "
                     f"{_s(pr['gearsym_codegen_s'])} s, plain codegen (lower + cse + ccode) "
                     f"{_s(pr['sympy_codegen_s'])} s")
    for key, why in r.skipped.items():
        if key in PARTS:
            lines.append(f"- {key}: {why}")
    fi = r.flags
    if fi and fi.get("sets"):
        lines += ["", f"#### Compiler flags (generated gear4.c, compiled here; CPU: {cpu})", "",
                  f"All sets add `{fi.get('base_flags', '')} -fPIC -shared`. Single: "
                  "gear4_rk4 ns/step; ensemble: gear4_rk4_ensemble, 256 members, 1 thread, "
                  "ns per member-step; medians over interleaved rounds"
                  + (" (the thread's CPU time, --cpu)" if r.settings.get("cpu") else
                     " (wall clock)") + "; 2 threads: the same ensemble on two threads (wall "
                  "clock), and its throughput ÷ the single run's.", "",
                  "| set | flags | single ns/step | ensemble ns/member-step | 2 threads "
                  "ns/member-step | 2 threads ÷ single | ensemble == single bitwise | "
                  "compile s |", "|---|---|---:|---:|---:|---:|---|---:|"]
        for name, e in fi["sets"].items():
            if "error" in e:
                lines.append(f"| {name} | `{e['flags']}` | failed: {e['error']} | | | | | |")
                continue
            if "not_measured" in e:
                lines.append(f"| {name} | `{e['flags']}` | not measured | not measured | "
                             f"not measured | | {e['not_measured']} | {e['compile_s']:.2f} |")
                continue

            def cell(d: dict) -> str:
                if not d:
                    return "not measured"
                return (f"{_ns(d['median'])} ({_ns(d['min'])}–{_ns(d['max'])})")

            sn, en, e2 = (e.get(k, {}) for k in ("single_ns", "ensemble_ns", "ensemble2_ns"))
            gain = f"{sn['median'] / e2['median']:.2f}×" if sn and e2 else ""
            lines.append(f"| {name} | `{e['flags']}` | {cell(sn)} | {cell(en)} | {cell(e2)} | "
                         f"{gain} | {'yes' if e['ensemble_equals_single'] else 'no'} | "
                         f"{e['compile_s']:.2f} |")
        if "fastest_single" in fi:
            lines += ["", f"Fastest single trajectory: **{fi['fastest_single']}**; fastest "
                      f"ensemble: **{fi['fastest_ensemble']}**. Among the sets that keep every "
                      "ensemble member bit-identical to its single run: single "
                      f"**{fi['fastest_single_exact']}**, ensemble "
                      f"**{fi['fastest_ensemble_exact']}**. The runtime compiles with "
                      f"`{fi['runtime_default']}`."]
    return "\n".join(lines) + "\n"
