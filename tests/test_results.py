"""Results carry their model: saved runs and ensemble members of any option set compute every
signal of their own model, equal to the run's own signals.

The independent reference for each derived signal is the model's output function evaluated
directly (``model.outputs`` on the run's states and the model's packed parameters), not the
result object under test.
"""

from __future__ import annotations

import numpy as np
import pytest

import gearsym
from gearsym.errors import ModelError, ParameterError
from gearsym.model import ModelRef

ON_DEMAND = [
    ("gear4", {"turbine": "aero"}),
    ("gear4", {"backlash": "smooth"}),
    ("gear6", {"mesh_damping": "always", "generator": "position"}),
]


def _x0(model):
    x = np.zeros(model.nx)
    x[model.nx // 2] = 1.0  # a turbine speed (the aerodynamic torque depends on it)
    return x


@pytest.mark.parametrize(("variant", "options"), ON_DEMAND, ids=lambda v: str(v))
def test_saved_run_of_an_option_set_computes_its_own_signals(tmp_path, table1, variant,
                                                              options):
    model = gearsym.load_model(variant, options=options)
    run = gearsym.simulate(model, table1, t_end=0.5, dt=1e-3, every=10, x0=_x0(model))
    want = model.outputs(run.t, run.x, model.pack(table1))
    path = run.save(tmp_path / "run.npz")
    back = gearsym.load_run(path)
    assert back.model_ref == model.ref
    assert back.model.options == model.options
    assert back.params == run.params
    for name in model.output_names:
        np.testing.assert_array_equal(back.signal(name), want[name], err_msg=name)
        np.testing.assert_array_equal(run.signal(name), want[name], err_msg=name)


@pytest.mark.parametrize(("variant", "options"), ON_DEMAND[:2], ids=lambda v: str(v))
def test_ensemble_member_of_an_option_set_computes_its_own_signals(table1, variant, options):
    model = gearsym.load_model(variant, options=options)
    sets = [table1, table1.replace(beta=0.3)]
    ens = gearsym.simulate_ensemble(model, sets, t_end=0.5, dt=1e-3, every=10,
                                    x0=_x0(model))
    for i, ps in enumerate(sets):
        member = ens.member(i)
        assert member.model_ref == model.ref
        assert member.params == ps
        want = model.outputs(ens.t, ens.x[i], model.pack(ps))
        for name in ("u", "mesh_force", "T_t"):
            np.testing.assert_array_equal(member.signal(name), want[name], err_msg=name)


def test_switches_travel_with_the_model_into_the_saved_run(tmp_path, table1):
    model = gearsym.load_model("gear4-paper", switches={"err_helix18": 0, "err_kr": 0})
    run = gearsym.simulate(model, table1, t_end=0.2, dt=1e-3, every=10)
    back = gearsym.load_run(run.save(tmp_path / "run.npz"))
    assert back.model.switches == model.switches
    assert back.model.switches["err_helix18"] == 0.0 and back.model.switches["err_mr"] == 1.0
    np.testing.assert_array_equal(back.signal("mesh_force"), run.signal("mesh_force"))
    # the repaired switches change the run: the model reference is not decoration
    printed = gearsym.simulate("gear4-paper", table1, t_end=0.2, dt=1e-3, every=10)
    assert not np.array_equal(printed.x, run.x)


def test_model_ref_round_trips_through_json_and_reloads_the_same_model():
    model = gearsym.load_model("gear4-paper", switches={"err_ste": 0})
    d = model.ref.to_dict()
    again = ModelRef.from_dict(d).load()
    assert again.ref == model.ref
    assert again.switches["err_ste"] == 0.0


@pytest.mark.parametrize("bad", [{"err_kr": 0.5}, {"err_kr": 7}, {"err_kr": True},
                                 {"nope": 0}])
def test_switch_values_other_than_0_or_1_are_refused(bad):
    with pytest.raises(ModelError, match="switch"):
        gearsym.load_model("gear4-paper", switches=bad)


def test_a_switch_in_a_parameter_mapping_is_refused_with_a_hint(table1):
    with pytest.raises(ParameterError, match="switch of gear4-paper"):
        gearsym.simulate("gear4-paper", {**table1.to_dict(), "err_kr": 0}, t_end=0.1,
                         dt=1e-3)


def test_a_plain_mapping_is_validated_like_a_parameter_set(table1):
    bad = {**table1.to_dict(), "K_m0": -5.0}
    del bad["K_l"]
    bad["K_mO"] = 1.0
    with pytest.raises(ParameterError) as err:
        gearsym.simulate("gear4", bad, t_end=0.1, dt=1e-3)
    msg = str(err.value)
    assert "K_mO" in msg and "did you mean 'K_m0'" in msg
    assert "missing parameter: K_l" in msg and "K_m0 = -5 must be nonnegative" in msg


@pytest.mark.parametrize("params", [None, 3.0, ["table1"]])
def test_parameters_of_the_wrong_kind_are_a_clear_error(params):
    with pytest.raises(ParameterError, match="parameter"):
        gearsym.simulate("gear4", params, t_end=0.1, dt=1e-3)


def test_a_set_name_is_accepted_as_parameters(table1):
    a = gearsym.simulate("gear4", "table1", t_end=0.1, dt=1e-3)
    b = gearsym.simulate("gear4", table1, t_end=0.1, dt=1e-3)
    np.testing.assert_array_equal(a.x, b.x)


# ---------------------------------------------------------------------------------------------
# the C ABI version
# ---------------------------------------------------------------------------------------------
def _copy_generated(tmp_path, edit_header=None):
    import shutil

    from gearsym import _manifest

    d = tmp_path / "generated"
    shutil.copytree(_manifest.generated_dir(), d)
    if edit_header:
        h = d / "gear4.h"
        h.write_text(edit_header(h.read_text()))
    return d


def test_a_library_of_another_abi_version_is_refused(tmp_path):
    from gearsym import _manifest
    from gearsym.backend import open_backend

    d = _copy_generated(tmp_path, lambda s: s.replace("#define GEAR4_ABI_VERSION 4",
                                                      "#define GEAR4_ABI_VERSION 99"))
    entry = _manifest.manifest()["variants"]["gear4"]
    with pytest.raises(ModelError, match="C ABI version 99, expected 4") as err:
        open_backend("c", entry, d)
    assert "\n" not in str(err.value)


def test_artifacts_of_another_abi_version_are_refused_from_the_cli(tmp_path):
    import json
    import subprocess
    import sys

    d = _copy_generated(tmp_path)
    man = json.loads((d / "manifest.json").read_text())
    man["c_abi"]["version"] = 1
    (d / "manifest.json").write_text(json.dumps(man))
    import os

    env = dict(os.environ, GEARSYM_GENERATED=str(d))
    r = subprocess.run([sys.executable, "-m", "gearsym", "simulate", "--t-end", "1"],
                       env=env, capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0
    assert "ABI version 1" in r.stderr and "gearsym derive" in r.stderr
