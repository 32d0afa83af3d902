"""The compile cache and the backend choice of ``load_model``.

What the cache promises (gearsym/build.py): a private directory (mode 0700); one library per
content hash; builds renamed into place atomically (concurrent builds cannot corrupt it); a
truncated or foreign library is detected and rebuilt. Without a compiler the runtime says so
once and falls back to CasADi, unless the C backend is forced.

Most tests run in fresh interpreters (``run_python``): a library that ctypes has loaded stays
loaded in its process, and the fallback warning is printed once per process.
"""

from __future__ import annotations

import json
import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import gearsym
from gearsym import build
from gearsym.build import CompilerUnavailable
from gearsym.errors import ModelError

# rhs of gear4 and gear6 at a fixed (t, x) and Table 1, printed as JSON by the child processes
PROBE = """
import json, sys, numpy as np, gearsym
p = gearsym.load_params("table1")
res = {}
for name in sys.argv[1:] or ["gear4"]:
    m = gearsym.load_model(name)
    x = np.linspace(-1e-3, 2e-3, m.nx)
    res[name] = {"backend": m.backend.name, "rhs": m.rhs(0.37, x, p).tolist()}
print(json.dumps(res))
"""


def expected_rhs(load_c, table1, name: str) -> list[float]:
    m = load_c(name)
    return m.rhs(0.37, np.linspace(-1e-3, 2e-3, m.nx), table1).tolist()


def probe(run_python, cache: Path, *names: str, **env: str | None) -> tuple[dict, str]:
    code = PROBE.replace("sys.argv[1:]", repr(list(names)))
    r = run_python(code, env={"GEARSYM_CACHE": str(cache), **env})
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), r.stderr


def libraries(cache: Path, stem: str) -> list[Path]:
    return sorted(cache.glob(f"{stem}-*.so"))


def sha256(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


# ---------------------------------------------------------------------------------------------
# corrupted libraries are rebuilt
# ---------------------------------------------------------------------------------------------
def test_truncated_library_is_rebuilt(run_python, tmp_path, load_c, table1):
    cache = tmp_path / "cache"
    res, _ = probe(run_python, cache)
    (lib,) = libraries(cache, "gear4")
    good = lib.read_bytes()
    lib.write_bytes(good[: len(good) // 2])  # truncated (the sidecar still holds the old hash)
    res, _ = probe(run_python, cache)
    assert res["gear4"]["backend"] == "c"
    assert res["gear4"]["rhs"] == expected_rhs(load_c, table1, "gear4")
    assert libraries(cache, "gear4") == [lib]
    assert len(lib.read_bytes()) == len(good)
    assert lib.with_suffix(".sha256").read_text().strip() == sha256(lib)


def test_foreign_library_with_matching_sidecar_is_rebuilt(run_python, tmp_path, load_c,
                                                          table1):
    """A file that is not a loadable library, even with a consistent sidecar, is rebuilt."""
    cache = tmp_path / "cache"
    probe(run_python, cache)
    (lib,) = libraries(cache, "gear4")
    lib.write_bytes(b"\x7fELF this is not a shared library" * 10)
    lib.with_suffix(".sha256").write_text(sha256(lib) + "\n")
    res, _ = probe(run_python, cache)
    assert res["gear4"] == {"backend": "c", "rhs": expected_rhs(load_c, table1, "gear4")}
    assert lib.with_suffix(".sha256").read_text().strip() == sha256(lib)


def test_missing_sidecar_is_rebuilt(run_python, tmp_path, load_c, table1):
    cache = tmp_path / "cache"
    probe(run_python, cache)
    (lib,) = libraries(cache, "gear4")
    lib.with_suffix(".sha256").unlink()
    res, _ = probe(run_python, cache)
    assert res["gear4"]["rhs"] == expected_rhs(load_c, table1, "gear4")
    assert lib.with_suffix(".sha256").read_text().strip() == sha256(lib)


# ---------------------------------------------------------------------------------------------
# concurrent builds
# ---------------------------------------------------------------------------------------------
def test_concurrent_builds_into_an_empty_cache(tmp_path, load_c, table1):
    """Three processes build gear4 at the same moment into the same empty cache: all succeed,
    with the right numbers, and the cache holds one valid library and no temporary files."""
    cache = tmp_path / "cache"
    start = time.time() + 1.5  # every child waits for this instant, then builds
    code = ("import time, sys\n"
            f"time.sleep(max(0.0, {start!r} - time.time()))\n" + PROBE)
    env = dict(os.environ, GEARSYM_CACHE=str(cache))
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, cwd=str(tmp_path),
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for _ in range(3)]
    outs = [p.communicate(timeout=120) for p in procs]
    want = expected_rhs(load_c, table1, "gear4")
    for p, (out, err) in zip(procs, outs, strict=True):
        assert p.returncode == 0, err
        assert json.loads(out)["gear4"] == {"backend": "c", "rhs": want}
    (lib,) = libraries(cache, "gear4")
    assert lib.with_suffix(".sha256").read_text().strip() == sha256(lib)
    leftovers = [p.name for p in cache.iterdir() if p.name.startswith(".")]
    assert not leftovers, leftovers


# ---------------------------------------------------------------------------------------------
# no compiler
# ---------------------------------------------------------------------------------------------
def test_missing_compiler_falls_back_to_casadi_with_one_warning(run_python, tmp_path, load_c,
                                                                 table1):
    res, err = probe(run_python, tmp_path / "cache", "gear4", "gear6", "gear4",
                     CC="/nonexistent/cc")
    lines = err.splitlines()
    assert len(lines) == 1, err  # said once, for all models
    assert "warning" in lines[0] and "CasADi" in lines[0] and "/nonexistent/cc" in lines[0]
    for name in ("gear4", "gear6"):
        assert res[name]["backend"] == "casadi"
        np.testing.assert_allclose(res[name]["rhs"], expected_rhs(load_c, table1, name),
                                   rtol=1e-12, atol=1e-12)


def test_forced_c_backend_without_compiler_is_an_error(monkeypatch):
    monkeypatch.setenv("CC", "/nonexistent/cc")
    with pytest.raises(CompilerUnavailable, match="/nonexistent/cc"):
        gearsym.load_model("gear4", backend="c")
    monkeypatch.setenv("GEARSYM_BACKEND", "c")
    with pytest.raises(CompilerUnavailable):
        gearsym.load_model("gear4")


def test_forced_c_backend_without_compiler_exits_2_from_the_cli(tmp_path):
    env = dict(os.environ, CC="/nonexistent/cc", GEARSYM_BACKEND="c",
               GEARSYM_CACHE=str(tmp_path / "cache"))
    r = subprocess.run([sys.executable, "-m", "gearsym", "simulate", "--model", "gear4",
                        "--params", "table1", "--t-end", "0.01", "--dt", "0.001"],
                       capture_output=True, text=True, env=env, cwd=str(tmp_path))
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("gearsym: error:"), r.stderr
    assert "compiler" in lines[0]
    assert "Traceback" not in r.stderr


def test_gearsym_backend_casadi_forces_casadi(monkeypatch, load_c, table1):
    monkeypatch.setenv("GEARSYM_BACKEND", "casadi")
    m = gearsym.load_model("gear4")
    assert m.backend.name == "casadi"
    with pytest.raises(ModelError):
        m.lib  # noqa: B018
    x = np.linspace(-1e-3, 2e-3, m.nx)
    np.testing.assert_allclose(m.rhs(0.37, x, table1), expected_rhs(load_c, table1, "gear4"),
                               rtol=1e-12, atol=1e-12)


def test_unknown_backend_is_rejected(monkeypatch):
    monkeypatch.setenv("GEARSYM_BACKEND", "fortran")
    with pytest.raises(ModelError, match="fortran"):
        gearsym.load_model("gear4")


# ---------------------------------------------------------------------------------------------
# the cache directory
# ---------------------------------------------------------------------------------------------
def mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


def test_cache_dir_is_created_private(monkeypatch, tmp_path):
    d = tmp_path / "a" / "b" / "gearsym"
    monkeypatch.setenv("GEARSYM_CACHE", str(d))
    assert build.cache_dir() == d
    assert mode(d) == 0o700


def test_existing_cache_dir_is_made_private(monkeypatch, tmp_path):
    d = tmp_path / "open"
    d.mkdir(mode=0o755)
    os.chmod(d, 0o755)
    monkeypatch.setenv("GEARSYM_CACHE", str(d))
    build.cache_dir()
    assert mode(d) == 0o700


def test_cache_dir_defaults_to_xdg_cache_home(monkeypatch, tmp_path):
    monkeypatch.delenv("GEARSYM_CACHE")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    d = build.cache_dir()
    assert d == tmp_path / "xdg" / "gearsym"
    assert mode(d) == 0o700


def test_library_in_cache_is_keyed_by_flags(run_python, tmp_path):
    """Other flags, another library: nothing compiled with different flags is reused."""
    cache = tmp_path / "cache"
    probe(run_python, cache)
    probe(run_python, cache, GEARSYM_CFLAGS="-DGEARSYM_TEST_FLAG=1")
    assert len(libraries(cache, "gear4")) == 2
