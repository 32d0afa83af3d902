"""The event-located RK4 keeps its order where the mesh force switches, and costs nothing where
it does not.

The reference is independent of the C event code: SciPy's DOP853 on the model's own ``rhs``
(the branch taken from the state), stopped at every crossing of u = ±sigma that leaves the
current side (the mesh deflection typed here from eq. (7)) and restarted from the crossing.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import gearsym
from gearsym.simulation import simulate

T_END = 20.0
MARKS = (1.0, 2.0, 5.0, 10.0, 20.0)
DTS = (0.01, 0.005, 0.0025, 0.00125)


@pytest.fixture(scope="module")
def model():
    return gearsym.load_model("gear4")


def rattling(table1, **kw):
    # a soft mesh and no mean torque: from rest the teeth cross the backlash both ways
    case = {"K_m0": 1.0, "K_0": 0.2, "sigma": 0.05, "C_m": 0.01, "T_1": 0.0, "T_m0": 0.0}
    return table1.replace(**(case | kw))


def mesh_u(p, t, y):
    """eq. (7) with the no-slip constraint, minus e(t) (gear4's states)."""
    c, s = np.cos(p["beta"]), np.sin(p["beta"])
    return (p["r2"] * (c + s) * y[1] + p["r3"] * (c - s) * y[2]
            - p["e_0"] * np.sin(2 * np.pi * p["f_e"] * t))


def reference(model, p, rtol=1e-13):
    """DOP853 restarted at every contact event: (states at MARKS, number of crossings)."""
    pv = model.pack(p)
    sig = p["sigma"]
    # the boundaries that leave each side (level, direction of u, side entered)
    exits = {1: [(sig, -1, 0)], -1: [(-sig, 1, 0)], 0: [(sig, 1, 1), (-sig, -1, -1)]}

    def event(level, direction):
        def g(t, y):
            return mesh_u(p, t, y) - level
        g.terminal, g.direction = True, direction
        return g

    t, y, side, n_events, out = 0.0, np.zeros(model.nx), 0, 0, {}
    while True:
        r = solve_ivp(lambda t, y: model.rhs(t, y, pv), (t, T_END), y, method="DOP853",
                      rtol=rtol, atol=1e-15, dense_output=True,
                      events=[event(c, d) for c, d, _ in exits[side]])
        for tm in MARKS:
            if t <= tm <= r.t[-1] and tm not in out:
                out[tm] = r.sol(tm)
        if r.status != 1:
            assert r.success, r.message
            break
        k = next(i for i, te in enumerate(r.t_events) if len(te))
        t, y, side = float(r.t_events[k][0]), r.y_events[k][0], exits[side][k][2]
        n_events += 1
    return np.array([out[tm] for tm in MARKS]), n_events


def errors(model, p, ref, n_ref):
    rng = np.ptp(ref, axis=0)
    errs = []
    for dt in DTS:
        r = simulate(model, p, t_end=T_END, dt=dt, every=1, method="rk4-events")
        assert r.stats["n_events"] == n_ref  # each crossing of the reference located once
        idx = [int(round(tm / dt)) for tm in MARKS]
        errs.append(float(np.max(np.abs(r.x[idx] - ref) / rng)))
    return np.array(errs)


@pytest.mark.parametrize("c_m", [0.01, 0.0], ids=["gated-damping", "no-mesh-damping"])
def test_event_rk4_is_fourth_order_on_a_rattling_mesh(model, table1, c_m):
    # with the gated damping the mesh force jumps by C_m du/dt at every impact and separation;
    # integrated on one side at a time and landed on each crossing, that costs no order
    p = rattling(table1, C_m=c_m)
    ref, n_ref = reference(model, p)
    assert n_ref >= 10  # impacts and separations on both flanks
    errs = errors(model, p, ref, n_ref)
    ratios = errs[:-1] / errs[1:]
    assert np.all(np.abs(ratios - 16) <= 4), (errs, ratios)
    assert errs[-1] < 1e-10, errs


def test_without_backlash_event_rk4_is_plain_rk4(model, table1):
    # sigma = 0: f(u) = u and the gate 1 on both sides, no gap; nothing switches, so nothing
    # is located and the run is the plain one, bit for bit
    p = rattling(table1, sigma=0.0)
    plain = simulate(model, p, t_end=5.0, dt=1e-3, every=1)
    ev = simulate(model, p, t_end=5.0, dt=1e-3, every=1, method="rk4-events")
    assert ev.stats["n_events"] == 0
    assert np.array_equal(ev.x, plain.x)
    assert np.any(np.diff(np.sign(ev.signal("u"))) != 0)  # u does cross zero


def test_a_smooth_backlash_has_no_events(table1):
    m = gearsym.load_model("gear4_smooth")
    p = m.as_params(rattling(table1))
    plain = simulate(m, p, t_end=2.0, dt=1e-3, every=1)
    ev = simulate(m, p, t_end=2.0, dt=1e-3, every=1, method="rk4-events")
    assert ev.stats["n_events"] == 0
    assert np.array_equal(ev.x, plain.x)


def test_one_sided_rhs_is_the_model_rhs_on_each_side(model_name, table1):
    # rhs_side(side) equals the model's rhs wherever the state is on that side and differs from
    # it (another branch) where it is not; with the smooth backlash every side is the rhs
    from gearsym import _manifest
    from gearsym.backend.c import ptr

    m = gearsym.load_model(model_name)
    info = _manifest.manifest()["variants"][model_name]
    smooth = info["options"].get("backlash") == "smooth"
    p = m.as_params(rattling(table1, sigma=0.5))
    pv = m.pack(p)
    iu = m.output_names.index("u")
    pp = np.zeros(max(info["n_prepared"], 1))
    ph = np.zeros(max(2 * info["n_phasors"], 1))
    e = np.zeros(max(info["n_excitation"], 1))
    m.cfunc("prepare")(ptr(pv), ptr(pp))
    rng = np.random.default_rng(3)
    seen = set()
    for _ in range(60):
        x, t = rng.normal(size=m.nx), float(rng.uniform(0, 5))
        u = m.out(t, x, pv)[iu]
        side = 1 if u > p["sigma"] else (-1 if u < -p["sigma"] else 0)
        seen.add(side)
        m.cfunc("phasors")(t, ptr(pp), ptr(ph))
        m.cfunc("excite")(t, ptr(ph), ptr(pp), ptr(e))
        for s in (1, 0, -1):
            out = np.zeros(m.nx)
            m.cfunc("rhs_side")(ptr(x), ptr(pp), ptr(e), s, ptr(out))
            same = np.allclose(out, m.rhs(t, x, pv), rtol=1e-13, atol=1e-13)
            assert same == (smooth or s == side), (s, side, u)
    assert seen == {1, 0, -1}
