"""``gearsym reproduce --out DIR``: the paper's studies on four models, judged, with a report."""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="reproduce-out", metavar="DIR",
                        help="output directory (default: reproduce-out)")
    parser.add_argument("--t-end", type=float, default=1000.0,
                        help="length of every simulated study [s] (default 1000)")
    parser.add_argument("--dt", type=float, default=0.01,
                        help="RK4 step [s] (default 0.01, the paper's; gear6 and gear4-torsional run at "
                        "dt/5, at most 0.002 s, for their ~50 Hz mesh mode)")
    parser.add_argument("--discard", type=float, default=500.0,
                        help="start-up left out of every spectrum and verdict [s] (default 500)")
    parser.add_argument("--json", action="store_true",
                        help="print the verdicts and measurements as JSON on stdout")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar on stderr")


def run(args: argparse.Namespace) -> int:
    from ..reproduce import Settings, reproduce
    from . import emit_json

    res = reproduce(args.out, Settings(t_end=args.t_end, dt=args.dt, discard=args.discard),
                    progress=not args.no_progress)
    if args.json:
        emit_json(res.to_dict())
        return 0
    print(f"wrote {res.report} and {len(res.figures)} figures in {res.wall_time_s:.1f} s")
    for c in res.conclusions:
        print(f"  {c.key:20s} " + ", ".join(f"{v}: {x}" for v, x in c.verdicts.items()))
    return 0
