"""The ``gear4-paper`` variant: eqs. (16)–(19) as printed, as an explicit ODE with every printed
error behind a switch."""

from __future__ import annotations

import functools

import sympy as sp

from ..lagrange import EquationsOfMotion, state_symbols
from ..physics import Options
from ..symbols import COORDS4, P, W, t
from .equations import acceleration_on_left, ddt, eq7_reading, mesh_reading
from .notation import COEF, K_m, S, T_m, T_t, e_i, r1, w_i
from .repairs import apply_repairs, switch_symbols
from .transcription import Transcription, transcription


def _loads(tr: Transcription, opts: Options, inputs: bool = False) -> dict[sp.Basic, sp.Expr]:
    """K_m(t), T_t(t), T_m(t), e_i(t) from eqs. (1), (3), (5), (2) under the options; with
    ``inputs`` T_t (or the wind speed of eq. 4) and T_m are the input symbols."""
    E = tr.equations
    tt = W["T_t"] if inputs and opts.turbine == "constant" else E["3"].rhs
    if opts.turbine == "aero":
        # eq. (4) with r1 read as the blade radius and the same regularisation near θ̇1 = 0 as
        # lagrange (the printed eq. 4 is singular at θ̇1 = 0; omega_reg = 0 gives it back)
        d1 = S["theta1_dot"]
        t1 = E["4"].rhs.xreplace({r1: P["R_blade"]}).xreplace(
            {d1: sp.sqrt(d1**2 + P["omega_reg"] ** 2)})
        if inputs:
            t1 = t1.xreplace({P["v_wind"]: W["v_wind"]})
        tt = tt.xreplace({P["T_1"]: t1})
    tm = E["5"].rhs
    if opts.generator == "position":
        tm = tm.xreplace({t: S["theta4"]})
    if inputs:
        tm = W["T_m"]
    return {K_m(t): E["1"].rhs, T_t(t): tt, T_m(t): tm,
            e_i(t): E["2"].rhs.xreplace({w_i: 2 * sp.pi * P["f_e"]})}


def _u4(tr: Transcription) -> sp.Expr:
    """Eq. (7) read by meaning with the constraint of eqs. (14)–(15) substituted."""
    E = tr.equations
    cons = {E["14"].lhs: E["14"].rhs, E["15"].lhs: E["15"].rhs}
    return E["7"].rhs.xreplace(eq7_reading(tr)).xreplace(cons)


@functools.lru_cache(maxsize=32)
def _gear4_paper_cached(tr: Transcription, opts: Options, switches: bool,
                        inputs: bool = False) -> EquationsOfMotion:
    sw = switch_symbols()
    if switches:
        tr = apply_repairs(tr, sw)
    q, qd = state_symbols(COORDS4.names)
    loads = _loads(tr, opts, inputs)
    u_expr = _u4(tr).xreplace(loads)
    u_dot = ddt(u_expr)
    how = opts.mesh_damping
    coef = {COEF[n]: e for n, e in tr.coefficients.items()}
    acc: list[sp.Expr] = []
    for label in ("16", "17", "18", "19"):
        eq = tr.equations[label]
        # The one unavoidable repair: the k-th equation is the k-th acceleration (eq. 19 prints
        # θ̈1 on its left; it is the generator equation, θ̈4).
        _, c = acceleration_on_left(eq)
        rhs = (eq.rhs / c).xreplace(coef)
        rhs = mesh_reading(rhs, u_expr, u_dot, how).xreplace(loads)
        acc.append(rhs)
    mesh = mesh_reading(tr.mesh_group, u_expr, u_dot, how).xreplace(loads)
    acc_m = sp.Matrix(acc)
    outs = {"u": u_expr, "u_dot": u_dot, "mesh_force": mesh, "K_m": loads[K_m(t)],
            "T_t": loads[T_t(t)], "T_m": loads[T_m(t)]}
    return EquationsOfMotion(COORDS4.names, q + qd, sp.eye(4), acc_m,
                             sp.Matrix([*qd, *acc]), outs)


def gear4_paper(tr: Transcription | None = None, opts: Options = Options(),
                switches: bool = True, inputs: bool = False) -> EquationsOfMotion:
    """The ``gear4-paper`` variant: eqs. (16)–(19) as printed, as an explicit ODE.

    The one unavoidable repair is made (eq. 19's left side is θ̈4). ``u`` is eq. (7) with the
    constraint (14)–(15) substituted; ``f'(u)`` is read as ``d/dt f(u) = h(u) u̇`` for
    ``opts.mesh_damping="gated"`` and as ``u̇`` for ``"always"``; ``K_m, T_t, T_m`` are eqs. (1),
    (3), (5). Every other printed error is kept behind a switch symbol (:data:`REPAIRS`,
    ``err_*``: 1 = as printed, 0 = repaired); with all switches 0 the right-hand side equals
    ``lagrange.gear4(opts)``. ``switches=False`` returns the purely printed model. With
    ``inputs`` the loads T_t (or eq. 4's wind speed) and T_m are the input symbols.

    The form is explicit: ``mass_matrix`` is the identity and ``forcing`` the accelerations.
    """
    return _gear4_paper_cached(tr or transcription(), opts, switches, inputs)
