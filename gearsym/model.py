"""Load a generated model: the C backend (compiled, cached) or the CasADi backend.

>>> import gearsym
>>> model = gearsym.load_model("gear4")             # doctest: +SKIP
>>> model.state_names[:2], model.nx                  # doctest: +SKIP
(('theta1', 'theta2'), 8)

The names and orders come from ``generated/manifest.json``. ``$GEARSYM_BACKEND`` (``c`` or
``casadi``) forces a backend; by default the C backend is used and, when no working C compiler
exists, the runtime says so once on stderr and falls back to CasADi.

A model option set that is not shipped in ``generated/`` (e.g. ``{"turbine": "aero"}``) is
derived on demand into the cache (this imports SymPy and takes a few seconds, once).
"""

from __future__ import annotations

import ctypes
import functools
import json
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from . import _manifest
from .errors import BuildError, ModelError, ParameterError

_DP = ctypes.POINTER(ctypes.c_double)
_LP = ctypes.POINTER(ctypes.c_int64)
_OPTION_KEYS = ("mesh_damping", "backlash", "generator", "turbine")
_DEFAULT_OPTIONS = {"mesh_damping": "gated", "backlash": "exact", "generator": "time",
                    "turbine": "constant"}
_warned_fallback = False


def _ptr(a: np.ndarray) -> Any:
    return a.ctypes.data_as(_DP)


class Model:
    """A generated model with NumPy in and out.

    Attributes
    ----------
    name, variant : str
        artifact name (``gear4``, ``gear4_smooth``, …) and variant (``gear4``).
    options : dict
        model options it was generated with.
    state_names, param_names, output_names, coordinates : tuple of str
        in ABI order.
    switches : tuple of dict
        printed errors of ``gear4-paper`` that can be switched off (1 = as printed).
    backend : str
        ``"c"`` or ``"casadi"``.
    """

    def __init__(self, entry: dict[str, Any], directory: Path, backend: str,
                 name: str) -> None:
        self.info = entry
        self.name = name
        self.variant: str = entry["variant"]
        self.options: dict[str, str] = dict(entry["options"])
        self.prefix: str = entry["prefix"]
        self.state_names: tuple[str, ...] = tuple(entry["states"])
        self.param_names: tuple[str, ...] = tuple(entry["params"])
        self.output_names: tuple[str, ...] = tuple(entry["outputs"])
        self.coordinates: tuple[str, ...] = tuple(entry["coordinates"])
        self.switches: tuple[dict, ...] = tuple(entry.get("switches", ()))
        self.nx: int = int(entry["nx"])
        self.np: int = int(entry["np"])
        self.directory = directory
        self.backend = backend
        self._lib: ctypes.CDLL | None = None
        self._ca: dict | None = None
        if backend == "c":
            self._lib = _load_c(self)
        else:
            self._ca = self.casadi_functions()

    def __repr__(self) -> str:
        return f"<Model {self.name} ({self.backend}), {self.nx} states, {self.np} parameters>"

    # ------------------------------------------------------------------ parameters
    @property
    def switch_names(self) -> tuple[str, ...]:
        return tuple(s["name"] for s in self.switches)

    @property
    def physical_param_names(self) -> tuple[str, ...]:
        sw = set(self.switch_names)
        return tuple(n for n in self.param_names if n not in sw)

    def pack(self, params: Mapping[str, float] | np.ndarray,
             switches: Mapping[str, float] | None = None) -> np.ndarray:
        """The parameter vector ``p`` in ABI order.

        ``params`` is a mapping (e.g. :func:`gearsym.load_params`) holding at least the
        model's physical parameters, or an already packed array. ``switches`` sets the
        printed-error switches of ``gear4-paper`` (default 1 = as printed); an unknown switch
        name is an error.
        """
        if isinstance(params, np.ndarray):
            p = np.ascontiguousarray(params, dtype=float)
            if p.shape != (self.np,):
                raise ParameterError(f"{self.name}: parameter vector has shape {p.shape}, "
                                     f"expected ({self.np},)")
            return p
        sw = {s["name"]: float(s["default"]) for s in self.switches}
        if switches:
            unknown = sorted(set(switches) - set(sw))
            if unknown:
                raise ModelError(f"{self.name}: unknown switch(es) {', '.join(unknown)} "
                                 f"(known: {', '.join(sw) or 'none'})")
            sw.update({k: float(v) for k, v in switches.items()})
        missing = [n for n in self.physical_param_names if n not in params]
        if missing:
            raise ParameterError(f"{self.name} needs parameter(s) {', '.join(missing)} "
                                 "that the parameter set does not give")
        vals = [float(params[n]) if n not in sw else sw[n] for n in self.param_names]
        return np.array(vals, dtype=float)

    def _x(self, x: Any) -> np.ndarray:
        a = np.ascontiguousarray(x, dtype=float)
        if a.shape != (self.nx,):
            raise ModelError(f"{self.name}: state vector has shape {a.shape}, "
                             f"expected ({self.nx},)")
        return a

    # ------------------------------------------------------------------ evaluation
    def rhs(self, t: float, x: Any, p: Any) -> np.ndarray:
        """dx/dt at (t, x) for parameters p (mapping or packed array)."""
        x = self._x(x)
        p = self.pack(p)
        if self._lib is not None:
            out = np.empty(self.nx)
            self._lib_rhs(ctypes.c_double(t), _ptr(x), _ptr(p), _ptr(out))
            return out
        return np.asarray(self._ca["rhs"](t, x, p), dtype=float).ravel()

    def jac(self, t: float, x: Any, p: Any) -> np.ndarray:
        """The Jacobian d(dx/dt)/dx, shape (nx, nx)."""
        x = self._x(x)
        p = self.pack(p)
        if self._lib is not None:
            out = np.empty((self.nx, self.nx))
            self._lib_jac(ctypes.c_double(t), _ptr(x), _ptr(p), _ptr(out))
            return out
        return np.asarray(self._ca["jac_x"](t, x, p), dtype=float).reshape(self.nx, self.nx)

    def out(self, t: float, x: Any, p: Any) -> np.ndarray:
        """Derived outputs (see ``output_names``) at (t, x)."""
        x = self._x(x)
        p = self.pack(p)
        if self._lib is not None:
            y = np.empty(len(self.output_names))
            self._lib_out(ctypes.c_double(t), _ptr(x), _ptr(p), _ptr(y))
            return y
        return np.asarray(self._ca["out"](t, x, p), dtype=float).ravel()

    def outputs(self, t: np.ndarray, x: np.ndarray, p: Any) -> dict[str, np.ndarray]:
        """Outputs along a trajectory: name → array over the rows of ``x``."""
        t = np.asarray(t, dtype=float)
        x = np.ascontiguousarray(x, dtype=float)
        p = self.pack(p)
        ny = len(self.output_names)
        if self._lib is not None:
            if x.shape != (len(t), self.nx):
                raise ModelError(f"{self.name}: outputs need x of shape ({len(t)}, {self.nx}), "
                                 f"got {x.shape}")
            t = np.ascontiguousarray(t)
            y = np.empty((len(t), ny))
            self.cfunc("out_n")(len(t), _ptr(t), _ptr(x), _ptr(p), _ptr(y))
        else:
            f = self._ca["out"].map(len(t))
            y = np.asarray(f(t[None, :], x.T, np.repeat(p[:, None], len(t), 1))).T
        return {n: y[:, i].copy() for i, n in enumerate(self.output_names)}

    def jac_p(self, t: float, x: Any, p: Any) -> np.ndarray:
        """Parameter sensitivities d(dx/dt)/dp, shape (nx, np) (CasADi, any backend)."""
        f = self.casadi_functions()["jac_p"]
        return np.asarray(f(t, self._x(x), self.pack(p)), dtype=float).reshape(self.nx, self.np)

    # ------------------------------------------------------------------ raw access
    @property
    def lib(self) -> ctypes.CDLL:
        """The loaded C library (C backend only)."""
        if self._lib is None:
            raise ModelError(f"{self.name} is loaded with the CasADi backend (no C library)")
        return self._lib

    def cfunc(self, suffix: str) -> Any:
        """The C function ``<prefix>_<suffix>`` of the library."""
        return getattr(self.lib, f"{self.prefix}_{suffix}")

    def casadi_functions(self) -> dict:
        """The CasADi functions ``rhs``, ``jac_x``, ``jac_p``, ``out`` (loaded lazily)."""
        if self._ca is None:
            self._ca = _load_casadi(self.directory / f"{self.prefix}.casadi")
        return self._ca

    @property
    def c_source(self) -> Path:
        return self.directory / f"{self.prefix}.c"


def _declare(lib: ctypes.CDLL, prefix: str) -> None:
    d, L = ctypes.c_double, ctypes.c_int64
    sig = {
        "rhs": (None, [d, _DP, _DP, _DP]), "jac": (None, [d, _DP, _DP, _DP]),
        "out": (None, [d, _DP, _DP, _DP]), "out_n": (None, [L, _DP, _DP, _DP, _DP]),
        "mesh_u_n": (None, [L, d, d, _DP, _DP, _DP]),
        "rk4_step": (None, [d, d, _DP, _DP]),
        "rk4": (L, [d, d, L, L, _DP, _DP, _DP]),
        "rk4_events": (L, [d, d, L, L, _DP, _DP, _DP, _LP]),
        "rk4_ensemble": (L, [L, d, d, L, L, _DP, _DP, _DP, _LP, L]),
        "rk4_monodromy": (L, [d, d, L, _DP, _DP, _DP]),
        "prepare": (None, [_DP, _DP]), "phasors": (None, [d, _DP, _DP]),
        "excite": (None, [d, _DP, _DP, _DP]),
        "rhs_prepared": (None, [_DP, _DP, _DP, _DP]),
        "jac_prepared": (None, [_DP, _DP, _DP, _DP]),
        "out_prepared": (None, [_DP, _DP, _DP, _DP]),
        "mesh_index": (L, []), "abi_version": (L, []),
    }
    for suffix, (res, args) in sig.items():
        f = getattr(lib, f"{prefix}_{suffix}")
        f.restype = res
        f.argtypes = args


def _load_c(model: Model) -> ctypes.CDLL:
    from . import build

    src = model.directory / f"{model.prefix}.c"
    for attempt in (0, 1):
        lib_path = build.build(src, force=attempt == 1)
        try:
            lib = ctypes.CDLL(str(lib_path))
            _declare(lib, model.prefix)
        except (OSError, AttributeError) as err:
            if attempt == 1:
                raise BuildError(f"cannot load {lib_path}: {err}") from err
            continue  # foreign or broken library in the cache: rebuild once
        break
    model._lib_rhs = lib[f"{model.prefix}_rhs"]
    model._lib_jac = lib[f"{model.prefix}_jac"]
    model._lib_out = lib[f"{model.prefix}_out"]
    return lib


@functools.lru_cache(maxsize=32)
def _load_casadi(path: Path) -> dict:
    import casadi as ca

    if not path.is_file():
        raise ModelError(f"CasADi artifact missing: {path}")
    d = ca.FileDeserializer(str(path))
    out = {}
    while True:
        try:
            f = d.unpack()
        except RuntimeError:
            break
        out[f.name()] = f
        if len(out) == 4:
            break
    return out


def _resolve(name: str, options: Mapping[str, str] | None) -> tuple[str, dict, Path]:
    man = _manifest.manifest()
    variants = man["variants"]
    base = _manifest.generated_dir()
    opts = dict(_DEFAULT_OPTIONS)
    if name in variants and not options:
        return name, variants[name], base
    variant = name
    if name in variants:
        variant = variants[name]["variant"]
        opts.update(variants[name]["options"])
    known_variants = sorted({v["variant"] for v in variants.values()})
    if variant not in known_variants:
        raise ModelError(f"unknown model {name!r} (known: {', '.join(known_variants)})")
    if options:
        bad = sorted(set(options) - set(_OPTION_KEYS))
        if bad:
            raise ModelError(f"unknown model option(s) {', '.join(bad)} "
                             f"(known: {', '.join(_OPTION_KEYS)})")
        opts.update(options)
    for key, entry in variants.items():
        if entry["variant"] == variant and entry["options"] == opts:
            return key, entry, base
    return _derive_on_demand(variant, opts)


def _derive_on_demand(variant: str, opts: dict) -> tuple[str, dict, Path]:
    """Generate a non-shipped option set into the cache (imports SymPy; once per option set)."""
    from . import build

    try:
        from .derivation import derive as dv
        from .derivation.physics import Options
    except ImportError as err:  # pragma: no cover - the derivation is part of the package
        raise ModelError(f"cannot derive {variant} with {opts}: {err}") from err
    try:
        Options(**opts)
    except ValueError as err:
        raise ModelError(str(err)) from err
    src_hash = _manifest.manifest().get("sources_sha256", "x")[:16]
    tag = "_".join(f"{k}-{opts[k]}" for k in _OPTION_KEYS)
    d = build.cache_dir() / "derived" / src_hash / f"{variant}__{tag}"
    entry_path = d / "entry.json"
    if not entry_path.is_file():
        print(f"gearsym: deriving {variant} with {opts} (once; cached in {d})", file=sys.stderr)
        name, entry, files = dv._model_job((variant, opts))
        d.mkdir(parents=True, exist_ok=True)
        for fname, content in files.items():  # atomic: a concurrent reader never sees half
            tmp = d / f".{fname}.{os.getpid()}"
            tmp.write_bytes(content)
            os.replace(tmp, d / fname)
        tmp = entry_path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(json.dumps({"name": name, "entry": entry}))
        os.replace(tmp, entry_path)
    data = json.loads(entry_path.read_text())
    return data["name"], data["entry"], d


def _backend_choice(backend: str | None) -> str:
    b = backend or os.environ.get("GEARSYM_BACKEND") or "auto"
    if b not in ("auto", "c", "casadi"):
        raise ModelError(f"unknown backend {b!r} (use 'c' or 'casadi')")
    return b


def load_model(name: str = "gear4", backend: str | None = None,
               options: Mapping[str, str] | None = None) -> Model:
    """Load a generated model.

    Parameters
    ----------
    name
        ``gear6``, ``gear4``, ``gear4-paper`` (or a shipped artifact name such as
        ``gear4_smooth``).
    backend
        ``"c"``, ``"casadi"`` or None (``$GEARSYM_BACKEND``, else C with CasADi fallback).
    options
        model options, e.g. ``{"backlash": "smooth"}``; non-shipped sets are derived on demand.

    Returns
    -------
    Model
    """
    global _warned_fallback
    from . import build

    key, entry, directory = _resolve(name, options)
    choice = _backend_choice(backend)
    if choice == "casadi":
        return Model(entry, directory, "casadi", key)
    try:
        return Model(entry, directory, "c", key)
    except build.CompilerUnavailable as err:
        if choice == "c":
            raise
        if not _warned_fallback:
            print(f"gearsym: warning: {err}; using the CasADi backend instead (slower)",
                  file=sys.stderr)
            _warned_fallback = True
        return Model(entry, directory, "casadi", key)
