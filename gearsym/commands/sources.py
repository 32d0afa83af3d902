"""Command-line options of the model inputs: measured series, IEC wind, controllers.

``--input NAME=FILE[:COLUMN]`` (repeatable; ``--interp zoh|linear|cubic``), ``--wind
eog|ecd|kaimal`` with its IEC parameters (aerodynamic turbine only: ``--option turbine=aero``),
``--controller kw2|pi|pi+damper`` with its parameters from the ``[controller]`` table of the
``--params`` file and ``--controller-set NAME=VALUE``, ``--control-interval H``.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ..errors import InputError

__all__ = ["add_source_arguments", "resolve_sources"]


def add_source_arguments(parser: argparse.ArgumentParser, controllers: bool = True,
                         title: str = "model inputs (replace the built-in T_t, T_m or "
                                      "v_wind)") -> None:
    """Add the options of the model inputs to a verb's parser (``controllers``: also the
    ``--controller`` options)."""
    g = parser.add_argument_group(title)
    g.add_argument("--input", action="append", default=[], metavar="NAME=FILE[:COLUMN]",
                   help="drive input NAME (T_t, T_m, v_wind) by a CSV, NPZ or OpenFAST .out "
                        "series (COLUMN defaults to NAME; .out: the channel name); repeatable")
    g.add_argument("--interp", choices=["zoh", "linear", "cubic"], default="linear",
                   help="interpolation of the --input series (default linear)")
    g.add_argument("--wind", choices=["eog", "ecd", "kaimal"], default=None,
                   help="IEC 61400-1 wind for v_wind (needs --option turbine=aero)")
    g.add_argument("--v-hub", type=float, default=None, help="hub wind speed [m/s]")
    g.add_argument("--turbine-class", default="I", help="IEC turbine class I, II, III, S")
    g.add_argument("--turbulence", default="A", help="IEC turbulence category A, B, C, S")
    g.add_argument("--rotor-diameter", type=float, default=None, help="rotor diameter [m]")
    g.add_argument("--hub-height", type=float, default=None, help="hub height [m]")
    g.add_argument("--gust-start", type=float, default=0.0, help="gust start time [s]")
    g.add_argument("--seed", type=int, default=0, help="seed of the Kaimal turbulence")
    if not controllers:
        return
    g.add_argument("--controller", choices=["kw2", "pi", "pi+damper"], default=None,
                   help="generator-torque controller driving T_m (parameters: the "
                        "[controller] table of the --params file and --controller-set)")
    g.add_argument("--controller-set", action="append", default=[], metavar="NAME=VALUE",
                   help="set one controller parameter (repeatable)")
    g.add_argument("--control-interval", type=float, default=None, metavar="H",
                   help="controller sampling interval [s] (default: its dt)")


def _controller(args: argparse.Namespace) -> Any:
    import tomllib

    from ..inputs.controllers import make_controller
    from ..params import parse_value

    spec: dict[str, Any] = {}
    path = Path(str(getattr(args, "params", "") or ""))
    if path.suffix == ".toml" and path.is_file():
        try:
            doc = tomllib.loads(path.read_text())
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
            raise InputError(f"{path}: not valid TOML ({' '.join(str(err).split())})") from None
        table = doc.get("controller")
        if isinstance(table, dict):
            spec.update(table)
    for item in args.controller_set:
        k, sep, v = item.partition("=")
        if not sep or not k.strip():
            raise InputError(f"bad --controller-set {item!r}: use NAME=VALUE")
        k, v = k.strip(), v.strip()
        if k == "anti_windup":
            spec[k] = v
            continue
        try:
            spec[k] = parse_value(v)
        except ValueError:
            raise InputError(f"bad --controller-set {item!r}: {v!r} is not a number") from None
    spec["type"] = args.controller
    if args.control_interval is not None and "dt" not in spec:
        spec["dt"] = args.control_interval
    return make_controller(spec)


def _wind(args: argparse.Namespace, t0: float, t_end: float, dt: float,
          gust_definition: bool = False) -> Any:
    from ..inputs import wind

    missing = [o for o, v in (("--v-hub", args.v_hub), ("--rotor-diameter", args.rotor_diameter),
                              ("--hub-height", args.hub_height)) if v is None]
    if missing:
        raise InputError(f"--wind {args.wind} needs {', '.join(missing)}")
    site = wind.iec_site(args.turbine_class, args.turbulence, z_hub=args.hub_height,
                         diameter=args.rotor_diameter)
    if args.wind == "kaimal":
        return wind.kaimal_wind(args.v_hub, site, t0, t_end, min(dt * 10, 0.05), args.seed)
    gust = (wind.eog if args.wind == "eog" else wind.ecd)(args.v_hub, site, args.gust_start)
    return gust if gust_definition else gust.table(t0, t_end)


def resolve_sources(args: argparse.Namespace, model: Any, t0: float, t_end: float,
                    dt: float, gust_definition: bool = False
                    ) -> tuple[dict[str, Any] | None, Any]:
    """``(inputs, controller)`` for :func:`gearsym.simulate` from the parsed options
    (``model``: anything with ``name`` and ``input_names``); ``gust_definition``: an EOG or
    ECD as its :class:`~gearsym.inputs.wind.Gust` rather than its table."""
    from ..inputs.files import load_input, parse_input_spec

    inputs: dict[str, Any] = {}
    for text in args.input:
        spec = parse_input_spec(text)
        if spec.name not in model.input_names:
            raise InputError(f"--input {text}: {spec.name!r} is not an input of {model.name} "
                             f"({', '.join(model.input_names)})")
        if spec.name in inputs:
            raise InputError(f"--input {spec.name} given twice")
        tab = load_input(spec, args.interp)
        inputs[spec.name] = tab.renamed(f"{spec.path}:{spec.column}")
    if args.wind is not None:
        if "v_wind" not in model.input_names:
            raise InputError("--wind drives v_wind, an input of the aerodynamic turbine only: "
                             "add --option turbine=aero")
        if "v_wind" in inputs:
            raise InputError("v_wind is given both by --input and by --wind")
        w = _wind(args, t0, t_end, dt, gust_definition)
        inputs["v_wind"] = w.renamed(f"IEC {args.wind}") if hasattr(w, "renamed") else w
    if not hasattr(args, "controller"):
        return inputs or None, None
    controller = _controller(args) if args.controller else None
    if controller is None and (args.controller_set or args.control_interval is not None):
        raise InputError("--controller-set and --control-interval need --controller")
    return inputs or None, controller
