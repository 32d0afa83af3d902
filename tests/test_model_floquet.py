"""Floquet analysis of the model (gearsym.linear.model_floquet) against independent references.

References:
- a constant system: with K_0 = 0 the linearisation is autonomous and its monodromy over any
  T is expm(A T): multipliers exp(λ T) of the eigenvalues λ of A;
- the generic Floquet tool (gearsym.floquet.monodromy, RK4 in Python on A(t) = ∂f/∂x(t, x0)):
  in contact the models are linear, so the Jacobian does not depend on the state, and the
  monodromy of the generated C variational equations along the periodic orbit must equal it;
- parametric resonance theory: a lightly damped mode of frequency f_n whose stiffness varies
  at 2 f_m is unstable near the principal resonance 2 f_m = 2 f_n (Mathieu's first tongue)
  and stable away from it.
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import gearsym
from gearsym import linear
from gearsym.floquet import charts, floquet_from_monodromy, monodromy, orbit


@pytest.fixture(scope="module")
def table1():
    return gearsym.load_params("table1")


def assert_same_multipliers(a: np.ndarray, b: np.ndarray, atol: float) -> None:
    """Equal as multisets (paired by a minimum-distance assignment)."""
    from scipy.optimize import linear_sum_assignment

    a, b = np.asarray(a, dtype=complex), np.asarray(b, dtype=complex)
    assert a.shape == b.shape
    rows, cols = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    np.testing.assert_allclose(a[rows], b[cols], rtol=0, atol=atol)


@pytest.mark.parametrize("name", ["gear4", "gear6"])
def test_constant_stiffness_gives_exp_lambda_T(name, table1):
    model = gearsym.load_model(name)
    p = table1.replace(K_0=0.0)
    res = linear.model_floquet(model, p)
    lam = np.linalg.eigvals(linear.linearize(model, p).A)
    # RK4's local error on y' = λy is |hλ|⁵/120 a step: with |h λ_max| ≈ 0.02 that is
    # ~1e-7 after the few thousand steps of a period (for the fastest mode; twice that margin)
    h = res.period / res.n_steps
    tol = 2.0 * res.n_steps * (h * np.abs(lam).max()) ** 5 / 120 + 1e-12
    assert_same_multipliers(res.multipliers, np.exp(lam * res.period), atol=tol)
    assert res.newton_iterations <= 2 and res.in_contact


def test_monodromy_equals_the_generic_tool_along_the_orbit(table1):
    model = gearsym.load_model("gear4")
    res = linear.model_floquet(model, table1)
    pp = linear.periodic_parameters(model, table1)
    M = monodromy(lambda t: model.jac(t, res.x0, pp), res.period, n_steps=res.n_steps)
    np.testing.assert_allclose(res.result.monodromy, M, rtol=1e-8,
                               atol=1e-10 * np.abs(M).max())
    ref = floquet_from_monodromy(M, res.period)
    assert ref.verdict == res.verdict == "stable"


@pytest.mark.parametrize("name", ["gear4", "gear6"])
def test_periodic_orbit_is_periodic_and_in_contact(name, table1):
    model = gearsym.load_model(name)
    res = linear.model_floquet(model, table1)
    pp = linear.periodic_parameters(model, table1)
    xT, _ = orbit._monodromy(model, 0.0, res.period, res.n_steps, res.x0, pp)
    n = len(model.coordinates)
    shift = np.zeros(model.nx)
    if res.operating_point.rigid_direction is not None:
        shift[:n] = res.mean_speed * res.period * res.operating_point.rigid_direction
    np.testing.assert_allclose(xT - shift, res.x0, rtol=0,
                               atol=1e-9 * np.abs(res.x0).max())
    assert res.in_contact and res.contact_margin > 0
    assert res.period == pytest.approx(1.0 / (2.0 * table1["f_m"]))
    json.dumps(res.to_dict())


def test_gear6_rigid_multiplier_is_reported_and_excluded(table1):
    res = linear.model_floquet(gearsym.load_model("gear6"), table1)
    assert res.rigid_multiplier == pytest.approx(1.0, abs=1e-10)
    assert len(res.reduced.multipliers) == len(res.result.multipliers) - 1
    # the full spectrum still holds the multiplier 1; the verdict does not see it
    assert np.min(np.abs(res.result.multipliers - 1.0)) < 1e-10
    assert res.verdict == "stable" and res.spectral_radius < 1 - 1e-6
    assert res.mean_speed == pytest.approx(res.operating_point.turbine_speed, rel=1e-6)


def test_principal_parametric_resonance_of_the_mesh_mode(table1):
    """The gear4 mesh mode (16.05 Hz, ζ = 1.5e-4; K_0/K_m0 = 20 %) is unstable when the
    stiffness frequency 2 f_m is twice its frequency, stable a few per cent away."""
    model = gearsym.load_model("gear4")
    f_n = linear.modes(model, table1).frequencies_hz[-1]
    at = linear.model_floquet(model, table1.replace(f_m=f_n))
    assert at.verdict == "unstable" and at.spectral_radius > 1.01
    for factor in (0.9, 1.1):
        off = linear.model_floquet(model, table1.replace(f_m=factor * f_n))
        assert off.verdict == "stable"


def test_stability_chart_on_the_model(table1, tmp_path):
    model = gearsym.load_model("gear4")
    f_n = linear.modes(model, table1).frequencies_hz[-1]
    chart = linear.model_stability_chart(model, table1, ("f_m", 0.9 * f_n, f_n, 2),
                                         ("K_0", 0.0, 2e3, 2), progress=False)
    assert chart.spectral_radius.shape == (2, 2) and chart.n_failed == 0
    assert chart.stable[0, 0] and chart.stable[0, 1] and chart.stable[1, 0]
    assert not chart.stable[1, 1]      # at resonance with the fluctuation switched on
    chart.plot(str(tmp_path / "chart.png"))
    assert (tmp_path / "chart.png").stat().st_size > 0


def test_no_periodic_orbit_in_contact_is_an_error(table1):
    model = gearsym.load_model("gear4")
    f_n = linear.modes(model, table1).frequencies_hz[-1]
    # 2 f_m = f_n: the stiffness fluctuation drives the mesh mode at resonance; the response
    # leaves contact (rattle) and the linearisation about a contact orbit does not exist
    with pytest.raises(gearsym.errors.SimulationError, match="leaves contact"):
        linear.model_floquet(model, table1.replace(f_m=f_n / 2))


def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "gearsym", *args], capture_output=True,
                          text=True, timeout=120, check=False)


def test_cli_floquet(tmp_path):
    proc = _cli("floquet", "--model", "gear6", "--json", "--plot", str(tmp_path / "mu.png"))
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert d["verdict"] == "stable" and d["rigid_multiplier"] == pytest.approx(1.0, abs=1e-9)
    assert (tmp_path / "mu.png").exists()
    proc = _cli("floquet", "--chart", "f_m=0.4:0.6:2,K_0=0:2000:2", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    assert "stable at 4 of 4 points" in proc.stdout
    proc = _cli("floquet", "--chart", "f_m=0.4:0.6:2")
    assert proc.returncode == 2 and proc.stderr.startswith("gearsym: error: bad --chart")


def test_cli_chart_interrupted_and_resumed(tmp_path, monkeypatch, capsys):
    from gearsym.cli import main

    chart = ["floquet", "--model", "gear4", "--chart", "f_m=0.4:0.6:2,K_0=0:2000:3",
             "--no-progress"]
    assert main(chart) == 0  # the reference: no checkpoint
    reference = capsys.readouterr().out
    real, calls = linear.model_floquet, []

    def interrupted(*args, **kwargs):  # Ctrl-C during the 4th of 6 points
        calls.append(1)
        if len(calls) == 4:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    out = tmp_path / "chart.npz"
    monkeypatch.setattr(charts, "model_floquet", interrupted)
    assert main([*chart, "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert err.strip() == (f"gearsym: interrupted: 3 of 6 points saved in {out}; "
                           "run the same chart again to resume")
    assert gearsym.floquet.load_chart(out).n_pending == 3

    calls.clear()
    assert main([*chart, "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert len(calls) == 3 and "resuming" in captured.err
    assert captured.out == reference  # the resumed chart is the uninterrupted one
    # another parameter set must not reuse this chart's file
    assert main([*chart, "--out", str(out), "--set", "K_h=2.0"]) == 2
    assert "holds a different chart" in capsys.readouterr().err
    assert main(["floquet", "--model", "gear4", "--out", str(out)]) == 2
