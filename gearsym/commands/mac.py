"""``gearsym mac``: modal assurance criterion between the modes of two models or parameter sets.

``gearsym mac --model gear4 --model-b gear4-paper``, ``--params table1 --params-b table2``,
``--model gear4 --model-b gear6`` (compared on the common coordinates: the torsional part).
Every ``-b`` option defaults to its unsuffixed counterpart.
"""

from __future__ import annotations

import argparse
import sys

from . import add_model_options, emit_json
from .linearize import add_linear_options, load


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``gearsym mac``."""
    add_model_options(parser)
    add_linear_options(parser)
    g = parser.add_argument_group("second mode set (default: as the first)")
    g.add_argument("--model-b", default=None, metavar="NAME", help="model of set b")
    g.add_argument("--params-b", default=None, metavar="NAME|FILE", help="parameters of set b")
    g.add_argument("--set-b", action="append", default=None, dest="set_b",
                   metavar="NAME=VALUE", help="override a parameter of set b (repeatable)")
    add_linear_options(parser, suffix="-b")
    parser.add_argument("--plot", metavar="FILE.png", help="plot the MAC matrix")


def run(args: argparse.Namespace) -> int:
    from ..linear import compare_modes, modes

    model_a, params_a = load(args)
    b = argparse.Namespace(**vars(args))
    b.model = args.model_b or args.model
    b.params = args.params_b or args.params
    b.set = args.set if args.set_b is None else args.set_b
    b.switch = args.switch_b or (args.switch if b.model == args.model else [])
    model_b, params_b = load(b)
    ma = modes(model_a, params_a)
    mb = modes(model_b, params_b)
    cmp = compare_modes(ma, mb, label_a=f"{model_a.ref} / {params_a.name}",
                        label_b=f"{model_b.ref} / {params_b.name}")
    if args.plot:
        cmp.plot(args.plot)
        print(f"plotted {args.plot}", file=sys.stderr)
    if args.json:
        emit_json({"comparison": cmp, "modes_a": ma, "modes_b": mb})
        return 0
    print(cmp.table())
    return 0
