"""Lagrange's equations of the drivetrain: 6-DOF, and the 4-DOF model derived two ways.

Method. Lagrange's equations are written out with the Rayleigh dissipation function,

    d/dt ∂L/∂q̇_i − ∂L/∂q_i + ∂D/∂q̇_i = Q_i,     L = T − V,

rather than through ``sympy.physics.mechanics.LagrangesMethod``. Why: the model is defined
by energies in generalised coordinates (two of them axial translations with no reference
frame to speak of), the mesh damping is a *gated* Rayleigh term ``½ C_m h(u) u̇²`` and the mesh
potential ``K_m(t) G(u)`` is explicitly time dependent; ``LagrangesMethod`` has no Rayleigh
function and would need every dissipative and external load dressed up as a force on a
``Point`` in a ``ReferenceFrame``. Written out, each term of each equation can be traced back
to one term of ``T``, ``V``, ``D`` or ``Q`` — which is what an audit needs. (The tests check
the 6-DOF equations once more against ``LagrangesMethod``.)

The 4-DOF model (no-slip constraint x2 = r2 θ2, x3 = r3 θ3) is derived

(a) by substituting the constraint into T, V, D and u before forming the equations, and
(b) from the 6-DOF equations with the constraint Φ(q) = 0 enforced by Lagrange multipliers,
    ``M q̈ = F + Φ_qᵀ λ``, ``Φ_q q̈ = 0``, the multipliers eliminated as
    ``λ = −(Φ_q M⁻¹ Φ_qᵀ)⁻¹ Φ_q M⁻¹ F``.

``λ`` are the axial forces the bearings' constraint must supply to keep x = r θ.

The constraint has two readings (``Options.constraint``): eqs. (14)–(15) as printed
(x3 = r3 θ3) or mirrored (x3 = −r3 θ3); ``gear4`` defaults to the printed one.

The torsional model ``gear4_torsional`` holds the axial coordinates at zero (x2 = x3 = 0): the
four-inertia torsional drivetrain with a helical mesh, which keeps its rigid-body mode.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass, field

import sympy as sp

from .physics import Drivetrain, Options
from .symbols import P, t


@dataclass
class EquationsOfMotion:
    """``mass_matrix · q̈ = forcing`` and the explicit first-order form, in state symbols.

    Attributes
    ----------
    coordinates
        names of the generalised coordinates q.
    states
        SymPy symbols of the state vector ``x = (q, q̇)`` (names ``theta1 … theta1_dot …``).
    mass_matrix, forcing
        ``M(q) q̈ = F(t, q, q̇)`` (SymPy's vocabulary), in state symbols.
    rhs
        explicit first-order right-hand side ``ẋ = (q̇, M⁻¹ F)``.
    outputs
        named derived signals (mesh deflection, force, energies, multipliers, …).
    """

    coordinates: tuple[str, ...]
    states: list[sp.Symbol]
    mass_matrix: sp.Matrix
    forcing: sp.Matrix
    rhs: sp.Matrix
    outputs: dict[str, sp.Expr] = field(default_factory=dict)

    @property
    def accelerations(self) -> sp.Matrix:
        n = len(self.coordinates)
        return self.rhs[n:, 0]


def state_symbols(names: tuple[str, ...]) -> tuple[list[sp.Symbol], list[sp.Symbol]]:
    """Symbols of the coordinates and of their rates (``name_dot``)."""
    q = [sp.Symbol(n, real=True) for n in names]
    qd = [sp.Symbol(n + "_dot", real=True) for n in names]
    return q, qd


def to_states(expr: sp.Expr, q: list, qd: list, qs: list, qds: list) -> sp.Expr:
    """Replace ``q̇_i(t)`` and ``q_i(t)`` by plain symbols.

    One structural replacement (``xreplace``: a rate ``q̇_i(t)`` is matched whole before the
    ``q_i(t)`` inside it); the expressions hold no higher derivatives (:func:`mass_and_forcing`
    has taken the accelerations out).
    """
    return expr.xreplace({a: b for a, b in zip(qd, qds, strict=True)}
                         | {a: b for a, b in zip(q, qs, strict=True)})


@functools.lru_cache(maxsize=64)
def _dissipation_force(D: sp.Expr, qdi: sp.Expr) -> sp.Expr:
    """``∂D/∂q̇_i`` (memoized: the equations and the dissipated power both use it)."""
    return sp.diff(D, qdi)


def lagrange_residuals(sys: Drivetrain) -> list[sp.Expr]:
    """``d/dt ∂L/∂q̇ − ∂L/∂q + ∂D/∂q̇ − Q`` for each coordinate (zero on solutions)."""
    L = sys.T - sys.V
    out = []
    for qi, qdi, Qi in zip(sys.q, sys.qd, sys.Q, strict=True):
        out.append(sp.diff(sp.diff(L, qdi), t) - sp.diff(L, qi) + _dissipation_force(sys.D, qdi)
                   - Qi)
    return out


def mass_and_forcing(residuals: list[sp.Expr], qdd: list) -> tuple[sp.Matrix, sp.Matrix]:
    """Split residuals linear in q̈ into ``M q̈ − F``."""
    R = sp.Matrix(residuals)
    M = R.jacobian(qdd)
    F = -(R.xreplace({a: 0 for a in qdd}))
    return M.applyfunc(sp.expand), F.applyfunc(sp.expand)


def _energy_outputs(sys: Drivetrain, conv, conv_q=None) -> dict[str, sp.Expr]:
    """Energies and power terms: d(E_kin+E_pot)/dt = P_ext − P_diss + P_explicit.

    ``P_explicit`` is the power of the mesh excitations: ∂V/∂t with q held fixed, and with the
    rotating mesh also ∂V/∂φ · θ̇2 (``conv_q`` converts q only, leaving the mesh angle φ(t)).
    """
    p_ext = sum((Qi * qdi for Qi, qdi in zip(sys.Q, sys.qd, strict=True)), sp.Integer(0))
    p_diss = sum((_dissipation_force(sys.D, qdi) * qdi for qdi in sys.qd), sp.Integer(0))
    V = conv(sys.V)
    if sys.mesh_angle is None:
        p_expl = sp.diff(V, t)  # V depends on t through K_m(t) and e(t), q held fixed
    else:
        p_expl = conv(sp.diff((conv_q or conv)(sys.V), t))
    return {
        "E_kin": conv(sys.T),
        "E_pot": V,
        "P_ext": conv(p_ext),
        "P_diss": conv(p_diss),
        "P_explicit": p_expl,
    }


def _signal_outputs(sys: Drivetrain, conv) -> dict[str, sp.Expr]:
    return {
        "u": conv(sys.u),
        "u_dot": conv(sys.udot),
        "mesh_force": conv(sys.mesh_force),
        "K_m": conv(sys.exc["K_m"]),
        "T_t": conv(sys.exc["T_t"]),
        "T_m": conv(sys.exc["T_m"]),
    }


def mesh_angle_subs(sys: Drivetrain, conv):
    """``conv`` extended by the substitution of the mesh angle φ(t) → θ2 (and φ̇ → θ̇2).

    ``sys.mesh_angle`` exists only with the rotating mesh option; it is a coordinate function
    that is not differentiated against, so the mesh force acts through the rigid geometry.
    """
    if sys.mesh_angle is None:
        return conv
    qs, qds = state_symbols(sys.names)
    phi = sys.mesh_angle
    sub = {phi.diff(t): qds[1], phi: qs[1]}

    def conv_phi(expr: sp.Expr) -> sp.Expr:
        return conv(expr).subs(sub)

    return conv_phi


def _equations(sys: Drivetrain, extra: dict[str, sp.Expr] | None = None) -> EquationsOfMotion:
    """Lagrange's equations of ``sys`` in state symbols, with the named outputs."""
    qs, qds = state_symbols(sys.names)
    conv_q = functools.partial(to_states, q=sys.q, qd=sys.qd, qs=qs, qds=qds)
    conv = mesh_angle_subs(sys, conv_q)
    M, F = mass_and_forcing(lagrange_residuals(sys), sys.qdd)
    M, F = M.applyfunc(conv), F.applyfunc(conv)
    rhs = sp.Matrix([*qds, *M.LUsolve(F)])
    outs = _signal_outputs(sys, conv) | (extra or {}) | _energy_outputs(sys, conv, conv_q)
    return EquationsOfMotion(sys.names, qs + qds, M, F, rhs, outs)


def equation_options(opts: Options) -> Options:
    """``opts`` with the backlash form at its default: the equations hold the abstract dead
    zone ``f``, ``G``, ``h`` (the form, exact or smooth, is substituted when the model is lowered),
    so the option sets that differ only in it share one derivation (the caches are keyed on
    this)."""
    return dataclasses.replace(opts, backlash=Options().backlash)


def _shared_by_backlash_forms(fn):
    """``fn(opts, inputs)`` memoized on ``(equation_options(opts), inputs)``."""
    cached = functools.lru_cache(maxsize=16)(fn)

    @functools.wraps(fn)
    def wrapper(opts: Options = Options(), inputs: bool = False):
        return cached(equation_options(opts), inputs)

    return wrapper


@_shared_by_backlash_forms
def gear6(opts: Options = Options(), inputs: bool = False) -> EquationsOfMotion:
    """Lagrange's equations of the 6-DOF model (θ1..θ4, x2, x3) (``opts.constraint`` unused);
    with ``inputs`` the loads are the input symbols (:func:`physics.excitations`)."""
    return _equations(Drivetrain(opts, axial="free", inputs=inputs))


@_shared_by_backlash_forms
def gear4(opts: Options = Options(), inputs: bool = False) -> EquationsOfMotion:
    """4-DOF model, derivation (a): the no-slip constraint substituted into T, V, D and u.

    Its outputs include the axial constraint forces ``lambda2``, ``lambda3`` from derivation
    (b) (:func:`multipliers`).
    """
    mult = multipliers(opts, inputs)
    return _equations(Drivetrain(opts, axial="no-slip", inputs=inputs),
                      {"lambda2": mult.lam[0], "lambda3": mult.lam[1]})


@_shared_by_backlash_forms
def gear4_torsional(opts: Options = Options(), inputs: bool = False) -> EquationsOfMotion:
    """4-DOF torsional model: the axial coordinates held at zero (x2 = x3 = 0).

    The paper's text says "only rotation is allowed"; holding the axial coordinates (rather
    than tying them to the rotation) gives the classic four-inertia torsional drivetrain with a
    helical mesh, whose mesh acts along r cos β, and which keeps the rigid-body mode.
    """
    return _equations(Drivetrain(opts, axial="held", inputs=inputs))


@dataclass
class ConstrainedResult:
    """Derivation (b): the 6-DOF equations with the no-slip constraint by multipliers."""

    accelerations: sp.Matrix  # θ̈1..θ̈4 in the 4-DOF state symbols
    lam: sp.Matrix  # (λ2, λ3): axial constraint forces on x2 and x3 [N]
    constraint_jacobian: sp.Matrix  # Φ_q


@_shared_by_backlash_forms
def multipliers(opts: Options = Options(), inputs: bool = False) -> ConstrainedResult:
    """The 4-DOF model from gear6 by Lagrange multipliers, and the multipliers themselves."""
    six = gear6(dataclasses.replace(opts, constraint="printed"), inputs)  # no constraint
    q6 = six.states[:6]
    qd6 = six.states[6:]
    r2, r3 = P["r2"], P["r3"]
    th1, th2, th3, th4, x2, x3 = q6
    s3 = 1 if opts.constraint == "printed" else -1
    phi = sp.Matrix([x2 - r2 * th2, x3 - s3 * r3 * th3])
    Phi_q = phi.jacobian(q6)
    # evaluate on the constraint manifold: x = r θ, ẋ = r θ̇ (Φ_q is constant: Φ̈ = Φ_q q̈)
    on = {x2: r2 * th2, x3: s3 * r3 * th3, qd6[4]: r2 * qd6[1], qd6[5]: s3 * r3 * qd6[2]}
    M = six.mass_matrix.xreplace(on)
    F = six.forcing.xreplace(on)
    Minv = M.inv()
    S = Phi_q * Minv * Phi_q.T
    lam = -(S.inv() * Phi_q * Minv * F)
    acc = Minv * (F + Phi_q.T * lam)
    # the 4-DOF state symbols are the same names (theta*, theta*_dot)
    return ConstrainedResult(acc[:4, 0], lam, Phi_q)
