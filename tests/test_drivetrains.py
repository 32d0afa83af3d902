"""Drivetrains described as data: the description format, and the physics of the models it
makes, each checked against an independent result (closed forms, Willis's equation, Lin and
Parker's modal structure, energy conservation)."""

from __future__ import annotations

import math
import subprocess
import sys
import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from conftest import rigid_body_speeds

import gearsym
from gearsym.errors import ModelError

ROOT = Path(__file__).resolve().parents[1]
TWO_STAGE = ROOT / "examples" / "drivetrains" / "two-stage.toml"


def two_stage_data() -> dict:
    return tomllib.loads(TWO_STAGE.read_text())


# ---------------------------------------------------------------------------------------------
# the description: one message for every problem
# ---------------------------------------------------------------------------------------------
def test_a_description_with_many_mistakes_is_refused_once_with_every_problem():
    data = two_stage_data()
    data["bodies"]["rotor"]["inertai"] = 5.0                       # misspelt key
    del data["bodies"]["pinion1"]["inertia"]                         # missing value
    data["shafts"]["low_speed"]["stiffness"] = "1.6e8 N/m"           # wrong unit
    data["meshes"]["stage2"]["gears"] = ["wheel2", "pinon2"]         # no such body
    data["sources"]["second_rotor"] = {"kind": "turbine", "body": "rotor", "mean": 1.0}
    with pytest.raises(ModelError) as err:
        gearsym.load_model(data)
    msg = str(err.value)
    assert "\n" not in msg
    for part in ("unknown key 'inertai' (did you mean 'inertia'?)",
                 "missing 'inertia'", "unit 'N/m' is not a unit of N m/rad",
                 "no body 'pinon2' (did you mean 'pinion2'", "one turbine source, not 2"):
        assert part in msg, (part, msg)


def test_a_disconnected_body_is_an_impossible_topology():
    data = two_stage_data()
    data["bodies"]["spare"] = {"inertia": 1.0}
    with pytest.raises(ModelError, match="not connected to the rotor 'rotor'.*spare"):
        gearsym.load_model(data)


def test_an_internal_gear_smaller_than_its_pinion_is_refused():
    data = two_stage_data()
    data["meshes"]["stage2"]["kind"] = "internal"
    with pytest.raises(ModelError, match="internal gear has more teeth than its pinion"):
        gearsym.load_model(data)


def test_units_are_converted_to_si():
    model = gearsym.load_model(TWO_STAGE)
    p = model.default_params()
    assert p["rotor_inertia"] == 5.0e5
    assert p["stage1_module"] == pytest.approx(8.25e-3, rel=1e-15)
    assert p["stage1_helix_angle"] == pytest.approx(math.radians(14.0), rel=1e-15)
    assert p["stage1_backlash"] == pytest.approx(100e-6, rel=1e-15)
    assert p["low_speed_stiffness"] == 1.6e8


def test_a_frequency_in_hz_is_turns_per_second():
    """Hz is 2 pi rad/s: a ripple's angular frequency (rad/s) written in Hz, and a gust's
    frequency (Hz) written in rad/s or rpm, each land in their quantity's own unit."""
    from gearsym.derivation.drivetrain.quantity import ProblemList, Spec, read_quantity

    problems = ProblemList()
    angular, cyclic = Spec("rad/s", "angular frequency"), Spec("Hz", "frequency")
    assert read_quantity("20 Hz", angular, "w", "w", problems).value == pytest.approx(
        40 * math.pi, rel=1e-15)
    assert read_quantity("20 Hz", cyclic, "f", "f", problems).value == pytest.approx(20.0)
    assert read_quantity("40 rad/s", cyclic, "f", "f", problems).value == pytest.approx(
        20 / math.pi, rel=1e-15)
    assert read_quantity("60 rpm", cyclic, "f", "f", problems).value == pytest.approx(1.0)
    assert read_quantity("3 kHz", cyclic, "f", "f", problems).value == pytest.approx(3e3)
    assert not problems

def test_the_cli_refuses_a_bad_description_in_one_line(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(TWO_STAGE.read_text().replace("[bodies.rotor]", "[bodys.rotor]"))
    r = subprocess.run([sys.executable, "-m", "gearsym", "modes", "--model", str(bad)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gearsym: error:")
    assert "unknown table [bodys] (did you mean 'bodies'?)" in lines[0]


def test_a_description_as_a_mapping_equals_its_file():
    a = gearsym.load_model(TWO_STAGE)
    b = gearsym.load_model(two_stage_data())
    x = np.random.default_rng(0).normal(size=a.nx) * 1e-4
    p = a.pack(a.default_params())
    assert np.array_equal(a.rhs(0.3, x, p), b.rhs(0.3, x, p))


def test_a_copy_of_a_description_elsewhere_reports_its_own_source(tmp_path, monkeypatch):
    # the derivation is cached by content: a second copy must not report the first's path
    first = gearsym.load_model(TWO_STAGE)
    copy = tmp_path / "copy.toml"
    copy.write_text(TWO_STAGE.read_text())
    monkeypatch.chdir(tmp_path)
    second = gearsym.load_model("copy.toml")
    assert first.drivetrain["source"] == str(TWO_STAGE)
    assert second.drivetrain["source"] == "copy.toml"
    assert gearsym.load_model(TWO_STAGE).drivetrain["source"] == str(TWO_STAGE)


# ---------------------------------------------------------------------------------------------
# kinematics: Willis's equation and the stage ratios from the tooth counts
# ---------------------------------------------------------------------------------------------
def test_the_three_stage_gearbox_turns_at_the_ratios_of_its_tooth_counts():
    model = gearsym.load_model("grc750")
    p = model.default_params()
    w = rigid_body_speeds(model)
    zs, zp, zr = p["planetary_teeth_sun"], p["planetary_teeth_planet"], p["planetary_teeth_ring"]
    # Willis: (w_s - w_c)/(w_r - w_c) = -z_r/z_s with the ring held (w_r = 0)
    assert (w["sun"] - w["carrier"]) / (0.0 - w["carrier"]) == pytest.approx(-zr / zs, rel=1e-9)
    # the planets: (w_p - w_c) z_p = -(w_s - w_c) z_s
    for k in (1, 2, 3):
        assert (w[f"planetary_planet{k}"] - w["carrier"]) * zp == pytest.approx(
            -(w["sun"] - w["carrier"]) * zs, rel=1e-9)
    # the parallel stages: external meshes, opposite senses, ratio of the tooth counts
    assert w["pinion_int"] / w["wheel_int"] == pytest.approx(-82 / 23, rel=1e-9)
    assert w["pinion_hs"] / w["wheel_hs"] == pytest.approx(-88 / 22, rel=1e-9)
    overall = (1 + zr / zs) * (82 / 23) * (88 / 22)
    assert abs(w["generator"]) == pytest.approx(overall, rel=1e-9)
    assert overall == pytest.approx(81.49, abs=0.005)  # the GRC's published ratio
    # the derivation's own account of the ratios agrees
    ratios = model.drivetrain["ratios"]
    assert ratios["generator"] == pytest.approx(w["generator"], rel=1e-9)


@pytest.mark.parametrize("angles", [None, [0.0, 100.0, 230.0]])
def test_a_planetary_stage_turns_by_willis_equation_of_its_tooth_counts(angles):
    """The planetary stage alone (ring held), its kinematics from the description's rigid
    meshes and shafts (no equations of motion): Willis's equation (w_s - w_c)/(w_r - w_c) =
    -z_r/z_s and every planet's (w_p - w_c) z_p = -(w_s - w_c) z_s, for the shipped tooth
    counts and for others given as values, the planets equally spaced or not; a ring that
    does not fit its sun and planets, and a held sun, are refused."""
    from gearsym.derivation.drivetrain import DescriptionError, parse
    from gearsym.derivation.drivetrain.assemble import speed_ratios

    data = _planetary(3, transverse=False)
    if angles is not None:
        data["planetary"]["stage"]["angles"] = angles
    desc = parse(data, "planetary3")
    assert [b for b in desc.all_bodies() if "planet" in b] == [f"stage_planet{k}"
                                                              for k in (1, 2, 3)]
    deg = "0, 120, 240" if angles is None else "0, 100, 230"
    assert f"stage: planetary stage, sun sun, carrier carrier, ring ring, 3 planets at {deg} " \
        "deg" in desc.topology()
    for zs, zp, zr, values in ((21, 39, 99, None),
                               (17, 40, 97, {"stage_teeth_sun": 17.0, "stage_teeth_planet": 40.0,
                                             "stage_teeth_ring": 97.0})):
        w = speed_ratios(desc, values)
        assert w["carrier"] == 1.0 and w["ring"] == 0.0
        assert (w["sun"] - w["carrier"]) / (w["ring"] - w["carrier"]) == pytest.approx(
            -zr / zs, rel=1e-12)
        for k in (1, 2, 3):
            assert (w[f"stage_planet{k}"] - w["carrier"]) * zp == pytest.approx(
                -(w["sun"] - w["carrier"]) * zs, rel=1e-12)
        assert w["generator"] == pytest.approx(w["sun"], rel=1e-12)   # the sun's shaft
    bad = _planetary(3, transverse=False)
    bad["planetary"]["stage"]["teeth"]["ring"] = 98
    with pytest.raises(DescriptionError, match="sun \\+ 2 planet teeth"):
        parse(bad, "misfit")
    held = _planetary(3, transverse=False)
    held["bodies"]["sun"]["fixed"] = True
    with pytest.raises(DescriptionError, match="the sun 'sun' is fixed: it must turn"):
        parse(held, "held")


def test_a_new_element_type_gets_the_defaults_of_every_element():
    """What adding an element type relies on: its quantities are the Quantity attributes
    it has (in their order, nothing else), its line in the topology is its name; and every
    type of the format is an Element with its own table, those being the tables the shipped
    descriptions write (read independently with tomllib)."""
    from dataclasses import dataclass

    from gearsym.derivation.drivetrain.elements import TYPES
    from gearsym.derivation.drivetrain.elements.base import Element
    from gearsym.derivation.drivetrain.quantity import Quantity, Spec

    @dataclass
    class Spring(Element):
        TABLE = "springs"
        stiffness: Quantity | None = None
        note: str = ""
        damping: Quantity | None = None
        preload: Quantity | None = None

    k = Quantity("spring_k", Spec("N m/rad", "stiffness"), 1e6)
    c = Quantity("spring_c", Spec("N m s/rad", "damping"))
    el = Spring("spring", "springs.spring", stiffness=k, note="not a quantity", damping=c)
    assert el.quantities() == [k, c]
    assert el.topology() == "spring"
    tables = [t.TABLE for t in TYPES]
    assert all(issubclass(t, Element) and t.KEYS and t.SUMMARY for t in TYPES)
    assert len(set(tables)) == len(tables)
    written = set()
    for f in (ROOT / "derivation" / "drivetrain" / "shipped").glob("*.toml"):
        written |= set(tomllib.loads(f.read_text()))
    assert set(tables) == written - {"drivetrain", "constraints", "outputs", "provenance"}


# ---------------------------------------------------------------------------------------------
# planetary modal structure (Lin and Parker 1999)
# ---------------------------------------------------------------------------------------------
def _planetary(n_planets: int, transverse: bool) -> dict:
    """A planetary stage alone: carrier driven, sun to the generator, ring held; identical,
    equally spaced planets; with ``transverse`` every member on isotropic bearings."""
    bearing = {"stiffness": "5e8 N/m"}

    def body(j: float, m: float) -> dict:
        return {"inertia": j, "mass": m, **({"transverse": dict(bearing)} if transverse else {})}

    planet = {"inertia": 4.2, "mass": 219.0}
    if transverse:
        planet["transverse"] = {"stiffness": "8e8 N/m"}
    return {
        "drivetrain": {"name": f"planetary{n_planets}"},
        "bodies": {"carrier": body(80.0, 800.0), "sun": body(0.36, 64.0),
                   "ring": {"fixed": True}, "generator": {"inertia": 23.0}},
        "shafts": {"sun_shaft": {"between": ["sun", "generator"], "stiffness": "8e6 N m/rad"}},
        "dampers": {"carrier_support": {"body": "carrier", "damping": 0.0,
                                        "stiffness": "1e8 N m/rad"}},
        "planetary": {"stage": {
            "sun": "sun", "carrier": "carrier", "ring": "ring", "planets": n_planets,
            "teeth": {"sun": 21, "planet": 39, "ring": 99}, "module": "10 mm",
            "planet": planet, "sun_mesh": {"stiffness": "4.3e9 N/m"},
            "ring_mesh": {"stiffness": "5.8e9 N/m"}}},
        "sources": {"t": {"kind": "turbine", "body": "carrier", "mean": 0.0},
                    "g": {"kind": "generator", "body": "generator", "mean": 0.0}},
    }


def _undamped_modes(model):
    """Natural frequencies and mode shapes of the undamped system K v = w² M v at rest (the
    Jacobian of either backend: the CasADi one needs no compiling)."""
    p = model.pack(model.default_params())
    n = model.nx // 2
    J = model.jac(0.0, np.zeros(model.nx), p)
    A = -J[n:, :n]  # M^-1 K (the bodies' mass matrix is diagonal here)
    w2, V = np.linalg.eig(A)
    order = np.argsort(w2.real)
    return np.sqrt(np.abs(w2.real[order])), V[:, order].real


def _groups(freqs: np.ndarray, rtol: float = 1e-7) -> list[list[int]]:
    out: list[list[int]] = []
    for i, f in enumerate(freqs):
        if out and abs(f - freqs[out[-1][0]]) <= rtol * max(f, 1.0):
            out[-1].append(i)
        else:
            out.append([i])
    return out


@pytest.mark.parametrize("n_planets", [3, 4, 5])
def test_torsional_planetary_modes_have_the_planet_multiplicity_of_lin_and_parker(n_planets):
    model = gearsym.load_model(_planetary(n_planets, transverse=False))
    freqs, V = _undamped_modes(model)
    coords = list(model.coordinates)
    central = [coords.index(c) for c in ("theta_carrier", "theta_sun", "theta_generator")]
    planet_groups = []
    for g in _groups(freqs):
        shapes = V[:, g]
        at_rest = np.abs(shapes[central]).max() <= 1e-6 * np.abs(shapes).max()
        if at_rest:
            planet_groups.append(len(g))
        else:
            assert len(g) == 1, f"a rotational mode of multiplicity {len(g)}"
    # one planet mode of multiplicity N - 1, the central members at rest
    assert planet_groups == [n_planets - 1]


@pytest.mark.slow
@pytest.mark.parametrize("n_planets", [4, 5])
def test_translational_planetary_modes_are_rotational_translational_or_planet_modes(n_planets):
    model = gearsym.load_model(_planetary(n_planets, transverse=True), backend="casadi")
    freqs, V = _undamped_modes(model)
    coords = list(model.coordinates)
    rot = [coords.index(c) for c in ("theta_carrier", "theta_sun", "theta_generator")]
    trans = [coords.index(c) for c in ("y_carrier", "z_carrier", "y_sun", "z_sun")]
    kinds = {"rotational": [], "translational": [], "planet": []}
    for g in _groups(freqs):
        shapes = V[:, g]
        scale = np.abs(shapes).max()
        r = np.abs(shapes[rot]).max() > 1e-6 * scale
        t = np.abs(shapes[trans]).max() > 1e-6 * scale
        kind = "planet" if not (r or t) else "rotational" if r and not t else \
            "translational" if t and not r else "mixed"
        assert kind != "mixed", f"a mode of multiplicity {len(g)} moves the central members " \
                                "both ways"
        kinds[kind].append(len(g))
    assert set(kinds["rotational"]) == {1}
    assert set(kinds["translational"]) == {2}
    assert set(kinds["planet"]) == {n_planets - 3}


# ---------------------------------------------------------------------------------------------
# the two-mass frequency, the stiff-mesh limit, energy
# ---------------------------------------------------------------------------------------------
def test_the_two_mass_drivetrain_has_its_closed_form_frequency():
    model = gearsym.load_model("nrel5mw-2mass")
    p = model.default_params()
    md = gearsym.modes(model, p)
    K, Jr, Jg, n = (p["drivetrain_stiffness"], p["rotor_inertia"], p["generator_inertia"],
                    p["drivetrain_ratio"])
    want = math.sqrt(K * (1 / Jr + 1 / (n**2 * Jg))) / (2 * math.pi)
    flexible = [f for f in md.frequencies_hz if f > 1e-6]
    assert len(flexible) == 1
    # the damped frequency of the one mode: undamped want, damping ratio from the model's
    zeta = md.damping_ratios[list(md.frequencies_hz).index(flexible[0])]
    assert flexible[0] == pytest.approx(want, rel=1e-9) or flexible[0] == pytest.approx(
        want * math.sqrt(1 - zeta**2), rel=1e-9)
    assert want == pytest.approx(2.22, abs=0.01)


def test_the_stiff_mesh_limit_of_a_geared_drivetrain_is_the_two_mass_frequency():
    model = gearsym.load_model(TWO_STAGE)
    base = model.default_params()
    light = {k: 1e-6 for k in ("wheel1_inertia", "pinion1_inertia", "wheel2_inertia",
                               "pinion2_inertia", "wheel1_mass")}
    free = {k: 0.0 for k in base if k.endswith("damping")}
    p = base.replace(**light, **free, stage1_stiffness_mean=4e14, stage2_stiffness=2.4e14,
                     intermediate_stiffness=5e12, high_speed_stiffness=2e11,
                     wheel1_axial_stiffness=2e13)
    md = gearsym.modes(model, p)
    n = (82 / 23) * (88 / 22)
    K, Jr, Jg = p["low_speed_stiffness"], p["rotor_inertia"], p["generator_inertia"]
    want = math.sqrt(K * (1 / Jr + 1 / (n**2 * Jg))) / (2 * math.pi)
    flexible = sorted(f for f in md.frequencies_hz if f > 1e-6)
    assert flexible[0] == pytest.approx(want, rel=1e-4)


def test_the_undamped_unforced_drivetrain_conserves_energy_at_fourth_order():
    """E_kin + E_pot of the two-stage gearbox (no damping, no torque, the stiffness constant)
    from a rattling initial state: the event RK4's drift falls 16-fold per halving."""
    model = gearsym.load_model(TWO_STAGE)
    base = model.default_params()
    zero = {k: 0.0 for k in base if k.endswith("damping") or k.endswith("_mean")
            and "torque" in k or k.endswith("cos1") or "gust" in k}
    p = base.replace(**zero)
    x0 = np.zeros(model.nx)
    x0[model.state_names.index("theta_rotor_dot")] = 1.0   # the rotor spins up the gearbox
    drifts = []
    for dt in (2e-5, 1e-5, 5e-6):
        r = gearsym.simulate(model, p, t_end=0.05, dt=dt, every=int(round(0.005 / dt)),
                             x0=x0, method="rk4-events")
        e = r.signal("E_kin") + r.signal("E_pot")
        drifts.append(abs(e[-1] - e[0]) / e[0])
    for c in r.contact().values():  # both meshes rattle: they separate and hit again
        assert c.separations >= 2 and c.impacts >= 3
    assert drifts[0] / drifts[1] > 10 and drifts[1] / drifts[2] > 10


# ---------------------------------------------------------------------------------------------
# several meshes: the event RK4 against DOP853 restarted at every crossing of any mesh
# ---------------------------------------------------------------------------------------------
def _reference(model, p, x0, t_end):
    """DOP853 at tight tolerance, stopped and restarted at every crossing of ±σ of any mesh
    (each piece of the trajectory smooth: the dead zone's kinks and the gate's jumps lie on
    the boundaries)."""
    from scipy.integrate import solve_ivp

    iu = [model.output_names.index(m["u"]) for m in model.meshes]
    sig = model.mesh_sigmas(p)

    def f(t, x):
        return model.rhs(t, x, p)

    events = []
    for k, i in enumerate(iu):
        for level in (sig[k], -sig[k]):
            def ev(t, x, i=i, level=level):
                return model.out(t, x, p)[i] - level
            ev.terminal = True
            events.append(ev)
    t, x, n_cross = 0.0, np.array(x0, dtype=float), 0
    while t < t_end:
        sol = solve_ivp(f, (t, t_end), x, method="DOP853", rtol=1e-12, atol=1e-15,
                        events=events)
        t, x = float(sol.t[-1]), sol.y[:, -1]
        if sol.status == 1:
            n_cross += 1
            # step off the boundary along the flow (the event was found to ~1e-15 s)
            step = solve_ivp(f, (t, t + 1e-12), x, method="DOP853", rtol=1e-12, atol=1e-15)
            t, x = float(step.t[-1]), step.y[:, -1]
    return x, n_cross


def test_the_event_rk4_keeps_fourth_order_while_two_meshes_rattle():
    model = gearsym.load_model(TWO_STAGE)
    base = model.default_params()
    p = model.pack(base.replace(rotor_torque_mean=0.0, generator_torque_mean=0.0,
                                rotor_torque_gust_amplitude=0.0, stage1_stiffness_cos1=0.0))
    x0 = np.zeros(model.nx)
    x0[model.state_names.index("theta_rotor_dot")] = 1.0
    t_end = 0.04
    ref, n_cross = _reference(model, p, x0, t_end)
    assert n_cross >= 6  # both meshes leave and regain contact
    scale = np.abs(ref) + 1e-3 * np.abs(ref).max()
    errs = []
    for dt in (4e-5, 2e-5, 1e-5):
        r = gearsym.simulate(model, p, t_end=t_end, dt=dt, every=int(round(t_end / dt)),
                             x0=x0, method="rk4-events")
        errs.append(float(np.max(np.abs(r.x[-1] - ref) / scale)))
    per_mesh = r.contact()
    assert per_mesh["stage1"].separations >= 1 and per_mesh["stage2"].separations >= 1
    assert errs[0] / errs[1] > 11 and errs[1] / errs[2] > 11, errs


# ---------------------------------------------------------------------------------------------
# the command line on a drivetrain
# ---------------------------------------------------------------------------------------------
def _cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gearsym", *args], capture_output=True,
                          text=True, cwd=cwd)


def test_show_prints_the_topology_and_draws_it(tmp_path):
    png = tmp_path / "grc.png"
    r = _cli("show", "grc750", "--plot", str(png))
    assert r.returncode == 0, r.stderr
    assert "planetary: planetary stage, sun sun, carrier carrier, ring ring, 3 planets" in r.stdout
    assert "generator +81.4907" in r.stdout
    assert png.stat().st_size > 10_000
    r = _cli("show", "grc750", "--plot", str(png))   # never over an existing file
    assert r.returncode == 2 and "--force" in r.stderr


def test_the_drawing_has_a_box_per_body_and_a_line_per_shaft_and_mesh():
    """The topology drawing of the paper's gear6: one box per body of its description file, a
    solid line per shaft and a dashed one per mesh, each between the boxes of the bodies the
    file names, the rotor in the first column and each body one column further along the
    power path per shaft or mesh crossed (the file read with tomllib, the path walked here)."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyBboxPatch

    from gearsym.drivetrain_plot import plot_drivetrain

    data = tomllib.loads((ROOT / "derivation" / "drivetrain" / "shipped" / "gear6.toml")
                         .read_text())
    fig = plot_drivetrain(gearsym.load_model("gear6", backend="casadi"))
    try:
        ax = fig.axes[0]
        boxes = [p for p in ax.patches if isinstance(p, FancyBboxPatch)]
        assert len(boxes) == len(data["bodies"])
        at = {t.get_text(): (t.get_position()[0], round(t.get_position()[1] - 0.04, 9))
              for t in ax.texts if t.get_text() in data["bodies"]}
        assert set(at) == set(data["bodies"])
        for b in boxes:   # each box around one body's name
            centre = (b.get_x() + b.get_width() / 2, round(b.get_y() + b.get_height() / 2, 9))
            assert centre in at.values()
        drawn = sorted((ln.get_linestyle(), tuple(tuple(round(float(v), 9) for v in xy)
                                                  for xy in ln.get_xydata()))
                       for ln in ax.lines)
        want = sorted([("-", (at[a], at[b])) for a, b in (s["between"] for s in
                                                          data["shafts"].values())]
                      + [("--", (at[a], at[b])) for a, b in (m["gears"] for m in
                                                             data.get("meshes", {}).values())])
        assert drawn == want
        links = [(a, b) for a, b in (s["between"] for s in data["shafts"].values())] + [
            tuple(m["gears"]) for m in data.get("meshes", {}).values()]
        rotor = next(s["body"] for s in data["sources"].values() if s["kind"] == "turbine")
        column, todo = {rotor: 0}, [rotor]
        while todo:
            cur = todo.pop(0)
            for a, b in links:
                for x, y in ((a, b), (b, a)):
                    if x == cur and y not in column:
                        column[y] = column[cur] + 1
                        todo.append(y)
        assert {b: at[b][0] for b in at} == {b: float(c) for b, c in column.items()}
    finally:
        plt.close(fig)


def test_derive_writes_a_drivetrains_c_that_compiles_without_warnings(tmp_path):
    out = tmp_path / "ts"
    r = _cli("derive", "--drivetrain", str(TWO_STAGE), "--out", str(out))
    assert r.returncode == 0, r.stderr
    c = out / "two_stage.c"

    def compile_with(flags: list[str]) -> subprocess.CompletedProcess:
        return subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-pedantic", *flags, "-c",
                               str(c), "-o", str(tmp_path / f"ts{len(flags)}.o")],
                              capture_output=True, text=True)

    with ThreadPoolExecutor(max_workers=2) as pool:  # the two compiles side by side
        for cc in pool.map(compile_with, (["-O2"], ["-O2", "-fopenmp"])):
            assert cc.returncode == 0 and not cc.stderr, cc.stderr
    r = _cli("derive", "--drivetrain", str(TWO_STAGE), "--out", str(out))
    assert r.returncode == 2 and "not empty" in r.stderr


def test_the_campbell_diagram_over_rotor_speed_has_every_stages_mesh_order():
    model = gearsym.load_model("grc750")
    p = model.default_params()
    cb = gearsym.campbell_speed(model, p, (0.0, 30.0, 31))
    lines = cb.excitations
    w = 2 * np.pi * 30.0 / 60.0  # the last speed [rad/s]
    zs, zr = p["planetary_teeth_sun"], p["planetary_teeth_ring"]
    # the planetary mesh frequency: z_ring times the carrier's speed (the ring held)
    assert lines["planetary mesh"][-1] == pytest.approx(zr * w / (2 * np.pi), rel=1e-9)
    sun = 1 + zr / zs
    assert lines["int_stage mesh"][-1] == pytest.approx(82 * sun * w / (2 * np.pi), rel=1e-9)
    assert lines["hs_stage mesh"][-1] == pytest.approx(
        88 * sun * 82 / 23 * w / (2 * np.pi), rel=1e-9)
    assert lines["hs_stage mesh x2"][-1] == pytest.approx(2 * lines["hs_stage mesh"][-1])
    # the modes are the linearisation's (no rigid-body line), crossings found
    md = gearsym.modes(model, p)
    assert cb.frequencies_hz.shape[1] == len([f for f in md.frequencies_hz if f > 0])
    assert any(c["excitation"] == "hs_stage mesh" for c in cb.crossings())
    # a crossing lies where the order's line meets the mode's frequency
    for c in cb.crossings():
        f = np.interp(c["value"], cb.values, lines[c["excitation"]])
        assert f == pytest.approx(cb.frequencies_hz[0, c["mode"]], rel=1e-2)
    # the modes do not depend on the speed: the table has one row of them
    text = cb.table()
    assert "modes (the same at every value):" in text
    assert len(text.splitlines()) == 3 + cb.frequencies_hz.shape[1] + len(cb.crossings())


# ---------------------------------------------------------------------------------------------
# a run of a drivetrain: from its operating point, its summary and plot per mesh
# ---------------------------------------------------------------------------------------------
def _idle_ripple(model):
    ratio = (82 / 23) * (88 / 22)
    return model.default_params().replace(
        rotor_torque_mean=40e3, rotor_torque_gust_amplitude=0.0,
        generator_torque_mean=40e3 / ratio, generator_torque_ripple_amplitude=800.0,
        generator_torque_ripple_frequency=2 * np.pi * 20.0)


def test_a_run_from_the_operating_point_starts_in_its_static_deflection():
    model = gearsym.load_model(TWO_STAGE)
    p = _idle_ripple(model).replace(generator_torque_ripple_amplitude=0.0)
    op = gearsym.operating_point(model, p)
    run = gearsym.simulate(model, p, t_end=0.05, x0="operating", every=1)
    assert np.array_equal(run.x[0], op.x)
    # the operating point is a steady acceleration of the averaged system: with the ripple
    # off and the stiffness of stage 1 following the angle (its mean at rest), every mesh
    # stays near its static deflection, far from what a start at rest would do
    for name, m in zip(model.mesh_names, model.meshes, strict=True):
        u = run.signal(m["u"])
        assert u[0] == pytest.approx(op.meshes[name]["u"], rel=1e-12)
        assert np.max(np.abs(u - u[0])) < 0.2 * abs(u[0])
    rest = gearsym.simulate(model, p, t_end=0.05, every=1)
    assert np.max(np.abs(rest.signal("u_stage2") - op.meshes["stage2"]["u"])) > 0.5 * abs(
        op.meshes["stage2"]["u"])


def test_the_simulate_summary_and_plot_show_every_mesh(tmp_path):
    model = gearsym.load_model(TWO_STAGE)
    p = _idle_ripple(model)
    sets = [f"--set={k}={p[k]!r}" for k in ("rotor_torque_mean", "rotor_torque_gust_amplitude",
                                             "generator_torque_mean",
                                             "generator_torque_ripple_amplitude",
                                             "generator_torque_ripple_frequency")]
    png = tmp_path / "run.png"
    r = subprocess.run([sys.executable, "-m", "gearsym", "simulate", "--model", str(TWO_STAGE),
                        "--method", "rk4-events", "--x0", "operating", "--t-end", "0.5",
                        "--plot", str(png), *sets], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    run = gearsym.simulate(model, p, t_end=0.5, x0="operating", method="rk4-events")
    for name in model.mesh_names:
        c = run.contact(mesh=name)
        line = next(s for s in r.stdout.splitlines() if s.startswith(f"{name}, t = "))
        assert f"{c.impacts} impact(s)" in line and f"{c.separations} separation(s)" in line
    assert run.contact(mesh="stage2").separations > run.contact(mesh="stage1").separations > 0
    fig = run.plot()
    labels = [ax.get_ylabel() for ax in fig.axes]
    assert labels[2] == "u / sigma" and labels[3] == "mesh force [N]"
    assert [t.get_text() for t in fig.axes[2].get_legend().get_texts()] == ["stage1", "stage2"]
    assert png.stat().st_size > 10_000
