"""The sample layout of the ensemble loops with input sources and of the CasADi ensembles.

Each member's rows are those of its single run, then, when ``every`` does not divide
``n_steps``, its final state as one more row, written by the loop; a member that diverges
leaves the rows after its last stored state untouched. References: the single-run loops
(``rk4_in`` per member, bit for bit) and the C ensembles for the CasADi backend (the same
RK4 in another evaluation order: within rounding). The plain C ensemble kernel's rows are
tested in test_codegen.py, ``simulate_ensemble``'s results in test_simulate.py.
"""

from __future__ import annotations

import numpy as np
import pytest

import gearsym
from gearsym.inputs.sources import resolve

DT = 1e-3
SENTINEL = 7.25  # what the caller put in out: a row still holding it was never written


@pytest.fixture(scope="module")
def gear4(load_c):
    return load_c("gear4")


@pytest.fixture(scope="module")
def members(gear4, table1):
    """Three members, the middle one unstable at DT (it overflows after about 110 steps)."""
    ps = [table1, table1.replace(K_m0=table1["K_m0"] * 1e6), table1.replace(T_m0=2.0)]
    return np.array([gear4.pack(p) for p in ps])


def _sources(model, n_steps, values):
    return [resolve(model.input_names, {"T_m": v}, None, None, 0.0, n_steps * DT, DT).flat()
            for v in values]


def _rows(n_steps, every):
    return n_steps // every + 1 + (1 if n_steps % every else 0)


def _stored(n_steps, every, done):
    """The rows a run of ``done`` completed steps stores: its sampled states, the final one
    only when it completed (the layout's rule, written out)."""
    if done == n_steps:
        return _rows(n_steps, every)
    return done // every + 1


@pytest.mark.parametrize("n_steps", [200, 203])  # every = 5 divides 200, not 203
def test_the_ensemble_with_input_sources_writes_each_members_final_row(gear4, members,
                                                                       n_steps):
    every, nm, nx = 5, len(members), gear4.nx
    rows = _rows(n_steps, every)
    srcs = _sources(gear4, n_steps, [5.0, 5.0, 3.0])
    X = np.zeros((nm, nx))
    out = np.full((nm, rows, nx), SENTINEL)
    wout = np.full((nm, rows, gear4.nw), SENTINEL)
    status = np.zeros(nm, dtype=np.int64)
    gear4.backend.rk4_in_ensemble(0.0, DT, n_steps, every, X, members, srcs, out, wout,
                                  status, 2)
    assert status[0] == status[2] == n_steps and 0 < status[1] < n_steps - every
    for m in range(nm):
        x = np.zeros(nx)
        o = np.full((n_steps // every + 1, nx), SENTINEL)
        w = np.full((rows, gear4.nw), SENTINEL)
        done = gear4.backend.rk4_in(0.0, DT, n_steps, every, x, members[m], srcs[m], o, w)
        assert done == status[m]
        np.testing.assert_array_equal(X[m], x)
        k = done // every + 1
        want = np.full((rows, nx), SENTINEL)
        want[:k] = o[:k]
        if done == n_steps and n_steps % every:
            want[-1] = x  # the single run's final state
        np.testing.assert_array_equal(out[m], want, err_msg=f"member {m}")
        np.testing.assert_array_equal(wout[m], w, err_msg=f"member {m}")
        assert np.isfinite(out[m, :_stored(n_steps, every, done)]).all()
    assert (out[1, _stored(n_steps, every, status[1]):] == SENTINEL).all()  # never written


@pytest.mark.parametrize("n_steps", [200, 203])
def test_the_casadi_ensembles_keep_the_c_layout(gear4, members, n_steps):
    every, nm, nx = 5, len(members), gear4.nx
    rows = _rows(n_steps, every)
    ca = gearsym.load_model("gear4", backend="casadi")
    srcs = _sources(gear4, n_steps, [5.0, 5.0, 3.0])
    runs = {}
    for name, model in (("c", gear4), ("casadi", ca)):
        for with_inputs in (False, True):
            X = np.zeros((nm, nx))
            out = np.full((nm, rows, nx), SENTINEL)
            status = np.zeros(nm, dtype=np.int64)
            if with_inputs:
                model.backend.rk4_in_ensemble(0.0, DT, n_steps, every, X, members, srcs, out,
                                              None, status, 1)
            else:
                model.backend.rk4_ensemble(0.0, DT, n_steps, every, X, members, out, status, 1)
            runs[name, with_inputs] = X, out, status
    for with_inputs in (False, True):
        Xc, oc, sc = runs["c", with_inputs]
        Xa, oa, sa = runs["casadi", with_inputs]
        np.testing.assert_array_equal(sa, sc)  # the same member stops at the same step
        for m in range(nm):
            k = _stored(n_steps, every, int(sc[m]))
            assert (oa[m, k:] == SENTINEL).all() and (oc[m, k:] == SENTINEL).all()
            if sc[m] == n_steps:
                # rounding-level differences over ~200 steps of a damped member
                scale = np.abs(oc[m]).max(axis=0) + 1.0
                assert (np.abs(oa[m] - oc[m]) / scale).max() < 1e-10, (with_inputs, m)
                np.testing.assert_array_equal(oa[m, -1], Xa[m])  # its own final state
            else:
                assert np.isfinite(oa[m, :k]).all()
                np.testing.assert_allclose(oa[m, :k], oc[m, :k], rtol=1e-6, atol=0.0)
