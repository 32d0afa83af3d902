"""``gearsym modes``: natural frequencies, damping ratios and mode shapes."""

from __future__ import annotations

import argparse
import sys

from . import add_model_options, emit_json
from .linearize import add_linear_options, load


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``gearsym modes``."""
    add_model_options(parser)
    add_linear_options(parser)
    parser.add_argument("--plot", metavar="FILE.png", help="plot the mode shapes")


def run(args: argparse.Namespace) -> int:
    from ..linear import modes

    model, params = load(args)
    md = modes(model, params)
    if args.plot:
        md.plot(args.plot)
        print(f"plotted {args.plot}", file=sys.stderr)
    if args.json:
        emit_json(md)
        return 0
    print(md.operating_point.summary())
    print(md.table())
    return 0
