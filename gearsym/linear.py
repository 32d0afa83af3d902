"""Linear analysis of a generated model about its operating point.

Everything here is built on the generated artifacts — the analytic Jacobian ``<v>_jac``, the
CasADi parameter sensitivities ``jac_p`` and outputs ``out`` — and works for every variant of
the manifest (``gear6``, ``gear4``, ``gear4-paper``, and their option sets). No finite
differences, no SymPy.

The averaged (autonomous) system
--------------------------------
The model is time-periodic through its excitations. The *operating point* and the
*linearisation* use the system with every excitation at its mean:

* gust, transmission error and back-EMF amplitudes are zero: ``T_0 = e_0 = T_j = 0``;
* the mesh stiffness ``K_m(t) = K_m0 + K_0 sin²(2π f_m t)`` is replaced by its mean
  ``K_m0 + K_0/2``, i.e. in the parameter vector ``K_m0 → K_m0 + K_0/2`` and ``K_0 → 0``.

The result is autonomous, and :func:`averaged_parameters` returns its parameter vector. The
Floquet analysis (:func:`model_floquet`) restores ``K_0`` (the other amplitudes stay zero):
the linearisation about the periodic orbit is then ``T = 1/(2 f_m)``-periodic.

Operating point
---------------
In mesh contact the models are linear (the backlash is the only nonlinearity), so Newton on the
generated residual converges in one or two steps from any state on the right side of the
backlash. Two kinds exist:

* **static equilibrium** (``gear4``, ``gear4-paper``): the no-slip constraint ``x = r θ`` ties
  the wheels to ground through the axial bearing springs; the position block ``∂q̈/∂q`` of the
  Jacobian is regular, and the equilibrium solves ``q̈(q, q̇ = 0) = 0``;
* **steady rotation** (``gear6``): ``∂q̈/∂q`` has a one-dimensional null space ``d``, the
  rigid-body direction (for gear6 ``θ1 = θ2 = 1``, ``θ3 = θ4 = −r2/r3``, ``x = 0``, so that the
  mesh deflection does not change: ``u̇ = 0``, which is checked on the model's ``u_dot``
  output). The state is ``q(t) = q0 + Ω d t`` with constant twists; Newton solves
  ``q̈(q0, Ω d) = 0`` for ``q0`` (up to a shift along ``d``, fixed by ``dᵀ(q0 − q_guess) = 0``)
  and the turbine speed ``Ω``.

The contact side is chosen by solving from a drive-side (``u > σ``) and a back-side
(``u < −σ``) initial state and keeping the solution that lies on the side it started from.

Linear second-order structure
-----------------------------
For these models ``ẋ = (q̇, M⁻¹ F(q, q̇))``, so ``A = [[0, I], [−M⁻¹K, −M⁻¹C]]``. The mass
matrix ``M`` comes from the model's ``E_kin = ½ q̇ᵀ M q̇`` output (exact: a quadratic form
evaluated at unit rate vectors); then ``K = −M ∂q̈/∂q`` and ``C = −M ∂q̈/∂q̇``. A variant
without the ``E_kin`` output (``gear4-paper``: the paper's printed equations have no energy)
gets no ``M``: its stiffness and damping are reported per unit inertia (``M⁻¹K``, ``M⁻¹C``)
and its energy fractions are ``None``.

Example
-------
>>> import gearsym
>>> model, params = gearsym.load_model("gear4"), gearsym.load_params("table1")  # doctest: +SKIP
>>> m = gearsym.modes(model, params)                                             # doctest: +SKIP
>>> m.frequencies_hz.round(3)                                                    # doctest: +SKIP
"""

from __future__ import annotations

import ctypes
import json
import math
import os
import sys
import weakref
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg

from .errors import InputError, ModelError, SimulationError

if TYPE_CHECKING:  # pragma: no cover
    import scipy.signal

    from .floquet import FloquetResult, StabilityChart
    from .model import Model

__all__ = [
    "OperatingPointError",
    "OperatingPoint",
    "Linearization",
    "Modes",
    "ModeComparison",
    "Campbell",
    "FRF",
    "ModelFloquet",
    "averaged_parameters",
    "periodic_parameters",
    "operating_point",
    "linearize",
    "modes",
    "modes_from_linearization",
    "compare_modes",
    "campbell",
    "frf",
    "model_floquet",
    "model_stability_chart",
    "output_jacobian_function",
]

#: excitation amplitudes set to zero in the averaged and in the periodic system
EXCITATION_AMPLITUDES = ("T_0", "e_0", "T_j")
#: inputs of the state-space model -> the parameter whose column of d(ẋ)/dp is the input column
INPUTS = {"T_t": "T_1", "T_m": "T_m0"}
#: default outputs (state names or model output names)
DEFAULT_OUTPUTS = ("theta1_dot", "theta4_dot", "u", "mesh_force")
#: shaft twists reported at the operating point
TWISTS = (("theta1", "theta2"), ("theta3", "theta4"))
_SIDES = {"drive": 1.0, "back": -1.0}
#: relative singular value below which ∂q̈/∂q (without the mesh) is singular: rigid body
_RIGID_SVD_TOL = 1e-11
#: RK4 step rule of the monodromy: |h·λ_max| ≤ 0.02 (as gearsym.floquet)
_RK4_H_LAMBDA = 0.02
_RK4_MIN_STEPS = 200
_DP = ctypes.POINTER(ctypes.c_double)


class OperatingPointError(ModelError):
    """No operating point with the mesh in contact (or the solver failed); says why."""


# ---------------------------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------------------------
def _complex_json(z: Any) -> dict[str, Any]:
    z = np.asarray(z)
    return {"re": z.real.tolist(), "im": z.imag.tolist()}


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


def _pack(model: Model, params: Mapping[str, float] | np.ndarray,
          switches: Mapping[str, float] | None) -> np.ndarray:
    """``params`` packed for ``model`` with the printed-error ``switches`` applied."""
    return (model.with_switches(**switches) if switches else model).pack(params)


def averaged_parameters(model: Model, params: Mapping[str, float] | np.ndarray, *,
                        switches: Mapping[str, float] | None = None) -> np.ndarray:
    """Parameter vector of the averaged, autonomous system.

    ``T_0 = e_0 = T_j = 0`` (gust, transmission error and back-EMF at their means) and the
    mesh stiffness at its mean: ``K_m0 → K_m0 + K_0/2``, ``K_0 → 0``.

    Parameters
    ----------
    model
        A loaded model.
    params
        Parameter mapping (or a packed vector).
    switches
        ``gear4-paper`` printed-error switches (see :meth:`gearsym.model.Model.pack`).

    Returns
    -------
    ndarray, shape (model.np,)
    """
    p = _pack(model, params, switches).copy()
    ik0, ikm = _param_index(model, "K_0"), _param_index(model, "K_m0")
    p[ikm] += 0.5 * p[ik0]
    p[ik0] = 0.0
    for name in EXCITATION_AMPLITUDES:
        if name in model.param_names:
            p[model.param_names.index(name)] = 0.0
    return p


def periodic_parameters(model: Model, params: Mapping[str, float] | np.ndarray, *,
                        switches: Mapping[str, float] | None = None) -> np.ndarray:
    """Parameter vector of the periodic system of the Floquet analysis.

    As :func:`averaged_parameters` but with the mesh stiffness fluctuation kept
    (``K_m0``, ``K_0`` as given): only ``T_0 = e_0 = T_j = 0``.
    """
    p = _pack(model, params, switches).copy()
    for name in EXCITATION_AMPLITUDES:
        if name in model.param_names:
            p[model.param_names.index(name)] = 0.0
    return p


_OUT_JAC: weakref.WeakKeyDictionary[Any, Any] = weakref.WeakKeyDictionary()


def output_jacobian_function(model: Model) -> Any:
    """CasADi function ``(t, x, p) -> (y, ∂y/∂x, ∂y/∂p)`` of the model's outputs.

    Built once per model from ``model.casadi_functions()["out"]`` with ``casadi.jacobian`` on
    symbolic inputs (algorithmic differentiation: exact, no finite differences).
    """
    f = _OUT_JAC.get(model)
    if f is None:
        import casadi as ca

        out = model.casadi_functions()["out"]
        t = ca.SX.sym("t")
        x = ca.SX.sym("x", model.nx)
        p = ca.SX.sym("p", model.np)
        y = out(t, x, p)
        f = ca.Function("out_jac", [t, x, p], [y, ca.jacobian(y, x), ca.jacobian(y, p)],
                        ["t", "x", "p"], ["y", "dy_dx", "dy_dp"])
        _OUT_JAC[model] = f
    return f


def _out_jac(model: Model, t: float, x: np.ndarray, p: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    y, jx, jp = output_jacobian_function(model)(t, x, p)
    return (np.asarray(y, dtype=float).ravel(), np.asarray(jx, dtype=float),
            np.asarray(jp, dtype=float))


# ---------------------------------------------------------------------------------------------
# operating point
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class OperatingPoint:
    """Operating point of the averaged system (see the module docstring).

    Attributes
    ----------
    model : str
        Model name.
    kind : str
        ``"static equilibrium"`` or ``"steady rotation"``.
    side : str
        Mesh contact side: ``"drive"`` (``u > σ``) or ``"back"`` (``u < −σ``).
    x : ndarray, shape (nx,)
        State at ``t = 0`` (for a steady rotation the positions advance as ``q0 + Ω d t``).
    p : ndarray, shape (np,)
        Parameter vector of the averaged system (:func:`averaged_parameters`).
    state_names : tuple of str
    u, sigma : float
        Mesh deflection [m] and half backlash [m]; ``|u| > σ``.
    u_dot : float
        Mesh deflection rate (zero: checked).
    mesh_force : float
        Static mesh force [N] (output ``mesh_force``).
    twists : dict
        ``"theta1-theta2"``, ``"theta3-theta4"`` [rad].
    speeds : dict
        Rate of each coordinate (zero for a static equilibrium).
    turbine_speed : float
        ``Ω`` = rate of the first coordinate [rad/s] (0 for a static equilibrium).
    rigid_direction : ndarray or None
        ``d`` in the coordinates, scaled so that its first component is 1 (steady rotation).
    residual : float
        ``max |q̈|`` at the solution [rad/s² or m/s²].
    iterations : int
        Function evaluations of the root finder (both tried sides).
    message : str
        What was tried and why this side was chosen.
    success : bool
        Always True (a failure raises :class:`OperatingPointError`).
    """

    model: str
    kind: str
    side: str
    x: np.ndarray
    p: np.ndarray
    state_names: tuple[str, ...]
    u: float
    sigma: float
    u_dot: float
    mesh_force: float
    twists: dict[str, float]
    speeds: dict[str, float]
    turbine_speed: float
    rigid_direction: np.ndarray | None
    residual: float
    iterations: int
    message: str
    success: bool = True

    @property
    def is_rotating(self) -> bool:
        """True for a steady rotation (a rigid-body direction exists)."""
        return self.rigid_direction is not None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {
            "model": self.model,
            "kind": self.kind,
            "side": self.side,
            "state": dict(zip(self.state_names, self.x.tolist(), strict=True)),
            "u": self.u,
            "sigma": self.sigma,
            "u_dot": self.u_dot,
            "mesh_force": self.mesh_force,
            "twists": dict(self.twists),
            "speeds": dict(self.speeds),
            "turbine_speed": self.turbine_speed,
            "rigid_direction": None if self.rigid_direction is None
            else self.rigid_direction.tolist(),
            "residual": self.residual,
            "iterations": self.iterations,
            "success": self.success,
            "message": self.message,
        }

    def summary(self) -> str:
        """A few readable lines."""
        lines = [f"{self.model}: {self.kind}, mesh on the {self.side} side "
                 f"(u = {self.u:.6g} m, sigma = {self.sigma:.3g} m), "
                 f"mesh force {self.mesh_force:.6g} N"]
        lines.append("twists: " + ", ".join(f"{k} = {v:.6g} rad" for k, v in self.twists.items()))
        if self.is_rotating:
            from .units import unit

            lines.append("speeds: " + ", ".join(f"{k} = {v:.6g} {unit(k)}"
                                                for k, v in self.speeds.items()))
        lines.append(f"residual max|q''| = {self.residual:.3g}")
        return "\n".join(lines)


def _rigid_basis(model: Model, p: np.ndarray, g: np.ndarray, u0: float,
                 a21_contact: np.ndarray) -> np.ndarray:
    """Rigid-body directions (columns), accurate to rounding even with a very stiff mesh.

    In contact ``∂q̈/∂q = −M⁻¹(K_rest + k_m g gᵀ)``; its null vectors keep the mesh deflection
    constant (``gᵀd = 0``, i.e. ``u̇ = 0``, with ``g = ∂u/∂q`` from the model's ``u`` output)
    and are null vectors of the rest. They are found as the null space of
    ``∂q̈/∂q|_gap · N``, with ``N`` a basis of ``gᵀd = 0`` and the Jacobian taken in the middle
    of the backlash (no mesh stiffness), and kept if they are null vectors in contact too.
    Working without the mesh terms matters: their rounding (``eps·k_m``) would otherwise
    swamp soft springs (a bearing 1e-12 times softer than the mesh would count as rigid, and
    ``d`` would tilt along the softest direction).
    """
    n = len(g)
    N = scipy.linalg.null_space(g[None, :])
    x = np.zeros(model.nx)
    x[:n] = g * (0.0 - u0) / float(g @ g)  # u = 0: the middle of the backlash
    a_gap = model.jac(0.0, x, p)[n:, :n]
    top = float(np.linalg.norm(a_gap, 2))
    if top == 0.0:
        return N
    _, sv, vt = np.linalg.svd(a_gap @ N)
    cand = N @ vt[sv <= _RIGID_SVD_TOL * top].T
    ref = np.abs(a21_contact).max()
    keep = [j for j in range(cand.shape[1])
            if np.abs(a21_contact @ cand[:, j]).max() <= 1e-9 * ref * np.abs(cand[:, j]).max()]
    return cand[:, keep]


def _solve_side(model: Model, p: np.ndarray, side: str, g: np.ndarray, u0: float,
                sigma: float) -> dict[str, Any]:
    """Newton on the generated residual with the analytic Jacobian, from one contact side.

    The residual is piecewise linear in the positions (linear in contact), so Newton from a
    state on the ``side`` converges in one or two steps. If an iterate falls into the
    backlash (possible when the solution lies just beyond ±σ, e.g. with a very stiff mesh),
    the Jacobian is taken at the same state moved back onto the contact side along ``∂u/∂q``.
    """
    n = len(g)
    s = _SIDES[side]
    margin = sigma if sigma > 0 else 1e-6
    target = s * (sigma + margin)
    if not np.any(g):
        raise OperatingPointError(f"{model.name}: the mesh deflection u does not depend on the "
                                  "coordinates")
    gg = float(g @ g)
    q_guess = g * (target - u0) / gg
    x = np.zeros(model.nx)
    x[:n] = q_guess
    a21 = model.jac(0.0, x, p)[n:, :n]
    null = _rigid_basis(model, p, g, u0, a21)
    if null.shape[1] > 1:
        return {"ok": False, "reason": f"{null.shape[1]} rigid-body directions in contact "
                                       "(e.g. a free axial translation: no bearing stiffness)"}
    d = None
    if null.shape[1] == 1:
        d = null[:, 0]
        k = 0 if abs(d[0]) > 1e-8 * np.abs(d).max() else int(np.argmax(np.abs(d)))
        d = d / d[k]

    def state(z: np.ndarray) -> np.ndarray:
        xs = np.zeros(model.nx)
        xs[:n] = z[:n]
        if d is not None:
            xs[n:] = z[n] * d
        return xs

    def fun(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        xs = state(z)
        acc = model.rhs(0.0, xs, p)[n:]
        u = float(g @ xs[:n]) + u0
        if not s * u > sigma:  # in the backlash: Jacobian of the contact side
            xs = xs.copy()
            xs[:n] += g * (target - u) / gg
        J = model.jac(0.0, xs, p)
        if d is None:
            return acc, J[n:, :n]
        r = np.append(acc, d @ (z[:n] - q_guess))
        jz = np.zeros((n + 1, n + 1))
        jz[:n, :n] = J[n:, :n]
        jz[:n, n] = J[n:, n:] @ d
        jz[n, :n] = d
        return r, jz

    z = q_guess.copy() if d is None else np.append(q_guess, 0.0)
    nfev, converged, message = 0, False, ""
    for _ in range(50):
        r, jz = fun(z)
        nfev += 1
        try:
            dz = np.linalg.solve(jz, -r)
        except np.linalg.LinAlgError as err:
            message = f"singular Jacobian ({err})"
            break
        if not np.all(np.isfinite(dz)):
            message = "non-finite Newton step"
            break
        z = z + dz
        if np.abs(dz).max() <= 1e-13 * max(np.abs(z).max(), 1e-300):
            converged = True
            break
    else:
        message = "no convergence in 50 iterations"
    xs = state(z)
    acc = model.rhs(0.0, xs, p)[n:]
    J = model.jac(0.0, xs, p)
    # the terms that cancel in q'' at the solution (stiffness × deflection, damping × speed)
    scale = (np.abs(J[n:, :n]) @ np.abs(xs[:n]) + np.abs(J[n:, n:]) @ np.abs(xs[n:])
             + np.abs(model.rhs(0.0, np.zeros(model.nx), p)[n:])).max()
    residual = float(np.abs(acc).max())
    y = model.out(0.0, xs, p)
    u = float(y[model.output_names.index("u")])
    out = {"ok": True, "x": xs, "d": d, "u": u, "y": y, "residual": residual, "nfev": nfev}
    if not np.all(np.isfinite(xs)) or residual > 1e-10 * max(scale, 1e-300):
        out.update(ok=False, reason=f"Newton did not converge (max|q''| = {residual:.3g}"
                                    + (f"; {message}" if message else "") + ")")
    elif not s * u > sigma:
        out.update(ok=False, reason=f"the solution has u = {u:.6g} m, not on the {side} side "
                                    f"(|u| > sigma = {sigma:.3g} m)")
    elif not converged:
        out.update(reason=message)
    return out


def operating_point(model: Model, params: Mapping[str, float] | np.ndarray, *,
                    switches: Mapping[str, float] | None = None,
                    side: str = "auto") -> OperatingPoint:
    """Static equilibrium or steady rotation of the averaged system, mesh in contact.

    Parameters
    ----------
    model
        A loaded model (any variant).
    params
        Parameter mapping or packed vector; the excitations are averaged
        (:func:`averaged_parameters`).
    switches
        ``gear4-paper`` printed-error switches.
    side
        ``"auto"`` (try both contact sides, keep the consistent one; the drive side if both
        are), ``"drive"`` or ``"back"``.

    Returns
    -------
    OperatingPoint

    Raises
    ------
    OperatingPointError
        When no solution with the mesh in contact exists on the side(s) tried (e.g. no load:
        the mesh stays inside the backlash), with what each side gave.
    """
    if side not in ("auto", *_SIDES):
        raise InputError(f"side must be 'auto', 'drive' or 'back', not {side!r}")
    n = _n_coordinates(model)
    p = averaged_parameters(model, params, switches=switches)
    sigma = float(p[_param_index(model, "sigma")])
    iu = _output_index(model, "u")
    y0, jx, _ = _out_jac(model, 0.0, np.zeros(model.nx), p)
    g, u0 = jx[iu, :n], float(y0[iu])
    tried = ("drive", "back") if side == "auto" else (side,)
    results = {s: _solve_side(model, p, s, g, u0, sigma) for s in tried}
    good = [s for s in tried if results[s]["ok"]]
    nfev = sum(r.get("nfev", 0) for r in results.values())
    if not good:
        why = "; ".join(f"{s} side: {results[s]['reason']}" for s in tried)
        raise OperatingPointError(f"{model.name}: no operating point with the mesh in contact "
                                  f"({why})")
    chosen = good[0]
    notes = [f"{s} side: {results[s]['reason']}" for s in tried if s not in good]
    if len(good) > 1:
        notes.append("both contact sides have a solution; the drive side is reported")
    r = results[chosen]
    x, d = r["x"], r["d"]
    y = r["y"]
    coords = model.coordinates
    twists = {f"{a}-{b}": float(x[coords.index(a)] - x[coords.index(b)])
              for a, b in TWISTS if a in coords and b in coords}
    speeds = {f"{c}_dot": float(x[n + i]) for i, c in enumerate(coords)}
    u_dot = float(y[model.output_names.index("u_dot")]) if "u_dot" in model.output_names \
        else float("nan")
    if d is not None:
        vscale = abs(x[n]) * float(np.abs(g).sum()) if x[n] != 0 else 1.0
        if abs(u_dot) > 1e-8 * max(vscale, 1e-300):
            raise OperatingPointError(f"{model.name}: the rigid-body direction changes the mesh "
                                      f"deflection (u_dot = {u_dot:.3g}); not a steady rotation")
    return OperatingPoint(
        model=model.name,
        kind="steady rotation" if d is not None else "static equilibrium",
        side=chosen,
        x=x,
        p=p,
        state_names=tuple(model.state_names),
        u=r["u"],
        sigma=sigma,
        u_dot=u_dot,
        mesh_force=float(y[model.output_names.index("mesh_force")])
        if "mesh_force" in model.output_names else float("nan"),
        twists=twists,
        speeds=speeds,
        turbine_speed=float(x[n]) if d is not None else 0.0,
        rigid_direction=d,
        residual=r["residual"],
        iterations=nfev,
        message="; ".join([f"{chosen} side: u = {r['u']:.6g} m > sigma"
                           if chosen == "drive" else f"{chosen} side: u = {r['u']:.6g} m < -sigma",
                           *notes]),
    )


# ---------------------------------------------------------------------------------------------
# linearisation
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Linearization:
    """State-space model ``ẋ = A δx + B δu_in``, ``y = C δx + D δu_in`` about the operating point.

    Attributes
    ----------
    A : ndarray, shape (nx, nx)
        Generated Jacobian at the operating point (averaged system, ``t = 0``).
    B : ndarray, shape (nx, n_inputs)
        ``∂ẋ/∂T_1`` and ``∂ẋ/∂T_m0`` (CasADi ``jac_p``): exact, the torques enter additively.
    C, D : ndarray
        Output rows: state selection for state outputs, ``∂out/∂x`` and ``∂out/∂p``
        (CasADi AD) for model outputs.
    x_op : ndarray
        Operating-point state.
    p : ndarray
        Averaged parameter vector.
    state_names, input_names, output_names, coordinates : tuple of str
    operating_point : OperatingPoint
    model : str
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    x_op: np.ndarray
    p: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    coordinates: tuple[str, ...]
    operating_point: OperatingPoint
    model: str
    mass_matrix: np.ndarray | None = field(default=None, repr=False)

    @property
    def n_coordinates(self) -> int:
        return len(self.coordinates)

    def to_statespace(self) -> scipy.signal.StateSpace:
        """The model as :class:`scipy.signal.StateSpace` (continuous time)."""
        import scipy.signal

        return scipy.signal.StateSpace(self.A, self.B, self.C, self.D)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {
            "model": self.model,
            "state_names": list(self.state_names),
            "input_names": list(self.input_names),
            "output_names": list(self.output_names),
            "A": self.A.tolist(),
            "B": self.B.tolist(),
            "C": self.C.tolist(),
            "D": self.D.tolist(),
            "x_op": self.x_op.tolist(),
            "mass_matrix": None if self.mass_matrix is None else self.mass_matrix.tolist(),
            "operating_point": self.operating_point.to_dict(),
        }


def _input_column(model: Model, x: np.ndarray, p: np.ndarray, name: str
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(∂ẋ/∂input, parameter-gradient row selector) for an input name or a parameter name."""
    pname = INPUTS.get(name, name)
    if pname not in model.param_names:
        raise InputError(f"unknown input {name!r}: use {', '.join(INPUTS)} or a parameter name")
    k = model.param_names.index(pname)
    t = 0.0
    jp = model.jac_p(t, x, p)
    col = jp[:, k]
    if name == "T_t" and not np.any(col) and "T_0" in model.param_names:
        # aerodynamic turbine option: T_1 is not used; the additive torque enters through the
        # gust term T_0 sin(2π f_i t), whose coefficient is 1 at a quarter gust period
        fi = p[model.param_names.index("f_i")] if "f_i" in model.param_names else 0.0
        if fi > 0:
            k = model.param_names.index("T_0")
            t = 1.0 / (4.0 * fi)
            col = model.jac_p(t, x, p)[:, k]
    sel = np.zeros(model.np)
    sel[k] = 1.0
    return col, sel


def _mass_matrix(model: Model, x: np.ndarray, p: np.ndarray) -> np.ndarray | None:
    """M from ``E_kin = ½ q̇ᵀ M q̇`` at unit rate vectors (exact for a quadratic form)."""
    if "E_kin" not in model.output_names:
        return None
    n = _n_coordinates(model)
    k = model.output_names.index("E_kin")

    def energy(v: np.ndarray) -> float:
        xs = x.copy()
        xs[n:] = v
        return float(model.out(0.0, xs, p)[k])

    eye = np.eye(n)
    e0 = energy(np.zeros(n))
    ei = np.array([energy(eye[i]) for i in range(n)])
    M = np.diag(2.0 * (ei - e0))
    for i in range(n):
        for j in range(i + 1, n):
            M[i, j] = M[j, i] = energy(eye[i] + eye[j]) - ei[i] - ei[j] + e0
    return M


def linearize(model: Model, params: Mapping[str, float] | np.ndarray, *,
              switches: Mapping[str, float] | None = None,
              inputs: Sequence[str] = tuple(INPUTS),
              outputs: Sequence[str] = DEFAULT_OUTPUTS,
              op: OperatingPoint | None = None) -> Linearization:
    """Linearise a model about its operating point (averaged excitations).

    Parameters
    ----------
    model
        A loaded model.
    params
        Parameter mapping or packed vector.
    switches
        ``gear4-paper`` printed-error switches.
    inputs
        ``"T_t"`` (turbine torque), ``"T_m"`` (generator torque) or parameter names.
    outputs
        State names (exact selection rows) or model output names (``u``, ``mesh_force`` …;
        exact rows from CasADi's Jacobian of ``out``).
    op
        A precomputed operating point (else :func:`operating_point`).

    Returns
    -------
    Linearization
    """
    n = _n_coordinates(model)
    if op is None:
        op = operating_point(model, params, switches=switches)
    x, p = op.x, op.p
    A = model.jac(0.0, x, p)
    cols, sels = zip(*(_input_column(model, x, p, name) for name in inputs), strict=True) \
        if inputs else ((), ())
    B = np.column_stack(cols) if cols else np.zeros((model.nx, 0))
    S = np.column_stack(sels) if sels else np.zeros((model.np, 0))
    _, jx, jp = _out_jac(model, 0.0, x, p)
    C = np.zeros((len(outputs), model.nx))
    D = np.zeros((len(outputs), len(inputs)))
    for i, name in enumerate(outputs):
        if name in model.state_names:
            C[i, model.state_names.index(name)] = 1.0
        elif name in model.output_names:
            k = model.output_names.index(name)
            C[i] = jx[k]
            D[i] = jp[k] @ S
        else:
            raise InputError(f"unknown output {name!r}: a state ({', '.join(model.state_names)}) "
                             f"or a model output ({', '.join(model.output_names)})")
    return Linearization(A=A, B=B, C=C, D=D, x_op=x.copy(), p=p.copy(),
                         state_names=tuple(model.state_names), input_names=tuple(inputs),
                         output_names=tuple(outputs), coordinates=tuple(model.coordinates)[:n],
                         operating_point=op, model=model.name,
                         mass_matrix=_mass_matrix(model, x, p))


# ---------------------------------------------------------------------------------------------
# modes
# ---------------------------------------------------------------------------------------------
def _normalise(phi: np.ndarray) -> np.ndarray:
    """Scale a shape so that its largest component is exactly 1 (phases relative to it)."""
    k = int(np.argmax(np.abs(phi)))
    return phi / phi[k] if phi[k] != 0 else phi


def _describe(phi: np.ndarray, coords: Sequence[str], threshold: float = 0.1) -> str:
    """One line: participating coordinates with their (phase-normalised) amplitudes."""
    parts = []
    for c, z in zip(coords, phi, strict=True):
        if abs(z) >= threshold:
            ph = np.degrees(np.angle(z))
            if abs(ph) < 10:
                parts.append(f"{c} {abs(z):+.2f}")
            elif abs(abs(ph) - 180) < 10:
                parts.append(f"{c} {-abs(z):+.2f}")
            else:
                parts.append(f"{c} {abs(z):.2f}@{ph:.0f}deg")
    small = [c for c, z in zip(coords, phi, strict=True) if abs(z) < threshold]
    text = ", ".join(parts)
    if small:
        text += f" ({', '.join(small)} < {threshold:g})"
    return text


@dataclass(frozen=True)
class Modes:
    """Modal analysis of the linearisation.

    Attributes
    ----------
    model : str
    coordinates : tuple of str
    eigenvalues : ndarray of complex, shape (nx,)
        All eigenvalues of ``A``, by modulus.
    frequencies_hz : ndarray, shape (m,)
        Undamped natural frequencies ``|λ|/2π`` of the oscillatory (complex) modes, ascending.
    damped_frequencies_hz : ndarray, shape (m,)
        ``Im λ / 2π``.
    damping_ratios : ndarray, shape (m,)
        ``−Re λ / |λ|``.
    eigenvalues_oscillatory : ndarray of complex, shape (m,)
        One eigenvalue (``Im λ > 0``) per oscillatory mode.
    shapes : ndarray of complex, shape (n, m)
        Mode shapes in the coordinates q (the position part of the eigenvectors of ``A``),
        each scaled so that its largest component is 1: the other components carry the
        relative phase.
    kinetic_fractions, potential_fractions : ndarray, shape (n, m) or None
        Share of the (time-averaged) modal kinetic energy ``Re(φ̄_i (Mφ)_i)/Re(φᴴMφ)`` and
        potential energy ``Re(φ̄_i (Kφ)_i)/Re(φᴴKφ)`` per coordinate; each column sums to 1.
        Kinetic shares are ≥ 0 (M is diagonal); a potential share can be negative where a
        coupling spring is stretched against the coordinate. None without ``M``.
    overdamped : list of dict
        Real eigenvalues (``eigenvalue`` [1/s], ``time_constant_s``, ``shape``).
    rigid_body : list of dict
        The rigid-body mode (steady rotation only): ``λ ≈ 0`` (free rotation, relative
        tolerance ``rigid_tol``) and the real eigenvalue whose shape is the rigid-body
        direction (the decay of a speed change through the ground damping).
    undamped_frequencies_hz : ndarray, shape (n,)
        ``K φ = ω² M φ`` (``scipy.linalg.eigh``; ``0`` for the rigid-body mode).
    undamped_shapes : ndarray, shape (n, n)
        Real, largest component 1.
    mass_matrix, stiffness_matrix, damping_matrix : ndarray or None
        ``M``, ``K = −M ∂q̈/∂q``, ``C = −M ∂q̈/∂q̇``; without ``M`` the latter two are per unit
        inertia (``M⁻¹K``, ``M⁻¹C``) and ``mass_matrix`` is None.
    energy_note : str
        How the energies were obtained, or why they are not available.
    operating_point : OperatingPoint
    """

    model: str
    coordinates: tuple[str, ...]
    eigenvalues: np.ndarray
    frequencies_hz: np.ndarray
    damped_frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    eigenvalues_oscillatory: np.ndarray
    shapes: np.ndarray
    kinetic_fractions: np.ndarray | None
    potential_fractions: np.ndarray | None
    overdamped: list[dict[str, Any]]
    rigid_body: list[dict[str, Any]]
    undamped_frequencies_hz: np.ndarray
    undamped_shapes: np.ndarray
    mass_matrix: np.ndarray | None
    stiffness_matrix: np.ndarray
    damping_matrix: np.ndarray
    energy_note: str
    operating_point: OperatingPoint

    @property
    def n_modes(self) -> int:
        return len(self.frequencies_hz)

    @property
    def unstable_eigenvalues(self) -> np.ndarray:
        """Eigenvalues of ``A`` with a positive real part (beyond rounding): growing motion."""
        lam = np.asarray(self.eigenvalues)
        tol = 1e-9 * max(1.0, float(np.abs(lam).max())) if lam.size else 0.0
        return lam[lam.real > tol]

    @property
    def stable(self) -> bool:
        """No eigenvalue with a positive real part (a rigid-body λ = 0 is allowed)."""
        return self.unstable_eigenvalues.size == 0

    def describe(self, i: int) -> str:
        """One-line description of oscillatory mode ``i`` (participation, dominant energy)."""
        text = _describe(self.shapes[:, i], self.coordinates)
        if self.kinetic_fractions is not None:
            k = int(np.argmax(self.kinetic_fractions[:, i]))
            text += (f"; kinetic energy mostly in {self.coordinates[k]} "
                     f"({self.kinetic_fractions[k, i]:.0%})")
        return text

    def table(self) -> str:
        """A readable table of the modes."""
        lines = [f"{self.model}: {self.n_modes} oscillatory modes"]
        lines.append(f"{'#':>2}  {'f [Hz]':>11}  {'zeta':>9}  {'f_d [Hz]':>11}  shape")
        for i in range(self.n_modes):
            flag = "  UNSTABLE (zeta < 0: grows)" if self.damping_ratios[i] < 0 else ""
            lines.append(f"{i + 1:>2}  {self.frequencies_hz[i]:11.5g}  "
                         f"{self.damping_ratios[i]:9.3g}  {self.damped_frequencies_hz[i]:11.5g}"
                         f"  {self.describe(i)}{flag}")
        for r in self.rigid_body:
            lines.append(f"rigid body: lambda = {r['eigenvalue']:.4g} 1/s ({r['description']})")
        for r in self.overdamped:
            lines.append(f"overdamped: lambda = {r['eigenvalue']:.4g} 1/s "
                         f"(time constant {r['time_constant_s']:.4g} s), shape "
                         + _describe(np.asarray(r["shape"]), self.coordinates))
        und = ", ".join(f"{f:.5g}" for f in self.undamped_frequencies_hz)
        how = "K phi = w^2 M phi" if self.mass_matrix is not None else "eigenvalues of M^-1 K"
        lines.append(f"undamped ({how}): {und} Hz")
        lines.append(self.energy_note)
        bad = self.unstable_eigenvalues
        lines.append("stability: no eigenvalue with a positive real part" if self.stable else
                     f"stability: UNSTABLE, {bad.size} eigenvalue(s) with a positive real part ("
                     + ", ".join(f"{z.real:.3g}{z.imag:+.3g}j" for z in bad) + " 1/s)")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (complex arrays as ``{"re": …, "im": …}``)."""
        def rows(items: list[dict[str, Any]]) -> list[dict[str, Any]]:
            out = []
            for r in items:
                d = dict(r)
                d["shape"] = _complex_json(r["shape"])
                out.append(d)
            return out

        return {
            "model": self.model,
            "coordinates": list(self.coordinates),
            "eigenvalues": _complex_json(self.eigenvalues),
            "frequencies_hz": self.frequencies_hz.tolist(),
            "damped_frequencies_hz": self.damped_frequencies_hz.tolist(),
            "damping_ratios": self.damping_ratios.tolist(),
            "shapes": _complex_json(self.shapes),
            "descriptions": [self.describe(i) for i in range(self.n_modes)],
            "kinetic_fractions": None if self.kinetic_fractions is None
            else self.kinetic_fractions.tolist(),
            "potential_fractions": None if self.potential_fractions is None
            else self.potential_fractions.tolist(),
            "overdamped": rows(self.overdamped),
            "rigid_body": rows(self.rigid_body),
            "undamped_frequencies_hz": self.undamped_frequencies_hz.tolist(),
            "undamped_shapes": self.undamped_shapes.tolist(),
            "mass_matrix": None if self.mass_matrix is None else self.mass_matrix.tolist(),
            "stiffness_matrix": self.stiffness_matrix.tolist(),
            "damping_matrix": self.damping_matrix.tolist(),
            "energy_note": self.energy_note,
            "stable": self.stable,
            "unstable_eigenvalues": _complex_json(self.unstable_eigenvalues),
            "operating_point": self.operating_point.to_dict(),
        }

    def plot(self, path: str | None = None) -> Any:
        """Bar charts of the mode shapes (real part after phase normalisation, and modulus).

        Returns the Figure.
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        m = max(self.n_modes, 1)
        ncol = min(m, 3)
        nrow = math.ceil(m / ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(3.6 * ncol, 2.8 * nrow), squeeze=False)
        pos = np.arange(len(self.coordinates))
        for i in range(nrow * ncol):
            ax = axes.flat[i]
            if i >= self.n_modes:
                ax.axis("off")
                continue
            phi = self.shapes[:, i]
            ax.bar(pos, phi.real, color="C0", label="Re")
            ax.plot(pos, np.abs(phi), "k_", ms=14, mew=2, label="|.|")
            ax.axhline(0, color="0.6", lw=0.6)
            ax.set_xticks(pos, self.coordinates, rotation=45, fontsize=8)
            ax.set_ylim(-1.1, 1.1)
            if i % ncol == 0:
                ax.set_ylabel("normalised amplitude", fontsize=8)
            ax.set_title(f"mode {i + 1}: {self.frequencies_hz[i]:.4g} Hz, "
                         f"zeta = {self.damping_ratios[i]:.2g}", fontsize=9)
        axes.flat[0].legend(fontsize=7, loc="lower left")
        fig.suptitle(f"{self.model}: mode shapes", fontsize=10)
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=120, bbox_inches="tight")
        return fig


def _energy_fractions(phi: np.ndarray, W: np.ndarray) -> np.ndarray:
    """Column-wise ``Re(φ̄_i (Wφ)_i) / Re(φᴴWφ)``."""
    wphi = W @ phi
    per = (phi.conj() * wphi).real
    tot = per.sum(axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(np.abs(tot) > 0, per / tot, np.nan)


def modes_from_linearization(lin: Linearization, *, rigid_tol: float = 1e-9) -> Modes:
    """Modal analysis of a :class:`Linearization` (see :func:`modes`)."""
    n = lin.n_coordinates
    A = lin.A
    lam, vec = np.linalg.eig(A)
    lam = lam.astype(complex)
    order = np.argsort(np.abs(lam), kind="stable")
    lam, vec = lam[order], vec[:, order]
    scale = float(np.abs(lam).max()) if lam.size else 1.0
    d = lin.operating_point.rigid_direction
    rigid: list[dict[str, Any]] = []
    over: list[dict[str, Any]] = []
    osc: list[tuple[complex, np.ndarray]] = []
    for k in range(lam.size):
        z = lam[k]
        phi = vec[:n, k]
        if abs(z) <= rigid_tol * scale:
            if not np.any(np.abs(phi) > 0):  # position part zero: take the rate part
                phi = vec[n:, k]
            rigid.append({"eigenvalue": float(z.real), "shape": _normalise(phi.real + 0j),
                          "description": "free rotation (lambda = 0): rigid-body direction"})
            continue
        if abs(z.imag) <= 1e-10 * abs(z):
            phi_r = _normalise(phi.real + 0j)
            if d is not None:
                from .mac import mac_matrix

                if mac_matrix(phi_r.real, d)[0, 0] > 0.999:
                    rigid.append({"eigenvalue": float(z.real), "shape": phi_r,
                                  "description": "rigid-body speed decay through the ground "
                                                 f"damping (time constant {-1 / z.real:.4g} s)"})
                    continue
            over.append({"eigenvalue": float(z.real),
                         "time_constant_s": float(-1.0 / z.real) if z.real else math.inf,
                         "shape": phi_r})
            continue
        if z.imag > 0:
            osc.append((z, _normalise(phi)))
    osc.sort(key=lambda item: abs(item[0]))
    lam_o = np.array([z for z, _ in osc], dtype=complex)
    shapes = np.column_stack([s for _, s in osc]) if osc else np.zeros((n, 0), dtype=complex)
    M = lin.mass_matrix
    A21, A22 = A[n:, :n], A[n:, n:]
    if M is not None:
        K, Cd = -M @ A21, -M @ A22
        sym = np.allclose(K, K.T, rtol=1e-9, atol=1e-12 * np.abs(K).max())
        note = ("energies from M (Hessian of the model's E_kin output in the rates) and "
                "K = -M dq''/dq")
        if sym:
            K = 0.5 * (K + K.T)
            w2, U = scipy.linalg.eigh(K, M)
        else:
            note += "; K is not symmetric, undamped modes from eig (not eigh)"
            w2, U = scipy.linalg.eig(K, M)
            w2, U = w2.real, U.real
        kin = _energy_fractions(shapes, M)
        pot = _energy_fractions(shapes, K)
    else:
        K, Cd = -A21, -A22
        note = (f"{lin.model} has no E_kin output (the printed equations define no energy): "
                "no mass matrix, energy fractions not available; stiffness and damping are per "
                "unit inertia (M^-1 K, M^-1 C)")
        w2, U = scipy.linalg.eig(K)
        w2, U = w2.real, U.real
        kin = pot = None
    o = np.argsort(w2)
    w2, U = w2[o], U[:, o]
    if d is not None:  # the rigid-body mode: ω² is zero up to rounding; report exactly 0
        from .mac import mac_matrix

        top = max(float(np.abs(w2).max()), 1e-300)
        for i in range(len(w2)):
            if abs(w2[i]) <= 1e-9 * top and mac_matrix(U[:, i], d)[0, 0] > 0.999:
                w2[i] = 0.0
    f_und = np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi)
    U = np.column_stack([_normalise(U[:, i]) for i in range(U.shape[1])]).real
    return Modes(
        model=lin.model,
        coordinates=lin.coordinates,
        eigenvalues=lam,
        frequencies_hz=np.abs(lam_o) / (2 * np.pi),
        damped_frequencies_hz=lam_o.imag / (2 * np.pi),
        damping_ratios=-lam_o.real / np.abs(lam_o) if lam_o.size else np.zeros(0),
        eigenvalues_oscillatory=lam_o,
        shapes=shapes,
        kinetic_fractions=kin,
        potential_fractions=pot,
        overdamped=over,
        rigid_body=rigid,
        undamped_frequencies_hz=f_und,
        undamped_shapes=U,
        mass_matrix=M,
        stiffness_matrix=K,
        damping_matrix=Cd,
        energy_note=note,
        operating_point=lin.operating_point,
    )


def modes(model: Model, params: Mapping[str, float] | np.ndarray, *,
          switches: Mapping[str, float] | None = None, rigid_tol: float = 1e-9) -> Modes:
    """Natural frequencies, damping ratios, mode shapes and energy fractions.

    Parameters
    ----------
    model
        A loaded model.
    params
        Parameter mapping or packed vector (excitations averaged).
    switches
        ``gear4-paper`` printed-error switches.
    rigid_tol
        Eigenvalues with ``|λ| ≤ rigid_tol·max|λ|`` are the rigid-body mode.

    Returns
    -------
    Modes
    """
    return modes_from_linearization(linearize(model, params, switches=switches),
                                    rigid_tol=rigid_tol)


# ---------------------------------------------------------------------------------------------
# MAC between two mode sets
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ModeComparison:
    """MAC matrix between the oscillatory modes of two :class:`Modes` on common coordinates.

    Attributes
    ----------
    mac : ndarray, shape (m_a, m_b)
    coordinates : tuple of str
        The coordinates compared (those of ``a`` that ``b`` has too).
    label_a, label_b : str
    frequencies_a, frequencies_b : ndarray
        Natural frequencies [Hz].
    pairs : list of dict
        For each mode of ``a``: the best-matching mode of ``b`` (Hungarian assignment on
        ``1 − MAC``), its MAC and the relative frequency change ``(f_b − f_a)/f_a``.
    """

    mac: np.ndarray
    coordinates: tuple[str, ...]
    label_a: str
    label_b: str
    frequencies_a: np.ndarray
    frequencies_b: np.ndarray
    pairs: list[dict[str, Any]]

    def to_dict(self) -> dict[str, Any]:
        return {"mac": self.mac.tolist(), "coordinates": list(self.coordinates),
                "label_a": self.label_a, "label_b": self.label_b,
                "frequencies_a": self.frequencies_a.tolist(),
                "frequencies_b": self.frequencies_b.tolist(), "pairs": self.pairs}

    def table(self) -> str:
        lines = [f"MAC {self.label_a} (rows) vs {self.label_b} (columns) on "
                 f"{', '.join(self.coordinates)}"]
        head = "          " + "".join(f"{f:>10.4g}" for f in self.frequencies_b)
        lines.append(head + "   [Hz]")
        for i, f in enumerate(self.frequencies_a):
            lines.append(f"{f:>10.4g}" + "".join(f"{v:>10.3f}" for v in self.mac[i]))
        lines.append("pairs:")
        for pr in self.pairs:
            if pr["b"] is None:
                lines.append(f"  a{pr['a'] + 1} ({pr['f_a']:.5g} Hz): no partner")
            else:
                lines.append(f"  a{pr['a'] + 1} ({pr['f_a']:.5g} Hz) <-> b{pr['b'] + 1} "
                             f"({pr['f_b']:.5g} Hz): MAC {pr['mac']:.3f}, "
                             f"frequency change {pr['relative_change']:+.2%}")
        return "\n".join(lines)

    def plot(self, path: str | None = None) -> Any:
        """The MAC matrix as an image (:func:`gearsym.mac.plot_mac`). Returns the Axes."""
        from .mac import plot_mac

        ax = plot_mac(self.mac, [f"{f:.3g} Hz" for f in self.frequencies_a],
                      [f"{f:.3g} Hz" for f in self.frequencies_b])
        ax.set_ylabel(self.label_a)
        ax.set_xlabel(self.label_b)
        if path is not None:
            ax.figure.savefig(path, dpi=120, bbox_inches="tight")
        return ax


def compare_modes(a: Modes, b: Modes, *, label_a: str | None = None,
                  label_b: str | None = None,
                  coordinates: Sequence[str] | None = None) -> ModeComparison:
    """MAC between the oscillatory modes of ``a`` and ``b`` (:func:`gearsym.mac.mac_matrix`).

    Parameters
    ----------
    a, b
        Mode sets (e.g. gear4 vs gear4-paper, table1 vs table2, gear4 vs gear6).
    label_a, label_b
        Names for tables and plots (default: the model names).
    coordinates
        Coordinates to compare; default: those of ``a`` that ``b`` also has (for gear4 vs
        gear6 the torsional part θ1..θ4).
    """
    from scipy.optimize import linear_sum_assignment

    from .mac import mac_matrix

    coords = tuple(c for c in a.coordinates if c in b.coordinates) if coordinates is None \
        else tuple(coordinates)
    missing = [c for c in coords if c not in a.coordinates or c not in b.coordinates]
    if missing or not coords:
        raise InputError(f"coordinates {missing or '(none)'} are not in both mode sets")
    if a.n_modes == 0 or b.n_modes == 0:
        raise InputError("both mode sets need at least one oscillatory mode")
    ia = [a.coordinates.index(c) for c in coords]
    ib = [b.coordinates.index(c) for c in coords]
    sa, sb = a.shapes[ia], b.shapes[ib]
    keep_a = np.abs(sa).max(axis=0) > 0
    keep_b = np.abs(sb).max(axis=0) > 0
    mac = np.zeros((a.n_modes, b.n_modes))
    if keep_a.any() and keep_b.any():
        mac[np.ix_(keep_a, keep_b)] = mac_matrix(sa[:, keep_a], sb[:, keep_b])
    rows, cols = linear_sum_assignment(1.0 - mac)
    partner = dict(zip(rows.tolist(), cols.tolist(), strict=True))
    pairs = []
    for i in range(a.n_modes):
        j = partner.get(i)
        fa = float(a.frequencies_hz[i])
        if j is None:
            pairs.append({"a": i, "b": None, "f_a": fa, "f_b": None, "mac": None,
                          "relative_change": None})
        else:
            fb = float(b.frequencies_hz[j])
            pairs.append({"a": i, "b": j, "f_a": fa, "f_b": fb, "mac": float(mac[i, j]),
                          "relative_change": (fb - fa) / fa})
    return ModeComparison(mac=mac, coordinates=coords, label_a=label_a or a.model,
                          label_b=label_b or b.model, frequencies_a=a.frequencies_hz.copy(),
                          frequencies_b=b.frequencies_hz.copy(), pairs=pairs)


# ---------------------------------------------------------------------------------------------
# Campbell diagram
# ---------------------------------------------------------------------------------------------
def _excitation_lines(model: Model, p: np.ndarray) -> dict[str, float]:
    def get(name: str) -> float:
        return float(p[model.param_names.index(name)]) if name in model.param_names else np.nan

    return {"f_m": get("f_m"), "2 f_m": 2 * get("f_m"), "f_i": get("f_i"), "f_e": get("f_e"),
            "w_j/2pi": get("w_j") / (2 * np.pi)}


@dataclass(frozen=True)
class Campbell:
    """Natural frequencies and damping ratios over a swept parameter, tracked by MAC.

    Attributes
    ----------
    model, parameter : str
    values : ndarray, shape (n_steps,)
    frequencies_hz, damping_ratios : ndarray, shape (n_steps, m)
        Column ``i`` is track ``i`` (numbered by the modes of the first step, ascending
        frequency); NaN where a step failed or a mode does not exist (overdamped).
    tracking_mac : ndarray, shape (n_steps - 1, m)
        MAC of each track between consecutive steps (confidence of the tracking).
    excitations : dict of ndarray
        ``f_m``, ``2 f_m``, ``f_i``, ``f_e``, ``w_j/2pi`` [Hz] at each step.
    failures : list of dict
        Steps without a result (``value``, ``message``).
    """

    model: str
    parameter: str
    values: np.ndarray
    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    tracking_mac: np.ndarray
    excitations: dict[str, np.ndarray]
    failures: list[dict[str, Any]]

    def to_dict(self) -> dict[str, Any]:
        return {"model": self.model, "parameter": self.parameter, "values": self.values.tolist(),
                "frequencies_hz": self.frequencies_hz.tolist(),
                "damping_ratios": self.damping_ratios.tolist(),
                "tracking_mac": self.tracking_mac.tolist(),
                "excitations": {k: v.tolist() for k, v in self.excitations.items()},
                "failures": self.failures}

    def crossings(self) -> list[dict[str, Any]]:
        """Sweep values where a tracked mode crosses an excitation frequency (interpolated)."""
        out = []
        for name, line in self.excitations.items():
            for i in range(self.frequencies_hz.shape[1]):
                diff = self.frequencies_hz[:, i] - line
                with np.errstate(invalid="ignore"):
                    sgn = np.sign(diff)
                for k in range(len(self.values) - 1):
                    if np.isfinite(diff[k]) and np.isfinite(diff[k + 1]) and \
                            sgn[k] * sgn[k + 1] < 0:
                        w = diff[k] / (diff[k] - diff[k + 1])
                        out.append({"mode": i, "excitation": name,
                                    "value": float(self.values[k] + w * (self.values[k + 1]
                                                                         - self.values[k]))})
        return out

    def table(self) -> str:
        lines = [f"{self.model}: Campbell over {self.parameter} "
                 f"({self.values[0]:.4g} ... {self.values[-1]:.4g}, {len(self.values)} steps)"]
        lines.append(f"{self.parameter:>12}  " + "  ".join(
            f"{'f' + str(i + 1) + ' [Hz]':>11} {'zeta':>7}" for i in range(
                self.frequencies_hz.shape[1])))
        for k, v in enumerate(self.values):
            lines.append(f"{v:12.5g}  " + "  ".join(
                f"{f:11.5g} {z:7.3g}" for f, z in zip(self.frequencies_hz[k],
                                                      self.damping_ratios[k], strict=True)))
        for c in self.crossings():
            lines.append(f"mode {c['mode'] + 1} crosses {c['excitation']} at "
                         f"{self.parameter} = {c['value']:.5g}")
        for f in self.failures:
            lines.append(f"failed at {self.parameter} = {f['value']:.5g}: {f['message']}")
        with np.errstate(invalid="ignore"):
            neg = self.damping_ratios < 0
        for i in np.flatnonzero(neg.any(axis=0)):
            at = self.values[neg[:, i]]
            lines.append(f"mode {i + 1} is UNSTABLE (zeta < 0) at {neg[:, i].sum()} of "
                         f"{len(self.values)} values, {self.parameter} = {at.min():.5g} ... "
                         f"{at.max():.5g}")
        return "\n".join(lines)

    def plot(self, path: str | None = None) -> Any:
        """Frequencies (with excitation lines) and damping ratios over the sweep. Returns Figure."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, (ax_f, ax_z) = plt.subplots(2, 1, figsize=(7, 7), sharex=True,
                                         gridspec_kw={"height_ratios": [2, 1]})
        for i in range(self.frequencies_hz.shape[1]):
            ax_f.plot(self.values, self.frequencies_hz[:, i], "-o", ms=2.5, lw=1.2,
                      color=f"C{i % 10}", label=f"mode {i + 1}")
            ax_z.plot(self.values, self.damping_ratios[:, i], "-o", ms=2.5, lw=1.2,
                      color=f"C{i % 10}")
        styles = ["--", ":", "-.", (0, (5, 1, 1, 1)), (0, (3, 3))]
        colours = ["0.2", "0.2", "tab:brown", "tab:olive", "tab:purple"]
        for (name, line), ls, col in zip(self.excitations.items(), styles, colours,
                                         strict=False):
            if np.all(np.isfinite(line)):
                ax_f.plot(self.values, line, color=col, ls=ls, lw=1.0, label=name)
        pos = self.frequencies_hz[np.isfinite(self.frequencies_hz)]
        if pos.size and np.all(pos > 0):
            ax_f.set_yscale("log")
        ax_f.set_ylabel("natural frequency [Hz]")
        ax_f.legend(fontsize=7, ncol=2)
        ax_f.set_title(f"{self.model}: Campbell diagram over {self.parameter}")
        ax_z.set_ylabel("damping ratio")
        from .units import label

        ax_z.set_xlabel(label(self.parameter))
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=120, bbox_inches="tight")
        return fig


def _with(params: Mapping[str, float], **changes: float) -> Mapping[str, float]:
    replace = getattr(params, "replace", None)
    if callable(replace):
        return replace(**changes)
    return {**params, **changes}


def _track(freqs: list[np.ndarray | None], shapes: list[np.ndarray | None]
           ) -> tuple[list[np.ndarray | None], int]:
    """Column order per step (``-1`` = no mode) by MAC; tracks numbered by the first valid step."""
    from scipy.optimize import linear_sum_assignment

    from .mac import mac_matrix, track_modes

    valid = [k for k, f in enumerate(freqs) if f is not None and len(f) > 0]
    orders: list[np.ndarray | None] = [None] * len(freqs)
    if not valid:
        return orders, 0
    counts = {len(freqs[k]) for k in valid}  # type: ignore[arg-type]
    if len(counts) == 1:
        order = track_modes([freqs[k] for k in valid], [shapes[k] for k in valid])
        for row, k in zip(order, valid, strict=True):
            orders[k] = row
        return orders, order.shape[1]
    # the number of oscillatory modes changes (a mode becomes overdamped): rectangular
    # Hungarian assignment on 1 − MAC to the last known shape of each track
    m = max(counts)
    first = valid[0]
    n0 = len(freqs[first])  # type: ignore[arg-type]
    last_shape: list[np.ndarray | None] = [shapes[first][:, i] for i in range(n0)]  # type: ignore[index]
    last_shape += [None] * (m - n0)
    orders[first] = np.array(list(range(n0)) + [-1] * (m - n0))
    for k in valid[1:]:
        s = shapes[k]
        known = [i for i in range(m) if last_shape[i] is not None]
        mac = mac_matrix(np.column_stack([last_shape[i] for i in known]), s)
        rows, cols = linear_sum_assignment(1.0 - mac)
        row = np.full(m, -1)
        for r, c in zip(rows, cols, strict=True):
            row[known[r]] = c
        free = [i for i in range(m) if last_shape[i] is None]
        for c in [c for c in range(s.shape[1]) if c not in set(cols.tolist())]:
            if free:
                row[free.pop(0)] = c
        for i in range(m):
            if row[i] >= 0:
                last_shape[i] = s[:, row[i]]
        orders[k] = row
    return orders, m


def campbell(model: Model, params: Mapping[str, float], sweep: tuple[str, float, float, int],
             *, switches: Mapping[str, float] | None = None,
             progress: bool = True) -> Campbell:
    """Campbell-style diagram: modes of the linearisation over a swept parameter.

    Parameters
    ----------
    model
        A loaded model.
    params
        Parameter mapping (each step applies ``params.replace(name=value)``, validated).
    sweep
        ``(name, start, stop, n)``: ``n`` equally spaced values of the parameter ``name``.
    switches
        ``gear4-paper`` printed-error switches.
    progress
        tqdm progress bar on stderr.

    Returns
    -------
    Campbell
        Modes are tracked through the sweep by their shapes (MAC,
        :func:`gearsym.mac.track_modes`), not by sorting frequencies.
    """
    from tqdm import tqdm

    if not (isinstance(sweep, tuple | list) and len(sweep) == 4):
        raise InputError("sweep must be (name, start, stop, n)")
    name, start, stop, nsteps = sweep
    if name not in model.physical_param_names:
        raise InputError(f"cannot sweep {name!r}: {model.name} has no such parameter")
    nsteps = int(nsteps)
    if nsteps < 2:
        raise InputError(f"a sweep needs at least 2 points, got {nsteps}")
    values = np.linspace(float(start), float(stop), nsteps)
    freqs: list[np.ndarray | None] = []
    zetas: list[np.ndarray | None] = []
    shapes: list[np.ndarray | None] = []
    lines: dict[str, list[float]] = {}
    failures = []
    base = dict(params.items()) if not hasattr(params, "replace") else params
    for v in (values[0], values[-1]):  # bad switches or values fail here, before the bar
        _pack(model, _with(base, **{name: float(v)}), switches)
    for v in tqdm(values, disable=not progress, file=sys.stderr, desc=f"Campbell {name}"):
        step_params = _with(base, **{name: float(v)})
        for k, val in _excitation_lines(model, _pack(model, step_params, switches)).items():
            lines.setdefault(k, []).append(val)
        try:
            md = modes(model, step_params, switches=switches)
        except (ModelError, SimulationError, np.linalg.LinAlgError) as err:
            failures.append({"value": float(v), "message": str(err)})
            freqs.append(None)
            zetas.append(None)
            shapes.append(None)
            continue
        freqs.append(md.frequencies_hz)
        zetas.append(md.damping_ratios)
        shapes.append(md.shapes)
    orders, m = _track(freqs, shapes)
    F = np.full((nsteps, m), np.nan)
    Z = np.full((nsteps, m), np.nan)
    S: list[np.ndarray | None] = [None] * nsteps
    for k, row in enumerate(orders):
        if row is None:
            continue
        ok = row >= 0
        F[k, ok] = freqs[k][row[ok]]  # type: ignore[index]
        Z[k, ok] = zetas[k][row[ok]]  # type: ignore[index]
        S[k] = np.where(ok[None, :], shapes[k][:, np.maximum(row, 0)], np.nan)  # type: ignore[index]
    tm = np.full((max(nsteps - 1, 0), m), np.nan)
    from .mac import mac_matrix

    for k in range(1, nsteps):
        if S[k] is None or S[k - 1] is None:
            continue
        for i in range(m):
            a, b = S[k - 1][:, i], S[k][:, i]  # type: ignore[index]
            if np.all(np.isfinite(a)) and np.all(np.isfinite(b)):
                tm[k - 1, i] = mac_matrix(a, b)[0, 0]
    return Campbell(model=model.name, parameter=name, values=values, frequencies_hz=F,
                    damping_ratios=Z, tracking_mac=tm,
                    excitations={k: np.asarray(v) for k, v in lines.items()},
                    failures=failures)


# ---------------------------------------------------------------------------------------------
# frequency responses
# ---------------------------------------------------------------------------------------------
_UNITS = {"theta1_dot": "rad/s", "theta4_dot": "rad/s", "u": "m", "mesh_force": "N"}


@dataclass(frozen=True)
class FRF:
    """Frequency response functions of the linearisation.

    Attributes
    ----------
    f_hz : ndarray, shape (n_f,)
    response : ndarray of complex, shape (n_outputs, n_inputs, n_f)
        ``H(j 2π f) = C (j 2π f I − A)⁻¹ B + D`` (output unit per N·m of input torque).
    input_names, output_names : tuple of str
    model : str
    """

    f_hz: np.ndarray
    response: np.ndarray
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    model: str

    def get(self, output: str, input: str) -> np.ndarray:
        """The FRF from ``input`` to ``output``."""
        return self.response[self.output_names.index(output), self.input_names.index(input)]

    def to_dict(self) -> dict[str, Any]:
        resp = {o: {i: {"magnitude": np.abs(self.get(o, i)).tolist(),
                        "phase_deg": np.degrees(np.angle(self.get(o, i))).tolist(),
                        **_complex_json(self.get(o, i))}
                    for i in self.input_names} for o in self.output_names}
        return {"model": self.model, "f_hz": self.f_hz.tolist(),
                "input_names": list(self.input_names), "output_names": list(self.output_names),
                "response": resp}

    def peaks(self) -> list[dict[str, Any]]:
        """Local maxima of each |H| (frequency, magnitude)."""
        out = []
        for o in self.output_names:
            for i in self.input_names:
                mag = np.abs(self.get(o, i))
                k = np.flatnonzero((mag[1:-1] > mag[:-2]) & (mag[1:-1] > mag[2:])) + 1
                out.extend({"output": o, "input": i, "f_hz": float(self.f_hz[j]),
                            "magnitude": float(mag[j])} for j in k)
        return out

    def plot(self, path: str | None = None) -> Any:
        """Bode plots (magnitude in dB and phase) per output, one line per input. Returns Figure."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        no = len(self.output_names)
        fig, axes = plt.subplots(no, 2, figsize=(10, 2.4 * no), sharex=True, squeeze=False)
        for r, o in enumerate(self.output_names):
            for c, i in enumerate(self.input_names):
                h = self.get(o, i)
                with np.errstate(divide="ignore"):
                    axes[r, 0].semilogx(self.f_hz, 20 * np.log10(np.abs(h)), color=f"C{c}",
                                        label=f"from {i}")
                axes[r, 1].semilogx(self.f_hz, np.degrees(np.unwrap(np.angle(h))), color=f"C{c}")
            unit = _UNITS.get(o, "")
            axes[r, 0].set_ylabel(f"{o}\n[dB re 1 {unit}/(N m)]", fontsize=8)
            axes[r, 1].set_ylabel("phase [deg]", fontsize=8)
            for ax in axes[r]:
                ax.grid(True, which="both", lw=0.3)
        axes[0, 0].legend(fontsize=7)
        axes[-1, 0].set_xlabel("frequency [Hz]")
        axes[-1, 1].set_xlabel("frequency [Hz]")
        fig.suptitle(f"{self.model}: frequency responses")
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=120, bbox_inches="tight")
        return fig


def frf_from_linearization(lin: Linearization, f_hz: Sequence[float] | np.ndarray | None = None,
                           *, n: int = 600) -> FRF:
    """FRFs of a :class:`Linearization` (see :func:`frf`)."""
    if f_hz is None:
        lam = np.linalg.eigvals(lin.A)
        mod = np.abs(lam)
        mod = mod[mod > 1e-9 * mod.max()]
        lo, hi = mod.min() / (2 * np.pi) / 10, mod.max() / (2 * np.pi) * 10
        f = np.logspace(np.log10(lo), np.log10(hi), int(n))
    else:
        f = np.asarray(f_hz, dtype=float).ravel()
        if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f < 0):
            raise InputError("f_hz must be non-empty, finite and non-negative")
    nx = lin.A.shape[0]
    H = np.empty((lin.C.shape[0], lin.B.shape[1], f.size), dtype=complex)
    eye = np.eye(nx)
    for k, fk in enumerate(f):
        try:
            X = np.linalg.solve(2j * np.pi * fk * eye - lin.A, lin.B)
        except np.linalg.LinAlgError:
            H[:, :, k] = np.nan  # a pole on the axis (the rigid-body mode at f = 0)
            continue
        H[:, :, k] = lin.C @ X + lin.D
    return FRF(f_hz=f, response=H, input_names=lin.input_names, output_names=lin.output_names,
               model=lin.model)


def frf(model: Model, params: Mapping[str, float] | np.ndarray,
        f_hz: Sequence[float] | np.ndarray | None = None, *,
        switches: Mapping[str, float] | None = None, n: int = 600,
        inputs: Sequence[str] = tuple(INPUTS), outputs: Sequence[str] = DEFAULT_OUTPUTS) -> FRF:
    """Frequency responses from ``T_t`` and ``T_m`` to ``θ̇1``, ``θ̇4``, ``u`` and the mesh force.

    Parameters
    ----------
    model, params, switches
        As :func:`linearize`.
    f_hz
        Frequencies [Hz]; default ``n`` log-spaced points from a tenth of the lowest to ten
        times the highest natural frequency.
    n
        Number of default frequencies.
    inputs, outputs
        As :func:`linearize`.

    Returns
    -------
    FRF
    """
    lin = linearize(model, params, switches=switches, inputs=inputs, outputs=outputs)
    return frf_from_linearization(lin, f_hz, n=n)


# ---------------------------------------------------------------------------------------------
# Floquet analysis of the model
# ---------------------------------------------------------------------------------------------
def _monodromy_c(model: Model, t0: float, period: float, n_steps: int, x: np.ndarray,
                 p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    f = model.cfunc("rk4_monodromy")
    xx = np.array(x, dtype=float)
    pp = np.ascontiguousarray(p, dtype=float)
    M = np.empty((model.nx, model.nx))
    done = f(t0, period, n_steps, xx.ctypes.data_as(_DP), pp.ctypes.data_as(_DP),
             M.ctypes.data_as(_DP))
    if done < n_steps:
        raise SimulationError(f"{model.name}: the variational equations became non-finite "
                              f"after {done} of {n_steps} RK4 steps")
    return xx, M


def _monodromy_py(model: Model, t0: float, period: float, n_steps: int, x: np.ndarray,
                  p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The same RK4 on state + variational equations, through model.rhs/jac (any backend)."""
    nx = model.nx
    h = period / n_steps

    def f(t: float, z: np.ndarray) -> np.ndarray:
        xs, phi = z[:nx], z[nx:].reshape(nx, nx)
        return np.concatenate([model.rhs(t, xs, p), (model.jac(t, xs, p) @ phi).ravel()])

    z = np.concatenate([np.asarray(x, dtype=float), np.eye(nx).ravel()])
    for k in range(n_steps):
        t = t0 + k * h
        k1 = f(t, z)
        k2 = f(t + h / 2, z + h / 2 * k1)
        k3 = f(t + h / 2, z + h / 2 * k2)
        k4 = f(t + h, z + h * k3)
        z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if not np.all(np.isfinite(z)):
            raise SimulationError(f"{model.name}: the variational equations became non-finite "
                                  f"after {k} of {n_steps} RK4 steps")
    return z[:nx].copy(), z[nx:].reshape(nx, nx).copy()


def _monodromy(model: Model, t0: float, period: float, n_steps: int, x: np.ndarray,
               p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    if model.backend == "c":
        return _monodromy_c(model, t0, period, n_steps, x, p)
    return _monodromy_py(model, t0, period, n_steps, x, p)


def _orbit_u(model: Model, t0: float, period: float, n_steps: int, x0: np.ndarray,
             p: np.ndarray) -> np.ndarray:
    """Mesh deflection along one period from x0 (RK4, same steps as the monodromy)."""
    h = period / n_steps
    if model.backend == "c":
        f = model.cfunc("rk4")
        xx = np.array(x0, dtype=float)
        pp = np.ascontiguousarray(p, dtype=float)
        out = np.empty((n_steps + 1, model.nx))
        f(t0, h, n_steps, 1, xx.ctypes.data_as(_DP), pp.ctypes.data_as(_DP),
          out.ctypes.data_as(_DP))
    else:
        out = np.empty((n_steps + 1, model.nx))
        out[0] = x0
        z = np.array(x0, dtype=float)
        for k in range(n_steps):
            t = t0 + k * h
            k1 = model.rhs(t, z, p)
            k2 = model.rhs(t + h / 2, z + h / 2 * k1, p)
            k3 = model.rhs(t + h / 2, z + h / 2 * k2, p)
            k4 = model.rhs(t + h, z + h * k3, p)
            z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            out[k + 1] = z
    t = t0 + h * np.arange(n_steps + 1)
    return model.outputs(t, out, p)["u"]


@dataclass(frozen=True)
class ModelFloquet:
    """Floquet analysis of the linearisation about the periodic orbit of a model.

    Attributes
    ----------
    model : str
    period : float
        ``T = 1/(2 f_m)`` [s], the period of ``K_m(t)``.
    result : FloquetResult
        Multipliers of the full monodromy matrix (for a steady rotation one of them is the
        rigid-body multiplier 1).
    reduced : FloquetResult
        Without the rigid-body direction (the monodromy on the quotient space); its
        ``verdict`` is the verdict. For a static equilibrium the same as ``result``.
    rigid_multiplier : float or None
        ``vᵀ M v / vᵀ v`` for the rigid-body direction ``v = (d, 0)`` (1 up to rounding).
    verdict : str
        ``stable``, ``unstable`` or ``marginal`` (of ``reduced``).
    x0 : ndarray
        Start state (``t = t0``) of the periodic orbit (periodic up to ``Ω T d`` in positions
        for a steady rotation).
    mean_speed : float
        ``Ω`` for a steady rotation, else 0.
    in_contact : bool
        The orbit stays on the operating point's contact side (``s·u > σ`` throughout);
        otherwise the linearisation does not describe the motion.
    contact_margin : float
        ``min (s·u) − σ`` over the orbit [m].
    newton_iterations : int
    residual : float
        ``max |x(T) − x0 − Ω T (d, 0)|`` at the solution.
    n_steps : int
        RK4 steps per period.
    operating_point : OperatingPoint
        Of the averaged system (the Newton start).
    """

    model: str
    period: float
    result: FloquetResult
    reduced: FloquetResult
    rigid_multiplier: float | None
    verdict: str
    x0: np.ndarray
    mean_speed: float
    in_contact: bool
    contact_margin: float
    newton_iterations: int
    residual: float
    n_steps: int
    operating_point: OperatingPoint

    @property
    def multipliers(self) -> np.ndarray:
        return self.result.multipliers

    @property
    def spectral_radius(self) -> float:
        """Spectral radius without the rigid-body multiplier."""
        return self.reduced.spectral_radius

    def to_dict(self) -> dict[str, Any]:
        return {
            "model": self.model,
            "period": self.period,
            "verdict": self.verdict,
            "spectral_radius": self.spectral_radius,
            "multipliers": _complex_json(self.result.multipliers),
            "multipliers_without_rigid_body": _complex_json(self.reduced.multipliers),
            "exponents": _complex_json(self.reduced.exponents),
            "rigid_multiplier": self.rigid_multiplier,
            "x0": self.x0.tolist(),
            "mean_speed": self.mean_speed,
            "in_contact": self.in_contact,
            "contact_margin": self.contact_margin,
            "newton_iterations": self.newton_iterations,
            "residual": self.residual,
            "n_steps": self.n_steps,
            "monodromy": self.result.monodromy.tolist(),
            "operating_point": self.operating_point.to_dict(),
        }

    def summary(self) -> str:
        lines = [f"{self.model}: Floquet analysis over T = {self.period:.6g} s "
                 f"({self.n_steps} RK4 steps), verdict: {self.verdict} "
                 f"(spectral radius {self.spectral_radius:.9g})"]
        if self.rigid_multiplier is not None:
            lines.append(f"rigid-body multiplier {self.rigid_multiplier:.12g} (excluded); "
                         f"mean speed {self.mean_speed:.6g} rad/s")
        lines.append("multipliers: " + ", ".join(
            f"{z.real:.6g}{z.imag:+.6g}j (|{abs(z):.6g}|)" for z in self.reduced.multipliers))
        lines.append(f"periodic orbit: Newton {self.newton_iterations} iterations, residual "
                     f"{self.residual:.3g}; contact margin {self.contact_margin:.4g} m"
                     + ("" if self.in_contact else " -- THE ORBIT LEAVES CONTACT"))
        return "\n".join(lines)

    def plot(self, path: str | None = None) -> Any:
        """Multipliers in the complex plane (:meth:`FloquetResult.plot`). Returns the Axes."""
        ax = self.reduced.plot(path=None)
        ax.set_title(f"{self.model}: Floquet multipliers ({self.verdict})")
        if path is not None:
            ax.figure.savefig(path, dpi=120, bbox_inches="tight")
        return ax


def _lambda_max(model: Model, x: np.ndarray, p: np.ndarray, period: float, t0: float) -> float:
    """Largest |eigenvalue| of the Jacobian over one period (the generic Floquet tool's)."""
    from .floquet import _max_eig_modulus

    return _max_eig_modulus(lambda t: model.jac(t, x, p), t0, period)


def _default_steps(lam: float, period: float) -> int:
    """RK4 steps per period that keep ``h |lambda|max <= _RK4_H_LAMBDA``."""
    return max(_RK4_MIN_STEPS, int(np.ceil(period * lam / _RK4_H_LAMBDA)))


#: RK4's stability limit on the imaginary axis is |h λ| = 2√2 ≈ 2.83
_RK4_STABLE_H_LAMBDA = 2.8


def _newton_orbit(model: Model, p: np.ndarray, x0: np.ndarray, omega: float,
                  v: np.ndarray | None, q_ref: np.ndarray, period: float, steps: int, t0: float,
                  newton_tol: float, max_iter: int) -> tuple[np.ndarray, float, int, bool]:
    """Newton on ``x(T; x0) − x0 (− Ω T v) = 0`` with ``M − I`` as the Jacobian."""
    n = len(q_ref)
    nx = model.nx
    eye = np.eye(nx)
    x0 = x0.copy()
    for it in range(1, max_iter + 1):
        xT, M = _monodromy(model, t0, period, steps, x0, p)
        if v is None:
            G = xT - x0
            J = M - eye
        else:
            G = np.append(xT - x0 - period * omega * v, v[:n] @ (x0[:n] - q_ref))
            J = np.zeros((nx + 1, nx + 1))
            J[:nx, :nx] = M - eye
            J[:nx, nx] = -period * v
            J[nx, :n] = v[:n]
        try:
            dz = np.linalg.solve(J, -G)
        except np.linalg.LinAlgError as err:
            raise SimulationError(f"{model.name}: the period map has a singular Jacobian "
                                  f"(a Floquet multiplier 1): {err}") from err
        if not np.all(np.isfinite(dz)):
            raise SimulationError(f"{model.name}: Newton step is not finite")
        x0 = x0 + dz[:nx]
        if v is not None:
            omega += float(dz[nx])
        if float(np.abs(dz).max()) <= newton_tol * max(float(np.abs(x0).max()), 1e-300):
            return x0, omega, it, True
    return x0, omega, max_iter, False


def model_floquet(model: Model, params: Mapping[str, float] | np.ndarray, *,
                  switches: Mapping[str, float] | None = None, n_steps: int | None = None,
                  tol: float = 1e-6, newton_tol: float = 1e-10, max_iter: int = 8,
                  t0: float = 0.0) -> ModelFloquet:
    """Floquet multipliers of the time-periodic linearisation about the periodic orbit.

    The mesh stiffness ``K_m(t)`` (period ``T = 1/(2 f_m)``) is the only excitation
    (``T_0 = e_0 = T_j = 0``, :func:`periodic_parameters`). The periodic orbit is found by
    Newton on the period map, ``x(T; x0) − x0 = 0``, with the monodromy matrix ``M`` as its
    Jacobian (``M − I``), starting from the operating point of the averaged system (if that
    fails because the first iterates leave contact, by continuation in the fluctuation
    amplitude ``K_0`` at a fixed mean stiffness, from the averaged system up); the state
    and the variational equations ``Φ' = J(t, x(t)) Φ`` are integrated together by the
    generated C function ``<v>_rk4_monodromy`` (the generated Jacobian; a Python RK4 of the
    same equations with the CasADi backend). For a steady rotation the orbit is periodic
    up to the rigid-body rotation: ``x(T) − x0 = Ω T (d, 0)`` with the mean speed ``Ω`` as an
    extra unknown and ``dᵀ(q0 − q_op) = 0`` fixing the phase; the multiplier 1 of the
    rigid-body direction is reported and excluded from the verdict.

    Parameters
    ----------
    model, params, switches
        As :func:`linearize`.
    n_steps
        RK4 steps per period (default: ``|h λ_max| ≤ 0.02``, at least 200).
    tol
        Marginal band of the verdict (:func:`gearsym.floquet.floquet_from_monodromy`).
    newton_tol, max_iter
        Newton stops when a step is below ``newton_tol`` relative to the state; a Newton run
        that needs more than ``max_iter`` iterations (the map is affine in contact, so 2
        suffice there) triggers a smaller continuation step.
    t0
        Start of the period.

    Returns
    -------
    ModelFloquet

    Raises
    ------
    OperatingPointError
        No operating point in contact.
    SimulationError
        The integration diverged or Newton failed to converge.
    """
    from .floquet import floquet_from_monodromy

    n = _n_coordinates(model)
    pp = periodic_parameters(model, params, switches=switches)
    f_m = float(pp[_param_index(model, "f_m")])
    if not (np.isfinite(f_m) and f_m > 0):
        raise InputError(f"the mesh frequency f_m must be positive for a Floquet analysis, "
                         f"got {f_m!r}")
    period = 1.0 / (2.0 * f_m)
    op = operating_point(model, params, switches=switches)
    lam = _lambda_max(model, op.x, pp, period, t0)
    steps = int(n_steps) if n_steps is not None else _default_steps(lam, period)
    if steps < 1:
        raise InputError(f"n_steps must be at least 1, got {steps}")
    if n_steps is not None:
        h_lam = period / steps * lam
        if h_lam > _RK4_STABLE_H_LAMBDA:
            need = _default_steps(lam, period)
            raise InputError(
                f"{steps} RK4 steps per period are beyond RK4's stability limit "
                f"(h |lambda|max = {h_lam:.3g} > {_RK4_STABLE_H_LAMBDA}): the multipliers would "
                f"be meaningless; use at least {math.ceil(steps * h_lam / _RK4_STABLE_H_LAMBDA)}"
                f" steps (the default, {need}, keeps h |lambda|max <= {_RK4_H_LAMBDA})")
    d = op.rigid_direction
    v = None if d is None else np.concatenate([d, np.zeros(n)])
    ik0, ikm = _param_index(model, "K_0"), _param_index(model, "K_m0")
    k0 = float(pp[ik0])

    def level(lam: float) -> np.ndarray:
        """Fluctuation K_0 scaled by lam, mean stiffness K_m0 + K_0/2 kept."""
        q = pp.copy()
        q[ik0] = lam * k0
        q[ikm] = pp[ikm] + 0.5 * (1.0 - lam) * k0
        return q

    # Newton from the averaged operating point; if it fails (the first iterates leave contact
    # and the period map is not affine there), continuation in the fluctuation amplitude:
    # lam = 0 is the averaged system, whose periodic orbit is the operating point itself
    x0, omega = op.x.copy(), op.turbine_speed
    iters = 0
    lam_done, step = 0.0, 1.0
    while True:
        lam = min(1.0, lam_done + step)
        try:
            xs, om, it, ok = _newton_orbit(model, level(lam), x0, omega, v, op.x[:n], period,
                                           steps, t0, newton_tol, max_iter)
        except SimulationError:
            ok, it = False, max_iter
        iters += it
        if ok:
            x0, omega, lam_done = xs, om, lam
            if lam_done >= 1.0:
                break
            step *= 2.0
        else:
            step /= 4.0
            if step < 1.0 / 256:
                raise SimulationError(
                    f"{model.name}: Newton on the period map did not converge (continuation in "
                    f"K_0 stopped at {lam_done * k0:.6g} of {k0:.6g}); the periodic response "
                    "probably leaves contact")
    xT, M = _monodromy(model, t0, period, steps, x0, pp)
    G = xT - x0 - (0.0 if v is None else period * omega * v)
    residual = float(np.abs(G).max())
    full = floquet_from_monodromy(M, period, tol=tol)
    if v is None:
        reduced, rigid_mult = full, None
    else:
        vn = v / np.linalg.norm(v)
        rigid_mult = float(vn @ M @ vn)
        Q = scipy.linalg.null_space(vn[None, :])
        reduced = floquet_from_monodromy(Q.T @ M @ Q, period, tol=tol)
    s = _SIDES[op.side]
    u = _orbit_u(model, t0, period, steps, x0, pp)
    margin = float(np.min(s * u) - op.sigma)
    return ModelFloquet(model=model.name, period=period, result=full, reduced=reduced,
                        rigid_multiplier=rigid_mult, verdict=reduced.verdict, x0=x0,
                        mean_speed=float(omega) if v is not None else 0.0,
                        in_contact=margin > 0, contact_margin=margin, newton_iterations=iters,
                        residual=residual, n_steps=steps, operating_point=op)


def model_stability_chart(model: Model, params: Mapping[str, float],
                          x: tuple[str, float, float, int], y: tuple[str, float, float, int], *,
                          switches: Mapping[str, float] | None = None,
                          n_steps: int | None = None, tol: float = 1e-6,
                          progress: bool = True,
                          checkpoint: str | os.PathLike[str] | None = None) -> StabilityChart:
    """Floquet stability chart of the model over two parameters (e.g. ``f_m`` and ``K_0``).

    Each grid point runs :func:`model_floquet` (periodic orbit by Newton, monodromy in C);
    the spectral radius excludes the rigid-body multiplier. Points without an operating point
    in contact, whose Newton fails, or whose periodic orbit leaves contact are NaN (counted in
    ``n_failed``).

    Parameters
    ----------
    model, params, switches
        As :func:`model_floquet`.
    x, y
        ``(name, start, stop, n)`` of each axis.
    n_steps, tol
        As :func:`model_floquet`.
    progress
        tqdm progress bar on stderr.
    checkpoint
        ``.npz`` file the chart is saved to while it runs; an interrupted chart resumes from
        it (see :func:`gearsym.floquet.stability_chart`). The model, its options and backend,
        the parameters and switches are part of the checkpoint's identity.

    Returns
    -------
    gearsym.floquet.StabilityChart
    """
    from .floquet import stability_chart

    axes = []
    for ax in (x, y):
        if not (isinstance(ax, tuple | list) and len(ax) == 4):
            raise InputError("each chart axis must be (name, start, stop, n)")
        name, a, b, k = ax
        if name not in model.physical_param_names:
            raise InputError(f"cannot sweep {name!r}: {model.name} has no such parameter")
        if int(k) < 1:
            raise InputError(f"chart axis {name} needs at least 1 point")
        axes.append((name, np.linspace(float(a), float(b), int(k))))
    (xn, xs), (yn, ys) = axes
    if xn == yn:
        raise InputError("the two chart axes must be different parameters")
    base = dict(params.items()) if not hasattr(params, "replace") else params

    def build(xv: float, yv: float) -> Mapping[str, float]:
        try:
            return _with(base, **{xn: float(xv), yn: float(yv)})
        except ModelError as err:  # pragma: no cover - ParameterError is not a ModelError
            raise SimulationError(str(err)) from err

    def period_of(xv: float, yv: float) -> float:
        fm = {xn: xv, yn: yv}.get("f_m", base["f_m"])
        return 1.0 / (2.0 * float(fm)) if fm > 0 else float("nan")

    def mono(system: Mapping[str, float], period: float) -> np.ndarray:
        try:
            res = model_floquet(model, system, switches=switches, n_steps=n_steps, tol=tol)
        except (ModelError, InputError) as err:
            raise SimulationError(str(err)) from err
        if not res.in_contact:
            raise SimulationError("the periodic orbit leaves contact")
        return res.reduced.monodromy

    identity = json.dumps({"model": model.name, "options": model.options,
                           "backend": model.backend,
                           "params": {k: float(v) for k, v in base.items()},
                           "switches": dict(switches or {}), "n_steps": n_steps},
                          sort_keys=True, default=str)
    return stability_chart(build, period_of, xs, ys, progress=progress, tol=tol,
                           monodromy_fn=mono, x_label=xn, y_label=yn, checkpoint=checkpoint,
                           checkpoint_key=identity)
