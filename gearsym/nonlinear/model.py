"""The nonlinear diagnostics of :mod:`gearsym.nonlinear` applied to a gearsym model.

- :func:`model_lyapunov`: Lyapunov exponents with the tangent vectors advanced by the
  backend's variational RK4 (the generated Jacobian in C, ``<v>_rk4_monodromy``, over each
  renormalisation interval: ``Q ← Φ(t, t + τ) Q``) — the linearisation of the same RK4 map the
  state follows;
- :func:`excitation_period`: the common period of the model's excitations (the stroboscopic
  period of a Poincaré section);
- :func:`model_section`: the stroboscopic section of a run;
- :func:`bifurcation`: Poincaré samples of a signal against a swept parameter, forward and
  backward, the state continued along the sweep (so hysteresis and coexisting orbits show).

Across the backlash. The mesh stiffness force K_m f(u) is continuous in the state, so its
kinks need no correction; the gated mesh damping C_m h(u) u̇ jumps by C_m u̇ where the teeth
meet, and the exact variational equations then need a saltation matrix at each contact
change. The tangent vectors here are advanced by the RK4 linearisation without it, so the
exponents are exact for a mesh in permanent contact (or ``C_m = 0`` with ``mesh_damping =
"gated"``), and carry an error of relative size about 2ζ_mesh per contact change otherwise
(:mod:`gearsym.nonlinear.lyapunov` derives it); the result says how many contact changes the
run had (``stats["contact_changes"]``) so that a user can judge. A test checks the contact
case against the eigenvalues of the linearisation.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np

from ..errors import InputError, SimulationError
from ..fileio import save_figure
from ..model import Model, ModelRef, as_model
from ..params import Params
from .lyapunov import LyapunovResult, lyapunov_spectrum
from .poincare import PoincareSection, stroboscopic_section

__all__ = ["Bifurcation", "ModelLyapunov", "bifurcation", "excitation_period",
           "model_lyapunov", "model_section"]


def excitation_period(model: Model | str, params: Any, max_denominator: int = 1000) -> float:
    """The common period [s] of every excitation that is switched on.

    K_m(t) = K_m0 + K_0 sin²(2π f_m t) has the period 1/(2 f_m); e(t) 1/f_e, the gust 1/f_i,
    the back-EMF ripple 2π/w_j (time option). Periods whose ratios are not rational with a
    denominator up to ``max_denominator`` have no common period: an error says so (give the
    period explicitly).
    """
    model = as_model(model)
    ps = model.as_params(params)
    periods = {}
    if ps.get("K_0", 0.0) and ps.get("f_m", 0.0) > 0:
        periods["K_m (1/(2 f_m))"] = 1.0 / (2.0 * ps["f_m"])
    if ps.get("e_0", 0.0) and ps.get("f_e", 0.0) > 0:
        periods["e (1/f_e)"] = 1.0 / ps["f_e"]
    if ps.get("T_0", 0.0) and ps.get("f_i", 0.0) > 0:
        periods["gust (1/f_i)"] = 1.0 / ps["f_i"]
    if ps.get("T_j", 0.0) and ps.get("w_j", 0.0) > 0 and model.options.get("generator") == "time":
        periods["back-EMF (2 pi/w_j)"] = 2.0 * math.pi / ps["w_j"]
    if not periods:
        raise InputError("the model has no periodic excitation switched on: give the period")
    base = min(periods.values())
    lcm = Fraction(1)
    for name, T in periods.items():
        r = Fraction(T / base).limit_denominator(max_denominator)
        if abs(float(r) * base - T) > 1e-9 * T:
            raise InputError(f"the excitation periods are incommensurate ({name} = {T:.6g} s "
                             f"against {base:.6g} s): no common period; give the period "
                             f"(e.g. --period {base:.6g}) or switch that excitation off")
        lcm = Fraction(math.lcm(lcm.numerator, r.numerator),
                       math.gcd(lcm.denominator, r.denominator))
    return float(lcm) * base


def _tangent_step(model: Model, p: np.ndarray, dt: float, counter: dict[str, int]) -> Any:
    sigma = float(p[model.param_names.index("sigma")]) if "sigma" in model.param_names else 0.0

    def step(t: float, x: np.ndarray, Q: np.ndarray, interval: float
             ) -> tuple[np.ndarray, np.ndarray]:
        n = int(round(interval / dt))
        xT, M, done = model.backend.monodromy(t, interval, n, np.ascontiguousarray(x), p)
        if done < n:
            raise SimulationError(f"the variational equations became non-finite at "
                                  f"t = {t + done * dt:.6g} s")
        u0 = model.backend.mesh_u(t, interval, np.vstack([x, xT]), p)
        counter["contact_changes"] += int(contact_changed(u0, sigma))
        return xT, M @ Q

    return step


@dataclass
class ModelLyapunov:
    """Lyapunov exponents of a model: the :class:`LyapunovResult` with its model and
    parameter set, the step, and the number of contact changes the run went through (where
    the gated damping's missing saltation makes the exponents approximate)."""

    result: LyapunovResult
    model: ModelRef
    params: Params
    dt: float
    contact_changes: int

    @property
    def exponents(self) -> np.ndarray:
        return self.result.exponents

    @property
    def largest(self) -> float:
        return self.result.largest

    def to_dict(self) -> dict[str, Any]:
        return {**self.result.to_dict(), "model": self.model.to_dict(),
                "params": self.params.to_dict(), "dt": self.dt,
                "contact_changes": self.contact_changes}

    def plot(self, path: str | None = None) -> Any:
        return self.result.plot(path)


def contact_changed(u: np.ndarray, sigma: float) -> bool:
    """Whether the mesh deflections ``u[0]`` and ``u[1]`` (an interval's ends) lie on different
    contact sides (drive ``u > sigma``, gap, back ``u < -sigma``): where the gated damping
    jumps. Without backlash (``sigma <= 0``) the teeth always touch and nothing jumps."""
    if sigma <= 0:
        return False
    side = np.sign(np.where(np.abs(u) > sigma, u, 0.0))
    return bool(side[0] != side[1])


def model_lyapunov(model: Model | str, params: Any, *, t_end: float, dt: float = 1e-3,
                   renorm: float | None = None, transient: float = 0.0, x0: Any = None,
                   t0: float = 0.0, n_exponents: int | None = 1, seed: int = 0
                   ) -> ModelLyapunov:
    """Lyapunov exponents of ``model`` (Benettin; the tangent vectors advanced by the
    backend's variational RK4, see the module docstring).

    Parameters
    ----------
    model, params
        the model and its parameter set (anything :meth:`~gearsym.model.Model.pack` takes).
    t_end, dt, renorm, transient, t0, n_exponents, seed
        as :func:`gearsym.nonlinear.lyapunov_spectrum` (``renorm`` defaults to ``100 dt``);
        ``n_exponents=None`` gives the full spectrum.
    x0
        initial state (default: rest).
    """
    model = as_model(model)
    from ..simulation import _x0

    p = model.pack(params)
    x = _x0(model, x0)
    renorm = 100 * dt if renorm is None else float(renorm)
    if not (dt > 0 and renorm > 0):
        raise InputError("dt and renorm must be positive")
    if abs(renorm / dt - round(renorm / dt)) > 1e-9 * renorm / dt:
        raise InputError(f"renorm = {renorm:g} s must be a whole number of steps dt = {dt:g} s")
    counter = {"contact_changes": 0}
    res = lyapunov_spectrum(None, None, x, t_end=t_end, t0=t0, transient=transient,
                            renorm=renorm, n_exponents=n_exponents, seed=seed,
                            tangent_step=_tangent_step(model, p, dt, counter))
    return ModelLyapunov(res, model.ref, model.as_params(params), dt,
                         counter["contact_changes"])


def model_section(run: Any, period: float | None = None, signals: list[str] | None = None,
                  discard: float = 0.0) -> PoincareSection:
    """Stroboscopic section of a :class:`~gearsym.run.Run` at ``period`` (default: the
    model's :func:`excitation_period`) of the given signals (default: the rates, which stay
    bounded in a rotating drivetrain)."""
    period = excitation_period(run.model, run.params) if period is None else float(period)
    names = list(signals) if signals else list(run.state_names[len(run.state_names) // 2:])
    data = np.column_stack([run.signal(n) for n in names])
    return stroboscopic_section(run.t, data, period, t0=float(run.t[0]), discard=discard,
                                names=names)


@dataclass
class Bifurcation:
    """Poincaré samples of a signal against a swept parameter.

    Attributes
    ----------
    parameter, signal : str
    values : ndarray
        the swept values, in sweep order (forward, then backward if asked).
    direction : ndarray of str
        ``"forward"`` or ``"backward"`` per value.
    samples : list of ndarray
        the section samples of ``signal`` at each value (after the settling time).
    model : ModelRef
    params : Params
    failed : list of dict
        values at which the run diverged, with the message.
    """

    parameter: str
    signal: str
    values: np.ndarray
    direction: np.ndarray
    samples: list[np.ndarray]
    model: ModelRef
    params: Params
    period: float
    failed: list[dict[str, Any]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {"parameter": self.parameter, "signal": self.signal, "period": self.period,
                "values": self.values.tolist(), "direction": self.direction.tolist(),
                "samples": [s.tolist() for s in self.samples], "failed": self.failed,
                "model": self.model.to_dict(), "params": self.params.to_dict()}

    def plot(self, path: str | None = None) -> Any:
        """The diagram: every sample against its parameter value (forward and backward in
        two colours). Returns the Axes."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from ..units import label

        fig, ax = plt.subplots(figsize=(7, 4.5))
        for d, colour in (("forward", "C0"), ("backward", "C3")):
            xs, ys = [], []
            for v, dd, s in zip(self.values, self.direction, self.samples, strict=True):
                if dd == d:
                    xs += [v] * len(s)
                    ys += list(s)
            if xs:
                ax.plot(xs, ys, ",", color=colour, marker=".", ms=2, ls="", label=d)
        ax.set_xlabel(label(self.parameter))
        ax.set_ylabel(label(self.signal))
        ax.set_title(f"{self.model}: bifurcation diagram (section every {self.period:.4g} s)")
        ax.legend(loc="best", fontsize="small")
        if path is not None:
            save_figure(fig, path, dpi=120, bbox_inches="tight")
        return ax


def bifurcation(model: Model | str, params: Any, sweep: tuple, *, signal: str = "theta4_dot",
                period: float | None = None, settle: float = 100.0, n_sections: int = 50,
                dt: float = 1e-3, both_directions: bool = False, x0: Any = None,
                progress: bool = True) -> Bifurcation:
    """Bifurcation diagram: at each value of the swept parameter, ``settle`` seconds from the
    previous value's end state (continuation), then ``n_sections`` section samples of
    ``signal`` at the excitation period.

    ``sweep`` is ``(name, start, stop, n)`` or ``(name, start, stop, n, "log")``.
    """
    model = as_model(model)
    from tqdm import tqdm

    from ..simulation import _x0, simulate

    if not (isinstance(sweep, tuple | list) and len(sweep) in (4, 5)):
        raise InputError("sweep must be (name, start, stop, n[, 'log'])")
    name, a, b, n = sweep[:4]
    log = len(sweep) == 5 and sweep[4] == "log"
    if name not in model.physical_param_names:
        raise InputError(f"cannot sweep {name!r}: {model.name} has no such parameter")
    n = int(n)
    if n < 1:
        raise InputError("a sweep needs at least one value")
    if log and (a <= 0 or b <= 0):
        raise InputError("a logarithmic sweep needs positive bounds")
    vals = np.geomspace(a, b, n) if log else np.linspace(float(a), float(b), n)
    base = model.as_params(params)
    order = [(v, "forward") for v in vals]
    if both_directions:
        order += [(v, "backward") for v in vals[::-1]]
    T = excitation_period(model, base) if period is None else float(period)
    steps_T = round(T / dt)
    if steps_T < 1 or abs(steps_T * dt - T) > 1e-9 * T:
        raise InputError(f"the section period {T:.6g} s must be a whole number of steps "
                         f"dt = {dt:g} s")
    n_settle = max(1, math.ceil(settle / T))
    x = _x0(model, x0)
    t = 0.0
    samples, failed = [], []
    for v, d in tqdm(order, disable=not progress, file=sys.stderr, desc=f"bifurcation {name}"):
        ps = base.replace(**{name: float(v)})
        span = (n_settle + n_sections) * steps_T * dt
        try:
            run = simulate(model, ps, t_end=t + span, t0=t, dt=dt, every=steps_T, x0=x)
        except SimulationError as err:
            failed.append({"value": float(v), "direction": d, "message": str(err)})
            samples.append(np.array([]))
            continue
        samples.append(run.signal(signal)[n_settle + 1:].copy())
        x, t = run.x[-1].copy(), float(run.t[-1])
    return Bifurcation(name, signal, np.array([v for v, _ in order]),
                       np.array([d for _, d in order]), samples, model.ref, base, T, failed)
