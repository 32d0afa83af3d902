"""Assemble, compile and zip an FMI 2.0 FMU of a gearsym model.

The archive::

    modelDescription.xml
    sources/            <prefix>.c, <prefix>.h (the generated model), fmi2.c and gs_model.h
                        (the wrapper: FMI API, model side),
                        gearsym_fmu_model.h (sizes, start values, GUID), the FMI 2.0 headers
                        and their licence
    binaries/<platform>/<prefix>.so   (linux64; darwin64 .dylib)
    documentation/licenses/fmi2-headers.txt

The binary is compiled from exactly the shipped sources with the C compiler gearsym uses
(``$CC``, else ``cc``), portable flags (no ``-march=native``: an FMU travels) and no implicit FP
contraction, like the runtime: the generated C's explicit fused multiply-adds are then one
instruction where the CPU has FMA (the loops are compiled with and without, see the
generated prelude) and libm's exact fma elsewhere, the same bits as the runtime either way.
"""

from __future__ import annotations

import hashlib
import os
import platform
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .. import _manifest, build
from ..errors import BuildError, InputError, ModelError
from .description import REPLACED_BY_INPUT, Layout, model_description

__all__ = ["build_fmu", "input_replacements", "internal_step", "KINDS"]

#: FMU kinds: Model Exchange, Co-Simulation
KINDS = ("me", "cs")
_HERE = Path(__file__).resolve().parent
_FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: the default experiment's communication step of an FMU with rk4_step = 0 (modelDescription)
DEFAULT_EXPERIMENT_STEP = 1e-3
#: -O3: at -O2 gcc 12 vectorises next to nothing and unrolls less (measured on gear4's RK4 loop
#: in this build, AMD Zen 5: 1.8x slower than -O3, the loop with input sources 2x)
#: -DGEARSYM_NO_ENSEMBLES: the model's ensemble kernels, which no FMU calls, are not compiled
#: (the portable build compiles each loop once per x86-64 level; grc750's generated C with
#: these flags: 97 s with them, 87 s without, measured on a quiet machine)
_CFLAGS = ("-std=c99", "-O3", "-ffp-contract=off", "-fno-math-errno", "-fno-trapping-math",
           "-DGEARSYM_NO_ENSEMBLES", "-fPIC", "-shared")


def _platform() -> tuple[str, str]:
    system, bits = platform.system(), 64 if platform.architecture()[0] == "64bit" else 32
    if system == "Linux" and bits == 64:
        return "linux64", ".so"
    if system == "Darwin" and bits == 64:
        return "darwin64", ".dylib"
    raise BuildError(f"gearsym builds FMU binaries on 64-bit Linux and macOS, not on "
                     f"{system} ({bits} bit)")


def _model_inputs(model: Any) -> list[str]:
    names = [str(w["name"]) for w in model.info.get("inputs", [])]
    if not names:
        raise ModelError(f"{model.name}: the generated C has no model inputs (manifest entry "
                         f"without 'inputs'); re-derive with a gearsym that generates them")
    known = input_replacements(model)
    unknown = [w for w in names if w not in known]
    if unknown:
        raise ModelError(f"{model.name}: no FMU mapping for input(s) {', '.join(unknown)}")
    return names


#: the quantities of a drivetrain description that define its kinematics (fixed in an FMU):
#: the last key of a parameter's place in the description (``meshes.stage1.teeth[0]``)
_KINEMATIC_KEYS = ("inertia", "mass", "teeth", "module", "pressure_angle", "helix_angle",
                   "base_radii", "ratio", "radius", "angles", "phase")


def _where_key(row: dict[str, Any]) -> str:
    import re

    return re.sub(r"\[\d+\]$", "", str(row.get("where", "")).rsplit(".", 1)[-1])


def _fixed(model: Any) -> frozenset[str] | None:
    """The parameters of a drivetrain description's model that cannot change during a run:
    its kinematics (inertias, masses, tooth counts, modules, angles, ratios, radii) and the
    frequencies of its time signals (a new frequency would jump their phase); None for the
    paper's models (:data:`~gearsym.fmu.description.FIXED_PARAMS`)."""
    if model.drivetrain is None:
        return None
    return frozenset(r["name"] for r in model.parameter_table or ()
                     if _where_key(r) in _KINEMATIC_KEYS or _where_key(r).endswith("frequency"))


def _replaced(model: Any) -> tuple[tuple[str, str, tuple[str, ...]], ...] | None:
    """Per input of a drivetrain description's model, ``(input, start parameter, the
    parameters of the built-in signal it replaces)``: ``T_t`` the turbine source's mean, gust
    amplitude and frequency, ``T_m`` the generator source's mean, ripple amplitude and
    frequency, ``v_wind`` the aerodynamic table's or the rotor performance surface's wind
    speed, ``pitch`` the surface's pitch; None for the paper's models."""
    if model.drivetrain is None:
        return None
    sources = dict(model.drivetrain["data"].get("sources", {}) or {})
    rows = list(model.parameter_table or ())

    def of(kind: str, keys: tuple[str, ...]) -> list[str]:
        names = [n for n, d in sources.items() if isinstance(d, dict) and d.get("kind") == kind]
        out = []
        for src in names:
            for key in keys:
                out += [r["name"] for r in rows if r.get("where") == f"sources.{src}.{key}"]
        return out

    out = []
    for w in _raw_inputs(model):
        if w == "T_t":
            names = of("turbine", ("mean", "gust_amplitude", "gust_frequency"))
        elif w == "T_m":
            names = of("generator", ("mean", "ripple_amplitude", "ripple_frequency"))
        elif w == "v_wind":   # the aerodynamic table's or the performance surface's
            names = of("turbine", ("aero.wind_speed", "surface.wind_speed"))
        elif w == "pitch":    # the surface's pitch (the actuator's command when it has one)
            names = of("turbine", ("surface.pitch",))
        else:
            continue
        if names:
            out.append((w, names[0], tuple(names)))
    return tuple(out)


def input_replacements(model: Any) -> dict[str, tuple[str, tuple[str, ...]]]:
    """Per model input, ``(the parameter that gives its start value, the parameters of the
    built-in signal it replaces)``: :data:`~gearsym.fmu.description.REPLACED_BY_INPUT` for
    the paper's models, the turbine's and the generator's source parameters of a drivetrain
    description's.

    Parameters
    ----------
    model
        The model.
    """
    if model.drivetrain is None:
        return dict(REPLACED_BY_INPUT)
    return {w: (start, inactive) for w, start, inactive in _replaced(model) or ()}


def _raw_inputs(model: Any) -> list[str]:
    return [str(w["name"]) for w in model.info.get("inputs", [])]


def _c_array(values: Sequence[float] | Sequence[int], ctype: str, name: str) -> str:
    items = ", ".join(repr(float(v)) if ctype == "double" else str(int(v)) for v in values)
    return f"static const {ctype} {name}[{len(values)}] = {{{items}}};\n"


def _config_header(model: Any, layout: Layout, p: Sequence[float], guid: str,
                   kinds: Sequence[str], step: float, events: bool) -> str:
    P, pre = model.prefix.upper(), model.prefix
    y = list(model.output_names)
    meshes = list(model.meshes)
    nm_alloc = max(len(meshes), 1)
    y_u = [y.index(m["u"]) for m in meshes] or [0]
    y_u_dot = [y.index(m["u_dot"]) for m in meshes] or [0]
    p_sigma = [model.param_names.index(m["sigma"]) for m in meshes] or [0]
    return (
        "/* gearsym_fmu_model.h — written by `gearsym fmu`: binds fmi2.c to the model. */\n"
        f"#ifndef GEARSYM_FMU_MODEL_H\n#define GEARSYM_FMU_MODEL_H\n#include \"{pre}.h\"\n"
        f"#define GS_NX {P}_NX\n#define GS_NP {P}_NP\n#define GS_NW {P}_NW\n"
        f"#define GS_NY {P}_NY\n#define GS_RHS_IN {pre}_rhs_in\n#define GS_OUT_IN {pre}_out_in\n"
        f"#define GS_INPUTS_BUILTIN {pre}_inputs_builtin\n"
        f"#define GS_RK4_IN {pre}_rk4_in\n#define GS_RK4_EVENTS_IN {pre}_rk4_events_in\n"
        f"#define GS_NSRC {P}_NSRC\n"
        f"#define GS_SRC_CONST {P}_SRC_CONST\n"
        f"#define GS_NM {len(meshes)}  /* meshes with a dead zone */\n"
        f"#define GS_NM_ALLOC {nm_alloc}\n"
        + _c_array(y_u, "int", "gs_y_u") + _c_array(y_u_dot, "int", "gs_y_u_dot")
        + _c_array(p_sigma, "int", "gs_p_sigma")
        + f"#define GS_GUID \"{guid}\"\n"
        f"#define GS_HAS_ME {int('me' in kinds)}\n#define GS_HAS_CS {int('cs' in kinds)}\n"
        + _c_array(p, "double", "gs_p_start")
        + _c_array(layout.access(), "int", "gs_p_access")
        + f"static const double gs_h_default = {float(step)!r};\n"
        + f"static const int gs_events_default = {int(bool(events))};\n#endif\n"
    )


def _compile(src: Path, files: Sequence[str], lib: Path) -> None:
    cc = build.compiler()
    cmd = [*cc, *_CFLAGS, f"-I{src}", *(str(src / f) for f in files if f.endswith(".c")),
           "-o", str(lib), "-lm"]
    try:
        # no time limit (as the runtime's own build): a large model on a slow or loaded machine
        # takes minutes, and Ctrl-C stops the compiler
        r = subprocess.run(cmd, capture_output=True, text=True)
    except (OSError, subprocess.SubprocessError) as err:
        raise build.CompilerUnavailable(f"C compiler {cc[0]!r} does not run: {err}") from None
    if r.returncode != 0:
        raise BuildError(f"compiling the FMU failed: {' '.join(cmd)}\n{r.stderr.strip()}")


def internal_step(model: Any, params: Any, step: float | None = None, *,
                  stop_time: float = 10.0) -> float:
    """The Co-Simulation step of an FMU: ``step`` checked, or (None) the step the model's
    fastest mode needs (as :func:`gearsym.simulate` chooses it).

    Parameters
    ----------
    model, params
        The model and its parameter set (the start values of the FMU).
    step
        The internal RK4 step [s]; 0: one RK4 step per communication step (the default
        experiment then steps by :data:`DEFAULT_EXPERIMENT_STEP`, which is checked).
    stop_time
        The stop time of the default experiment [s]: a whole number of steps.

    Returns
    -------
    float
        The step (``step`` itself when it is given).

    Raises
    ------
    InputError
        A step that is not finite and >= 0, beyond RK4's stability limit for the model's
        fastest mode, or one that does not divide ``stop_time`` (the FMU's default
        experiment would fail at its last step); a stop time that is not finite and > 0.
    """
    import math

    import numpy as np

    from ..rk4_steps import RK4_STABLE_RADIUS, run_step
    from ..stepsize import check_step, fastest_rates

    if isinstance(stop_time, bool) or not isinstance(stop_time, int | float) or not (
            math.isfinite(stop_time) and stop_time > 0):
        raise InputError(f"stop_time={stop_time!r}: the stop time must be a finite number > 0 s")
    p = model.pack(params)[None, :]
    x = np.zeros((1, model.nx))
    lam = float(fastest_rates(model, p, x)[0])
    if step is None:
        return run_step(lam, float(stop_time))
    if isinstance(step, bool) or not isinstance(step, int | float) or not (
            math.isfinite(step) and step >= 0):
        raise InputError(f"step={step!r}: the internal step must be a finite number >= 0 s")
    h = float(step) if step > 0 else DEFAULT_EXPERIMENT_STEP
    check_step(model, p, x, 0.0, h, float(stop_time))
    n = round(stop_time / h)
    if n < 1 or abs(n * h - stop_time) > 1e-9 * stop_time:
        good = run_step(min(lam, RK4_STABLE_RADIUS / h), float(stop_time))
        raise InputError(f"step={h:g} s does not divide the default experiment's stop time "
                         f"{stop_time:g} s ({stop_time / h:.6g} steps): its last "
                         f"communication step would not be a whole number of RK4 steps; give "
                         f"a step that divides it (e.g. {good:g} s) or another "
                         f"stop_time={n * h if n >= 1 else h:g}")
    return float(step)


def build_fmu(model: Any, params: Any, out: str | os.PathLike[str], *,
              kinds: Sequence[str] = KINDS, step: float | None = None,
              stop_time: float = 10.0, events: bool = False) -> Path:
    """Write an FMI 2.0 FMU (Model Exchange and/or Co-Simulation) of ``model``.

    Parameters
    ----------
    model
        a :class:`~gearsym.model.Model` (its options and printed-error switches are built
        in).
    params
        the parameter set whose values become the start values (anything
        :meth:`~gearsym.model.Model.pack` takes; a :class:`~gearsym.params.Params` keeps its
        provenance in the variable descriptions).
    out
        the ``.fmu`` file (written atomically).
    kinds
        ``("me", "cs")``, ``("me",)`` or ``("cs",)``.
    step
        the default internal RK4 step of Co-Simulation [s] (the ``rk4_step`` parameter;
        0: one RK4 step per communication step; None: the step of the model's fastest mode;
        checked by :func:`internal_step`).
    stop_time
        the stop time of the default experiment [s].
    events
        the start value of the Co-Simulation parameter ``rk4_events``: the steps of the
        generated event RK4 ``<v>_rk4_events_in`` (one-sided right-hand sides, each step that
        leaves its side split at the crossings of ±σ) instead of plain RK4's.

    Returns
    -------
    Path
        ``out``.
    """
    from .. import __version__, units

    kinds = tuple(dict.fromkeys(kinds))
    if not kinds or any(k not in KINDS for k in kinds):
        raise InputError(f"FMU kinds must be among {', '.join(KINDS)}, got {kinds!r}")
    step = internal_step(model, params, step, stop_time=stop_time)
    if model.backend.name != "c" and not (model.directory / f"{model.prefix}.c").is_file():
        raise ModelError(f"{model.name}: no generated C source")
    out = Path(out)
    if out.suffix.lower() != ".fmu":
        raise InputError(f"{out}: an FMU file name ends in .fmu")
    plat, ext = _platform()
    ps = model.as_params(params) if not hasattr(params, "shape") else None
    p = [float(v) for v in model.pack(params)]
    layout = Layout(tuple(model.state_names), tuple(model.param_names),
                    tuple(_model_inputs(model)), tuple(model.output_names),
                    tuple(model.switch_names), tuple(model.mesh_names), _replaced(model),
                    _fixed(model))
    values = dict(zip(model.param_names, p, strict=True))
    provenance = dict(ps.provenance) if ps is not None else {}
    table = model.parameter_table if model.parameter_table is not None else \
        _manifest.parameter_table()
    info = {e["name"]: str(e.get("description", "")) for e in table}
    names = [*layout.states, *layout.params, *layout.inputs, *layout.outputs]
    unit_of = {n: units.unit(n) for n in names}
    for n in layout.params:
        if n == "beta" or n not in info:
            continue
        info[n] = info[n].rsplit(" [", 1)[0] if info[n].endswith("]") else info[n]

    model_files = [f"{model.prefix}.c", f"{model.prefix}.h"]
    files = [*model_files, "fmi2.c", "gs_model.h", "gearsym_fmu_model.h", *_FMI2_HEADERS]
    h = hashlib.sha256()
    for f in model_files:
        h.update((model.directory / f).read_bytes())
    h.update((_HERE / "fmi2.c").read_bytes() + (_HERE / "gs_model.h").read_bytes())
    h.update(repr((p, layout, kinds, step, bool(events))).encode())
    guid = "{" + str(uuid.UUID(bytes=h.digest()[:16])) + "}"
    xml = model_description(
        layout=layout, model_identifier=model.prefix, guid=guid, model_name=model.variant,
        description=f"gearsym {model.ref.label()}: {model.info.get('description', '')}",
        version=__version__, kinds=kinds, param_values=values, provenance=provenance,
        param_info=info, units=unit_of, source_files=[f for f in files if f.endswith(".c")],
        step=step, stop_time=stop_time, events=events)

    with tempfile.TemporaryDirectory(prefix="gearsym-fmu-") as tmp:
        root = Path(tmp)
        src = root / "sources"
        src.mkdir()
        for f in model_files:
            shutil.copyfile(model.directory / f, src / f)
        for f in ("fmi2.c", "gs_model.h"):
            shutil.copyfile(_HERE / f, src / f)
        for f in _FMI2_HEADERS:
            shutil.copyfile(_HERE / "fmi2" / f, src / f)
        (src / "gearsym_fmu_model.h").write_text(
            _config_header(model, layout, p, guid, kinds, step, events))
        lic = root / "documentation" / "licenses"
        lic.mkdir(parents=True)
        shutil.copyfile(_HERE / "fmi2" / "LICENSE.txt", lic / "fmi2-headers.txt")
        bindir = root / "binaries" / plat
        bindir.mkdir(parents=True)
        _compile(src, files, bindir / f"{model.prefix}{ext}")
        (root / "modelDescription.xml").write_text(xml, encoding="utf-8")
        fd, tmpzip = tempfile.mkstemp(prefix=f".{out.name}.", dir=out.parent or ".")
        os.close(fd)
        try:
            with zipfile.ZipFile(tmpzip, "w", zipfile.ZIP_DEFLATED) as z:
                for path in sorted(root.rglob("*")):
                    if path.is_file():
                        z.write(path, path.relative_to(root).as_posix())
            os.replace(tmpzip, out)
        except BaseException:
            Path(tmpzip).unlink(missing_ok=True)
            raise
    return out
