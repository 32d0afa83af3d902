"""The paper's own reduction to four degrees of freedom (text after eq. 15), carried out
literally on the printed equations."""

from __future__ import annotations

import sympy as sp

from .equations import acceleration_on_left, ddt, eq7_reading, make_eq
from .notation import S
from .transcription import Transcription, transcription


def paper_procedure(tr: Transcription | None = None, *, virtual_work: bool = False) -> dict:
    """Carry out the paper's reduction to 4 DOF on the printed equations.

    "Differentiating Equations (14) and (15) twice, substituting into Equations (12) and (13)
    and adding the results with Equations (9) and (10)": literally, without multiplying the
    force equations (12)–(13) by the radius (``virtual_work=True`` multiplies each by
    ``∂x/∂θ = r`` first, as the virtual work ``δx = r δθ`` requires). Eqs. (8) and (11) stay the
    θ1 and θ4 equations. The constraint is substituted into ``u`` of eq. (7) with eq. (7)'s
    coordinates read by their meaning (x1 → wheel 1, x2 → wheel 2, see :func:`eq7_reading`).

    Returns
    -------
    dict
        ``constraint`` {x2: r2 θ2, x3: r3 θ3, and the rates and accelerations},
        ``axial`` {"12": eq. (12) after substitution, "13": …},
        ``sums`` {"theta2": (9)+(12), "theta3": (10)+(13)} as ``Eq(J θ̈, rhs)``,
        ``inertia`` {"theta2": J2, "theta3": J3},
        ``accelerations`` {"theta1": …, …, "theta4": …} (θ̈ solved; the mesh group kept),
        ``u`` eq. (7) with the constraint, read by meaning; ``u_literal`` the constraint
        substituted into eq. (7) by printed names (x2 := r2 θ2 although eq. 7's x2 is wheel 2's).
    """
    tr = tr or transcription()
    E = tr.equations
    cons: dict[sp.Symbol, sp.Expr] = {}
    pairs: list[tuple[str, str, sp.Symbol, sp.Expr]] = []  # (θ eq, x eq, θ, ∂x/∂θ)
    lhs_of = {lab: acceleration_on_left(E[lab])[0] for lab in ("8", "9", "10", "11", "12", "13")}
    for lab in ("14", "15"):
        x, rhs = E[lab].lhs, E[lab].rhs
        cons[x] = rhs
        cons[S[x.name + "_dot"]] = ddt(rhs)
        cons[S[x.name + "_ddot"]] = ddt(ddt(rhs))
        (theta,) = [s for s in rhs.free_symbols if s.name.startswith("theta")]
        x_eq = next(k for k, a in lhs_of.items() if a == S[x.name + "_ddot"])
        th_eq = next(k for k, a in lhs_of.items() if a == S[theta.name + "_ddot"])
        pairs.append((th_eq, x_eq, theta, sp.diff(rhs, theta)))
    axial: dict[str, sp.Eq] = {}
    sums: dict[str, sp.Eq] = {}
    inertia: dict[str, sp.Expr] = {}
    acc: dict[str, sp.Expr] = {}
    for th_eq, x_eq, theta, dxdth in pairs:
        w = dxdth if virtual_work else sp.Integer(1)
        ax = E[x_eq]
        axs = make_eq(w * ax.lhs.xreplace(cons), w * ax.rhs.xreplace(cons))
        axial[x_eq] = axs
        a = S[theta.name + "_ddot"]
        lhs = sp.collect(sp.expand(E[th_eq].lhs + axs.lhs), a)
        J = sp.diff(lhs, a)
        rhs = E[th_eq].rhs + axs.rhs
        sums[theta.name] = make_eq(J * a, rhs)
        inertia[theta.name] = J
        acc[theta.name] = rhs / J
    for lab in ("8", "11"):
        a, c = acceleration_on_left(E[lab])
        acc[a.name[:-5]] = E[lab].rhs / c
    reading = eq7_reading(tr)
    u7 = E["7"].rhs
    return {
        "constraint": cons,
        "axial": axial,
        "sums": sums,
        "inertia": inertia,
        "accelerations": {k: acc[k] for k in sorted(acc)},
        "u": u7.xreplace(reading).xreplace(cons),
        "u_literal": u7.xreplace(cons),
        "mesh_group": tr.mesh_group,
    }
