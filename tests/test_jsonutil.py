"""One JSON encoding of complex numbers ({"re": …, "im": …}) across the package."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

import gearsym
from gearsym.commands import emit_json, to_jsonable
from gearsym.floquet import floquet_from_monodromy
from gearsym.jsonutil import complex_from_json, complex_json


@pytest.mark.parametrize("z", [1 - 2j, 3.0, np.array([1 + 1j, -2j]),
                               np.array([[1 + 2j, 3.0], [0.5j, -1.0]])])
def test_round_trip_through_json(z):
    d = json.loads(json.dumps(complex_json(z)))
    assert set(d) == {"re", "im"}
    np.testing.assert_array_equal(complex_from_json(d), z)


def test_to_jsonable_writes_complex_arrays_as_one_object():
    assert to_jsonable(np.array([1 + 2j, 3 - 1j])) == {"re": [1.0, 3.0], "im": [2.0, -1.0]}
    assert to_jsonable(np.array([np.nan + 1j])) == {"re": [None], "im": [1.0]}
    assert to_jsonable(2 - 1j) == {"re": 2.0, "im": -1.0}
    with pytest.raises(ValueError):
        complex_from_json({"real": [1.0], "imag": [0.0]})


def _keys(obj, path=""):
    """Every (path, key set) of the JSON objects in obj."""
    if isinstance(obj, dict):
        yield path, set(obj)
        for k, v in obj.items():
            yield from _keys(v, f"{path}/{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _keys(v, f"{path}[{i}]")


def _json(obj):
    buf = io.StringIO()
    emit_json(obj, file=buf)
    return json.loads(buf.getvalue())


def test_every_result_uses_the_one_encoding():
    model, params = gearsym.load_model("gear6"), gearsym.load_params("table1")
    res = gearsym.model_floquet(model, params)
    theta = 0.3
    M = np.array([[0.5 * np.cos(theta), -0.5 * np.sin(theta)],
                  [0.5 * np.sin(theta), 0.5 * np.cos(theta)]])
    generic = floquet_from_monodromy(M, 2.0)
    outputs = {"model_floquet": _json(res), "floquet_result": _json(res.result),
               "generic": _json(generic), "modes": _json(gearsym.modes(model, params)),
               "frf": _json(gearsym.frf(model, params, [0.1, 1.0]))}
    for name, d in outputs.items():
        for path, keys in _keys(d):
            assert not keys & {"real", "imag"}, (name, path)
            if keys & {"re", "im"}:  # an FRF entry also carries magnitude and phase
                assert keys == {"re", "im"} or (
                    name == "frf" and keys == {"re", "im", "magnitude", "phase_deg"}), (name, path)
    mf = outputs["model_floquet"]
    np.testing.assert_allclose(complex_from_json(mf["multipliers"]), res.multipliers)
    np.testing.assert_allclose(complex_from_json(outputs["floquet_result"]["multipliers"]),
                               res.result.multipliers)
    np.testing.assert_allclose(complex_from_json(outputs["generic"]["multipliers"]),
                               [0.5 * np.exp(1j * theta), 0.5 * np.exp(-1j * theta)])
