"""Model-layout helpers of the linear analysis.

States ``(q, q̇)`` checked, parameter and output indices with clear errors, and a parameter set
with some values changed (validated when it is a :class:`gearsym.params.Params`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from ..errors import ModelError

if TYPE_CHECKING:  # pragma: no cover
    from ..model import Model


def _n_coordinates(model: Model) -> int:
    """Number of coordinates; checks that the states are ``(q, q̇)`` in this order."""
    n = len(model.coordinates)
    expected = tuple(model.coordinates) + tuple(c + "_dot" for c in model.coordinates)
    if tuple(model.state_names) != expected or model.nx != 2 * n:
        raise ModelError(f"{model.name}: linear analysis needs states (q, q_dot) in that order, "
                         f"got {', '.join(model.state_names)}")
    return n


def _param_index(model: Model, name: str) -> int:
    try:
        return model.param_names.index(name)
    except ValueError:
        raise ModelError(f"{model.name} has no parameter {name!r}") from None


def _output_index(model: Model, name: str) -> int:
    try:
        return model.output_names.index(name)
    except ValueError:
        raise ModelError(f"{model.name} has no output {name!r} "
                         f"(outputs: {', '.join(model.output_names)})") from None


def _with(params: Mapping[str, float], **changes: float) -> Mapping[str, float]:
    replace = getattr(params, "replace", None)
    if callable(replace):
        return replace(**changes)
    return {**params, **changes}
