"""``gearsym ocp``: optimal generator torque through a gust, verified on the exact model."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import (
    add_model_options,
    emit_json,
    parse_options,
    parse_switches,
    resolve_params,
    to_jsonable,
)
from .sources import add_source_arguments, resolve_sources


def add_problem_options(parser: argparse.ArgumentParser, horizon: float,
                        intervals: bool = True) -> None:
    """The problem options shared by ``ocp`` and ``mpc`` (``mpc`` has no ``--intervals``:
    its horizon is a whole number of control intervals)."""
    add_model_options(parser, default_model="gear6")
    g = parser.add_argument_group("problem")
    g.add_argument("--horizon", type=float, default=horizon, metavar="T",
                   help=f"prediction horizon [s] (default: {horizon:g})")
    if intervals:
        g.add_argument("--intervals", type=int, default=None, metavar="N",
                       help="control intervals over the horizon (default: horizon / 0.05 s)")
    g.add_argument("--substeps", type=int, default=25, metavar="K",
                   help="RK4 steps per control interval (prediction and exact replay; "
                        "default: 25)")
    g.add_argument("--transcription", choices=["shooting", "collocation"], default="shooting",
                   help="direct multiple shooting (RK4) or Radau collocation (default: shooting)")
    g.add_argument("--degree", type=int, default=3,
                   help="collocation: Radau degree (default: 3)")
    g.add_argument("--elements", type=int, default=5,
                   help="collocation: finite elements per control interval (default: 5)")
    g.add_argument("--T-max", type=float, default=None, dest="T_max", metavar="NM",
                   help="upper torque bound [N m] (default: 3 x T_m0)")
    g.add_argument("--rate-max", type=float, default=200.0, metavar="NM_PER_S",
                   help="torque rate limit [N m/s] (default: 200; 0: none)")
    g.add_argument("--weight", action="append", default=[], metavar="TERM=W",
                   help="objective weight of speed, mesh, effort or rate (repeatable)")
    g.add_argument("--rattle-free", action="store_true",
                   help="path constraint u >= sigma + margin: no drive-side tooth separation")
    g.add_argument("--margin", type=float, default=0.0, metavar="M",
                   help="contact margin of --rattle-free [m] (default: 0)")
    g.add_argument("--compiled", action="store_true",
                   help="compile the NLP's functions to C (cached; slow the first time)")
    g.add_argument("--plot", metavar="FILE.png", help="write a figure")
    g.add_argument("--out", metavar="FILE.json", help="write the problem and result as JSON")
    add_source_arguments(parser, controllers=False,
                         title="disturbance (the first input T_t or v_wind; default: the "
                               "parameter set's built-in gust)")


def disturbance_from_args(args: argparse.Namespace, t_end: float, dt: float):  # noqa: ANN201
    """The disturbance source of ``--input``/``--wind`` (parsed as ``gearsym simulate``
    does; an EOG/ECD kept as its definition), or ``"builtin"``."""
    from types import SimpleNamespace

    from ..errors import InputError
    from ..inputs.files import parse_input_spec
    from ..ocp.dynamics import INPUT_NAMES

    options = parse_options(args.option) or {}
    names = INPUT_NAMES.get(options.get("turbine", "constant"), INPUT_NAMES["constant"])
    model = SimpleNamespace(name=args.model, input_names=names)
    if any(parse_input_spec(text).name == "T_m" for text in args.input):
        raise InputError("T_m is the control of the problem, not a disturbance: give "
                         f"--input {names[0]}=FILE")
    inputs, _ = resolve_sources(args, model, 0.0, t_end, dt, gust_definition=True)
    inputs = inputs or {}
    return inputs.get(names[0], "builtin")


def problem_from_args(args: argparse.Namespace, t_end: float | None = None
                      ):  # noqa: ANN201 - Problem
    """The problem of the parsed options; ``t_end``: the end of a closed-loop run (the
    disturbance then covers ``t_end + horizon``)."""
    from ..errors import InputError
    from ..ocp import Problem

    use_backend(args)
    weights = {}
    for item in args.weight:
        k, sep, v = item.partition("=")
        try:
            weights[k.strip()] = float(v)
        except ValueError:
            raise InputError(f"bad --weight {item!r}: use TERM=NUMBER") from None
        if not sep:
            raise InputError(f"bad --weight {item!r}: use TERM=NUMBER")
    intervals = args.intervals or max(1, round(args.horizon / 0.05))
    span = args.horizon + (t_end or 0.0)
    dist = disturbance_from_args(args, span, args.horizon / intervals / args.substeps)
    return Problem.create(args.model, resolve_params(args), horizon=args.horizon,
                          options=parse_options(args.option) or {}, disturbance=dist,
                          intervals=intervals, substeps=args.substeps,
                          transcription=args.transcription, degree=args.degree,
                          elements=args.elements, T_max=args.T_max,
                          rate_max=args.rate_max or None, weights=weights,
                          rattle_free=args.rattle_free, margin=args.margin,
                          switches=parse_switches(args.switch))


def use_backend(args: argparse.Namespace) -> None:
    """``--backend`` for the models the OCP layer loads (through ``$GEARSYM_BACKEND``)."""
    import os

    if getattr(args, "backend", None):
        os.environ["GEARSYM_BACKEND"] = args.backend


def check_paths(args: argparse.Namespace) -> None:
    from ..errors import InputError

    for opt, ext in (("plot", ".png"), ("out", ".json")):
        v = getattr(args, opt, None)
        if v and not v.lower().endswith(ext):
            raise InputError(f"--{opt} {v}: give a file name ending in {ext}")
        if v and not Path(v).resolve().parent.is_dir():
            raise InputError(f"--{opt} {v}: the folder does not exist")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_problem_options(parser, horizon=2.0)
    parser.add_argument("--compare", action="store_true",
                        help="also run constant torque, k w^2 and the PI law on the exact "
                             "model under the same disturbance: objective and figures beside "
                             "the optimum's replay")
    parser.add_argument("--problem", metavar="FILE.json",
                        help="re-solve a saved problem (--out/--json of an earlier run); the "
                             "model and problem options are then taken from the file")


def run(args: argparse.Namespace) -> int:
    from ..ocp import Problem

    check_paths(args)
    use_backend(args)
    pr = Problem.load(args.problem) if args.problem else problem_from_args(args)
    from ..ocp.solver import OCPSolver, verify_solution

    stages = ("build the NLP", "solve (IPOPT)", "replay on the exact model")

    def bar(k: int) -> None:
        done = "#" * (10 * k)
        sys.stderr.write(f"\rocp [{done:<30}] {k}/3 {stages[min(k, 2)]:<28}")
        sys.stderr.write("\n" if k == 3 else "")
        sys.stderr.flush()

    bar(0)
    solver = OCPSolver(pr, compiled=args.compiled)
    bar(1)
    sol = solver.solve(verify=False)
    bar(2)
    sol.verification = verify_solution(solver.ctx, sol)
    bar(3)
    result = sol.to_dict()
    table = comparison(solver.ctx, sol) if args.compare else None
    if table is not None:
        result["comparison"] = table
    if args.plot:
        sol.plot(args.plot)
    if args.out:
        Path(args.out).write_text(json.dumps(to_jsonable(result), indent=1) + "\n")
    if args.json:
        emit_json(result)
    else:
        print(sol.summary())
        if table is not None:
            print(format_comparison(table))
    return 0 if sol.success else 1


#: the closed-loop figures of the comparison table
FIGURES = ("separations", "mesh_force_rms", "speed_rms", "effort_rms", "mean_power_W")


def comparison(ctx, sol) -> dict:  # noqa: ANN001
    """The optimum's replay beside constant torque and the reference laws on the exact model
    (name -> objective, its terms and the closed-loop figures)."""
    from ..ocp.mpc import reference_runs

    pr = ctx.problem
    rep = sol.verification.replay
    out = {"optimum": {"cost": rep.cost, "cost_terms": dict(rep.cost_terms),
                       "metrics": rep.metrics(ctx.omega_op, ctx.F_op, ctx.Tm_op)}}
    for name, r in reference_runs(pr, ctx=ctx).items():
        out[name] = {"cost": r.trajectory.cost, "cost_terms": dict(r.trajectory.cost_terms),
                     "metrics": dict(r.metrics), "controller": r.stats.get("controller")}
    return out


def format_comparison(table: dict) -> str:
    """The comparison as a text table."""
    cols = ["cost", "speed", "mesh", "effort", "rate", *FIGURES]
    lines = ["on the exact model:", f"{'':<9}" + "".join(f"{c:>15}" for c in cols)]
    for name, r in table.items():
        vals = [r["cost"], *(r["cost_terms"][k] for k in ("speed", "mesh", "effort", "rate")),
                *(r["metrics"][k] for k in FIGURES)]
        lines.append(f"{name:<9}" + "".join(f"{v:>15.6g}" for v in vals))
    return "\n".join(lines)
