"""``Linearization.to_control()``: a python-control StateSpace with the project's names, and
the same poles, zeros and frequency response as the project's own ``modes`` and ``frf``."""

from __future__ import annotations

import numpy as np
import pytest

import gearsym
from gearsym import linear

control = pytest.importorskip("control")


@pytest.fixture(scope="module", params=["gear4", "gear6"])
def case(request):
    model = gearsym.load_model(request.param)
    params = gearsym.load_params("table1")
    return model, params, linear.linearize(model, params)


def _sorted(z):
    z = np.asarray(z, dtype=complex)
    return z[np.lexsort((np.round(z.imag, 9), np.round(z.real, 9)))]


def test_names_and_matrices(case):
    model, _, lin = case
    sys = lin.to_control()
    assert sys.state_labels == list(model.state_names)
    assert sys.input_labels == ["T_t", "T_m"]
    assert sys.output_labels == ["theta1_dot", "theta4_dot", "u", "mesh_force"]
    for name in "ABCD":
        np.testing.assert_array_equal(getattr(sys, name), getattr(lin, name))
    ss = lin.to_statespace()  # the SciPy one stays
    np.testing.assert_array_equal(ss.A, lin.A)


def test_poles_are_the_eigenvalues_of_modes(case):
    model, params, lin = case
    m = linear.modes(model, params)
    poles = _sorted(control.poles(lin.to_control()))
    ref = _sorted(m.eigenvalues)
    scale = np.max(np.abs(ref))
    np.testing.assert_allclose(poles, ref, rtol=0, atol=1e-9 * scale)


def test_frequency_response_equals_frf(case):
    model, params, lin = case
    f = np.logspace(-3, 2, 40)
    ref = linear.frf(model, params, f_hz=f)
    resp = lin.to_control().frequency_response(2 * np.pi * f)
    H = resp.magnitude * np.exp(1j * resp.phase)  # (outputs, inputs, n_f)
    np.testing.assert_allclose(H, ref.response, rtol=1e-9, atol=1e-12 * np.abs(ref.response).max())


@pytest.mark.parametrize("out, inp", [("theta4_dot", "T_m"), ("u", "T_t"), ("theta1_dot", "T_t")])
def test_zeros_are_where_the_transfer_function_vanishes(case, out, inp):
    """The zeros of a channel are the finite generalised eigenvalues of its Rosenbrock pencil
    (SciPy, on the project's matrices), and the Rosenbrock matrix drops rank at each."""
    import scipy.linalg
    model, params, lin = case
    sys = lin.to_control()
    siso = sys[sys.output_labels.index(out), sys.input_labels.index(inp)]
    zeros = np.atleast_1d(control.zeros(siso))
    zeros = zeros[np.isfinite(zeros)]
    assert zeros.size > 0
    i, j = lin.output_names.index(out), lin.input_names.index(inp)
    eye = np.eye(lin.A.shape[0])

    n = lin.A.shape[0]
    pencil = scipy.linalg.eigvals(
        np.block([[lin.A, lin.B[:, [j]]], [lin.C[[i]], lin.D[[i]][:, [j]]]]),
        np.block([[eye, np.zeros((n, 1))], [np.zeros((1, n + 1))]]))
    pencil = pencil[np.isfinite(pencil)]
    assert len(pencil) == len(zeros)
    np.testing.assert_allclose(_sorted(zeros), _sorted(pencil), rtol=0,
                               atol=1e-8 * max(1.0, np.abs(pencil).max()))

    def rank_gap(s):  # smallest / largest singular value of the Rosenbrock matrix at s
        P = np.block([[s * eye - lin.A, -lin.B[:, [j]]], [lin.C[[i]], lin.D[[i]][:, [j]]]])
        sv = scipy.linalg.svdvals(P)
        return sv[-1] / sv[0]

    for z in zeros:
        # the Rosenbrock matrix loses rank at an invariant zero (well conditioned, unlike
        # H(z) itself next to the lightly damped mesh pole), and not a little away from it
        assert rank_gap(z) < 1e-11, z
        assert rank_gap(z + 1e-2 * max(abs(z), 1e-2)) > 1e3 * rank_gap(z), z


def test_without_python_control_the_error_says_what_to_install(case, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_control(name, *a, **k):
        if name == "control":
            raise ImportError("no")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_control)
    with pytest.raises(ImportError, match=r"gearsym\[control\]"):
        case[2].to_control()
