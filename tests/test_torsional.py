"""gear4-torsional (x2 = x3 = 0) and the rotating mesh option (K_m, e follow z2 θ2).

Independent arguments: the rigid-body mode's null vector follows from eq. (7) by hand; the
steady speed under constant loads is the closed form of the power balance on that mode; the
6-DOF model with ever stiffer axial bearings converges to the torsional one; at constant speed
the rotating mesh is the time form with f_m = f_e = z2 θ̇2 / 2π.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

import gearsym
from gearsym.derivation import lagrange as Lg
from gearsym.derivation.physics import Options
from gearsym.derivation.spec import build_spec

STEADY = {"T_0": 0.0, "T_j": 0.0, "e_0": 0.0, "K_0": 0.0}


def _stiffness(model: gearsym.Model, p: np.ndarray, x: np.ndarray) -> np.ndarray:
    """M⁻¹K = −∂(accelerations)/∂q from the generated Jacobian."""
    n = model.nx // 2
    J = np.asarray(model.jac(0.0, x, p))
    return -J[n:, :n]


def _contact_state(model: gearsym.Model) -> np.ndarray:
    x = np.zeros(model.nx)
    x[1] = 0.01  # θ2: u = r2 cos β θ2 = 8.7 mm > σ = 1 mm, drive-side contact
    return x


def test_torsional_model_has_exactly_one_rigid_body_mode(table1):
    m = gearsym.load_model("gear4-torsional")
    assert m.state_names == gearsym.load_model("gear4").state_names
    K = _stiffness(m, m.pack(table1), _contact_state(m))
    ev = np.sort(np.abs(np.linalg.eigvals(K)))
    assert ev[0] < 1e-9 * ev[-1] and ev[1] > 1e-6 * ev[-1]
    # the null vector by hand: equal shaft ends, u̇ = 0 → θ̇3/θ̇2 = −r2/r3 (eq. 7, x = 0)
    rho = table1["r2"] / table1["r3"]
    v = np.array([1.0, 1.0, -rho, -rho])
    np.testing.assert_allclose(K @ v, 0.0, atol=1e-9 * np.abs(K).max())
    # gear4 (x = r θ) has none: its slowest mode is held by the bearing springs k r² (tiny at
    # Table 1, k = 0.005 N/m, but far above round-off)
    g4 = gearsym.load_model("gear4")
    K4 = _stiffness(g4, g4.pack(table1), _contact_state(g4))
    ev4 = np.sort(np.abs(np.linalg.eigvals(K4)))
    assert ev4[0] > 1e-5 and ev4[0] > 1e6 * ev[0]
    assert np.linalg.norm(K4 @ v) > 1e-5


def test_torsional_model_spins_up_to_the_steady_speed(table1):
    """Power balance on the rigid-body mode (internal forces do no work):
    T_1 Ω − ρ T_m0 Ω − D_t Ω² − D_g ρ² Ω² = 0 → Ω = (T_1 − ρ T_m0)/(D_t + ρ² D_g)."""
    p = table1.replace(**STEADY)
    rho = p["r2"] / p["r3"]
    omega = (p["T_1"] - rho * p["T_m0"]) / (p["D_t"] + rho**2 * p["D_g"])
    m = gearsym.load_model("gear4-torsional")
    run = gearsym.simulate(m, p, t_end=400.0, dt=0.002, every=1000)
    th1d, th4d = run.signal("theta1_dot")[-1], run.signal("theta4_dot")[-1]
    assert th1d == pytest.approx(omega, rel=1e-6)
    assert th4d == pytest.approx(-rho * omega, rel=1e-6)
    # gear6 reaches the same speed (bearings stiff and damped enough to settle in the span)
    g6 = gearsym.load_model("gear6")
    run6 = gearsym.simulate(g6, p.replace(k2=1e3, k3=1e3, c2=50.0, c3=50.0), t_end=400.0,
                            dt=0.002, every=1000)
    assert run6.signal("theta1_dot")[-1] == pytest.approx(omega, rel=1e-6)


def test_gear6_with_stiff_bearings_tends_to_the_torsional_model(table1):
    """k2, k3 → ∞ (masses fixed): the four slow modes of gear6 converge to gear4-torsional's."""
    t4 = gearsym.load_model("gear4-torsional")
    ref = np.sort(np.linalg.eigvals(_stiffness(t4, t4.pack(table1), _contact_state(t4))).real)
    g6 = gearsym.load_model("gear6")
    errs = []
    for k in (1e7, 1e9, 1e11):
        p = table1.replace(k2=k, k3=k)
        ev = np.sort(np.linalg.eigvals(_stiffness(g6, g6.pack(p), _contact_state(g6))).real)
        slow = ev[:4]
        assert ev[4] > 10 * ref[-1]  # the two axial modes have left the torsional band
        errs.append(np.max(np.abs(slow - ref)) / ref[-1])
    assert errs[1] < errs[0] / 30 and errs[2] < errs[1] / 30 and errs[2] < 1e-6


def test_torsional_equations_are_gear6_with_the_axial_coordinates_held():
    """Setting x = ẋ = 0 in gear6's θ equations gives gear4-torsional's (no axial inertia)."""
    six, tor = Lg.gear6(), Lg.gear4_torsional()
    q6 = six.states
    held = {q6[4]: 0, q6[5]: 0, q6[10]: 0, q6[11]: 0}
    for i in range(4):
        a = six.forcing[i].xreplace(held)
        assert sp.simplify(a - tor.forcing[i]) == 0
        assert sp.simplify(six.mass_matrix[i, i] - tor.mass_matrix[i, i]) == 0


@pytest.mark.parametrize("variant", ["gear4-torsional", "gear6"])
def test_rotating_mesh_at_constant_speed_is_the_time_form(variant, table1):
    """θ2 = Ω t, θ̇2 = Ω: K_m0 + K_0 sin²(z2 θ2) = K_m0 + K_0 sin²(2π f_m t) and
    e_0 sin(z2 θ2) = e_0 sin(2π f_e t) with f_m = f_e = z2 Ω / 2π."""
    rot = gearsym.load_model(variant, options={"mesh": "rotation"})
    tim = gearsym.load_model(variant)
    assert "z2" in rot.param_names and "z2" not in tim.param_names
    z2, omega = 7.0, 0.8
    fm = z2 * omega / (2 * np.pi)
    pr = rot.pack(table1.replace(z2=z2, K_0=4e3, e_0=5e-3))
    pt = tim.pack(table1.replace(K_0=4e3, e_0=5e-3, f_m=fm, f_e=fm))
    rng = np.random.default_rng(3)
    n = rot.nx // 2
    for t in rng.uniform(0.0, 20.0, size=20):
        x = rng.normal(size=rot.nx) * 1e-2
        x[1], x[n + 1] = omega * t, omega
        x[2] = -omega * t * table1["r2"] / table1["r3"] + rng.normal() * 1e-2  # near contact
        np.testing.assert_allclose(rot.rhs(t, x, pr), tim.rhs(t, x, pt), rtol=1e-12,
                                   atol=1e-10)
        yr, yt = rot.out(t, x, pr), tim.out(t, x, pt)
        for name in ("K_m", "u", "mesh_force"):
            i = rot.output_names.index(name)
            assert yr[i] == pytest.approx(yt[i], rel=1e-12, abs=1e-12)


def test_rotating_mesh_follows_the_speed(table1):
    """The stiffness period in θ2 is π/z2 whatever the speed: f_m = z2 θ̇2 / 2π."""
    rot = gearsym.load_model("gear4-torsional", options={"mesh": "rotation"})
    p = rot.pack(table1)
    i = rot.output_names.index("K_m")
    z2 = table1["z2"]
    x = np.zeros(rot.nx)
    for th2 in (0.013, 0.2, 1.7):
        for speed in (1.0, 50.0):
            x[1], x[5] = th2, speed
            a = rot.out(0.0, x, p)[i]
            x[1] = th2 + np.pi / z2
            assert rot.out(3.0, x, p)[i] == pytest.approx(a, rel=1e-12)


def test_options_that_do_not_apply_are_refused():
    with pytest.raises(ValueError, match="does not apply to gear6"):
        build_spec("gear6", Options(constraint="mirrored"))
    with pytest.raises(ValueError, match="does not apply to gear4-paper"):
        build_spec("gear4-paper", Options(mesh="rotation"))


@pytest.mark.parametrize("variant", ["gear4-torsional", "gear6"])
def test_rotating_mesh_energy_balance(variant, table1):
    """dE/dt along the flow (central difference) = P_ext − P_diss + P_explicit: the work of the
    rotation-dependent stiffness is in P_explicit (the mesh force is not a potential force)."""
    m = gearsym.load_model(variant, options={"mesh": "rotation"})
    p = m.pack(table1.replace(K_0=4e3, e_0=5e-3, z2=7.0))
    iy = {n: i for i, n in enumerate(m.output_names)}
    rng = np.random.default_rng(11)
    n = m.nx // 2

    def energy(t, x):
        y = m.out(t, x, p)
        return y[iy["E_kin"]] + y[iy["E_pot"]]

    for _ in range(10):
        x = rng.normal(size=m.nx) * 0.05
        x[1] = rng.uniform(0.05, 1.0)  # θ2 large enough for drive-side contact
        x[n + 1] = rng.uniform(0.5, 2.0)
        t, h = rng.uniform(0.0, 10.0), 1e-6
        f = m.rhs(t, x, p)
        de = (energy(t + h, x + h * f) - energy(t - h, x - h * f)) / (2 * h)
        y = m.out(t, x, p)
        power = y[iy["P_ext"]] - y[iy["P_diss"]] + y[iy["P_explicit"]]
        assert de == pytest.approx(power, rel=1e-5, abs=1e-6 * (1 + abs(power)))
