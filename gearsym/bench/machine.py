"""The machine a run measured: CPU, clock, vector extensions, cores, compiler, versions, load."""

from __future__ import annotations

import datetime as _dt
import math
import os
import platform
import subprocess
from pathlib import Path
from typing import Any

from ..errors import BuildError


def machine_info() -> dict[str, Any]:
    """CPU model, clock and vector extensions (/proc/cpuinfo), cores, compiler, versions."""
    info: dict[str, Any] = {"date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC"),
                            "platform": platform.platform(), "python": platform.python_version()}
    model, mhz, flags = platform.processor() or "unknown", math.nan, set()
    try:
        text = Path("/proc/cpuinfo").read_text()
        for line in text.splitlines():
            key, _, val = line.partition(":")
            key = key.strip()
            if key == "model name" and model in ("unknown", platform.processor()):
                model = val.strip()
            elif key == "cpu MHz" and math.isnan(mhz):
                mhz = float(val)
            elif key == "flags" and not flags:
                flags = set(val.split())
    except OSError:
        pass
    info["cpu"] = model
    info["cpu_mhz"] = mhz
    info["simd"] = [f for f in ("sse4_2", "avx", "avx2", "fma", "avx512f") if f in flags]
    try:
        info["cores"] = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        info["cores"] = os.cpu_count()
    from .. import build

    try:
        r = subprocess.run([*build.compiler(), "--version"], capture_output=True, text=True)
        info["compiler"] = r.stdout.splitlines()[0] if r.stdout else "unknown"
    except OSError:
        info["compiler"] = "none"
    versions = {}
    for mod in ("numpy", "scipy", "sympy", "casadi", "numba"):
        try:
            from importlib.metadata import version

            versions[mod] = version(mod)
        except Exception:  # noqa: BLE001 - absent or broken: reported as such
            versions[mod] = "absent"
    info["versions"] = versions
    try:
        info["runtime_flags"] = " ".join(build.flags(build.compiler()))
    except BuildError as err:
        info["runtime_flags"] = f"unavailable ({err})"
    info["loadavg_start"] = loadavg()
    return info


def loadavg() -> float:
    """The one-minute load average (NaN where not available)."""
    try:
        return os.getloadavg()[0]
    except OSError:  # pragma: no cover - not available
        return math.nan
