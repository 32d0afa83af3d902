"""``gearsym ocp``: optimal generator torque through a gust, verified on the exact model."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from . import add_model_options, emit_json, parse_switches, resolve_params, to_jsonable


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


def problem_from_args(args: argparse.Namespace):  # noqa: ANN201 - Problem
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
    return Problem.create(args.model, resolve_params(args), horizon=args.horizon,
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
    if args.plot:
        sol.plot(args.plot)
    if args.out:
        Path(args.out).write_text(json.dumps(to_jsonable(sol.to_dict()), indent=1) + "\n")
    if args.json:
        emit_json(sol.to_dict())
    else:
        print(sol.summary())
    return 0 if sol.success else 1
