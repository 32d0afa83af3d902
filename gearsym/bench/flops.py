"""Operation counts of the right-hand sides, flops per RK4 step and the scalar arithmetic limit."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from .config import NX

#: flops of the RK4 combination per step: 3 stage states (x + a k: 2 flops) and the update
#: (x + h/6 (k1 + 2 k2 + 2 k3 + k4): 7 flops), per state
RK4_COMBINATION_FLOPS = (3 * 2 + 7) * NX
#: the fused multiply-adds among them in gearsym's runtime (the stage states one each, the
#: update three: MADD(x, h6, MADD(MADD(k1, 2, k2), 2, k3) + k4)), per state
RK4_COMBINATION_FMAS = (3 + 3) * NX
#: assumed scalar double-precision throughput: two FP ports (FMA-capable) per core, one scalar
#: add, multiply or fused multiply-add each per cycle; the compiler contracts nothing
#: (-ffp-contract=off), so only gearsym's explicit fma() (MADD in its C) fuses two flops into
#: one instruction
SCALAR_FLOPS_PER_CYCLE = 2

ARITH = ("ADD", "SUB", "MUL", "DIV", "NEG", "POW")
TRANSCENDENTAL = ("SIN", "COS", "TAN", "EXP", "LOG", "SQRT")
_CASADI_ARITH = ("ADD", "SUB", "MUL", "DIV", "NEG", "SQ", "TWICE", "INV", "POW", "CONSTPOW")


def sympy_op_counts(exprs: Sequence[Any]) -> dict[str, int]:
    """``sympy.count_ops(..., visual=True)`` of ``exprs`` as a dict kind → count."""
    import sympy as sp

    visual = sp.count_ops(list(exprs), visual=True)
    if visual == 0:
        return {}
    return {str(k): int(v) for k, v in visual.as_coefficients_dict().items()}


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


def _fmas(lines: Sequence[str]) -> int:
    """Fused multiply-adds (``MADD(``) in printed C statements."""
    return sum(ln.count("MADD(") for ln in lines)


def gearsym_op_counts(lo: Any) -> dict[str, Any]:
    """gearsym's per-step work, counted on the lowered levels it prints (``lower(spec)``): the
    backlash arguments, the shared backlash terms (the mesh force), the right-hand side with
    inputs and the built-in inputs it is fed with; and the fused multiply-adds of those
    statements as the generator prints them (each one instruction for two of the flops)."""
    import sympy as sp

    from ..derivation.cgen.printer import cse_block, mapping, printer, state_body

    state_exprs = ([e for _, e in lo.intermediates] + [e for _, e in lo.shared]
                   + list(lo.rhs_in) + list(lo.builtin))
    reps, red = sp.cse(state_exprs)
    ops_state = sympy_op_counts([e for _, e in reps] + list(red))
    used: set = set()
    for e in state_exprs:
        used |= e.free_symbols
    exc = [e for s, e in lo.excitation if s in used]
    reps, red = sp.cse(exc)
    ops_exc = sympy_op_counts([e for _, e in reps] + list(red))
    rhs = state_body(lo, [(f"OUT({i})", e) for i, e in enumerate(lo.rhs_in)], "w")
    win = state_body(lo, [(f"OUT({i})", e) for i, e in enumerate(lo.builtin)], "wb")
    names = mapping(lo)
    excite = cse_block([(names[s], e) for s, e in lo.excitation if s in used], printer(lo), "z")
    return {"ops_gearsym_state_rhs": ops_state, "ops_gearsym_excitation": ops_exc,
            "fma_gearsym_state_rhs": _fmas(rhs + win), "fma_gearsym_excitation": _fmas(excite),
            "n_excitation_used": len(exc), "n_excitation": len(lo.excitation),
            "n_phasor_pairs": len(lo.phasors), "n_prepared": len(lo.prepared)}


def _split_ops(ops: Mapping[str, int], arith: Sequence[str]) -> dict[str, int]:
    a = sum(v for k, v in ops.items() if k in arith)
    tr = sum(v for k, v in ops.items() if k in TRANSCENDENTAL)
    other = sum(v for k, v in ops.items() if k not in arith and k not in TRANSCENDENTAL)
    return {"arith": a, "transcendental": tr, "other": other}


def flop_analysis(probe: Mapping[str, Any], casadi_ops: Mapping[str, int] | None,
                  clock_ghz: float, measured_ghz: float = math.nan) -> dict[str, Any]:
    """Flops of each RHS and per RK4 step, and the scalar arithmetic limit on this CPU.

    The limit is ``FP instructions per step / SCALAR_FLOPS_PER_CYCLE / clock`` (the flops,
    less one per fused multiply-add: only gearsym's code has them), at the clock of
    /proc/cpuinfo (``limit_ns``) and at the clock measured by
    :func:`~gearsym.bench.clock.measure_clock_ghz` (``limit_ns_measured``); transcendental
    calls, comparisons, selects, loads and stores are not in it (it is a floor, not a
    prediction).
    """
    out: dict[str, Any] = {"flops_per_cycle": SCALAR_FLOPS_PER_CYCLE, "clock_ghz": clock_ghz,
                           "measured_clock_ghz": measured_ghz,
                           "rk4_combination_flops": RK4_COMBINATION_FLOPS}

    def limits(flops_step: float, fmas_step: int = 0) -> dict[str, float]:
        cyc = (flops_step - fmas_step) / SCALAR_FLOPS_PER_CYCLE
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
    rot_fma = 2 * int(probe.get("n_phasor_pairs", 0))  # s cos + c sin, c cos - s sin
    # per step: 4 state-level RHS, the excitations at t + h/2 and t + h (those at t are the
    # previous step's t + h), two phasor rotations, the RK4 combination
    step = 4 * st["arith"] + 2 * ex["arith"] + 2 * rot + RK4_COMBINATION_FLOPS
    fmas = (4 * int(probe.get("fma_gearsym_state_rhs", 0))
            + 2 * int(probe.get("fma_gearsym_excitation", 0)) + 2 * rot_fma
            + RK4_COMBINATION_FMAS)
    lim = limits(step, fmas)
    out["gearsym"] = {"rhs": st, "ops": probe.get("ops_gearsym_state_rhs", {}),
                      "excitation": ex, "rotation_flops": rot, "per_step_arith": step,
                      "per_step_fma": fmas,
                      "per_step_transcendental": 0, **lim,
                      "limit_ns_ensemble_avx512": lim["limit_ns"] / 8,
                      "limit_ns_ensemble_avx512_measured": lim["limit_ns_measured"] / 8}
    return out


def contender_flops(key: str, flops: Mapping[str, Any]) -> dict[str, Any] | None:
    """The flop entry a contender's row shows (None for the hand-written ones)."""
    if key == "casadi-py":
        return flops.get("casadi-c")  # the same SX function, interpreted
    if key in ("python", "numpy", "numba", "scipy-rk45", "scipy-dop853"):
        return None  # hand-written: the CasADi row's formulas, parameter terms hoisted
    return flops.get(key) or (flops["gearsym"] if key.startswith("gearsym") else None)
