"""``gearsym derive``: fresh, deterministic, staleness detected; the generated C is clean C99.

The derivation (SymPy, ~9 s of CPU) runs twice, in two interpreters with different
``PYTHONHASHSEED`` started at once by one module fixture, each writing ``build_artifacts()``
to its own directory: the two must be byte-identical (no set or dict order may leak into the
output). ``gearsym derive --check`` then runs in-process (``cli.main``) with its derivation
replaced by those files — on the checkout (it must pass on a clean checkout) and on a copy
with one byte changed (it must fail with exit 1 and name the file). A third derivation for the
command's own subprocess would only cost time; CI also runs the real ``gearsym derive --check``
(.ci/run). A non-editable install into a fresh virtual environment must find the artifacts.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import site
import subprocess
import sys
import sysconfig
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from gearsym import _manifest

REPO = Path(__file__).resolve().parents[1]
GENERATED = REPO / "generated"

BUILD = """
import sys
import sysconfig
from pathlib import Path
from gearsym.derivation import derive as dv
out = Path(sys.argv[1])
out.mkdir(parents=True, exist_ok=True)
for name, content in dv.build_artifacts(parallel=1).items():
    (out / name).write_bytes(content)
"""


def _flip_one_byte(path: Path) -> None:
    """Change one byte in the middle of a file (a digit to another digit: still valid C)."""
    data = bytearray(path.read_bytes())
    mid = len(data) // 2
    i = next(k for k in range(mid, len(data)) if chr(data[k]).isdigit())
    data[i] = ord("7") if data[i] != ord("7") else ord("3")
    path.write_bytes(bytes(data))


def _files(directory: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir()) if p.is_file()}


@pytest.fixture(scope="module")
def derived(tmp_path_factory) -> dict[str, Path]:
    """Directories build1, build2 holding ``build_artifacts()`` of two hash seeds."""
    d = tmp_path_factory.mktemp("derive")
    procs = {seed: subprocess.Popen([sys.executable, "-c", BUILD, str(d / f"build{seed}")],
                                    cwd=d, env=dict(os.environ, PYTHONHASHSEED=seed),
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for seed in ("1", "2")}
    for seed, p in procs.items():
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, f"build_artifacts() (PYTHONHASHSEED={seed}) failed:\n{err}"
    return {f"build{seed}": d / f"build{seed}" for seed in procs}


@pytest.fixture
def derive_cli(derived, monkeypatch, capsys):
    """``derive_cli(*args)`` -> (exit code, stdout, stderr) of ``gearsym derive ARGS`` run in
    this process, its derivation replaced by the fixture's fresh build."""
    from gearsym import cli
    from gearsym.derivation import derive as dv

    files = _files(derived["build1"])
    monkeypatch.setenv("PYTHONHASHSEED", "0")  # the command runs here instead of re-executing
    monkeypatch.setattr(dv, "build_artifacts", lambda **kw: files)

    def run(*args: str) -> tuple[int, str, str]:
        capsys.readouterr()
        rc = cli.main(["derive", *args])
        out, err = capsys.readouterr()
        return rc, out, err

    return run


@pytest.mark.slow  # runs the SymPy derivation (shared fixture, ~10 s)
def test_build_artifacts_is_byte_identical_across_processes_and_hash_seeds(derived):
    a, b = _files(derived["build1"]), _files(derived["build2"])
    assert sorted(a) == sorted(b)
    differ = [name for name in a if a[name] != b[name]]
    assert not differ, f"not reproducible: {differ}"
    for name in ("manifest.json", "gear4.c", "gear4.h", "gear4.casadi"):
        assert name in a
    # every model of the committed manifest is produced
    for name, entry in _manifest.manifest()["variants"].items():
        for f in entry["files"]:
            assert f in a, (name, f)


@pytest.mark.slow  # runs the SymPy derivation (shared fixture, ~10 s)
def test_derive_check_passes_on_the_checkout(derive_cli):
    rc, out, err = derive_cli("--check")
    assert rc == 0, f"gearsym derive --check failed (rc {rc}):\n{out}\n{err}"
    assert "up to date" in out


@pytest.mark.slow  # runs the SymPy derivation (shared fixture, ~10 s)
def test_derive_check_fails_on_a_hand_modified_file(derived, derive_cli, tmp_path):
    copy = tmp_path / "generated"
    shutil.copytree(derived["build1"], copy)
    assert derive_cli("--check", "--out", str(copy))[0] == 0
    _flip_one_byte(copy / "gear4.c")
    rc, _, err = derive_cli("--check", "--out", str(copy))
    assert rc == 1
    assert "gear4.c (stale)" in err
    assert err.count("(stale)") == 1


@pytest.mark.slow  # runs the SymPy derivation (shared fixture, ~10 s)
def test_check_names_exactly_the_changed_files(derived, tmp_path):
    """``check()`` on a copy of freshly built artifacts: one flipped byte, one missing file and
    one stray file are each named, and nothing else is."""
    from gearsym.derivation import derive as dv

    files = _files(derived["build1"])
    copy = tmp_path / "generated"
    shutil.copytree(derived["build1"], copy)
    assert dv.check(copy, files) == []
    _flip_one_byte(copy / "gear4.c")
    assert dv.check(copy, files) == ["gear4.c (stale)"]
    (copy / "gear6.h").unlink()
    (copy / "stray.c").write_text("int x;\n")
    assert sorted(dv.check(copy, files)) == sorted(
        ["gear4.c (stale)", "gear6.h (missing)", "stray.c (not produced by the derivation)"])


# ---------------------------------------------------------------------------------------------
# the generated C is clean C99
# ---------------------------------------------------------------------------------------------
STRICT = ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror"]


def _writable_objects(objdump: str, obj: Path) -> list[str]:
    """The symbol-table lines of objects in a writable section (.data, .bss) of ``obj``."""
    table = subprocess.run([objdump, "-t", str(obj)], capture_output=True, text=True,
                           check=True).stdout
    return [ln for ln in table.splitlines()
            if re.search(r"\s\.(data|bss)(\.\S*)?\s", ln)
            and not re.search(r"\s\.data\.rel\.ro", ln) and " O " in ln]


# One build per flag set serves both claims (an -O2 build of the six models is about a minute
# of CPU): the strict flags only add diagnostics, so the object compiled with them and -fPIC is
# the one a plain "-std=c99 -O2 -fPIC" build gives (byte-identical with gcc 12), and its symbol
# table shows the writable objects; -fPIC changes code generation, not which warnings the front
# and middle end emit. The models compile side by side, two at a time.
@pytest.mark.parametrize("extra", [["-O0"], ["-O2"], ["-O2", "-fopenmp"]],
                         ids=["O0", "O2", "O2-openmp"])
def test_generated_c_compiles_without_warnings_and_has_no_mutable_globals(tmp_path, extra):
    """Clean C99 with every warning on (-Werror), and thread safety: no object in a writable
    section (.data, .bss) of any compiled model, with and without OpenMP."""
    gcc, objdump = shutil.which("gcc"), shutil.which("objdump")
    if gcc is None or objdump is None:
        pytest.skip("gcc/objdump not installed")

    def compile_one(entry: dict) -> tuple[str, list[str], subprocess.CompletedProcess, Path]:
        src = GENERATED / f"{entry['prefix']}.c"
        obj = tmp_path / f"{entry['prefix']}.o"
        cmd = [gcc, *STRICT, *extra, "-fPIC", f"-I{GENERATED}", "-c", str(src), "-o", str(obj)]
        return entry["prefix"], cmd, subprocess.run(cmd, capture_output=True, text=True), obj

    with ThreadPoolExecutor(max_workers=2) as pool:
        builds = list(pool.map(compile_one, _entries()))
    for name, cmd, r, obj in builds:
        assert r.returncode == 0 and not r.stderr, f"{name}: {' '.join(cmd)}\n{r.stderr}"
        writable = _writable_objects(objdump, obj)
        assert not writable, (name, writable)


def test_generated_headers_compile_as_cxx(tmp_path):
    """The headers are usable from C++ (extern "C" guard) with every warning on."""
    gxx = shutil.which("g++")
    if gxx is None:
        pytest.skip("g++ not installed")
    entries = sorted(_manifest.manifest()["variants"].values(), key=lambda e: e["prefix"])
    src = tmp_path / "all.cpp"
    src.write_text("".join(f'#include "{e["prefix"]}.h"\n' for e in entries)
                   + "int main() { return 0; }\n")
    r = subprocess.run([gxx, "-std=c++11", "-Wall", "-Wextra", "-pedantic", "-Werror",
                        f"-I{GENERATED}", "-c", str(src), "-o", str(tmp_path / "all.o")],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def _entries() -> list[dict]:
    return sorted(_manifest.manifest()["variants"].values(), key=lambda e: e["prefix"])


@pytest.mark.parametrize("entry", _entries(), ids=lambda e: e["prefix"])
def test_header_declares_the_manifest_abi(entry):
    """Sizes, enums and the documenting comment of ``<v>.h`` follow the manifest's orders."""
    v, V = entry["prefix"], entry["prefix"].upper()
    h = (GENERATED / f"{v}.h").read_text()
    defines = dict(re.findall(rf"#define {V}_(NX|NP|NY) (\d+)", h))
    assert defines == {"NX": str(entry["nx"]), "NP": str(entry["np"]),
                       "NY": str(len(entry["outputs"]))}
    penum = re.findall(rf"^    {V}_P_(\w+) = (\d+),$", h, flags=re.M)
    assert penum == [(n, str(i)) for i, n in enumerate(entry["params"])]
    xenum = re.findall(rf"^    {V}_X_(\w+) = (\d+),$", h, flags=re.M)
    assert [int(i) for _, i in xenum] == list(range(entry["nx"]))
    assert [n for n, _ in xenum] == [s.upper() for s in entry["states"]]
    comment = h[: h.index("*/")]
    signals = _manifest.manifest()["signals"]
    for i, n in enumerate(entry["states"]):
        assert f" *   {i:2d}  {n} [{signals[n]['unit'] or '-'}]\n" in comment, n
    for i, n in enumerate(entry["outputs"]):
        assert f" *   {i:2d}  {n} [{signals[n]['unit'] or '-'}]\n" in comment, n
    for i, n in enumerate(entry["params"]):
        unit = re.escape(signals[n]["unit"] or "-")
        # the engineering unit, once ("[N m/rad]", not also the SI "[kg m^2 s^-2]")
        assert re.search(rf"^ \*   {i:2d}  {re.escape(n)} \[{unit}\] [^[]+$", comment, re.M), n
    for f in ("rhs", "jac"):  # the binding ABI
        assert (f"void {v}_{f}(double t, const double *x, const double *p, double *"
                in h), f
    assert "Not supported" not in (GENERATED / f"{v}.c").read_text()


_PROTO = re.compile(r"^(void|int64_t|double) (\w+)\(([^;]*?)\);", re.M | re.S)


def _c_type(arg: str) -> str:
    """The type of one C parameter declaration ("const double *x" -> "const double *")."""
    m = re.fullmatch(r"(.*?)\s*(\*?)\s*\w+", " ".join(arg.split()))
    assert m, arg
    return f"{m.group(1)} *" if m.group(2) else m.group(1)


@pytest.mark.parametrize("entry", _entries(), ids=lambda e: e["prefix"])
def test_manifest_c_abi_is_what_every_header_declares(entry):
    """The manifest's ``c_abi`` table (what the runtime declares ctypes from) lists exactly the
    prototypes of ``<v>.h``, argument by argument, and the header's ABI version."""
    v, V = entry["prefix"], entry["prefix"].upper()
    abi = _manifest.manifest()["c_abi"]
    h = (GENERATED / f"{v}.h").read_text()
    declared = {}
    for ret, name, args in _PROTO.findall(h):
        assert name.startswith(v + "_"), name
        types = [] if args.strip() == "void" else [_c_type(a) for a in args.split(",")]
        declared[name[len(v) + 1:]] = [ret, types]
    assert declared == abi["functions"]
    allowed = {"void", "double", "int64_t", "double *", "const double *", "int64_t *",
               "const int64_t *"}
    assert {t for r, a in declared.values() for t in [r, *a]} <= allowed
    assert re.search(rf"^#define {V}_ABI_VERSION {abi['version']}\b", h, re.M)
    code = re.sub(r"/\*.*?\*/", "", h, flags=re.S)
    assert "#include <stdint.h>" in code and not re.search(r"\b(long|int|short)\b", code)


def test_c_templates_are_variant_neutral_and_fully_substituted():
    """The hand-written C (derivation/cgen/*.c, *.h, without the note on top) names no
    variant; in the generated files no template name (GS_FN(...), GS_*) is left."""
    from gearsym.derivation.cgen import template

    templates = sorted((REPO / "derivation" / "cgen").glob("*.[ch]"))
    assert {p.name for p in templates} >= {"runtime.c", "runtime.h", "prelude.c"}
    for p in templates:
        text = template.read(p.name)
        assert "GS_" in text or p.name == "prelude.c", p.name
        assert not re.search(r"gear[46]", text, re.I), p.name
    for entry in _entries():
        for suffix in (".c", ".h"):
            text = (GENERATED / f"{entry['prefix']}{suffix}").read_text()
            assert not re.search(r"\bGS_", text), entry["prefix"] + suffix
            assert "Template:" not in text


@pytest.mark.slow  # runs the SymPy derivation (shared fixture, ~10 s)
def test_write_produces_what_check_accepts(derived, tmp_path):
    from gearsym.derivation import derive as dv

    files = _files(derived["build1"])
    out = tmp_path / "gen"
    (out).mkdir()
    (out / "old.c").write_text("stale\n")  # a generated file the derivation no longer makes
    changed = dv.write(out, files)
    assert sorted(changed) == sorted([*files, "old.c (removed)"])
    assert dv.check(out, files) == []
    assert (out / "__init__.py").is_file()
    assert dv.write(out, files) == []  # nothing to do the second time
    assert not [p.name for p in out.iterdir() if ".tmp" in p.name]


# ---------------------------------------------------------------------------------------------
# a non-editable install finds the generated artifacts
# ---------------------------------------------------------------------------------------------
INSTALLED_PROBE = """
import json, sys
import gearsym
from gearsym import _manifest
p = gearsym.load_params("table1")
m = gearsym.load_model("gear4")
mc = gearsym.load_model("gear4", backend="casadi")
from gearsym.derivation.cgen import template
runtime = template.read("runtime.c")  # the C template ships with the package
print(json.dumps({"gearsym": gearsym.__file__, "generated": str(_manifest.generated_dir()),
                  "backend": m.backend.name, "models": sorted(_manifest.manifest()["variants"]),
                  "rhs": m.rhs(0, [0] * 8, p).tolist(),
                  "rhs_casadi": mc.rhs(0, [0] * 8, p).tolist(),
                  "template": str(template.__file__), "runtime_c": len(runtime)}))
"""


@pytest.mark.slow  # builds a wheel and installs it into a new virtual environment (~10 s)
def test_non_editable_install_finds_the_artifacts(tmp_path, load_c, table1):
    src = tmp_path / "src"  # a copy: building in-tree would write build/ and *.egg-info here
    shutil.copytree(REPO, src, ignore=shutil.ignore_patterns(
        ".git", "build", "dist", "*.egg-info", "__pycache__", ".pytest_cache", ".hypothesis",
        ".ruff_cache", ".venv", "out", "reproduce-out", "*.so", "*.o"))
    venv = tmp_path / "venv"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    # NumPy, SymPy, CasADi, pip and setuptools come from the environment running the tests:
    # --system-site-packages reaches only the *base* interpreter's packages when the tests run
    # in a virtual environment (as in CI), so this environment's site directories are appended
    # by a .pth file too (plain path lines: the .pth files there, e.g. the editable install of
    # gearsym, are not processed, and the new venv's own site-packages comes first)
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip",
                    str(venv)], check=True, env=env)
    py = venv / "bin" / "python"
    purelib = subprocess.run(
        [str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
        capture_output=True, text=True, check=True, env=env).stdout.strip()
    outer = [d for d in dict.fromkeys([*site.getsitepackages(), sysconfig.get_path("purelib"),
                                       sysconfig.get_path("platlib")]) if Path(d).is_dir()]
    (Path(purelib) / "_test_outer_env.pth").write_text("".join(f"{d}\n" for d in outer))
    r = subprocess.run([str(py), "-m", "pip", "install", "--no-deps", "--no-build-isolation",
                        "--quiet", "--disable-pip-version-check", str(src)],
                       capture_output=True, text=True, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    r = subprocess.run([str(py), "-c", INSTALLED_PROBE], capture_output=True, text=True,
                       env=env, cwd=elsewhere)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    here = venv.resolve()
    # the installed copy is used, not the checkout (the editable install is also visible)
    assert Path(info["gearsym"]).resolve().is_relative_to(here), info["gearsym"]
    assert Path(info["generated"]).resolve().is_relative_to(here), info["generated"]
    assert info["backend"] == "c"
    assert Path(info["template"]).resolve().is_relative_to(here), info["template"]
    assert info["runtime_c"] > 1000
    assert info["models"] == sorted(_manifest.manifest()["variants"])
    want = load_c("gear4").rhs(0.0, np.zeros(8), table1)
    assert info["rhs"] == want.tolist()
    np.testing.assert_allclose(info["rhs_casadi"], want, rtol=1e-12, atol=1e-12)
    # the checkout works as a checkout after a non-editable install: derive --check from its
    # root (the console script; the source tree's gearsym/ must not shadow the installation)
    gs = venv / "bin" / "gearsym"
    r = subprocess.run([str(gs), "derive", "--check"], capture_output=True, text=True, env=env,
                       cwd=src)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "up to date" in r.stdout
    # outside a checkout it cannot run: one line, exit 2 (stale would be 1)
    r = subprocess.run([str(gs), "derive", "--check"], capture_output=True, text=True, env=env,
                       cwd=elsewhere)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "checkout" in r.stderr
