"""``gearsym reproduce``: the paper's studies for the printed and the corrected equations.

Every study of the paper (Figs. 3–10) is simulated with RK4 in C for ``gear4-paper`` (eqs.
16–19 as printed) and ``gear4`` (Lagrange's equations under the same no-slip constraint), side
by side. For each conclusion of the paper (abstract and section 4) a number is measured that
tests it, and the report says whether the conclusion holds for each variant. It also
summarises the audit (read from ``generated/audit.json``: nothing is derived here) and ranks
the printed errors by how much each, switched on alone, changes the results.
"""

from __future__ import annotations

import json
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import _manifest
from .errors import InputError
from .fileio import atomic_write, save_figure
from .model import Model, load_model
from .params import Params, load_params
from .run import Run
from .simulation import simulate
from .spectra import Spectrum, amplitude_spectrum, broadband_level, find_peaks

VARIANTS = ("gear4-paper", "gear4")
STAGES = ("excitations", "gear6", "fig5", "fig6", "fig7", "fig8", "fig9a", "fig9b", "fig10",
          "conclusions", "printed errors")
#: a spectral line counts as a distinct peak down to this fraction of the largest one (the
#: numerical noise floor of the runs is ~1e-12 of it), and 10x above the local noise floor
PEAK_REL_HEIGHT = 1e-5
EXCITATIONS = {"gust (T_0)": "T_0", "transmission error (e_0)": "e_0",
               "mesh-stiffness variation (K_0)": "K_0", "back-EMF (T_j)": "T_j"}


@dataclass
class Settings:
    """Integration and analysis settings of the reproduction."""

    t_end: float = 1000.0
    dt: float = 0.01
    every: int = 5
    discard: float = 500.0
    window: str = "hann"

    def __post_init__(self) -> None:
        if not (np.isfinite(self.t_end) and np.isfinite(self.dt) and self.dt > 0
                and self.t_end > self.discard >= 0):
            raise InputError("need t_end > discard >= 0 and dt > 0 (finite)")
        if int(self.every) != self.every or self.every < 1:
            raise InputError(f"every must be a positive integer, got {self.every!r}")
        # the spectra need uniform samples: the record must end on the output grid
        dt_out = self.dt * self.every
        n = round(self.t_end / dt_out)
        if abs(n * dt_out - self.t_end) > 1e-9 * self.t_end:
            raise InputError(f"t_end = {self.t_end:g} s is not a whole number of output "
                             f"intervals dt * every = {dt_out:g} s (e.g. {n * dt_out:g})")


@dataclass
class Conclusion:
    """One conclusion of the paper, the number that tests it, and the verdict per variant."""

    key: str
    claim: str
    measure: str
    values: dict[str, dict[str, float]] = field(default_factory=dict)
    holds: dict[str, bool] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {"key": self.key, "claim": self.claim, "measure": self.measure,
                "values": self.values, "holds": self.holds}


@dataclass
class Reproduction:
    """What ``reproduce`` produced: the report, the figures and every measured number."""

    out_dir: Path
    report: Path
    figures: list[Path]
    conclusions: list[Conclusion]
    error_effects: dict[str, float]
    wall_time_s: float

    def to_dict(self) -> dict[str, Any]:
        return {"out_dir": str(self.out_dir), "report": str(self.report),
                "figures": [str(f) for f in self.figures],
                "conclusions": [c.to_dict() for c in self.conclusions],
                "error_effects": self.error_effects, "wall_time_s": self.wall_time_s}


class _Runner:
    """Simulations with a cache and a progress bar."""

    def __init__(self, settings: Settings, progress: bool) -> None:
        self.s = settings
        self.models: dict[str, Model] = {v: load_model(v) for v in (*VARIANTS, "gear6")}
        self.cache: dict[tuple, Run] = {}
        self.bar = None
        if progress:
            from tqdm import tqdm

            self.bar = tqdm(total=len(STAGES), desc="reproduce", unit="study", file=sys.stderr,
                            leave=False)

    def stage(self, name: str) -> None:
        """Mark the end of one stage on the progress bar."""
        if self.bar is not None:
            self.bar.set_postfix_str(name)
            self.bar.update(1)

    def run(self, variant: str, params: Params, switches: dict | None = None) -> Run:
        key = (variant, tuple(sorted(params.items())), tuple(sorted((switches or {}).items())))
        if key not in self.cache:
            # gear6's mesh mode (about 50 Hz with the assumed K_m0) is beyond RK4's stability
            # limit at dt = 0.01 s; it runs at a fifth of the step, sampled on the same grid
            k = 5 if variant == "gear6" else 1
            model = self.models[variant]
            if switches:
                model = model.with_switches(**switches)
            self.cache[key] = simulate(model, params, t_end=self.s.t_end,
                                       dt=self.s.dt / k, every=self.s.every * k)
        return self.cache[key]

    def spectrum(self, run: Run, signal: str) -> Spectrum:
        return amplitude_spectrum(run.signal(signal), self.s.dt * self.s.every,
                                  discard=self.s.discard, window=self.s.window,
                                  detrend="linear")

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _steady(run: Run, signal: str, discard: float) -> np.ndarray:
    y = run.signal(signal)[run.t >= run.t[0] + discard]
    tt = run.t[run.t >= run.t[0] + discard]
    return y - np.polyval(np.polyfit(tt, y, 1), tt)


# ---------------------------------------------------------------------------------- figures
def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _figure_cases(runner: _Runner, cases: list[tuple[str, Params]], signal: str, title: str,
                  path: Path, time_series: bool = True) -> Path:
    plt = _plt()
    rows = len(cases) * (2 if time_series else 1)
    fig, axes = plt.subplots(rows, len(VARIANTS), figsize=(11, 2.3 * rows), squeeze=False)
    for j, v in enumerate(VARIANTS):
        r = 0
        for label, params in cases:
            run = runner.run(v, params)
            if time_series:
                ax = axes[r, j]
                ax.plot(run.t, run.signal(signal), lw=0.6)
                ax.set_title(f"{v}: {label}", fontsize=9)
                ax.set_xlabel("t [s]", fontsize=8)
                ax.set_ylabel(signal, fontsize=8)
                r += 1
            ax = axes[r, j]
            spec = runner.spectrum(run, signal)
            peaks = find_peaks(spec, rel_height=PEAK_REL_HEIGHT)
            spec.plot(ax=ax, peaks=peaks)
            ax.set_xlim(0, 2.0)
            ax.set_title(f"{v}: {label} — spectrum, {len(peaks)} peaks", fontsize=9)
            r += 1
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def _figure_excitations(runner: _Runner, path3: Path, path4: Path) -> list[Path]:
    plt = _plt()
    run = runner.run("gear4", load_params("table1"))
    out = []
    for name, label, path in (("K_m", "mesh stiffness K_m(t) [N/m] (eq. 1)", path3),
                              ("T_t", "turbine torque T_t(t) [N m] (eq. 3)", path4)):
        y = run.signal(name)
        fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 3))
        sel = run.t <= 40.0
        a1.plot(run.t[sel], y[sel], lw=0.8)
        a1.set_xlabel("t [s]")
        a1.set_ylabel(name)
        a1.set_title(label, fontsize=9)
        spec = amplitude_spectrum(y, runner.s.dt * runner.s.every, window="flattop")
        spec.plot(ax=a2, peaks=find_peaks(spec))
        a2.set_xlim(0, 3.0)
        a2.set_title("spectrum", fontsize=9)
        fig.tight_layout()
        save_figure(fig, path, dpi=110)
        plt.close(fig)
        out.append(path)
    return out


def _figure_gear6(runner: _Runner, path: Path) -> Path:
    """The 6-DOF model (no constraint): the drivetrain actually rotates."""
    plt = _plt()
    fig, axes = plt.subplots(2, 2, figsize=(11, 5))
    for j, (label, name) in enumerate((("Table 1", "fig5-low"), ("damping x10", "fig5-x10"))):
        run = runner.run("gear6", load_params(name))
        ax = axes[0, j]
        ax.plot(run.t, run.signal("theta1_dot"), lw=0.7, label="theta1_dot")
        ax.plot(run.t, run.signal("theta4_dot"), lw=0.7, label="theta4_dot")
        ax.set_title(f"gear6: {label}", fontsize=9)
        ax.set_xlabel("t [s]", fontsize=8)
        ax.legend(fontsize=7)
        ax = axes[1, j]
        spec = runner.spectrum(run, "theta4_dot")
        spec.plot(ax=ax, peaks=find_peaks(spec, rel_height=PEAK_REL_HEIGHT))
        ax.set_xlim(0, 2.0)
        ax.set_title(f"gear6: {label} - spectrum of theta4_dot", fontsize=9)
    fig.suptitle("The 6-DOF model without the no-slip constraint rotates (reference)")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


def _bar(path: Path, title: str, data: dict[str, dict[str, float]], ylabel: str) -> Path:
    plt = _plt()
    keys = list(next(iter(data.values())).keys())
    fig, ax = plt.subplots(figsize=(9, 3.5))
    w = 0.8 / len(data)
    for i, (series, vals) in enumerate(data.items()):
        ax.bar(np.arange(len(keys)) + i * w, [vals[k] for k in keys], w, label=series)
    ax.set_xticks(np.arange(len(keys)) + 0.4 - w / 2)
    ax.set_xticklabels(keys, rotation=15, fontsize=8)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------------- studies
def _n_peaks(runner: _Runner, run: Run, signal: str) -> int:
    return len(find_peaks(runner.spectrum(run, signal), rel_height=PEAK_REL_HEIGHT))


def _conclusions(runner: _Runner) -> list[Conclusion]:
    t1, t2 = load_params("fig5-low"), load_params("fig5-x10")
    tab2 = load_params("table2")
    out = []

    c = Conclusion("damping", "lightly damped oscillations induce an extra harmonic in the "
                   "generator, suppressed at higher damping (Figs. 5-6)",
                   "number of distinct spectral peaks of theta4_dot after the transient")
    for v in VARIANTS:
        lo, hi = _n_peaks(runner, runner.run(v, t1), "theta4_dot"), \
            _n_peaks(runner, runner.run(v, t2), "theta4_dot")
        c.values[v] = {"low damping (Table 1)": lo, "damping x10": hi}
        c.holds[v] = lo > hi
    out.append(c)

    b6, b12 = load_params("fig7-beta-pi6"), load_params("fig7-beta-pi12")
    c = Conclusion("helix-turbine", "big helix angles induce heavy nonlinear vibrations in the "
                   "turbine, which might lead to tooth separation (Fig. 7)",
                   "distinct spectral peaks of theta1_dot (harmonics and combination tones) "
                   "and tooth separations (contact losses) after the transient")
    for v in VARIANTS:
        r6, r12 = runner.run(v, b6), runner.run(v, b12)
        s6 = r6.contact(discard=runner.s.discard).separations
        s12 = r12.contact(discard=runner.s.discard).separations
        p6, p12 = _n_peaks(runner, r6, "theta1_dot"), _n_peaks(runner, r12, "theta1_dot")
        c.values[v] = {"peaks beta=pi/6": p6, "peaks beta=pi/12": p12,
                       "separations beta=pi/6": s6, "separations beta=pi/12": s12}
        c.holds[v] = p6 > p12 or s6 > s12
    out.append(c)

    c = Conclusion("helix-generator", "small helix angles induce noisy (stochastic) dynamics "
                   "in the generator (Fig. 8)",
                   "broadband level of the theta4_dot spectrum (median amplitude away from "
                   "the peaks)")
    for v in VARIANTS:
        l6 = broadband_level(runner.spectrum(runner.run(v, b6), "theta4_dot"))
        l12 = broadband_level(runner.spectrum(runner.run(v, b12), "theta4_dot"))
        c.values[v] = {"beta=pi/6": l6, "beta=pi/12": l12}
        c.holds[v] = l12 > l6
    out.append(c)

    f05, f5 = load_params("fig9-fm-0.05"), load_params("fig9-fm-0.5")
    c = Conclusion("mesh-frequency", "a smaller mesh frequency induces extra noise in the "
                   "generator, with little effect on the turbine (Fig. 9)",
                   "broadband level of theta4_dot and of theta1_dot spectra")
    for v in VARIANTS:
        g05 = broadband_level(runner.spectrum(runner.run(v, f05), "theta4_dot"))
        g5 = broadband_level(runner.spectrum(runner.run(v, f5), "theta4_dot"))
        u05 = broadband_level(runner.spectrum(runner.run(v, f05), "theta1_dot"))
        u5 = broadband_level(runner.spectrum(runner.run(v, f5), "theta1_dot"))
        c.values[v] = {"generator f_m=0.05": g05, "generator f_m=0.5": g5,
                       "turbine f_m=0.05": u05, "turbine f_m=0.5": u5}
        c.holds[v] = g05 > g5
    out.append(c)

    i02, i2 = load_params("fig10-fi-0.02"), load_params("fig10-fi-0.2")
    c = Conclusion("external-frequency", "a higher external (gust) frequency makes the turbine "
                   "response more nonlinear (Fig. 10)",
                   "distinct spectral peaks of theta1_dot")
    for v in VARIANTS:
        a, b = _n_peaks(runner, runner.run(v, i02), "theta1_dot"), \
            _n_peaks(runner, runner.run(v, i2), "theta1_dot")
        c.values[v] = {"f_i=0.02": a, "f_i=0.2": b}
        c.holds[v] = b > a
    out.append(c)

    c = Conclusion("gust-dominates", "the external excitation (wind gust) influences the "
                   "turbine more than the internal excitations: transmission error, mesh-"
                   "stiffness variation and back-EMF (abstract, section 4)",
                   "one-at-a-time ablation on Table 2: variance of theta1_dot (after the "
                   "transient, detrended) with only that excitation on, as a share of the sum")
    none = {k: 0.0 for k in EXCITATIONS.values()}
    for v in VARIANTS:
        var = {}
        for label, name in EXCITATIONS.items():
            p = tab2.replace(**{k: (tab2[k] if k == name else 0.0) for k in none})
            var[label] = float(np.var(_steady(runner.run(v, p), "theta1_dot",
                                              runner.s.discard)))
        tot = sum(var.values()) or 1.0
        c.values[v] = {k: x / tot for k, x in var.items()}
        g = c.values[v]["gust (T_0)"]
        c.holds[v] = all(g > x for k, x in c.values[v].items() if k != "gust (T_0)")
    out.append(c)
    return out


def _error_effects(runner: _Runner) -> tuple[dict[str, float], list[dict]]:
    """Each printed error of gear4-paper switched on alone (all others repaired)."""
    m = runner.models["gear4-paper"]
    sw = list(m.switch_names)
    p = load_params("table1")
    base = runner.run("gear4-paper", p, {s: 0.0 for s in sw})
    y0 = {sig: _steady(base, sig, runner.s.discard) for sig in ("theta1_dot", "theta4_dot")}
    full = runner.run("gear4", p)
    check = float(np.max(np.abs(base.x - full.x)))
    effects = {}
    for s in sw + ["all"]:
        on = {k: (1.0 if (k == s or s == "all") else 0.0) for k in sw}
        r = runner.run("gear4-paper", p, on)
        eff = 0.0
        for sig, y in y0.items():
            eff = max(eff, float(np.sqrt(np.mean((_steady(r, sig, runner.s.discard) - y) ** 2))
                                 / (np.std(y) or 1.0)))
        effects[s] = eff
    return effects, [{"name": s["name"], "finding": s.get("finding", ""),
                      "description": s.get("description", "")} for s in m.switch_info] + [
        {"name": "_check", "finding": "", "description": f"max |gear4-paper(all off) - gear4| "
                                                        f"= {check:.3g}"}]


def _audit_summary() -> list[dict]:
    path = _manifest.generated_dir() / "audit.json"
    if not path.is_file():
        return []
    data = json.loads(path.read_text())
    return data if isinstance(data, list) else data.get("findings", [])


def _md_table(rows: list[list[Any]], head: list[str]) -> str:
    def fmt(x: Any) -> str:
        if isinstance(x, bool):
            return "yes" if x else "no"
        if isinstance(x, float):
            return f"{x:.4g}"
        return str(x)

    s = "| " + " | ".join(head) + " |\n|" + "---|" * len(head) + "\n"
    for r in rows:
        s += "| " + " | ".join(fmt(x) for x in r) + " |\n"
    return s


def reproduce(out_dir: str | Path, settings: Settings | None = None,
              progress: bool = True) -> Reproduction:
    """Run every study and write ``out_dir/report.md`` with its figures."""
    t_start = time.perf_counter()
    s = settings or Settings()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    runner = _Runner(s, progress)
    figs: list[Path] = []
    try:
        figs += _figure_excitations(runner, out / "fig03_mesh_stiffness.png",
                                    out / "fig04_gust.png")
        runner.stage("excitations")
        figs.append(_figure_gear6(runner, out / "gear6_speeds.png"))
        runner.stage("gear6")
        dmp = [("Table 1 (low damping)", load_params("fig5-low")),
               ("damping and stiffness x10", load_params("fig5-x10"))]
        hel = [("beta = pi/6", load_params("fig7-beta-pi6")),
               ("beta = pi/12", load_params("fig7-beta-pi12"))]
        fm = [("f_m = 0.05 Hz", load_params("fig9-fm-0.05")),
              ("f_m = 0.5 Hz", load_params("fig9-fm-0.5"))]
        fi = [("f_i = 0.02 Hz", load_params("fig10-fi-0.02")),
              ("f_i = 0.2 Hz", load_params("fig10-fi-0.2"))]
        figs.append(_figure_cases(runner, dmp, "theta1_dot", "Fig. 5: turbine speed, damping",
                                  out / "fig05_turbine_damping.png"))
        runner.stage("fig5")
        figs.append(_figure_cases(runner, dmp, "theta4_dot", "Fig. 6: generator speed, damping",
                                  out / "fig06_generator_damping.png"))
        runner.stage("fig6")
        figs.append(_figure_cases(runner, hel, "theta1_dot", "Fig. 7: turbine speed, helix angle",
                                  out / "fig07_turbine_helix.png"))
        runner.stage("fig7")
        figs.append(_figure_cases(runner, hel, "theta4_dot",
                                  "Fig. 8: generator speed, helix angle",
                                  out / "fig08_generator_helix.png"))
        runner.stage("fig8")
        figs.append(_figure_cases(runner, fm, "theta1_dot", "Fig. 9a/c: turbine, mesh frequency",
                                  out / "fig09_turbine_mesh_frequency.png", time_series=False))
        runner.stage("fig9a")
        figs.append(_figure_cases(runner, fm, "theta4_dot",
                                  "Fig. 9b/d: generator, mesh frequency",
                                  out / "fig09_generator_mesh_frequency.png", time_series=False))
        runner.stage("fig9b")
        figs.append(_figure_cases(runner, fi, "theta1_dot",
                                  "Fig. 10: turbine, external frequency",
                                  out / "fig10_external_frequency.png", time_series=False))
        runner.stage("fig10")
        concl = _conclusions(runner)
        runner.stage("conclusions")
        abl = next(c for c in concl if c.key == "gust-dominates")
        figs.append(_bar(out / "ablation.png", "One-at-a-time ablation (Table 2): share of "
                         "theta1_dot variance", abl.values, "share"))
        effects, sw_info = _error_effects(runner)
        runner.stage("printed errors")
        figs.append(_bar(out / "printed_errors.png", "Each printed error alone (Table 1): RMS "
                         "change of the speeds / their std", {"gear4-paper": effects},
                         "relative RMS change"))
        n_runs = len(runner.cache)
    finally:
        runner.close()
    wall = time.perf_counter() - t_start
    report = out / "report.md"
    with atomic_write(report) as tmp:
        tmp.write_text(_report_text(s, concl, effects, sw_info, figs, n_runs, wall))
    return Reproduction(out, report, figs, concl, effects, wall)


def _report_text(s: Settings, concl: list[Conclusion], effects: dict[str, float],
                 sw_info: list[dict], figs: list[Path], n_runs: int, wall: float) -> str:
    L = ["# gearsym reproduction of Arreyndip, Dikande & Joseph (2018)\n",
         "Every study of the paper, integrated with RK4 in C for the printed equations "
         "(`gear4-paper`, eqs. 16–19 with eq. 19's left side read as θ̈4) and for Lagrange's "
         "equations under the same no-slip constraint (`gear4`), side by side.\n",
         f"Settings: t = 0…{s.t_end:g} s from rest, dt = {s.dt:g} s, every {s.every} "
         f"steps sampled; spectra after discarding {s.discard:g} s, {s.window} window, "
         f"linear detrend. {n_runs} runs in {wall:.1f} s. Parameters: the shipped sets "
         "(`gearsym params`); values the paper does not give are assumed and marked so.\n",
         "**Reading the results.** Both 4-DOF variants inherit the paper's no-slip constraint "
         "x = r θ, which turns the axial bearing springs into torsional springs to ground "
         "(audit findings `constraint-bearing-springs`, `rigid-body-mode`): neither can rotate "
         "steadily, so their θ̇1 and θ̇4 oscillate about zero while the shafts wind up to a "
         "static equilibrium. The 6-DOF model `gear6`, which has no such constraint, is shown "
         "for reference (`gear6_speeds.png`): it spins up to a steady rotation.\n",
         "## The paper's conclusions, tested\n"]
    for c in concl:
        L.append(f"### {c.claim}\n")
        L.append(f"Measure: {c.measure}.\n")
        keys = list(next(iter(c.values.values())).keys())
        rows = [[v, *[c.values[v][k] for k in keys], c.holds[v]] for v in VARIANTS]
        L.append(_md_table(rows, ["variant", *keys, "holds"]))
        L.append("")
    L.append("## Figures\n")
    for f in figs:
        L.append(f"![{f.stem}]({f.name})\n")
    L.append("## Which printed errors change the results most\n")
    L.append("`gear4-paper` with every printed error switched off is `gear4` "
             f"({sw_info[-1]['description']}). Each error switched on alone, Table 1: the RMS "
             "change of θ̇1 and θ̇4 after the transient relative to their standard deviation "
             "(the larger of the two).\n")
    rows = []
    info = {d["name"]: d for d in sw_info}
    for name, eff in sorted(effects.items(), key=lambda kv: -kv[1]):
        d = info.get(name, {"finding": "", "description": "all printed errors at once"})
        rows.append([name, d["finding"], d["description"], eff])
    L.append(_md_table(rows, ["switch", "audit finding", "what it changes", "effect"]))
    L.append("\n## The audit (generated/AUDIT.md)\n")
    findings = _audit_summary()
    if findings:
        rows = [[f.get("id"), f.get("equation"), f.get("severity"), f.get("title")]
                for f in findings]
        L.append(_md_table(rows, ["id", "equation", "severity", "finding"]))
    else:
        L.append("(no audit.json found)\n")
    L.append("")
    return "\n".join(L)


