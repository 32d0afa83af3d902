"""Units of states, outputs and parameters (axis labels) against the declared dimensions."""

from __future__ import annotations

import re

import pytest

import gearsym
from gearsym import _manifest
from gearsym.units import label, unit

# SI base dimensions (mass, length, time) of the unit symbols the labels use
_BASE = {"kg": (1, 0, 0), "m": (0, 1, 0), "s": (0, 0, 1), "N": (1, 1, -2), "J": (1, 2, -2),
         "W": (1, 2, -3), "Hz": (0, 0, -1), "rad": (0, 0, 0)}


def _dims(text: str) -> tuple[int, int, int]:
    """(mass, length, time) exponents of a unit such as 'N m s/rad' or 'kg m^2'."""
    total = [0, 0, 0]
    num, _, den = text.partition("/")
    for part, sign in ((num, 1), (den, -1)):
        for tok in part.split():
            m = re.fullmatch(r"([A-Za-z]+)(?:\^(-?\d+))?", tok)
            assert m and m.group(1) in _BASE, f"unknown unit token {tok!r} in {text!r}"
            p = int(m.group(2) or 1) * sign
            for k in range(3):
                total[k] += _BASE[m.group(1)][k] * p
    return tuple(total)


@pytest.mark.parametrize("entry", _manifest.parameter_table(), ids=lambda e: e["name"])
def test_parameter_units_have_the_declared_dimension(entry):
    u = unit(entry["name"])
    declared = entry["dimension"]
    want = tuple(int(declared.get(k, 0)) for k in ("mass", "length", "time"))
    got = _dims(u) if u else (0, 0, 0)
    assert got == want, (entry["name"], u, declared)


def test_state_and_output_units():
    m = gearsym.load_model("gear6")
    assert [unit(n) for n in m.state_names] == ["rad"] * 4 + ["m"] * 2 + ["rad/s"] * 4 + [
        "m/s"] * 2
    for name in m.output_names:  # energies J, powers W, forces N, torques N m, …
        assert unit(name), name
    assert label("mesh_force") == "mesh_force [N]" and label("contact") == "contact"
    assert unit("no_such_name") == ""
