"""An optimal-control problem of the generator torque, as data (JSON round trip).

The control is the generator torque ``T_m``, piecewise constant on ``intervals`` equal
intervals of the horizon ``[t0, t0 + horizon]``; the disturbance is the first input
(``T_t``, or ``v_wind`` with the aerodynamic turbine) from any source of the inputs package
— default the parameter set's built-in gust ``T_1 + T_0 sin(2π f_i t)``; a table (CSV, NPZ,
OpenFAST, turbulent wind) or an IEC gust, stored completely in the problem's JSON
(:mod:`gearsym.ocp.disturbance`). The
prediction model is the model with smooth backlash of width ``epsilon``; the replay model
(:mod:`gearsym.ocp.replay`) is the same model with the exact backlash.

Objective (each term reported separately)::

    J = ∫ w_speed ((ω_g − ω_op)/s_speed)² + w_mesh ((F − F_op)/s_mesh)²
          + w_effort ((T_m − T_m,op)/s_torque)² dt
        + w_rate Σ_k ((T_m,k − T_m,k−1)/s_torque)² / H

with ``ω_g = −θ̇4`` the generator speed, ``F`` the mesh force, ``H`` the control interval;
the reference values are those of the operating point (:func:`gearsym.linear.operating_point`)
and ``T_m,−1`` is ``u_prev`` (default the operating point's ``T_m0``).
"""

from __future__ import annotations

import copy
import json
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["DEFAULT_SCALES", "DEFAULT_WEIGHTS", "Problem", "TERMS"]

#: cost terms, in report order
TERMS = ("speed", "mesh", "effort", "rate")
DEFAULT_WEIGHTS = {"speed": 1.0, "mesh": 0.01, "effort": 0.1, "rate": 0.01}
#: speed [rad/s], mesh force [N], torque [N m]
DEFAULT_SCALES = {"speed": 1.0, "mesh": 1.0, "torque": 1.0}
TRANSCRIPTIONS = ("shooting", "collocation")


@dataclass
class Problem:
    """A generator-torque optimal-control problem (see the module docstring).

    Attributes
    ----------
    model : str
        variant (``gear6``, ``gear4``); options in ``options`` (backlash is set by the layer:
        smooth for the prediction, exact for the replay).
    params : dict
        the complete physical parameter set (name -> value); ``epsilon`` is the smoothing width.
    switches : dict
        printed-error switches (``gear4-paper``).
    horizon, intervals, t0 : float, int, float
        ``[t0, t0 + horizon]`` in ``intervals`` control intervals.
    substeps : int
        RK4 steps per control interval (shooting, and the replay's step).
    transcription : str
        ``shooting`` (direct multiple shooting, RK4 substeps) or ``collocation`` (Radau).
    degree, elements : int
        collocation degree and finite elements per control interval.
    x0 : list of float or None
        initial state in state order (None: the operating point).
    u_prev : float or None
        control before ``t0`` for the rate term and limit (None: the operating point's).
    weights, scales : dict
        objective weights (``speed``, ``mesh``, ``effort``, ``rate``) and scales
        (``speed``, ``mesh``, ``torque``).
    T_min, T_max : float or None
        torque bounds [N m] (``T_max`` None: 3 × the operating point's ``T_m0``).
    rate_max : float or None
        rate limit |ΔT_m|/H [N m/s] (None: none).
    rattle_free : bool
        path constraint ``u ≥ σ + margin`` (drive-side contact) at every RK4 step /
        collocation point.
    margin : float
        contact margin [m].
    disturbance : dict
        the first input's source as data (:func:`gearsym.ocp.disturbance.to_spec`): given as
        ``"builtin"``, a number, a :class:`~gearsym.inputs.PiecewisePolynomial`, a
        :class:`~gearsym.inputs.wind.Gust` or a specification dict, stored as the dict.
    params_name : str
        the name of the parameter set the values came from (a label).
    """

    model: str = "gear6"
    params: dict[str, float] = field(default_factory=dict)
    options: dict[str, str] = field(default_factory=dict)
    switches: dict[str, float] = field(default_factory=dict)
    horizon: float = 2.0
    intervals: int = 40
    t0: float = 0.0
    substeps: int = 25
    transcription: str = "shooting"
    degree: int = 3
    elements: int = 5
    x0: list[float] | None = None
    u_prev: float | None = None
    weights: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_WEIGHTS))
    scales: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_SCALES))
    T_min: float = 0.0
    T_max: float | None = None
    rate_max: float | None = 200.0
    rattle_free: bool = False
    margin: float = 0.0
    disturbance: Any = field(default_factory=lambda: {"kind": "builtin"})
    params_name: str = "custom"

    def __post_init__(self) -> None:
        problems = []
        if self.transcription not in TRANSCRIPTIONS:
            problems.append(f"transcription {self.transcription!r} (known: shooting, "
                            f"collocation)")
        for name in ("horizon",):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
                problems.append(f"{name} = {v!r} must be a positive number")
        for name in ("intervals", "substeps", "degree", "elements"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                problems.append(f"{name} = {v!r} must be a positive integer")
        if isinstance(self.degree, int) and self.degree > 9:
            problems.append(f"degree = {self.degree} (at most 9)")
        unknown = set(self.weights) - set(TERMS)
        if unknown:
            problems.append(f"unknown objective terms {sorted(unknown)} (known: "
                            f"{', '.join(TERMS)})")
        if any((not np.isfinite(v)) or v < 0 for v in self.weights.values()):
            problems.append("objective weights must be finite and >= 0")
        if any((not np.isfinite(v)) or v <= 0 for v in self.scales.values()):
            problems.append("objective scales must be finite and > 0")
        if self.T_max is not None and self.T_max <= self.T_min:
            problems.append(f"T_max = {self.T_max} must exceed T_min = {self.T_min}")
        if self.rate_max is not None and not self.rate_max > 0:
            problems.append(f"rate_max = {self.rate_max} must be > 0 (or None)")
        if not np.isfinite(self.margin):
            problems.append("margin must be finite")
        if problems:
            raise InputError("OCP problem: " + "; ".join(problems))
        from .disturbance import to_spec

        self.disturbance = to_spec(self.disturbance)
        self.weights = {**DEFAULT_WEIGHTS, **{k: float(v) for k, v in self.weights.items()}}
        self.scales = {**DEFAULT_SCALES, **{k: float(v) for k, v in self.scales.items()}}

    # ------------------------------------------------------------------ construction
    @classmethod
    def create(cls, model: str = "gear6", params: Any = "table1", **kw: Any) -> Problem:
        """A problem from a parameter-set name, file, ``Params`` or mapping (validated)."""
        from ..params import Params, load_params

        ps = params if isinstance(params, Params) else (
            load_params(params) if isinstance(params, str) else Params(params, name="custom"))
        return cls(model=model, params={k: float(v) for k, v in ps.items()},
                   params_name=getattr(ps, "name", "custom"), **kw)

    def replace(self, **changes: Any) -> Problem:
        """A copy with some fields changed (validated again)."""
        d = copy.deepcopy(asdict(self))
        d.update(changes)
        return Problem(**d)

    @property
    def control_interval(self) -> float:
        return self.horizon / self.intervals

    @property
    def step(self) -> float:
        """The RK4 step of the shooting transcription and of the replay [s]."""
        return self.control_interval / self.substeps

    def boundaries(self) -> np.ndarray:
        """The interval boundaries ``t0 + k H``, k = 0..N."""
        return self.t0 + self.control_interval * np.arange(self.intervals + 1)

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (the complete definition)."""
        d = asdict(self)
        d["kind"] = "gearsym-ocp-problem"
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Problem:
        """The problem of :meth:`to_dict` (also accepts a saved solution's ``problem``)."""
        if not isinstance(d, Mapping):
            raise InputError("an OCP problem must be a JSON object")
        if "problem" in d and isinstance(d["problem"], Mapping):
            d = d["problem"]
        names = {f.name for f in fields(cls)}
        unknown = set(d) - names - {"kind", "state_names"}
        if unknown:
            raise InputError(f"OCP problem: unknown fields {sorted(unknown)}")
        try:
            return cls(**{k: v for k, v in d.items() if k in names})
        except TypeError as err:
            raise InputError(f"OCP problem: {err}") from None

    @classmethod
    def load(cls, path: str | Path) -> Problem:
        """Read a problem (or a saved solution holding one) from a JSON file."""
        try:
            d = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise InputError(f"cannot read the problem file {path}: {err}") from None
        return cls.from_dict(d)
