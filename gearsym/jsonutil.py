"""The one JSON encoding of complex numbers in gearsym: ``{"re": …, "im": …}``.

A complex array becomes ``{"re": [...], "im": [...]}`` (two nested lists of the array's
shape), a complex scalar ``{"re": x, "im": y}``. Every ``to_dict()`` of a result and the
command line's JSON output use :func:`complex_json`; :func:`complex_from_json` reads it back.
"""

from __future__ import annotations

from typing import Any

__all__ = ["complex_json", "complex_from_json"]


def complex_json(z: Any) -> dict[str, Any]:
    """``{"re": …, "im": …}`` of a complex scalar or array (arrays as nested lists).

    Parameters
    ----------
    z
        A number or anything :func:`numpy.asarray` takes.
    """
    if isinstance(z, int | float | complex):
        z = complex(z)
        return {"re": z.real, "im": z.imag}
    import numpy as np

    a = np.asarray(z)
    return {"re": a.real.tolist(), "im": a.imag.tolist()}


def complex_from_json(d: Any) -> Any:
    """The complex array (or scalar) of a :func:`complex_json` dictionary.

    Raises
    ------
    ValueError
        ``d`` is not such a dictionary.
    """
    if not (isinstance(d, dict) and set(d) == {"re", "im"}):
        raise ValueError("a complex value must be a JSON object with the keys 're' and 'im'")
    if isinstance(d["re"], int | float) and isinstance(d["im"], int | float):
        return complex(d["re"], d["im"])
    import numpy as np

    return np.asarray(d["re"], dtype=float) + 1j * np.asarray(d["im"], dtype=float)
