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

The system comes from a drivetrain description (:mod:`derivation.drivetrain`): its elements'
terms summed into T, V, D and Q (:class:`~derivation.drivetrain.assemble.Assembly`). The
paper's models are the shipped descriptions ``gear6``, ``gear4`` and ``gear4-torsional``.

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

from .drivetrain.assemble import Assembly
from .drivetrain.description import Description, shipped
from .physics import Options
from .symbols import t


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


@functools.lru_cache(maxsize=16)
def _terms(expr: sp.Expr) -> tuple[sp.Expr, ...]:
    return sp.Add.make_args(expr)


def _partial(expr: sp.Expr, v: sp.Expr) -> sp.Expr:
    """``sp.diff(expr, v)`` for a coordinate or rate ``v`` (``q_i(t)``, ``q̇_i(t)``): the sum
    of the derivatives of the terms that hold ``v`` (``Add`` differentiates term by term; a
    term without ``v`` contributes a zero), the same expression. ``sp.diff`` differentiates
    every term that depends on ``t`` (all of an energy's), once for each coordinate: with many
    meshes that grew with the number of terms times the number of coordinates."""
    return sp.Add(*[sp.diff(a, v) for a in _terms(expr) if a.has(v)])


@functools.lru_cache(maxsize=64)
def _dissipation_force(D: sp.Expr, qdi: sp.Expr) -> sp.Expr:
    """``∂D/∂q̇_i`` (memoized: the equations and the dissipated power both use it)."""
    return _partial(D, qdi)


def lagrange_residuals(sys: Assembly) -> list[sp.Expr]:
    """``d/dt ∂L/∂q̇ − ∂L/∂q + ∂D/∂q̇ − Q`` for each coordinate (zero on solutions)."""
    L = sys.T - sys.V
    out = []
    for qi, qdi, Qi in zip(sys.q, sys.qd, sys.Q, strict=True):
        out.append(sp.diff(_partial(L, qdi), t) - _partial(L, qi)
                   + _dissipation_force(sys.D, qdi) - Qi)
    for i, r in sys.actuators.items():  # a coordinate outside the mechanics (the pitch)
        out[i] = out[i] + r
    return out


def mass_and_forcing(residuals: list[sp.Expr], qdd: list) -> tuple[sp.Matrix, sp.Matrix]:
    """Split residuals linear in q̈ into ``M q̈ − F``."""
    R = sp.Matrix(residuals)
    M = R.jacobian(qdd)
    F = -(R.xreplace({a: 0 for a in qdd}))
    return M.applyfunc(sp.expand), F.applyfunc(sp.expand)


def _energy_outputs(sys: Assembly, conv, conv_q=None) -> dict[str, sp.Expr]:
    """Energies and power terms: d(E_kin+E_pot)/dt = P_ext − P_diss + P_explicit.

    ``P_explicit`` is the power of the mesh excitations: ∂V/∂t with q held fixed, and with a
    rotating mesh also ∂V/∂φ · φ̇ (``conv_q`` converts q only, leaving the mesh angles φ(t)).
    """
    p_ext = sum((Qi * qdi for Qi, qdi in zip(sys.Q, sys.qd, strict=True)), sp.Integer(0))
    p_diss = sum((_dissipation_force(sys.D, qdi) * qdi for qdi in sys.qd), sp.Integer(0))
    V = conv(sys.V)
    if not sys.mesh_angles:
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


def _signal_outputs(sys: Assembly, conv) -> dict[str, sp.Expr]:
    """The system's named signals (mesh deflections and forces, torques, speeds)."""
    return {name: conv(e) for name, e in sys.signal_outputs().items()}


def mesh_angle_subs(sys: Assembly, conv):
    """``conv`` extended by the substitution of each mesh angle φ(t) (and φ̇) by the angle it
    stands for (gear a's, relative to the carrier) in state symbols.

    A mesh angle exists only where a mesh's excitations follow the rotation; it is a
    coordinate function that is not differentiated against, so the mesh force acts through
    the rigid geometry.
    """
    if not sys.mesh_angles:
        return conv
    sub = {}
    for phi, ang in sys.mesh_angles.items():
        sub[phi.diff(t)] = conv(ang.diff(t))
        sub[phi] = conv(ang)

    def conv_phi(expr: sp.Expr) -> sp.Expr:
        # structural, the rates first (a Derivative node is matched whole): subs searched
        # every subtree of a large sum and took most of a many-mesh derivation's time
        return conv(expr).xreplace(sub)

    return conv_phi


#: Lagrange's equations by the assembled system they are formed from (:func:`_system_key`)
_EQUATIONS: dict[tuple, EquationsOfMotion] = {}


def _system_key(sys: Assembly, extra: dict[str, sp.Expr] | None) -> tuple:
    """Everything :func:`_equations` reads of ``sys``: two assemblies with equal keys have the
    same equations (gear6 and gear4's unconstrained system, which gear4's constraint forces
    are computed from; the unconstrained system under either reading of the constraint)."""
    return (sys.names, tuple(sys.q), tuple(sys.qd), tuple(sys.qdd), sys.T, sys.V, sys.D,
            tuple(sys.Q), tuple(sorted(sys.actuators.items())), tuple(sys.mesh_angles.items()),
            tuple(sys.signal_outputs().items()), tuple((extra or {}).items()))


def _equations(sys: Assembly, extra: dict[str, sp.Expr] | None = None) -> EquationsOfMotion:
    """Lagrange's equations of ``sys`` in state symbols, with the named outputs (memoized on
    the assembled system, :func:`_system_key`)."""
    key = _system_key(sys, extra)
    if key not in _EQUATIONS:
        _EQUATIONS[key] = _form_equations(sys, extra)
    return _EQUATIONS[key]


def _form_equations(sys: Assembly, extra: dict[str, sp.Expr] | None) -> EquationsOfMotion:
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
    with ``inputs`` the loads are the input symbols (:data:`symbols.W`)."""
    return description_equations(shipped("gear6"), opts, inputs)


@_shared_by_backlash_forms
def gear4(opts: Options = Options(), inputs: bool = False) -> EquationsOfMotion:
    """4-DOF model, derivation (a): the no-slip constraint substituted into T, V, D and u.

    Its outputs include the axial constraint forces ``lambda2``, ``lambda3`` from derivation
    (b) (:func:`multipliers`).
    """
    return description_equations(shipped("gear4"), opts, inputs)


@_shared_by_backlash_forms
def gear4_torsional(opts: Options = Options(), inputs: bool = False) -> EquationsOfMotion:
    """4-DOF torsional model: the axial coordinates held at zero (x2 = x3 = 0).

    The paper's text says "only rotation is allowed"; holding the axial coordinates (rather
    than tying them to the rotation) gives the classic four-inertia torsional drivetrain with a
    helical mesh, whose mesh acts along r cos β, and which keeps the rigid-body mode.
    """
    return description_equations(shipped("gear4-torsional"), opts, inputs)


_CACHE: dict[tuple, EquationsOfMotion] = {}


def description_equations(desc: Description, opts: Options = Options(),
                          inputs: bool = False) -> EquationsOfMotion:
    """Lagrange's equations of a drivetrain description, with its named outputs.

    With constraints, the forces they take (each constraint's ``force`` output) come from
    the unconstrained description by Lagrange multipliers (:func:`constraint_forces`).
    Memoized on the description's content, the options (the backlash form aside: the
    equations hold the abstract dead zone) and ``inputs``.
    """
    key = (desc.content_hash(), equation_options(opts), inputs)
    if key not in _CACHE:
        extra = {}
        if any(c.force for c in desc.constraints):
            forced = constraint_forces(desc, opts, inputs)
            extra = {c.force: forced.lam[i, 0] for i, c in enumerate(desc.constraints)
                     if c.force}
        _CACHE[key] = _equations(Assembly(desc, opts, inputs), extra)
    return _CACHE[key]


def assembly(desc: Description, opts: Options = Options(), inputs: bool = False,
             constrained: bool = True) -> Assembly:
    """The assembled system of a description (energies, forces, meshes, outputs)."""
    return Assembly(desc, opts, inputs, constrained)


@dataclass
class ConstrainedResult:
    """Derivation (b): the unconstrained equations with the constraints by multipliers."""

    accelerations: sp.Matrix  # the constrained model's accelerations, in its state symbols
    lam: sp.Matrix  # one constraint force per constraint (N for x = r θ)
    constraint_jacobian: sp.Matrix  # Φ_q


def constraint_forces(desc: Description, opts: Options = Options(),
                      inputs: bool = False) -> ConstrainedResult:
    """The constrained model from the unconstrained one by Lagrange multipliers, and the
    multipliers themselves (the forces the constraints take).

    ``M q̈ = F + Φ_qᵀ λ``, ``Φ_q q̈ = 0`` (Φ_q is constant: the constraints are linear), the
    multipliers eliminated as ``λ = −(Φ_q M⁻¹ Φ_qᵀ)⁻¹ Φ_q M⁻¹ F``, everything evaluated on the
    constraint manifold.
    """
    key = ("mult", desc.content_hash(), equation_options(opts), inputs)
    if key in _CACHE:
        return _CACHE[key]  # type: ignore[return-value]
    free = Assembly(desc, dataclasses.replace(opts, constraint="printed"), inputs,
                    constrained=False, signs=None)
    full = _equations(free)
    n = len(full.coordinates)
    qn = full.states[:n]
    qdn = full.states[n:]
    by = dict(zip(full.coordinates, qn, strict=True))
    byd = dict(zip(full.coordinates, qdn, strict=True))
    phis, on = [], {}
    for c in desc.constraints:
        x = by[c.coordinate]
        if c.held:
            phis.append(x)
            on[x] = sp.Integer(0)
            on[byd[c.coordinate]] = sp.Integer(0)
        else:
            f = sp.Symbol(c.factor.name, real=True) * c.sign_for(opts.constraint)
            phis.append(x - f * by[c.of])
            on[x] = f * by[c.of]
            on[byd[c.coordinate]] = f * byd[c.of]
    phi = sp.Matrix(phis)
    Phi_q = phi.jacobian(qn)
    # evaluate on the constraint manifold: x = r θ, ẋ = r θ̇ (Φ_q is constant: Φ̈ = Φ_q q̈)
    M = full.mass_matrix.xreplace(on)
    F = full.forcing.xreplace(on)
    Minv = M.inv()
    S = Phi_q * Minv * Phi_q.T
    lam = -(S.inv() * Phi_q * Minv * F)
    acc = Minv * (F + Phi_q.T * lam)
    held = {c.coordinate for c in desc.constraints}
    keep = [i for i, name in enumerate(full.coordinates) if name not in held]
    out = ConstrainedResult(sp.Matrix([acc[i, 0] for i in keep]), lam, Phi_q)
    _CACHE[key] = out  # type: ignore[assignment]
    return out


@_shared_by_backlash_forms
def multipliers(opts: Options = Options(), inputs: bool = False) -> ConstrainedResult:
    """The 4-DOF model from gear6 by Lagrange multipliers, and the multipliers themselves."""
    return constraint_forces(shipped("gear4"), opts, inputs)
