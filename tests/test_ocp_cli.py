"""NMPC closed loop and the ``gearsym ocp`` / ``gearsym mpc`` command lines."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from gearsym.ocp import Problem
from gearsym.ocp.mpc import compare, run_mpc

pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def gear6_problem(**kw):
    base = dict(horizon=0.3, intervals=6, substeps=10)
    base.update(kw)
    return Problem.create("gear6", "table1", **base)


def test_nmpc_regulates_speed_better_than_the_reference_laws():
    runs = compare(gear6_problem(), 0.6)
    speed = {k: r.metrics["speed_rms"] for k, r in runs.items()}
    assert speed["nmpc"] < speed["constant"] and speed["nmpc"] < speed["kw2"]
    assert all(r.metrics["separations"] == 0 for r in runs.values())
    # the closed loop is a replay of the applied torques: the plant is the exact model
    r = runs["nmpc"]
    assert len(r.u) == 12 and np.all(r.solve_times > 0)
    assert set(r.timing(0.05)) >= {"median_s", "p95_s", "max_s"}


def test_rti_follows_the_full_nmpc():
    full = run_mpc(gear6_problem(), 0.3)
    rti = run_mpc(gear6_problem(), 0.3, rti=True)
    assert np.max(np.abs(rti.u - full.u)) < 0.05 * max(np.ptp(full.u), 1e-3) + 1e-4


def cli(*args):
    return subprocess.run([sys.executable, "-m", "gearsym", *args], capture_output=True,
                          text=True, timeout=300)


def test_ocp_cli_json_round_trip(tmp_path):
    out = tmp_path / "o.json"
    r = cli("ocp", "--model", "gear4", "--params", "table2", "--set", "T_0=20", "--set",
            "f_i=2", "--horizon", "0.3", "--intervals", "6", "--substeps", "10",
            "--out", str(out))
    assert r.returncode == 0, r.stderr
    saved = json.loads(out.read_text())
    assert saved["problem"]["state_names"][0] == "theta1"
    assert saved["verification"]["holds_on_exact_model"]
    r2 = cli("ocp", "--problem", str(out), "--json")
    assert r2.returncode == 0, r2.stderr
    again = json.loads(r2.stdout)
    assert abs(again["solution"]["cost"] - saved["solution"]["cost"]) \
        < 1e-9 * saved["solution"]["cost"]


def test_mpc_cli_reports_timing():
    r = cli("mpc", "--model", "gear6", "--horizon", "0.2", "--t-end", "0.2", "--substeps",
            "10", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert set(d["runs"]) == {"nmpc", "constant", "kw2", "pi"}
    assert d["timing"]["control_interval_s"] == 0.05


@pytest.mark.parametrize("verb", ["ocp", "mpc"])
def test_every_option_has_help(verb):
    import importlib

    from gearsym.cli import COMMANDS, build_parser

    _, verbs = build_parser()
    importlib.import_module(COMMANDS[verb][0]).add_arguments(verbs[verb])
    for action in verbs[verb]._actions:
        assert action.help, f"{verb} {action.option_strings} has no help"


def test_bad_input_is_one_line():
    r = cli("mpc", "--horizon", "0.12", "--control-interval", "0.05")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "whole number" in r.stderr
