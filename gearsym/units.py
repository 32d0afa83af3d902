"""SI units of the states, outputs and parameters, for axis labels and tables.

Example
-------
>>> from gearsym.units import label, unit
>>> unit("theta4_dot"), label("mesh_force"), label("beta"), label("K_l")
('rad/s', 'mesh_force [N]', 'beta [rad]', 'K_l [N m/rad]')
"""

from __future__ import annotations

import re

__all__ = ["unit", "label"]

_OUTPUTS = {
    "u": "m", "u_dot": "m/s", "mesh_force": "N", "K_m": "N/m", "T_t": "N m", "T_m": "N m",
    "lambda2": "N", "lambda3": "N", "E_kin": "J", "E_pot": "J", "P_ext": "W", "P_diss": "W",
    "P_explicit": "W", "contact": "",
}
#: parameters whose manifest unit is "1" but that are angles
_ANGLES = {"beta"}


def unit(name: str) -> str:
    """The SI unit of a state, model output or parameter (``""`` if dimensionless/unknown)."""
    m = re.fullmatch(r"(theta|x)(\d+)(_dot)?", name)
    if m:
        base = "rad" if m.group(1) == "theta" else "m"
        return base + ("/s" if m.group(3) else "")
    if name in _OUTPUTS:
        return _OUTPUTS[name]
    if name in _ANGLES:
        return "rad"
    from . import _manifest

    for entry in _manifest.parameter_table():
        if entry["name"] == name:
            # the description states the engineering unit ("[N m/rad]"); the manifest's
            # "unit" is its SI base form ("kg m^2 s^-2"), which cannot tell N m from N m/rad
            m = re.search(r"\[([^\]]+)\]", str(entry.get("description", "")))
            if m and m.group(1) != "-":
                return m.group(1)
            u = str(entry.get("unit", ""))
            return "" if u == "1" else u
    return ""


def label(name: str) -> str:
    """``name [unit]``, or ``name`` when it has no unit."""
    u = unit(name)
    return f"{name} [{u}]" if u else name
