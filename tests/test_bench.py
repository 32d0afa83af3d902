"""The benchmark harness: its contenders agree with gearsym, and the check can fail.

No time is asserted anywhere (the machine is shared and noisy); ``gearsym bench`` itself is
only run in its tiny mode (``--steps``) to see that it runs and that its JSON parses.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from gearsym import bench
from gearsym.model import load_model
from gearsym.params import load_params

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
    fn = bench.casadi_rhs_function(model.param_names)
    src = bench.write_c_contender(work, "casadi_c", bench.casadi_c_rhs(fn, work))
    bench.compile_shared(src, work / "casadi_c.so", bench.CASADI_C_FLAGS, include=[work])
    return work / "casadi_c.so", fn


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
    for c in (bench.python_contender(params), bench.numpy_contender(params)):
        a = _agreement(c, refs)
        assert a.ok, a


def test_casadi_contenders_agree(setup, casadi_c_library):
    _, _, p, refs = setup
    lib, fn = casadi_c_library
    c_c = bench.c_loop_contender("casadi-c", "CasADi C", lib, p, {}, "")
    c_py = bench.casadi_py_contender(fn, p, {})
    for c in (c_c, c_py):
        a = _agreement(c, refs)
        assert a.ok, a


def test_scipy_contenders_agree_with_the_tight_reference(setup):
    params, _, _, refs = setup
    for method in ("RK45", "DOP853"):
        c = bench.scipy_contender(method, params)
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
    a = _agreement(bench.numba_contender(params), refs)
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
        if _agreement(bench.python_contender(bad), refs).ok:
            passed.append(name)
    assert passed == []


@pytest.mark.parametrize("name", ["K_l", "beta", "T_1", "r3", "K_m0"])
def test_check_rejects_a_strong_parameter_perturbed_by_1e_6(setup, name):
    params, _, _, refs = setup
    bad = params.replace(**{name: params[name] * (1 + 1e-6)})
    a = _agreement(bench.python_contender(bad), refs)
    assert not a.ok and a.error > 10 * a.tolerance, a


def test_check_rejects_a_perturbed_c_contender(setup, casadi_c_library):
    _, model, p, refs = setup
    lib, _ = casadi_c_library
    q = p.copy()
    q[model.param_names.index("K_h")] *= 1 + 1e-6
    a = _agreement(bench.c_loop_contender("casadi-c", "CasADi C", lib, q, {}, ""), refs)
    assert not a.ok, a


def test_check_rejects_a_perturbed_adaptive_contender(setup):
    params, _, _, refs = setup
    bad = params.replace(T_1=params["T_1"] * (1 + 1e-3))
    assert not _agreement(bench.scipy_contender("DOP853", bad), refs).ok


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
    met = bench.Target("speed", 6.0, 5.0, "x", True)
    low = bench.Target("speed", 4.0, 5.0, "x", True)
    slow = bench.Target("time", 1.5, 1.0, "s", False)
    assert met.met and met.verdict == "met"
    assert not low.met and "MISSED by 1.25x" in low.verdict and "20 % short" in low.verdict
    assert not slow.met and "MISSED by 1.50x" in slow.verdict
    assert bench.Target("t", math.nan, 1.0, "s", False).verdict == "not measured"
    noisy = bench.Target("threads", 1.0, 1.8, "x", True, measured_min=1.9)
    assert not noisy.met and "met on the minima" in noisy.verdict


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
    assert {"python", "numpy", "sympy-c", "casadi-c", "casadi-py", "scipy-rk45",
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
