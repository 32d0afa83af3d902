"""Explicit fused multiply-adds in the generated C: one rule, the same bits in every build.

The printer writes every sum of products as ``MADD(s, a, b)`` (``fma(a, b, s)``: ``s + a*b``
rounded once) and the templates write the RK4 stage combinations and phasor rotations so; the
runtime compiles with ``-ffp-contract=off``, so the compiler fuses nothing else. References:

* the fusion rule on small expressions, the expected C written out by hand;
* the runtime's build of gear4 (``-march=native`` where accepted: fma() is one instruction)
  against portable builds compiled here with the FMU's flags (no ``-march``): once as
  shipped (a copy per x86-64 level, AVX-512, AVX2, FMA and none, the loader choosing; and the
  same at ``-O2``) and once with
  ``-DGEARSYM_FMA_CLONES=`` (one copy, libm's fma called for every MADD). The RK4 trajectory,
  the event-located one and an ensemble must be bit-identical across the three: any implicit
  contraction, or a MADD written differently in one path, would show;
* the runtime's disassembly: where the CPU has FMA, its hot loops call no fma.
"""

from __future__ import annotations

import ctypes
import platform
import re
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from gearsym import build
from gearsym.derivation.cgen.printer import Printer

PORTABLE = ("-std=c99", "-O3", "-ffp-contract=off", "-fno-math-errno", "-fno-trapping-math")
PORTABLE_O2 = ("-std=c99", "-O2", "-ffp-contract=off", "-fno-math-errno")
DT = 1e-3
LP = ctypes.POINTER(ctypes.c_int64)


def ptr(a: np.ndarray):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


a, b, c, d, x, y = sp.symbols("a b c d x y", real=True)


@pytest.mark.parametrize("expr, text", [
    (x + a * b, "MADD(x, a, b)"),                  # the product fused into the sum
    (a * b + c * d, "MADD(a*b, c, d)"),            # the first product alone, the second fused
    (x - a * b, "MADD(x, -a, b)"),                 # - a*b: the negation is exact
    (a * b - x, "MADD(-x, a, b)"),                 # a sum starting with a product
    (a * b * c + d, "MADD(d, a*b, c)"),            # the product's last multiplication
    (a * b + c * d + x, "MADD(a*b, c, d) + x"),    # left to right, one fusion per +
    (a**2 + x, "MADD(x, a, a)"),                   # a small power is a product
    (c * (x + a * b) + d, "MADD(d, c, MADD(x, a, b))"),
    (x / y + d, "d + x/y"),                        # a division is no product
    (sp.Piecewise((a * b + x, x > 0), (0, True)) + c * d,   # a select: nothing fused
     "c*d + ((x > 0) ? (a*b + x) : (0))"),
])
def test_the_fusion_rule(expr, text):
    assert Printer({}).doprint(expr) == text


@pytest.fixture(scope="module")
def builds(load_c, tmp_path_factory):
    """gear4: the runtime's library and two portable ones, with the model's signatures."""
    from gearsym.bench.native import compile_shared

    model = load_c("gear4")
    src = model.backend.directory / f"{model.prefix}.c"
    out = tmp_path_factory.mktemp("fma")
    libs = {"runtime": ctypes.CDLL(str(build.build(src)))}

    def compile_one(name: str, flags: tuple[str, ...], defines: tuple[str, ...]) -> Path:
        path = out / f"gear4-{name}.so"
        compile_shared(src, path, flags, include=[src.parent], defines=defines)
        return path

    variants = (("portable", PORTABLE, ()), ("portable-O2", PORTABLE_O2, ()),
                ("portable-libm", PORTABLE, ("GEARSYM_FMA_CLONES=",)))
    with ThreadPoolExecutor(max_workers=2) as pool:  # the compiles side by side
        paths = list(pool.map(lambda v: compile_one(*v), variants))
    for (name, _, _), path in zip(variants, paths, strict=True):
        libs[name] = ctypes.CDLL(str(path))

    def fn(lib, suffix):
        ref = model.cfunc(suffix)
        f = getattr(lib, f"{model.prefix}_{suffix}")
        f.argtypes, f.restype = ref.argtypes, ref.restype
        return f

    return model, {k: (lambda s, lib=lib: fn(lib, s)) for k, lib in libs.items()}


def test_native_and_portable_builds_are_bit_identical(builds, table1, draw_states):
    model, libs = builds
    rng = np.random.default_rng(5)
    p = model.pack(table1)
    x0 = draw_states(model, p[None, :], rng)[0]
    n, nm = 3000, 5  # the phasors resynchronise every 256 steps
    P = np.tile(p, (nm, 1))
    P[:, model.param_names.index("K_m0")] *= rng.uniform(0.8, 1.2, nm)
    X0 = draw_states(model, P, rng)
    runs = {}
    for name, f in libs.items():
        x, out = x0.copy(), np.empty((n + 1, model.nx))
        assert f("rk4")(0.0, DT, n, 1, ptr(x), ptr(p), ptr(out), 0, None) == n
        xe, oute = x0.copy(), np.empty((n + 1, model.nx))
        ne = np.zeros(1, dtype=np.int64)
        assert f("rk4_events")(0.0, DT, n, 1, ptr(xe), ptr(p), ptr(oute), ne.ctypes.data_as(LP),
                               0, None) == n
        X, st = X0.copy(), np.zeros(nm, dtype=np.int64)
        assert f("rk4_ensemble")(nm, 0.0, DT, n, n, ptr(X), ptr(P), None,
                                 st.ctypes.data_as(LP), 1, 0, None) == nm
        runs[name] = (out, oute, int(ne[0]), X)
    ref = runs["runtime"]
    assert ref[2] > 0  # the event run located contact events
    assert np.ptp(ref[0][:, model.state_names.index("theta2")]) > 0
    for name, got in runs.items():
        assert np.array_equal(got[0], ref[0]), f"{name}: rk4 differs from the runtime's"
        assert np.array_equal(got[1], ref[1]), f"{name}: rk4_events differs"
        assert got[2] == ref[2], f"{name}: another number of events"
        assert np.array_equal(got[3], ref[3]), f"{name}: rk4_ensemble differs"


def test_the_runtimes_hot_loops_call_no_fma(load_c):
    """With FMA at compile time fma() is inlined as an instruction: no call in the loops."""
    objdump = shutil.which("objdump")
    if objdump is None or platform.machine() not in ("x86_64", "AMD64"):
        pytest.skip("needs objdump on x86-64")
    fl = build.flags(build.compiler())
    cpu = open("/proc/cpuinfo").read() if platform.system() == "Linux" else ""
    if "-march=native" not in fl or not re.search(r"^flags\s*:.*\bfma\b", cpu, re.M):
        pytest.skip("the runtime's build has no FMA instructions (portable or an older CPU)")
    model = load_c("gear4")
    lib = build.build(model.backend.directory / f"{model.prefix}.c")
    text = subprocess.run([objdump, "-d", "--no-show-raw-insn", str(lib)], capture_output=True,
                          text=True, check=True).stdout
    bodies = dict(re.findall(r"<(\w+)>:\n(.*?)\n\n", text, re.S))
    for fn in ("rk4", "block_run", "rk4_in", "rk4_events_in"):
        body = bodies[f"{model.prefix}_{fn}"]
        assert re.search(r"\svfn?madd\d{3}[sp]d\s", body), f"{fn}: no fused multiply-add"
        assert not re.search(r"call.*<fma", body), f"{fn} calls libm's fma"
