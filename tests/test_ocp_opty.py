"""gearsym's gust-rejection optimum against opty's direct collocation on the derivation's
symbolic equations of motion (skipped without opty and cyipopt)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

pytest.importorskip("opty")
pytest.importorskip("cyipopt")
pytestmark = pytest.mark.filterwarnings("ignore::DeprecationWarning")


def test_opty_collocation_agrees_with_the_shooting_optimum():
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "ocp_opty.py"
    spec = importlib.util.spec_from_file_location("ocp_opty", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    from gearsym.ocp import solve
    from gearsym.ocp.transcription import Context

    pr = bench.gearsym_problem()
    ours = solve(pr, verify=False)
    _, cost, _, _, status = bench.opty_solve(pr, Context(pr), nodes=241)
    assert b"successfully" in status
    # a free torque per node (opty) against 12 held intervals (gearsym), different
    # discretisations of the same objective: the optima agree to 1e-3
    assert abs(cost - ours.cost) < 1e-3 * ours.cost
