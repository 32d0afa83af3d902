"""The benchmark harness: its contenders agree with gearsym, and the check can fail.

No time is asserted anywhere (the machine is shared and noisy); ``gearsym bench`` itself is
only run in its tiny mode (``--steps``) to see that it runs and that its JSON parses.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from gearsym import bench
from gearsym.bench import checkout
from gearsym.bench.targets import Target, evaluate_targets, load_targets
from gearsym.errors import InputError
from gearsym.model import load_model
from gearsym.params import load_params

#: the contender definitions and oracles of the checkout (benchmarks/contenders)
oracles = checkout.contenders()

N_STEPS = 300     # 3 s from rest: the gap, the first impact and drive-side contact
EVERY = 3


@pytest.fixture(scope="module")
def setup():
    params = load_params("table1")
    model = load_model("gear4", backend="c")
    p = model.pack(params)
    refs = bench.reference_trajectories(model, p, N_STEPS, EVERY)
    return params, model, p, refs


@pytest.fixture(scope="module")
def casadi_c_library(setup, tmp_path_factory):
    """The CasADi contender compiled once; a function of the parameter vector it is given."""
    _, model, _, _ = setup
    work = tmp_path_factory.mktemp("casadi_c")
    fn = oracles.casadi_rhs_function(model.param_names)
    lib, _, _ = oracles.casadi_sx.compile_c(fn, work)
    return lib, fn


def _agreement(contender, refs):
    return bench.check_agreement([contender], refs, N_STEPS, EVERY)[0]


def test_the_references_leave_the_backlash_gap(setup):
    """The check covers contact: from rest u is in the gap, after 3 s the mesh is loaded."""
    _, model, p, refs = setup
    x = refs["rk4"]
    assert np.all(np.isfinite(x)) and np.abs(x[-1]).max() > 0.1
    u = model.outputs(np.arange(len(x)) * bench.DT * EVERY, x, p)["u"]
    assert abs(u[0]) <= p[model.param_names.index("sigma")]
    assert abs(u[-1]) > p[model.param_names.index("sigma")]


def test_python_and_numpy_contenders_agree(setup):
    params, _, _, refs = setup
    for c in (oracles.python_contender(params), oracles.numpy_contender(params)):
        a = _agreement(c, refs)
        assert a.ok, a


def test_casadi_contenders_agree(setup, casadi_c_library):
    _, _, p, refs = setup
    lib, fn = casadi_c_library
    c_c = oracles.c_loop_contender("casadi-c", "CasADi C", lib, p, {}, "")
    c_py = oracles.casadi_py_contender(fn, p, {})
    for c in (c_c, c_py):
        a = _agreement(c, refs)
        assert a.ok, a


def _hand_contender(params, tmp_path, scale=None):
    from gearsym.bench.native import compile_shared

    lib = tmp_path / "c_hand.so"
    compile_shared(oracles.c_hand.SOURCE, lib, oracles.c_hand.runtime_flags())
    q = oracles.c_hand.hand_params(params)
    if scale is not None:
        q[oracles.c_hand.ORDER.index(scale[0])] *= scale[1]
    return oracles.c_loop_contender("c-hand", "hand-written C", lib, q, {}, "")


def test_the_hand_written_c_kernel_agrees_and_its_check_can_fail(setup, tmp_path):
    """The hand-written kernel (its own equations, parameter folding and phasors) agrees with
    gearsym to rounding; with the mesh damping or the backlash changed by 1e-3 it does not."""
    params, _, _, refs = setup
    a = _agreement(_hand_contender(params, tmp_path), refs)
    assert a.ok, a
    for name in ("C_m", "sigma", "K_l"):
        bad = _agreement(_hand_contender(params, tmp_path, (name, 1.001)), refs)
        assert not bad.ok, (name, bad)


def _fast_contender(params, tmp_path, key="c-fast", scale=None):
    from gearsym.bench.native import compile_shared

    lib = tmp_path / f"{key}.so"
    compile_shared(oracles.fast_rk4.SOURCE, lib, oracles.fast_rk4.flags(key))
    q = oracles.c_hand.hand_params(params)
    if scale is not None:
        q[oracles.c_hand.ORDER.index(scale[0])] *= scale[1]
    return oracles.c_loop_contender(key, "hand-tuned C", lib, q, {}, "")


@pytest.mark.parametrize("key", ["c-fast", "c-fast-slp"])
def test_the_hand_tuned_c_kernel_agrees_and_its_check_can_fail(setup, tmp_path, key):
    """The kernel written for speed (its own folding of the parameters and of the mesh damping
    into the speeds' coefficients, the contact as a branch, contracted multiply-adds) agrees
    with gearsym to rounding; with the mesh damping, the backlash, a shaft stiffness or the
    torque's amplitude changed by 1e-3 it does not."""
    params, _, _, refs = setup
    a = _agreement(_fast_contender(params, tmp_path, key), refs)
    assert a.ok and a.error < 1e-11, a
    for name in ("C_m", "sigma", "K_l", "T_0"):
        bad = _agreement(_fast_contender(params, tmp_path, key, (name, 1.001)), refs)
        assert not bad.ok, (name, bad)


def test_the_cpu_clock_does_not_count_waiting():
    """--cpu times the thread's CPU time: a call that sleeps 50 ms costs (almost) nothing."""
    import time

    from gearsym.bench.timing import timed

    assert timed(lambda n: time.sleep(0.05), 1) >= 0.05e9
    assert timed(lambda n: time.sleep(0.05), 1, cpu=True) < 0.02e9


def test_the_user_path_contenders_are_gearsyms_rk4_and_their_check_can_fail(setup):
    """gearsym.simulate end to end and the raw loop with the user path's sampling (what
    ``gearsym bench`` times as the user's cost) give the reference RK4 states bit for bit
    (the same C loop under both); with K_l off by 1e-3 both fail the check."""
    from gearsym.bench.contender import user_contenders

    params, model, _, refs = setup
    keys = ["gearsym-samples", "gearsym-simulate"]
    cs = user_contenders(model, params, {"derive_s": 1.0}, keys, every=10)
    assert [c.key for c in cs] == keys
    for c in cs:
        a = _agreement(c, refs)
        assert a.ok and a.error == 0.0, a
        assert c.setup_s == {"derive_s": 1.0} and c.run(N_STEPS) is None
    bad = params.replace(K_l=params["K_l"] * (1 + 1e-3))
    for c in user_contenders(model, bad, {}, keys, every=10):
        assert not _agreement(c, refs).ok, c.key


def test_the_measured_clock_is_the_cores_within_turbo_and_does_not_depend_on_the_count(
        tmp_path):
    """The dependent imul chain (3 cycles each) over the thread's CPU time gives the core's
    clock: within a factor 2 of /proc/cpuinfo's nominal MHz (turbo or power saving move it,
    not by 2x), and the same clock (within 25 %) from chains of 5x different lengths."""
    import platform
    import re
    from pathlib import Path

    from gearsym.bench.clock import measure_clock_ghz

    info = Path("/proc/cpuinfo")
    mhz = re.search(r"^cpu MHz\s*:\s*([0-9.]+)", info.read_text(), re.M) \
        if info.is_file() else None
    if platform.machine() != "x86_64" or mhz is None:
        pytest.skip("the imul chain is x86-64 code; the nominal clock is /proc/cpuinfo's")
    nominal = float(mhz.group(1)) / 1000.0
    short = measure_clock_ghz(tmp_path, seconds=0.0005, repeats=10)
    long = measure_clock_ghz(tmp_path, seconds=0.0025, repeats=10)
    assert 0.5 * nominal < long < 2.0 * nominal, (long, nominal)
    assert short == pytest.approx(long, rel=0.25)


def test_op_counts_are_the_expressions_by_hand():
    """SymPy's and CasADi's counts of x y + sin x - x/y (and x^3): one of each operation."""
    import casadi as ca
    import sympy as sp

    from gearsym.bench.flops import casadi_op_counts, sympy_op_counts

    x, y = sp.symbols("x y")
    assert sympy_op_counts([x * y + sp.sin(x) - x / y, x**3]) == {
        "ADD": 1, "SUB": 1, "MUL": 1, "DIV": 1, "SIN": 1, "POW": 1}
    assert sympy_op_counts([x]) == {}
    X, Y = ca.SX.sym("x"), ca.SX.sym("y")
    assert casadi_op_counts(ca.Function("f", [X, Y], [X * Y + ca.sin(X) - X / Y])) == {
        "ADD": 1, "SUB": 1, "MUL": 1, "DIV": 1, "SIN": 1}


def test_the_flops_per_rk4_step_and_the_scalar_limit_by_hand():
    """The flop analysis of made-up counts, by hand: per RK4 step 4 right-hand sides and
    13 flops per state of the combination (8 states: 104; 48 of them fused), gearsym's two
    excitation evaluations and two rotations of 6 flops (2 fused) per phasor pair; the limit
    (flops - fused) / 2 per cycle at the given clocks."""
    from gearsym.bench.flops import contender_flops, flop_analysis

    probe = {"ops_plain_rhs": {"ADD": 10, "MUL": 20, "POW": 1, "SIN": 2, "Piecewise": 1},
             "ops_gearsym_state_rhs": {"ADD": 8, "MUL": 12, "DIV": 1},
             "ops_gearsym_excitation": {"MUL": 3, "COS": 1}, "n_phasor_pairs": 2,
             "fma_gearsym_state_rhs": 5, "fma_gearsym_excitation": 1}
    casadi = {"ADD": 5, "SQ": 2, "TWICE": 1, "SIN": 1, "IF_ELSE_ZERO": 3}
    f = flop_analysis(probe, casadi, clock_ghz=2.0, measured_ghz=4.0)
    s = f["sympy-c"]    # 31 arithmetic: 4 * 31 + 104 = 228 flops, 114 cycles
    assert s["rhs"] == {"arith": 31, "transcendental": 2, "other": 1}
    assert (s["per_step_arith"], s["per_step_transcendental"]) == (228, 8)
    assert (s["limit_cycles"], s["limit_ns"], s["limit_ns_measured"]) == (114, 57, 28.5)
    c = f["casadi-c"]   # SQ and TWICE are arithmetic: 8; 4 * 8 + 104 = 136
    assert c["rhs"] == {"arith": 8, "transcendental": 1, "other": 3}
    assert (c["per_step_arith"], c["limit_ns"]) == (136, 34)
    g = f["gearsym"]    # 4 * 21 + 2 * 3 + 2 * 12 + 104 = 218; fused 4*5 + 2*1 + 2*4 + 48 = 78
    assert (g["rotation_flops"], g["per_step_arith"], g["per_step_fma"]) == (12, 218, 78)
    assert (g["limit_cycles"], g["limit_ns"], g["limit_ns_measured"]) == (70, 35, 17.5)
    assert g["limit_ns_ensemble_avx512"] == 35 / 8
    assert math.isnan(flop_analysis(probe, None, math.nan)["gearsym"]["limit_ns"])
    assert "casadi-c" not in flop_analysis(probe, None, 2.0)
    # the row a contender shows: the interpreted CasADi is the CasADi C's SX function, the
    # hand-written ones have none, every gearsym contender gearsym's
    assert contender_flops("casadi-py", f) is c and contender_flops("numba", f) is None
    assert contender_flops("gearsym-ens2", f) is g and contender_flops("sympy-c", f) is s


def test_the_set_up_timer_runs_this_gearsym_and_counts_waiting():
    """The command the set-up timings run is a working gearsym (its help lists the bench),
    and their clock is the wall clock: a child that sleeps 0.2 s takes at least 0.2 s."""
    from gearsym.bench.setup_timing import _wall, gearsym_command

    w, r = _wall([*gearsym_command(), "--help"])
    assert r.returncode == 0 and "bench" in r.stdout and w > 0
    w, r = _wall([sys.executable, "-c", "import time; time.sleep(0.2); print('done')"])
    assert r.returncode == 0 and r.stdout == "done\n" and w >= 0.2


def test_scipy_contenders_agree_with_the_tight_reference(setup):
    params, _, _, refs = setup
    for method in ("RK45", "DOP853"):
        c = oracles.scipy_contender(method, params)
        a = _agreement(c, refs)
        assert a.ok and a.tolerance == bench.ADAPTIVE_RTOL, a
        assert c.stats["nfev"] > 0


def test_gearsym_ensembles_agree(setup):
    _, model, p, refs = setup
    for c in bench.gearsym_contenders(model, p, {}, [1, 2]):
        a = _agreement(c, refs)
        assert a.ok and a.error == 0.0, a     # same code path: bit for bit


def test_numba_contender_agrees(setup):
    pytest.importorskip("numba")
    params, _, _, refs = setup
    a = _agreement(oracles.numba_contender(params), refs)
    assert a.ok, a


def test_the_contenders_agree_without_backlash(setup, casadi_c_library):
    """sigma = 0: no gap, the gated mesh damping acts at u = 0 too. From rest u = 0 and
    du/dt = -e_0 2 pi f_e, so a contender whose gate is 0 at u = 0 misses C_m du/dt in its
    first stage; with a soft, strongly damped mesh that is far outside the tolerance."""
    params, model, _, _ = setup
    q = params.replace(sigma=0.0, K_m0=1.0, K_0=0.2, C_m=1.0, e_0=0.1, T_1=0.0, T_m0=0.0)
    p = model.pack(q)
    refs = bench.reference_trajectories(model, p, N_STEPS, EVERY)
    lib, fn = casadi_c_library
    cs = [oracles.python_contender(q), oracles.numpy_contender(q),
          oracles.c_loop_contender("casadi-c", "CasADi C", lib, p, {}, ""),
          oracles.casadi_py_contender(fn, p, {})]
    try:
        cs.append(oracles.numba_contender(q))
    except ImportError:
        pass
    for c in cs:
        a = _agreement(c, refs)
        assert a.ok, a


def test_check_rejects_any_parameter_perturbed_by_1e_3(setup):
    """Any one parameter changed by 1e-3 (relative) in one contender fails the check.

    (The weakest, C_m = 0.001 N s/m, moves the 3 s trajectory by 8e-9 of its range; the
    rounding differences between agreeing contenders are ~1e-13.)
    """
    params, model, _, refs = setup
    passed = []
    for name in model.param_names:
        bad = params.replace(**{name: params[name] * (1 + 1e-3)})
        if _agreement(oracles.python_contender(bad), refs).ok:
            passed.append(name)
    assert passed == []


@pytest.mark.parametrize("name", ["K_l", "beta", "T_1", "r3", "K_m0"])
def test_check_rejects_a_strong_parameter_perturbed_by_1e_6(setup, name):
    params, _, _, refs = setup
    bad = params.replace(**{name: params[name] * (1 + 1e-6)})
    a = _agreement(oracles.python_contender(bad), refs)
    assert not a.ok and a.error > 10 * a.tolerance, a


def test_check_rejects_a_perturbed_c_contender(setup, casadi_c_library):
    _, model, p, refs = setup
    lib, _ = casadi_c_library
    q = p.copy()
    q[model.param_names.index("K_h")] *= 1 + 1e-6
    a = _agreement(oracles.c_loop_contender("casadi-c", "CasADi C", lib, q, {}, ""), refs)
    assert not a.ok, a


def test_check_rejects_a_perturbed_adaptive_contender(setup):
    params, _, _, refs = setup
    bad = params.replace(T_1=params["T_1"] * (1 + 1e-3))
    assert not _agreement(oracles.scipy_contender("DOP853", bad), refs).ok


def test_trajectory_error_is_infinite_for_nan_or_a_wrong_shape(setup):
    _, _, _, refs = setup
    ref = refs["rk4"]
    x = ref.copy()
    x[5, 2] = np.nan
    assert bench.trajectory_error(x, ref) == math.inf
    assert bench.trajectory_error(ref[:-1], ref) == math.inf
    assert bench.trajectory_error(ref, ref) == 0.0


def test_a_crashing_contender_fails_the_check(setup):
    _, _, _, refs = setup

    def boom(n, every):
        raise RuntimeError("broken")

    c = bench.Contender("broken", "broken", lambda n: None, boom)
    assert not _agreement(c, refs).ok


def test_target_verdicts_say_by_how_much():
    met = Target("speed", 6.0, 5.0, "x", True)
    low = Target("speed", 4.0, 5.0, "x", True)
    slow = Target("time", 1.5, 1.0, "s", False)
    assert met.met and met.verdict == "met"
    assert not low.met and "MISSED by 1.25x" in low.verdict and "20 % short" in low.verdict
    assert not slow.met and "MISSED by 1.50x" in slow.verdict
    assert Target("t", math.nan, 1.0, "s", False).verdict == "not measured"
    noisy = Target("threads", 1.0, 1.8, "x", True, measured_min=1.9)
    assert not noisy.met and "met on the minima" in noisy.verdict


def test_the_flag_sweep_calls_its_libraries_with_the_models_signatures(setup, tmp_path):
    """Each flag set's library is called through the signatures of the loaded model: the
    runtime set reproduces the first set's state after 2000 steps, its ensemble bit for bit."""
    from gearsym.bench.flags import measure_flags

    _, model, p, _ = setup
    info = measure_flags(model, p, tmp_path, bench.Settings().tiny(5),
                         sets={"O2": ("-O2", "-ffp-contract=off")})
    assert set(info["sets"]) == {"O2", "runtime"}
    runtime = info["sets"]["runtime"]
    assert runtime["ensemble_equals_single"]
    assert runtime["deviation_from_first_set"] <= bench.RK4_RTOL
    assert runtime["single_ns"]["n"] == 1 and runtime["ensemble_ns"]["median"] > 0
    # the ensemble on two threads too, where there are two cores and OpenMP
    from gearsym import build

    if (os.cpu_count() or 1) >= 2 and build._openmp_works(tuple(build.compiler())):
        assert runtime["ensemble2_ns"]["n"] == 1 and runtime["ensemble2_ns"]["median"] > 0


def _report(ns_per_step: dict[str, float], system: dict) -> bench.BenchReport:
    results = [bench.ContenderResult(k, k, "step", [v, 2 * v], 1, {}, None, "", None)
               for k, v in ns_per_step.items()]
    return bench.BenchReport({}, "", {}, results, {}, {}, {}, system, {}, [])


def test_targets_come_from_the_data_file(tmp_path):
    path = tmp_path / "targets.toml"
    path.write_text('[[speedup]]\nname = "vs numba"\nslow = "numba"\nfast = "gearsym"\n'
                    'at_least = 3.0\n\n[[wall_time]]\nname = "help"\nmeasure = "cli-help"\n'
                    'below = 0.5\n\n[[wall_time]]\nname = "derive"\nmeasure = "derive"\n'
                    'below = 2.0\n')
    specs = load_targets(path)
    # the samples are v and 2 v: medians 60 / 15, minima 40 / 10
    report = _report({"gearsym": 10.0, "numba": 40.0},
                     {"cli": {"help_s": {"median": 0.6, "min": 0.4}},
                      "derive": {"error": "failed", "wall_s": 1.0}})
    speed, helps, derive = evaluate_targets(report, specs)
    assert (speed.name, speed.target, speed.unit, speed.higher_is_better) == \
        ("vs numba", 3.0, "x", True)
    assert speed.measured == pytest.approx(60.0 / 15.0) and speed.measured_min == 4.0
    assert speed.met
    assert (helps.measured, helps.measured_min, helps.target) == (0.6, 0.4, 0.5)
    assert not helps.met and "met on the minima" in helps.verdict
    assert derive.verdict == "not measured"       # build_artifacts() failed: no measurement


def test_the_checkout_targets_load_and_name_known_contenders():
    specs = load_targets(checkout.targets_file())
    assert specs and all(s.kind in ("speedup", "wall_time") for s in specs)
    named = {k for s in specs if s.kind == "speedup" for k in (*s.slow, *s.fast)}
    assert named <= set(bench.ALL_CONTENDERS)
    assert {"c-fast", "c-fast-slp"} <= named  # the hand-tuned limit is a target


def test_a_target_over_several_contenders_takes_the_fastest(tmp_path):
    """``fast = [a, b]``: the ratio over whichever of them ran faster (medians and minima each
    on their own), e.g. a kernel compiled two ways."""
    path = tmp_path / "targets.toml"
    path.write_text('[[speedup]]\nname = "limit"\nslow = "gearsym"\n'
                    'fast = ["c-fast", "c-fast-slp"]\nat_most = 1.05\n')
    (spec,) = load_targets(path)
    assert spec.slow == ("gearsym",) and spec.fast == ("c-fast", "c-fast-slp")
    # samples v and 2 v: medians 1.5 v, minima v
    (t,) = evaluate_targets(_report({"gearsym": 10.0, "c-fast": 12.0, "c-fast-slp": 9.8}, {}),
                            [spec])
    assert t.measured == pytest.approx(10.0 / 9.8) and t.measured_min == pytest.approx(10 / 9.8)
    assert t.met and not t.higher_is_better
    (t,) = evaluate_targets(_report({"gearsym": 10.0, "c-fast": 9.0}, {}), [spec])
    assert t.measured == pytest.approx(10.0 / 9.0) and not t.met  # c-fast-slp did not run


@pytest.mark.parametrize("text, match", [
    ("[[speedup]]\nname = 'x'\nslow = 'matlab'\nfast = 'gearsym'\nat_least = 2\n", "matlab"),
    ("[[wall_time]]\nname = 'x'\nmeasure = 'coffee'\nbelow = 2\n", "coffee"),
    ("[[speedup]]\nname = 'x'\nslow = 'numba'\n", "lacks"),
    ("[[speed]]\n", "unknown table"),
    ("[[speedup\n", "cannot read"),
])
def test_a_bad_targets_file_is_one_line_error(tmp_path, text, match):
    path = tmp_path / "targets.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=match) as err:
        load_targets(path)
    assert "\n" not in str(err.value)


def test_the_checkout_defines_every_other_contender():
    assert set(oracles.BUILDERS) == set(bench.ALL_CONTENDERS) - set(bench.OWN_CONTENDERS)


def test_the_bench_help_lists_every_contender():
    r = subprocess.run([sys.executable, "-m", "gearsym", "bench", "--help"],
                       capture_output=True, text=True, check=True)
    assert " ".join(r.stdout.split()).replace("- ", "-").count(
        ", ".join(bench.ALL_CONTENDERS)) == 1


def test_bench_without_a_checkout_is_one_line_and_exit_2(tmp_path, monkeypatch, capsys):
    from gearsym.cli import main

    monkeypatch.setattr(checkout, "ROOT", tmp_path)          # an installed package: no benchmarks/
    monkeypatch.delitem(sys.modules, checkout.PACKAGE)
    assert main(["bench", "--steps", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("gearsym: error: gearsym bench needs a source checkout (the "
                          "benchmarks/ directory)")
    assert err.count("\n") == 1 and "Traceback" not in err
    assert main(["bench", "--help"]) == 0                    # the help needs no checkout


@pytest.mark.slow
def test_gearsym_bench_quick_json_runs_and_parses(tmp_path):
    out_md = tmp_path / "bench.md"
    proc = subprocess.run(
        [sys.executable, "-m", "gearsym", "bench", "--quick", "--json", "--steps", "20",
         "--skip", "flags", "--skip", "derive", "--skip", "cli", "--out", str(out_md)],
        capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    keys = {c["key"] for c in report["contenders"]}
    assert {"python", "numpy", "sympy-c", "casadi-c", "c-hand", "casadi-py", "scipy-rk45",
            "scipy-dop853", "gearsym", "gearsym-ens1", "gearsym-ens2"} <= keys
    assert report["failed"] == {}
    for c in report["contenders"]:
        assert c["agreement"]["ok"], c
        assert c["median_ns"] > 0 and c["min_ns"] <= c["median_ns"] <= c["max_ns"]
    assert {t["name"] for t in report["targets"]}
    assert "gearsym bench" in proc.stderr          # progress goes to stderr
    text = out_md.read_text()
    assert "| contender |" in text and "Targets" in text


def test_bench_rejects_unknown_contenders_and_parts():
    with pytest.raises(ValueError, match="unknown contender"):
        bench.run_bench(bench.Settings().tiny(1), contenders=["matlab"], progress=None)
    with pytest.raises(ValueError, match="unknown part"):
        bench.run_bench(bench.Settings().tiny(1), skip=["everything"], progress=None)


_INTEL_AVX2 = """processor\t: 0
vendor_id\t: GenuineIntel
cpu family\t: 6
model\t\t: 63
model name\t: Intel(R) Xeon(R) CPU E5-2680 v3 @ 2.50GHz
stepping\t: 2
cpu MHz\t\t: 2494.224
flags\t\t: fpu vme sse sse2 ssse3 sse4_1 sse4_2 avx avx2 fma bmi1 bmi2 hypervisor

processor\t: 1
vendor_id\t: GenuineIntel
model name\t: ignored: only the first processor is read
"""


def test_the_cpu_of_every_figure_is_named_and_an_avx2_cpu_skips_the_avx512_set():
    """An Intel AVX2 machine's /proc/cpuinfo (written out here): the label names vendor,
    family/model/stepping and the vector ISA; the x86-64-v4 flag set is compiled but not run
    there; the markdown and the JSON of a report carry the label with every figure."""
    from gearsym.bench.flags import lacking
    from gearsym.bench.machine import cpu_identity, cpu_label

    cpu = cpu_identity(_INTEL_AVX2, compiler=False)
    assert (cpu["vendor"], cpu["family"], cpu["model"], cpu["stepping"]) == (
        "GenuineIntel", 6, 63, 2)
    assert cpu["model_name"] == "Intel(R) Xeon(R) CPU E5-2680 v3 @ 2.50GHz"
    assert cpu["isa"] == ["sse4_2", "avx", "avx2", "fma"] and cpu["virtual"]
    label = cpu_label(cpu, 2)
    assert label.startswith("Intel(R) Xeon(R) CPU E5-2680 v3")
    assert "family/model/stepping 6/63/2" in label and "AVX2, no AVX-512" in label
    assert lacking("x86-64-v4", cpu["isa"]) == ["avx512f", "avx512dq", "avx512bw", "avx512vl"]
    assert lacking("x86-64-v3", cpu["isa"]) == [] and lacking("runtime", cpu["isa"]) == []

    machine = {"date": "d", "cpu_mhz": cpu["mhz"], "compiler": "cc", "python": "3",
               "versions": {}, "cpu_label": label, "cpu_id": cpu}
    flags = {"sets": {"x86-64-v4": {"flags": "-O3 -march=x86-64-v4", "compile_s": 1.0,
                                    "not_measured": "compiled; not run: the CPU lacks avx512f"}},
             "base_flags": ""}
    results = [bench.ContenderResult("gearsym", "gearsym", "step", [30.0, 31.0], 1, {}, None,
                                     "", None)]
    r = bench.BenchReport(machine, "gearsym bench", {"rounds": 2}, results, {}, {}, {}, {},
                          flags, [])
    text = r.to_markdown()
    assert f"- CPU: {label};" in text and "Every figure below was measured on this CPU" in text
    assert "| x86-64-v4 | `-O3 -march=x86-64-v4` | not measured | not measured |" in text
    data = r.to_dict()
    assert data["contenders"][0]["cpu"] == label
    assert data["flags"]["sets"]["x86-64-v4"]["cpu"] == label
