"""Zero-order-hold inputs with their breakpoints on the step grid keep RK4's order.

Every stage of a step ``[t, t + h]`` evaluates a table on the piece of the step's middle, so a
step ending on a breakpoint does not see the next interval (rounding of the step times
included: the knots ``0.1 k`` are not all on the computed grid ``n dt`` to the bit). The
reference is independent of the loops: SciPy's DOP853 at tight tolerance on the model's own
``rhs_in`` with the held value typed in, restarted at every breakpoint.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import gearsym
from gearsym.inputs import from_samples

T_END = 4.0
DTS = (0.01, 0.005, 0.0025, 0.00125)


def smooth_case(params):
    """A soft mesh without backlash or mesh damping: nothing switches in the model itself."""
    return params.replace(K_m0=1.0, K_0=0.2, sigma=0.0, C_m=0.0, T_1=0.0, T_m0=0.0)


def held(name, lo, hi, spacing=0.1, seed=3):
    knots = np.arange(round(T_END / spacing) + 1) * spacing
    vals = np.random.default_rng(seed).uniform(lo, hi, len(knots))
    return from_samples(knots, vals, "zoh", name=name), knots, vals


def dop853_held(model, p, name, knots, vals, x0):
    """The state at T_END under the held input, DOP853 restarted at every breakpoint."""
    i = model.input_names.index(name)

    def f(t, x, v):
        w = model.inputs_builtin(t, x, p)
        w[i] = v
        return model.rhs_in(t, x, w, p)

    x = np.array(x0, dtype=float)
    for a, b, v in zip(knots[:-1], knots[1:], vals[:-1], strict=True):
        x = solve_ivp(f, (a, b), x, method="DOP853", rtol=1e-13, atol=1e-15, args=(v,)).y[:, -1]
    return x


def order_errors(model, params, name, tab, ref, x0=None):
    scale = np.abs(ref) + 1e-3
    errs = []
    for dt in DTS:
        run = gearsym.simulate(model, params, t_end=T_END, dt=dt, every=round(T_END / dt),
                               inputs={name: tab}, x0=x0)
        errs.append(float(np.max(np.abs(run.x[-1] - ref) / scale)))
    return np.array(errs)


def test_zoh_generator_torque_on_the_step_grid_is_fourth_order(load_c, table1):
    m = load_c("gear4")
    ps = smooth_case(table1)
    tab, knots, vals = held("T_m", -0.5, 0.5)
    # some knots are an ulp off the computed step grid: the rule must not depend on that
    assert any(np.round(k / DTS[0]) * DTS[0] != k for k in knots)
    ref = dop853_held(m, m.pack(ps), "T_m", knots, vals, np.zeros(m.nx))
    errs = order_errors(m, ps, "T_m", tab, ref)
    ratios = errs[:-1] / errs[1:]
    assert np.all(np.abs(ratios - 16) <= 4), (errs, ratios)
    assert errs[-1] < 1e-10, errs
    # the input acted: the built-in generator torque ends far from the reference
    base = gearsym.simulate(m, ps, t_end=T_END, dt=DTS[-1], every=round(T_END / DTS[-1]))
    assert np.max(np.abs(base.x[-1] - ref) / (np.abs(ref) + 1e-3)) > 1e3 * errs[0]


def test_c_equals_the_casadi_loop_on_a_zoh_run(load_c, table1):
    m = load_c("gear4")
    ca_model = gearsym.load_model("gear4", backend="casadi")
    ps = smooth_case(table1)
    tab, _, _ = held("T_m", -0.5, 0.5)
    kw = dict(t_end=0.5, dt=0.01, every=5, inputs={"T_m": tab})
    a = gearsym.simulate(m, ps, **kw)
    b = gearsym.simulate(ca_model, ps, **kw)
    scale = np.abs(a.x).max(axis=0) + 1e-12
    assert (np.abs(a.x - b.x) / scale).max() < 1e-12
    np.testing.assert_allclose(a.w, b.w, rtol=1e-12)  # T_t built in: its sine to rounding
    # the records of the table: the table at the sample times, in both loops
    np.testing.assert_array_equal(a.signal("T_m"), tab(a.t))
    np.testing.assert_array_equal(b.signal("T_m"), tab(b.t))


@pytest.mark.parametrize("kind", ["linear", "cubic"])
def test_continuous_tables_are_unchanged_up_to_rounding(kind):
    # the piece of the step's middle or the interval of each stage time: the same value
    # except at a breakpoint, where two pieces that join give it to rounding
    t = np.linspace(0.0, 1.0, 11)
    tab = from_samples(t, np.sin(3.0 * t) + t, kind)
    ts = np.concatenate([t, t[1:-1] - 1e-17, t[1:] - 0.01, t[:-1] + 0.01])
    a = tab(ts)
    b = tab(ts, piece_of=np.clip(ts - 0.005, 0.0, 1.0))
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-14)
