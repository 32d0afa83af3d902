"""Physical plausibility of the tables' values: can bodies of these masses, radii, inertias and
stiffnesses exist?

Closed forms only: a body of mass m whose mass lies within radius r has I ≤ m r² (a thin ring;
a solid disc has m r²/2, a gear wheel, with its teeth at r, lies between); a solid steel disc of
mass m and radius r is m / (ρ π r²) thick; an elastic shaft twists T/K under a torque T, and a
bearing of axial stiffness k deflects F/k under an axial force F.
"""

from __future__ import annotations

import sympy as sp

from ..symbols import P
from .context import Context
from .finding import Finding
from .formatting import num

#: density of steel [kg/m³] (the material of a gear wheel)
RHO_STEEL = 7850.0
#: the range of I / (m r²/2) of a gear wheel: a solid disc is 1, a thin ring 2; a wheel whose
#: inertia is less than half a disc's would have most of its mass near the axis, not at the teeth
WHEEL_RATIO = (0.5, 2.0)
#: the largest static twist [rad] an elastic shaft takes under its mean torque (about 57°; steel
#: shafts yield at a few degrees per metre)
MAX_TWIST = 1.0

_WHEELS = (("gear wheel 1", "I2", "m2", "r2"), ("gear wheel 2", "I3", "m3", "r3"))


def inertia_findings(ctx: Context) -> list[Finding]:
    """Gear-wheel inertias against the bound I ≤ m r² and a solid disc m r²/2."""
    rows, impossible, odd = [], [], []
    for tab in ("Table 1", "Table 2"):
        v = ctx.values[tab]
        for wheel, i, m, r in _WHEELS:
            I_, m_, r_ = (float(v[P[n]]) for n in (i, m, r))
            bound, disc = m_ * r_**2, m_ * r_**2 / 2
            thick = m_ / (RHO_STEEL * 3.141592653589793 * r_**2)
            ratio = I_ / disc
            bad = I_ > bound
            off = not (WHEEL_RATIO[0] <= ratio <= WHEEL_RATIO[1])
            if bad:
                impossible.append(f"{tab}, {wheel}")
            elif off:
                odd.append(f"{tab}, {wheel}")
            rows.append(f"| {tab} | {wheel} | {num(I_)} | {num(m_)} | {num(r_)} | {num(bound)} | "
                        f"{num(disc)} | {num(ratio, 3)} | {num(thick * 1000, 3)} mm | "
                        + ("impossible (I > m r²)" if bad else
                           "implausible" if off else "plausible") + " |")
    if not impossible and not odd:
        return []
    v1 = ctx.values["Table 1"]
    inertias = {float(v1[P[n]]) for n in ("I1", "I2", "I3", "I4")}
    thin = min(float(v1[P["m2"]]) / (RHO_STEEL * 3.141592653589793 * float(v1[P["r2"]]) ** 2),
               float(v1[P["m3"]]) / (RHO_STEEL * 3.141592653589793 * float(v1[P["r3"]]) ** 2))
    same_i = (f"The four inertias of Table 1 are all {num(next(iter(inertias)))} kg m², "
              "whatever the body's mass and radius: " if len(inertias) == 1 else "")
    head = ("| table | body | I [kg m²] | m [kg] | r [m] | bound m r² | solid disc m r²/2 | "
            "I / disc | solid steel disc of this m, r: thickness | verdict |\n"
            "|---|---|---|---|---|---|---|---|---|---|\n")
    return [Finding(
        "implausible-inertia", "Tables 1, 2", "physics", "inconsistent",
        "The gear wheels' inertias, masses and radii describe no body that can exist"
        if impossible else "The gear wheels' inertias do not fit their masses and radii",
        "", "",
        head + "\n".join(rows) + "\n\nEvery body of mass m inside radius r has I ≤ m r²; a gear "
        f"wheel lies between a solid disc and a ring (I / (m r²/2) in [{WHEEL_RATIO[0]}, "
        f"{WHEEL_RATIO[1]}]). Steel density {RHO_STEEL:g} kg/m³.",
        ("Impossible: " + "; ".join(impossible) + ". " if impossible else "")
        + ("Implausible: " + "; ".join(odd) + ". " if odd else "")
        + same_i + "the inertias were not computed from the masses and radii, so the effective "
        "inertias I + m r² (`effective-inertia`) add two quantities of different bodies; the "
        f"thinner solid steel wheel of Table 1's mass and radius would be {num(thin * 1000, 3)} "
        "mm thick.")]


def stiffness_findings(ctx: Context) -> list[Finding]:
    """Static twists of the shafts under the mean torques, static bearing deflections."""
    rows, bad = [], []
    for tab in ("Table 1", "Table 2"):
        v = ctx.values[tab]
        f = {n: float(v[P[n]]) for n in ("T_1", "T_m0", "K_l", "K_h", "k2", "k3", "r2", "beta")}
        tw_l = f["T_1"] / f["K_l"]
        tw_h = f["T_m0"] / f["K_h"]
        F = f["T_1"] / (f["r2"] * float(sp.cos(f["beta"])))
        ax = F * float(sp.sin(f["beta"]))
        d2, d3 = ax / f["k2"], ax / f["k3"]
        for what, val, lim in (("low-speed shaft twist T_1/K_l", tw_l, MAX_TWIST),
                               ("high-speed shaft twist T_m0/K_h", tw_h, MAX_TWIST)):
            if val > lim:
                bad.append(f"{tab}: {what} = {num(val)} rad ({num(val / 6.283185307179586)} turns)")
            rows.append(f"| {tab} | {what} | {num(val)} rad | {num(val * 57.29577951308232)}° |")
        rows.append(f"| {tab} | bearing deflections F sin β/k2, F sin β/k3 under the mean mesh "
                    f"force F = T_1/(r2 cos β) = {num(F)} N | {num(d2)} m, {num(d3)} m | — |")
        if d2 > f["r2"] or d3 > f["r2"]:
            bad.append(f"{tab}: axial bearing deflection {num(max(d2, d3))} m")
    if not bad:
        return []
    return [Finding(
        "implausible-stiffness", "Tables 1, 2", "physics", "inconsistent",
        "Under the tables' own mean torques the shafts twist by turns and the bearings deflect by "
        "metres",
        "", "",
        "| table | quantity | value | |\n|---|---|---|---|\n" + "\n".join(rows)
        + f"\n\nAn elastic shaft's static twist stays far below {MAX_TWIST:g} rad; an axial "
        "bearing's deflection far below the wheel radius.",
        "; ".join(bad) + ". Either the stiffnesses are not in SI units (the tables state none, "
        "`table-units`) or the torques are not the ones the figures used; in either case the "
        "figures' time scales (natural frequencies ∝ √(K/I)) cannot be those of a drivetrain.")]
