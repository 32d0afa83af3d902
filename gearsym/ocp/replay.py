"""Replay of a piecewise-constant generator torque on the exact model, in C.

Each control interval is integrated with :func:`gearsym.simulate` on the model with the exact
(non-smooth) backlash and gated damping: ``T_m0 := u_k``, ``T_j := 0`` for the interval, the
state carried over, the built-in gust left as it is (the disturbance of the prediction). This
is exact for a piecewise-constant ``T_m``; with tabulated inputs in the generated code it
becomes one call.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model import Model
from ..simulation import simulate

__all__ = ["Replay", "replay", "separations"]


def separations(u: np.ndarray, sigma: float) -> int:
    """Drive-side separations in a sampled mesh deflection: entries into ``u <= σ`` from
    ``u > σ``."""
    c = u > sigma
    return int(np.count_nonzero(c[:-1] & ~c[1:]))


@dataclass
class Replay:
    """A trajectory of the exact model under piecewise-constant ``T_m``.

    Attributes
    ----------
    t : ndarray (n,)
        every RK4 step time.
    x : ndarray (n, nx)
        the states at ``t``.
    u_mesh, mesh_force, omega_g, T_m : ndarray (n,)
        mesh deflection, mesh force, generator speed ``−θ̇4`` and the applied torque.
    boundaries : ndarray (N+1, nx)
        the states at the interval boundaries.
    cost_terms : dict
        the objective's terms on this trajectory (trapezoidal rule on the RK4 steps).
    method : str
        ``rk4`` or ``rk4-events``.
    """

    t: np.ndarray
    x: np.ndarray
    u_mesh: np.ndarray
    mesh_force: np.ndarray
    omega_g: np.ndarray
    T_m: np.ndarray
    boundaries: np.ndarray
    cost_terms: dict[str, float]
    method: str
    sigma: float
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def cost(self) -> float:
        return float(sum(self.cost_terms.values()))

    def min_contact_margin(self) -> float:
        """``min(u) − σ`` over every step [m] (negative: the mesh left drive-side contact)."""
        return float(np.min(self.u_mesh) - self.sigma)

    def separations(self) -> int:
        return separations(self.u_mesh, self.sigma)

    def metrics(self, omega_op: float, F_op: float, Tm_op: float) -> dict[str, float]:
        """Closed-loop figures: separations, mesh-force RMS (about F_op) and peak, speed RMS
        (about ω_op), mean generator power, control effort (RMS of T_m − T_m,op)."""
        return {"separations": float(self.separations()),
                "min_contact_margin_m": self.min_contact_margin(),
                "mesh_force_rms": float(np.sqrt(np.mean((self.mesh_force - F_op) ** 2))),
                "mesh_force_peak": float(np.max(np.abs(self.mesh_force))),
                "speed_rms": float(np.sqrt(np.mean((self.omega_g - omega_op) ** 2))),
                "mean_power_W": float(np.mean(self.T_m * self.omega_g)),
                "effort_rms": float(np.sqrt(np.mean((self.T_m - Tm_op) ** 2)))}

    def to_dict(self) -> dict[str, Any]:
        return {"method": self.method, "cost": self.cost, "cost_terms": dict(self.cost_terms),
                "boundaries": self.boundaries.tolist(),
                "min_contact_margin_m": self.min_contact_margin(),
                "separations": self.separations(), "stats": dict(self.stats)}


def interval_params(model: Model, p: np.ndarray, u: float) -> np.ndarray:
    """``p`` with ``T_m0 := u``, ``T_j := 0`` (the generator torque held at ``u``)."""
    q = p.copy()
    q[model.param_names.index("T_m0")] = u
    q[model.param_names.index("T_j")] = 0.0
    return q


def advance(model: Model, p: np.ndarray, x: np.ndarray, t0: float, H: float, substeps: int,
            u: float, method: str = "rk4") -> tuple[np.ndarray, np.ndarray]:
    """One control interval of the exact model: ``(t at every step, states)``."""
    run = simulate(model, interval_params(model, p, u), t_end=t0 + H, dt=H / substeps,
                   every=1, x0=x, t0=t0, method=method)
    return run.t, run.x


def replay(model: Model, p: np.ndarray, x0: np.ndarray, t0: float, H: float, substeps: int,
           controls: np.ndarray, *, weights: dict[str, float], scales: dict[str, float],
           omega_op: float, F_op: float, Tm_op: float, u_prev: float, sigma: float,
           method: str = "rk4") -> Replay:
    """Integrate ``model`` (the exact one) under the piecewise-constant ``controls``.

    The cost terms use the problem's weights and scales; the integrals by the trapezoidal
    rule on every RK4 step.
    """
    ts, xs, ums = [], [], []
    x = np.asarray(x0, dtype=float)
    bounds = [x.copy()]
    i_w4 = model.state_names.index("theta4_dot")
    for k, uk in enumerate(np.asarray(controls, dtype=float)):
        tk = t0 + k * H
        t, X = advance(model, p, x, tk, H, substeps, float(uk), method)
        sl = slice(0 if k == 0 else 1, None)
        ts.append(t[sl])
        xs.append(X[sl])
        ums.append(np.full(len(t[sl]), uk))
        x = X[-1].copy()
        bounds.append(x.copy())
    t = np.concatenate(ts)
    X = np.concatenate(xs)
    Tm = np.concatenate(ums)
    # the step at an interval boundary belongs to the next interval for the torque
    for k in range(1, len(controls)):
        Tm[k * substeps] = controls[k]
    u_mesh = np.empty(len(t))
    F = np.empty(len(t))
    iu, iF = model.output_names.index("u"), model.output_names.index("mesh_force")
    for k, uk in enumerate(controls):
        a, b = k * substeps, (k + 1) * substeps + 1
        y = model.backend.outputs(t[a:b], X[a:b], interval_params(model, p, float(uk)))
        u_mesh[a:b], F[a:b] = y[:, iu], y[:, iF]
    wg = -X[:, i_w4]

    def integral(v: np.ndarray) -> float:
        return float(np.sum((v[1:] + v[:-1]) * np.diff(t)) / 2)

    def integral_pc(v: np.ndarray) -> float:   # a piecewise-constant integrand
        return float(np.sum(v * H))

    du = np.diff(np.concatenate([[u_prev], controls]))
    terms = {"speed": weights["speed"] * integral(((wg - omega_op) / scales["speed"]) ** 2),
             "mesh": weights["mesh"] * integral(((F - F_op) / scales["mesh"]) ** 2),
             "effort": weights["effort"] * integral_pc(((np.asarray(controls) - Tm_op)
                                                        / scales["torque"]) ** 2),
             "rate": weights["rate"] * float(np.sum((du / scales["torque"]) ** 2)) / H}
    return Replay(t=t, x=X, u_mesh=u_mesh, mesh_force=F, omega_g=wg, T_m=Tm,
                  boundaries=np.array(bounds), cost_terms=terms, method=method, sigma=sigma)
