"""The paper's studies, measured on every model and judged under every numerical choice.

Each study turns one conclusion of the paper into parts "A > B" (see
:mod:`gearsym.reproduce.verdicts`), measures A and B on each model under the baseline choices
and their recomputations, and judges each part; the claim's verdict combines its parts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..params import Params, load_params
from ..simulation import simulate
from ..spectra import amplitude_spectrum, broadband_level, find_peaks
from .paper_claims import claim as paper_claim
from .runner import Runner, quiet
from .settings import EXCITATIONS, VARIANTS, Choice
from .verdicts import Measured, Part, combine

#: the cases of each study (label, parameter set)
CASES: dict[str, list[tuple[str, str]]] = {
    "damping": [("Table 1 (low damping)", "fig5-low"),
                ("damping and stiffness x10", "fig5-x10")],
    "helix": [("beta = pi/6", "fig7-beta-pi6"), ("beta = pi/12", "fig7-beta-pi12")],
    "mesh-frequency": [("f_m = 0.05 Hz", "fig9-fm-0.05"), ("f_m = 0.5 Hz", "fig9-fm-0.5")],
    "external-frequency": [("f_i = 0.02 Hz", "fig10-fi-0.02"), ("f_i = 0.2 Hz", "fig10-fi-0.2")],
}
STUDIES = ("damping", "helix-turbine", "helix-generator", "mesh-frequency",
           "external-frequency", "gust-dominates")


@dataclass
class Conclusion:
    """One conclusion of the paper: its parts and verdicts per model, and the paper's words."""

    key: str
    claim: str
    measure: str
    parts: dict[str, list[Part]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    @property
    def verdicts(self) -> dict[str, str]:
        """The claim's verdict per model."""
        return {v: combine([p.verdict for p in ps]) for v, ps in self.parts.items()}

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {"key": self.key, "claim": self.claim, "measure": self.measure,
                "paper": paper_claim(self.key).to_dict(), "verdicts": self.verdicts,
                "parts": {v: [p.to_dict() for p in ps] for v, ps in self.parts.items()},
                "notes": self.notes}


def ablation_params() -> dict[str, Params]:
    """Table 2 with only one excitation on, per excitation."""
    tab2 = load_params("table2")
    return {label: tab2.replace(**{k: (tab2[k] if k == name else 0.0)
                                   for k in EXCITATIONS.values()})
            for label, name in EXCITATIONS.items()}


def all_params() -> list[Params]:
    """Every parameter set the studies integrate through ensembles (with their quiet runs)."""
    ps = [load_params(n) for cases in CASES.values() for _, n in cases]
    ps += list(ablation_params().values())
    return ps + [quiet(p) for p in ps]


def _over(choices: list[Choice], fn: Callable[[Choice], float]) -> dict[str, float]:
    return {("baseline" if i == 0 else c.name): float(fn(c)) for i, c in enumerate(choices)}


def _m(choices: list[Choice], fn: Callable[[Choice], float],
       floor: Callable[[Choice], float] | None = None) -> Measured:
    vals = _over(choices, fn)
    fl = max(_over(choices, floor).values()) if floor is not None else 0.0
    return Measured(vals["baseline"], {k: v for k, v in vals.items() if k != "baseline"}, fl)


def _peaks_part(r: Runner, v: str, ch: list[Choice], signal: str, a: str, b: str,
                text: str) -> Part:
    pa, pb = load_params(a), load_params(b)
    return Part(text, f"peaks of {signal}, {a}", f"peaks of {signal}, {b}",
                _m(ch, lambda c: len(r.peaks(v, pa, signal, c))),
                _m(ch, lambda c: len(r.peaks(v, pb, signal, c))))


def _level_part(r: Runner, v: str, ch: list[Choice], signal: str, a: str, b: str,
                text: str) -> Part:
    pa, pb = load_params(a), load_params(b)
    return Part(text, f"broadband level of {signal}, {a}", f"broadband level of {signal}, {b}",
                _m(ch, lambda c: r.level(v, pa, signal, c),
                   lambda c: r.level(v, pa, signal, c, quiet_run=True)),
                _m(ch, lambda c: r.level(v, pb, signal, c),
                   lambda c: r.level(v, pb, signal, c, quiet_run=True)), scale="log")


def _depth_note(r: Runner, signal: str, names: tuple[str, ...]) -> str:
    """How far below the strongest line of its spectrum each broadband level lies."""
    c0 = r.s.choices()[0]
    depth = [float(np.log10(r.spectrum(v, load_params(n), signal, c0).amplitude.max()
                            / r.level(v, load_params(n), signal, c0)))
             for v in VARIANTS for n in names]
    return (f"The broadband levels of {signal} lie {min(depth):.1f}-{max(depth):.1f} decades "
            "below the strongest line of the same spectrum (all models and cases): what is "
            "compared is the skirt of a deterministic response's lines, not a noise of the "
            "order of the lines.")


def _log_change(r: Runner, v: str, c: Choice, signal: str, a: Params, b: Params) -> float:
    la = max(r.level(v, a, signal, c), r.level(v, a, signal, c, quiet_run=True))
    lb = max(r.level(v, b, signal, c), r.level(v, b, signal, c, quiet_run=True))
    return abs(float(np.log10(la / lb)))


def conclusions(r: Runner) -> list[Conclusion]:
    """Every study on every model, judged under every numerical choice."""
    ch = r.s.choices()
    out = []

    c = Conclusion("damping", "lightly damped oscillations induce extra harmonics (in the "
                   "generator: abstract; in the turbine: section 4), suppressed at higher "
                   "damping (Figs. 5-6)",
                   "number of distinct spectral peaks above the measured floor, after the "
                   "transient")
    for v in VARIANTS:
        c.parts[v] = [
            _peaks_part(r, v, ch, "theta1_dot", "fig5-low", "fig5-x10",
                        "turbine: more peaks at low damping than at x10 (Fig. 5, section 4)"),
            _peaks_part(r, v, ch, "theta4_dot", "fig5-low", "fig5-x10",
                        "generator: more peaks at low damping than at x10 (Fig. 6, abstract)")]
    out.append(c)

    b6, b12 = load_params("fig7-beta-pi6"), load_params("fig7-beta-pi12")
    c = Conclusion("helix-turbine", "big helix angles induce heavy nonlinear vibrations in the "
                   "turbine (and the generator: abstract), which might lead to tooth "
                   "separation (Fig. 7)",
                   "distinct spectral peaks above the measured floor; tooth separations "
                   "(contact losses, every step analysed) after the transient")
    for v in VARIANTS:
        def seps(cc: Choice, p: Params, v: str = v) -> float:
            return r.record(v, p, cc.refine, contact=True).separations[cc.discard]

        c.parts[v] = [
            _peaks_part(r, v, ch, "theta1_dot", "fig7-beta-pi6", "fig7-beta-pi12",
                        "turbine: more peaks at beta = pi/6 than at pi/12 (Fig. 7)"),
            Part("tooth separations: more at beta = pi/6 than at pi/12 (section 3)",
                 "separations, beta = pi/6", "separations, beta = pi/12",
                 _m(ch, lambda cc: seps(cc, b6)), _m(ch, lambda cc: seps(cc, b12))),
            _peaks_part(r, v, ch, "theta4_dot", "fig7-beta-pi6", "fig7-beta-pi12",
                        "generator: more peaks at beta = pi/6 than at pi/12 (abstract)")]
    out.append(c)

    c = Conclusion("helix-generator", "small helix angles induce noisy (stochastic) dynamics "
                   "in the generator (Fig. 8)",
                   "broadband level of the theta4_dot spectrum (median amplitude away from "
                   "the peaks), raised to the level of the run without excitations")
    for v in VARIANTS:
        c.parts[v] = [_level_part(r, v, ch, "theta4_dot", "fig7-beta-pi12", "fig7-beta-pi6",
                                  "generator: higher broadband level at beta = pi/12")]
    c.notes.append(_depth_note(r, "theta4_dot", ("fig7-beta-pi6", "fig7-beta-pi12")))
    out.append(c)

    f05, f5 = load_params("fig9-fm-0.05"), load_params("fig9-fm-0.5")
    c = Conclusion("mesh-frequency", "a smaller mesh frequency induces extra noise in the "
                   "generator, with very little effect on the turbine (Fig. 9)",
                   "broadband levels of theta4_dot and theta1_dot, raised to their floors; "
                   "'little effect' read as: the turbine's level changes less (in decades) "
                   "than the generator's")
    for v in VARIANTS:
        c.parts[v] = [
            _level_part(r, v, ch, "theta4_dot", "fig9-fm-0.05", "fig9-fm-0.5",
                        "generator: higher broadband level at f_m = 0.05 Hz"),
            Part("turbine: its level changes less than the generator's",
                 "|log10 change| of the generator level", "|log10 change| of the turbine level",
                 _m(ch, lambda cc, v=v: _log_change(r, v, cc, "theta4_dot", f05, f5)),
                 _m(ch, lambda cc, v=v: _log_change(r, v, cc, "theta1_dot", f05, f5)))]
    c.notes.append(_depth_note(r, "theta4_dot", ("fig9-fm-0.05", "fig9-fm-0.5")))
    out.append(c)

    c = Conclusion("external-frequency", "a higher external (gust) frequency makes the turbine "
                   "response more nonlinear (Fig. 10)",
                   "distinct spectral peaks of theta1_dot above the measured floor")
    for v in VARIANTS:
        c.parts[v] = [_peaks_part(r, v, ch, "theta1_dot", "fig10-fi-0.2", "fig10-fi-0.02",
                                  "turbine: more peaks at f_i = 0.2 Hz than at 0.02 Hz")]
    out.append(c)

    abl = ablation_params()
    tab2q = quiet(load_params("table2"))
    gust = "gust (T_0)"
    c = Conclusion("gust-dominates", "the external excitation (wind gust) influences the "
                   "turbine more than the internal excitations: transmission error, mesh-"
                   "stiffness variation and back-EMF (abstract, section 4)",
                   "one-at-a-time ablation on Table 2: variance of theta1_dot (after the "
                   "transient, detrended) with only that excitation on; floor: the variance "
                   "with none on. The paper says 'influence on the nonlinearity'; no measure "
                   "of nonlinearity applies to the four excitations alike (the mesh-stiffness "
                   "variation acts parametrically: its response has almost no line at its own "
                   "frequency, so a harmonic distortion at that frequency is not comparable), "
                   "so the influence is judged on the response itself")
    for v in VARIANTS:
        def var(cc: Choice, p: Params, v: str = v) -> float:
            return r.variance(v, p, "theta1_dot", cc)

        def floor(cc: Choice, v: str = v) -> float:
            return r.variance(v, tab2q, "theta1_dot", cc)

        c.parts[v] = [Part(f"gust moves the turbine more than the {k}",
                           "variance of theta1_dot, gust only",
                           f"variance of theta1_dot, {k} only",
                           _m(ch, lambda cc: var(cc, abl[gust]), floor),
                           _m(ch, lambda cc, k=k: var(cc, abl[k]), floor), scale="log")
                      for k in EXCITATIONS if k != gust]
    out.append(c)
    return out


def rotation(r: Runner) -> dict[str, dict[str, float]]:
    """Whether each model rotates: mean speeds after the transient (Table 1) [rad/s]."""
    out = {}
    p = load_params("table1")
    for v in VARIANTS:
        rec = r.record(v, p)
        sel = rec.t >= r.s.discard
        w1, w4 = rec.signals["theta1_dot"][sel], rec.signals["theta4_dot"][sel]
        out[v] = {"mean theta1_dot [rad/s]": float(w1.mean()),
                  "std theta1_dot [rad/s]": float(w1.std()),
                  "mean theta4_dot [rad/s]": float(w4.mean()),
                  "std theta4_dot [rad/s]": float(w4.std())}
    return out


def band_check(r: Runner) -> dict[str, dict[str, Any]]:
    """Each model's highest natural frequency (linearisation, Tables 1 and 2) against its step
    (``omega h``, RK4 is stable below 2.83), and its theta4_dot sampled at every integration
    step (Table 1): the spectrum up to the step's Nyquist frequency, beyond the highest mode
    (the mesh mode of the rotating models), and whether the
    output grid's band (up to its Nyquist frequency) is free of aliasing: the largest line
    above that band, folded into it, stays below the band's broadband level."""
    from ..linear import modes

    out = {}
    p = load_params("table1")
    for v in VARIANTS:
        h, _ = r.step(v)
        # the stiffest mode (linearisation at the operating point, Tables 1 and 2)
        f_top = max(float(np.max(modes(r.models[v], load_params(n)).frequencies_hz))
                    for n in ("table1", "table2"))
        run = simulate(r.models[v], p, t_end=r.s.t_end, dt=h, every=1)
        y = run.signal("theta4_dot")
        dense = amplitude_spectrum(y, h, discard=r.s.discard, window=r.s.window,
                                   detrend="linear")
        coarse = r.spectrum(v, p, "theta4_dot", r.s.choices()[0])
        hi = dense.freq_hz > r.s.nyquist_hz
        peaks_hi = [pk for pk in find_peaks(dense, rel_height=r.s.rel_height)
                    if pk.freq_hz > r.s.nyquist_hz]
        top = max(peaks_hi, key=lambda pk: pk.amplitude, default=None)
        a_hi = float(dense.amplitude[hi].max())
        level = broadband_level(coarse)
        out[v] = {"highest_mode_hz": f_top, "omega_h": 2 * np.pi * f_top * h,
                  "step_s": h, "nyquist_step_hz": 0.5 / h, "nyquist_grid_hz": r.s.nyquist_hz,
                  "strongest_line_above_grid_hz": None if top is None else top.freq_hz,
                  "its_amplitude": None if top is None else top.amplitude,
                  "max_amplitude_above_grid": a_hi, "grid_broadband_level": level,
                  "aliasing_free": bool(a_hi < level), "spectrum": dense}
        del run, y
    return out


def error_effects(r: Runner) -> tuple[dict[str, float], list[dict], float]:
    """Each printed error of gear4-paper switched on alone (all others repaired), Table 1:
    the RMS change of theta1_dot and theta4_dot after the transient over their std (the
    larger of the two); and max |gear4-paper(all off) - gear4| of those signals."""
    m = r.models["gear4-paper"]
    sw = list(m.switch_names)
    p = load_params("table1")
    sel = None
    base = r.record("gear4-paper", p, switches={s: 0.0 for s in sw})
    full = r.record("gear4", p)
    check = max(float(np.max(np.abs(base.signals[k] - full.signals[k]))) for k in base.signals)
    sel = base.t >= r.s.discard
    effects = {}
    for s in sw + ["all"]:
        on = {k: (1.0 if (k == s or s == "all") else 0.0) for k in sw}
        rec = r.record("gear4-paper", p, switches=on)
        eff = 0.0
        for k, y in base.signals.items():
            dy = rec.signals[k][sel] - y[sel]
            eff = max(eff, float(np.sqrt(np.mean(dy ** 2)) / (np.std(y[sel]) or 1.0)))
        effects[s] = eff
    info = [{"name": s["name"], "finding": s.get("finding", ""),
             "description": s.get("description", "")} for s in m.switch_info]
    return effects, info, check
