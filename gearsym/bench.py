"""Benchmark harness: gearsym against the tools a user of this field would otherwise pick.

Every contender integrates the same model (``gear4``, Lagrange's equations with the no-slip
constraint), with the same parameters (``table1``), from rest, with the same classic
fixed-step RK4 (``dt = 0.01``). Each one is implemented here independently of gearsym's
generated code, and each is checked to agree with gearsym's C RK4 (to :data:`RK4_RTOL`, or,
for SciPy's adaptive methods, with a tight DOP853 reference to :data:`ADAPTIVE_RTOL`) before it
is timed:

``python``         pure-Python RK4, scalar ``math`` right-hand side written by hand from the
                   printed equations of ``lagrange.gear4().rhs``;
``numpy``          NumPy-array RK4 (matrix form of the same equations), written by hand;
``numba``          ``@njit`` hand-written right-hand side and RK4 loop (skipped with a message
                   when numba is absent);
``sympy-c``        ``sympy.cse`` + ``sympy.ccode`` of ``lower(spec).rhs_plain`` (no hoisting),
                   compiled with ``-O2``, driven by :data:`RK4_LOOP_C`;
``casadi-c``       the hand-written equations as a CasADi SX function, C from
                   ``casadi.CodeGenerator``, compiled with ``-O3``, driven by the same C loop;
``casadi-py``      that CasADi function, interpreted, called from a Python RK4 loop;
``scipy-rk45``, ``scipy-dop853``  ``solve_ivp`` (rtol 1e-8, atol 1e-10) with the pure-Python
                   right-hand side over the same time span (cost per RK4-step equivalent,
                   number of evaluations);
``gearsym``        ``gear4_rk4`` (one trajectory, one C call);
``gearsym-ens1``, ``gearsym-ens2``  ``gear4_rk4_ensemble`` of 256 members on 1 and 2 threads
                   (cost per member-step).

Timing: the contenders are interleaved in rounds (the order rotates every round), each sample
is one call lasting about :attr:`Settings.target_s`, and the report gives the median, minimum
and maximum over the rounds in ns per RK4 step, and ratios to gearsym's single trajectory.
Set-up costs (derivation, code generation, compilation, JIT) are measured separately, the
derivation in a fresh subprocess. The machine is shared: nothing here asserts a time.

Run it as ``gearsym bench [--quick] [--json] [--out FILE.md]``; :func:`run_bench` is the
Python entry point and returns a :class:`BenchReport`.
"""

from __future__ import annotations

import ctypes
import datetime as _dt
import gc
import json
import math
import os
import platform
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import BuildError, InputError

# ---------------------------------------------------------------------------------------------
# settings
# ---------------------------------------------------------------------------------------------
MODEL = "gear4"
PARAMS = "table1"
DT = 0.01
NX = 8
ENSEMBLE_MEMBERS = 256
#: agreement of the fixed-step RK4 contenders with gearsym's RK4: max over the trajectory and
#: the states of |x - x_gearsym| / max|x_gearsym| per state. The algorithms are identical, so
#: only rounding differs (phasor recurrences instead of sin/cos, other operation order):
#: observed ~1e-13; 1e-9 leaves room for the contact transitions yet rejects a parameter
#: perturbed by 1e-6.
RK4_RTOL = 1e-9
#: agreement of SciPy's adaptive methods (rtol 1e-8, atol 1e-10) with gearsym's DOP853 at
#: rtol 1e-12, same normalisation: their global error, not rounding, sets this.
ADAPTIVE_RTOL = 2e-5
SCIPY_RTOL = 1e-8
SCIPY_ATOL = 1e-10
#: flops of the RK4 combination per step: 3 stage states (x + a k: 2 flops) and the update
#: (x + h/6 (k1 + 2 k2 + 2 k3 + k4): 7 flops), per state
RK4_COMBINATION_FLOPS = (3 * 2 + 7) * NX
#: assumed scalar double-precision throughput: two FP ports (FMA-capable) per core, one scalar
#: add or multiply each per cycle, no contraction (gearsym builds with -ffp-contract=off)
SCALAR_FLOPS_PER_CYCLE = 2

ALL_CONTENDERS = ("python", "numpy", "numba", "sympy-c", "casadi-c", "casadi-py", "scipy-rk45",
                  "scipy-dop853", "gearsym", "gearsym-ens1", "gearsym-ens2")
PARTS = ("flags", "cli", "derive")

#: compiler flag sets measured on the generated gear4 C (all add BASE_FLAGS)
BASE_FLAGS = ("-std=c99", "-fno-math-errno", "-fPIC", "-shared")
FLAG_SETS: dict[str, tuple[str, ...]] = {
    "O2": ("-O2", "-ffp-contract=off"),
    "O2-native": ("-O2", "-march=native", "-ffp-contract=off"),
    "O3": ("-O3", "-ffp-contract=off"),
    "O3-native": ("-O3", "-march=native", "-ffp-contract=off"),
    "O3-native-noslp": ("-O3", "-march=native", "-fno-tree-slp-vectorize", "-ffp-contract=off"),
    "O3-native-fma": ("-O3", "-march=native", "-ffp-contract=fast"),
    "O3-native-noslp-fma": ("-O3", "-march=native", "-fno-tree-slp-vectorize",
                            "-ffp-contract=fast"),
    "O3-native-noslp-zmm": ("-O3", "-march=native", "-fno-tree-slp-vectorize",
                            "-mprefer-vector-width=512", "-ffp-contract=off"),
}


@dataclass
class Settings:
    """How much work a benchmark run does.

    Attributes
    ----------
    rounds
        timing rounds (each contender once per round, order rotated).
    target_s
        wall time of one timed call (the number of steps is calibrated to it).
    check_steps
        RK4 steps of the agreement check (from rest).
    scipy_steps
        time span of the SciPy runs, in steps of ``DT``.
    fixed_steps
        if set, every timed call does exactly this many steps (tiny mode for tests).
    cli_repeats, simulate_repeats, derive_repeats, flag_rounds
        repeats of the subprocess timings and of the flag sweep.
    """

    rounds: int = 15
    target_s: float = 0.08
    check_steps: int = 1000
    scipy_steps: int = 1000
    fixed_steps: int | None = None
    cli_repeats: int = 7
    simulate_repeats: int = 5
    derive_repeats: int = 1
    flag_rounds: int = 5
    flag_target_s: float = 0.1

    @classmethod
    def full(cls) -> Settings:
        return cls()

    @classmethod
    def quick(cls) -> Settings:
        return cls(rounds=7, target_s=0.02, check_steps=500, scipy_steps=500, cli_repeats=3,
                   simulate_repeats=2, derive_repeats=1, flag_rounds=3, flag_target_s=0.03)

    def tiny(self, steps: int) -> Settings:
        """A copy doing ``steps`` steps per call and in the check (for tests)."""
        if steps < 1:
            raise InputError(f"--steps must be at least 1, got {steps}")
        return Settings(rounds=min(self.rounds, 2), target_s=0.0, check_steps=steps,
                        scipy_steps=steps, fixed_steps=steps, cli_repeats=1,
                        simulate_repeats=1, derive_repeats=1, flag_rounds=1,
                        flag_target_s=0.0)


# ---------------------------------------------------------------------------------------------
# results
# ---------------------------------------------------------------------------------------------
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


@dataclass
class ContenderResult:
    """Timings of one contender (ns per RK4 step, or per member-step for ensembles)."""

    key: str
    label: str
    unit: str
    samples_ns: list[float]
    steps_per_call: int
    setup_s: dict[str, float]
    flops: dict[str, Any] | None
    note: str
    agreement: Agreement | None
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def median_ns(self) -> float:
        return statistics.median(self.samples_ns) if self.samples_ns else math.nan

    @property
    def min_ns(self) -> float:
        return min(self.samples_ns) if self.samples_ns else math.nan

    @property
    def max_ns(self) -> float:
        return max(self.samples_ns) if self.samples_ns else math.nan

    def to_dict(self) -> dict[str, Any]:
        return {"key": self.key, "label": self.label, "unit": self.unit,
                "median_ns": self.median_ns, "min_ns": self.min_ns, "max_ns": self.max_ns,
                "samples_ns": self.samples_ns, "steps_per_call": self.steps_per_call,
                "setup_s": self.setup_s, "flops": self.flops, "note": self.note,
                "agreement": self.agreement.to_dict() if self.agreement else None,
                "stats": self.stats}


@dataclass
class Target:
    """One target of issue 6, measured."""

    name: str
    measured: float
    target: float
    unit: str
    higher_is_better: bool
    measured_min: float = math.nan   # the same ratio on the minima over the rounds

    @property
    def met(self) -> bool:
        return self._meets(self.measured)

    def _meets(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        return value >= self.target if self.higher_is_better else value <= self.target

    @property
    def verdict(self) -> str:
        if not math.isfinite(self.measured):
            return "not measured"
        if self.met:
            return "met"
        if self.higher_is_better:
            text = f"MISSED by {self.target / self.measured:.2f}x " \
                   f"({100 * (1 - self.measured / self.target):.0f} % short)"
        else:
            text = f"MISSED by {self.measured / self.target:.2f}x " \
                   f"({self.measured - self.target:.3g} {self.unit} over)"
        if self._meets(self.measured_min):
            text += "; met on the minima (other processes shared the cores)"
        return text

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "measured": self.measured, "target": self.target,
                "measured_min": self.measured_min,
                "unit": self.unit, "higher_is_better": self.higher_is_better,
                "met": self.met, "verdict": self.verdict}


@dataclass
class BenchReport:
    """Everything one ``gearsym bench`` run measured (``to_dict`` for JSON, ``to_markdown``)."""

    machine: dict[str, Any]
    command: str
    settings: dict[str, Any]
    contenders: list[ContenderResult]
    skipped: dict[str, str]
    failed: dict[str, str]
    flops: dict[str, Any]
    system: dict[str, Any]
    flags: dict[str, Any]
    targets: list[Target]
    wall_s: float = math.nan

    def result(self, key: str) -> ContenderResult | None:
        for c in self.contenders:
            if c.key == key:
                return c
        return None

    def to_dict(self) -> dict[str, Any]:
        return {"machine": self.machine, "command": self.command, "settings": self.settings,
                "contenders": [c.to_dict() for c in self.contenders],
                "skipped": self.skipped, "failed": self.failed, "flops": self.flops,
                "system": self.system, "flags": self.flags,
                "targets": [t.to_dict() for t in self.targets], "wall_s": self.wall_s}

    def to_markdown(self) -> str:
        return format_markdown(self)


# ---------------------------------------------------------------------------------------------
# contender 1: pure Python, scalar math, written by hand
# ---------------------------------------------------------------------------------------------
Rhs = Callable[[float, Sequence[float]], list[float]]


def make_python_rhs(params: Mapping[str, float]) -> Rhs:
    """The gear4 right-hand side as plain Python with ``math`` (hand-written).

    Transcribed from ``lagrange.gear4().rhs``: with the mesh deflection
    ``u = r2 (cos β + sin β) θ2 + r3 (cos β − sin β) θ3 − e(t)``, the mesh force
    ``F = K_m(t) f(u) + C_m h(u) u̇`` (``f`` the backlash, ``h`` its gate), the shaft torques
    ``T_l = K_l (θ1 − θ2) + C_l (θ̇1 − θ̇2)``, ``T_h = K_h (θ4 − θ3) + C_h (θ̇4 − θ̇3)``::

        I1 θ̈1 = T_t(t) − T_l − D_t θ̇1
        (I2 + m2 r2²) θ̈2 = T_l − k2 r2² θ2 − c2 r2² θ̇2 − r2 (cos β + sin β) F
        (I3 + m3 r3²) θ̈3 = T_h − k3 r3² θ3 − c3 r3² θ̇3 − r3 (cos β − sin β) F
        I4 θ̈4 = T_m(t) − T_h − D_g θ̇4

    The parameters are bound once (as a careful author would: sin β, cos β and the effective
    inertias computed outside the function); everything else is evaluated at every call.

    Parameters
    ----------
    params
        parameter mapping by name (e.g. ``load_params("table1")``).

    Returns
    -------
    callable
        ``rhs(t, x) -> list`` of the 8 state derivatives.
    """
    g = {k: float(params[k]) for k in params}
    I1, I4 = g["I1"], g["I4"]
    r2, r3 = g["r2"], g["r3"]
    K_l, K_h, C_l, C_h = g["K_l"], g["K_h"], g["C_l"], g["C_h"]
    k2, k3, c2, c3 = g["k2"], g["k3"], g["c2"], g["c3"]
    C_m, D_t, D_g, sigma = g["C_m"], g["D_t"], g["D_g"], g["sigma"]
    K_m0, K_0, e_0 = g["K_m0"], g["K_0"], g["e_0"]
    T_1, T_0, T_m0, T_j, w_j = g["T_1"], g["T_0"], g["T_m0"], g["T_j"], g["w_j"]
    sb, cb = math.sin(g["beta"]), math.cos(g["beta"])
    a2 = r2 * (cb + sb)            # du/dθ2
    a3 = r3 * (cb - sb)            # du/dθ3
    M2 = g["I2"] + g["m2"] * r2 * r2
    M3 = g["I3"] + g["m3"] * r3 * r3
    w_m = 2.0 * math.pi * g["f_m"]
    w_e = 2.0 * math.pi * g["f_e"]
    w_i = 2.0 * math.pi * g["f_i"]
    sin, cos = math.sin, math.cos

    def rhs(t: float, x: Sequence[float]) -> list[float]:
        th1, th2, th3, th4, w1, w2, w3, w4 = x
        u = a2 * th2 + a3 * th3 - e_0 * sin(w_e * t)
        ud = a2 * w2 + a3 * w3 - e_0 * w_e * cos(w_e * t)
        if u > sigma:
            F = (K_m0 + K_0 * sin(w_m * t) ** 2) * (u - sigma) + C_m * ud
        elif u < -sigma:
            F = (K_m0 + K_0 * sin(w_m * t) ** 2) * (u + sigma) + C_m * ud
        else:
            F = 0.0
        T_l = K_l * (th1 - th2) + C_l * (w1 - w2)
        T_h = K_h * (th4 - th3) + C_h * (w4 - w3)
        T_t = T_1 + T_0 * sin(w_i * t)
        T_m = T_m0 + T_j * sin(w_j * t)
        return [w1, w2, w3, w4,
                (T_t - T_l - D_t * w1) / I1,
                (T_l - k2 * r2 * r2 * th2 - c2 * r2 * r2 * w2 - a2 * F) / M2,
                (T_h - k3 * r3 * r3 * th3 - c3 * r3 * r3 * w3 - a3 * F) / M3,
                (T_m - T_h - D_g * w4) / I4]

    return rhs


def python_rk4(rhs: Rhs, t0: float, h: float, n_steps: int, x: Sequence[float],
               every: int = 0) -> tuple[list[float], list[list[float]]]:
    """Classic RK4 in pure Python (lists of floats).

    Returns
    -------
    x, rows
        the final state and, if ``every > 0``, ``x0`` and every ``every``-th state.
    """
    x = list(x)
    rows = [list(x)] if every > 0 else []
    hh, h6 = 0.5 * h, h / 6.0
    for n in range(n_steps):
        t = t0 + n * h
        k1 = rhs(t, x)
        k2 = rhs(t + hh, [a + hh * b for a, b in zip(x, k1, strict=True)])
        k3 = rhs(t + hh, [a + hh * b for a, b in zip(x, k2, strict=True)])
        k4 = rhs(t + h, [a + h * b for a, b in zip(x, k3, strict=True)])
        x = [a + h6 * (b + 2.0 * c + 2.0 * d + e)
             for a, b, c, d, e in zip(x, k1, k2, k3, k4, strict=True)]
        if every > 0 and (n + 1) % every == 0:
            rows.append(x)
    return x, rows


# ---------------------------------------------------------------------------------------------
# contender 2: NumPy arrays (matrix form), written by hand
# ---------------------------------------------------------------------------------------------
ArrayRhs = Callable[[float, np.ndarray], np.ndarray]


def make_numpy_rhs(params: Mapping[str, float]) -> ArrayRhs:
    """The gear4 right-hand side in NumPy's matrix form (hand-written).

    ``M q̈ = T(t) − K q − C q̇ − a F(u, u̇)``, with diagonal ``M``, the shaft and bearing
    stiffness and damping matrices ``K``, ``C``, the mesh direction ``a = ∂u/∂q`` and the
    mesh force ``F`` as in :func:`make_python_rhs`.
    """
    g = {k: float(params[k]) for k in params}
    sb, cb = math.sin(g["beta"]), math.cos(g["beta"])
    r2, r3 = g["r2"], g["r3"]
    a = np.array([0.0, r2 * (cb + sb), r3 * (cb - sb), 0.0])
    minv = 1.0 / np.array([g["I1"], g["I2"] + g["m2"] * r2 ** 2, g["I3"] + g["m3"] * r3 ** 2,
                           g["I4"]])

    def shafts(kl: float, kh: float, d1: float, d2: float, d3: float, d4: float) -> np.ndarray:
        return np.array([[kl + d1, -kl, 0.0, 0.0],
                         [-kl, kl + d2, 0.0, 0.0],
                         [0.0, 0.0, kh + d3, -kh],
                         [0.0, 0.0, -kh, kh + d4]])

    K = shafts(g["K_l"], g["K_h"], 0.0, g["k2"] * r2 ** 2, g["k3"] * r3 ** 2, 0.0)
    C = shafts(g["C_l"], g["C_h"], g["D_t"], g["c2"] * r2 ** 2, g["c3"] * r3 ** 2, g["D_g"])
    w = 2.0 * np.pi * np.array([g["f_m"], g["f_e"], g["f_i"]])
    sigma, e_0, C_m = g["sigma"], g["e_0"], g["C_m"]
    K_m0, K_0 = g["K_m0"], g["K_0"]
    T_1, T_0, T_m0, T_j, w_j = g["T_1"], g["T_0"], g["T_m0"], g["T_j"], g["w_j"]

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        q, qd = x[:4], x[4:]
        s = np.sin(w * t)
        u = a @ q - e_0 * s[1]
        ud = a @ qd - e_0 * w[1] * np.cos(w[1] * t)
        f = np.where(u > sigma, u - sigma, np.where(u < -sigma, u + sigma, 0.0))
        F = (K_m0 + K_0 * s[0] ** 2) * f + C_m * (abs(u) > sigma) * ud
        load = np.array([T_1 + T_0 * s[2], 0.0, 0.0, T_m0 + T_j * np.sin(w_j * t)])
        return np.concatenate((qd, minv * (load - K @ q - C @ qd - a * F)))

    return rhs


def numpy_rk4(rhs: ArrayRhs, t0: float, h: float, n_steps: int, x: np.ndarray,
              every: int = 0) -> tuple[np.ndarray, list[np.ndarray]]:
    """Classic RK4 on NumPy arrays; returns the final state and the stored rows."""
    x = np.array(x, dtype=float)
    rows = [x.copy()] if every > 0 else []
    hh, h6 = 0.5 * h, h / 6.0
    for n in range(n_steps):
        t = t0 + n * h
        k1 = rhs(t, x)
        k2 = rhs(t + hh, x + hh * k1)
        k3 = rhs(t + hh, x + hh * k2)
        k4 = rhs(t + h, x + h * k3)
        x = x + h6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if every > 0 and (n + 1) % every == 0:
            rows.append(x)
    return x, rows


# ---------------------------------------------------------------------------------------------
# contender 3: numba, written by hand
# ---------------------------------------------------------------------------------------------
def numba_constants(params: Mapping[str, float]) -> np.ndarray:
    """The constants vector of the hand-written numba kernel (derived once from ``params``)."""
    g = {k: float(params[k]) for k in params}
    sb, cb = math.sin(g["beta"]), math.cos(g["beta"])
    r2, r3 = g["r2"], g["r3"]
    return np.array([
        g["I1"], g["I2"] + g["m2"] * r2 * r2, g["I3"] + g["m3"] * r3 * r3, g["I4"],
        r2 * (cb + sb), r3 * (cb - sb),
        g["K_l"], g["K_h"], g["C_l"], g["C_h"],
        g["k2"] * r2 * r2, g["k3"] * r3 * r3, g["c2"] * r2 * r2, g["c3"] * r3 * r3,
        g["C_m"], g["D_t"], g["D_g"], g["sigma"], g["K_m0"], g["K_0"], g["e_0"],
        2 * math.pi * g["f_m"], 2 * math.pi * g["f_e"], 2 * math.pi * g["f_i"],
        g["T_1"], g["T_0"], g["T_m0"], g["T_j"], g["w_j"]])


def numba_kernel() -> Callable[..., Any]:
    """``rk4(t0, h, n_steps, every, x, c, out) -> None`` compiled by numba (lazily, on first call).

    Raises
    ------
    ImportError
        numba is not installed.
    """
    import numba

    @numba.njit(cache=False, fastmath=False)
    def rhs(t: float, x: np.ndarray, c: np.ndarray, dx: np.ndarray) -> None:  # pragma: no cover
        I1, M2, M3, I4, a2, a3 = c[0], c[1], c[2], c[3], c[4], c[5]
        K_l, K_h, C_l, C_h, kb2, kb3, cb2, cb3 = c[6], c[7], c[8], c[9], c[10], c[11], c[12], c[13]
        C_m, D_t, D_g, sigma, K_m0, K_0, e_0 = c[14], c[15], c[16], c[17], c[18], c[19], c[20]
        w_m, w_e, w_i, T_1, T_0, T_m0, T_j, w_j = (c[21], c[22], c[23], c[24], c[25], c[26],
                                                  c[27], c[28])
        u = a2 * x[1] + a3 * x[2] - e_0 * math.sin(w_e * t)
        ud = a2 * x[5] + a3 * x[6] - e_0 * w_e * math.cos(w_e * t)
        F = 0.0
        if u > sigma:
            s = math.sin(w_m * t)
            F = (K_m0 + K_0 * s * s) * (u - sigma) + C_m * ud
        elif u < -sigma:
            s = math.sin(w_m * t)
            F = (K_m0 + K_0 * s * s) * (u + sigma) + C_m * ud
        T_l = K_l * (x[0] - x[1]) + C_l * (x[4] - x[5])
        T_h = K_h * (x[3] - x[2]) + C_h * (x[7] - x[6])
        dx[0] = x[4]
        dx[1] = x[5]
        dx[2] = x[6]
        dx[3] = x[7]
        dx[4] = (T_1 + T_0 * math.sin(w_i * t) - T_l - D_t * x[4]) / I1
        dx[5] = (T_l - kb2 * x[1] - cb2 * x[5] - a2 * F) / M2
        dx[6] = (T_h - kb3 * x[2] - cb3 * x[6] - a3 * F) / M3
        dx[7] = (T_m0 + T_j * math.sin(w_j * t) - T_h - D_g * x[7]) / I4

    @numba.njit(cache=False, fastmath=False)
    def rk4(t0: float, h: float, n_steps: int, every: int, x: np.ndarray, c: np.ndarray,
            out: np.ndarray) -> None:  # pragma: no cover - compiled
        n = x.shape[0]
        k1 = np.empty(n)
        k2 = np.empty(n)
        k3 = np.empty(n)
        k4 = np.empty(n)
        xs = np.empty(n)
        hh = 0.5 * h
        h6 = h / 6.0
        row = 1
        if every > 0:
            out[0, :] = x
        for s in range(n_steps):
            t = t0 + s * h
            rhs(t, x, c, k1)
            for i in range(n):
                xs[i] = x[i] + hh * k1[i]
            rhs(t + hh, xs, c, k2)
            for i in range(n):
                xs[i] = x[i] + hh * k2[i]
            rhs(t + hh, xs, c, k3)
            for i in range(n):
                xs[i] = x[i] + h * k3[i]
            rhs(t + h, xs, c, k4)
            for i in range(n):
                x[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            if every > 0 and (s + 1) % every == 0:
                out[row, :] = x
                row += 1

    return rk4


# ---------------------------------------------------------------------------------------------
# contender 5: CasADi (hand-written SX function; its C code generator; its interpreter)
# ---------------------------------------------------------------------------------------------
def casadi_rhs_function(param_names: Sequence[str]) -> Any:
    """The hand-written gear4 equations as a CasADi SX ``Function`` ``rhs(t, x[8], p[np])``.

    ``p`` follows ``param_names`` (the manifest order, so that the function takes gearsym's
    packed parameter vector). Nothing is hoisted: what a CasADi user writes.
    """
    import casadi as ca

    t = ca.SX.sym("t")
    x = ca.SX.sym("x", NX)
    p = ca.SX.sym("p", len(param_names))
    P = {n: p[i] for i, n in enumerate(param_names)}
    sb, cb = ca.sin(P["beta"]), ca.cos(P["beta"])
    a2 = P["r2"] * (cb + sb)
    a3 = P["r3"] * (cb - sb)
    u = a2 * x[1] + a3 * x[2] - P["e_0"] * ca.sin(2 * ca.pi * P["f_e"] * t)
    ud = a2 * x[5] + a3 * x[6] - P["e_0"] * 2 * ca.pi * P["f_e"] * ca.cos(2 * ca.pi * P["f_e"] * t)
    K_m = P["K_m0"] + P["K_0"] * ca.sin(2 * ca.pi * P["f_m"] * t) ** 2
    sig = P["sigma"]
    f = ca.if_else(u > sig, u - sig, ca.if_else(u < -sig, u + sig, 0))
    gate = ca.if_else(ca.logic_or(u > sig, u < -sig), 1, 0)
    F = K_m * f + P["C_m"] * gate * ud
    T_l = P["K_l"] * (x[0] - x[1]) + P["C_l"] * (x[4] - x[5])
    T_h = P["K_h"] * (x[3] - x[2]) + P["C_h"] * (x[7] - x[6])
    T_t = P["T_1"] + P["T_0"] * ca.sin(2 * ca.pi * P["f_i"] * t)
    T_m = P["T_m0"] + P["T_j"] * ca.sin(P["w_j"] * t)
    M2 = P["I2"] + P["m2"] * P["r2"] ** 2
    M3 = P["I3"] + P["m3"] * P["r3"] ** 2
    acc = [(T_t - T_l - P["D_t"] * x[4]) / P["I1"],
           (T_l - P["k2"] * P["r2"] ** 2 * x[1] - P["c2"] * P["r2"] ** 2 * x[5] - a2 * F) / M2,
           (T_h - P["k3"] * P["r3"] ** 2 * x[2] - P["c3"] * P["r3"] ** 2 * x[6] - a3 * F) / M3,
           (T_m - T_h - P["D_g"] * x[7]) / P["I4"]]
    return ca.Function("bench_casadi_rhs", [t, x, p], [ca.vertcat(x[4:], *acc)])


def casadi_op_counts(fn: Any) -> dict[str, int]:
    """Operations of a CasADi SX function by kind (its instruction list)."""
    import casadi as ca

    names = {getattr(ca, n): n[3:] for n in dir(ca) if n.startswith("OP_")}
    counts: dict[str, int] = {}
    for k in range(fn.n_instructions()):
        name = names.get(fn.instruction_id(k), "?")
        if name in ("INPUT", "OUTPUT", "CONST", "PARAMETER"):
            continue
        counts[name] = counts.get(name, 0) + 1
    return counts


def casadi_py_rk4(fn: Any, t0: float, h: float, n_steps: int, x: np.ndarray, p: np.ndarray,
                  every: int = 0) -> tuple[Any, list[np.ndarray]]:
    """RK4 in Python with CasADi's interpreted function (DM arithmetic)."""
    import casadi as ca

    xd, pd = ca.DM(x), ca.DM(p)
    rows = [np.asarray(xd).ravel()] if every > 0 else []
    hh, h6 = 0.5 * h, h / 6.0
    for n in range(n_steps):
        t = t0 + n * h
        k1 = fn(t, xd, pd)
        k2 = fn(t + hh, xd + hh * k1, pd)
        k3 = fn(t + hh, xd + hh * k2, pd)
        k4 = fn(t + h, xd + h * k3, pd)
        xd = xd + h6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if every > 0 and (n + 1) % every == 0:
            rows.append(np.asarray(xd).ravel())
    return xd, rows


# ---------------------------------------------------------------------------------------------
# contenders 4 and 5: C right-hand sides driven by one C RK4 loop
# ---------------------------------------------------------------------------------------------
#: the RK4 loop shared by the C contenders; ``bench_rhs`` is defined by the code placed before
#: it (same translation unit, so the compiler may inline it, as gearsym's own loop does)
RK4_LOOP_C = r"""
long bench_rk4(double t0, double h, long n_steps, long every, double *x, const double *p,
               double *out)
{
    double k1[BENCH_NX], k2[BENCH_NX], k3[BENCH_NX], k4[BENCH_NX], xs[BENCH_NX];
    const double hh = 0.5 * h, h6 = h / 6.0;
    long n, row = 1;
    int i;
    if (every < 1) every = 1;
    if (out) memcpy(out, x, sizeof(double) * BENCH_NX);
    for (n = 0; n < n_steps; ++n) {
        const double t = t0 + (double)n * h;
        bench_rhs(t, x, p, k1);
        for (i = 0; i < BENCH_NX; ++i) xs[i] = x[i] + hh * k1[i];
        bench_rhs(t + hh, xs, p, k2);
        for (i = 0; i < BENCH_NX; ++i) xs[i] = x[i] + hh * k2[i];
        bench_rhs(t + hh, xs, p, k3);
        for (i = 0; i < BENCH_NX; ++i) xs[i] = x[i] + h * k3[i];
        bench_rhs(t + h, xs, p, k4);
        for (i = 0; i < BENCH_NX; ++i)
            x[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        if (out && (n + 1) % every == 0) {
            memcpy(out + row * BENCH_NX, x, sizeof(double) * BENCH_NX);
            ++row;
        }
    }
    return n_steps;
}
"""

C_PRELUDE = """#include <math.h>
#include <string.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#define BENCH_NX 8
"""

SYMPY_C_FLAGS = ("-O2",)
CASADI_C_FLAGS = ("-O3",)


def sympy_c_rhs(rhs_plain: Sequence[Any], states: Sequence[Any], params: Sequence[Any],
                t: Any) -> tuple[str, dict[str, int]]:
    """A plain CSE-only C print of ``rhs_plain``: ``sympy.cse`` then ``sympy.ccode``.

    Returns
    -------
    source, ops
        the C function ``static void bench_rhs(t, x, p, dx)`` and the operation counts of the
        CSE'd expressions (``sympy.count_ops``, visual, by kind).
    """
    import sympy as sp

    names = {s: sp.Symbol(f"x[{i}]") for i, s in enumerate(states)}
    names.update({s: sp.Symbol(f"p[{i}]") for i, s in enumerate(params)})
    names[t] = sp.Symbol("t")
    exprs = [sp.sympify(e).xreplace(names) for e in rhs_plain]
    reps, reduced = sp.cse(exprs, symbols=sp.numbered_symbols("c"))
    lines = ["static void bench_rhs(double t, const double *x, const double *p, double *dx)",
             "{"]
    for sym, e in reps:
        ctype = "int" if isinstance(e, sp.logic.boolalg.Boolean) else "double"
        lines.append(f"    const {ctype} {sym} = {sp.ccode(e, strict=True)};")
    for i, e in enumerate(reduced):
        lines.append(f"    dx[{i}] = {sp.ccode(e, strict=True)};")
    lines += ["    (void)t;", "}"]
    return "\n".join(lines) + "\n", sympy_op_counts([e for _, e in reps] + list(reduced))


def sympy_op_counts(exprs: Sequence[Any]) -> dict[str, int]:
    """``sympy.count_ops(..., visual=True)`` of ``exprs`` as a dict kind → count."""
    import sympy as sp

    visual = sp.count_ops(list(exprs), visual=True)
    if visual == 0:
        return {}
    return {str(k): int(v) for k, v in visual.as_coefficients_dict().items()}


def casadi_c_rhs(fn: Any, workdir: Path) -> str:
    """C of ``fn`` from CasADi's ``CodeGenerator`` and a ``bench_rhs`` wrapper calling it."""
    import casadi as ca

    cg = ca.CodeGenerator("bench_casadi.c", {"with_header": False})
    cg.add(fn)
    cg.generate(str(workdir) + os.sep)
    name = fn.name()
    return (f'#include "bench_casadi.c"\n'
            f"static void bench_rhs(double t, const double *x, const double *p, double *dx)\n"
            f"{{\n"
            f"    const casadi_real *arg[{max(fn.sz_arg(), 3)}] = {{&t, x, p}};\n"
            f"    casadi_real *res[{max(fn.sz_res(), 1)}] = {{dx}};\n"
            f"    casadi_int iw[{max(fn.sz_iw(), 1)}];\n"
            f"    casadi_real w[{max(fn.sz_w(), 1)}];\n"
            f"    {name}(arg, res, iw, w, 0);\n"
            f"}}\n")


def compile_shared(source: Path, library: Path, flags: Sequence[str],
                   include: Sequence[Path] = (), link: Sequence[str] = ("-lm",)) -> float:
    """Compile ``source`` into a shared library; return the compile wall time [s].

    Raises
    ------
    BuildError
        the compiler failed (the message carries the command and its stderr).
    """
    from . import build

    cmd = [*build.compiler(), *flags, "-fPIC", "-shared", *(f"-I{d}" for d in include),
           str(source), "-o", str(library), *link]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise BuildError(f"compiling {source.name} failed: {shlex.join(cmd)}\n{r.stderr}")
    return wall


_DP = ctypes.POINTER(ctypes.c_double)
_LP = ctypes.POINTER(ctypes.c_long)


def _ptr(a: np.ndarray | None) -> Any:
    return None if a is None else a.ctypes.data_as(_DP)


def load_rk4_loop(library: Path) -> Any:
    """``bench_rk4`` of a compiled C contender, with its ctypes signature."""
    lib = ctypes.CDLL(str(library))
    f = lib.bench_rk4
    d, L = ctypes.c_double, ctypes.c_long
    f.argtypes = [d, d, L, L, _DP, _DP, _DP]
    f.restype = L
    f._lib = lib   # keep the library alive
    return f


def write_c_contender(workdir: Path, name: str, rhs_code: str) -> Path:
    """``<workdir>/<name>.c``: prelude, the contender's ``bench_rhs``, the shared RK4 loop."""
    path = workdir / f"{name}.c"
    path.write_text(C_PRELUDE + rhs_code + RK4_LOOP_C)
    return path


# ---------------------------------------------------------------------------------------------
# the derivation side (run in a fresh subprocess: cold caches, SymPy only there)
# ---------------------------------------------------------------------------------------------
def setup_probe(workdir: str) -> dict[str, Any]:
    """Time the derivation and code generation of gear4 cold; write the SymPy-C contender.

    Runs in its own interpreter (see :func:`_run_setup_probe`). Measures: importing SymPy and
    the derivation; ``build_spec("gear4")`` (Lagrange's equations); gearsym's code
    generation (``derive._model_job``: lowering, C and CasADi printers; the equations cached);
    the plain contender's code generation (``lower(spec).rhs_plain``, ``cse``, ``ccode``).
    Writes ``sympy_rhs.c`` into ``workdir`` and returns the times and operation counts.
    """
    t0 = time.perf_counter()
    import sympy as sp

    from .derivation import derive
    from .derivation.physics import Options
    from .derivation.spec import build_spec, lower
    from .derivation.symbols import t as t_sym
    t1 = time.perf_counter()
    spec = build_spec(MODEL)
    t2 = time.perf_counter()
    lo = lower(spec)
    src, ops_plain = sympy_c_rhs(lo.rhs_plain, spec.states, spec.params, t_sym)
    t3 = time.perf_counter()
    opts = Options()
    derive._model_job((MODEL, {k: getattr(opts, k) for k in ("mesh_damping", "backlash",
                                                               "generator", "turbine")}))
    t4 = time.perf_counter()
    Path(workdir, "sympy_rhs.c").write_text(src)
    # gearsym's per-step work, counted on the lowered levels it prints
    state_exprs = [e for _, e in lo.intermediates] + list(lo.rhs)
    reps, red = sp.cse(state_exprs)
    ops_state = sympy_op_counts([e for _, e in reps] + list(red))
    used: set = set()
    for e in state_exprs:
        used |= e.free_symbols
    exc = [e for s, e in lo.excitation if s in used]
    reps, red = sp.cse(exc)
    ops_exc = sympy_op_counts([e for _, e in reps] + list(red))
    return {"import_s": t1 - t0, "derive_s": t2 - t1, "sympy_codegen_s": t3 - t2,
            "gearsym_codegen_s": t4 - t3, "ops_plain_rhs": ops_plain,
            "ops_gearsym_state_rhs": ops_state, "ops_gearsym_excitation": ops_exc,
            "n_excitation_used": len(exc), "n_excitation": len(lo.excitation),
            "n_phasor_pairs": len(lo.phasors), "n_prepared": len(lo.prepared)}


def _run_setup_probe(workdir: Path) -> dict[str, Any]:
    code = ("import json, sys; from gearsym.bench import setup_probe; "
            "print(json.dumps(setup_probe(sys.argv[1])))")
    env = dict(os.environ, PYTHONHASHSEED="0")
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", code, str(workdir)], capture_output=True,
                       text=True, env=env)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"the set-up probe failed:\n{r.stderr.strip()[-2000:]}")
    out = json.loads(r.stdout.strip().splitlines()[-1])
    out["probe_wall_s"] = wall
    return out


# ---------------------------------------------------------------------------------------------
# operation counts and the scalar arithmetic limit
# ---------------------------------------------------------------------------------------------
ARITH = ("ADD", "SUB", "MUL", "DIV", "NEG", "POW")
TRANSCENDENTAL = ("SIN", "COS", "TAN", "EXP", "LOG", "SQRT")
_CASADI_ARITH = ("ADD", "SUB", "MUL", "DIV", "NEG", "SQ", "TWICE", "INV", "POW", "CONSTPOW")


def _split_ops(ops: Mapping[str, int], arith: Sequence[str]) -> dict[str, int]:
    a = sum(v for k, v in ops.items() if k in arith)
    tr = sum(v for k, v in ops.items() if k in TRANSCENDENTAL)
    other = sum(v for k, v in ops.items() if k not in arith and k not in TRANSCENDENTAL)
    return {"arith": a, "transcendental": tr, "other": other}


def flop_analysis(probe: Mapping[str, Any], casadi_ops: Mapping[str, int] | None,
                  clock_ghz: float, measured_ghz: float = math.nan) -> dict[str, Any]:
    """Flops of each RHS and per RK4 step, and the scalar arithmetic limit on this CPU.

    The limit is ``flops per step / SCALAR_FLOPS_PER_CYCLE / clock``, at the clock of
    /proc/cpuinfo (``limit_ns``) and at the clock measured by :func:`measure_clock_ghz`
    (``limit_ns_measured``); transcendental calls, comparisons, selects, loads and stores are
    not in it (it is a floor, not a prediction).
    """
    out: dict[str, Any] = {"flops_per_cycle": SCALAR_FLOPS_PER_CYCLE, "clock_ghz": clock_ghz,
                           "measured_clock_ghz": measured_ghz,
                           "rk4_combination_flops": RK4_COMBINATION_FLOPS}

    def limits(flops_step: float) -> dict[str, float]:
        cyc = flops_step / SCALAR_FLOPS_PER_CYCLE
        return {"limit_cycles": cyc,
                "limit_ns": cyc / clock_ghz if clock_ghz > 0 else math.nan,
                "limit_ns_measured": cyc / measured_ghz if measured_ghz > 0 else math.nan}

    plain = _split_ops(probe.get("ops_plain_rhs", {}), ARITH)
    step = 4 * plain["arith"] + RK4_COMBINATION_FLOPS
    out["sympy-c"] = {"rhs": plain, "ops": probe.get("ops_plain_rhs", {}),
                      "per_step_arith": step,
                      "per_step_transcendental": 4 * plain["transcendental"], **limits(step)}
    if casadi_ops is not None:
        ca_ = _split_ops(casadi_ops, _CASADI_ARITH)
        step = 4 * ca_["arith"] + RK4_COMBINATION_FLOPS
        out["casadi-c"] = {"rhs": ca_, "ops": dict(casadi_ops), "per_step_arith": step,
                           "per_step_transcendental": 4 * ca_["transcendental"], **limits(step)}
    st = _split_ops(probe.get("ops_gearsym_state_rhs", {}), ARITH)
    ex = _split_ops(probe.get("ops_gearsym_excitation", {}), ARITH)
    rot = 6 * int(probe.get("n_phasor_pairs", 0))
    # per step: 4 state-level RHS, the excitations at t + h/2 and t + h (those at t are the
    # previous step's t + h), two phasor rotations, the RK4 combination
    step = 4 * st["arith"] + 2 * ex["arith"] + 2 * rot + RK4_COMBINATION_FLOPS
    lim = limits(step)
    out["gearsym"] = {"rhs": st, "ops": probe.get("ops_gearsym_state_rhs", {}),
                      "excitation": ex, "rotation_flops": rot, "per_step_arith": step,
                      "per_step_transcendental": 0, **lim,
                      "limit_ns_ensemble_avx512": lim["limit_ns"] / 8,
                      "limit_ns_ensemble_avx512_measured": lim["limit_ns_measured"] / 8}
    return out


CLOCK_C = r"""
#include <time.h>
/* the effective core clock: a chain of dependent 64-bit integer multiplies, 3 cycles each
   (Intel since Nehalem, AMD Zen) -- immune to turbo guessing, unlike /proc/cpuinfo */
double bench_clock_ghz(long n, int repeats)
{
#if defined(__x86_64__)
    double best = 1e300;
    int r;
    for (r = 0; r < repeats; ++r) {
        struct timespec a, b;
        long i, x = 3;
        double s;
        clock_gettime(CLOCK_MONOTONIC, &a);
        for (i = 0; i < n; ++i) {
            __asm__ volatile(".rept 100\n\timulq %0, %0\n\t.endr" : "+r"(x));
        }
        clock_gettime(CLOCK_MONOTONIC, &b);
        s = (double)(b.tv_sec - a.tv_sec) + 1e-9 * (double)(b.tv_nsec - a.tv_nsec);
        if (s < best) best = s;
    }
    return 3.0 * 100.0 * (double)n / best / 1e9;
#else
    (void)n; (void)repeats;
    return -1.0;
#endif
}
"""


def measure_clock_ghz(workdir: Path, seconds: float = 0.01, repeats: int = 30) -> float:
    """The effective clock [GHz] from a dependent ``imul`` chain: the best of ``repeats``
    short runs (the least disturbed on a shared machine); NaN where not measurable."""
    src = workdir / "bench_clock.c"
    src.write_text(CLOCK_C)
    try:
        compile_shared(src, workdir / "bench_clock.so", ["-O2"])
        lib = ctypes.CDLL(str(workdir / "bench_clock.so"))
    except (BuildError, OSError):
        return math.nan
    f = lib.bench_clock_ghz
    f.argtypes, f.restype = [ctypes.c_long, ctypes.c_int], ctypes.c_double
    n = max(1, int(seconds * 4e9 / 300))
    ghz = f(n, repeats)
    return ghz if ghz > 0 else math.nan


# ---------------------------------------------------------------------------------------------
# machine
# ---------------------------------------------------------------------------------------------
def machine_info() -> dict[str, Any]:
    """CPU model, clock and vector extensions (/proc/cpuinfo), cores, compiler, versions."""
    info: dict[str, Any] = {"date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
                            "platform": platform.platform(), "python": platform.python_version()}
    model, mhz, flags = platform.processor() or "unknown", math.nan, set()
    try:
        text = Path("/proc/cpuinfo").read_text()
        for line in text.splitlines():
            key, _, val = line.partition(":")
            key = key.strip()
            if key == "model name" and model in ("unknown", platform.processor()):
                model = val.strip()
            elif key == "cpu MHz" and math.isnan(mhz):
                mhz = float(val)
            elif key == "flags" and not flags:
                flags = set(val.split())
    except OSError:
        pass
    info["cpu"] = model
    info["cpu_mhz"] = mhz
    info["simd"] = [f for f in ("sse4_2", "avx", "avx2", "fma", "avx512f") if f in flags]
    try:
        info["cores"] = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        info["cores"] = os.cpu_count()
    from . import build

    try:
        r = subprocess.run([*build.compiler(), "--version"], capture_output=True, text=True)
        info["compiler"] = r.stdout.splitlines()[0] if r.stdout else "unknown"
    except OSError:
        info["compiler"] = "none"
    versions = {}
    for mod in ("numpy", "scipy", "sympy", "casadi", "numba"):
        try:
            from importlib.metadata import version

            versions[mod] = version(mod)
        except Exception:  # noqa: BLE001 - absent or broken: reported as such
            versions[mod] = "absent"
    info["versions"] = versions
    try:
        info["runtime_flags"] = " ".join(build.flags(build.compiler()))
    except BuildError as err:
        info["runtime_flags"] = f"unavailable ({err})"
    info["loadavg_start"] = _loadavg()
    return info


def _loadavg() -> float:
    try:
        return os.getloadavg()[0]
    except OSError:  # pragma: no cover - not available
        return math.nan


# ---------------------------------------------------------------------------------------------
# contenders as runnable objects
# ---------------------------------------------------------------------------------------------
@dataclass
class Contender:
    """One contender, ready to check and to time.

    Attributes
    ----------
    run
        ``run(n)``: integrate ``n`` steps (SciPy: the span ``n * DT``) from rest, store nothing.
    trajectory
        ``trajectory(n, every)``: the states at ``0, every, 2 every, … n`` steps, shape
        ``(rows, NX)`` or ``(members, rows, NX)``.
    kind
        ``"rk4"`` (checked against gearsym's RK4) or ``"adaptive"`` (against DOP853).
    """

    key: str
    label: str
    run: Callable[[int], Any]
    trajectory: Callable[[int, int], np.ndarray]
    unit: str = "step"
    members: int = 1
    kind: str = "rk4"
    setup_s: dict[str, float] = field(default_factory=dict)
    flops: dict[str, Any] | None = None
    note: str = ""
    stats: dict[str, Any] = field(default_factory=dict)


def python_contender(params: Mapping[str, float]) -> Contender:
    rhs = make_python_rhs(params)
    x0 = [0.0] * NX

    def traj(n: int, every: int) -> np.ndarray:
        return np.array(python_rk4(rhs, 0.0, DT, n, x0, every)[1])

    return Contender("python", "pure Python RK4, scalar math RHS (by hand)",
                     lambda n: python_rk4(rhs, 0.0, DT, n, x0), traj,
                     setup_s={"derive": 0.0, "codegen": 0.0, "compile": 0.0},
                     note="RHS transcribed by hand from lagrange.gear4().rhs")


def numpy_contender(params: Mapping[str, float]) -> Contender:
    rhs = make_numpy_rhs(params)
    x0 = np.zeros(NX)

    def traj(n: int, every: int) -> np.ndarray:
        return np.array(numpy_rk4(rhs, 0.0, DT, n, x0, every)[1])

    return Contender("numpy", "NumPy-array RK4, matrix-form RHS (by hand)",
                     lambda n: numpy_rk4(rhs, 0.0, DT, n, x0), traj,
                     setup_s={"derive": 0.0, "codegen": 0.0, "compile": 0.0})


def numba_contender(params: Mapping[str, float]) -> Contender:
    """Raises ImportError when numba is absent."""
    kernel = numba_kernel()
    c = numba_constants(params)
    empty = np.empty((1, NX))
    t0 = time.perf_counter()
    kernel(0.0, DT, 1, 0, np.zeros(NX), c, empty)   # JIT compilation
    jit = time.perf_counter() - t0

    def run(n: int) -> None:
        kernel(0.0, DT, n, 0, np.zeros(NX), c, empty)

    def traj(n: int, every: int) -> np.ndarray:
        out = np.empty((n // every + 1, NX))
        kernel(0.0, DT, n, every, np.zeros(NX), c, out)
        return out

    return Contender("numba", "numba @njit RHS and RK4 loop (by hand)", run, traj,
                     setup_s={"derive": 0.0, "codegen": 0.0, "compile": jit},
                     note="compile = JIT of the first call")


def c_loop_contender(key: str, label: str, library: Path, p: np.ndarray,
                     setup_s: dict[str, float], note: str) -> Contender:
    f = load_rk4_loop(library)
    pc = np.ascontiguousarray(p, dtype=float)

    def run(n: int) -> None:
        x = np.zeros(NX)
        f(0.0, DT, n, 1, _ptr(x), _ptr(pc), None)

    def traj(n: int, every: int) -> np.ndarray:
        x = np.zeros(NX)
        out = np.empty((n // every + 1, NX))
        f(0.0, DT, n, every, _ptr(x), _ptr(pc), _ptr(out))
        return out

    return Contender(key, label, run, traj, setup_s=setup_s, note=note)


def casadi_py_contender(fn: Any, p: np.ndarray, setup_s: dict[str, float]) -> Contender:
    x0 = np.zeros(NX)

    def traj(n: int, every: int) -> np.ndarray:
        return np.array(casadi_py_rk4(fn, 0.0, DT, n, x0, p, every)[1])

    return Contender("casadi-py", "CasADi Function (interpreted) in a Python RK4 loop",
                     lambda n: casadi_py_rk4(fn, 0.0, DT, n, x0, p), traj, setup_s=setup_s)


def scipy_contender(method: str, params: Mapping[str, float]) -> Contender:
    from scipy.integrate import solve_ivp

    rhs = make_python_rhs(params)
    stats: dict[str, Any] = {}

    def solve(n: int, t_eval: np.ndarray | None) -> Any:
        r = solve_ivp(rhs, (0.0, n * DT), np.zeros(NX), method=method, rtol=SCIPY_RTOL,
                      atol=SCIPY_ATOL, t_eval=t_eval)
        stats.update({"nfev": int(r.nfev), "span_s": n * DT, "success": bool(r.success)})
        return r

    def traj(n: int, every: int) -> np.ndarray:
        return solve(n, DT * every * np.arange(n // every + 1)).y.T

    name = {"RK45": "rk45", "DOP853": "dop853"}[method]
    c = Contender(f"scipy-{name}", f"SciPy solve_ivp {method} (rtol {SCIPY_RTOL:g}), "
                  "Python RHS", lambda n: solve(n, None), traj, kind="adaptive",
                  setup_s={"derive": 0.0, "codegen": 0.0, "compile": 0.0},
                  note="ns per RK4-step equivalent of the span (wall / (span / dt))")
    c.stats = stats
    return c


def gearsym_contenders(model: Any, p: np.ndarray, setup_s: dict[str, float],
                       threads: Sequence[int]) -> list[Contender]:
    """gearsym's single trajectory and its ensembles (one per thread count)."""
    rk4 = model.cfunc("rk4")
    ens = model.cfunc("rk4_ensemble")
    pc = np.ascontiguousarray(p, dtype=float)

    def run(n: int) -> None:
        x = np.zeros(NX)
        rk4(0.0, DT, n, 1, _ptr(x), _ptr(pc), None)

    def traj(n: int, every: int) -> np.ndarray:
        x = np.zeros(NX)
        out = np.empty((n // every + 1, NX))
        done = rk4(0.0, DT, n, every, _ptr(x), _ptr(pc), _ptr(out))
        if done != n:
            raise RuntimeError(f"gearsym's RK4 stopped after {done} of {n} steps")
        return out

    out = [Contender("gearsym", "gearsym gear4_rk4 (one trajectory)", run, traj,
                     setup_s=dict(setup_s))]
    nm = ENSEMBLE_MEMBERS
    P = np.ascontiguousarray(np.repeat(pc[None, :], nm, 0))
    for nt in threads:
        def run_e(n: int, nt: int = nt) -> None:
            X = np.zeros((nm, NX))
            status = np.zeros(nm, dtype=np.int64)
            ens(nm, 0.0, DT, n, 1, _ptr(X), _ptr(P), None, status.ctypes.data_as(_LP), nt)

        def traj_e(n: int, every: int, nt: int = nt) -> np.ndarray:
            X = np.zeros((nm, NX))
            status = np.zeros(nm, dtype=np.int64)
            res = np.empty((nm, n // every + 1, NX))
            ens(nm, 0.0, DT, n, every, _ptr(X), _ptr(P), _ptr(res),
                status.ctypes.data_as(_LP), nt)
            return res

        out.append(Contender(f"gearsym-ens{nt}",
                             f"gearsym gear4_rk4_ensemble, {nm} members, {nt} thread"
                             f"{'s' if nt > 1 else ''}", run_e, traj_e, unit="member-step",
                             members=nm, setup_s=dict(setup_s),
                             note="per member-step"))
    return out


# ---------------------------------------------------------------------------------------------
# agreement
# ---------------------------------------------------------------------------------------------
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
    from .simulation import simulate

    x = np.zeros(NX)
    out = np.empty((n_steps // every + 1, NX))
    done = model.cfunc("rk4")(0.0, DT, n_steps, every, _ptr(x), _ptr(p), _ptr(out))
    if done != n_steps:
        raise RuntimeError(f"gearsym's RK4 stopped after {done} of {n_steps} steps")
    run = simulate(model, p, t_end=n_steps * DT, dt=DT, every=every, method="dop853",
                   rtol=1e-12, atol=1e-14)
    return {"rk4": out, "adaptive": run.x}


def check_agreement(contenders: Sequence[Contender], references: Mapping[str, np.ndarray],
                    n_steps: int, every: int) -> list[Agreement]:
    """Run each contender over ``n_steps`` and compare it with its reference.

    The fixed-step contenders are compared with gearsym's RK4 (tolerance :data:`RK4_RTOL`),
    SciPy's adaptive methods with gearsym's DOP853 at rtol 1e-12 (:data:`ADAPTIVE_RTOL`).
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


# ---------------------------------------------------------------------------------------------
# timing
# ---------------------------------------------------------------------------------------------
def _timed(fn: Callable[[int], Any], n: int) -> float:
    """Wall time [ns] of ``fn(n)`` with the garbage collector off."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        t0 = time.perf_counter_ns()
        fn(n)
        return float(time.perf_counter_ns() - t0)
    finally:
        if enabled:
            gc.enable()


def calibrate(c: Contender, settings: Settings) -> int:
    """Steps per timed call so that one call lasts about ``settings.target_s``."""
    if settings.fixed_steps is not None:
        return settings.fixed_steps
    if c.kind == "adaptive":
        return settings.scipy_steps
    n = 16
    while True:
        ns = _timed(c.run, n)
        if ns > 2e7 or n >= 1 << 26:   # 20 ms probe is enough to extrapolate
            break
        n *= 4
    per = ns / n
    return max(1, int(settings.target_s * 1e9 / per))


def time_rounds(contenders: Sequence[Contender], steps: Mapping[str, int], rounds: int,
                progress: Callable[[str], None] | None = None) -> dict[str, list[float]]:
    """Interleaved timing: every round runs every contender once, the order rotated.

    Returns ns per step (per member-step for ensembles), one sample per round.
    """
    samples: dict[str, list[float]] = {c.key: [] for c in contenders}
    k = len(contenders)
    for r in range(rounds):
        order = [contenders[(i + r) % k] for i in range(k)]
        for c in order:
            n = steps[c.key]
            samples[c.key].append(_timed(c.run, n) / (n * c.members))
        if progress:
            progress(f"timing round {r + 1}/{rounds}")
    return samples


# ---------------------------------------------------------------------------------------------
# the command line and the derivation, timed in subprocesses
# ---------------------------------------------------------------------------------------------
def gearsym_command() -> list[str]:
    """How a user runs gearsym here: the console script of this interpreter, else ``-m``."""
    script = Path(sys.executable).with_name("gearsym")
    if script.is_file() and os.access(script, os.X_OK):
        return [str(script)]
    return [sys.executable, "-m", "gearsym"]


def _wall(cmd: Sequence[str], env: Mapping[str, str] | None = None,
          timeout: float = 600) -> tuple[float, subprocess.CompletedProcess[str]]:
    t0 = time.perf_counter()
    r = subprocess.run(list(cmd), capture_output=True, text=True, env=dict(env or os.environ),
                       timeout=timeout)
    return time.perf_counter() - t0, r


def time_cli(settings: Settings) -> dict[str, Any]:
    """``gearsym --help`` and ``gearsym simulate`` (Table 1, 200 s, dt 0.01, warm cache)."""
    base = gearsym_command()
    out: dict[str, Any] = {"command": shlex.join(base)}
    _wall([*base, "--help"])                        # warm the file-system cache
    walls = [_wall([*base, "--help"])[0] for _ in range(settings.cli_repeats)]
    out["help_s"] = {"median": statistics.median(walls), "min": min(walls), "max": max(walls),
                     "n": len(walls)}
    sim = [*base, "simulate", "--model", MODEL, "--params", PARAMS, "--t-end", "200",
           "--dt", str(DT)]
    w, r = _wall(sim)                               # warms the compile cache
    if r.returncode != 0:
        out["simulate_error"] = r.stderr.strip().splitlines()[-1:] or ["failed"]
        return out
    walls = [_wall(sim)[0] for _ in range(settings.simulate_repeats)]
    out["simulate_s"] = {"median": statistics.median(walls), "min": min(walls),
                         "max": max(walls), "n": len(walls), "first_s": w,
                         "command": shlex.join(sim)}
    return out


_DERIVE_CODE = """
import json, time
t0 = time.perf_counter()
from gearsym.derivation import derive
t1 = time.perf_counter()
res = {"import_s": t1 - t0}
try:
    files = derive.build_artifacts()
    res["build_artifacts_s"] = time.perf_counter() - t1
    res["n_files"] = len(files)
except Exception as err:
    res["error"] = f"{type(err).__name__}: {err}"
    t2 = time.perf_counter()
    for job in derive.jobs():
        derive._model_job(job)
    res["model_jobs_s"] = time.perf_counter() - t2
    res["n_models"] = len(derive.jobs())
print(json.dumps(res))
"""


def time_derive(settings: Settings) -> dict[str, Any]:
    """``build_artifacts()`` (every variant, C, CasADi, audit) in a fresh interpreter.

    When it fails (e.g. a module of the derivation is not there yet), the error is reported and
    the model jobs alone (every shipped variant, serially) are timed instead.
    """
    env = dict(os.environ, PYTHONHASHSEED="0")
    runs = []
    for _ in range(settings.derive_repeats):
        w, r = _wall([sys.executable, "-c", _DERIVE_CODE], env=env)
        if r.returncode != 0:
            return {"error": (r.stderr.strip().splitlines() or ["failed"])[-1]}
        res = json.loads(r.stdout.strip().splitlines()[-1])
        res["wall_s"] = w
        runs.append(res)
    walls = [r["wall_s"] for r in runs]
    out = dict(runs[-1])
    out["wall_s"] = statistics.median(walls)
    out["n"] = len(walls)
    return out


# ---------------------------------------------------------------------------------------------
# compiler flags, measured on gearsym's generated gear4 C
# ---------------------------------------------------------------------------------------------
def measure_flags(model: Any, p: np.ndarray, workdir: Path, settings: Settings,
                  sets: Mapping[str, Sequence[str]] | None = None,
                  progress: Callable[[str], None] | None = None,
                  source: Path | None = None) -> dict[str, Any]:
    """Single-trajectory and ensemble (1 thread) cost of the generated C under each flag set.

    Each set is compiled from ``source`` (default ``generated/gear4.c``) into ``workdir`` (with
    ``-fopenmp``), plus the set the runtime uses (``runtime``: ``build.flags()``); the sets are
    timed interleaved in rounds. Also reports whether the ensemble's first member equals the
    single run bit for bit, and the deviation from the first set's result.
    """
    from . import build

    sets = dict(FLAG_SETS if sets is None else sets)
    runtime = [f for f in build.flags(build.compiler())
               if f not in ("-fPIC", "-shared", "-fopenmp")]
    sets["runtime"] = tuple(f for f in runtime if f not in BASE_FLAGS[:2])
    src = model.c_source if source is None else source
    omp = ["-fopenmp"] if build._openmp_works(tuple(build.compiler())) else []
    libs: dict[str, Any] = {}
    info: dict[str, dict[str, Any]] = {}
    nm = ENSEMBLE_MEMBERS
    P = np.ascontiguousarray(np.repeat(p[None, :], nm, 0))
    n_check = 2000
    ref = None
    for name, fl in sets.items():
        full = [*BASE_FLAGS[:2], *fl, *omp]
        lib_path = workdir / f"gear4_{name}.so"
        try:
            wall = compile_shared(src, lib_path, [*full], include=[src.parent])
        except BuildError as err:
            info[name] = {"flags": " ".join(full), "error": str(err).splitlines()[0]}
            continue
        lib = ctypes.CDLL(str(lib_path))
        rk4, ens = getattr(lib, f"{model.prefix}_rk4"), getattr(lib, f"{model.prefix}_rk4_ensemble")
        d, L = ctypes.c_double, ctypes.c_long
        rk4.argtypes, rk4.restype = [d, d, L, L, _DP, _DP, _DP], L
        ens.argtypes, ens.restype = [L, d, d, L, L, _DP, _DP, _DP, _LP, ctypes.c_int], L
        xs = np.zeros(NX)
        rk4(0.0, DT, n_check, 1, _ptr(xs), _ptr(p), None)
        X = np.zeros((nm, NX))
        st = np.zeros(nm, dtype=np.int64)
        ens(nm, 0.0, DT, n_check, 1, _ptr(X), _ptr(P), None, st.ctypes.data_as(_LP), 1)
        if ref is None:
            ref = xs.copy()
        info[name] = {"flags": " ".join(full), "compile_s": wall,
                      "ensemble_equals_single": bool(np.array_equal(X[0], xs)),
                      "deviation_from_first_set": trajectory_error(xs[None, :], ref[None, :])}

        def run_single(n: int, rk4: Any = rk4) -> None:
            x = np.zeros(NX)
            rk4(0.0, DT, n, 1, _ptr(x), _ptr(p), None)

        def run_ens(n: int, ens: Any = ens) -> None:
            X = np.zeros((nm, NX))
            s = np.zeros(nm, dtype=np.int64)
            ens(nm, 0.0, DT, n, 1, _ptr(X), _ptr(P), None, s.ctypes.data_as(_LP), 1)

        libs[name] = (lib, run_single, run_ens)
        if progress:
            progress(f"flags: compiled {name}")
    if not libs:
        return {"sets": info}
    cs, steps = [], {}
    tmp = Settings(fixed_steps=settings.fixed_steps, target_s=settings.flag_target_s)
    for name, (_lib, rs, re_) in libs.items():
        for kind, fn, members in (("single", rs, 1), ("ensemble", re_, nm)):
            c = Contender(f"{name}|{kind}", name, fn, lambda n, e: np.empty(0), members=members)
            cs.append(c)
            steps[c.key] = calibrate(c, tmp)
    samples = time_rounds(cs, steps, settings.flag_rounds)
    for key, s in samples.items():
        name, kind = key.split("|")
        info[name][f"{kind}_ns"] = {"median": statistics.median(s), "min": min(s),
                                    "max": max(s), "n": len(s)}
    valid = {k: v for k, v in info.items() if "single_ns" in v}
    best_single = min(valid, key=lambda k: valid[k]["single_ns"]["median"])
    best_ens = min(valid, key=lambda k: valid[k]["ensemble_ns"]["median"])
    exact = {k: v for k, v in valid.items() if v["ensemble_equals_single"]} or valid
    return {"sets": info, "fastest_single": best_single, "fastest_ensemble": best_ens,
            "fastest_single_exact": min(exact, key=lambda k: exact[k]["single_ns"]["median"]),
            "fastest_ensemble_exact": min(exact,
                                          key=lambda k: exact[k]["ensemble_ns"]["median"]),
            "base_flags": " ".join(BASE_FLAGS[:2]) + (" -fopenmp" if omp else ""),
            "runtime_default": " ".join(build.flags(build.compiler()))}


# ---------------------------------------------------------------------------------------------
# the whole run
# ---------------------------------------------------------------------------------------------
def _stderr_progress(msg: str) -> None:
    print(f"gearsym bench: {msg}", file=sys.stderr, flush=True)


def run_bench(settings: Settings | None = None, contenders: Sequence[str] | None = None,
              skip: Sequence[str] = (), command: str = "gearsym bench",
              progress: Callable[[str], None] | None = _stderr_progress,
              workdir: str | os.PathLike | None = None) -> BenchReport:
    """Build, check and time the contenders; measure the CLI, the derivation and the flags.

    Parameters
    ----------
    settings
        :class:`Settings` (default :meth:`Settings.full`).
    contenders
        keys of :data:`ALL_CONTENDERS` to run (default all); ``gearsym`` is always run (it is
        the reference).
    skip
        parts of :data:`PARTS` not to measure.
    command
        the command line recorded in the report.
    progress
        called with one line per stage (default: stderr).
    workdir
        where the contenders' C is written and compiled (default: a temporary directory,
        removed afterwards).

    Returns
    -------
    BenchReport
    """
    settings = settings or Settings.full()
    keys = list(ALL_CONTENDERS if not contenders else contenders)
    unknown = sorted(set(keys) - set(ALL_CONTENDERS))
    if unknown:
        raise InputError(f"unknown contender(s) {', '.join(unknown)} "
                         f"(known: {', '.join(ALL_CONTENDERS)})")
    bad = sorted(set(skip) - set(PARTS))
    if bad:
        raise InputError(f"unknown part(s) to skip {', '.join(bad)} (known: {', '.join(PARTS)})")
    if "gearsym" not in keys:
        keys.append("gearsym")
    say = progress or (lambda _m: None)
    t_start = time.perf_counter()
    if workdir is None:
        with tempfile.TemporaryDirectory(prefix="gearsym-bench-") as d:
            return _run(settings, keys, skip, command, say, Path(d), t_start)
    return _run(settings, keys, skip, command, say, Path(workdir), t_start)


def _run(settings: Settings, keys: list[str], skip: Sequence[str], command: str,
         say: Callable[[str], None], work: Path, t_start: float) -> BenchReport:
    from . import build
    from .model import load_model
    from .params import load_params

    machine = machine_info()
    clock = machine["cpu_mhz"] / 1000.0 if math.isfinite(machine["cpu_mhz"]) else math.nan
    params = load_params(PARAMS)
    say("loading gearsym's gear4 (compile cache)")
    model = load_model(MODEL, backend="c")
    p = model.pack(params)
    # the generated C as loaded (others may regenerate it while the benchmark runs)
    snap = work / "snapshot"
    snap.mkdir(exist_ok=True)
    c_src = Path(shutil.copy2(model.c_source, snap))
    shutil.copy2(model.c_source.with_suffix(".h"), snap)
    skipped: dict[str, str] = {}
    failed: dict[str, str] = {}

    say("set-up probe: derivation and code generation in a fresh interpreter")
    probe = _run_setup_probe(work)
    # gearsym's own compile, with the runtime's flags, into the work dir
    cc = build.compiler()
    gflags = build.flags(cc)
    g_compile = compile_shared(c_src, work / "gear4_runtime.so",
                               [f for f in gflags if f not in ("-fPIC", "-shared")],
                               include=[snap])
    g_setup = {"derive": probe["derive_s"], "codegen": probe["gearsym_codegen_s"],
               "compile": g_compile}

    built: list[Contender] = []
    casadi_fn = None
    casadi_ops = None
    for key in keys:
        say(f"building {key}")
        try:
            if key == "python":
                built.append(python_contender(params))
            elif key == "numpy":
                built.append(numpy_contender(params))
            elif key == "numba":
                try:
                    built.append(numba_contender(params))
                except ImportError as err:
                    skipped[key] = f"numba is not installed ({err})"
            elif key == "sympy-c":
                src = write_c_contender(work, "sympy_c", (work / "sympy_rhs.c").read_text())
                wall = compile_shared(src, work / "sympy_c.so", SYMPY_C_FLAGS)
                built.append(c_loop_contender(
                    key, f"SymPy cse + ccode (no hoisting), {' '.join(SYMPY_C_FLAGS)}, C RK4 loop",
                    work / "sympy_c.so", p,
                    {"derive": probe["derive_s"], "codegen": probe["sympy_codegen_s"],
                     "compile": wall}, "codegen includes lower() (backlash made concrete)"))
            elif key in ("casadi-c", "casadi-py"):
                if casadi_fn is None:
                    t0 = time.perf_counter()
                    casadi_fn = casadi_rhs_function(model.param_names)
                    casadi_build = time.perf_counter() - t0
                    casadi_ops = casadi_op_counts(casadi_fn)
                if key == "casadi-c":
                    t0 = time.perf_counter()
                    rhs_code = casadi_c_rhs(casadi_fn, work)
                    cg = time.perf_counter() - t0
                    src = write_c_contender(work, "casadi_c", rhs_code)
                    wall = compile_shared(src, work / "casadi_c.so", CASADI_C_FLAGS,
                                          include=[work])
                    built.append(c_loop_contender(
                        key, f"CasADi CodeGenerator C, {' '.join(CASADI_C_FLAGS)}, C RK4 loop",
                        work / "casadi_c.so", p,
                        {"derive": casadi_build, "codegen": cg, "compile": wall},
                        "derive = building the hand-written SX graph"))
                else:
                    built.append(casadi_py_contender(
                        casadi_fn, p, {"derive": casadi_build, "codegen": 0.0, "compile": 0.0}))
            elif key in ("scipy-rk45", "scipy-dop853"):
                built.append(scipy_contender("RK45" if key == "scipy-rk45" else "DOP853",
                                             params))
            elif key == "gearsym":
                continue
            elif key.startswith("gearsym-ens"):
                continue
        except Exception as err:  # noqa: BLE001 - one broken contender must not stop the run
            failed[key] = f"{type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''}"
    threads = [int(k[len("gearsym-ens"):]) for k in keys if k.startswith("gearsym-ens")]
    gs = gearsym_contenders(model, p, g_setup, threads)
    built = gs + built

    # --- agreement before timing
    every = max(1, settings.check_steps // 100)
    say(f"agreement check over {settings.check_steps} steps ({settings.check_steps * DT:g} s)")
    refs = reference_trajectories(model, p, settings.check_steps, every)
    agreements = {a.key: a for a in check_agreement(built, refs, settings.check_steps, every)}
    timed = []
    for c in built:
        a = agreements[c.key]
        if a.ok:
            timed.append(c)
        else:
            failed[c.key] = (f"disagrees with {a.reference}: error {a.error:.3g} > "
                             f"tolerance {a.tolerance:.0e}; not timed")

    # --- timing
    say("calibrating")
    steps = {c.key: calibrate(c, settings) for c in timed}
    samples = time_rounds(timed, steps, settings.rounds, say)

    say("measuring the effective clock (dependent imul chain)")
    measured_clock = measure_clock_ghz(work)
    machine["measured_clock_ghz"] = measured_clock
    flops = flop_analysis(probe, casadi_ops, clock, measured_clock)
    results = []
    for c in built:
        fl = flops.get(c.key) or (flops["gearsym"] if c.key.startswith("gearsym") else None)
        if c.key == "casadi-py":
            fl = flops.get("casadi-c")  # the same SX function, interpreted
        elif c.key in ("python", "numpy", "numba", "scipy-rk45", "scipy-dop853"):
            fl = None  # hand-written: the CasADi row's formulas, parameter terms hoisted
        results.append(ContenderResult(c.key, c.label, c.unit, samples.get(c.key, []),
                                       steps.get(c.key, 0), c.setup_s, fl, c.note,
                                       agreements.get(c.key), dict(c.stats)))

    system: dict[str, Any] = {"setup_probe": probe}
    if "cli" in skip:
        skipped["cli"] = "skipped (--skip cli)"
    else:
        say("timing gearsym --help and gearsym simulate (subprocesses)")
        system["cli"] = time_cli(settings)
    if "derive" in skip:
        skipped["derive"] = "skipped (--skip derive)"
    else:
        say("timing build_artifacts() (every variant) in a subprocess")
        system["derive"] = time_derive(settings)
    flag_info: dict[str, Any] = {}
    if "flags" in skip:
        skipped["flags"] = "skipped (--skip flags)"
    else:
        say("compiler flags: compiling generated gear4.c with each flag set")
        flag_info = measure_flags(model, p, work, settings, progress=say, source=c_src)

    report = BenchReport(machine, command, _settings_dict(settings), results, skipped, failed,
                         flops, system, flag_info, [])
    report.machine["loadavg_end"] = _loadavg()
    report.targets = evaluate_targets(report)
    report.wall_s = time.perf_counter() - t_start
    return report


def _settings_dict(s: Settings) -> dict[str, Any]:
    return {k: getattr(s, k) for k in s.__dataclass_fields__} | {"dt": DT, "model": MODEL,
                                                                 "params": PARAMS}


# ---------------------------------------------------------------------------------------------
# targets (issue 6)
# ---------------------------------------------------------------------------------------------
def evaluate_targets(report: BenchReport) -> list[Target]:
    """The issue's targets, measured in this run (NaN where not measured).

    Speed ratios are ratios of medians (``measured``) and, less sensitive to other processes
    on a shared machine, of minima over the rounds (``measured_min``); the verdict uses the
    medians.
    """
    def stat(key: str, which: str) -> float:
        r = report.result(key)
        if r is None or not r.samples_ns:
            return math.nan
        return r.median_ns if which == "median" else r.min_ns

    def ratio(slow: str, fast: str) -> tuple[float, float]:
        return (stat(slow, "median") / stat(fast, "median"), stat(slow, "min") / stat(fast, "min"))

    out = []
    for name, slow, fast, target in (
            ("single trajectory vs SymPy CSE C -O2 (contender 4)", "sympy-c", "gearsym", 5.0),
            ("single trajectory vs numba (contender 3)", "numba", "gearsym", 4.0),
            ("single trajectory vs CasADi C -O3 (contender 5)", "casadi-c", "gearsym", 4.0),
            ("single trajectory vs pure Python (contender 1)", "python", "gearsym", 150.0),
            ("ensemble (256, 1 thread) per-member throughput vs single", "gearsym",
             "gearsym-ens1", 4.0),
            ("ensemble 2 threads vs 1 thread", "gearsym-ens1", "gearsym-ens2", 1.8)):
        med, mn = ratio(slow, fast)
        out.append(Target(name, med, target, "x", True, mn))
    cli = report.system.get("cli", {})
    out.append(Target("gearsym --help wall time", cli.get("help_s", {}).get("median", math.nan),
                      0.3, "s", False, cli.get("help_s", {}).get("min", math.nan)))
    sim = cli.get("simulate_s", {})
    out.append(Target("gearsym simulate, Table 1, 200 s, dt 0.01 (warm cache)",
                      sim.get("median", math.nan), 1.0, "s", False, sim.get("min", math.nan)))
    der = report.system.get("derive", {})
    out.append(Target("derive every variant (build_artifacts, subprocess)",
                      der.get("wall_s", math.nan) if "build_artifacts_s" in der else math.nan,
                      10.0, "s", False))
    return out


# ---------------------------------------------------------------------------------------------
# markdown
# ---------------------------------------------------------------------------------------------
def _ns(v: float) -> str:
    if not math.isfinite(v):
        return "—"
    if v >= 1e6:
        return f"{v / 1e6:.2f} ms"
    if v >= 1e4:
        return f"{v / 1e3:.1f} µs"
    if v >= 1e3:
        return f"{v / 1e3:.2f} µs"
    return f"{v:.1f}"


def _s(v: float | None) -> str:
    if v is None or not math.isfinite(v):
        return "—"
    if v == 0:
        return "0"
    return f"{v:.3g}"


def _flops_cell(key: str, fl: Mapping[str, Any] | None) -> str:
    if not fl:
        return "—"
    rhs = fl["rhs"]
    cell = f"{rhs['arith']} (+{rhs['transcendental']} sin/cos)"
    if key.startswith("gearsym"):
        cell = f"{rhs['arith']} state-level, 0 sin/cos"
    return cell


def format_markdown(r: BenchReport) -> str:
    """The report as markdown: machine, table, flops, targets, system timings, flags."""
    m = r.machine
    lines = [f"### gearsym bench — {m['date']}", "",
             f"- CPU: {m['cpu']} ({m['cores']} cores available, {m['cpu_mhz']:.0f} MHz per "
             f"/proc/cpuinfo, {' '.join(m['simd'])}); {m['compiler']}; Python {m['python']}",
             f"- command: `{r.command}`; model `{MODEL}`, parameters `{PARAMS}`, RK4 dt = {DT}, "
             f"from rest; {r.settings['rounds']} interleaved rounds; total wall "
             f"{r.wall_s:.0f} s",
             "- versions: " + ", ".join(f"{k} {v}" for k, v in m["versions"].items()),
             f"- gearsym's runtime flags: `{m.get('runtime_flags', '')}`; load average "
             f"{m.get('loadavg_start', math.nan):.2f} at the start, "
             f"{m.get('loadavg_end', math.nan):.2f} at the end (the machine is shared)",
             *([f"- **tiny mode** (`--steps {r.settings['fixed_steps']}`): the per-call overhead "
                "dominates; these numbers test the harness, they are not a benchmark"]
               if r.settings.get("fixed_steps") else []),
             "",
             "| contender | ns/step median | min | max | ÷ gearsym (medians) | ÷ gearsym (minima) "
             "| set-up s (derive / codegen / compile) | RHS flops | agrees (error) |",
             "|---|---:|---:|---:|---:|---:|---|---|---|"]
    g = r.result("gearsym")
    g_med = g.median_ns if g is not None else math.nan
    g_min = g.min_ns if g is not None else math.nan
    for c in r.contenders:
        ratio = c.median_ns / g_med if math.isfinite(g_med) and c.samples_ns else math.nan
        ratio_min = c.min_ns / g_min if math.isfinite(g_min) and c.samples_ns else math.nan
        su = c.setup_s
        setup = " / ".join(_s(su.get(k)) for k in ("derive", "codegen", "compile"))
        agree = "—"
        if c.agreement is not None:
            agree = f"{'yes' if c.agreement.ok else 'NO'} ({c.agreement.error:.1e})"
        label = c.label
        if c.unit != "step":
            label += " [ns per member-step]"
        if c.key.startswith("scipy") and c.stats:
            label += f" [nfev {c.stats.get('nfev')} over {c.stats.get('span_s'):g} s]"
        lines.append(f"| {label} | {_ns(c.median_ns)} | {_ns(c.min_ns)} | {_ns(c.max_ns)} | "
                     f"{ratio:.3g} | {ratio_min:.3g} | {setup} | {_flops_cell(c.key, c.flops)} | "
                     f"{agree} |"
                     if math.isfinite(ratio) else
                     f"| {label} | — | — | — | — | — | {setup} | {_flops_cell(c.key, c.flops)} | "
                     f"{agree} |")
    for key, why in r.skipped.items():
        if key in ALL_CONTENDERS:
            lines.append(f"| {key}: skipped — {why} | | | | | | | | |")
    for key, why in r.failed.items():
        lines.append(f"| {key}: FAILED — {why} | | | | | | | | |")
    lines += ["", "ns/step: wall time of one call / steps (ensembles: / steps / members; SciPy: "
              "/ (span / dt)). ÷ gearsym: this row's median (minimum) over gearsym's single-"
              "trajectory median (minimum); the minima are the least disturbed rounds. "
              "Set-up: derive = the equations (SymPy, cold subprocess; CasADi: building the SX "
              "graph), codegen = printing C (and CasADi), compile = C compiler or numba JIT. "
              "RHS flops: arithmetic operations of one right-hand side (count_ops of the CSE'd "
              "SymPy expressions; CasADi's SX instructions for the hand-written formulas; '—' for "
              "the hand-written Python/NumPy/numba right-hand sides, which use the CasADi row's "
              "formulas with the parameter-only terms computed once)."]
    fl = r.flops
    if fl:
        lines += ["", "#### Arithmetic per RK4 step and the scalar limit", ""]
        lines.append(f"Assumptions: {fl['flops_per_cycle']} scalar double flops per cycle (two "
                     "FMA-capable ports, one add or multiply each, no contraction, no SIMD; a "
                     "core with a third FP-add port could do up to 1.5x better); clock "
                     f"{fl['clock_ghz']:.2f} GHz from /proc/cpuinfo ('cpu MHz', nominal in "
                     f"this VM) and {fl['measured_clock_ghz']:.2f} GHz measured (a chain of "
                     "dependent imul, 3 cycles each: the clock the code really runs at); "
                     "4 RHS evaluations + "
                     f"{fl['rk4_combination_flops']} flops of RK4 combination per step; "
                     "transcendental calls, compares, selects, loads and stores are not counted.")
        lines += ["", "| code | flops / RHS | sin/cos / RHS | flops / step | cycles / step | "
                  "limit ns/step (cpuinfo clock) | limit ns/step (measured clock) | "
                  "measured ÷ limit (measured clock) |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|"]
        for key, name in (("gearsym", "gearsym (state level + excitations + rotations)"),
                          ("sympy-c", "SymPy CSE C (plain)"),
                          ("casadi-c", "CasADi SX (hand-written)")):
            if key not in fl:
                continue
            e = fl[key]
            res = r.result(key)
            lim = e["limit_ns_measured"] if math.isfinite(e["limit_ns_measured"]) else \
                e["limit_ns"]
            meas = res.median_ns / lim if res is not None and res.samples_ns else math.nan
            lines.append(f"| {name} | {e['rhs']['arith']} | {e['rhs']['transcendental']} | "
                         f"{e['per_step_arith']} | {e['limit_cycles']:.0f} | "
                         f"{e['limit_ns']:.1f} | {e['limit_ns_measured']:.1f} | {_s(meas)} |")
        ge = fl.get("gearsym")
        if ge:
            lines.append("")
            lines.append(f"gearsym per step: 4 × {ge['rhs']['arith']} (state level) + 2 × "
                         f"{ge['excitation']['arith']} (excitations at t+h/2, t+h) + 2 × "
                         f"{ge['rotation_flops']} (phasor rotations) + "
                         f"{fl['rk4_combination_flops']} = {ge['per_step_arith']} flops, no "
                         "sin/cos (the phasors are rotated, resynchronised every 256 steps); "
                         "an 8-wide (AVX-512) ensemble has the floor "
                         f"{ge['limit_ns_ensemble_avx512_measured']:.1f} ns per member-step at "
                         "the measured clock. The plain and CasADi codes also call "
                         "sin/cos 4 × 7 times per step.")
    lines += ["", "#### Targets (issue 6)", "", "Verdicts on the medians; the minima over the "
              "rounds are shown for comparison (on a loaded machine they are the fairer "
              "estimate).", "",
              "| target | measured (medians) | on minima | required | verdict |",
              "|---|---:|---:|---:|---|"]
    for t in r.targets:
        meas = f"{t.measured:.3g} {t.unit}" if math.isfinite(t.measured) else "—"
        mmin = f"{t.measured_min:.3g} {t.unit}" if math.isfinite(t.measured_min) else "—"
        req = f"{'≥' if t.higher_is_better else '<'} {t.target:g} {t.unit}"
        lines.append(f"| {t.name} | {meas} | {mmin} | {req} | {t.verdict} |")
    sysd = r.system
    lines += ["", "#### Command line and derivation", ""]
    cli = sysd.get("cli")
    if cli:
        h = cli.get("help_s", {})
        lines.append(f"- `{cli['command']} --help`: median {_s(h.get('median'))} s "
                     f"(min {_s(h.get('min'))}, max {_s(h.get('max'))}, n = {h.get('n')})")
        s = cli.get("simulate_s")
        if s:
            lines.append(f"- `{s['command']}` (warm cache): median {_s(s['median'])} s "
                         f"(min {_s(s['min'])}, max {_s(s['max'])}, n = {s['n']}; first run "
                         f"{_s(s['first_s'])} s)")
        elif "simulate_error" in cli:
            lines.append(f"- gearsym simulate FAILED: {cli['simulate_error']}")
    der = sysd.get("derive")
    if der:
        if "build_artifacts_s" in der:
            lines.append(f"- `build_artifacts()` (every variant, C, CasADi, audit; "
                         f"PYTHONHASHSEED=0): {_s(der['wall_s'])} s wall in a fresh "
                         f"interpreter ({_s(der['build_artifacts_s'])} s in the call, "
                         f"{der.get('n_files')} files)")
        elif "error" in der and "model_jobs_s" in der:
            lines.append(f"- `build_artifacts()` FAILED ({der['error']}); the model jobs alone "
                         f"({der['n_models']} shipped models, serially): "
                         f"{_s(der['model_jobs_s'])} s, {_s(der['wall_s'])} s wall with "
                         "interpreter start")
        elif "error" in der:
            lines.append(f"- derivation FAILED: {der['error']}")
    pr = sysd.get("setup_probe")
    if pr:
        lines.append(f"- set-up probe (gear4, cold interpreter): importing SymPy and the "
                     f"derivation {_s(pr['import_s'])} s (not in the table), Lagrange's "
                     f"equations {_s(pr['derive_s'])} s, gearsym codegen (lower + C + CasADi) "
                     f"{_s(pr['gearsym_codegen_s'])} s, plain codegen (lower + cse + ccode) "
                     f"{_s(pr['sympy_codegen_s'])} s")
    for key, why in r.skipped.items():
        if key in PARTS:
            lines.append(f"- {key}: {why}")
    fi = r.flags
    if fi and fi.get("sets"):
        lines += ["", "#### Compiler flags (generated gear4.c, compiled here)", "",
                  f"All sets add `{fi.get('base_flags', '')} -fPIC -shared`. Single: "
                  "gear4_rk4 ns/step; ensemble: gear4_rk4_ensemble, 256 members, 1 thread, "
                  "ns per member-step; medians over interleaved rounds.", "",
                  "| set | flags | single ns/step | ensemble ns/member-step | ensemble == "
                  "single bitwise | compile s |", "|---|---|---:|---:|---|---:|"]
        for name, e in fi["sets"].items():
            if "error" in e:
                lines.append(f"| {name} | `{e['flags']}` | failed: {e['error']} | | | |")
                continue
            sn, en = e.get("single_ns", {}), e.get("ensemble_ns", {})
            lines.append(f"| {name} | `{e['flags']}` | {_ns(sn.get('median', math.nan))} "
                         f"({_ns(sn.get('min', math.nan))}–{_ns(sn.get('max', math.nan))}) | "
                         f"{_ns(en.get('median', math.nan))} ({_ns(en.get('min', math.nan))}–"
                         f"{_ns(en.get('max', math.nan))}) | "
                         f"{'yes' if e['ensemble_equals_single'] else 'no'} | "
                         f"{e['compile_s']:.2f} |")
        if "fastest_single" in fi:
            lines += ["", f"Fastest single trajectory: **{fi['fastest_single']}**; fastest "
                      f"ensemble: **{fi['fastest_ensemble']}**. Among the sets that keep every "
                      "ensemble member bit-identical to its single run (issue 4): single "
                      f"**{fi['fastest_single_exact']}**, ensemble "
                      f"**{fi['fastest_ensemble_exact']}**. The runtime compiles with "
                      f"`{fi['runtime_default']}`."]
    return "\n".join(lines) + "\n"
