"""Tests of gearsym.nonlinear.classify on responses whose nature is known independently.

- equilibrium: the free damped oscillator, closed form x = e^{−ζωt} cos(ω_d t);
- periodic k = 1: the driven damped oscillator's steady state (closed form); k = 2: a
  signal with an Ω/2 subharmonic; k = 8: the logistic map at r = 3.55 (a stable 8-cycle);
- quasi-periodic: x'' + 2x = cos t (undamped, frequencies 1 and √2), closed-form solution,
  λ1 from Benettin's algorithm (both exponents are 0);
- chaotic: the logistic map at r = 3.97 (λ = ⟨log|r(1 − 2x)|⟩ > 0 along the orbit) and the
  Lorenz attractor (trajectory by SciPy's DOP853, λ1 by Benettin's algorithm);
- the forced Duffing oscillator x'' + 0.3 x' − x + x³ = γ cos 1.2t from (1, 0): period 2 at
  γ = 0.28, 4 at 0.29, 5 at 0.37, chaos at 0.50 — the sequence given for these parameters
  by D. W. Jordan and P. Smith, *Nonlinear Ordinary Differential Equations*, 4th ed.,
  Oxford 2007 (reproduced in Wikipedia's article on the Duffing equation); the trajectory
  by DOP853.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from gearsym.errors import InputError
from gearsym.nonlinear.classify import classify_response
from gearsym.nonlinear.lyapunov import largest_lyapunov
from gearsym.nonlinear.poincare import stroboscopic_section
from gearsym.nonlinear.zero_one import zero_one_test

OMEGA = 1.3
T = 2 * np.pi / OMEGA


def logistic(r: float, n: int, x0: float = 0.3, burn: int = 1000) -> np.ndarray:
    x = x0
    for _ in range(burn):
        x = r * x * (1 - x)
    out = np.empty(n)
    for j in range(n):
        x = r * x * (1 - x)
        out[j] = x
    return out


def map_section(r: float, n: int = 2000):
    x = logistic(r, n)
    section = stroboscopic_section(np.arange(n, dtype=float), x, 1.0)  # every iterate
    lam = float(np.mean(np.log(np.abs(r * (1 - 2 * x)))))  # the map's exponent
    return x, section, lam


def test_equilibrium() -> None:
    zeta, w = 0.2, 2.0
    t = np.arange(0.0, 120.0, 0.01)
    x = np.exp(-zeta * w * t) * np.cos(w * np.sqrt(1 - zeta**2) * t)  # e^{-0.4·60} = 4e-11
    res = classify_response(stroboscopic_section(t, x, T, discard=60.0), largest_exponent=-0.4)
    assert res.label == "equilibrium" and res.period_multiple is None
    assert res.evidence["extent_ratio"] < 1e-9
    # the same record without the discard still moves: not an equilibrium
    early = classify_response(stroboscopic_section(t, x, T), largest_exponent=-0.4)
    assert early.label != "equilibrium"


def test_periodic_drive_period_and_subharmonic() -> None:
    t = np.linspace(0.0, 80 * T, 80 * 40 + 1)
    one = np.column_stack([np.cos(OMEGA * t - 0.7), -OMEGA * np.sin(OMEGA * t - 0.7)])
    two = one + 0.3 * np.column_stack([np.cos(OMEGA * t / 2), -OMEGA / 2 * np.sin(OMEGA * t / 2)])
    r1 = classify_response(stroboscopic_section(t, one, T), largest_exponent=-0.13)
    r2 = classify_response(stroboscopic_section(t, two, T), zero_one=0.02)
    assert (r1.label, r1.period_multiple) == ("periodic", 1)
    assert (r2.label, r2.period_multiple) == ("periodic", 2)
    assert r1.conflicts == [] and r2.conflicts == []
    assert r2.evidence["n_distinct"] == 2 and r2.evidence["recurrence_period"] == 2


def test_logistic_map_periodic_8_and_chaotic() -> None:
    x, sec, lam = map_section(3.55)
    res = classify_response(sec, largest_exponent=lam, zero_one=zero_one_test(x))
    assert lam < 0
    assert (res.label, res.period_multiple) == ("periodic", 8)
    assert res.conflicts == []
    x, sec, lam = map_section(3.97)
    K = zero_one_test(x)
    assert lam > 0.3
    res = classify_response(sec, largest_exponent=lam, zero_one=K)
    assert res.label == "chaotic" and res.period_multiple is None and res.conflicts == []
    assert classify_response(sec, zero_one=K).label == "chaotic"  # K alone decides
    d = json.loads(json.dumps(res.to_dict()))
    assert d["label"] == "chaotic" and d["evidence"]["K"] == K.K


def test_quasi_periodic_undamped_oscillator() -> None:
    # x'' + 2x = cos t, x(0) = x'(0) = 0: x = cos t - cos(√2 t); drive period 2π
    w = np.sqrt(2.0)
    A = np.array([[0.0, 1.0], [-2.0, 0.0]])
    lyap = largest_lyapunov(
        lambda t, y: A @ y + np.array([0.0, np.cos(t)]),
        lambda t, y: A,
        [0.0, 0.0],
        dt=0.05,
        t_end=1000.0,
        renorm=0.5,
    )
    # finite-time bound log κ(eigenbasis)/T = log √2 / 1000 ≈ 3.5e-4 (the exponent is 0)
    assert abs(lyap.largest) < 3.5e-4
    t = np.arange(0.0, 3000.0, 0.05)
    x = np.column_stack([np.cos(t) - np.cos(w * t), -np.sin(t) + w * np.sin(w * t)])
    xdot = np.column_stack([x[:, 1], np.cos(t) - 2 * x[:, 0]])
    sec = stroboscopic_section(t, x, 2 * np.pi, xdot=xdot)
    K = zero_one_test(sec.points[:, 0])
    res = classify_response(sec, largest_exponent=lyap, zero_one=K)
    assert res.label == "quasi-periodic" and res.conflicts == []
    assert K.K < 0.1


def test_lorenz_is_chaotic() -> None:
    s, r, b = 10.0, 28.0, 8.0 / 3.0

    def f(t, x):
        return np.array([s * (x[1] - x[0]), x[0] * (r - x[2]) - x[1], x[0] * x[1] - b * x[2]])

    def jac(t, x):
        return np.array([[-s, s, 0.0], [r - x[2], -1.0, -x[0]], [x[1], x[0], -b]])

    lyap = largest_lyapunov(
        f, jac, [1.0, 1.0, 1.0], dt=0.02, t_end=110.0, transient=10.0, renorm=0.1
    )
    t = np.arange(0.0, 220.0, 0.01)
    sol = solve_ivp(
        f, (0.0, 220.0), [1.0, 1.0, 1.0], method="DOP853", t_eval=t, rtol=1e-8, atol=1e-8
    )
    sec = stroboscopic_section(t, sol.y.T, 0.2, discard=20.0)  # any sampling period
    res = classify_response(sec, largest_exponent=lyap, zero_one=zero_one_test(sec.points[:, 0]))
    assert res.label == "chaotic" and res.conflicts == []
    assert res.evidence["largest_exponent"] > res.evidence["lambda_tol"]


def test_conflicts_and_missing_evidence() -> None:
    t = np.linspace(0.0, 80 * T, 80 * 40 + 1)
    one = np.cos(OMEGA * t)
    res = classify_response(stroboscopic_section(t, one, T), largest_exponent=0.5, zero_one=0.95)
    assert res.label == "periodic" and len(res.conflicts) == 2
    x, sec, lam = map_section(3.97)
    res = classify_response(sec, largest_exponent=lam, zero_one=0.05)
    assert res.label == "chaotic" and "exponent decides" in res.conflicts[0]
    res = classify_response(sec, largest_exponent=-0.2)
    assert res.label == "quasi-periodic" and "stable" in res.conflicts[0]
    assert any("inconclusive" in n for n in classify_response(sec, zero_one=0.5).notes)
    with pytest.raises(InputError, match="does not recur"):
        classify_response(sec)
    with pytest.raises(InputError, match="PoincareSection"):
        classify_response(x)
    with pytest.raises(InputError, match="K must"):
        classify_response(sec, zero_one=2.0)


@pytest.mark.parametrize(
    "gamma, label, k",
    [(0.28, "periodic", 2), (0.29, "periodic", 4), (0.37, "periodic", 5), (0.50, "chaotic", None)],
)
def test_forced_duffing_period_doubling_and_chaos(gamma: float, label: str, k: int | None) -> None:
    w = 1.2
    period = 2 * np.pi / w

    def f(t, x):
        return np.array([x[1], gamma * np.cos(w * t) - 0.3 * x[1] + x[0] - x[0] ** 3])

    def jac(t, x):
        return np.array([[0.0, 1.0], [1.0 - 3.0 * x[0] ** 2, -0.3]])

    n, n_periods, n_discard = 10, 250, 100  # 10 samples a period: the section is exact
    t = np.arange(n_periods * n + 1) * period / n
    sol = solve_ivp(f, (0.0, t[-1]), [1.0, 0.0], method="DOP853", t_eval=t, rtol=1e-10, atol=1e-10)
    x = sol.y.T
    sec = stroboscopic_section(t, x, period, discard=n_discard * period)
    assert sec.method == "exact" and len(sec.points) == n_periods - n_discard + 1
    lyap = largest_lyapunov(
        f, jac, x[n_discard * n], t0=t[n_discard * n], dt=period / 50, t_end=t[-1], renorm=period
    )
    K = zero_one_test(sec.points[:, 0])
    res = classify_response(sec, largest_exponent=lyap, zero_one=K)
    assert (res.label, res.period_multiple) == (label, k)
    if label == "chaotic":
        assert lyap.largest > 0.05 and K.K > 0.5 and res.conflicts == []
    else:
        assert lyap.largest < -0.02  # a stable forced response: no zero exponent
