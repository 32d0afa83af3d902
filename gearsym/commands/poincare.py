"""``gearsym poincare``: a stroboscopic Poincaré section of a simulated run, classified."""

from __future__ import annotations

import argparse
import sys

from . import add_model_options, emit_json, resolve_model, resolve_params


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_model_options(parser)
    g = parser.add_argument_group("run and section")
    g.add_argument("--t-end", type=float, default=1000.0, help="end time [s] (default 1000)")
    g.add_argument("--dt", type=float, default=1e-3, help="RK4 step [s] (default 1e-3)")
    g.add_argument("--discard", type=float, default=500.0,
                   help="transient left out of the section [s] (default 500)")
    g.add_argument("--period", type=float, default=None, metavar="T",
                   help="section period [s] (default: the common period of the excitations)")
    g.add_argument("--signals", default=None, metavar="A,B,...",
                   help="signals of the section (default: the rates)")
    g.add_argument("--x0", default=None, metavar="VALUES|NAME=V,...",
                   help="initial state (default: rest)")
    parser.add_argument("--plot", metavar="FILE.png",
                        help="plot the section of the first two signals")


def run(args: argparse.Namespace) -> int:
    from ..errors import InputError
    from ..nonlinear import (
        classify_response,
        excitation_period,
        model_section,
        plot_poincare,
        zero_one_test,
    )
    from ..simulation import simulate
    from .simulate import parse_x0

    params = resolve_params(args)
    model = resolve_model(args)
    T = args.period if args.period is not None else excitation_period(model, params)
    if not T > 0:
        raise InputError(f"--period must be positive, got {T!r}")
    every = max(1, round(T / args.dt / 8))
    r = simulate(model, params, t_end=args.t_end, dt=args.dt, every=every,
                 x0=parse_x0(args.x0), force=args.force)
    names = args.signals.split(",") if args.signals else None
    sec = model_section(r, T, names, discard=args.discard)
    try:
        cls = classify_response(sec)
    except InputError:  # no recurrence: the 0-1 test on the section as the second opinion
        try:
            k = zero_one_test(sec.points[:, 0])
        except InputError as err:
            raise InputError(f"the section ({len(sec.points)} points) does not recur and is "
                             f"too short for the 0-1 test ({err}): run longer") from None
        cls = classify_response(sec, zero_one=k)
    if args.plot:
        ax = plot_poincare(sec)
        from ..fileio import save_figure

        save_figure(ax.figure, args.plot, dpi=120, bbox_inches="tight")
        print(f"plotted {args.plot}", file=sys.stderr)
    if args.json:
        emit_json({"period": T, "section": sec, "classification": cls,
                   "model": model.ref.to_dict()})
        return 0
    print(f"{model.ref}: section every {T:.6g} s after {args.discard:g} s: "
          f"{len(sec.points)} points, {sec.n_distinct()} distinct; response: {cls.label}"
          + (f" (period {cls.period_multiple} T)" if cls.period_multiple else ""))
    return 0
