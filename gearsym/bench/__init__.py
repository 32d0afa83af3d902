"""Benchmark harness: gearsym against the tools a user of this field would otherwise pick.

Every contender integrates the same model (``gear4``, Lagrange's equations with the no-slip
constraint), with the same parameters (``table1``), from rest, with the same classic
fixed-step RK4 (``dt = 0.01``). gearsym's own contenders (``gearsym``: ``gear4_rk4``, one
trajectory, one C call; ``gearsym-ens1``, ``gearsym-ens2``: ``gear4_rk4_ensemble`` of 256
members on 1 and 2 threads, cost per member-step) are defined here; the others (hand-written
pure-Python, NumPy and numba right-hand sides, SymPy and CasADi C, CasADi interpreted, SciPy)
and the project's targets live in the source checkout's ``benchmarks/`` directory
(:mod:`~gearsym.bench.checkout`). Each contender is checked to agree with gearsym's C RK4 (to
``RK4_RTOL``, or, for SciPy's adaptive methods, with a tight DOP853 reference to
``ADAPTIVE_RTOL``) before it is timed.

Timing: the contenders are interleaved in rounds (the order rotates every round), each sample
is one call lasting about :attr:`Settings.target_s`, and the report gives the median, minimum
and maximum over the rounds in ns per RK4 step, and ratios to gearsym's single trajectory.
Set-up costs (derivation, code generation, compilation, JIT) are measured separately, the
derivation in a fresh subprocess. The machine is shared: nothing here asserts a time.

Modules: ``config`` (the work, tolerances, :class:`Settings`), ``contender`` (a contender,
gearsym's own), ``checkout`` (the ``benchmarks/`` directory), ``agreement``, ``timing``
(calibration, interleaved rounds), ``flags`` (compiler-flag sweep), ``setup_timing``
(derivation, code generation, CLI), ``flops`` (operation counts, scalar limit), ``clock``
(effective clock, ``clock.c``), ``machine``, ``targets``, ``report`` (JSON and markdown),
``native`` (compiling, ctypes), ``run`` (a whole run).

Run it as ``gearsym bench [--quick] [--json] [--out FILE.md]``; :func:`run_bench` is the
Python entry point and returns a :class:`BenchReport`.
"""

from __future__ import annotations

from .agreement import Agreement, check_agreement, reference_trajectories, trajectory_error
from .checkout import CheckoutMissing
from .config import (
    ADAPTIVE_RTOL,
    ALL_CONTENDERS,
    DT,
    ENSEMBLE_MEMBERS,
    MODEL,
    NX,
    OWN_CONTENDERS,
    PARAMS,
    PARTS,
    RK4_RTOL,
    Settings,
)
from .contender import BuildContext, Contender, ContenderUnavailable, gearsym_contenders
from .report import BenchReport, ContenderResult
from .run import run_bench
from .targets import Target

__all__ = ["ADAPTIVE_RTOL", "ALL_CONTENDERS", "OWN_CONTENDERS", "Agreement", "BenchReport", "BuildContext",
           "CheckoutMissing", "Contender", "ContenderResult", "ContenderUnavailable", "DT",
           "ENSEMBLE_MEMBERS", "MODEL", "NX", "PARAMS", "PARTS", "RK4_RTOL", "Settings", "Target",
           "check_agreement", "gearsym_contenders", "reference_trajectories", "run_bench",
           "trajectory_error"]
