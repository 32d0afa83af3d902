"""The reproduction: verdict rules on synthetic inputs, then the pipeline end to end."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from gearsym.errors import InputError
from gearsym.reproduce import (
    CLAIMS,
    FAILS,
    HOLDS,
    INCONCLUSIVE,
    STUDIES,
    UNTESTABLE,
    VARIANTS,
    Measured,
    Part,
    Settings,
    combine,
    measured,
    reproduce,
)


# ------------------------------------------------------------------ verdict rule (synthetic)
def _part(a, b, scale="linear", fa=0.0, fb=0.0) -> Part:
    """A part from {choice: value} dicts (first entry the baseline)."""
    return Part("A > B", "A", "B", measured(a, fa), measured(b, fb), scale)


ALT = ("dt/2", "window", "threshold", "transient")


def _vals(base, *alt):
    return {"baseline": base, **dict(zip(ALT, alt, strict=True))}


@pytest.mark.parametrize("scale", ["linear", "log"])
def test_equal_inputs_are_inconclusive(scale):
    v = _vals(3.0, 3.0, 2.5, 3.5, 3.0)
    p = _part(v, dict(v), scale)
    assert p.difference == 0.0 and p.spread == 0.0
    assert p.verdict == INCONCLUSIVE
    # also without any recomputation (zero spread): d = 0 never "holds"
    assert _part({"baseline": 2.0}, {"baseline": 2.0}, scale).verdict == INCONCLUSIVE


def test_clear_difference_holds_with_margin_by_hand():
    p = _part(_vals(7, 7, 6, 7, 8), _vals(2, 2, 2, 3, 2))
    # d = 5, 5, 4, 4, 6: spread = max |d - 5| = 1, margin = 4
    assert p.differences == {"baseline": 5, "dt/2": 5, "window": 4, "threshold": 4,
                             "transient": 6}
    assert p.spread == 1 and p.margin == 4 and p.verdict == HOLDS
    q = _part(_vals(2, 2, 2, 3, 2), _vals(7, 7, 6, 7, 8))
    assert q.verdict == FAILS and q.margin == 4


def test_difference_within_spread_is_inconclusive():
    # d = 1 at baseline, -1 with dt/2: the step decides the sign -> inconclusive
    p = _part(_vals(4, 3, 4, 4, 4), _vals(3, 4, 3, 3, 3))
    assert p.difference == 1 and p.spread == 2
    assert p.verdict == INCONCLUSIVE and p.margin == -1
    # d equal to the spread is not enough either
    assert _part(_vals(4, 4, 3, 4, 4), _vals(3, 3, 3, 3, 3)).verdict == INCONCLUSIVE


def test_log_scale_by_hand():
    p = _part({"baseline": 100.0, "dt/2": 110.0}, {"baseline": 1.0, "dt/2": 1.0}, "log")
    assert math.isclose(p.difference, 2.0)
    assert math.isclose(p.spread, math.log10(1.1))
    assert p.verdict == HOLDS


def test_a_quantity_at_its_floor_is_untestable_never_holds():
    # both quantities below their measured floor: indistinguishable from the run without
    # the excitations -> untestable (d = 0 as well)
    p = _part({"baseline": 1e-12}, {"baseline": 1e-9}, "log", fa=1e-6, fb=1e-6)
    assert p.difference == 0.0 and p.verdict == UNTESTABLE
    # one far above its floor, the other at it: the comparison is empty (the model does not
    # respond to B), however large d is
    q = _part({"baseline": 1e-3}, {"baseline": 1e-20}, "log", fa=1e-6, fb=1e-6)
    assert math.isclose(q.difference, 3.0) and q.verdict == UNTESTABLE
    assert "B at the numerical floor" in q.untestable
    # within 10 % above the floor is at the floor; 20 % above is not
    assert _part({"baseline": 1e-3}, {"baseline": 1.09e-6}, "log", fa=1e-6,
                 fb=1e-6).verdict == UNTESTABLE
    assert _part({"baseline": 1e-3}, {"baseline": 1.2e-6}, "log", fa=1e-6,
                 fb=1e-6).verdict == HOLDS


def test_levels_in_the_spectral_skirts_are_untestable():
    a = measured({"baseline": 1e-9, "dt/2": 1e-9}, floor=1e-14, skirt=1e-3)
    b = measured({"baseline": 1e-11, "dt/2": 1e-11}, floor=1e-14, skirt=1e-3)
    p = Part("A > B", "A", "B", a, b, "log")
    assert p.verdict == UNTESTABLE and "skirts" in p.untestable
    # one level above its threshold (a visible noise), the other in the skirts: testable,
    # judged against the threshold
    c = measured({"baseline": 1e-2, "dt/2": 1.1e-2}, floor=1e-14, skirt=1e-3)
    q = Part("A > B", "A", "B", c, b, "log")
    assert q.verdict == HOLDS and math.isclose(q.difference, 1.0)
    # counts that are zero under every choice: nothing to count
    z = _part(_vals(0, 0, 0, 0, 0), _vals(0, 0, 0, 0, 0))
    assert z.verdict == UNTESTABLE and combine([UNTESTABLE, UNTESTABLE]) == UNTESTABLE
    assert combine([HOLDS, UNTESTABLE]) == INCONCLUSIVE


def test_range_boundaries_by_hand():
    from gearsym.reproduce.verdicts import over_range

    # d = 3, 1, -1, -3 on a linear grid 0..3 with spread 0.5: holds, holds, fails, fails;
    # d - s = 0 between x = 1 and 2 at d = 0.5: x = 1 + 0.5/2 = 1.25
    rv = over_range("q", [0, 1, 2, 3], [HOLDS, HOLDS, FAILS, FAILS], [3, 1, -1, -3], 0.5,
                    False)
    assert not rv.constant and len(rv.boundaries) == 1
    assert math.isclose(rv.boundaries[0].value, 1.25) and "depends on q" in rv.summary
    # a log grid interpolates in log10
    rv = over_range("q", [1, 10], [FAILS, HOLDS], [-1.0, 3.0], 0.0, True)
    assert math.isclose(rv.boundaries[0].value, 10 ** 0.25)
    assert over_range("q", [1, 2], [HOLDS, HOLDS], [1, 1], 0.1, False).summary == HOLDS


def test_combine_parts():
    assert combine([HOLDS, HOLDS]) == HOLDS
    assert combine([HOLDS, INCONCLUSIVE]) == INCONCLUSIVE
    assert combine([HOLDS, FAILS]) == FAILS
    assert combine([INCONCLUSIVE, FAILS]) == FAILS
    with pytest.raises(InputError):
        combine([])
    with pytest.raises(InputError):
        combine(["maybe"])


def test_parts_need_the_same_recomputations():
    with pytest.raises(InputError):
        Part("x", "A", "B", Measured(1.0, {"dt/2": 1.0}), Measured(1.0, {}))
    with pytest.raises(InputError):
        _part({"baseline": 1.0}, {"baseline": 1.0}, "cubic")
    with pytest.raises(InputError):
        _part({"baseline": -1.0}, {"baseline": 1.0}, "log")


def test_paper_claims_cover_every_study():
    assert {c.key for c in CLAIMS} == set(STUDIES) | {"stochastic"}
    for c in CLAIMS:
        assert c.words and all(w.strip() for w in c.words)


def test_every_studys_paper_claim_is_found_by_key_and_prints_no_number():
    """The claim table is complete and consistent: one claim per study (and the stochastic
    one), found by its key, its JSON the dataclass's fields; the paper prints no peak or
    amplitude for any figure (module docstring), so no claim has figure values."""
    from dataclasses import asdict

    from gearsym.reproduce.paper_claims import claim

    keys = [c.key for c in CLAIMS]
    assert len(keys) == len(set(keys))
    for key in (*STUDIES, "stochastic"):
        c = claim(key)
        assert c.key == key and c.figures and c.shows
        d = json.loads(json.dumps(c.to_dict()))
        assert d == {**asdict(c), "words": list(c.words)}
        assert d["figure_values"] is None
    with pytest.raises(KeyError):
        claim("no-such-study")


def test_the_report_summary_and_the_json_of_hand_made_conclusions(tmp_path):
    """One conclusion built by hand, on every model: two judged parts (margins 4 and -1,
    spreads 1 and 2, by hand above) and an attribution part that does not count; the
    report's summary row gives the smallest judged margin and the largest judged spread
    (-1, 2), the verdict, and the fraction of the window with the teeth apart over the
    cases (5-25 %; on gear6 the teeth never separate: permanent contact); the conclusion's
    JSON carries the paper's claim of its study; the reproduction's JSON leaves out the
    band spectra and loads back."""
    from gearsym.reproduce.pipeline import Reproduction
    from gearsym.reproduce.report import _summary
    from gearsym.reproduce.studies import Conclusion

    judged = [_part(_vals(7, 7, 6, 7, 8), _vals(2, 2, 2, 3, 2)),
              _part(_vals(4, 3, 4, 4, 4), _vals(3, 4, 3, 3, 3))]
    attribution = Part("A > B", "A", "B", measured(_vals(90, 10, 90, 90, 90)),
                       measured(_vals(0, 0, 0, 0, 0)), role="attribution")
    apart = {"a": {"separations": 3, "fraction_gap": 0.25},
             "b": {"separations": 1, "fraction_gap": 0.05}}
    closed = {"a": {"separations": 0, "fraction_gap": 0.0}}
    c = Conclusion("damping", "the claim", "the measure",
                   parts={v: [*judged, attribution] for v in VARIANTS},
                   contact={v: closed if v == "gear6" else apart for v in VARIANTS})
    assert [(p.margin, p.spread) for p in judged] == [(4, 1), (-1, 2)]   # as by hand above
    assert attribution.spread > 2 and attribution.margin > 4
    table = _summary([c], [], None, [])[0]
    rows = [[x.strip() for x in ln.strip("|").split("|")] for ln in table.splitlines()
            if ln.startswith("| damping")]
    assert [r[1] for r in rows] == list(VARIANTS)
    for r in rows:
        assert r[3:5] == ["-1", "2"]
        if r[1] == "gear6":
            assert r[2] == f"{INCONCLUSIVE} (permanent contact only)"
            assert r[5] == "0 % (permanent contact)"
        else:
            assert r[2] == INCONCLUSIVE and r[5] == "5.0–25.0 %"
        assert r[6:10] == ["–", "–", "–", "–"] and r[10] == "not computed"
    d = c.to_dict()
    assert d["paper"]["key"] == "damping" and d["paper"]["words"]
    assert d["verdicts"] == {v: INCONCLUSIVE for v in VARIANTS}
    assert d["permanent_contact"] == {v: v == "gear6" for v in VARIANTS}
    rep = Reproduction(tmp_path, tmp_path / "report.md", [tmp_path / "f.png"], [c],
                       {"gear4": {"theta1_dot": 1.5}},
                       {"gear4": {"in_band": True, "spectrum": np.ones(4)}}, {"x": 0.5}, 2.0)
    back = json.loads(json.dumps(rep.to_dict()))
    assert back["bands"] == {"gear4": {"in_band": True}}
    assert back["models"] == list(VARIANTS) and back["figures"] == [str(tmp_path / "f.png")]
    assert back["conclusions"] == [json.loads(json.dumps(d))]
    assert back["sensitivity"] is None and back["chaos"] == [] and back["rattling"] == []


# -------------------------------------------------------------------------- end to end
#: short runs; the slowest modes of gear4-paper and gear6 at Table 1 need longer than 400 s
#: to decay: their windows are reported as still transient
SMALL = dict(t_end=160.0, dt=0.01, every=5, discard=80.0, max_transient=400.0,
             sensitivity_points=0, chaos=False)


@pytest.fixture(scope="module")
def runner():
    from gearsym.reproduce.runner import Runner

    return Runner(Settings(**SMALL))


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    return reproduce(out, Settings(**SMALL), progress=False)


def test_report_figures_and_every_model(small):
    text = small.report.read_text()
    for f in small.figures:
        assert f.is_file() and f.stat().st_size > 1000
        assert f"]({f.name})" in text
    assert {c.key for c in small.conclusions} == set(STUDIES)
    for v in VARIANTS:
        assert f"`{v}`" in text and f"| {v} |" in text
    for c in small.conclusions:
        assert set(c.parts) == set(VARIANTS)
        assert set(c.verdicts.values()) <= {HOLDS, FAILS, INCONCLUSIVE, UNTESTABLE}
        for ps in c.parts.values():
            for p in ps:  # every part recomputed under every alternative choice
                assert len(p.differences) == len(Settings(**SMALL).choices())
    # the paper's words next to the measurement, for every study
    for c in CLAIMS:
        if c.key in STUDIES:
            assert c.words[0][:40] in text
    for section in ("## Limitations", "## Summary", "## Transients that are over",
                    "## Where the nonlinearity acts"):
        assert section in text
    # margins and spreads in the summary table
    assert "| conclusion | model | tables: verdict | margin | spread |" in text


def test_both_halves_of_two_part_claims_are_judged(small):
    c = {c.key: c for c in small.conclusions}
    assert all(len(c["mesh-frequency"].parts[v]) == 2 for v in VARIANTS)
    assert all(len(c["helix-turbine"].parts[v]) == 3 for v in VARIANTS)
    # the caption's change (joint), damping alone and stiffness alone, per signal; the
    # stiffness part is attribution and does not enter the verdict
    for v in VARIANTS:
        roles = [p.role for p in c["damping"].parts[v]]
        assert roles == ["judged", "judged", "attribution"] * 2


def test_the_captions_two_changes_are_separated():
    from gearsym.params import load_params
    from gearsym.reproduce.settings import DAMPING_TERMS, STIFFNESS_TERMS
    from gearsym.reproduce.studies import case_params

    lo, x10 = load_params("fig5-low"), load_params("fig5-x10")
    changed = {k for k in lo if lo[k] != x10[k]}
    assert changed == set(DAMPING_TERMS) | set(STIFFNESS_TERMS)   # the caption's 11 terms
    for name, terms in (("fig5-damping-x10", DAMPING_TERMS),
                        ("fig5-stiffness-x10", STIFFNESS_TERMS)):
        p = case_params(name)
        assert {k for k in lo if p[k] != lo[k]} == set(terms)
        assert all(p[k] == pytest.approx(10 * lo[k]) for k in terms)


def test_models_that_rotate_rotate(small):
    # independent of the verdict machinery: the rotating models turn forward at a mean
    # speed far above the constrained models' (which oscillate about zero), the generator in
    # the opposite sense (one external mesh)
    rot = small.rotation
    tied = max(abs(rot[v]["mean theta1_dot [rad/s]"]) for v in ("gear4-paper", "gear4"))
    for v in ("gear4-torsional", "gear6"):
        assert rot[v]["mean theta1_dot [rad/s]"] > 5 * tied
        assert rot[v]["mean theta4_dot [rad/s]"] < 0


def test_a_rattling_case_separates_and_a_contact_case_says_so(small):
    """With the tables' values the teeth never separate (fraction 0, and the report says the
    conclusions were tested in permanent contact); in the rattling regime they do, by the
    fraction the loop accumulated at every step — checked here against a plain count of the
    steps with |u| <= sigma on a run sampled at every step."""
    from gearsym import simulate
    from gearsym.reproduce.settings import rattle
    from gearsym.reproduce.studies import case_params

    nom = {c.key: c for c in small.conclusions}["damping"]
    rat = {c.key: c for c in small.rattle}["damping"]
    text = small.report.read_text()
    assert "Tested in permanent contact only" in text and "No tooth separates" in text
    for v in VARIANTS:
        assert nom.permanent_contact(v) and nom.separated(v) == (0.0, 0.0)
        assert not rat.permanent_contact(v) and rat.separated(v)[0] > 0.01
    p = rattle(case_params("fig5-low"))
    d = rat.contact["gear4"]["Table 1 (low damping)"]
    win = rat.windows["gear4"]["Table 1 (low damping)"][0]
    run = simulate("gear4", p, t_end=win.t_end, dt=0.01, every=1)
    sel = run.t >= win.start
    u = run.signal("u")[sel]
    direct = float(np.mean(np.abs(u) <= p["sigma"]))
    assert d["fraction_gap"] == pytest.approx(direct, abs=0.01)
    assert d["fraction_gap"] > 0.05


def test_the_window_starts_after_the_slowest_mode_has_decayed(runner):
    """gear6 at Table 1: the axial bearing modes decay at alpha = c/(2 m) = 0.0025 1/s
    (eigenvalues of the linearisation, computed here independently): the window starts
    after ln(1/decay)/alpha, or the part says it is still transient."""
    from gearsym.linear import linearize
    from gearsym.params import load_params
    from gearsym.reproduce.runner import Runner, quiet
    from gearsym.reproduce.studies import conclusions

    p = load_params("table1")
    lam = np.linalg.eigvals(linearize(runner.models["gear6"], quiet(p)).A)
    alpha = float(np.min(-lam.real[np.abs(lam) > 1e-9 * np.abs(lam).max()]))
    assert alpha == pytest.approx(p["c2"] / (2 * p["m2"]), rel=1e-6)
    need = math.log(1e3) / alpha                                    # 2763 s
    w = runner.window("gear6", p)
    assert w.still_transient and w.required == pytest.approx(need, rel=1e-9)
    c = conclusions(runner, keys=("damping",), variants=("gear6",))[0]
    assert any("still transient" in x for pt in c.parts["gear6"] for x in pt.caveats)
    long = Runner(Settings(**{**SMALL, "max_transient": 3000.0}))
    w = long.window("gear6", p)
    assert not w.still_transient and w.start >= need
    # measured: the run without excitations keeps a small fraction of the response's spread
    ch = long.s.choices()[0]
    assert long.residual("gear6", p, "theta1_dot", ch) < 0.02


def test_peaks_are_counted_above_the_stated_threshold(runner):
    from gearsym.params import load_params

    r = runner
    ch = r.s.choices()[0]
    assert ch.line_db == 40.0 and ch.rel_height == pytest.approx(0.01)
    p = load_params("fig5-low")
    for v in ("gear4", "gear6"):
        spec = r.spectrum(v, p, "theta1_dot", ch)
        top = spec.amplitude.max()
        for pk in r.peaks(v, p, "theta1_dot", ch):
            assert pk.amplitude >= 0.01 * top
            i = int(round(pk.freq_hz / spec.bin_hz))    # the interpolated frequency's bin
            a = spec.amplitude
            j = [k for k in (i - 1, i, i + 1) if a[k] == pk.amplitude]
            assert j and a[j[0]] >= max(a[j[0] - 1], a[j[0] + 1])   # on a local maximum


def test_verdict_on_equal_inputs_through_the_pipeline(runner):
    from gearsym.params import load_params
    from gearsym.reproduce.studies import _level_part, _peaks_part

    r = runner
    ch = r.s.choices()
    a, b = load_params("fig5-low"), load_params("fig9-fm-0.5")
    for v in ("gear4", "gear6"):
        assert _peaks_part(r, v, ch, "theta1_dot", a, a, "x", "x", "x").verdict \
            in (INCONCLUSIVE, UNTESTABLE)
        assert _level_part(r, v, ch, "theta4_dot", b, b, "x", "x", "x").verdict \
            in (INCONCLUSIVE, UNTESTABLE)


def test_figures_are_readable_at_print_size(runner):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gearsym.reproduce.figures import DECADES, FIGURE_CASES, WIDTH_IN, build_study_figure

    r = runner
    fig = build_study_figure(r, FIGURE_CASES["damping"], "theta4_dot", "Fig. 6")
    assert fig.get_size_inches()[0] <= WIDTH_IN + 1e-9
    axes = fig.axes
    assert len(axes) == 4 * len(VARIANTS)
    for ax in axes:
        assert "[s]" in ax.get_xlabel() or "[Hz]" in ax.get_xlabel()
        assert "[rad/s]" in ax.get_ylabel()
        for t in (ax.xaxis.label, ax.yaxis.label, ax.title, *ax.get_xticklabels()):
            assert t.get_fontsize() >= 7.0
        if "[Hz]" in ax.get_xlabel():  # spectra: log amplitude, band up to Nyquist
            assert ax.get_yscale() == "log"
            assert math.isclose(ax.get_xlim()[1], r.s.nyquist_hz)
            lo, hi = ax.get_ylim()        # a -100 dB line cannot look like the main one
            assert math.log10(hi / lo) <= DECADES + 0.5
            assert ax.get_legend() is not None      # its own legend
    title = fig._suptitle.get_text()
    assert "dt=0.01" in title and "err_helix18=1" in title and "mesh=time" in title
    plt.close(fig)


def test_a_part_at_the_floor_is_untestable(small, runner):
    # the printed equations never use e(t): with only e_0 on, gear4-paper's turbine run is
    # the run without excitation bit for bit, so that part is untestable, never "holds"
    from gearsym.reproduce.runner import quiet
    from gearsym.reproduce.studies import ablation_params

    c = next(c for c in small.conclusions if c.key == "gust-dominates")
    part = next(p for p in c.parts["gear4-paper"] if "transmission" in p.claim)
    assert part.verdict == UNTESTABLE and "B at the numerical floor" in part.untestable
    p = ablation_params()["transmission error (e_0)"]
    a = runner.record("gear4-paper", p).signals["theta1_dot"]
    b = runner.record("gear4-paper", quiet(p)).signals["theta1_dot"]
    np.testing.assert_array_equal(a, b)
    assert c.verdicts["gear4-paper"] != HOLDS


def test_printed_errors_all_off_is_gear4(small):
    eff = small.error_effects
    assert "all" in eff and all(np.isfinite(v) and v >= 0 for v in eff.values())
    assert "max |gear4-paper(all off) - gear4| = 0" in small.report.read_text()


def test_a_verdict_that_flips_in_its_range_depends_on_it():
    """gust-dominates on gear4-torsional, the part 'gust moves the turbine more than the
    back-EMF', over T_j = 0.05 … 2.5 N m: the reproduction reports "depends on T_j" with a
    boundary; the flip located independently — plain simulate runs, NumPy variances over the
    same window, root-finding on T_j for d = spread — lies within one grid step of it."""
    from scipy.optimize import brentq

    from gearsym import simulate
    from gearsym.reproduce.runner import Runner
    from gearsym.reproduce.sensitivity import sensitivity
    from gearsym.reproduce.settings import RANGES
    from gearsym.reproduce.studies import ablation_params, conclusions

    s = Settings(t_end=240.0, dt=0.01, every=5, discard=120.0, max_transient=400.0,
                 sensitivity_points=5, chaos=False)
    r = Runner(s)
    v, key = "gear4-torsional", "gust-dominates"
    nominal = conclusions(r, keys=(key,), variants=(v,))
    rng = next(g for g in RANGES if g.name == "T_j")
    sens = sensitivity(r, nominal, ranges=[rng], n=5)
    idx = next(i for i, p in enumerate(nominal[0].parts[v]) if "back-EMF" in p.claim)
    part = nominal[0].parts[v][idx]
    rv = sens.parts[(key, v, idx)]["T_j"]
    assert not rv.constant and len(rv.boundaries) == 1 and "depends on T_j" in rv.summary
    assert sens.overall(key, v).startswith("depends on T_j")
    b = rv.boundaries[0].value

    gust = ablation_params()["gust (T_0)"]
    win = r.window(v, gust)
    h = r.step(v, gust)[0]

    def var(p):
        run = simulate(v, p, t_end=win.t_end, dt=h, every=round(s.dt_out / h))
        sel = run.t >= win.start - 1e-9
        t, y = run.t[sel], run.signal("theta1_dot")[sel]
        return float(np.var(y - np.polyval(np.polyfit(t - t[0], y, 1), t - t[0])))

    floor = var(gust.replace(T_0=0.0))
    vg = var(gust)
    ej = ablation_params()["back-EMF (T_j)"]

    def f(log_tj):
        vj = max(var(ej.replace(T_j=10 ** log_tj)), floor)
        return math.log10(vg / vj) - part.spread

    x_star = 10 ** brentq(f, math.log10(rng.lo), math.log10(rng.hi), xtol=1e-4)
    step = math.log10(rng.hi / rng.lo) / (5 - 1)
    assert abs(math.log10(b) - math.log10(x_star)) <= step


def test_the_stochastic_claims_are_tested_as_chaos(runner):
    """gear4, Table 1: every indicator says regular (λ1 < 0 within its error, K small); the
    same case in the rattling regime is chaotic on all of them, and a perturbed twin (plain
    simulation) grows by orders of magnitude."""
    from gearsym.reproduce.chaos import chaos_test
    from gearsym.reproduce.runner import Runner
    from gearsym.reproduce.settings import rattle
    from gearsym.reproduce.studies import case_params
    from gearsym.reproduce.verdicts import FAILS

    r = Runner(Settings(**{**SMALL, "max_transient": 500.0, "chaos_window": 1000.0}))
    p = case_params("fig5-low")
    reg = chaos_test(r, "gear4", "Table 1", p)
    assert reg.lyapunov < reg.lambda_tol and reg.K is not None and reg.K < 0.5
    assert reg.verdict == FAILS and reg.twin_growth < 1e3
    ch = chaos_test(r, "gear4", "rattling", rattle(p))
    assert ch.lyapunov > 3 * ch.stderr and ch.lyapunov > 0.1 and ch.K > 0.9
    assert ch.verdict == HOLDS and ch.contact_changes > 0 and ch.twin_growth > 1e4


def test_cli_json(tmp_path):
    r = subprocess.run([sys.executable, "-m", "gearsym", "reproduce", "--out", str(tmp_path),
                        "--t-end", "60", "--discard", "20", "--max-transient", "100",
                        "--points", "0", "--no-chaos", "--json", "--no-progress"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["report"].endswith("report.md") and d["models"] == list(VARIANTS)
    assert {c["key"] for c in d["conclusions"]} == set(STUDIES)
    assert {c["key"] for c in d["rattling"]} == set(STUDIES) and d["sensitivity"] is None


@pytest.mark.parametrize("bad", [("--t-end", "10", "--discard", "20"), ("--points", "1"),
                                 ("--decay", "2"), ("--max-transient", "nan")])
def test_cli_bad_input(tmp_path, bad):
    r = subprocess.run([sys.executable, "-m", "gearsym", "reproduce", "--out", str(tmp_path),
                        *bad], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("gearsym: error:")
    assert r.stderr.count("\n") == 1


def test_cli_refuses_non_empty_out(tmp_path):
    (tmp_path / "keep.txt").write_text("x")
    r = subprocess.run([sys.executable, "-m", "gearsym", "reproduce", "--out", str(tmp_path),
                        "--t-end", "60", "--discard", "20", "--no-progress"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("gearsym: error:")
    assert "--force" in r.stderr


def test_step_rule_against_the_modes_and_rk4_stability(small):
    # each model's step keeps its highest mode inside RK4's stability interval (|omega h| <
    # 2 sqrt 2) and below the step's Nyquist frequency, which the band check reaches
    for v, b in small.bands.items():
        assert b["omega_h"] < 2 * math.sqrt(2), v
        assert b["highest_mode_hz"] < b["nyquist_step_hz"], v
    # the rule is needed: at the undivided step the rotating models' mesh mode is beyond
    # RK4's stability limit (simulate refuses the step, naming the one it needs)
    from gearsym import load_params, simulate_ensemble

    for v in ("gear4-torsional", "gear6"):
        assert 2 * math.pi * small.bands[v]["highest_mode_hz"] * 0.01 > 2 * math.sqrt(2)
        with pytest.raises(InputError, match="beyond RK4's stability limit"):
            simulate_ensemble(v, [load_params("table1")], t_end=100.0, dt=0.01, every=10)


def test_a_stiffer_mesh_divides_the_step(runner):
    # K_m0 x 10: the stiffest mode is sqrt(10) times faster, and so is the step's division
    from gearsym.params import load_params

    p = load_params("table1")
    k0 = runner.substeps("gear6", p)
    stiff = p.replace(K_m0=1e5, K_0=2e4)
    w0, w1 = runner.linear("gear6", p)[1], runner.linear("gear6", stiff)[1]
    assert w1 / w0 == pytest.approx(math.sqrt(10), rel=0.05)
    assert runner.substeps("gear6", stiff) == math.ceil(k0 * w1 / w0 - 1e-9)
