"""The mesh-damping gate without backlash: with sigma = 0 the teeth are always in contact, so the
gated damping C_m h(u) du/dt has h = 1 everywhere, u = 0 included.

References, each independent of the generated code: RK4's order against SciPy's DOP853 at
rtol 1e-12 (a run from rest starts at u = 0 exactly), gear4's damping term typed here from
eq. (7) and the wheel equations, the right-hand side on both sides of u = 0 (affine in the
positions when f(u) = u), central finite differences for the Jacobian, and the pure-Python
right-hand side of the benchmark contenders for sigma > 0.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import gearsym
from gearsym.bench import checkout
from gearsym.simulation import simulate

MARKS = (1.0, 2.0, 3.0, 4.0, 5.0)


def no_backlash(table1, **kw):
    """A soft mesh without backlash and with mesh damping, no mean torque (u changes sign)."""
    case = {"K_m0": 1.0, "K_0": 0.2, "sigma": 0.0, "C_m": 0.01, "T_1": 0.0, "T_m0": 0.0}
    return table1.replace(**(case | kw))


def test_rk4_from_rest_without_backlash_is_fourth_order(table1):
    # from rest u = 0 at t = 0: a gate of 0 there left the first RK4 stage without mesh
    # damping, a first-order error (x2 per halving at the finest steps, 4e-10 at 1.25 ms)
    m = gearsym.load_model("gear4")
    p = no_backlash(table1)
    pv = m.pack(p)
    ref = solve_ivp(lambda t, y: m.rhs(t, y, pv), (0.0, MARKS[-1]), np.zeros(m.nx),
                    method="DOP853", rtol=1e-12, atol=1e-15, t_eval=MARKS)
    assert ref.success
    x_ref = ref.y.T
    scale = np.ptp(x_ref, axis=0)
    errs = []
    for dt in (0.005, 0.0025, 0.00125):
        r = simulate(m, p, t_end=MARKS[-1], dt=dt, every=1)
        idx = [int(round(tm / dt)) for tm in MARKS]
        errs.append(float(np.max(np.abs(r.x[idx] - x_ref) / scale)))
    errs = np.array(errs)
    ratios = errs[:-1] / errs[1:]
    assert np.all(np.abs(ratios - 16) <= 4), (errs, ratios)
    assert errs[-1] < 1e-10, errs


def test_gear4_damping_at_u_zero_is_the_hand_formula(table1):
    # gear4 at t = 0 with the positions at zero: u = 0; the mesh force is C_m du/dt alone,
    # du/dt = a2 w2 + a3 w3 - e_0 2 pi f_e, acting on wheel i as -a_i F / M_i, with
    # a2 = r2 (cos b + sin b), a3 = r3 (cos b - sin b), M_i = I_i + m_i r_i^2
    m = gearsym.load_model("gear4")
    p = no_backlash(table1, C_m=0.7)
    x = np.r_[np.zeros(4), 0.3, -0.2, 0.5, 0.1]
    assert m.out(0.0, x, m.pack(p))[m.output_names.index("u")] == 0.0
    d = m.rhs(0.0, x, m.pack(p)) - m.rhs(0.0, x, m.pack(p.replace(C_m=0.0)))
    cb, sb = math.cos(p["beta"]), math.sin(p["beta"])
    a2, a3 = p["r2"] * (cb + sb), p["r3"] * (cb - sb)
    ud = a2 * x[5] + a3 * x[6] - p["e_0"] * 2.0 * math.pi * p["f_e"]
    F = p["C_m"] * ud
    want = np.zeros(8)
    want[5] = -a2 * F / (p["I2"] + p["m2"] * p["r2"] ** 2)
    want[6] = -a3 * F / (p["I3"] + p["m3"] * p["r3"] ** 2)
    assert abs(F) > 0.1
    np.testing.assert_allclose(d, want, rtol=1e-12, atol=1e-15)


def _u_zero_and_neighbours(m, pv, delta=1e-6):
    """A state with u = 0 at t = 0 (positions zero, rates not) and the same state with theta2
    moved so that u = +-delta'; with f(u) = u the right-hand side is affine in the positions."""
    x0 = np.r_[np.zeros(m.nx // 2), np.linspace(0.3, -0.4, m.nx // 2)]
    iu = m.output_names.index("u")
    assert m.out(0.0, x0, pv)[iu] == 0.0
    e = np.zeros(m.nx)
    e[1] = delta
    up, um = m.out(0.0, x0 + e, pv)[iu], m.out(0.0, x0 - e, pv)[iu]
    assert up * um < 0.0  # the two neighbours are on either side of u = 0
    return x0, x0 + e, x0 - e


@pytest.mark.parametrize("backend", ["c", "casadi"])
def test_rhs_at_u_zero_is_the_limit_of_both_sides(model_name, backend, table1):
    # without backlash nothing switches at u = 0: the right-hand side there is the mean of
    # its values just above and just below (a gate of 0 at u = 0 alone removed C_m du/dt)
    m = gearsym.load_model(model_name, backend=backend)
    pv = m.pack(m.as_params(no_backlash(table1, C_m=1.0)))
    x0, xp, xm = _u_zero_and_neighbours(m, pv)
    f0, fp, fm = m.rhs(0.0, x0, pv), m.rhs(0.0, xp, pv), m.rhs(0.0, xm, pv)
    damping = f0 - m.rhs(0.0, x0, m.pack(m.as_params(no_backlash(table1, C_m=0.0))))
    assert np.abs(damping).max() > 0.01  # the mesh damping acts at u = 0
    np.testing.assert_allclose(f0, 0.5 * (fp + fm), rtol=0, atol=1e-12 * np.abs(f0).max())


@pytest.mark.parametrize("backend", ["c", "casadi"])
def test_jacobian_at_u_zero_matches_finite_differences(model_name, backend, table1):
    # sigma = 0, u = 0: the symbolic (C) and algorithmic (CasADi) Jacobians against central
    # differences of the right-hand side; the model is affine in the state there (f(u) = u,
    # the gate 1), so the only difference is rounding
    m = gearsym.load_model(model_name, backend=backend)
    pv = m.pack(m.as_params(no_backlash(table1, C_m=1.0)))
    x0, _, _ = _u_zero_and_neighbours(m, pv)
    h = 1e-6
    fd = np.empty((m.nx, m.nx))
    for j in range(m.nx):
        e = np.zeros(m.nx)
        e[j] = h
        fd[:, j] = (m.rhs(0.0, x0 + e, pv) - m.rhs(0.0, x0 - e, pv)) / (2.0 * h)
    J = m.jac(0.0, x0, pv)
    np.testing.assert_allclose(J, fd, rtol=1e-6, atol=1e-6 * np.abs(J).max())


@pytest.mark.parametrize("sigma", [1e-3, 0.01], ids=["table1", "impacting"])
def test_with_backlash_the_run_is_the_pure_python_reference(table1, sigma):
    # sigma > 0 is untouched by the gate's sigma <= 0 branch: gearsym's RK4 on Table 1 from rest
    # (the gap, impacts, contact) against the hand-written pure-Python right-hand side and RK4
    # of the benchmark contenders, the same steps
    oracles = checkout.contenders()
    p = table1.replace(sigma=sigma)
    dt, n = 0.01, 300
    x_py, _ = oracles.python_rk4.python_rk4(oracles.make_python_rhs(p), 0.0, dt, n,
                                            [0.0] * 8)
    r = simulate(gearsym.load_model("gear4"), p, t_end=n * dt, dt=dt, every=n)
    u = r.signal("u")
    assert abs(u[0]) <= sigma < abs(u[-1])  # from the gap into contact
    np.testing.assert_allclose(r.x[-1], x_py, rtol=1e-11, atol=1e-11 * np.abs(x_py).max())
