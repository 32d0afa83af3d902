"""Operating point and linearisation (gearsym.linear) against independent references.

References:
- closed-form statics: in a static equilibrium of gear4 the turbine and generator equations
  alone give the shaft twists θ1 − θ2 = T_1/K_l and θ3 − θ4 = −T_m0/K_h; in the steady
  rotation of gear6 the kinematics give θ̇3 = −(r2/r3) θ̇1, the power balance
  T_1 Ω + T_m0 Ω4 = D_t Ω² + D_g Ω4² gives Ω, and wheel 1's torque balance gives the mesh
  force (T_1 − D_t Ω)/(r2 cos β);
- central finite differences of the nonlinear right-hand side and outputs at the operating
  point (test only; the product path uses the generated Jacobian and CasADi AD);
- the CasADi backend (an independent evaluation of the same expressions).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import gearsym
from gearsym import _manifest, linear
from gearsym.errors import GearsymError


def models() -> list[str]:
    """Every generated model of the manifest."""
    return sorted(_manifest.manifest()["variants"])


@pytest.fixture(scope="module")
def table1():
    return gearsym.load_params("table1")


def _model(name: str):
    return gearsym.load_model(name)


# --- operating point ----------------------------------------------------------------------------
@pytest.mark.parametrize("name", models())
@pytest.mark.parametrize("pset", ["table1", "table2"])
def test_operating_point_is_an_equilibrium_in_contact(name, pset):
    model = _model(name)
    op = linear.operating_point(model, gearsym.load_params(pset))
    n = len(model.coordinates)
    acc = model.rhs(0.0, op.x, op.p)[n:]
    # accelerations vanish to rounding relative to the terms that cancel in them (stiffness
    # times deflection: the shaft twists are tens to a thousand rad)
    terms = np.abs(model.jac(0.0, op.x, op.p)[n:, :n]) @ np.abs(op.x[:n]) + 1.0
    assert np.all(np.abs(acc) <= 1e-12 * terms)
    assert abs(op.u) > op.sigma
    assert op.side == "drive"
    assert op.success
    json.dumps(op.to_dict())


def test_gear4_static_twists_closed_form(table1):
    model = _model("gear4")
    op = linear.operating_point(model, table1)
    assert op.kind == "static equilibrium" and op.rigid_direction is None
    # turbine equation: T_1 = K_l (θ1 − θ2); generator equation: T_m0 = K_h (θ4 − θ3)
    assert op.twists["theta1-theta2"] == pytest.approx(table1["T_1"] / table1["K_l"], rel=1e-9)
    assert op.twists["theta3-theta4"] == pytest.approx(-table1["T_m0"] / table1["K_h"], rel=1e-9)
    assert all(v == 0.0 for v in op.speeds.values())


def test_gear6_steady_rotation_closed_form(table1):
    model = _model("gear6")
    p = table1
    op = linear.operating_point(model, p)
    assert op.kind == "steady rotation"
    ratio = p["r2"] / p["r3"]
    omega = (p["T_1"] - p["T_m0"] * ratio) / (p["D_t"] + p["D_g"] * ratio**2)
    assert op.turbine_speed == pytest.approx(omega, rel=1e-9)
    assert op.speeds["theta2_dot"] == pytest.approx(omega, rel=1e-9)
    assert op.speeds["theta3_dot"] == pytest.approx(-ratio * omega, rel=1e-9)
    assert op.speeds["theta4_dot"] == pytest.approx(-ratio * omega, rel=1e-9)
    assert abs(op.speeds["x2_dot"]) < 1e-12 * omega and abs(op.speeds["x3_dot"]) < 1e-12 * omega
    np.testing.assert_allclose(op.rigid_direction, [1, 1, -ratio, -ratio, 0, 0], atol=1e-12)
    assert abs(op.u_dot) < 1e-9
    assert op.twists["theta1-theta2"] == pytest.approx((p["T_1"] - p["D_t"] * omega) / p["K_l"],
                                                       rel=1e-9)
    force = (p["T_1"] - p["D_t"] * omega) / (p["r2"] * np.cos(p["beta"]))
    assert op.mesh_force == pytest.approx(force, rel=1e-9)


def test_no_contact_is_a_clear_error(table1):
    model = _model("gear4")
    with pytest.raises(linear.OperatingPointError, match="no operating point with the mesh"):
        linear.operating_point(model, table1.replace(T_1=0.0, T_m0=0.0))


def test_without_backlash_the_unloaded_rest_is_in_contact(table1):
    """With sigma = 0 the teeth always touch: the unloaded gear4 rests at u = 0 in contact (no
    gap to fall into), and its linearisation holds the mesh stiffness: the rows of the wheels
    are the finite differences of the right-hand side there (a gate of 0 at u = 0 would drop
    K_m and C_m from them; constant stiffness, so that the averaged system is the system)."""
    model = _model("gear4")
    p = table1.replace(sigma=0.0, T_1=0.0, T_m0=0.0, T_0=0.0, T_j=0.0, e_0=0.0, K_0=0.0)
    op = linear.operating_point(model, p)
    # the rest state Newton lands on is zero to rounding (subnormal angles, ~1e-322 rad), and
    # so is u: 0, or a subnormal where the fused multiply-adds round the cancelling terms once
    assert abs(op.u) < np.finfo(float).tiny and op.side == "drive"
    lin = linear.linearize(model, p)
    pv = model.pack(p)
    n = model.nx
    fd = np.empty((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1e-7
        fd[:, j] = (model.rhs(0.0, op.x + e, pv) - model.rhs(0.0, op.x - e, pv)) / 2e-7
    np.testing.assert_allclose(lin.A, fd, rtol=1e-6, atol=1e-6 * np.abs(fd).max())
    assert np.abs(lin.A[5, 1]) > 1.0   # the mesh stiffness on wheel 2's row


def test_without_backlash_a_load_picks_its_side(table1):
    """With sigma = 0 a u of rounding size counts as contact on both sides, but no more: a
    reversed load puts the rest on the back flanks, and the drive side is refused."""
    model = _model("gear4")
    p = table1.replace(sigma=0.0, T_1=-50.0, T_m0=-5.0)
    op = linear.operating_point(model, p)
    assert op.side == "back" and op.u < 0
    with pytest.raises(linear.OperatingPointError, match="not on the drive side"):
        linear.operating_point(model, p, side="drive")
    assert linear.operating_point(model, table1.replace(sigma=0.0)).side == "drive"


def test_back_side_when_the_load_reverses(table1):
    model = _model("gear6")
    # generator motoring harder than the turbine drives: the back flanks carry the load
    op = linear.operating_point(model, table1.replace(T_1=-50.0, T_m0=-5.0))
    assert op.side == "back" and op.u < -op.sigma
    with pytest.raises(linear.OperatingPointError, match="drive side"):
        linear.operating_point(model, table1.replace(T_1=-50.0, T_m0=-5.0), side="drive")


def test_averaged_parameters(table1):
    model = _model("gear4")
    p = linear.averaged_parameters(model, table1)
    ix = {n: i for i, n in enumerate(model.param_names)}
    assert p[ix["K_m0"]] == table1["K_m0"] + table1["K_0"] / 2
    for name in ("K_0", "T_0", "e_0", "T_j"):
        assert p[ix[name]] == 0.0
    assert p[ix["T_1"]] == table1["T_1"]


# --- linearisation ------------------------------------------------------------------------------
def _central(f, x0: np.ndarray, h: np.ndarray) -> np.ndarray:
    cols = []
    for i in range(len(x0)):
        e = np.zeros_like(x0)
        e[i] = h[i]
        cols.append((f(x0 + e) - f(x0 - e)) / (2 * h[i]))
    return np.column_stack(cols)


@pytest.mark.parametrize("name", models())
def test_linearization_matches_finite_differences(name, table1):
    model = _model(name)
    lin = linear.linearize(model, table1)
    x, p = lin.x_op, lin.p
    # position steps small against the backlash margin (|u| − σ ≈ 3.5…5 mm) and large against
    # the rounding of the cancelling stiffness terms (~1e9 · 1e-16); rate steps relative
    n = len(model.coordinates)
    h = np.concatenate([np.full(n, 1e-5), 1e-6 * np.maximum(1.0, np.abs(x[n:]))])
    A_fd = _central(lambda z: model.rhs(0.0, z, p), x, h)
    np.testing.assert_allclose(lin.A, A_fd, rtol=1e-5, atol=1e-6 * np.abs(lin.A).max())
    iy = [model.output_names.index(k) for k in ("u", "mesh_force")]
    C_fd = _central(lambda z: model.out(0.0, z, p)[iy], x, h)
    np.testing.assert_allclose(lin.C[2:], C_fd, rtol=1e-5, atol=1e-6 * np.abs(lin.C).max())
    # B: the torques enter additively, so central differences in T_1, T_m0 are exact
    ix = [model.param_names.index(k) for k in ("T_1", "T_m0")]

    def rhs_of_torques(tq: np.ndarray) -> np.ndarray:
        q = p.copy()
        q[ix] = tq
        return model.rhs(0.0, x, q)

    B_fd = _central(rhs_of_torques, p[ix], np.array([1.0, 1.0]))
    np.testing.assert_allclose(lin.B, B_fd, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(lin.D, 0.0)


@pytest.mark.parametrize("name", models())
def test_input_columns_are_additive_unit_torques(name, table1):
    """B's columns equal ∂ẋ/∂T at any state (the torques enter additively): check it at a
    second, seeded random state in contact, and against the structure e_k / M_kk."""
    model = _model(name)
    lin = linear.linearize(model, table1)
    n = len(model.coordinates)
    rng = np.random.default_rng(5)
    x2 = lin.x_op + np.concatenate([1e-4 * rng.standard_normal(n), rng.standard_normal(n)])
    ix = [model.param_names.index(k) for k in ("T_1", "T_m0")]
    np.testing.assert_allclose(model.jac_p(0.0, x2, lin.p)[:, ix], lin.B, rtol=1e-12, atol=0)
    i1, i4 = model.state_names.index("theta1_dot"), model.state_names.index("theta4_dot")
    nz = [np.flatnonzero(lin.B[:, j]).tolist() for j in range(2)]
    assert nz == [[i1], [i4]]
    if lin.mass_matrix is not None:
        M = lin.mass_matrix
        assert lin.B[i1, 0] == pytest.approx(1.0 / M[0, 0], rel=1e-12)
        assert lin.B[i4, 1] == pytest.approx(1.0 / M[3, 3], rel=1e-12)


def test_output_rows_and_statespace(table1):
    model = _model("gear4")
    lin = linear.linearize(model, table1)
    assert lin.output_names == ("theta1_dot", "theta4_dot", "u", "mesh_force")
    assert lin.input_names == ("T_t", "T_m")
    i1 = model.state_names.index("theta1_dot")
    np.testing.assert_array_equal(lin.C[0], np.eye(model.nx)[i1])
    p = table1
    b = p["beta"]
    # u = r2 (cos β + sin β) θ2 + r3 (cos β − sin β) θ3 with x = r θ substituted
    np.testing.assert_allclose(lin.C[2, :4], [0, p["r2"] * (np.cos(b) + np.sin(b)),
                                              p["r3"] * (np.cos(b) - np.sin(b)), 0], rtol=1e-12)
    ss = lin.to_statespace()
    np.testing.assert_array_equal(ss.A, lin.A)
    np.testing.assert_array_equal(ss.B, lin.B)
    d = json.loads(json.dumps(lin.to_dict()))
    assert np.array(d["A"]).shape == (8, 8)


def test_mass_matrix_from_kinetic_energy(table1):
    p = table1
    lin4 = linear.linearize(_model("gear4"), p)
    np.testing.assert_allclose(lin4.mass_matrix, np.diag(
        [p["I1"], p["I2"] + p["m2"] * p["r2"] ** 2, p["I3"] + p["m3"] * p["r3"] ** 2, p["I4"]]),
        rtol=1e-12, atol=1e-15)
    lin6 = linear.linearize(_model("gear6"), p)
    np.testing.assert_allclose(lin6.mass_matrix, np.diag(
        [p["I1"], p["I2"], p["I3"], p["I4"], p["m2"], p["m3"]]), rtol=1e-12, atol=1e-15)


def test_casadi_backend_agrees(table1):
    c = linear.linearize(gearsym.load_model("gear6", backend="c"), table1)
    k = linear.linearize(gearsym.load_model("gear6", backend="casadi"), table1)
    np.testing.assert_allclose(k.A, c.A, rtol=1e-10, atol=1e-10 * np.abs(c.A).max())
    np.testing.assert_allclose(k.x_op, c.x_op, rtol=1e-9, atol=1e-12 * c.x_op[6])


# --- command line -------------------------------------------------------------------------------
def _cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "gearsym", *args], capture_output=True,
                          text=True, timeout=120, check=False)


def test_cli_linearize_json_and_text():
    proc = _cli("linearize", "--model", "gear6", "--json")
    assert proc.returncode == 0, proc.stderr
    d = json.loads(proc.stdout)
    assert np.array(d["A"]).shape == (12, 12)
    assert d["operating_point"]["kind"] == "steady rotation"
    proc = _cli("linearize", "--model", "gear4", "--params", "table2")
    assert proc.returncode == 0 and "static equilibrium" in proc.stdout and "B:" in proc.stdout


def test_cli_no_contact_is_one_line_error():
    proc = _cli("linearize", "--set", "T_1=0", "--set", "T_m0=0")
    assert proc.returncode == 2 and proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gearsym: error: ")
    assert "no operating point" in lines[0]


def test_errors_are_gearsym_errors(table1):
    model = _model("gear4")
    with pytest.raises(GearsymError):
        linear.linearize(model, table1, outputs=("nonsense",))
    with pytest.raises(GearsymError):
        linear.linearize(model, table1, inputs=("T_x",))
