"""The reproduction's report (Markdown): verdicts with their rules, margins and spreads."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from .. import _manifest
from .paper_claims import claim as paper_claim
from .runner import FLOOR_FACTOR
from .settings import MAX_STEP, ROTATING, VARIANTS, Settings
from .studies import Conclusion
from .verdicts import __doc__ as RULE_DOC

MODEL_TEXT = {
    "gear4-paper": "the paper's eqs. 16-19 as printed (every printed error on)",
    "gear4": "Lagrange's equations under the paper's no-slip constraint x = r θ",
    "gear4-torsional": "axial coordinates held at zero ('only rotation is allowed'): four "
                       "inertias and a helical mesh, with a rigid-body mode",
    "gear6": "the 6-DOF model without the constraint",
}


def _fmt(x: Any) -> str:
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return f"{x:.4g}"
    return "–" if x is None else str(x)


def md_table(rows: list[list[Any]], head: list[str]) -> str:
    """A Markdown table."""
    s = "| " + " | ".join(head) + " |\n|" + "---|" * len(head) + "\n"
    for r in rows:
        s += "| " + " | ".join(_fmt(x) for x in r) + " |\n"
    return s


def _audit_summary() -> list[dict]:
    path = _manifest.generated_dir() / "audit.json"
    if not path.is_file():
        return []
    data = json.loads(path.read_text())
    return data if isinstance(data, list) else data.get("findings", [])


def _rule_text() -> str:
    doc = (RULE_DOC or "").split("\n\n", 1)[1]
    return doc.strip()


def report_text(s: Settings, concl: list[Conclusion], rotation: dict, bands: dict,
                effects: dict[str, float], sw_info: list[dict], check: float,
                figs: list[Path], n_runs: int, wall: float) -> str:
    """The whole report."""
    ch = s.choices()
    L = ["# gearsym reproduction of Arreyndip, Dikande & Joseph (2018)\n",
         "Every study of the paper, integrated with RK4 in C on four models side by side:\n"]
    L += [f"- `{v}`: {MODEL_TEXT[v]}." for v in VARIANTS]
    L.append("")
    L.append(f"Settings: t = 0…{s.t_end:g} s from rest, output grid {s.dt_out:g} s "
             f"(band up to {s.nyquist_hz:g} Hz); spectra after discarding {s.discard:g} s, "
             f"{s.window} window, linear detrend; peaks down to {s.rel_height:g} of the "
             f"largest line. {n_runs} runs in {wall:.1f} s. Parameters: the shipped sets "
             "(`gearsym params`); values the paper does not give are assumed and marked so.\n")
    L.append("**Step rule.** Each model integrates at dt / k with the smallest k that keeps "
             "the step at most " + ", ".join(f"{MAX_STEP[v]:g} s ({v})" for v in VARIANTS)
             + f": the rotating models have a mesh mode near 50 Hz, beyond RK4's stability "
             f"limit at {s.dt:g} s (ω h = 3.1 > 2.83); the constrained ones' highest mode "
             "(≈16 Hz) gives ω h ≈ 1 at 0.01 s. The table below gives each model's highest "
             "mode and ω h, computed. Every model is sampled on the same output grid. The "
             "recomputation 'dt/2' halves every step; what it changes is in each verdict's "
             "spread.\n")
    L.append("## Do the models rotate? (Table 1, after the transient)\n")
    keys = list(next(iter(rotation.values())).keys())
    L.append(md_table([[v, *[rotation[v][k] for k in keys]] for v in VARIANTS],
                      ["model", *keys]))
    L.append("\nThe constrained 4-DOF models tie the axial bearing springs to ground through "
             "x = r θ, so their shafts wind up to a static equilibrium and the speeds "
             f"oscillate about zero; {' and '.join(ROTATING)} spin up to a steady speed.\n")
    L.append("## The sampled band and aliasing (measured)\n")
    L.append(f"Spectra end at the output grid's Nyquist frequency, {s.nyquist_hz:g} Hz. "
             "To show what lies above, θ̇4 of Table 1 is also sampled at every integration "
             "step (`band_theta4.png`, up to the step's Nyquist frequency). The band is called "
             "aliasing-free when the largest amplitude above it — which sampling on the grid "
             "folds into it — is below the grid spectrum's broadband level.\n")
    rows = [[v, b["highest_mode_hz"], b["step_s"], b["omega_h"], b["nyquist_step_hz"], b["strongest_line_above_grid_hz"],
             b["its_amplitude"], b["max_amplitude_above_grid"], b["grid_broadband_level"],
             b["aliasing_free"]] for v, b in bands.items()]
    L.append(md_table(rows, ["model", "highest mode [Hz]", "step h [s]", "ω h (RK4 stable "
                             "< 2.83)", "step Nyquist [Hz]",
                             "strongest line above the band [Hz]", "its amplitude [rad/s]",
                             "max amplitude above the band [rad/s]",
                             "band's broadband level [rad/s]", "aliasing-free"]))
    L.append("\n'–': no line above the band stands out of the spectrum (find_peaks, same "
             "threshold): in θ̇4 no mesh-mode line of the rotating models rises out of a "
             "spectrum that keeps falling towards the step's Nyquist frequency.\n")
    L.append("\n## How a verdict is reached\n")
    L.append(_rule_text() + "\n")
    L.append("Recomputations: " + "; ".join(c.name for c in ch[1:]) + ". Measured floors: "
             "a spectral peak is counted only if it stands "
             f"{FLOOR_FACTOR:g} times above the spectrum of the same run with every "
             "excitation off (T_0 = e_0 = K_0 = T_j = 0) around its frequency; a broadband "
             "level or a variance below that run's is raised to it. A verdict therefore "
             "cannot 'hold' on a difference the unexcited run also shows, nor on one that a "
             "halved step, another window, another threshold or another transient undoes.\n")
    L.append("## Summary\n")
    L.append(md_table([[c.key, *[c.verdicts[v] for v in VARIANTS]] for c in concl],
                      ["conclusion", *VARIANTS]))
    L.append("")
    for c in concl:
        pc = paper_claim(c.key)
        L.append(f"## {c.key}: {c.claim}\n")
        L.append("**What the paper reports.** " + pc.figures + "; parameters: " + pc.params
                 + ". " + pc.shows + "\n")
        for w in pc.words:
            L.append(f"> {w}\n")
        L.append("Peaks and amplitudes printed by the paper: "
                 + (pc.figure_values or "none — the figures are images and the text gives "
                    "no frequency or amplitude, so only the words above can be compared.")
                 + "\n")
        L.append(f"**What gearsym measures.** {c.measure}.\n")
        for note in c.notes:
            L.append(note + "\n")
        rows = []
        for v in VARIANTS:
            for p in c.parts[v]:
                rows.append([v, p.claim, p.a.base, p.b.base, p.difference, p.spread, p.margin,
                             p.verdict])
        L.append(md_table(rows, ["model", "part (A > B)", "A", "B",
                                 "d", "spread", "margin", "verdict"]))
        L.append("\nd under each numerical choice (scale: "
                 + ", ".join(sorted({p.scale for ps in c.parts.values() for p in ps}))
                 + "; floors in the JSON output):\n")
        rows = []
        for v in VARIANTS:
            for i, p in enumerate(c.parts[v]):
                d = p.differences
                rows.append([v, i + 1, *[d[k] for k in d]])
        names = list(c.parts[VARIANTS[0]][0].differences)
        L.append(md_table(rows, ["model", "part", *names]))
        L.append("")
    L.append("## Figures\n")
    for f in figs:
        L.append(f"![{f.stem}]({f.name})\n")
    L.append("## Which printed errors change the results most\n")
    L.append("`gear4-paper` with every printed error "
             f"switched off is `gear4` (max |gear4-paper(all off) - gear4| = {check:.3g}). "
             "Each error switched on alone, Table 1: the RMS change of θ̇1 and θ̇4 after the "
             "transient relative to their standard deviation (the larger of the two).\n")
    info = {d["name"]: d for d in sw_info}
    rows = []
    for name, eff in sorted(effects.items(), key=lambda kv: -kv[1]):
        d = info.get(name, {"finding": "", "description": "all printed errors at once"})
        rows.append([name, d["finding"], d["description"], eff])
    L.append(md_table(rows, ["switch", "audit finding", "what it changes", "effect"]))
    L.append("\n## The audit (generated/AUDIT.md)\n")
    findings = _audit_summary()
    if findings:
        rows = [[f.get("id"), f.get("equation"), f.get("severity"), f.get("title")]
                for f in findings]
        L.append(md_table(rows, ["id", "equation", "severity", "finding"]))
    else:
        L.append("(no audit.json found)\n")
    L.append("")
    return "\n".join(L)
