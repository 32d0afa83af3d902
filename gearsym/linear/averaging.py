"""The averaged (autonomous) and the periodic parameter vectors (see :mod:`gearsym.linear`).

The operating point and the linearisation use every excitation at its mean (gust,
transmission error and back-EMF amplitudes zero, the mesh stiffness at its mean
``K_m0 + K_0/2``); the Floquet analysis keeps the mesh stiffness fluctuation ``K_0``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from .layout import _param_index

if TYPE_CHECKING:  # pragma: no cover
    from ..model import Model

#: excitation amplitudes set to zero in the averaged and in the periodic system
EXCITATION_AMPLITUDES = ("T_0", "e_0", "T_j")


def averaged_parameters(model: Model, params: Mapping[str, float] | np.ndarray) -> np.ndarray:
    """Parameter vector of the averaged, autonomous system.

    ``T_0 = e_0 = T_j = 0`` (gust, transmission error and back-EMF at their means) and the
    mesh stiffness at its mean: ``K_m0 → K_m0 + K_0/2``, ``K_0 → 0``.

    Parameters
    ----------
    model
        A loaded model.
    params
        Parameter set (anything :meth:`gearsym.model.Model.pack` takes; the printed-error
        switches of ``gear4-paper`` come from the model).

    Returns
    -------
    ndarray, shape (model.np,)
    """
    p = model.pack(params).copy()
    ik0, ikm = _param_index(model, "K_0"), _param_index(model, "K_m0")
    p[ikm] += 0.5 * p[ik0]
    p[ik0] = 0.0
    for name in EXCITATION_AMPLITUDES:
        if name in model.param_names:
            p[model.param_names.index(name)] = 0.0
    return p


def periodic_parameters(model: Model, params: Mapping[str, float] | np.ndarray) -> np.ndarray:
    """Parameter vector of the periodic system of the Floquet analysis.

    As :func:`averaged_parameters` but with the mesh stiffness fluctuation kept
    (``K_m0``, ``K_0`` as given): only ``T_0 = e_0 = T_j = 0``.
    """
    p = model.pack(params).copy()
    for name in EXCITATION_AMPLITUDES:
        if name in model.param_names:
            p[model.param_names.index(name)] = 0.0
    return p
