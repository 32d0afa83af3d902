"""The generated functions with model inputs ``w`` against independent references.

* ``rhs`` is ``rhs_in`` fed with ``inputs_builtin``, bit for bit (C), at random seeded points;
* ``jac_in`` and ``jacw_in`` against central finite differences of ``rhs_in`` and against
  CasADi's algorithmic differentiation (``jac_x_in``, ``jac_w_in``);
* the C and the CasADi ``rhs_in``/``out_in`` agree, and the outputs ``T_t``/``T_m`` are the
  inputs given;
* ``rk4_in`` with every source built in is ``rk4``, bit for bit.

Every model of the manifest is covered (``model_name`` is parametrized in conftest.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from gearsym import _manifest
from gearsym.backend import Sources

N_POINTS = 40


@pytest.fixture
def points(c_model, draw_params, draw_states):
    rng = np.random.default_rng(20261212)
    P = draw_params(c_model, rng, N_POINTS)
    X = draw_states(c_model, P, rng)
    T = rng.uniform(0.0, 5.0, N_POINTS)
    W = np.column_stack([rng.uniform(1.0, 60.0, N_POINTS), rng.uniform(-10.0, 10.0, N_POINTS)])
    return T, X, P, W


def test_manifest_lists_the_inputs(c_model):
    entry = _manifest.manifest()["variants"][c_model.name]
    aero = entry["options"]["turbine"] == "aero"
    assert [i["name"] for i in entry["inputs"]] == (["v_wind", "T_m"] if aero else
                                                     ["T_t", "T_m"])
    assert c_model.input_names == tuple(i["name"] for i in entry["inputs"])
    assert all(i["unit"] and i["description"] for i in entry["inputs"])
    h = (c_model.directory / f"{c_model.prefix}.h").read_text()
    V = c_model.prefix.upper()
    assert f"#define {V}_NW 2" in h and f"{V}_W_T_M = 1" in h
    for fn in ("inputs_builtin", "rhs_in", "jac_in", "jacw_in", "out_in", "rk4_in"):
        assert f"{c_model.prefix}_{fn}(" in h


def test_rhs_is_rhs_in_fed_with_the_builtin_inputs_bit_for_bit(c_model, points):
    T, X, P, _ = points
    for t, x, p in zip(T, X, P, strict=True):
        w = c_model.inputs_builtin(t, x, p)
        assert np.array_equal(c_model.rhs(t, x, p), c_model.rhs_in(t, x, w, p))


def test_builtin_inputs_are_the_papers_signals(c_model, points, table1):
    T, X, P, _ = points
    ix = {n: i for i, n in enumerate(c_model.param_names)}
    for t, x, p in zip(T[:5], X[:5], P[:5], strict=True):
        w = c_model.inputs_builtin(t, x, p)
        tt = p[ix["T_1"]] + p[ix["T_0"]] * np.sin(2 * np.pi * p[ix["f_i"]] * t)
        tm = p[ix["T_m0"]] + p[ix["T_j"]] * np.sin(p[ix["w_j"]] * t)
        np.testing.assert_allclose(w, [tt, tm], rtol=1e-12, atol=1e-12)


def _fd(f, z: np.ndarray, rel: float = 1e-6) -> np.ndarray:
    cols = []
    for i in range(len(z)):
        dz = rel * max(abs(z[i]), 1e-3)
        zp, zm = z.copy(), z.copy()
        zp[i] += dz
        zm[i] -= dz
        cols.append((f(zp) - f(zm)) / (2 * dz))
    return np.column_stack(cols)


def test_input_jacobians_against_finite_differences_and_casadi(c_model, points):
    T, X, P, W = points
    fca = c_model.casadi_functions()
    for t, x, p, w in list(zip(T, X, P, W, strict=True))[:15]:
        J = c_model.jac_in(t, x, w, p)
        B = c_model.jacw_in(t, x, w, p)
        Jfd = _fd(lambda z: c_model.rhs_in(t, z, w, p), x)  # noqa: B023
        Bfd = _fd(lambda v: c_model.rhs_in(t, x, v, p), w)  # noqa: B023
        scale = np.abs(J).max() + 1.0
        # the exact backlash kinks: finite differences are only compared where smooth
        ok = np.isfinite(Jfd).all() and np.allclose(J, Jfd, rtol=1e-5, atol=1e-6 * scale)
        if c_model.options["backlash"] == "smooth":
            assert ok
        np.testing.assert_allclose(B, Bfd, rtol=1e-6, atol=1e-9 * (np.abs(B).max() + 1.0))
        Jca = np.asarray(fca["jac_x_in"](t, x, w, p), dtype=float)
        Bca = np.asarray(fca["jac_w_in"](t, x, w, p), dtype=float)
        np.testing.assert_allclose(J, Jca, rtol=1e-9, atol=1e-9 * scale)
        np.testing.assert_allclose(B, Bca, rtol=1e-10, atol=1e-14)


def test_c_and_casadi_input_forms_agree(c_model, ca_model, points):
    T, X, P, W = points
    iy = {n: i for i, n in enumerate(c_model.output_names)}
    for t, x, p, w in zip(T, X, P, W, strict=True):
        a, b = c_model.rhs_in(t, x, w, p), ca_model.rhs_in(t, x, w, p)
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10 * (np.abs(a).max() + 1))
        y = c_model.out_in(t, x, w, p)
        np.testing.assert_allclose(y, ca_model.out_in(t, x, w, p), rtol=1e-9,
                                   atol=1e-9 * (np.abs(y).max() + 1))
        assert y[iy["T_m"]] == w[1]
        if "T_t" in c_model.input_names:
            assert y[iy["T_t"]] == w[0]
        np.testing.assert_allclose(c_model.inputs_builtin(t, x, p),
                                   ca_model.inputs_builtin(t, x, p), rtol=1e-12)


def test_rk4_in_with_builtin_sources_is_rk4_bit_for_bit(c_model, table1):
    p = c_model.pack(table1)
    n, every = 3000, 7
    src = np.zeros(3 * (c_model.nw + 1), dtype=np.int64)
    x1, x2 = np.zeros(c_model.nx), np.zeros(c_model.nx)
    o1, o2 = np.empty((n // every + 1, c_model.nx)), np.empty((n // every + 1, c_model.nx))
    wout = np.empty((n // every + 2, c_model.nw))  # a row for t_end: 7 does not divide 3000
    assert c_model.backend.rk4(0.0, 1e-4, n, every, x1, p, o1) == n
    assert c_model.backend.rk4_in(0.0, 1e-4, n, every, x2, p, Sources(src, np.zeros(1)), o2,
                                  wout) == n
    assert np.array_equal(o1, o2) and np.array_equal(x1, x2)
    # the inputs recorded at the stored rows are the built-in signals there
    t = 1e-4 * every * np.arange(len(o1))
    for k in range(0, len(o1), 50):
        np.testing.assert_allclose(wout[k], c_model.inputs_builtin(t[k], o1[k], p),
                                   rtol=1e-12)
    np.testing.assert_allclose(wout[-1], c_model.inputs_builtin(n * 1e-4, x1, p), rtol=1e-12)


@pytest.mark.parametrize("variant", ["gear6", "gear4", "gear4-paper"])
def test_the_input_form_with_builtin_signals_is_the_audited_model(variant, table1):
    """The spec's right-hand side (derived with input symbols, the built-in signals then
    substituted) equals the equations derived directly with the built-in signals, which the
    audit checks, at random points (SymPy, no generated code)."""
    import sympy as sp

    from gearsym.derivation import backlash, lagrange, paper
    from gearsym.derivation.physics import Options
    from gearsym.derivation.spec import build_spec
    from gearsym.derivation.symbols import t

    spec = build_spec(variant, Options())
    direct = {"gear6": lambda: lagrange.gear6(Options()),
              "gear4": lambda: lagrange.gear4(Options()),
              "gear4-paper": lambda: paper.gear4_paper(opts=Options(), switches=True)}[variant]()
    args = [t, *spec.states, *spec.params]
    def concrete(exprs):
        return [backlash.concretize(e, "exact") for e in exprs]

    f_spec = sp.lambdify(args, concrete(spec.rhs), "math")
    f_direct = sp.lambdify(args, concrete(direct.rhs), "math")
    rng = np.random.default_rng(3)
    base = [float(table1[n]) if n in table1 else 1.0 for n in spec.param_names]
    for _ in range(5):
        p = [v * rng.uniform(0.8, 1.2) for v in base]
        x = list(rng.normal(size=len(spec.states)) * 1e-4)
        tt = float(rng.uniform(0.0, 3.0))
        a, b = np.array(f_spec(tt, *x, *p)), np.array(f_direct(tt, *x, *p))
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-10 * (np.abs(b).max() + 1))
