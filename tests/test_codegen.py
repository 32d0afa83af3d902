"""The generated code against independent evaluations of the derivation's expressions.

Oracles
-------
* SymPy: ``sympy.lambdify`` of the derivation's concrete expressions (``lower(spec)``'s
  ``rhs_plain``, ``jac_plain``, ``outputs_plain``), evaluated by NumPy — no code generator, no
  CSE, no prepared parameters, no phasors in between.
* Each backend's own right-hand side, differentiated by central finite differences, for its
  Jacobian (the C Jacobian is symbolic, CasADi's ``jac_x`` is algorithmic differentiation).
* A Python RK4 that calls ``model.rhs`` for the C RK4 entry points, and the single-run C loop
  for the ensemble (bit for bit).

Every model of ``generated/manifest.json`` is covered (``model_name`` is parametrized in
conftest.py), every random draw is seeded.
"""

from __future__ import annotations

import ctypes
import re
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gearsym import _manifest

DP = ctypes.POINTER(ctypes.c_double)
LP = ctypes.POINTER(ctypes.c_int64)


def ptr(a: np.ndarray):
    assert a.flags.c_contiguous and a.dtype == np.float64
    return a.ctypes.data_as(DP)


# ---------------------------------------------------------------------------------------------
# the SymPy oracle
# ---------------------------------------------------------------------------------------------
class SympyModel:
    """NumPy-vectorised lambdas of the derivation's concrete expressions of one model."""

    def __init__(self, name: str) -> None:
        from gearsym.derivation.physics import Options
        from gearsym.derivation.spec import build_spec, lower
        from gearsym.derivation.symbols import t

        entry = _manifest.manifest()["variants"][name]
        spec = build_spec(entry["variant"], Options(**entry["options"]))
        lo = lower(spec)
        # the manifest (and so the C/CasADi ABI) and the derivation must agree on the orders
        assert spec.state_names == entry["states"]
        assert spec.param_names == entry["params"]
        args = [t, *spec.states, *spec.params]
        self.nx = len(spec.states)
        self.args, self.rhs_plain, self.lowered = args, lo.rhs_plain, lo
        self._rhs = sp.lambdify(args, lo.rhs_plain, "numpy", cse=True)
        self._jac = sp.lambdify(args, [e for row in lo.jac_plain for e in row], "numpy",
                                cse=True)
        self._out = sp.lambdify(args, [lo.outputs_plain[n] for n in entry["outputs"]],
                                "numpy", cse=True)

    @staticmethod
    def _stack(values: list, n: int) -> np.ndarray:
        # lambdify returns a scalar for a constant entry (a 0 or 1 of the Jacobian)
        return np.column_stack([np.broadcast_to(np.asarray(v, dtype=float), (n,))
                                for v in values])

    def _call(self, f, T, X, P) -> np.ndarray:
        with np.errstate(all="ignore"):  # numpy.select evaluates every Piecewise branch
            return self._stack(f(T, *X.T, *P.T), len(T))

    def rhs(self, T, X, P):
        return self._call(self._rhs, T, X, P)

    def jac(self, T, X, P):
        return self._call(self._jac, T, X, P).reshape(len(T), self.nx, self.nx)

    def out(self, T, X, P):
        return self._call(self._out, T, X, P)


_SYMPY: dict[str, SympyModel] = {}


@pytest.fixture(scope="session")
def sympy_model(model_name: str) -> SympyModel:
    if model_name not in _SYMPY:
        _SYMPY[model_name] = SympyModel(model_name)
    return _SYMPY[model_name]


# ---------------------------------------------------------------------------------------------
# batch evaluation of the backends
# ---------------------------------------------------------------------------------------------
def c_eval(model, what: str, T, X, P) -> np.ndarray:
    """The C function ``<prefix>_<what>`` (rhs, jac, out) at every (t, x, p) of the batch."""
    f = model.cfunc(what)
    size = {"rhs": model.nx, "jac": model.nx * model.nx, "out": len(model.output_names)}[what]
    Y = np.empty((len(T), size))
    for i in range(len(T)):
        f(float(T[i]), ptr(X[i]), ptr(P[i]), ptr(Y[i]))
    return Y.reshape(len(T), model.nx, model.nx) if what == "jac" else Y


def ca_eval(model, what: str, T, X, P) -> np.ndarray:
    """The CasADi function ``what`` (rhs, jac_x, out), mapped over the batch."""
    n = len(T)
    f = model.casadi_functions()[what].map(n)
    Y = np.asarray(f(T[None, :], X.T, P.T), dtype=float)
    if what == "jac_x":  # (nx, n*nx): the n Jacobians side by side
        return Y.reshape(model.nx, n, model.nx).transpose(1, 0, 2)
    return Y.T


def assert_agree(got: np.ndarray, ref: np.ndarray, what: str) -> None:
    """|got - ref| <= 1e-12 |ref| + 1e-12 * scale, per component.

    The absolute floor: the backends sum the same terms in other orders (C: CSE, prepared
    parameters, sin/cos from phasors; CasADi: its own graph) and form the sin/cos arguments
    2*pi*f*t in other orders, which differ by an ulp of the phase (up to ~5e-14 absolute at
    t = 100 s). Where terms cancel, a component is therefore only determined to a few ulps of
    the size of its terms, not to 1e-12 of the cancelled result. The size of the terms is
    measured as the component's scale: its largest |value| over the batch. Measured: below
    1e-13 * scale for every component (energies and powers, which cancel most, the worst).
    Entries that are zero throughout (the Jacobian's structural zeros) must be exactly zero.
    """
    scale = np.abs(ref).max(axis=0)
    bad = np.abs(got - ref) > 1e-12 * np.abs(ref) + 1e-12 * scale
    if bad.any():
        k = np.argwhere(bad)[0]
        i = tuple(k)
        raise AssertionError(
            f"{what}: {bad.sum()} of {bad.size} values disagree; first at point {k[0]}, "
            f"component {tuple(k[1:])}: {got[i]!r} vs {ref[i]!r} (scale {scale[tuple(k[1:])]!r})")


def assert_close(got, ref, rtol: float, atol, what: str = "") -> None:
    """|got - ref| <= rtol |ref| + atol elementwise (atol may be an array), with a useful message."""
    got, ref = np.asarray(got), np.asarray(ref)
    atol = np.broadcast_to(atol, ref.shape)
    err = np.abs(got - ref)
    bad = ~(err <= rtol * np.abs(ref) + atol)
    if bad.any():
        i = tuple(np.argwhere(bad)[0])
        raise AssertionError(f"{what}: {bad.sum()} of {bad.size} differ; first at {i}: "
                             f"{got[i]!r} vs {ref[i]!r}; max |err|/atol "
                             f"{np.max(err / np.where(atol > 0, atol, np.inf)):.3g}")


def mesh_u(model, T, X, P) -> np.ndarray:
    return c_eval(model, "out", T, X, P)[:, model.output_names.index("u")]


def draw_batch(model, draw_params, draw_states, seed: int, n: int):
    rng = np.random.default_rng(seed)
    P = draw_params(model, rng, n)
    X = draw_states(model, P, rng)
    T = rng.uniform(0.0, 100.0, n)
    return T, X, P


# ---------------------------------------------------------------------------------------------
# 1. C, CasADi and SymPy agree
# ---------------------------------------------------------------------------------------------
BATCH = 1024  # points per hypothesis example: one example alone covers >= 1000 points


@settings(max_examples=2, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(min_value=0, max_value=2**32 - 1))
def test_c_casadi_sympy_agree(seed, c_model, ca_model, sympy_model, draw_params, draw_states):
    T, X, P = draw_batch(c_model, draw_params, draw_states, seed, BATCH)
    ix = {n: i for i, n in enumerate(c_model.param_names)}
    u, sig = mesh_u(c_model, T, X, P), P[:, ix["sigma"]]
    drive, gap, back = (u > sig).sum(), (np.abs(u) <= sig).sum(), (u < -sig).sum()
    # every backlash branch (and both contact sides) occurs many times in every batch
    assert min(drive, gap, back) >= BATCH // 10, (drive, gap, back)
    for sw in c_model.switch_names:  # gear4-paper: every printed error both on and off
        assert 0 < P[:, ix[sw]].sum() < BATCH, sw

    ref = {"rhs": sympy_model.rhs(T, X, P), "jac": sympy_model.jac(T, X, P),
           "out": sympy_model.out(T, X, P)}
    assert all(np.isfinite(v).all() for v in ref.values())
    for what in ("rhs", "jac", "out"):
        assert_agree(c_eval(c_model, what, T, X, P), ref[what], f"C {what} vs SymPy")
    for what, key in (("rhs", "rhs"), ("jac_x", "jac"), ("out", "out")):
        assert_agree(ca_eval(ca_model, what, T, X, P), ref[key], f"CasADi {what} vs SymPy")


def test_c_rhs_is_the_derivation_in_mpmath(c_model, sympy_model, draw_params, draw_states):
    """The C right-hand side against the derivation's concrete expressions evaluated in
    mpmath at 40 digits (no rounding of the oracle at all), to 1e-13 of each component's
    scale: the prepared parameters, the phasors and the shared mesh force change only the
    rounding. A component's scale is the largest |value| it takes over the batch (a few
    ulps of the terms that cancel in it, as in ``assert_agree``)."""
    import mpmath

    T, X, P = draw_batch(c_model, draw_params, draw_states, 5, 64)
    f = sp.lambdify(sympy_model.args, sympy_model.rhs_plain, "mpmath")
    with mpmath.workdps(40):
        ref = np.array([[float(v) for v in f(mpmath.mpf(float(T[i])),
                                             *[mpmath.mpf(float(v)) for v in X[i]],
                                             *[mpmath.mpf(float(v)) for v in P[i]])]
                        for i in range(len(T))])
    got = c_eval(c_model, "rhs", T, X, P)
    scale = np.abs(ref).max(axis=0)
    err = np.abs(got - ref)
    bad = err > 1e-13 * (np.abs(ref) + scale)
    assert not bad.any(), (np.argwhere(bad)[:5], (err / np.maximum(scale, 1e-300)).max())


def test_state_level_has_no_unfolded_coefficient(sympy_model):
    """Every parameter-only (or time-only) factor of a product at the state level is one
    prepared value or excitation: no product of two of them, of a number and one of them, is
    left for the per-stage work (the backlash arguments, the shared mesh force, every row)."""
    lo = sympy_model.lowered
    state = set(lo.spec.states) | set(lo.inputs) | {s for s, _ in lo.intermediates + lo.shared}
    exprs = [e for _, e in lo.intermediates + lo.shared] + list(lo.rhs_in) + list(lo.builtin)
    for e in exprs:
        for m in sp.preorder_traversal(e):
            if isinstance(m, sp.Mul):
                const = [a for a in m.args if not (a.free_symbols & state)]
                assert len(const) <= 1, (m, const)


def test_model_methods_are_the_c_functions(c_model, ca_model, table1):
    """``Model.rhs/jac/out`` of both backends at Table 1 (the wrappers, not only the raw calls)."""
    rng = np.random.default_rng(7)
    p = c_model.pack(table1)
    x = rng.normal(size=c_model.nx) * 1e-3
    for f in ("rhs", "jac", "out"):
        a, b = getattr(c_model, f)(1.25, x, p), getattr(ca_model, f)(1.25, x, p)
        assert_close(a, b, 1e-12, 1e-12 * np.abs(b).max(), f)


# ---------------------------------------------------------------------------------------------
# 2. each Jacobian is the derivative of its own right-hand side
# ---------------------------------------------------------------------------------------------
def _fd_setup(model, draw_params, draw_states, n=256, seed=11):
    T, X, P = draw_batch(model, draw_params, draw_states, seed, n)
    nx = model.nx
    s = np.maximum(np.abs(X), np.abs(X).max(axis=0))  # per-state scale
    H = 1e-6 * s  # step ~1e-6 relative
    # perturbed batches: point i, column j, sign +/- -> row (i*nx + j)*2 + {0, 1}
    E = np.eye(nx)
    Xp = (X[:, None, :] + H[:, :, None] * E[None]).reshape(-1, nx)
    Xm = (X[:, None, :] - H[:, :, None] * E[None]).reshape(-1, nx)
    rep = lambda a: np.repeat(a, nx, axis=0)  # noqa: E731
    return T, X, P, H, Xp, Xm, rep


def _away_from_kinks(model, T, X, P, Xp, rep):
    """Points whose mesh deflection is more than a few FD steps away from +-sigma."""
    nx = model.nx
    ix = model.param_names.index("sigma")
    u = mesh_u(model, T, X, P)
    du = np.abs(mesh_u(model, rep(T), Xp, rep(P)) - rep(u)).reshape(-1, nx).sum(axis=1)
    dist = np.minimum(np.abs(u - P[:, ix]), np.abs(u + P[:, ix]))
    return dist > 5.0 * du


def _check_fd(J, Fp, Fm, H, F, keep, what):
    """Compare J with (F(x+h e_j) - F(x-h e_j)) / 2h in units scaled by the state and RHS sizes:
    Jn_ij = J_ij * s_j / Fs_i. Within a backlash branch the exact models are affine in the
    rates and piecewise linear in u, so the only FD error is rounding, ~eps * |F| / h
    = 1e-10 in these units; 1e-7 leaves room for the smooth variant's curvature."""
    n, nx = F.shape
    fd = ((Fp - Fm).reshape(n, nx, nx) / (2.0 * H[:, :, None])).transpose(0, 2, 1)
    Fs = np.maximum(np.abs(F).max(axis=0), 1e-300)
    Sx = H / 1e-6
    Jn = J * Sx[:, None, :] / Fs[None, :, None]
    Fn = fd * Sx[:, None, :] / Fs[None, :, None]
    err = np.abs(Jn - Fn)[keep]
    bad = err > 1e-6 * np.abs(Jn[keep]) + 1e-7
    assert not bad.any(), (what, np.argwhere(bad)[:5], err.max())


def test_c_jacobian_matches_finite_differences(c_model, draw_params, draw_states):
    T, X, P, H, Xp, Xm, rep = _fd_setup(c_model, draw_params, draw_states)
    keep = _away_from_kinks(c_model, T, X, P, Xp, rep)
    assert keep.sum() > 0.8 * len(T)
    F = c_eval(c_model, "rhs", T, X, P)
    Fp = c_eval(c_model, "rhs", rep(T), Xp, rep(P))
    Fm = c_eval(c_model, "rhs", rep(T), Xm, rep(P))
    _check_fd(c_eval(c_model, "jac", T, X, P), Fp, Fm, H, F, keep, "C jac")


def test_casadi_jacobian_matches_finite_differences(c_model, ca_model, draw_params,
                                                     draw_states):
    T, X, P, H, Xp, Xm, rep = _fd_setup(ca_model, draw_params, draw_states)
    keep = _away_from_kinks(c_model, T, X, P, Xp, rep)
    F = ca_eval(ca_model, "rhs", T, X, P)
    Fp = ca_eval(ca_model, "rhs", rep(T), Xp, rep(P))
    Fm = ca_eval(ca_model, "rhs", rep(T), Xm, rep(P))
    _check_fd(ca_eval(ca_model, "jac_x", T, X, P), Fp, Fm, H, F, keep, "CasADi jac_x")


# ---------------------------------------------------------------------------------------------
# 3. the RK4 entry points
# ---------------------------------------------------------------------------------------------
DT = 1e-3  # s: well inside RK4's stability limit for the stiffest mode (mesh, ~300 rad/s)


@pytest.fixture
def start(table1, draw_states):
    """``start(model, seed)`` -> (p, x0): Table 1 (switches mixed 0/1) and a random state."""

    def make(model, seed):
        rng = np.random.default_rng(seed)
        p = model.pack(table1)
        for sw in model.switch_names:  # a mixture of printed and repaired errors
            p[model.param_names.index(sw)] = float(rng.integers(0, 2))
        return p, draw_states(model, p[None, :], rng)[0]

    return make


def python_rk4_step(model, t, h, x, p):
    k1 = model.rhs(t, x, p)
    k2 = model.rhs(t + 0.5 * h, x + 0.5 * h * k1, p)
    k3 = model.rhs(t + 0.5 * h, x + 0.5 * h * k2, p)
    k4 = model.rhs(t + h, x + h * k3, p)
    return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def test_rk4_step_is_rk4_on_rhs(c_model, start):
    p, x0 = start(c_model, 3)
    step = c_model.cfunc("rk4_step")
    rng = np.random.default_rng(4)
    for t in rng.uniform(0.0, 100.0, 20):
        x = x0.copy()
        step(float(t), DT, ptr(x), ptr(p))
        ref = python_rk4_step(c_model, float(t), DT, x0, p)
        # same stages, same excitations: the only difference is the order of the final sum
        assert_close(x, ref, 1e-13, 1e-15 * np.abs(ref).max(), "rk4_step")
        assert not np.array_equal(x, x0)


def run_rk4(model, t0, h, n_steps, every, x0, p):
    x = np.array(x0, dtype=float)
    out = np.full((n_steps // every + 1, model.nx), np.nan)
    done = model.cfunc("rk4")(t0, h, n_steps, every, ptr(x), ptr(p), ptr(out), 0, None)
    return done, x, out


def test_rk4_loop_matches_repeated_steps(c_model, start):
    p, x0 = start(c_model, 5)
    t0, n_steps, every = 3.7, 1500, 10  # crosses the phasor resynchronisations (every 256)
    done, x_end, out = run_rk4(c_model, t0, DT, n_steps, every, x0, p)
    assert done == n_steps
    step = c_model.cfunc("rk4_step")
    x = x0.copy()
    ref = [x0.copy()]
    for n in range(n_steps):
        step(t0 + n * DT, DT, ptr(x), ptr(p))
        if (n + 1) % every == 0:
            ref.append(x.copy())
    ref = np.array(ref)
    # the loop advances sin/cos by rotations (phasors) instead of calling sin/cos: rounding
    # differences only, relative to each state's size along the run
    scale = np.abs(ref).max(axis=0)
    assert_close(out, ref, 1e-12, 1e-12 * scale, "rk4 vs rk4_step")
    np.testing.assert_array_equal(x_end, out[-1])
    assert np.ptp(ref[:, 0]) > 0


def test_abi_version_and_mesh_index(c_model):
    """The library reports the manifest's ABI version and the output index of u (int64_t)."""
    assert c_model.cfunc("abi_version")() == _manifest.manifest()["c_abi"]["version"] == 6
    assert c_model.cfunc("mesh_index")() == c_model.output_names.index("u")


def ensemble_block(model) -> int:
    """Ensemble members per SIMD block (``<V>_BLOCK`` in the generated header)."""
    header = (model.directory / f"{model.prefix}.h").read_text()
    m = re.search(rf"#define {model.prefix.upper()}_BLOCK (\d+)", header)
    assert m, "no _BLOCK in the header"
    return int(m.group(1))


def ensemble_out(nm: int, n_steps: int, every: int, nx: int, fill: float = np.nan):
    """``(out, guard)``: an ensemble's sample array, ``fill`` everywhere, sized from the
    layout's rule (1 + n_steps // every rows per member, one more for the final state when
    every does not divide n_steps), and one guard row of ``fill`` after it in the same
    memory (a loop that writes past its rows writes there)."""
    rows = n_steps // every + 1 + (1 if n_steps % every else 0)
    flat = np.full(nm * rows * nx + nx, fill)
    return flat[:-nx].reshape(nm, rows, nx), flat[-nx:]


@pytest.mark.parametrize("n_threads", [1, 2])
@pytest.mark.parametrize("n_steps", [400, 399])  # every = 7 does not divide 400, divides 399
def test_rk4_ensemble_is_bit_identical_to_single_runs(c_model, draw_params, draw_states,
                                                      n_threads, n_steps):
    """Every member's rows are its single run's, then (after a partial output interval) its
    single run's final state as one more row, bit for bit."""
    rng = np.random.default_rng(17)
    nm, t0, every = 19, 0.3, 7
    block = ensemble_block(c_model)
    assert nm > block and nm % block != 0  # a full SIMD block and a partly filled one
    P = draw_params(c_model, rng, nm, spread=0.2)  # a different parameter set per member
    X0 = draw_states(c_model, P, rng)
    X = X0.copy()
    out, guard = ensemble_out(nm, n_steps, every, c_model.nx)
    status = np.zeros(nm, dtype=np.int64)
    ok = c_model.cfunc("rk4_ensemble")(nm, t0, DT, n_steps, every, ptr(X), ptr(P), ptr(out),
                                       status.ctypes.data_as(LP), n_threads, 0, None)
    assert ok == nm
    assert (status == n_steps).all()
    for m in range(nm):
        done, x1, out1 = run_rk4(c_model, t0, DT, n_steps, every, X0[m], P[m])
        assert done == n_steps
        want = out1 if n_steps % every == 0 else np.vstack([out1, x1])
        assert np.array_equal(out[m], want), f"member {m}: trajectory differs"
        assert np.array_equal(X[m], x1), f"member {m}: final state differs"
    assert np.isnan(guard).all()  # nothing written past the last member's rows
    assert not np.array_equal(out[0], out[1])  # the members really are different runs


def test_rk4_divergence_is_reported(c_model, start):
    p, x0 = start(c_model, 9)
    n_steps = 1000
    done, x, out = run_rk4(c_model, 0.0, 10.0, n_steps, 1, x0, p)  # dt far beyond stability
    assert 0 <= done < n_steps
    assert not np.isfinite(x).all()
    assert np.isfinite(out[: done + 1]).all()  # stored rows are the finite states before it


@pytest.mark.parametrize("n_steps", [500, 503])  # every = 5 divides 500, not 503
def test_rk4_ensemble_divergence_of_one_member(c_model, start, n_steps):
    """One unstable member stops alone, with the same step count and state as its single run:
    its rows up to its last finite stored state are the single run's, the rest (the final
    row included) left as they were; its neighbours in the same block are their single runs,
    final rows included."""
    p, x0 = start(c_model, 10)
    P = np.tile(p, (3, 1))
    P[1, c_model.param_names.index("K_m0")] *= 1e6  # mesh mode far beyond RK4's limit at DT
    X0 = np.tile(x0, (3, 1))
    every, sentinel = 5, 7.25
    X = X0.copy()
    out, guard = ensemble_out(3, n_steps, every, c_model.nx, sentinel)
    status = np.zeros(3, dtype=np.int64)
    ok = c_model.cfunc("rk4_ensemble")(3, 0.0, DT, n_steps, every, ptr(X), ptr(P), ptr(out),
                                       status.ctypes.data_as(LP), 1, 0, None)
    assert ok == 2
    assert status[0] == status[2] == n_steps and status[1] < n_steps
    assert not np.isfinite(X[1]).all() and np.isfinite(X[[0, 2]]).all()
    x1 = X0[1].copy()
    out1 = np.full((n_steps // every + 1, c_model.nx), sentinel)
    done = c_model.cfunc("rk4")(0.0, DT, n_steps, every, ptr(x1), ptr(P[1]), ptr(out1), 0,
                                None)
    assert done == status[1]
    assert np.array_equal(x1, X[1], equal_nan=True)
    k = done // every + 1  # the rows the single run stored
    assert np.isfinite(out1[:k]).all() and (out1[k:] == sentinel).all()
    assert np.array_equal(out[1, :k], out1[:k])
    assert (out[1, k:] == sentinel).all() and out.shape[1] > k
    for m in (0, 2):
        d, xm, outm = run_rk4(c_model, 0.0, DT, n_steps, every, X0[m], P[m])
        assert d == n_steps
        want = outm if n_steps % every == 0 else np.vstack([outm, xm])
        assert np.array_equal(out[m], want)
    assert (guard == sentinel).all()


def test_rk4_monodromy_is_the_derivative_of_the_rk4_map(c_model, start):
    """The variational equations integrated alongside (RK4 on (x, Phi)) give exactly the
    derivative of the discrete RK4 map, so M must match central differences of ``rk4`` runs."""
    p, x0 = start(c_model, 21)
    nx, t0, period, n = c_model.nx, 0.2, 0.5, 500
    h = period / n
    x = x0.copy()
    M = np.empty((nx, nx))
    assert c_model.cfunc("rk4_monodromy")(t0, period, n, ptr(x), ptr(p), ptr(M)) == n
    x_ref = x0.copy()
    assert c_model.cfunc("rk4")(t0, h, n, n, ptr(x_ref), ptr(p), None, 0, None) == n
    assert_close(x, x_ref, 1e-11, 1e-12 * np.abs(x_ref).max(), "monodromy's state")

    s = np.maximum(np.abs(x0), 1e-3 * np.abs(x0).max())
    fd = np.empty((nx, nx))
    for j in range(nx):
        cols = []
        for sign in (1.0, -1.0):
            xj = x0.copy()
            xj[j] += sign * 1e-6 * s[j]
            assert c_model.cfunc("rk4")(t0, h, n, n, ptr(xj), ptr(p), None, 0, None) == n
            cols.append(xj)
        fd[:, j] = (cols[0] - cols[1]) / (2e-6 * s[j])
    # scaled like the Jacobian test: M_ij s_j / S_i, S_i the size of the flow's column sums
    S = np.abs(fd * s[None, :]).max(axis=1)
    err = np.abs((M - fd) * s[None, :]) / S[:, None]
    assert err.max() < 1e-6, err.max()


def test_outputs_along_a_trajectory_use_the_models_backend(load_c, table1):
    """``Model.outputs`` of a C model must evaluate the C ``out``, whatever was called before.

    Fails: gearsym/model.py ``Model.outputs`` tests ``self._ca is None`` to choose the C path,
    so once anything has loaded the CasADi functions of a C model (``jac_p``,
    ``casadi_functions()``), ``outputs`` silently switches to CasADi's mapped ``out`` (values
    differ from the C backend by rounding, and the speed by the CasADi overhead)."""
    import gearsym

    m = gearsym.load_model("gear4", backend="c")
    p = m.pack(table1)
    rng = np.random.default_rng(2)
    T = rng.uniform(0, 50, 200)
    X = np.ascontiguousarray(rng.normal(size=(200, m.nx)) * 1e-3)
    ref = c_eval(m, "out", T, X, np.tile(p, (200, 1)))
    before = m.outputs(T, X, p)
    m.jac_p(0.0, X[0], p)  # loads the CasADi functions of this C model
    after = m.outputs(T, X, p)
    for i, name in enumerate(m.output_names):
        assert np.array_equal(before[name], ref[:, i]), name
        assert np.array_equal(after[name], ref[:, i]), f"{name}: outputs() left the C backend"


def _packed_and_scalar(body: str) -> tuple[int, int]:
    """Packed and scalar double arithmetic instructions of a disassembled function: add, sub,
    mul and the fused multiply-adds (vfmadd231pd, vfnmadd132sd …)."""
    def count(kind: str) -> int:
        return len(re.findall(rf"\s(?:v?(?:add|sub|mul)|vfn?m(?:add|sub)\d{{3}}){kind}\s",
                              body))
    return count("pd"), count("sd")


def test_the_ensemble_kernel_is_vectorised_for_avx2(tmp_path):
    """The block kernel of every variant vectorises for an AVX2 machine (no AVX-512 masks) with
    the runtime's flags: without -fno-trapping-math gcc 12 would not turn the dead zone's
    selects into blends there and left the exact-backlash variants' kernels mostly scalar
    (measured: gear4 168 packed against 272 scalar operations, 41.6 ns per member-step, a single
    run's cost; with it 387 against 51, 15.4 ns). Compiled only (-mavx2 -mfma), not run."""
    import platform
    import shutil
    import subprocess

    from gearsym import build

    objdump = shutil.which("objdump")
    if objdump is None or platform.machine() not in ("x86_64", "AMD64"):
        pytest.skip("needs objdump on x86-64")
    cc = build.compiler()
    flags = [f for f in build.DEFAULT_FLAGS if f != "-shared"]
    generated = Path(__file__).resolve().parent.parent / "generated"
    def compile_one(v: str) -> Path:
        obj = tmp_path / f"{v}.o"
        subprocess.run([*cc, *flags, "-mavx2", "-mfma", "-c", str(generated / f"{v}.c"),
                        "-o", str(obj)], check=True, capture_output=True)
        return obj

    variants = ("gear4", "gear4_paper", "gear4_torsional", "gear6", "gear4_smooth")
    with ThreadPoolExecutor(max_workers=2) as pool:  # the compiles two at a time
        objects = list(pool.map(compile_one, variants))
    for v, obj in zip(variants, objects, strict=True):
        text = subprocess.run([objdump, "-d", "--no-show-raw-insn", str(obj)],
                              capture_output=True, text=True, check=True).stdout
        m = re.search(rf"<{v}_block_run>:\n(.*?)\n\n", text, re.S)
        assert m, v
        packed, scalar = _packed_and_scalar(m.group(1))
        assert packed > 3 * scalar, (v, packed, scalar)


def _grc750_time() -> dict:
    """grc750 with every mesh's stiffness a Fourier series in time (ten phasor pairs)."""
    import tomllib

    from gearsym.derivation.drivetrain.description import SHIPPED_DIR

    data = tomllib.loads((SHIPPED_DIR / "grc750.toml").read_text())
    data["drivetrain"]["name"] = "grc750-time"
    for table in (data["meshes"].values(), (data["planetary"]["planetary"]["sun_mesh"],
                                             data["planetary"]["planetary"]["ring_mesh"])):
        for m in table:
            m["stiffness"]["follows"] = "time"
            m["stiffness"]["frequency"] = "300 Hz"
    return data


@pytest.mark.slow
@pytest.mark.parametrize("which", ["two-stage", "grc750", "grc750-time"])
def test_a_multi_mesh_ensemble_kernel_is_vectorised_for_avx2(tmp_path, which):
    """Drivetrains described as data: the block kernel vectorises too (AVX2, compiled only).
    Before the generator wrote sin/cos out, unrolled the phasor rotations and printed the
    damping gate's disjunction as a sum, gcc left these kernels mostly scalar (packed against
    scalar operations: two-stage 204/449, grc750 188/1207, grc750-time 226/944; after:
    789/72, 2360/92, 1116/96) and their ensembles ran at 1.1-1.2x a single run's throughput.
    two-stage and grc750 have mesh stiffnesses following the gears' angles (a cosine per mesh
    and stage), grc750-time ten phasor pairs."""
    import platform
    import shutil
    import subprocess

    import gearsym
    from gearsym import build

    objdump = shutil.which("objdump")
    if objdump is None or platform.machine() not in ("x86_64", "AMD64"):
        pytest.skip("needs objdump on x86-64")
    root = Path(__file__).resolve().parent.parent
    ref = {"two-stage": str(root / "examples" / "drivetrains" / "two-stage.toml"),
           "grc750": "grc750", "grc750-time": None}[which]
    # the generated C is all this needs: the CasADi backend loads without compiling it
    model = gearsym.load_model(_grc750_time() if ref is None else ref, backend="casadi")
    src = Path(model.c_source)
    flags = [f for f in build.DEFAULT_FLAGS if f != "-shared"]
    obj = tmp_path / f"{model.prefix}.o"
    subprocess.run([*build.compiler(), *flags, "-mavx2", "-mfma", f"-I{src.parent}", "-c",
                    str(src), "-o", str(obj)], check=True, capture_output=True)
    text = subprocess.run([objdump, "-d", "--no-show-raw-insn", str(obj)],
                          capture_output=True, text=True, check=True).stdout
    m = re.search(rf"<{model.prefix}_block_run>:\n(.*?)\n\n", text, re.S)
    assert m, model.prefix
    packed, scalar = _packed_and_scalar(m.group(1))
    assert packed > 3 * scalar, (which, packed, scalar)


def test_the_ensemble_kernel_is_vectorised(c_model):
    """The fused block kernel (``<v>_block_run``: the ensemble's RK4 steps of a block of
    members) compiles to packed arithmetic — the reason it exists. A kernel the vectoriser
    gives up on still gives the right numbers but runs ~4x slower per member (seen once: a
    three-level select in the mesh force); no timing needed to see it, the instructions say it.
    (Built for the machine: on baseline x86-64, SSE2 only, gcc leaves it scalar anyway.)
    """
    import platform
    import shutil
    import subprocess

    from gearsym import build

    objdump = shutil.which("objdump")
    if objdump is None or platform.machine() not in ("x86_64", "AMD64"):
        pytest.skip("needs objdump on x86-64")
    if "-march=native" not in build.flags(build.compiler()):
        # baseline x86-64 (SSE2 only): gcc does not vectorise the block kernel (measured)
        pytest.skip("the library is built without -march=native (GEARSYM_PORTABLE)")
    backend = c_model.backend
    lib = build.build(backend.directory / f"{backend.prefix}.c")
    text = subprocess.run([objdump, "-d", "--no-show-raw-insn", str(lib)], capture_output=True,
                          text=True, check=True).stdout
    m = re.search(rf"<{backend.prefix}_block_run>:\n(.*?)\n\n", text, re.S)
    assert m, "no block kernel in the library"
    packed, scalar = _packed_and_scalar(m.group(1))
    assert packed > 3 * scalar, (packed, scalar)
