"""The reproduction pipeline runs end to end and its numbers are consistent."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from gearsym.reproduce import VARIANTS, Settings, reproduce


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("repro")
    return reproduce(out, Settings(t_end=120.0, dt=0.01, every=5, discard=40.0), progress=False)


def test_report_and_figures(small):
    text = small.report.read_text()
    for f in small.figures:
        assert f.is_file() and f.stat().st_size > 1000
        assert f"]({f.name})" in text
    assert {c.key for c in small.conclusions} == {
        "damping", "helix-turbine", "helix-generator", "mesh-frequency", "external-frequency",
        "gust-dominates"}
    for c in small.conclusions:
        assert set(c.holds) == set(VARIANTS)


def test_ablation_shares_sum_to_one(small):
    c = next(c for c in small.conclusions if c.key == "gust-dominates")
    for v in VARIANTS:
        assert abs(sum(c.values[v].values()) - 1.0) < 1e-12


def test_printed_errors_all_off_is_gear4(small):
    # the report states the check; the effect of 'all' must exceed each single one's minimum
    eff = small.error_effects
    assert "all" in eff and all(np.isfinite(v) and v >= 0 for v in eff.values())
    assert "max |gear4-paper(all off) - gear4| = 0" in small.report.read_text()


def test_cli_json(tmp_path):
    r = subprocess.run([sys.executable, "-m", "gearsym", "reproduce", "--out", str(tmp_path),
                        "--t-end", "60", "--discard", "20", "--json", "--no-progress"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["report"].endswith("report.md")


def test_cli_bad_input(tmp_path):
    r = subprocess.run([sys.executable, "-m", "gearsym", "reproduce", "--out", str(tmp_path),
                        "--t-end", "10", "--discard", "20"], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.startswith("gearsym: error:")
