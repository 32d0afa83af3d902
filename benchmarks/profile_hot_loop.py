"""Where the instructions of an RK4 step go: callgrind on small C drivers of the RK4 loops.

Usage::

    python benchmarks/profile_hot_loop.py [--model NAME] [--dt H] [--out FILE.md] [--keep DIR]
    python benchmarks/profile_hot_loop.py --model gear6 --dt 1e-5   # gear6 needs the small step

Builds, in a temporary directory, a ``main()`` (``profile_driver.c``) around

* gearsym's generated ``<v>_rk4`` (``generated/<v>.c``, default ``gear4``) with the runtime's
  flags (``gearsym.build.flags()``), and once more with ``-O3`` alone;
* for gear4 only, three C contenders of ``gearsym bench``: the plain SymPy CSE print at
  ``-O2`` and CasADi's generated C at ``-O3``, each driven by the contenders' C RK4 loop
  (``contenders/rk4_loop.c``), and the hand-written kernel and loop ``c-hand``
  (``contenders/hand_rk4.c``) with the runtime's flags;

runs each under ``valgrind --tool=callgrind --branch-sim=yes`` for N1 and N2 steps (Table 1,
from rest, step ``--dt``; a run that stops early is an error) and reports instructions, conditional branches and mispredictions per step from
the difference (start-up cancels). For gearsym it also splits the instructions of the loop by
the generated function each source line belongs to (inlined code keeps its line numbers), and
lists the hottest lines. The floating-point arithmetic instructions and flops per step of
gearsym's builds and of ``c-hand`` are counted too (``fp_count.py``: callgrind's per-instruction counts joined with
the disassembly; packed instructions count their lanes as flops).

Valgrind 3.19 cannot decode AVX-512 (EVEX) instructions, so ``-mno-avx512f`` is appended
where ``-march=native`` selects AVX-512: the scalar loop is then VEX-encoded (AVX2/FMA), with
the same instruction count to within a few per cent. perf is not usable in this VM
(``perf stat -e instructions`` reports "not supported").
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

N1, N2 = 1_000, 11_000

#: main() around an RK4 loop (the loop named by -DRK4_LOOP; steps and parameters as arguments)
DRIVER = Path(__file__).with_name("profile_driver.c")

_ROW = re.compile(r"^\s*((?:[\d,]+|\.)\s+){5}\s*")
_COUNT = re.compile(r"[\d,]+|\.")


def _cc(cmd: list[str]) -> None:
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"compile failed: {' '.join(cmd)}\n{r.stderr}")


def _callgrind(exe: Path, n: int, out: Path, params: list[str]) -> dict[str, int]:
    r = subprocess.run(["valgrind", "--tool=callgrind", "--branch-sim=yes",
                        f"--callgrind-out-file={out}", str(exe), str(n), *params],
                       capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"valgrind failed on {exe.name}:\n{r.stderr[-3000:]}")
    if r.stdout.split()[:1] != [str(n)]:
        sys.exit(f"{exe.name}: the run stopped early (non-finite state): {r.stdout.strip()}")
    totals = None
    for line in out.read_text().splitlines():
        if line.startswith("totals:") or line.startswith("summary:"):
            totals = [int(v) for v in line.split()[1:]]
    if totals is None:
        sys.exit(f"no totals in {out}")
    return dict(zip(("Ir", "Bc", "Bcm", "Bi", "Bim"), totals, strict=False))


def _top_functions(cg_out: Path, k: int = 3) -> list[tuple[str, float, float]]:
    """The ``k`` functions with most instructions: (name, share of Ir, share of mispredicts)."""
    r = subprocess.run(["callgrind_annotate", "--show-percs=no", str(cg_out)],
                       capture_output=True, text=True)
    rows, total = [], None
    for raw in r.stdout.splitlines():
        parts = raw.split()
        if len(parts) >= 6 and all(_COUNT.fullmatch(p) for p in parts[:5]):
            vals = [0 if p == "." else int(p.replace(",", "")) for p in parts[:5]]
            name = parts[5]
            if name == "PROGRAM":
                total = vals
            else:
                short = name.split(":")[-1]
                rows.append((short, vals[0], vals[2]))
    if not total:
        return []
    return [(n, ir / total[0], (bcm / total[2]) if total[2] else 0.0) for n, ir, bcm in rows[:k]]


def _function_ranges(source: Path) -> list[tuple[int, int, str]]:
    """(first line, last line, name) of every function defined at column 0 in ``source``."""
    start = re.compile(r"^(?:(?:static|inline|GEARSYM_\w+|__attribute__\(\(.*?\)\))\s+)*"
                       r"(?:void|long|int|int64_t|double)\s+(\w+)\s*\(")
    ranges, cur, first = [], None, 0
    for i, line in enumerate(source.read_text().splitlines(), 1):
        m = start.match(line)
        if m and not line.rstrip().endswith(";"):
            cur, first = m.group(1), i
        elif line.startswith("}") and cur is not None:
            ranges.append((first, i, cur))
            cur = None
    return ranges


def _line_costs(cg_out: Path, source_name: str) -> dict[int, int]:
    """Ir per source line of ``source_name`` from ``callgrind_annotate --auto=yes``."""
    r = subprocess.run(["callgrind_annotate", "--auto=yes", "--show-percs=no",
                        "--context=100000", str(cg_out)], capture_output=True, text=True)
    costs: dict[int, int] = {}
    in_file, started, line_no = False, False, 1
    for raw in r.stdout.splitlines():
        if raw.startswith("-- Auto-annotated source:"):
            in_file = raw.split(":", 1)[1].strip().endswith(source_name)
            started, line_no = False, 1
            continue
        if not in_file:
            continue
        if raw.startswith("-----"):
            if started:          # the end of the annotated file
                in_file = False
            continue
        started = True
        m = re.match(r"^-- line (\d+) -+", raw)
        if m:
            line_no = int(m.group(1))
            continue
        if "=>" in raw[:60] or not _ROW.match(raw):
            continue
        first = _COUNT.match(raw.strip())
        ir = 0 if first is None or first.group(0) == "." else int(first.group(0).replace(",", ""))
        if ir:
            costs[line_no] = costs.get(line_no, 0) + ir
        line_no += 1
    return costs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="write the markdown summary here too")
    ap.add_argument("--keep", help="build in this directory and keep it")
    ap.add_argument("--model", default="gear4", help="the generated model (default gear4)")
    ap.add_argument("--dt", type=float, default=0.01,
                    help="the step (default 0.01; gear6 needs 1e-5 for its axial modes)")
    args = ap.parse_args(argv)
    if shutil.which("valgrind") is None:
        sys.exit("valgrind is not installed")

    from contenders import c_hand, c_loop, casadi_sx, sympy_c

    from gearsym import build
    from gearsym.bench.setup_timing import setup_probe
    from gearsym.model import load_model
    from gearsym.params import load_params

    model = load_model(args.model, backend="c")
    v = model.c_source.stem
    table1 = load_params("table1")
    p = model.pack(table1)
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="gearsym-prof-"))
    work.mkdir(parents=True, exist_ok=True)
    src = work / f"{v}.c"
    shutil.copy2(model.c_source, src)
    shutil.copy2(model.c_source.with_suffix(".h"), work / f"{v}.h")
    cc = build.compiler()
    runtime = [f for f in build.flags(cc) if f not in ("-fPIC", "-shared")]
    if "-march=native" in runtime:
        runtime.append("-mno-avx512f")
    params = [repr(float(val)) for val in p]

    def driver(loop: str) -> list[str]:
        # gearsym's header is included: a prototype out of date with the C ABI fails to build
        abi = ["-DGEARSYM_ABI", "-include", str(work / f"{v}.h")] if loop == f"{v}_rk4" else []
        return [f"-DRK4_LOOP={loop}", *abi, f"-DPROF_NX={model.nx}", f"-DPROF_DT={args.dt!r}",
                str(DRIVER)]

    print("building drivers in", work, file=sys.stderr)
    builds: dict[str, tuple[Path, str, list[str]]] = {}
    runtime_name = f"gearsym {v}_rk4, runtime flags"
    exe = work / "gearsym_runtime"
    _cc([*cc, *runtime, "-g", "-no-pie", str(src), *driver(f"{v}_rk4"), "-o", str(exe), "-lm"])
    builds[runtime_name] = (exe, " ".join(runtime), params)
    exe = work / "gearsym_O3"
    fl = ["-std=c99", "-O3", "-ffp-contract=off", "-fno-math-errno"]
    _cc([*cc, *fl, "-g", "-no-pie", str(src), *driver(f"{v}_rk4"), "-o", str(exe), "-lm"])
    builds[f"gearsym {v}_rk4, -O3 only"] = (exe, " ".join(fl), params)
    gearsym_builds = list(builds)
    if v != "gear4":   # the contenders are gear4's
        return _report(args, work, builds, gearsym_builds, src, runtime_name)
    setup_probe(str(work))   # writes sympy_rhs.c
    exe = work / "sympy_c"
    _cc([*cc, *sympy_c.FLAGS, "-g", *c_loop.loop_options("sympy_rhs.c", include=[work]),
         *driver("bench_rk4"), "-o", str(exe), "-lm"])
    builds["SymPy CSE C, C RK4 loop"] = (exe, " ".join(sympy_c.FLAGS), params)
    fn = casadi_sx.casadi_rhs_function(model.param_names)
    defines = casadi_sx.casadi_codegen(fn, work)
    exe = work / "casadi_c"
    _cc([*cc, *casadi_sx.FLAGS, "-g",
         *c_loop.loop_options("casadi_rhs.c", include=[work], defines=defines),
         *driver("bench_rk4"), "-o", str(exe), "-lm"])
    builds["CasADi C, C RK4 loop"] = (exe, " ".join(casadi_sx.FLAGS), params)
    # the hand-written kernel (bench contender c-hand) with the runtime's flags: the limit
    exe = work / "c_hand"
    _cc([*cc, *runtime, "-g", "-no-pie", str(c_hand.SOURCE), *driver("bench_rk4"),
         "-o", str(exe), "-lm"])
    hand = [repr(float(val)) for val in c_hand.hand_params(table1)]
    name = "hand-written C kernel (c-hand), runtime flags"
    builds[name] = (exe, " ".join(runtime), hand)
    return _report(args, work, builds, [*gearsym_builds, name], src, runtime_name)


def _report(args: argparse.Namespace, work: Path,
            builds: dict[str, tuple[Path, str, list[str]]], fp_builds: list[str], src: Path,
            runtime_name: str) -> int:
    from fp_count import run_fp_count

    lines = ["| code | flags | instructions / step | cond. branches / step | "
             "mispredicted / step | top functions (share of all instructions, 11 000 steps) |",
             "|---|---|---:|---:|---:|---|"]
    per_step: dict[str, float] = {}
    fp_rows = []
    for name in fp_builds:
        exe, _, params = builds[name]
        print("callgrind (fp):", name, file=sys.stderr)
        a = run_fp_count(exe, [str(N1), *params], work / f"{exe.name}.fp.{N1}.out")
        b = run_fp_count(exe, [str(N2), *params], work / f"{exe.name}.fp.{N2}.out")
        fp_rows.append(f"| {name} | {(b['fp_instructions'] - a['fp_instructions']) / (N2 - N1):.1f}"
                       f" | {(b['flops'] - a['flops']) / (N2 - N1):.1f} |")
    for name, (exe, flags, params) in builds.items():
        print("callgrind:", name, file=sys.stderr)
        a = _callgrind(exe, N1, work / f"{exe.name}.{N1}.out", params)
        b = _callgrind(exe, N2, work / f"{exe.name}.{N2}.out", params)
        d = {k: (b[k] - a[k]) / (N2 - N1) for k in a}
        per_step[name] = d["Ir"]
        top = ", ".join(f"`{n}` {100 * a:.0f} % ({100 * m:.0f} % of mispredicts)"
                        for n, a, m in _top_functions(work / f"{exe.name}.{N2}.out"))
        lines.append(f"| {name} | `{flags}` | {d['Ir']:.0f} | {d['Bc']:.1f} | {d['Bcm']:.2f} | "
                     f"{top} |")

    # where gearsym's instructions go, by generated function (inlined code keeps its lines)
    diff_costs: dict[int, int] = defaultdict(int)
    big = _line_costs(work / f"gearsym_runtime.{N2}.out", src.name)
    small = _line_costs(work / f"gearsym_runtime.{N1}.out", src.name)
    for ln in set(big) | set(small):
        diff_costs[ln] = big.get(ln, 0) - small.get(ln, 0)
    ranges = _function_ranges(src)
    by_fn: dict[str, float] = defaultdict(float)
    for ln, ir in diff_costs.items():
        owner = next((nm for a_, b_, nm in ranges if a_ <= ln <= b_), f"line {ln}")
        by_fn[owner] += ir / (N2 - N1)
    total = sum(by_fn.values())
    src_lines = src.read_text().splitlines()
    lines += ["", "Floating-point arithmetic per step (executed add/sub/mul/div/sqrt, scalar and "
              "packed; flops count the lanes of packed ones):", "",
              "| code | FP instructions / step | flops / step |", "|---|---:|---:|", *fp_rows]
    lines += ["", f"gearsym (runtime flags): {per_step[runtime_name]:.0f} "
              f"instructions per step; of those in {src.name} ({total:.0f}), by the generated "
              "function their source line belongs to:", "",
              "| generated function | instructions / step | share |", "|---|---:|---:|"]
    for nm, ir in sorted(by_fn.items(), key=lambda kv: -kv[1]):
        if ir >= 0.5:
            lines.append(f"| `{nm}` | {ir:.1f} | {100 * ir / total:.0f} % |")
    lines += ["", "Hottest lines (instructions per step):", "", "```"]
    for ln, ir in sorted(diff_costs.items(), key=lambda kv: -kv[1])[:12]:
        text = src_lines[ln - 1].strip() if 0 < ln <= len(src_lines) else "?"
        lines.append(f"{ir / (N2 - N1):7.1f}  {ln:4d}  {text[:110]}")
    lines.append("```")
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if args.out:
        Path(args.out).write_text(text)
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
