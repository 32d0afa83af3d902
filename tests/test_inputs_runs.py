"""Runs driven by input sources against independent references.

* the built-in sinusoids sampled and fed back as a table reproduce the built-in run to the
  interpolation error, which falls at the interpolation's order (zoh 1, linear 2, cubic 4);
* a random piecewise-linear generator torque: gearsym's RK4 against SciPy's DOP853 at tight
  tolerance on the model's own ``rhs_in`` with the input added by hand, segment by segment;
* the PI controller regulates gear6's generator speed after a step in turbine torque; the C
  controllers equal the Python references of gearsym.inputs.controllers sample by sample;
* sources and records: coverage errors, the recorded signals, save/load and replay.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import gearsym
from gearsym.errors import InputError
from gearsym.inputs import from_samples
from gearsym.inputs.controllers import make_controller

DT = 2e-4


@pytest.fixture(scope="module")
def gear4(load_c):
    return load_c("gear4")


def _tm_builtin(params, t):
    return params["T_m0"] + params["T_j"] * np.sin(params["w_j"] * t)


def test_builtin_signals_fed_back_converge_at_the_interpolation_order(gear4, table1):
    t_end = 1.0
    ref = gearsym.simulate(gear4, table1, t_end=t_end, dt=DT, every=50)
    orders = {"zoh": 1, "linear": 2, "cubic": 4}
    for kind, order in orders.items():
        errs = []
        for h in (0.02, 0.01):
            ts = np.arange(0.0, t_end + h / 2, h)
            tab = from_samples(ts, _tm_builtin(table1, ts), kind, name="T_m")
            run = gearsym.simulate(gear4, table1, t_end=t_end, dt=DT, every=50,
                                   inputs={"T_m": tab})
            errs.append(np.abs(run.x - ref.x).max())
            # the run saw the table at its samples
            np.testing.assert_array_equal(run.signal("T_m"), tab(run.t))
        rate = np.log2(errs[0] / errs[1])
        assert abs(rate - order) < 0.5, (kind, errs, rate)


def test_builtin_sources_equal_the_builtin_run_bit_for_bit(load_c, model_name, table1):
    m = load_c(model_name)
    a = gearsym.simulate(m, table1, t_end=0.5, dt=1e-3, every=5)
    src = m.backend
    from gearsym.backend import Sources

    x = np.zeros(m.nx)
    out = np.empty((a.x.shape[0], m.nx))
    src.rk4_in(0.0, 1e-3, 500, 5, x, m.pack(table1),
               Sources(np.zeros(3 * (m.nw + 1), dtype=np.int64), np.zeros(1)), out, None)
    assert np.array_equal(out, a.x)


def test_piecewise_linear_torque_against_dop853_on_rhs_in(gear4, table1):
    rng = np.random.default_rng(7)
    t_end = 1.0
    bp = np.concatenate([[0.0], np.sort(rng.choice(np.arange(1, 50) * 0.02, 8,
                                                   replace=False)), [t_end]])
    tab = from_samples(bp, rng.uniform(2.0, 8.0, len(bp)), "linear", name="T_m")
    dt = 1e-4
    run = gearsym.simulate(gear4, table1, t_end=t_end, dt=dt, every=100, inputs={"T_m": tab})
    p = gear4.pack(table1)

    def f(t, x):
        w = gear4.inputs_builtin(t, x, p)
        w[1] = tab(min(max(t, bp[0]), bp[-1]))
        return gear4.rhs_in(t, x, w, p)

    x = np.zeros(gear4.nx)
    xs = {}
    for a, b in zip(bp[:-1], bp[1:], strict=True):  # never step over a kink
        te = run.t[(run.t >= a) & (run.t <= b)]
        sol = solve_ivp(f, (a, b), x, method="DOP853", rtol=1e-12, atol=1e-12,
                        t_eval=te if len(te) else None, dense_output=False)
        for ti, xi in zip(sol.t, sol.y.T, strict=True):
            xs[round(ti / dt)] = xi
        x = solve_ivp(f, (a, b), x, method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    ref = np.array([xs[round(ti / dt)] for ti in run.t])
    scale = np.abs(ref).max(axis=0) + 1e-12
    err = (np.abs(run.x - ref) / scale).max()
    assert err < 1e-6, err
    # the same input by the built-in source differs by far more (the test can fail)
    base = gearsym.simulate(gear4, table1, t_end=t_end, dt=dt, every=100)
    assert (np.abs(base.x - ref) / scale).max() > 1e3 * err


PI = {"type": "pi", "dt": 0.005, "kp": 40.0, "ki": 400.0, "T_min": 0.0, "T_max": 400.0}


def test_pi_regulates_gear6_generator_speed_after_a_turbine_torque_step(load_c, table1):
    m = load_c("gear6")
    t_end = 8.0
    # turbine torque: 50 N m, stepping to 80 N m at t = 3 s
    tt = from_samples([0.0, 3.0, t_end], [50.0, 80.0, 80.0], "zoh", name="T_t")
    omega_ref = 40.0
    ctl = make_controller({**PI, "omega_ref": omega_ref, "T_init": 10.0})
    run = gearsym.simulate(m, table1, t_end=t_end, dt=1e-4, every=50, inputs={"T_t": tt},
                           controller=ctl)
    wg = -run.signal("theta4_dot")
    late = run.t > t_end - 0.5
    before = (run.t > 2.5) & (run.t < 3.0)
    assert abs(wg[late].mean() - omega_ref) < 0.02 * omega_ref
    assert abs(wg[before].mean() - omega_ref) < 0.02 * omega_ref
    # the torque the controller settles at balances the new turbine torque through the gears
    assert run.signal("T_m")[late].mean() > run.signal("T_m")[before].mean()
    # without the controller (the built-in generator torque) the speed runs away
    free = gearsym.simulate(m, table1, t_end=t_end, dt=1e-4, every=50, inputs={"T_t": tt})
    assert abs(-free.signal("theta4_dot")[late].mean() - omega_ref) > 0.2 * omega_ref


def _rolling(m, params, omega_g: float) -> np.ndarray:
    """A rigid rotation with generator speed omega_g = -theta4_dot (gear ratio r3/r2)."""
    x = np.zeros(m.nx)
    nq = m.nx // 2
    om1 = omega_g * params["r2"] / params["r3"]
    for c, v in (("theta1", om1), ("theta2", om1), ("theta3", -omega_g), ("theta4", -omega_g)):
        x[nq + m.coordinates.index(c)] = v
    return x


SPECS = [
    {"type": "kw2", "dt": 0.003, "k": 0.02, "T_max": 30.0},
    {**PI, "omega_ref": 30.0, "T_min": -50.0},
    {**PI, "omega_ref": 30.0, "T_min": -50.0, "anti_windup": "back-calculation"},
    {**PI, "omega_ref": 30.0, "T_min": -50.0, "type": "pi+damper", "f_d": 20.0,
     "zeta_d": 0.3, "K_d": 2.0},
]


@pytest.mark.parametrize("method", ["rk4", "rk4-events"])
@pytest.mark.parametrize("spec", SPECS, ids=["kw2", "pi", "pi-back-calculation", "pi+damper"])
def test_c_controllers_equal_the_python_references_sample_by_sample(load_c, table1, spec,
                                                                   method):
    # in the loop with sources and in the event RK4 with sources alike (there the mesh
    # separates and impacts hundreds of times in the run)
    m = load_c("gear6")
    dt = 1e-4
    ctl = make_controller(spec)
    per = round(ctl.dt / dt)
    run = gearsym.simulate(m, table1, t_end=1.5, dt=dt, every=per, controller=ctl,
                           x0=_rolling(m, table1, 28.0), method=method)
    assert run.method == method and (method == "rk4" or run.stats["n_events"] > 100)
    ref = make_controller(spec)  # a fresh reference fed the states the C loop sampled
    i4 = m.state_names.index("theta4_dot")
    cmds = [ref(t, {"theta4_dot": x[i4]})["T_m"] for t, x in zip(run.t, run.x, strict=True)]
    assert np.array_equal(run.signal("T_m"), np.array(cmds))
    assert len(set(cmds)) > 10  # the controller did act


def test_python_callable_controller_matches_the_builtin_one(load_c, table1):
    m = load_c("gear6")
    spec = {**PI, "omega_ref": 30.0, "T_min": -50.0}
    kw = dict(t_end=1.0, dt=1e-4, every=50, x0=_rolling(m, table1, 28.0))
    a = gearsym.simulate(m, table1, controller=make_controller(spec), **kw)
    py = make_controller(spec)
    b = gearsym.simulate(m, table1, controller=lambda t, y: py(t, y),
                         control_interval=spec["dt"], **kw)
    assert len(set(a.signal("T_m").tolist())) > 10  # the controller acts
    scale = np.abs(a.x).max(axis=0) + 1e-12
    assert (np.abs(a.x - b.x) / scale).max() < 1e-9
    # the paths differ by rounding only (chunk start times, phasor resynchronisation), which
    # the commands carry as kp times the speed difference (plus its integral): bound that
    i4 = m.state_names.index("theta4_dot")
    np.testing.assert_allclose(a.signal("T_m"), b.signal("T_m"), rtol=0,
                               atol=10 * spec["kp"] * 1e-9 * scale[i4])


def test_sources_are_checked(gear4, table1):
    short = from_samples([0.0, 0.5], [5.0, 5.0], "linear", name="short")
    with pytest.raises(InputError, match="covers"):
        gearsym.simulate(gear4, table1, t_end=1.0, dt=1e-3, inputs={"T_m": short})
    with pytest.raises(InputError, match="unknown input"):
        gearsym.simulate(gear4, table1, t_end=1.0, dt=1e-3, inputs={"v_wind": 3.0})
    with pytest.raises(InputError, match="control_interval"):
        gearsym.simulate(gear4, table1, t_end=1.0, dt=1e-3, controller=lambda t, y: {})
    with pytest.raises(InputError, match="rk4"):
        gearsym.simulate(gear4, table1, t_end=1.0, dt=1e-3, inputs={"T_m": 5.0},
                         method="dop853")


def test_a_driven_run_records_saves_and_replays(gear4, table1, tmp_path):
    ts = np.linspace(0.0, 1.0, 21)
    tab = from_samples(ts, 40.0 + 5.0 * ts, "cubic", name="T_t")
    run = gearsym.simulate(gear4, table1, t_end=1.0, dt=1e-3, every=10, inputs={"T_t": tab},
                           controller={**PI, "omega_ref": 30.0})
    rec = run.stats["inputs"]
    assert rec["T_t"]["sha256"] == tab.digest() and rec["T_m"]["source"] == "controller"
    np.testing.assert_array_equal(run.signal("T_t"), tab(run.t))
    back = gearsym.load_run(run.save(tmp_path / "r.npz"))
    np.testing.assert_array_equal(back.signal("T_m"), run.signal("T_m"))
    again = gearsym.replay(back)
    assert np.array_equal(again.x, run.x)


def test_the_casadi_loop_keeps_the_same_rules(load_c, table1):
    m = load_c("gear6")
    ca_model = gearsym.load_model("gear6", backend="casadi")
    ts = np.linspace(0.0, 0.3, 7)
    tab = from_samples(ts, 50.0 + 20.0 * ts, "cubic", name="T_t")
    spec = {**PI, "omega_ref": 30.0, "T_min": -50.0}
    kw = dict(t_end=0.3, dt=1e-3, every=5, inputs={"T_t": tab}, x0=_rolling(m, table1, 28.0))
    a = gearsym.simulate(m, table1, controller=make_controller(spec), **kw)
    b = gearsym.simulate(ca_model, table1, controller=make_controller(spec), **kw)
    scale = np.abs(a.x).max(axis=0) + 1e-12
    assert (np.abs(a.x - b.x) / scale).max() < 1e-10
    np.testing.assert_allclose(a.w, b.w, rtol=1e-10)


def test_an_ensemble_with_inputs_per_member_equals_its_single_runs(gear4, table1):
    tabs = [from_samples([0.0, 0.2], [v, v + 1.0], "linear", name="T_m") for v in (3.0, 6.0)]
    ens = gearsym.simulate_ensemble(gear4, [table1, table1], t_end=0.2, dt=1e-3, every=10,
                                    inputs=[{"T_m": tb} for tb in tabs])
    for i, tb in enumerate(tabs):
        one = gearsym.simulate(gear4, table1, t_end=0.2, dt=1e-3, every=10, inputs={"T_m": tb})
        assert np.array_equal(ens.x[i], one.x)
        np.testing.assert_array_equal(ens.member(i).signal("T_m"), one.signal("T_m"))
    assert not np.array_equal(ens.x[0], ens.x[1])


def test_wind_speed_input_of_the_aerodynamic_turbine(table1):
    m = gearsym.load_model("gear4", options={"turbine": "aero"}, backend="c")
    assert m.input_names == ("v_wind", "T_m")
    ps = table1.replace(v_wind=8.0) if hasattr(table1, "replace") else table1
    x0 = np.zeros(m.nx)
    x0[m.nx // 2] = 1.0
    kw = dict(t_end=0.5, dt=1e-3, every=10, x0=x0)
    base = gearsym.simulate(m, ps, **kw)
    # the parameter's value as a constant source: the built-in run, bit for bit
    same = gearsym.simulate(m, ps, inputs={"v_wind": float(ps["v_wind"])}, **kw)
    assert np.array_equal(same.x, base.x)
    # a gust changes the run, and the run records it
    gust = from_samples([0.0, 0.2, 0.5], [8.0, 14.0, 14.0], "linear", name="v_wind")
    run = gearsym.simulate(m, ps, inputs={"v_wind": gust}, **kw)
    np.testing.assert_array_equal(run.signal("v_wind"), gust(run.t))
    assert np.abs(run.x - base.x).max() > 1e-6


def test_an_ensemble_with_a_builtin_controller_runs_its_members_in_one_call(load_c, table1):
    m = load_c("gear6")
    spec = {**PI, "omega_ref": 30.0, "T_min": -50.0}
    tabs = [from_samples([0.0, 0.3], [v, v], "zoh", name="T_t") for v in (40.0, 60.0, 80.0)]
    x0 = _rolling(m, table1, 28.0)
    ens = gearsym.simulate_ensemble(m, [table1] * 3, t_end=0.3, dt=1e-3, every=7, x0=x0,
                                    inputs=[{"T_t": tb} for tb in tabs],
                                    controller=make_controller(spec), n_threads=2)
    assert ens.stats["n_threads"] == 2 and (ens.status == 300).all()
    for i, tb in enumerate(tabs):
        one = gearsym.simulate(m, table1, t_end=0.3, dt=1e-3, every=7, x0=x0,
                               inputs={"T_t": tb}, controller=make_controller(spec))
        assert np.array_equal(ens.x[i], one.x)
        assert np.array_equal(ens.w[i], one.w)
