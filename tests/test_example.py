"""The standalone C example examples/gear4_rk4.c: strict C99, Table 1, the runtime's trajectory.

The example is built exactly as a user would, with only generated/gear4.c, gear4.h and libm
(no OpenMP: the generated C must build without it), under ``-Werror``. Its parameters are
read back from its source and compared with ``gearsym.load_params("table1")``, and its
trajectory is compared with the Python runtime's (the same ``gear4_rk4`` chunks through
``model.cfunc("rk4")``, and a Python RK4 on ``model.rhs``).
"""

from __future__ import annotations

import ctypes
import fnmatch
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "examples" / "gear4_rk4.c"
GENERATED = REPO / "generated"
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]

T_END, DT, EVERY = 2.0, 1e-3, 10

DP = ctypes.POINTER(ctypes.c_double)


def compiler() -> str:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    return cc


@pytest.fixture(scope="module")
def example(tmp_path_factory) -> Path:
    exe = tmp_path_factory.mktemp("example") / "gear4_rk4"
    cmd = [compiler(), *STRICT, f"-I{GENERATED}", str(EXAMPLE), str(GENERATED / "gear4.c"),
           "-lm", "-o", str(exe)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0 and not r.stderr, f"{' '.join(cmd)}\n{r.stderr}"
    return exe


def run_example(exe: Path, *args: object) -> subprocess.CompletedProcess:
    return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True,
                          timeout=60)


def parse_csv(text: str) -> tuple[list[str], np.ndarray]:
    lines = text.strip().splitlines()
    return lines[0].split(","), np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])


def test_example_parameters_are_table1(load_c, table1):
    """Every gear4 parameter is set once, by its GEAR4_P_* name, to the Table 1 value."""
    model = load_c("gear4")
    src = EXAMPLE.read_text()
    assigned = re.findall(r"p\[GEAR4_P_(\w+)\]\s*=\s*([-+0-9.eE]+)\s*;", src)
    names = [n for n, _ in assigned]
    assert sorted(names) == sorted(model.param_names), "parameters missing or repeated"
    for name, literal in assigned:
        assert float(literal) == float(table1[name]), (name, literal, table1[name])
    # no positional parameter literals such as p[3] = ...
    assert not re.search(r"\bp\[\s*\d+\s*\]\s*=", src)


def test_example_trajectory_matches_the_runtime(example, load_c, table1):
    r = run_example(example, T_END, DT, EVERY)
    assert r.returncode == 0, r.stderr
    header, data = parse_csv(r.stdout)
    model = load_c("gear4")
    assert header == ["t", *model.state_names]
    n_steps = round(T_END / DT)
    assert data.shape == (n_steps // EVERY + 1, 1 + model.nx)

    # the runtime, same calls: gear4_rk4 in chunks of EVERY steps from rest, Table 1
    p = model.pack(table1)  # the values read from gearsym's table1, not from the example
    x = np.zeros(model.nx)
    rk4 = model.cfunc("rk4")
    rows, times = [x.copy()], [0.0]
    for n in range(0, n_steps, EVERY):
        assert rk4(n * DT, DT, EVERY, EVERY, x.ctypes.data_as(DP), p.ctypes.data_as(DP),
                   None, 0, None) == EVERY
        rows.append(x.copy())
        times.append((n + EVERY) * DT)
    ref = np.array(rows)
    np.testing.assert_array_equal(data[:, 0], times)
    # Same source and same IEEE operations; only the compiler flags differ (-O2 here,
    # -O3 -march=native for the runtime), which may round differently where the compiler may
    # contract a*b+c into an FMA. Relative to each state's size over the run:
    scale = np.abs(ref).max(axis=0)
    assert np.all(np.abs(data[:, 1:] - ref) <= 1e-9 * scale), np.abs(data[:, 1:] - ref).max(0)

    # it is a real run: the drive starts turning and the mesh leaves the backlash gap
    assert ref[-1, model.state_names.index("theta1_dot")] > 0
    u = model.outputs(np.array(times), ref, p)["u"]
    assert np.abs(u).max() > table1["sigma"]


def test_example_agrees_with_a_python_rk4_on_rhs(example, load_c, table1):
    """Independent of the C integrator: classic RK4 in Python on ``model.rhs``."""
    steps = 200
    r = run_example(example, steps * DT, DT, steps)
    assert r.returncode == 0, r.stderr
    _, data = parse_csv(r.stdout)
    model = load_c("gear4")
    p = model.pack(table1)
    x = np.zeros(model.nx)
    for n in range(steps):
        t = n * DT
        k1 = model.rhs(t, x, p)
        k2 = model.rhs(t + DT / 2, x + DT / 2 * k1, p)
        k3 = model.rhs(t + DT / 2, x + DT / 2 * k2, p)
        k4 = model.rhs(t + DT, x + DT * k3, p)
        x = x + DT / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert data.shape == (2, 1 + model.nx)
    # phasor rotations vs sin/cos: rounding only
    np.testing.assert_allclose(data[-1, 1:], x, rtol=1e-10, atol=1e-12 * np.abs(x).max())


def test_example_reports_divergence_and_bad_usage(example):
    r = run_example(example, 1000.0, 10.0, 1)  # 100 steps far beyond stability
    assert r.returncode == 1
    assert "non-finite" in r.stderr
    r = run_example(example, 1.0, -1.0)
    assert r.returncode == 2 and "usage" in r.stderr
    # a span that is not a whole number of steps is refused (it would stop at t = 0.9)
    r = run_example(example, 1.0, 0.3)
    assert r.returncode == 2 and "whole number of steps" in r.stderr and r.stdout == ""
    r = run_example(example, 0.9, 0.3)  # 3 steps of 0.3 s (0.9 / 0.3 rounds to 3)
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 1 + 2
    for args in (("abc",), ("2x",), ("1", ""), ("1", "0.01", "3.5")):  # not read as 0 or 3
        r = run_example(example, *args)
        assert r.returncode == 2 and "usage" in r.stderr, args


def test_makefile_builds_the_example(tmp_path):
    """``make`` in a copy of examples/ next to a copy of generated/ (the checkout stays clean)."""
    make = shutil.which("make")
    if make is None:
        pytest.skip("make not installed")
    compiler()
    patterns = (REPO / "examples" / ".gitignore").read_text().split()
    # a clean copy (without what a build in the checkout may have left)
    shutil.copytree(REPO / "examples", tmp_path / "examples",
                    ignore=shutil.ignore_patterns(*patterns))
    source = {p.name for p in (tmp_path / "examples").iterdir()}
    (tmp_path / "generated").mkdir()
    for f in ("gear4.c", "gear4.h"):
        shutil.copy(GENERATED / f, tmp_path / "generated" / f)
    r = subprocess.run([make, "-C", str(tmp_path / "examples"), "CFLAGS=-std=c99 -O2 -Wall "
                        "-Wextra -Werror -pedantic"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    r = run_example(tmp_path / "examples" / "gear4_rk4", 0.05, 0.001, 10)
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 1 + 6
    # what the Makefile builds is ignored by git (examples/.gitignore)
    r = subprocess.run([make, "-C", str(tmp_path / "examples"), "run"], capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    built = {p.name for p in (tmp_path / "examples").iterdir()} - source
    assert built == {"gear4_rk4", "gear4_rk4.csv"}
    for name in built:
        assert any(fnmatch.fnmatch(name, pat) for pat in patterns), name
