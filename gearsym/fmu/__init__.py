"""FMI 2.0 export: a gearsym model as a Functional Mock-up Unit (Model Exchange and
Co-Simulation in one archive).

>>> import gearsym
>>> from gearsym.fmu import build_fmu
>>> model = gearsym.load_model("gear4")                      # doctest: +SKIP
>>> build_fmu(model, gearsym.load_params("table1"), "gear4.fmu")   # doctest: +SKIP

Modules: :mod:`~gearsym.fmu.description` (``modelDescription.xml`` and the value-reference
layout), :mod:`~gearsym.fmu.package` (sources, compilation, the archive); the C wrapper is the
template ``fmi2.c`` next to them, compiled with the FMI 2.0 headers of ``fmi2/``
(BSD-2-Clause, Modelica Association; licence in ``fmi2/LICENSE.txt``).
"""

from __future__ import annotations

from .package import KINDS, build_fmu

__all__ = ["KINDS", "build_fmu"]
