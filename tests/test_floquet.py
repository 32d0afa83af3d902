"""Tests of gearsym.floquet against closed forms and the Mathieu characteristic values.

References:
- constant A: M = expm(A·T), multipliers exp(λ_i·T) (scipy.linalg.expm, numpy eig);
- Liouville's formula det M = exp(∫_0^T tr A dt);
- Mathieu's equation x'' + (a − 2q cos 2t) x = 0 (period π): the boundaries of the stability
  bands are the characteristic values a_m(q), b_m(q) (scipy.special.mathieu_a/_b, i.e. the
  Zhang & Jin routines); at a_0, b_2, a_2 tr M = +2 (π-periodic solutions), at b_1, a_1
  tr M = −2 (2π-periodic). Order a_0 < b_1 < a_1 < b_2 < a_2 < b_3; unstable in (b_m, a_m)
  and below a_0 (Abramowitz & Stegun §20, McLachlan 1947);
- damped Mathieu x'' + c x' + (a − 2q cos 2t) x = 0: x = e^{−ct/2} y turns it into the
  undamped equation with a − c²/4, so μ_c(a) = e^{−cπ/2} μ_0(a − c²/4).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq
from scipy.special import mathieu_a, mathieu_b

from gearsym.errors import InputError, SimulationError
from gearsym.floquet import (
    floquet,
    floquet_from_monodromy,
    load_chart,
    monodromy,
    stability_chart,
)

# RK4 steps per period π for the Mathieu tests: global error ~1e-8 in a at q = 5 (order 4,
# checked below), well inside the 1e-6 asked of the boundaries
MATHIEU_STEPS = 600


def mathieu(a: float, q: float, c: float = 0.0):
    def A(t: float) -> np.ndarray:
        return np.array([[0.0, 1.0], [-(a - 2.0 * q * np.cos(2.0 * t)), -c]])

    return A


def char_value(kind: str, m: int, q: float) -> float:
    return float(mathieu_a(m, q) if kind == "a" else mathieu_b(m, q))


# (kind, order, sign of tr M at the boundary, True if unstable just below the boundary)
CURVES = [("a", 0, +1, True), ("b", 1, -1, False), ("a", 1, -1, True), ("b", 2, +1, False),
          ("a", 2, +1, True)]  # fmt: skip


def bracket_half_width(kind: str, m: int, q: float) -> float:
    """A quarter of the distance to the nearest other characteristic value, at most 0.1."""
    values = [char_value(k, n, q) for k, n in [("a", 0), ("b", 1), ("a", 1), ("b", 2),
                                               ("a", 2), ("b", 3)]]  # fmt: skip
    ref = char_value(kind, m, q)
    gaps = [abs(v - ref) for v in values if v != ref]
    return min(0.1, 0.25 * min(gaps))


def test_constant_matrix_gives_matrix_exponential():
    rng = np.random.default_rng(1)
    A = rng.normal(size=(4, 4)) - 0.5 * np.eye(4)
    period = 1.3
    exact = scipy.linalg.expm(A * period)
    lam = np.linalg.eigvals(A)
    expected_mu = np.exp(lam * period)
    expected_mu = expected_mu[np.argsort(-np.abs(expected_mu))]
    for kwargs in ({"n_steps": 2000}, {"method": "dop853", "rtol": 1e-12}):
        M = monodromy(lambda t: A, period, **kwargs)
        np.testing.assert_allclose(M, exact, rtol=1e-9, atol=1e-11)
        res = floquet(lambda t: A, period, **kwargs)
        np.testing.assert_allclose(np.abs(res.multipliers), np.abs(expected_mu), rtol=1e-9)
        # each multiplier matches one exp(λT), and the exponents give back the eigenvalues
        for mu in res.multipliers:
            assert np.min(np.abs(expected_mu - mu)) < 1e-9
        np.testing.assert_allclose(
            np.sort_complex(res.exponents), np.sort_complex(lam), rtol=1e-9, atol=1e-9
        )
        assert res.spectral_radius == pytest.approx(np.exp(lam.real.max() * period), rel=1e-9)


def test_rk4_is_fourth_order():
    A = np.array([[0.0, 1.0], [-4.0, -0.3]])
    exact = scipy.linalg.expm(A * 2.0)
    errors = [np.abs(monodromy(lambda t: A, 2.0, n_steps=n) - exact).max() for n in (20, 40, 80)]
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    np.testing.assert_allclose(ratios, 16.0, rtol=0.1)


@pytest.mark.parametrize("method", ["rk4", "dop853"])
def test_liouville_determinant(method):
    rng = np.random.default_rng(2)
    A0, A1, A2 = (rng.normal(size=(3, 3)) for _ in range(3))
    omega = 2.0
    period = 2 * np.pi / omega

    def A(t: float) -> np.ndarray:
        return A0 + A1 * np.cos(omega * t) + A2 * np.sin(2 * omega * t)

    kwargs = {"n_steps": 3000} if method == "rk4" else {"method": "dop853", "rtol": 1e-12}
    M = monodromy(A, period, **kwargs)
    # ∫ tr A over a period: the cos/sin terms integrate to zero
    assert np.linalg.det(M) == pytest.approx(np.exp(period * np.trace(A0)), rel=1e-8)
    # the multipliers do not depend on where the period starts
    M_shift = monodromy(A, period, t0=0.7, **kwargs)
    np.testing.assert_allclose(
        np.sort(np.abs(np.linalg.eigvals(M_shift))),
        np.sort(np.abs(np.linalg.eigvals(M))),
        rtol=1e-7,
    )


@pytest.mark.parametrize("q", [0.5, 1.0, 2.5, 5.0])
def test_undamped_mathieu_boundaries_match_characteristic_values(q):
    for kind, m, sign, unstable_below in CURVES:
        ref = char_value(kind, m, q)
        d = bracket_half_width(kind, m, q)

        def excess(a: float, sign: int = sign) -> float:
            return np.trace(monodromy(mathieu(a, q), np.pi, n_steps=MATHIEU_STEPS)) - 2 * sign

        root = brentq(excess, ref - d, ref + d, xtol=1e-12)
        assert root == pytest.approx(ref, abs=1e-6), (kind, m, q)
        # the verdict flips there: "unstable" inside a tongue, "marginal" (conservative
        # system, |μ| = 1) inside a stable band
        below = floquet(mathieu(root - d / 2, q), np.pi).verdict
        above = floquet(mathieu(root + d / 2, q), np.pi).verdict
        expected = ("unstable", "marginal") if unstable_below else ("marginal", "unstable")
        assert (below, above) == expected, (kind, m, q)


def test_bisection_on_the_verdict_finds_the_boundaries():
    q = 1.0
    for kind, m, _, unstable_below in CURVES:
        ref = char_value(kind, m, q)
        d = bracket_half_width(kind, m, q)
        lo, hi = ref - d, ref + d  # one end unstable, the other not

        def unstable(a: float) -> bool:
            return floquet(mathieu(a, q), np.pi, n_steps=MATHIEU_STEPS).verdict == "unstable"

        assert unstable(lo) == unstable_below and unstable(hi) != unstable_below
        while hi - lo > 1e-7:
            mid = 0.5 * (lo + hi)
            if unstable(mid) == unstable_below:
                lo = mid
            else:
                hi = mid
        assert 0.5 * (lo + hi) == pytest.approx(ref, abs=1e-6), (kind, m)


def test_damping_stabilises_the_edge_of_the_first_tongue():
    q = 1.0
    a = char_value("b", 1, q) + 0.02  # inside the first unstable tongue (b_1, a_1), near b_1
    assert floquet(mathieu(a, q, 0.0), np.pi).verdict == "unstable"
    damped = floquet(mathieu(a, q, 0.2), np.pi)
    assert damped.verdict == "stable" and damped.stable
    # Liouville: det M = exp(−c·π)
    assert np.linalg.det(damped.monodromy) == pytest.approx(np.exp(-0.2 * np.pi), rel=1e-8)


def test_damped_mathieu_obeys_the_exponential_substitution():
    rng = np.random.default_rng(3)
    for a, q, c in zip(rng.uniform(-1, 6, 6), rng.uniform(0.2, 4, 6), rng.uniform(0.05, 1, 6),
                       strict=True):  # fmt: skip
        rho_c = floquet(mathieu(a, q, c), np.pi, method="dop853", rtol=1e-12).spectral_radius
        rho_0 = floquet(mathieu(a - c**2 / 4, q), np.pi, method="dop853", rtol=1e-12)
        assert rho_c == pytest.approx(np.exp(-c * np.pi / 2) * rho_0.spectral_radius, rel=1e-8)


def test_floquet_from_monodromy_orders_and_judges():
    theta = 0.4
    rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
    M = scipy.linalg.block_diag(0.5 * rot, [[0.9]], [[-0.2]])
    res = floquet_from_monodromy(M, 2.0)
    np.testing.assert_allclose(
        res.multipliers, [0.9, 0.5 * np.exp(1j * theta), 0.5 * np.exp(-1j * theta), -0.2]
    )
    np.testing.assert_allclose(np.exp(res.exponents * 2.0), res.multipliers)
    # eigenvectors belong to their multipliers
    np.testing.assert_allclose(M @ res.eigenvectors, res.eigenvectors * res.multipliers)
    assert res.verdict == "stable" and res.spectral_radius == pytest.approx(0.9)
    assert floquet_from_monodromy(np.diag([1.0 + 1e-9, 0.3]), 1.0).verdict == "marginal"
    assert floquet_from_monodromy(np.diag([1.0 + 1e-3, 0.3]), 1.0).verdict == "unstable"
    assert floquet_from_monodromy(np.diag([1.0 - 1e-3]), 1.0, tol=1e-2).verdict == "marginal"
    d = json.loads(json.dumps(res.to_dict()))
    assert d["multipliers"]["im"][1] == pytest.approx(0.5 * np.sin(theta))


def test_stability_chart_closed_form_and_plug_in(tmp_path, capsys):
    # A = diag(x, 2y): ρ = exp(T·max(x, 2y)) with T = 1 + x² (not symmetric in x and y)
    xs = np.array([-0.5, 0.0, 0.3])
    ys = np.array([-0.4, -0.1, 0.2, 0.25])

    def build(x, y):
        return lambda t: np.diag([x, 2.0 * y])

    def period_of(x, y):
        return 1.0 + x**2

    X, Y = np.meshgrid(xs, ys, indexing="ij")
    expected = np.exp((1 + X**2) * np.maximum(X, 2 * Y))
    chart = stability_chart(build, period_of, xs, ys, n_steps=400, x_label="x", y_label="y")
    assert chart.spectral_radius.shape == (3, 4)
    np.testing.assert_allclose(chart.spectral_radius, expected, rtol=1e-8)
    np.testing.assert_array_equal(chart.stable, expected < 1 - 1e-6)
    assert "Floquet" in capsys.readouterr().err  # tqdm progress bar on stderr

    # plug-in monodromy (as a compiled integrator would be): build returns what it needs
    def expm_monodromy(system, period):
        if system[0, 0] > 0.25:
            raise SimulationError("pretend failure")
        return scipy.linalg.expm(system * period)

    plugged = stability_chart(
        lambda x, y: np.diag([x, 2.0 * y]), period_of, xs, ys, progress=False,
        monodromy_fn=expm_monodromy,
    )  # fmt: skip
    assert plugged.n_failed == 4 and np.all(np.isnan(plugged.spectral_radius[2]))
    np.testing.assert_allclose(plugged.spectral_radius[:2], expected[:2], rtol=1e-12)
    assert capsys.readouterr().err == ""

    chart.plot(path=str(tmp_path / "chart.png"))
    assert (tmp_path / "chart.png").stat().st_size > 0
    json.dumps(chart.to_dict())


def test_interrupted_chart_resumes_from_its_checkpoint(tmp_path, capsys):
    # A = diag(x, 2y), T = 1: ρ = exp(max(x, 2y)) (closed form); the plug-in monodromy counts
    # its calls and is interrupted (Ctrl-C) at the 7th of 12 points
    xs, ys = np.array([-0.5, 0.0, 0.3]), np.array([-0.4, -0.1, 0.2, 0.25])
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    expected = np.exp(np.maximum(X, 2 * Y))
    calls = []

    def expm_monodromy(system, period, stop_at=None):
        calls.append(system)
        if len(calls) == stop_at:
            raise KeyboardInterrupt
        if system[1, 1] == 0.5:
            raise SimulationError("pretend failure at y = 0.25")
        return scipy.linalg.expm(system * period)

    def chart(key="", stop_at=None, file="chart.npz"):
        return stability_chart(
            lambda x, y: np.diag([x, 2.0 * y]), lambda x, y: 1.0, xs, ys, progress=False,
            monodromy_fn=lambda s, T: expm_monodromy(s, T, stop_at), checkpoint=tmp_path / file,
            checkpoint_key=key, checkpoint_every=0.0,
        )  # fmt: skip

    with pytest.raises(KeyboardInterrupt, match="6 of 12 points saved in .*chart.npz"):
        chart(stop_at=7)
    partial = load_chart(tmp_path / "chart.npz")
    assert (partial.n_pending, partial.n_failed) == (6, 1)  # row 0 and row 1 up to y = -0.1
    partial.save(tmp_path / "copy.npz")  # a partial chart keeps its failed and pending points
    copy = load_chart(tmp_path / "copy.npz")
    assert (copy.n_pending, copy.n_failed) == (6, 1)
    (tmp_path / "copy.npz").unlink()
    np.testing.assert_allclose(partial.spectral_radius[0, :3], expected[0, :3], rtol=1e-12)
    assert np.isnan(partial.spectral_radius[1:, :]).sum() == 6 and not [
        p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]

    calls.clear()
    full = chart()
    assert len(calls) == 6  # only the points the interrupted run did not reach
    assert "resuming" in capsys.readouterr().err and full.n_failed == 3
    ok = ys != 0.25
    np.testing.assert_allclose(full.spectral_radius[:, ok], expected[:, ok], rtol=1e-12)
    assert np.isnan(full.spectral_radius[:, ~ok]).all()

    calls.clear()
    again = chart()  # the finished file is the chart: nothing is computed again
    assert calls == [] and "complete" in capsys.readouterr().err
    np.testing.assert_array_equal(again.spectral_radius, full.spectral_radius)
    loaded = load_chart(tmp_path / "chart.npz")
    assert (loaded.n_pending, loaded.n_failed) == (0, 3)
    np.testing.assert_array_equal(loaded.spectral_radius, full.spectral_radius)

    # a checkpoint of another chart is refused, never mixed in; the file is left as it was
    before = (tmp_path / "chart.npz").read_bytes()
    with pytest.raises(InputError, match="different chart"):
        chart(key="another model")
    assert (tmp_path / "chart.npz").read_bytes() == before
    (tmp_path / "junk.npz").write_text("not a chart")
    with pytest.raises(InputError, match="not a readable stability chart"):
        chart(file="junk.npz")

    # save/load round trip of a chart made without a checkpoint
    full.save(tmp_path / "saved.npz")
    back = load_chart(tmp_path / "saved.npz")
    np.testing.assert_array_equal(back.spectral_radius, full.spectral_radius)
    assert (back.n_failed, back.n_pending, back.x_label) == (3, 0, full.x_label)


def test_mathieu_chart_and_multiplier_plot(tmp_path):
    c = 0.1
    a_values = np.linspace(-1.0, 3.0, 9)
    q_values = np.array([0.5, 1.5])
    chart = stability_chart(
        lambda a, q: mathieu(a, q, c), lambda a, q: np.pi, a_values, q_values,
        progress=False, n_steps=300,
    )  # fmt: skip
    n_stable_band = 0
    for j, q in enumerate(q_values):
        bands = [(char_value("a", 0, q), char_value("b", 1, q)),
                 (char_value("a", 1, q), char_value("b", 2, q))]  # fmt: skip
        for i, a in enumerate(a_values):
            # "ij" indexing: chart.spectral_radius[i, j] belongs to (a_values[i], q_values[j])
            assert chart.spectral_radius[i, j] == pytest.approx(
                floquet(mathieu(a, q, c), np.pi, n_steps=300).spectral_radius, rel=1e-12
            )
            # inside an undamped stable band (a − c²/4 shifted), damping gives ρ = e^{−cπ/2}
            shifted = a - c**2 / 4
            if any(lo + 1e-3 < shifted < hi - 1e-3 for lo, hi in bands):
                n_stable_band += 1
                assert chart.stable[i, j]
                assert chart.spectral_radius[i, j] == pytest.approx(np.exp(-c * np.pi / 2))
            if shifted < char_value("a", 0, q) - 0.1:  # below the lowest curve: unstable
                assert not chart.stable[i, j]
    assert n_stable_band >= 4  # the checks above did bite
    floquet(mathieu(1.0, 0.5), np.pi).plot(path=str(tmp_path / "mu.png"))
    assert (tmp_path / "mu.png").stat().st_size > 0


def test_bad_input_is_rejected():
    A = mathieu(1.0, 0.5)
    with pytest.raises(InputError):
        monodromy(A, -1.0)
    with pytest.raises(InputError):
        monodromy(A, np.pi, method="euler")
    with pytest.raises(InputError):
        monodromy(A, np.pi, method="dop853", n_steps=10)
    with pytest.raises(InputError):
        monodromy(lambda t: np.ones((2, 3)), 1.0)
    with pytest.raises(InputError):
        floquet_from_monodromy(np.ones((2, 3)), 1.0)
    with pytest.raises(InputError):
        floquet_from_monodromy(np.full((2, 2), np.nan), 1.0)
    with pytest.raises(InputError, match="too few"):  # RK4 far outside its stability region
        monodromy(lambda t: np.array([[-1e6]]), 1.0, n_steps=10)
    with pytest.raises(SimulationError):  # exp(800) overflows
        monodromy(lambda t: np.array([[800.0]]), 1.0, n_steps=400)
