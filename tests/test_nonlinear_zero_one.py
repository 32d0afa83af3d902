"""Tests of gearsym.nonlinear.zero_one (Gottwald & Melbourne's 0–1 test).

References:
- the logistic map x → r x (1 − x): a stable period-8 orbit at r = 3.55, chaos at r = 3.97
  (Gottwald & Melbourne 2004 use the same map; K ≈ 0 and K ≈ 1);
- i.i.d. noise: p_c, q_c are random walks, the MSD grows linearly (K → 1);
- a quasi-periodic signal: bounded p_c, q_c (K → 0);
- the mean-square displacement of the definition, summed term by term;
- a constant observable μ: |p_c(j+n) − p_c(j)|² + |…|² = μ² (1 − cos nc)/(1 − cos c) exactly
  (a geometric sum), which is the oscillatory term the modified MSD removes.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from gearsym.errors import InputError
from gearsym.nonlinear.zero_one import _msd, zero_one_test


def logistic(r: float, n: int, x0: float = 0.3, burn: int = 1000) -> np.ndarray:
    x = x0
    for _ in range(burn):
        x = r * x * (1 - x)
    out = np.empty(n)
    for j in range(n):
        x = r * x * (1 - x)
        out[j] = x
    return out


def test_logistic_map_periodic_and_chaotic_are_separated() -> None:
    periodic = zero_one_test(logistic(3.55, 2000))
    chaotic = zero_one_test(logistic(3.97, 2000))
    assert np.allclose(logistic(3.55, 16)[:8], logistic(3.55, 16)[8:])  # period 8 indeed
    assert periodic.K < 0.1
    assert chaotic.K > 0.9
    assert periodic.K_c.shape == (100,) and periodic.c.shape == (100,)
    assert np.all((np.pi / 5 < chaotic.c) & (chaotic.c < 4 * np.pi / 5))
    assert periodic.n_cut == 200 and periodic.n_samples == 2000


def test_noise_and_quasi_periodic_signals() -> None:
    rng = np.random.default_rng(3)
    assert zero_one_test(rng.standard_normal(2000)).K > 0.9
    t = np.arange(2000) * 0.9
    assert zero_one_test(np.cos(t) + np.cos(np.sqrt(3.0) * t)).K < 0.1
    assert zero_one_test(np.full(500, 2.5)).K == 0.0  # constant: no growth at all


def test_msd_by_fft_equals_the_definition() -> None:
    rng = np.random.default_rng(0)
    phi = rng.standard_normal(300) + 0.7
    cs = np.array([0.7, 1.3, 2.2])
    n_cut = 30
    M = _msd(phi, cs, n_cut)
    j = np.arange(1, phi.size + 1)
    for k, c in enumerate(cs):
        p = np.cumsum(phi * np.cos(j * c))
        q = np.cumsum(phi * np.sin(j * c))
        for n in range(1, n_cut + 1):
            ref = np.mean((p[n:] - p[:-n]) ** 2 + (q[n:] - q[:-n]) ** 2)
            assert M[k, n - 1] == pytest.approx(ref, rel=1e-10)


def test_constant_observable_msd_is_the_oscillatory_term() -> None:
    mu, cs, n = 1.7, np.array([0.8, 1.9]), np.arange(1, 41)
    M = _msd(np.full(400, mu), cs, 40)
    V = mu**2 * (1 - np.cos(np.outer(cs, n))) / (1 - np.cos(cs))[:, None]
    np.testing.assert_allclose(M, V, rtol=1e-9, atol=1e-9)


def test_explicit_frequencies_seed_and_to_dict(tmp_path) -> None:
    x = logistic(3.97, 1000)
    a, b = zero_one_test(x, seed=1), zero_one_test(x, seed=1)
    np.testing.assert_array_equal(a.K_c, b.K_c)
    r = zero_one_test(x, c=[1.0, 2.0], n_cut=50)
    assert r.c.tolist() == [1.0, 2.0] and r.n_cut == 50
    d = json.loads(json.dumps(r.to_dict()))
    assert d["K"] == r.K and len(d["K_c"]) == 2
    ax = a.plot(path=str(tmp_path / "k.png"))
    assert (tmp_path / "k.png").stat().st_size > 0 and ax.get_xlabel() == "c [rad]"


@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        ((np.ones(50),), {}, "at least 100"),
        ((np.full(200, np.nan),), {}, "finite"),
        ((np.ones((10, 20)),), {}, "1-D"),
        ((np.ones(200),), {"n_cut": 5}, "n_cut"),
        ((np.ones(200),), {"c": [0.0]}, r"\(0, pi\)"),
        ((np.ones(200),), {"c_range": (1.0, 4.0)}, "c_range"),
        ((np.ones(200),), {"n_c": 0}, "n_c"),
    ],
)
def test_bad_input(args, kwargs, match) -> None:
    with pytest.raises(InputError, match=match):
        zero_one_test(*args, **kwargs)
