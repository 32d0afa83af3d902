"""The manifest's ``signals`` (units) and ``options`` (model option schema).

References: the parameters' declared SI dimensions (the manifest's parameter table), the
dimension of each output expression of the derivation (``derivation.dimensions``), the
runtime's axis labels (``gearsym.units``), and the ``Options`` dataclass of the derivation.
"""

from __future__ import annotations

import dataclasses

import pytest
import sympy as sp
from sympy.physics.units import time

from gearsym import _manifest
from gearsym.units import unit


def _signals() -> dict:
    return _manifest.manifest()["signals"]


def test_every_state_parameter_and_output_has_a_unit():
    signals = _signals()
    for name, entry in _manifest.manifest()["variants"].items():
        for n in [*entry["states"], *entry["params"], *entry["outputs"]]:
            assert set(signals[n]) == {"unit", "si"}, (name, n)
    for p in _manifest.parameter_table():  # the optional parameters of on-demand option sets
        assert p["name"] in signals


def test_signal_units_are_the_runtime_labels():
    """The engineering units are those the runtime labels axes with today."""
    for n, s in _signals().items():
        assert s["unit"] == unit(n), n


def test_parameter_si_unit_is_the_declared_dimension():
    """The SI form of each engineering unit ("N m/rad" -> "kg m^2 s^-2") is the dimension
    declared for the parameter; a switch of gear4-paper is dimensionless."""
    signals = _signals()
    for p in _manifest.parameter_table():
        assert signals[p["name"]]["si"] == p["unit"], p["name"]
    for entry in _manifest.manifest()["variants"].values():
        for sw in entry["switches"]:
            assert signals[sw["name"]] == {"unit": "", "si": "1"}


def test_state_units():
    signals = _signals()
    for q, (u, si) in {"theta1": ("rad", "1"), "theta4": ("rad", "1"), "x2": ("m", "m")}.items():
        assert signals[q] == {"unit": u, "si": si}
    assert signals["theta3_dot"] == {"unit": "rad/s", "si": "s^-1"}
    assert signals["x3_dot"] == {"unit": "m/s", "si": "m s^-1"}


@pytest.mark.parametrize("variant", ["gear4", "gear6", "gear4-paper"])
def test_output_units_have_the_dimension_of_the_expression(variant):
    from gearsym.derivation import dimensions as dm
    from gearsym.derivation import symbols as sy
    from gearsym.derivation.physics import Options
    from gearsym.derivation.spec import build_spec, lower

    spec = build_spec(variant, Options())
    lo = lower(spec)
    nq = len(spec.states) // 2
    dims: dict = {sy.P[n]: d for n, d in sy.DIMENSION.items()}
    for s in spec.states[:nq]:
        dims[s] = sy.COORD_DIMENSION[str(s)]
    for s, q in zip(spec.states[nq:], spec.states[:nq], strict=True):
        dims[s] = sy.COORD_DIMENSION[str(q)] / time
    dims |= {sp.Symbol(sw.name, real=True): 1 for sw in spec.switches}
    dims[sy.t] = time
    signals = _signals()
    for n, expr in lo.outputs_plain.items():
        d = dm.dimension_of(expr, dims)
        assert d is not None, n
        assert str(d) == signals[n]["si"], (n, str(d), signals[n])


def test_option_schema_is_the_derivations_options():
    from gearsym.derivation.physics import Options

    schema = _manifest.manifest()["options"]
    fields = dataclasses.fields(Options)
    assert sorted(schema) == sorted(f.name for f in fields)
    for f in fields:
        s = schema[f.name]
        assert set(s) == {"values", "default", "description"} and s["description"]
        assert s["default"] == f.default == s["values"][0]
        for v in s["values"]:
            assert getattr(Options(**{f.name: v}), f.name) == v  # each value is accepted
        with pytest.raises(ValueError):
            Options(**{f.name: "no-such-value"})
    for entry in _manifest.manifest()["variants"].values():
        assert sorted(entry["options"]) == sorted(schema)
        for k, v in entry["options"].items():
            assert v in schema[k]["values"]
