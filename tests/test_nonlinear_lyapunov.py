"""Tests of gearsym.nonlinear.lyapunov against published values and closed forms.

References:
- Lorenz (σ = 10, ρ = 28, β = 8/3): λ = (0.9056, 0, −14.5723) (J. C. Sprott, *Chaos and
  Time-Series Analysis*, Oxford 2003, Table A.1; long, converged runs);
- the trace of Lorenz's Jacobian is the constant −(σ + 1 + β): the full spectrum sums to it
  (Liouville), up to the RK4 map's O(h⁴) error in log det;
- x' = A x: the exponents are the sorted real parts of eig(A); those of the RK4 map are
  log|R(h λ_i)|/h with R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 (R(hA) = V R(hD) V⁻¹);
- scipy.linalg.expm as an exact propagator for the pluggable tangent step.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.linalg

from gearsym.errors import InputError, SimulationError
from gearsym.nonlinear.lyapunov import (
    LyapunovResult,
    largest_lyapunov,
    lyapunov_spectrum,
    rk4_tangent_step,
)

SIGMA, RHO, BETA = 10.0, 28.0, 8.0 / 3.0
LORENZ_PUBLISHED = (0.9056, 0.0, -14.5723)
LORENZ_TRACE = -(SIGMA + 1.0 + BETA)


def lorenz(t: float, x: np.ndarray) -> np.ndarray:
    return np.array([SIGMA * (x[1] - x[0]), x[0] * (RHO - x[2]) - x[1], x[0] * x[1] - BETA * x[2]])


def lorenz_jac(t: float, x: np.ndarray) -> np.ndarray:
    return np.array([[-SIGMA, SIGMA, 0.0], [RHO - x[2], -1.0, -x[0]], [x[1], x[0], -BETA]])


def _rk4_amplification(z: np.ndarray) -> np.ndarray:
    return 1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24


@pytest.fixture(scope="module")
def lorenz_run() -> LyapunovResult:
    # T = 1000 after a transient of 10: the block standard error of λ1 is ≈ 0.006 (runs
    # from four initial states gave 0.896-0.905), so ±0.03 is about five standard errors.
    # dt = 0.02 keeps h·|eig J| ≤ 0.5 on the attractor (RK4 bias of the exponents ~1e-3,
    # see the trace test for its size at this step).
    return lyapunov_spectrum(
        lorenz, lorenz_jac, [1.0, 1.0, 1.0], dt=0.02, t_end=1010.0, transient=10.0, renorm=0.1
    )


def test_lorenz_spectrum_matches_published_values(lorenz_run: LyapunovResult) -> None:
    lam = lorenz_run.exponents
    assert abs(lam[0] - LORENZ_PUBLISHED[0]) < 0.03
    # the zero exponent converges like 1/T (no fluctuating growth along the flow)
    assert abs(lam[1]) < 0.01
    assert abs(lam[2] - LORENZ_PUBLISHED[2]) < 0.03
    # the convergence estimates are of the size the scatter between runs shows
    assert 1e-3 < lorenz_run.stderr[0] < 0.02
    assert 0.0 < lorenz_run.spread[0] < 0.05
    assert lorenz_run.running.shape == (10000, 3)
    np.testing.assert_array_equal(lorenz_run.running[-1], lam)
    assert 2.0 < lorenz_run.kaplan_yorke_dimension < 2.1  # published 2.062


def test_lorenz_sum_is_the_trace_to_fourth_order() -> None:
    errors = []
    for dt in (0.01, 0.005):
        res = lyapunov_spectrum(
            lorenz, lorenz_jac, [1.0, 1.0, 1.0], dt=dt, t_end=20.0, transient=2.0, renorm=0.1
        )
        errors.append(abs(res.sum - LORENZ_TRACE))
    # the sum of log R_ii is log|det DΦ_h| whatever the tangent vectors: no statistics, only
    # the RK4 map's local det error, O(h⁵) a step
    assert errors[0] < 2e-4  # 1.5e-5 relative to the trace
    assert 12.0 < errors[0] / errors[1] < 20.0  # order 4: ratio 16


def test_largest_only_follows_the_first_vector_of_the_spectrum() -> None:
    kw = dict(dt=0.02, t_end=130.0, transient=30.0, renorm=0.1)
    one = largest_lyapunov(lorenz, lorenz_jac, [1.0, 1.0, 1.0], **kw)
    full = lyapunov_spectrum(lorenz, lorenz_jac, [1.0, 1.0, 1.0], **kw)
    assert one.exponents.shape == (1,)
    # different random initial vectors, both aligned with the most unstable direction after
    # the transient (contraction e^{-(λ1-λ2)·30} ≈ 2e-12 on average)
    assert abs(one.largest - full.largest) < 1e-9
    np.testing.assert_array_equal(one.x_end, full.x_end)


def _linear_system() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    D = np.zeros((4, 4))
    D[:2, :2] = [[-0.1, 2.0], [-2.0, -0.1]]  # λ = -0.1 ± 2i
    D[2, 2], D[3, 3] = -0.5, -1.3
    V = np.eye(4) + 0.5 * np.random.default_rng(1).standard_normal((4, 4))  # non-normal A
    A = V @ D @ np.linalg.inv(V)
    return A, V, np.linalg.eigvals(A)


def test_linear_system_spectrum_is_the_real_parts_of_the_eigenvalues() -> None:
    A, V, lam = _linear_system()
    dt, T = 0.01, 200.0
    res = lyapunov_spectrum(
        lambda t, x: A @ x,
        lambda t, x: A,
        np.ones(4),
        dt=dt,
        t_end=80.0 + T,
        transient=80.0,
        renorm=0.5,
    )
    real = np.sort(lam.real)[::-1]
    rk4 = np.sort(np.log(np.abs(_rk4_amplification(dt * lam))) / dt)[::-1]
    assert np.max(np.abs(rk4 - real)) < 1e-9  # the RK4 map's exponents are those of A here
    e = res.exponents
    # real eigenvalues: once the vectors span the invariant flag (alignment e^{-0.4·80}),
    # R_ii are exact volume ratios of the RK4 map
    np.testing.assert_allclose(e[2:], rk4[2:], rtol=0, atol=1e-11)
    # the complex pair: its 2-volume grows exactly like |R(hλ)|^{2n} ...
    assert abs(e[0] + e[1] - 2 * rk4[0]) < 1e-11
    # ... each vector within it oscillates: |λ_est - Re λ| ≤ log κ(eigenbasis) / T
    bound = np.log(np.linalg.cond(V)) / T
    assert np.all(np.abs(e[:2] - real[0]) <= bound)


def test_tangent_step_hook_with_an_exact_propagator() -> None:
    A, V, lam = _linear_system()
    renorm = 0.5
    P = scipy.linalg.expm(A * renorm)
    calls = []

    def exact(t: float, x: np.ndarray, Q: np.ndarray, interval: float):
        calls.append((t, interval))
        assert interval == renorm
        return P @ x, P @ Q

    T = 5000.0
    res = lyapunov_spectrum(
        None, None, np.ones(4), t_end=100.0 + T, transient=100.0, renorm=renorm, tangent_step=exact
    )
    assert res.tangent_step == "custom" and np.isnan(res.dt)
    assert len(calls) == (100.0 + T) / renorm
    np.testing.assert_allclose([c[0] for c in calls[:3]], [0.0, 0.5, 1.0])
    real = np.sort(lam.real)[::-1]
    np.testing.assert_allclose(res.exponents[2:], real[2:], rtol=0, atol=1e-12)
    assert np.all(np.abs(res.exponents[:2] - real[0]) <= np.log(np.linalg.cond(V)) / T)


def test_rk4_tangent_step_is_the_derivative_of_the_rk4_map() -> None:
    # central finite differences of the RK4 map (the same map, stepped for the state only)
    step = rk4_tangent_step(lorenz, lorenz_jac, 0.01)
    x0 = np.array([1.0, 2.0, 20.0])
    x1, Q = step(0.0, x0, np.eye(3), 0.2)
    eps = 1e-6
    fd = np.empty((3, 3))
    for i in range(3):
        e = np.zeros(3)
        e[i] = eps
        xp, _ = step(0.0, x0 + e, np.eye(3), 0.2)
        xm, _ = step(0.0, x0 - e, np.eye(3), 0.2)
        fd[:, i] = (xp - xm) / (2 * eps)
    np.testing.assert_allclose(Q, fd, rtol=1e-7, atol=1e-7)
    # and the state is plain RK4: one step of x' = -x is R(-h)
    s = rk4_tangent_step(lambda t, x: -x, lambda t, x: -np.eye(1), 0.1)
    x, q = s(0.0, np.ones(1), np.eye(1), 0.1)
    assert x[0] == pytest.approx(_rk4_amplification(-0.1), abs=1e-15)
    assert q[0, 0] == pytest.approx(_rk4_amplification(-0.1), abs=1e-15)


def test_non_autonomous_forced_oscillator() -> None:
    # x'' + 2ζω x' + ω² x = F cos t: the forcing does not enter the tangent dynamics; the
    # exponents are both -ζω (underdamped); the time is not a state, so no zero exponent
    zeta, w = 0.05, 1.7
    A = np.array([[0.0, 1.0], [-(w**2), -2 * zeta * w]])
    res = lyapunov_spectrum(
        lambda t, x: A @ x + np.array([0.0, np.cos(t)]),
        lambda t, x: A,
        [0.0, 0.0],
        dt=0.02,
        t_end=220.0,
        transient=20.0,
        renorm=0.2,
    )
    lam = np.linalg.eigvals(A)
    rk4 = np.log(np.abs(_rk4_amplification(0.02 * lam))) / 0.02  # both ≈ -ζω (to 5e-9)
    assert abs(res.sum - rk4.sum()) < 1e-12
    assert abs(rk4[0] + zeta * w) < 1e-8
    kappa = np.linalg.cond(np.linalg.eig(A)[1])
    assert np.all(np.abs(res.exponents - rk4[0]) <= np.log(kappa) / 200.0)


def test_result_to_dict_and_plot(tmp_path) -> None:
    A = np.diag([-1.0, -2.0])
    res = lyapunov_spectrum(
        lambda t, x: A @ x, lambda t, x: A, [1.0, 1.0], dt=0.05, t_end=1201 * 0.1, renorm=0.1
    )
    d = json.loads(json.dumps(res.to_dict()))
    assert len(res.times) == 1201 and len(d["running_times"]) == 401  # every third, last kept
    assert d["running_times"][-1] == pytest.approx(120.1) and len(d["running"]) == 401
    assert d["exponents"] == res.exponents.tolist() and d["tangent_step"] == "rk4"
    ax = res.plot(path=str(tmp_path / "lyap.png"))
    assert len(ax.lines) == 3 and (tmp_path / "lyap.png").stat().st_size > 0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(dt=0.01, t_end=1.005, renorm=0.1), "whole"),
        (dict(dt=0.03, t_end=1.0, renorm=0.1), "renorm / dt"),
        (dict(dt=0.01, t_end=1.0, renorm=0.1, transient=0.05), "transient"),
        (dict(dt=0.01, t_end=1.0, renorm=0.1, n_exponents=3), "n_exponents"),
        (dict(dt=0.01, t_end=1.0, renorm=-0.1), "renorm"),
        (dict(t_end=1.0, renorm=0.1), "dt is required"),
        (dict(dt=0.01, t_end=1.0, n_blocks=1), "n_blocks"),
        (dict(dt=np.nan, t_end=1.0), "dt"),
    ],
)
def test_bad_arguments_are_one_line_input_errors(kwargs, match) -> None:
    A = -np.eye(2)
    with pytest.raises(InputError, match=match) as err:
        lyapunov_spectrum(lambda t, x: A @ x, lambda t, x: A, [1.0, 1.0], **kwargs)
    assert "\n" not in str(err.value)


def test_bad_tangent_step_and_divergence() -> None:
    with pytest.raises(InputError, match="shapes"):
        lyapunov_spectrum(
            None,
            None,
            [1.0, 1.0],
            t_end=1.0,
            renorm=0.5,
            tangent_step=lambda t, x, Q, h: (x, Q[:, :1]),
        )
    with pytest.raises(InputError, match="renorm is required"):
        lyapunov_spectrum(None, None, [1.0], t_end=1.0, tangent_step=lambda t, x, Q, h: (x, Q))
    with pytest.raises(InputError, match="must return shapes"):
        lyapunov_spectrum(lambda t, x: x[:1], lambda t, x: np.eye(2), [1.0, 1.0], dt=0.1, t_end=1.0)
    with pytest.raises(InputError, match="rhs and jac"):
        lyapunov_spectrum(None, None, [1.0], dt=0.1, t_end=1.0)
    with pytest.raises(SimulationError, match="non-finite"):  # x' = x², blows up at t = 1
        lyapunov_spectrum(
            lambda t, x: x**2, lambda t, x: np.diag(2 * x), [1.0], dt=0.01, t_end=2.0, renorm=0.1
        )
    with pytest.raises(InputError, match="largest_lyapunov takes no n_exponents"):
        largest_lyapunov(
            lambda t, x: -x, lambda t, x: -np.eye(1), [1.0], dt=0.1, t_end=1.0, n_exponents=1
        )
