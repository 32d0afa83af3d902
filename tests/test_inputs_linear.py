"""Linearisation with the model inputs: B and D from the generated ∂f/∂w (and CasADi's ∂y/∂w)
against the parameter-sensitivity route (CasADi ``jac_p`` of T_1 and T_m0, into which the
built-in torques enter additively)."""

from __future__ import annotations

import numpy as np
import pytest

from gearsym.linear import linearize


@pytest.mark.parametrize("name", ["gear4", "gear6"])
def test_input_columns_equal_the_parameter_route(load_c, table1, name):
    m = load_c(name)
    outputs = ("theta1_dot", "theta4_dot", "u", "mesh_force", "T_t", "T_m", "P_ext")
    lin_w = linearize(m, table1, inputs=("T_t", "T_m"), outputs=outputs)
    lin_p = linearize(m, table1, inputs=("T_1", "T_m0"), outputs=outputs, op=lin_w.operating_point)
    scale = np.abs(lin_p.B).max()
    np.testing.assert_allclose(lin_w.B, lin_p.B, rtol=1e-12, atol=1e-14 * scale)
    np.testing.assert_allclose(lin_w.D, lin_p.D, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(lin_w.A, lin_p.A)
    # T_t and T_m are outputs: D selects them exactly
    assert lin_w.D[outputs.index("T_t")].tolist() == [1.0, 0.0]
    assert lin_w.D[outputs.index("T_m")].tolist() == [0.0, 1.0]
