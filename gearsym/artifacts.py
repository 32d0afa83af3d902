"""Which generated artifacts a model name and option set stand for.

A shipped option set is an entry of ``generated/manifest.json``; any other set is derived on
demand into the cache (this imports SymPy and takes a few seconds, once per option set and
derivation version) and gets a manifest entry of its own there. The option keys, their allowed
values and their defaults come from the manifest's ``options`` table.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from . import _manifest
from .errors import ModelError

__all__ = ["resolve", "known_variants"]


def known_variants() -> list[str]:
    """The variant names (``gear6``, ``gear4``, ``gear4-paper``, …)."""
    return sorted({v["variant"] for v in _manifest.manifest()["variants"].values()})


def _check_options(options: Mapping[str, str]) -> None:
    schema = _manifest.option_schema()
    problems = []
    for key, value in options.items():
        if key not in schema:
            problems.append(f"unknown model option {key!r} (known: {', '.join(schema)})")
        elif value not in schema[key]["values"]:
            problems.append(f"model option {key}={value!r} is not one of "
                            f"{', '.join(map(repr, schema[key]['values']))}")
    if problems:
        raise ModelError("; ".join(problems))


def resolve(name: str, options: Mapping[str, str] | None = None
            ) -> tuple[str, dict[str, Any], Path]:
    """``(artifact name, manifest entry, directory)`` of a model name and option set.

    Parameters
    ----------
    name
        a variant (``gear4``) or a shipped artifact name (``gear4_smooth``).
    options
        option values that differ from the name's (e.g. ``{"turbine": "aero"}``).
    """
    if not isinstance(name, str):
        raise ModelError(f"a model name must be a string, got {type(name).__name__}")
    variants = _manifest.manifest()["variants"]
    base = _manifest.generated_dir()
    if name in variants and not options:
        return name, variants[name], base
    opts = _manifest.default_options()
    variant = name
    if name in variants:
        variant = variants[name]["variant"]
        opts.update(variants[name]["options"])
    if variant not in known_variants():
        raise ModelError(f"unknown model {name!r} (known: {', '.join(known_variants())})")
    if options:
        _check_options(options)
        opts.update(options)
    for key, entry in variants.items():
        if entry["variant"] == variant and entry["options"] == opts:
            return key, entry, base
    return _derive_on_demand(variant, opts)


def _derive_on_demand(variant: str, opts: dict[str, str]) -> tuple[str, dict[str, Any], Path]:
    """Generate a non-shipped option set into the cache (imports SymPy; once per option set)."""
    from . import build

    try:
        from .derivation import derive as dv
    except ImportError as err:  # pragma: no cover - the derivation is part of the package
        raise ModelError(f"cannot derive {variant} with {opts}: {err}") from err
    src_hash = _manifest.manifest().get("sources_sha256", "x")[:16]
    tag = "_".join(f"{k}-{opts[k]}" for k in sorted(opts))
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
