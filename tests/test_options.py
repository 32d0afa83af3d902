"""Model options that are not shipped are derived on demand and evaluate correctly."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import gearsym
from gearsym.derivation.physics import Options
from gearsym.derivation.spec import build_spec, lower
from gearsym.derivation.symbols import t as T
from gearsym.errors import InputError, ModelError


@pytest.mark.parametrize("opts", [
    {"mesh_damping": "always", "generator": "position"},
    {"turbine": "aero"},
    {"mesh": "rotation"},         # the shared mesh force depends on theta2 through sin/cos
    {"constraint": "mirrored"},
])
def test_on_demand_option_sets_match_sympy(opts, table1):
    model = gearsym.load_model("gear4", options=opts)
    assert model.options == {**Options().__dict__, **opts}
    lo = lower(build_spec("gear4", Options(**opts)))
    f = sp.lambdify([T, *lo.spec.states, *lo.spec.params], lo.rhs_plain, "numpy")
    p = model.pack(table1)
    rng = np.random.default_rng(7)
    for _ in range(50):
        x = rng.normal(size=model.nx) * 0.01
        x[4] = rng.uniform(0.5, 3.0)  # a turbine speed (the aero torque depends on it)
        t = rng.uniform(0, 30)
        ref = np.array(f(t, *x, *p), dtype=float)
        np.testing.assert_allclose(model.rhs(t, x, p), ref, rtol=1e-12, atol=1e-9)


def test_mesh_damping_option_changes_only_the_gap(table1):
    gated = gearsym.load_model("gear4")
    always = gearsym.load_model("gear4", options={"mesh_damping": "always"})
    p = gated.pack(table1)
    x_gap = np.r_[0, 0, 0, 0, 0.1, 0.3, -0.2, 0]          # u = 0: inside the backlash
    x_contact = np.r_[0, 0.01, 0, 0, 0.1, 0.3, -0.2, 0]   # u > sigma: in contact
    assert not np.allclose(gated.rhs(0.0, x_gap, p), always.rhs(0.0, x_gap, p))
    np.testing.assert_allclose(gated.rhs(0.0, x_contact, p), always.rhs(0.0, x_contact, p),
                               rtol=1e-14, atol=1e-12)


def test_unregularised_aero_torque_at_standstill_is_an_error(table1):
    m = gearsym.load_model("gear4", options={"turbine": "aero"})
    with pytest.raises(InputError, match="singular at zero turbine speed"):
        gearsym.simulate(m, table1.replace(omega_reg=0.0), t_end=1.0)
    run = gearsym.simulate(m, table1.replace(omega_reg=0.0), t_end=1.0,
                           x0={"theta1_dot": 1.0})
    assert np.all(np.isfinite(run.x))


def test_unknown_option_is_rejected():
    with pytest.raises(ModelError, match="unknown model option"):
        gearsym.load_model("gear4", options={"backlash_width": "wide"})
    with pytest.raises(ModelError):
        gearsym.load_model("gear4", options={"backlash": "fuzzy"})
