"""Model inputs: tabulated series, file readers, IEC wind events, reference controllers.

Every open-loop input source becomes a :class:`~gearsym.inputs.table.PiecewisePolynomial`
(breakpoints and local cubic coefficients, Horner form), the one representation the
simulation loops evaluate. Modules:

- :mod:`~gearsym.inputs.table` — the table, its constructors from samples and functions;
- :mod:`~gearsym.inputs.files` — CSV and NPZ series, ``NAME=FILE[:COLUMN]`` selections;
- :mod:`~gearsym.inputs.openfast` — channels of OpenFAST text output (``.out``) in SI units;
- :mod:`~gearsym.inputs.wind` — IEC 61400-1 EOG and ECD gusts, Kaimal turbulent wind;
- :mod:`~gearsym.inputs.controllers` — reference generator-torque controllers (closed loop).

Input names (binding): ``T_t`` turbine torque [N m] on θ1, ``T_m`` generator torque [N m] on
θ4 (positive brakes the generator, like ``T_m0``), ``v_wind`` [m/s] with the aerodynamic
turbine option. An input replaces its whole built-in signal.
"""

from __future__ import annotations

from .table import KINDS, PiecewisePolynomial, from_function, from_samples

__all__ = ["KINDS", "PiecewisePolynomial", "from_function", "from_samples"]
