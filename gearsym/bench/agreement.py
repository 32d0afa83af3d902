"""The agreement check: every contender is compared with gearsym before it is timed."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .config import ADAPTIVE_RTOL, DT, NX, RK4_RTOL
from .contender import Contender
from .native import ptr


@dataclass
class Agreement:
    """The agreement check of one contender against its reference."""

    key: str
    reference: str
    n_steps: int
    error: float
    tolerance: float

    @property
    def ok(self) -> bool:
        return bool(np.isfinite(self.error) and self.error <= self.tolerance)

    def to_dict(self) -> dict[str, Any]:
        return {"key": self.key, "reference": self.reference, "n_steps": self.n_steps,
                "error": self.error, "tolerance": self.tolerance, "ok": self.ok}


def trajectory_error(x: np.ndarray, ref: np.ndarray) -> float:
    """max |x − ref| / max|ref| per state, over the rows (and members) of ``x``.

    A shape mismatch or a non-finite value gives ``inf``.
    """
    x = np.asarray(x, dtype=float)
    ref = np.asarray(ref, dtype=float)
    if x.shape[-2:] != ref.shape:
        return math.inf
    scale = np.maximum(np.max(np.abs(ref), axis=0), 1e-300)
    with np.errstate(invalid="ignore", over="ignore"):
        err = np.abs(x - ref) / scale
    if not np.all(np.isfinite(err)):
        return math.inf
    return float(err.max())


def reference_trajectories(model: Any, p: np.ndarray, n_steps: int,
                           every: int) -> dict[str, np.ndarray]:
    """gearsym's RK4 trajectory and a tight DOP853 reference (rtol 1e-12) over ``n_steps``."""
    from ..simulation import simulate

    x = np.zeros(NX)
    out = np.empty((n_steps // every + 1, NX))
    done = model.cfunc("rk4")(0.0, DT, n_steps, every, ptr(x), ptr(p), ptr(out), 0, None)
    if done != n_steps:
        raise RuntimeError(f"gearsym's RK4 stopped after {done} of {n_steps} steps")
    run = simulate(model, p, t_end=n_steps * DT, dt=DT, every=every, method="dop853",
                   rtol=1e-12, atol=1e-14)
    return {"rk4": out, "adaptive": run.x}


def check_agreement(contenders: Sequence[Contender], references: Mapping[str, np.ndarray],
                    n_steps: int, every: int) -> list[Agreement]:
    """Run each contender over ``n_steps`` and compare it with its reference.

    The fixed-step contenders are compared with gearsym's RK4 (tolerance
    :data:`~gearsym.bench.config.RK4_RTOL`), SciPy's adaptive methods with gearsym's DOP853 at
    rtol 1e-12 (:data:`~gearsym.bench.config.ADAPTIVE_RTOL`).
    """
    out = []
    for c in contenders:
        try:
            x = c.trajectory(n_steps, every)
        except Exception:  # noqa: BLE001 - a crashing contender does not agree
            x = np.full((1, NX), np.nan)
        if c.kind == "adaptive":
            ref, tol, name = references["adaptive"], ADAPTIVE_RTOL, "gearsym DOP853 rtol 1e-12"
        else:
            ref, tol, name = references["rk4"], RK4_RTOL, "gearsym RK4"
        out.append(Agreement(c.key, name, n_steps, trajectory_error(x, ref), tol))
    return out
