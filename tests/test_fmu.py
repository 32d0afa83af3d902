"""The FMI 2.0 FMU, validated with FMPy against gearsym's own integrators.

References: gearsym's DOP853 (rtol 1e-12) and fixed-step RK4 runs of the same case, SciPy's
DOP853 on the generated right-hand side for a tabulated input, the event-accurate RK4's
contact times. FMPy is the importer (validation, CVODE Model Exchange, Co-Simulation).
"""

from __future__ import annotations

import ctypes
import shutil
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest

import gearsym

fmpy = pytest.importorskip("fmpy")
from fmpy import simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    FMU2Model,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.validation import validate_fmu  # noqa: E402

from gearsym.fmu import build_fmu  # noqa: E402

T_END = 2.0
#: parameters set through the FMU by name in every comparison (not the shipped values)
SETS = {"K_l": 1.3, "C_m": 0.002, "sigma": 0.0012}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("fmu")
    out = {}
    for name in ("gear4", "gear6"):
        m = gearsym.load_model(name)
        out[name] = (m, build_fmu(m, gearsym.load_params("table1"), d / f"{name}.fmu"))
    return out


def _case(**extra):
    """The compared case: Table 1 with the built-in ripples off (the FMU's inputs replace
    them) and the parameters the FMU receives by name."""
    return gearsym.load_params("table1").replace(**{"T_0": 0.0, "T_j": 0.0, **SETS, **extra})


def _grid_rows(res, dt_out):
    """The rows of an FMPy result on the output grid (event rows dropped, first of each)."""
    k = np.round(res["time"] / dt_out)
    on = np.abs(res["time"] - k * dt_out) < 1e-12
    _, first = np.unique(k[on], return_index=True)
    return res[on][first]


def _rel_err(fmu_rows, run, model):
    err = {}
    for i, s in enumerate(model.state_names):
        scale = max(np.ptp(run.x[:, i]), 1e-300)
        err[s] = float(np.max(np.abs(fmu_rows[s] - run.x[: len(fmu_rows), i])) / scale)
    return err


# ---------------------------------------------------------------------------------------------
# the archive and its model description
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["gear4", "gear6"])
def test_fmpy_validation_passes(fmus, name):
    assert validate_fmu(str(fmus[name][1])) == []


def test_model_description_lists_states_parameters_inputs_outputs(fmus):
    model, path = fmus["gear6"]
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        root = ET.fromstring(z.read("modelDescription.xml"))
    assert {"sources/fmi2.c", "sources/gear6.c", "sources/gear6.h", "sources/fmi2Functions.h",
            "sources/fmi2FunctionTypes.h", "sources/fmi2TypesPlatform.h",
            "binaries/linux64/gear6.so", "documentation/licenses/fmi2-headers.txt"} <= names
    var = {v.get("name"): v for v in root.iter("ScalarVariable")}
    assert [n for n in var if n in model.state_names] == list(model.state_names)
    for s in model.state_names:
        der = var[f"der({s})"].find("Real")
        assert list(var).index(s) + 1 == int(der.get("derivative"))
    table1 = gearsym.load_params("table1")
    replaced = {"T_1", "T_0", "f_i", "T_m0", "T_j", "w_j"}
    params = {n: v for n, v in var.items() if v.get("causality") == "parameter"}
    assert set(params) == (set(model.param_names) - replaced) | {"rk4_step", "rk4_events"}
    assert var["rk4_events"].find("Boolean").get("start") == "false"
    for n in set(params) - {"rk4_step", "rk4_events"}:
        assert float(params[n].find("Real").get("start")) == table1[n]
        assert table1.provenance[n] in params[n].get("description")
    assert params["beta"].get("variability") == "fixed"
    assert params["I4"].get("variability") == "fixed"
    assert params["K_m0"].get("variability") == "tunable"
    assert params["sigma"].find("Real").get("unit") == "m"
    assert params["K_l"].find("Real").get("unit") == "N m/rad"
    inputs = {n for n, v in var.items() if v.get("causality") == "input"}
    assert inputs == {"T_t", "T_m"}
    assert float(var["T_t"].find("Real").get("start")) == table1["T_1"]
    outputs = {n for n, v in var.items() if v.get("causality") == "output"}
    assert {"u", "mesh_force", "contact", "lambda2", "theta1_dot"} <= outputs or \
        {"u", "mesh_force", "contact", "theta1_dot", "x2_dot"} <= outputs
    units = {u.get("name") for u in root.iter("Unit")}
    used = {r.get("unit") for r in root.iter("Real") if r.get("unit")}
    assert used <= units
    assert root.get("numberOfEventIndicators") == "2"


def test_the_written_description_parses_back_to_the_models_variables_in_the_wrappers_layout():
    """modelDescription.xml of gear6 with its inputs T_t and T_m, written without building an
    FMU and read back with xml.etree: exactly the model's states, their derivatives and its
    parameters but those the inputs replace (T_t: T_1 T_0 f_i; T_m: T_m0 T_j w_j), the
    outputs but the two equal to an input, each at the value reference of the layout the C
    wrapper reads (states, derivatives, parameters in ABI order, inputs, outputs, rk4_step),
    start values of Table 1, units with their SI base units by hand."""
    from gearsym import units
    from gearsym.fmu.description import Layout, model_description, si_base_units

    model = gearsym.load_model("gear6", backend="casadi")  # its names; no C to compile
    table1 = gearsym.load_params("table1")
    values = dict(zip(model.param_names, model.pack(table1), strict=True))
    states, params = list(model.state_names), list(model.param_names)
    outputs, inputs = list(model.output_names), ["T_t", "T_m"]
    layout = Layout(tuple(states), tuple(params), tuple(inputs), tuple(outputs),
                    meshes=tuple(model.mesh_names))
    names = [*states, *params, *inputs, *outputs]
    xml = model_description(
        layout=layout, model_identifier="gear6", guid="{0}", model_name="gear6",
        description="d", version="v", kinds=("me", "cs"), param_values=values,
        provenance=dict(table1.provenance), param_info={}, units={n: units.unit(n) for n in names},
        source_files=["gear6.c", "fmi2.c"], step=1e-3, stop_time=10.0)
    root = ET.fromstring(xml)
    rows = list(root.iter("ScalarVariable"))
    var = {v.get("name"): v for v in rows}
    assert len(var) == len(rows)  # no name twice
    nx, npar, nw = len(states), len(params), len(inputs)
    vr = {n: int(v.get("valueReference")) for n, v in var.items()
          if v.find("Real") is not None}
    assert [n for n in var if n in states] == states
    for i, s in enumerate(states):
        assert vr[s] == i and vr[f"der({s})"] == nx + i
        assert int(var[f"der({s})"].find("Real").get("derivative")) == rows.index(var[s]) + 1
    replaced = {"T_1", "T_0", "f_i", "T_m0", "T_j", "w_j"}
    exposed = {n for n, v in var.items() if v.get("causality") == "parameter"}
    assert exposed == (set(params) - replaced) | {"rk4_step", "rk4_events"}
    for n in exposed - {"rk4_step", "rk4_events"}:
        assert vr[n] == 2 * nx + params.index(n)
        assert float(var[n].find("Real").get("start")) == table1[n]
    assert var["I1"].get("variability") == "fixed" and var["r2"].get("variability") == "fixed"
    assert var["K_m0"].get("variability") == "tunable"
    assert {n for n, v in var.items() if v.get("causality") == "input"} == set(inputs)
    assert (vr["T_t"], vr["T_m"]) == (2 * nx + npar, 2 * nx + npar + 1)
    assert float(var["T_t"].find("Real").get("start")) == table1["T_1"]
    assert float(var["T_m"].find("Real").get("start")) == table1["T_m0"]
    model_outputs = [y for y in outputs if y not in inputs]
    assert [n for n in var if n in outputs and n not in inputs] == model_outputs
    for y in model_outputs:
        assert vr[y] == 2 * nx + npar + nw + outputs.index(y)
    assert vr["rk4_step"] == 2 * nx + npar + nw + len(outputs)
    assert var["contact"].find("Integer") is not None
    # every output listed by the model structure is an output; every derivative a der()
    index = {i + 1: v for i, v in enumerate(rows)}
    structure = root.find("ModelStructure")
    outs = [index[int(u.get("index"))] for u in structure.find("Outputs")]
    assert all(v.get("causality") == "output" for v in outs)
    assert {v.get("name") for v in outs} >= set(model_outputs) | {"contact"}
    ders = [index[int(u.get("index"))].get("name") for u in structure.find("Derivatives")]
    assert ders == [f"der({s})" for s in states]
    # units: each one used is defined, with its SI base units (by hand for three)
    defined = {u.get("name"): {k: int(x) for k, x in u.find("BaseUnit").attrib.items()}
               for u in root.iter("Unit")}
    assert {r.get("unit") for r in root.iter("Real") if r.get("unit")} <= set(defined)
    assert defined["N m/rad"] == {"kg": 1, "m": 2, "s": -2, "rad": -1}
    assert defined["m"] == {"m": 1} and defined["rad/s^2"] == {"rad": 1, "s": -2}
    assert si_base_units("N s/m") == {"kg": 1, "s": -1}
    assert si_base_units("kg m^-3") == {"kg": 1, "m": -3}
    assert si_base_units("W/Hz") == {"kg": 1, "m": 2, "s": -2}
    with pytest.raises(ValueError, match="furlong"):
        si_base_units("furlong/s")
    assert root.get("numberOfEventIndicators") == "2"
    assert root.find("ModelExchange").get("modelIdentifier") == "gear6"
    assert root.find("CoSimulation").get("modelIdentifier") == "gear6"


# ---------------------------------------------------------------------------------------------
# trajectories: Model Exchange (CVODE) against DOP853, Co-Simulation against RK4
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["gear4", "gear6"])
def test_model_exchange_cvode_equals_dop853(fmus, name):
    model, path = fmus[name]
    ref = gearsym.simulate(model, _case(), t_end=T_END, dt=1e-3, every=10, method="dop853",
                           rtol=1e-12, atol=1e-14)
    res = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode",
                       relative_tolerance=1e-12, stop_time=T_END, output_interval=0.01,
                       start_values=SETS, output=list(model.state_names))
    rows = _grid_rows(res, 0.01)
    assert len(rows) == len(ref.t)
    err = _rel_err(rows, ref, model)
    # CVODE (BDF) at rtol 1e-12 against DOP853 at 1e-12: 4e-8 of a state's range observed;
    # at rtol 1e-10 it is 2e-6 (the error follows the tolerance)
    assert max(err.values()) < 1e-6, err


def test_aerodynamic_turbine_option_has_the_wind_speed_as_input(tmp_path):
    """--option turbine=aero: the input is v_wind (the gust T_0 sin(2 pi f_i t) stays in the
    turbine torque, so T_0 and f_i remain parameters); Model Exchange equals DOP853."""
    model = gearsym.load_model("gear6", options={"turbine": "aero"})
    path = build_fmu(model, gearsym.load_params("table1"), tmp_path / "aero.fmu")
    assert validate_fmu(str(path)) == []
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    var = {v.get("name"): v for v in root.iter("ScalarVariable")}
    assert {n for n, v in var.items() if v.get("causality") == "input"} == {"v_wind", "T_m"}
    assert var["T_0"].get("causality") == "parameter" and "v_wind" not in {
        n for n, v in var.items() if v.get("causality") == "parameter"}
    assert var["rho_air"].find("Real").get("unit") == "kg/m^3"
    res = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode",
                       relative_tolerance=1e-12, stop_time=T_END, output_interval=0.01,
                       output=list(model.state_names))
    ref = gearsym.simulate(model, gearsym.load_params("table1").replace(T_j=0.0), t_end=T_END,
                           dt=1e-3, every=10, method="dop853", rtol=1e-12, atol=1e-14)
    rows = _grid_rows(res, 0.01)
    err = {s: float(np.max(np.abs(rows[s] - ref.x[:, i])) / max(np.ptp(ref.x[:, i]), 1e-300))
           for i, s in enumerate(model.state_names)}
    assert max(err.values()) < 1e-6, err  # 4.5e-8 observed


@pytest.mark.parametrize("name", ["gear4", "gear6"])
def test_co_simulation_equals_rk4(fmus, name):
    model, path = fmus[name]
    ref = gearsym.simulate(model, _case(), t_end=T_END, dt=1e-3, every=10, method="rk4")
    res = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=T_END,
                       output_interval=0.01, start_values={**SETS, "rk4_step": 1e-3},
                       output=list(model.state_names))
    assert len(res) == len(ref.t)
    err = _rel_err(res, ref, model)
    # the same RK4 steps; gearsym's loop uses prepared parameters and phasor recurrences, so
    # the two differ by rounding only (1e-13 observed)
    assert max(err.values()) < 1e-10, err


def test_a_tunable_parameter_changed_between_steps_acts_from_that_step_on(fmus, tmp_path):
    """K_m0 changed between two Co-Simulation steps: the same as a gearsym run restarted from
    the state at that time with the new value."""
    model, path = fmus["gear6"]
    f, vr, _ = _open(path, tmp_path)
    f.instantiate()
    f.setReal([vr[k] for k in SETS] + [vr["rk4_step"]], [*SETS.values(), 1e-3])
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    ix = [vr[s] for s in model.state_names]
    for k in range(50):
        f.doStep(k * 0.01, 0.01)
    f.setReal([vr["K_m0"]], [5000.0])
    for k in range(50, 100):
        f.doStep(k * 0.01, 0.01)
    x_fmu = np.array(f.getReal(ix))
    f.terminate()
    f.freeInstance()
    first = gearsym.simulate(model, _case(), t_end=0.5, dt=1e-3, every=10)
    second = gearsym.simulate(model, _case(K_m0=5000.0), t0=0.5, t_end=1.0, dt=1e-3,
                              every=10, x0=first.x[-1])
    unchanged = gearsym.simulate(model, _case(), t_end=1.0, dt=1e-3, every=10)
    scale = np.ptp(np.vstack([first.x, second.x]), axis=0)
    assert np.max(np.abs(x_fmu - second.x[-1]) / scale) < 1e-10
    assert np.max(np.abs(x_fmu - unchanged.x[-1]) / scale) > 1e-3


def _tabulated_tm():
    """A piecewise-linear generator torque (N m) over [0, T_END]."""
    t = np.array([0.0, 0.4, 0.9, 1.3, T_END])
    y = np.array([5.0, 5.0, 12.0, 2.0, 6.0])
    return t, y


def _w(model, params, t_m):
    """The input vector (model.input_names order): T_t at the parameter set's T_1, T_m given."""
    w = {"T_t": params["T_1"], "T_m": t_m}
    return np.array([w[n] for n in model.input_names])


def _scipy_reference(model, params, tm_of_t, t_out, breaks):
    """SciPy DOP853 on the generated right-hand side with inputs (``rhs_in``), T_m(t) given,
    restarted at every kink of the input."""
    from scipy.integrate import solve_ivp

    p = model.pack(params)

    def f(t, x):
        return model.rhs_in(t, x, _w(model, params, tm_of_t(t)), p)

    x = np.zeros(model.nx)
    out = np.full((len(t_out), model.nx), np.nan)
    out[t_out == breaks[0]] = x
    for a, b in zip(breaks[:-1], breaks[1:], strict=True):
        sol = solve_ivp(f, (a, b), x, method="DOP853", rtol=1e-12, atol=1e-14,
                        dense_output=True)
        assert sol.success
        sel = (t_out > a) & (t_out <= b)
        if sel.any():
            out[sel] = sol.sol(t_out[sel]).T
        x = sol.y[:, -1]
    assert np.all(np.isfinite(out))
    return out


class FMU2ModelTimedInput(FMU2Model):  # FMPy picks the API by the class name
    """An importer that evaluates its input table whenever it sets the time. (FMPy's CVODE
    right-hand side sets the time but applies inputs only in the root function, which would
    lag a continuous input by a solver step.)"""

    def __init__(self, vr, table, **kw):
        super().__init__(**kw)
        self._vr, self._table = vr, table

    def setTime(self, time):  # noqa: N802 - FMPy's name
        status = super().setTime(time)
        self.setReal([self._vr], [float(np.interp(time, *self._table))])
        return status


@pytest.mark.parametrize("name", ["gear4", "gear6"])
def test_tabulated_input_through_fmpy_model_exchange(fmus, name):
    model, path = fmus[name]
    tt, yy = _tabulated_tm()
    from fmpy import extract, read_model_description

    d = extract(str(path))
    md = read_model_description(d)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2ModelTimedInput(vr["T_m"], (tt, yy), guid=md.guid, unzipDirectory=d,
                      modelIdentifier=md.modelExchange.modelIdentifier, instanceName="in")
    fmu.instantiate()
    res = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode",
                       relative_tolerance=1e-12, stop_time=T_END, output_interval=0.01,
                       start_values=SETS, fmu_instance=fmu, model_description=md,
                       output=list(model.state_names))
    shutil.rmtree(d, ignore_errors=True)
    rows = _grid_rows(res, 0.01)
    t_out = rows["time"]
    ref = _scipy_reference(model, _case(), lambda t: np.interp(t, tt, yy), t_out, tt)
    # and gearsym's RK4 driven by the same table (4e-8 of a range from the SciPy reference at
    # dt = 1e-4, observed)
    from gearsym.inputs import from_samples

    rk = gearsym.simulate(model, _case(), t_end=T_END, dt=1e-4, every=100,
                          inputs={"T_m": from_samples(tt, yy, kind="linear")})
    for i, s in enumerate(model.state_names):
        scale = np.ptp(ref[:, i])
        assert np.max(np.abs(rows[s] - ref[:, i])) < 1e-6 * scale, s
        assert np.max(np.abs(rows[s] - rk.x[:, i])) < 1e-6 * scale, s
    # the input made a difference: a constant T_m gives another trajectory
    const = gearsym.simulate(model, _case(), t_end=T_END, dt=1e-3, every=10, method="dop853",
                             rtol=1e-10)
    i4 = model.state_names.index("theta4_dot")
    assert np.max(np.abs(const.x[:, i4] - ref[:, i4])) > 1e-2 * np.ptp(ref[:, i4])


def test_tabulated_input_through_fmpy_co_simulation(fmus):
    """Co-Simulation holds the input over a communication step (canInterpolateInputs is
    false)."""
    model, path = fmus["gear4"]
    tt, yy = _tabulated_tm()
    signal = np.array([(t, 50.0, y) for t, y in zip(tt, yy, strict=True)],
                      dtype=[("time", float), ("T_t", float), ("T_m", float)])
    H = 0.02
    res = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=T_END, output_interval=H,
                       start_values={**SETS, "rk4_step": 1e-3}, input=signal,
                       output=list(model.state_names))
    grid = np.round(np.arange(0.0, T_END + H / 2, H), 12)

    # the reference: classic RK4 written out here on the generated right-hand side with inputs,
    # h = 1e-3, T_m held at its value at each communication point
    case = _case()
    p = model.pack(case)
    x, h, out = np.zeros(model.nx), 1e-3, [np.zeros(model.nx)]
    for k in range(len(grid) - 1):
        w = _w(model, case, np.interp(grid[k], tt, yy))
        for j in range(round(H / h)):
            t = grid[k] + j * h
            k1 = model.rhs_in(t, x, w, p)
            k2 = model.rhs_in(t + h / 2, x + h / 2 * k1, w, p)
            k3 = model.rhs_in(t + h / 2, x + h / 2 * k2, w, p)
            k4 = model.rhs_in(t + h, x + h * k3, w, p)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    ref = np.array(out)
    assert len(res) == len(ref)
    for i, s in enumerate(model.state_names):
        assert np.max(np.abs(res[s] - ref[:, i])) < 1e-10 * np.ptp(ref[:, i]), s
    # and the input acted: T_m held at its start value gives another trajectory
    const = gearsym.simulate(model, _case(), t_end=T_END, dt=1e-3, every=20, method="rk4")
    i4 = model.state_names.index("theta4_dot")
    assert np.max(np.abs(const.x[:, i4] - ref[:, i4])) > 1e-2 * np.ptp(ref[:, i4])


# ---------------------------------------------------------------------------------------------
# event-accurate Co-Simulation (rk4_events)
# ---------------------------------------------------------------------------------------------
IMPACTS = {"sigma": 0.01}  # from rest the mesh impacts, separates and re-impacts


def test_co_simulation_with_rk4_events_is_the_event_rk4(fmus):
    model, path = fmus["gear4"]
    case = _case(**IMPACTS)
    h, t_end = 6.25e-4, 5.0
    ref = gearsym.simulate(model, case, t_end=t_end, dt=1e-3, every=50, method="dop853",
                           rtol=1e-12, atol=1e-14)
    ev = gearsym.simulate(model, case, t_end=t_end, dt=h, every=80, method="rk4-events")
    runs = {}
    for flag in (False, True):
        res = simulate_fmu(str(path), fmi_type="CoSimulation", stop_time=t_end,
                           output_interval=0.05,
                           start_values={**SETS, **IMPACTS, "rk4_step": h, "rk4_events": flag},
                           output=[*model.state_names, "n_events"])
        runs[flag] = res
    scale = np.ptp(ref.x, axis=0)

    def err(x):
        return float(np.max(np.abs(x - ref.x) / scale))

    plain = err(np.column_stack([runs[False][s] for s in model.state_names]))
    events = err(np.column_stack([runs[True][s] for s in model.state_names]))
    assert runs[True]["n_events"][-1] == ev.stats["n_events"] >= 50
    assert runs[False]["n_events"][-1] == 0
    # located events restore RK4's order: against plain RK4's 9.8e-4 (observed)
    assert events < plain / 100
    # gearsym's own event RK4: the same steps, restarted at every communication point (the
    # phasors there computed afresh instead of advanced by rotation: rounding only)
    fmu_x = np.column_stack([runs[True][s] for s in model.state_names])
    assert np.max(np.abs(fmu_x - ev.x) / scale) < 1e-10


def test_co_simulation_event_step_is_the_generated_event_rk4_bit_for_bit(fmus, tmp_path):
    """Each event-accurate communication step is one call of <v>_rk4_events_in with the
    inputs held: the bits of simulate(..., inputs=<the held values>, method="rk4-events") over
    that step from the same state, the events counted alike."""
    model, path = fmus["gear4"]
    case = _case(**IMPACTS)
    h, H = 6.25e-4, 0.05
    n = round(H / h)
    f, vr, _ = _open(path, tmp_path, name="events")
    f.instantiate()
    sets = {**SETS, **IMPACTS, "rk4_step": h}
    f.setReal([vr[k] for k in sets], list(sets.values()))
    f.setBoolean([vr["rk4_events"]], [True])
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    f.exitInitializationMode()
    ix = [vr[s] for s in model.state_names]
    x, t, n_events, fmu_events = np.zeros(model.nx), 0.0, 0, 0
    for k in range(60):
        held = {"T_t": case["T_1"], "T_m": 5.0 + 3.0 * np.sin(0.3 * k)}  # a new value each step
        f.setReal([vr[name] for name in held], list(held.values()))
        f.doStep(t, H)
        x_fmu = np.array(f.getReal(ix))
        fmu_events = f.getInteger([vr["n_events"]])[0]
        run = gearsym.simulate(model, case, t0=t, t_end=t + H, dt=h, every=n, x0=x,
                               inputs=held, method="rk4-events")
        x, t = run.x[-1], t + H
        n_events += run.stats["n_events"]
        assert np.array_equal(x_fmu, x), k
        assert fmu_events == n_events, k
    f.terminate()
    f.freeInstance()
    assert n_events >= 20  # the mesh impacts and separates: the event steps were exercised


# ---------------------------------------------------------------------------------------------
# state events
# ---------------------------------------------------------------------------------------------
def test_state_events_at_the_contact_times_of_the_event_rk4(fmus):
    model, path = fmus["gear4"]
    res = simulate_fmu(str(path), fmi_type="ModelExchange", solver="CVode",
                       relative_tolerance=1e-12, stop_time=T_END, output_interval=0.01,
                       start_values=SETS, output=["contact", "u"])
    change = np.nonzero(np.diff(res["contact"]))[0]
    fmu_times = res["time"][change + 1]
    run = gearsym.simulate(model, _case(), t_end=T_END, dt=1e-4, every=1, method="rk4-events")
    c = run.contact()
    rk_times = np.sort(np.r_[c.impact_times, c.separation_times])
    assert len(rk_times) >= 3 and len(fmu_times) == len(rk_times) == run.stats["n_events"]
    # run.contact() interpolates u linearly over each step: O(dt^2) in the crossing time
    # (4e-7 s observed at dt = 1e-4, 4e-5 s at dt = 1e-3)
    assert np.max(np.abs(fmu_times - rk_times)) < 1e-6
    # the contact state after each event is the side the event RK4 run moved to
    rk_contact = run.signal("contact")
    rk_after = rk_contact[np.nonzero(np.diff(rk_contact))[0] + 1]
    assert np.array_equal(res["contact"][change + 1], rk_after)
    assert res["contact"][0] == rk_contact[0]


# ---------------------------------------------------------------------------------------------
# the FMI calls themselves: several instances, errors with logged messages, no leaks
# ---------------------------------------------------------------------------------------------
class _Host:
    """Callbacks that count live allocations and record the logged messages."""

    def __init__(self):
        self.live: dict[int, int] = {}
        self.messages: list[str] = []
        libc = ctypes.CDLL(None)
        libc.calloc.restype = ctypes.c_void_p
        libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
        libc.free.argtypes = [ctypes.c_void_p]
        self._libc = libc

        def alloc(n, size):
            p = libc.calloc(n, size)
            self.live[p] = n * size
            return p

        def free(p):
            if p:
                self.live.pop(p)
                libc.free(p)

        def log(env, name, status, category, message):
            self.messages.append(message.decode())

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(log)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(alloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(ctypes.byref(cb))
        except Exception:  # pragma: no cover - FMPy without its logger proxy
            pass
        self.callbacks = cb


def _open(path, tmp_path, cls=FMU2Slave, name="a"):
    from fmpy import extract, read_model_description

    d = tmp_path / f"x-{name}"
    if not d.exists():
        extract(str(path), str(d))
    md = read_model_description(str(d))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = cls(guid=md.guid, unzipDirectory=str(d), modelIdentifier=md.coSimulation.modelIdentifier
              if cls is FMU2Slave else md.modelExchange.modelIdentifier, instanceName=name)
    return fmu, vr, md


def test_several_instances_at_once_are_independent(fmus, tmp_path):
    model, path = fmus["gear4"]
    a, vr, _ = _open(path, tmp_path, name="a")
    b, _, _ = _open(path, tmp_path, name="b")
    alone, _, _ = _open(path, tmp_path, name="alone")
    host = _Host()
    for f, kl in ((a, 1.3), (b, 0.7), (alone, 1.3)):
        f.instantiate(callbacks=host.callbacks)
        f.setReal([vr["K_l"]], [kl])
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
    ix = [vr[s] for s in model.state_names]
    t = 0.0
    for _ in range(100):  # interleaved
        a.doStep(t, 0.01)
        b.doStep(t, 0.01)
        t += 0.01
    t = 0.0
    for _ in range(100):
        alone.doStep(t, 0.01)
        t += 0.01
    xa, xb, x1 = a.getReal(ix), b.getReal(ix), alone.getReal(ix)
    assert xa == x1 and xa != xb
    for f in (a, b, alone):
        f.terminate()
        f.freeInstance()
    assert not host.live


def _expect_error(host, call, *words):
    host.messages.clear()
    with pytest.raises(FMICallException):
        call()
    assert host.messages, "no message logged"
    msg = host.messages[-1]
    assert all(w in msg for w in words), msg


def test_bad_calls_return_an_error_status_with_a_logged_message(fmus, tmp_path):
    model, path = fmus["gear4"]
    f, vr, _ = _open(path, tmp_path)
    host = _Host()
    f.instantiate(callbacks=host.callbacks)
    f.setReal([vr["rk4_step"]], [1e-3])
    f.setupExperiment(startTime=0.0)
    _expect_error(host, lambda: f.doStep(0.0, 0.01), "fmi2DoStep", "not allowed")
    f.enterInitializationMode()
    f.exitInitializationMode()
    _expect_error(host, lambda: f.doStep(0.0, -0.01), "cannot take", "-0.01")
    _expect_error(host, lambda: f.doStep(0.0, 0.0015), "not a whole multiple", "rk4_step")
    _expect_error(host, lambda: f.doStep(0.5, 0.01), "communication point")
    _expect_error(host, lambda: f.getReal([99999]), "unknown Real value reference 99999")
    _expect_error(host, lambda: f.setReal([vr["I1"]], [1.0]), "fixed")
    _expect_error(host, lambda: f.setReal([vr["der(theta1)"]], [1.0]), "derivative")
    _expect_error(host, lambda: f.setReal([vr["K_l"]], [float("nan")]), "not finite")
    i_tm0 = 2 * model.nx + model.param_names.index("T_m0")  # replaced by the input T_m
    _expect_error(host, lambda: f.setReal([i_tm0], [1.0]), "not a variable")
    _expect_error(host, lambda: f.getInteger([5]), "unknown value reference")
    # still usable after refused calls, and a tunable parameter changes between steps
    f.setReal([vr["K_l"]], [1.1])
    f.doStep(0.0, 0.01)
    assert f.getReal([vr["K_l"]]) == [1.1]
    f.terminate()
    f.freeInstance()
    assert not host.live


def test_wrong_guid_and_wrong_kind_refuse_to_instantiate(fmus, tmp_path):
    _, path = fmus["gear4"]
    f, _, md = _open(path, tmp_path)
    host = _Host()
    f.guid = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(Exception, match="instantiate"):
        f.instantiate(callbacks=host.callbacks)
    assert any("GUID" in m for m in host.messages)
    assert not host.live
    cs_only = build_fmu(fmus["gear4"][0], gearsym.load_params("table1"),
                        tmp_path / "cs.fmu", kinds=("cs",))
    with zipfile.ZipFile(cs_only) as z:
        assert b"<ModelExchange" not in z.read("modelDescription.xml")


def test_instantiate_reset_free_cycles_leak_nothing(fmus, tmp_path):
    import resource

    model, path = fmus["gear4"]
    host = _Host()
    ix = list(range(model.nx))
    me, _, _ = _open(path, tmp_path, cls=FMU2Model, name="me")

    def cycle():
        f, _, _ = _open(path, tmp_path, name="c")
        f.instantiate(callbacks=host.callbacks)
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        f.doStep(0.0, 0.01)
        s = f.getFMUstate()
        f.doStep(0.01, 0.01)
        f.setFMUstate(s)
        f.freeFMUstate(s)
        f.reset()
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        f.getReal(ix)
        f.terminate()
        f.freeInstance()

    for _ in range(50):
        cycle()
    assert not host.live
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    for _ in range(300):
        cycle()
        me.instantiate(callbacks=host.callbacks)
        me.fmi2FreeInstance(me.component)
    assert not host.live  # every allocation made through the callbacks was freed
    grown_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0
    assert grown_kib < 2048, grown_kib


def test_cli_writes_an_fmu(fmus, tmp_path, monkeypatch):
    from gearsym import cli

    out = tmp_path / "g.fmu"
    assert cli.main(["fmu", "--model", "gear4", "--set", "K_l=1.2", "--kind", "cs",
                     "--out", str(out)]) == 0
    assert validate_fmu(str(out)) == []
    assert cli.main(["fmu", "--model", "gear4", "--out", str(out)]) == 2  # exists


def test_cli_refuses_bad_input_in_one_line(tmp_path, capsys):
    from gearsym import cli

    assert cli.main(["fmu", "--model", "gear4", "--out", str(tmp_path / "a.zip")]) == 2
    assert cli.main(["fmu", "--model", "gear4", "--option", "backlash", "--out",
                     str(tmp_path / "a.fmu")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(e.startswith("gearsym: error: ") for e in err)


def test_cycles_under_valgrind_leak_nothing_and_touch_no_invalid_memory(fmus, tmp_path):
    """A C importer (tests/fmi2_cycles.c) runs 200 cycles, half Model Exchange, half
    Co-Simulation, with calls that must be refused; valgrind reports no leak and no invalid
    access, and every refused call logged a message."""
    import subprocess

    from fmpy import extract, read_model_description

    if shutil.which("valgrind") is None or shutil.which("cc") is None:
        pytest.skip("needs valgrind and cc")
    model, path = fmus["gear4"]
    d = Path(extract(str(path), str(tmp_path / "x")))
    guid = read_model_description(str(d)).guid
    lib = d / "binaries" / "linux64"
    exe = tmp_path / "cycles"
    subprocess.run(["cc", "-std=c99", "-O1", "-g", f"-I{d / 'sources'}",
                    str(Path(__file__).with_name("fmi2_cycles.c")), str(lib / "gear4.so"),
                    f"-Wl,-rpath,{lib}", "-o", str(exe)], check=True)
    r = subprocess.run(["valgrind", "-q", "--leak-check=full", "--show-leak-kinds=all",
                        "--errors-for-leak-kinds=all", "--error-exitcode=3", str(exe), guid,
                        "200", str(model.nx)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    # refused per cycle: 3 bad getReal (a bad value reference, a NULL array, a NULL instance)
    # plus, ME: a short derivative vector and a call in the wrong state, CS: a negative step;
    # logged: each of them except the NULL instance (nothing to log to), plus the wrong GUID
    refused, logged = 100 * (3 + 2) + 100 * (3 + 1), 100 * (2 + 2 + 1) + 100 * (2 + 1 + 1)
    assert r.stdout.split() == ["refused", str(refused), "logged", str(logged)], r.stdout
