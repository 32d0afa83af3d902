"""``gearsym bifurcation``: Poincaré samples of a signal against a swept parameter."""

from __future__ import annotations

import argparse
import sys

from . import add_model_options, emit_json, resolve_model, resolve_params


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_model_options(parser)
    g = parser.add_argument_group("sweep")
    g.add_argument("--sweep", required=True, metavar="NAME=START:STOP:N[:log]",
                   help="the swept parameter, N values (linear, or logarithmic with :log)")
    g.add_argument("--signal", default="theta4_dot",
                   help="the signal sampled on the section (default theta4_dot)")
    g.add_argument("--period", type=float, default=None, metavar="T",
                   help="section period [s] (default: the common period of the excitations)")
    g.add_argument("--settle", type=float, default=100.0,
                   help="settling time at each value before sampling [s] (default 100)")
    g.add_argument("--sections", type=int, default=50,
                   help="section samples per value (default 50)")
    g.add_argument("--dt", type=float, default=1e-3, help="RK4 step [s] (default 1e-3)")
    g.add_argument("--both-directions", action="store_true",
                   help="sweep up and back down, the state continued (hysteresis shows)")
    g.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.add_argument("--plot", metavar="FILE.png", help="plot the diagram")


def _parse(text: str) -> tuple:
    from ..errors import InputError
    from ..params import parse_value

    name, eq, rest = text.partition("=")
    parts = rest.split(":")
    if not eq or not name.strip() or len(parts) not in (3, 4) or \
            (len(parts) == 4 and parts[3] != "log"):
        raise InputError(f"bad --sweep {text!r}: expected NAME=START:STOP:N or "
                         "NAME=START:STOP:N:log")
    try:
        a, b, n = parse_value(parts[0]), parse_value(parts[1]), int(parts[2])
    except ValueError as err:
        raise InputError(f"bad --sweep {text!r}: {err}") from None
    return (name.strip(), a, b, n, "log") if len(parts) == 4 else (name.strip(), a, b, n)


def run(args: argparse.Namespace) -> int:
    from ..nonlinear import bifurcation

    params = resolve_params(args)
    model = resolve_model(args)
    res = bifurcation(model, params, _parse(args.sweep), signal=args.signal,
                      period=args.period, settle=args.settle, n_sections=args.sections,
                      dt=args.dt, both_directions=args.both_directions,
                      progress=not args.no_progress)
    if args.plot:
        res.plot(args.plot)
        print(f"plotted {args.plot}", file=sys.stderr)
    if args.json:
        emit_json(res)
        return 0
    print(f"{res.model}: {res.signal} on the section every {res.period:.6g} s against "
          f"{res.parameter}")
    for v, d, s in zip(res.values, res.direction, res.samples, strict=True):
        spread = f"{s.min():.6g} … {s.max():.6g}" if len(s) else "diverged"
        print(f"  {res.parameter} = {v:<12.6g} {d:8s} {spread}")
    return 0
