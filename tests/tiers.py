"""Choose the fast test tier by measurement: which test functions go to ``tests/slow.txt``.

Usage (from the checkout's root)::

    python tests/tiers.py --run MEASURED_DIR [tests/test_x.py ...]   # measure (all files)
    python tests/tiers.py MEASURED_DIR [--budget 60] > tests/slow.txt
    python tests/tiers.py --run-fast MEASURED_DIR   # the chosen fast tier in one run; choose again
    python tests/tiers.py --modules COVERAGE_DIR [MEASURED_DIR]  # every module reached?

Every run here is one process (``-n 0``: a test's duration is its own and coverage.py follows
one process), whatever pyproject.toml's default. ``MEASURED_DIR`` holds, per test file, the output of ``python -m pytest FILE -m "not slow"
--durations=0`` (``<name>.txt``) and the wall and CPU time of that run, children included
(``<name>.time``: ``TIME wall=… user=… sys=…``); ``--run`` writes them, one file at a time,
with ``GEARSYM_TIERS_MEASURE=1`` so that ``tests/slow.txt`` marks nothing and every test
without a ``slow`` decorator is measured. ``--run`` again with some files re-measures only
those (a new or changed test file). The machine may be loaded by other work:
each test's wall time is divided by its file's ratio of wall to CPU time, which estimates what
it takes on an idle machine (pytest runs one test at a time, so on an idle machine its wall
time is its CPU time). Then the longest tests move to the slow tier until the estimated fast
tier fits in ``--budget`` seconds, except that every test file keeps its fastest test and the
tests ``tests/fast.txt`` pins stay. The output lists the test functions (every
parametrisation of one) with their estimated seconds; ``tests/conftest.py`` marks them
``slow``. A shared fixture's set-up is charged to the first test that uses it; when that test
moves, the set-up moves to the next one: ``--run-fast`` runs the chosen fast tier in one go,
and choosing again takes the larger of a test's two estimates (iterate until the fast tier's
CPU time is under 90 s).

``--modules`` runs the fast tier under coverage.py (subprocesses too: the CLI tests run
``python -m gearsym``) and lists every module of ``gearsym/`` and ``derivation/`` none of whose
functions ran (importing a module is not covering it; a module without functions counts when
it was imported); exit code 1 when there is one. With ``MEASURED_DIR`` it also writes
``tests/fast.txt``: for every module, the cheapest test that reaches it (from per-test
coverage contexts), keeping the lines marked ``# by hand`` (modules that only slow tests
reach).
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

DURATION = re.compile(r"^([0-9.]+)s (call|setup|teardown)\s+(\S+)")
TIME = re.compile(r"wall=([0-9.]+) user=([0-9.]+) sys=([0-9.]+)")


def function_of(nodeid: str) -> str:
    """``tests/test_x.py::test_f[param]`` → ``tests/test_x.py::test_f``."""
    return nodeid.split("[", 1)[0]


def _read(txt: Path) -> tuple[dict[str, float], float] | None:
    """Estimated idle seconds per test function of one run, and its load factor."""
    m = TIME.search(txt.with_suffix(".time").read_text())
    if m is None:
        return None
    wall, cpu = float(m.group(1)), float(m.group(2)) + float(m.group(3))
    factor = max(1.0, wall / max(cpu, 1e-9))
    seconds: dict[str, float] = defaultdict(float)
    for line in txt.read_text().splitlines():
        d = DURATION.match(line)
        if d:
            seconds[function_of(d.group(3))] += float(d.group(1)) / factor
    return seconds, factor


def measure(directory: Path) -> tuple[dict[str, float], dict[str, float]]:
    """Estimated idle seconds per test function, and the load factor per file.

    ``fast-*.txt`` (``--run-fast``: the whole fast tier in one run) count too: a test that
    carries a shared fixture's set-up there (its first user having moved to the slow tier)
    gets the larger of its two estimates."""
    seconds: dict[str, float] = defaultdict(float)
    load: dict[str, float] = {}
    for txt in sorted(directory.glob("test_*.txt")):
        got = _read(txt)
        if got is None:
            continue
        load[txt.stem] = got[1]
        for name, sec in got[0].items():
            seconds[name] += sec
    for txt in sorted(directory.glob("fast-*.txt")):
        got = _read(txt)
        if got is None:
            continue
        load[txt.stem] = got[1]
        for name, sec in got[0].items():
            seconds[name] = max(seconds.get(name, 0.0), sec)
    return dict(seconds), load


def pinned(path: Path) -> set[str]:
    """The test functions ``tests/fast.txt`` keeps in the fast tier (one per module that the
    fast tier would otherwise not reach: ``--modules``)."""
    if not path.exists():
        return set()
    return {ln.split("#", 1)[0].strip() for ln in path.read_text().splitlines()} - {""}


def choose(seconds: dict[str, float], budget: float,
           pins: set[str] | frozenset[str] = frozenset()) -> list[str]:
    """The test functions to mark slow: the longest first, until the rest fits ``budget``,
    every file keeping its fastest, and the ``pins`` staying."""
    by_file: dict[str, list[str]] = defaultdict(list)
    for name in seconds:
        by_file[name.split("::", 1)[0]].append(name)
    keep = {min(names, key=seconds.__getitem__) for names in by_file.values()} | set(pins)
    total = sum(seconds.values())
    slow = []
    for name in sorted(seconds, key=seconds.__getitem__, reverse=True):
        if total <= budget:
            break
        if name in keep:
            continue
        slow.append(name)
        total -= seconds[name]
    return sorted(slow)


def run_fast(directory: Path) -> None:
    """Run the whole fast tier once (``fast-<n>.txt`` and ``.time``, the next free ``n``)."""
    directory.mkdir(parents=True, exist_ok=True)
    n = 1 + max((int(p.stem.split("-")[1]) for p in directory.glob("fast-*.txt")), default=0)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "pytest", "-m", "not slow", "--durations=0",
                          "-q", "-p", "no:cacheprovider", "-n", "0"], capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    (directory / f"fast-{n}.txt").write_text(out.stdout + out.stderr)
    cpu = after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime
    (directory / f"fast-{n}.time").write_text(
        f"TIME wall={wall:.2f} user={after.ru_utime - before.ru_utime:.2f} "
        f"sys={after.ru_stime - before.ru_stime:.2f} rc={out.returncode}\n")
    print(f"fast tier: {wall:.1f} s wall, {cpu:.1f} s CPU, rc {out.returncode}",
          file=sys.stderr)


def run(directory: Path, files: list[Path]) -> None:
    """Run each test file's fast tier alone and record its durations, wall and CPU time."""
    directory.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, GEARSYM_TIERS_MEASURE="1")
    for path in files:
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        out = subprocess.run([sys.executable, "-m", "pytest", str(path), "-m", "not slow",
                              "--durations=0", "-q", "-p", "no:cacheprovider", "-n", "0"],
                             capture_output=True, text=True, env=env)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        (directory / f"{path.stem}.txt").write_text(out.stdout + out.stderr)
        (directory / f"{path.stem}.time").write_text(
            f"TIME wall={wall:.2f} user={after.ru_utime - before.ru_utime:.2f} "
            f"sys={after.ru_stime - before.ru_stime:.2f} rc={out.returncode}\n")
        print(f"{path}: {wall:.1f} s wall, rc {out.returncode}", file=sys.stderr, flush=True)


def _module_key(path: str | Path) -> str | None:
    """``gearsym/x.py`` or ``derivation/x.py`` of a file, wherever the package was imported
    from (an editable install may map ``gearsym.derivation`` to another checkout's
    ``derivation/``)."""
    parts = Path(path).parts
    for i in range(len(parts) - 1, -1, -1):
        if parts[i] in ("gearsym", "derivation"):
            return "/".join(parts[i:])
    return None


def uncovered(report: dict, root: Path) -> list[str]:
    """Modules of ``gearsym/`` and ``derivation/`` none of whose functions ran, from a
    coverage.py JSON report (``coverage json``) with its ``functions`` per file; a module
    without functions counts when it was imported, one without statements always."""
    ran = {}
    for name, info in report["files"].items():
        funcs = {k: v for k, v in info.get("functions", {}).items() if k}
        key = _module_key(name)
        if key is None:
            continue
        ran[key] = ran.get(key, False) or (
            any(v["summary"]["covered_lines"] > 0 for v in funcs.values()) if funcs
            else info["summary"]["covered_lines"] > 0 or info["summary"]["num_statements"] == 0)
    out = []
    for top in ("gearsym", "derivation"):
        for path in sorted((root / top).rglob("*.py")):
            if "__pycache__" in path.parts:
                continue
            key = path.relative_to(root).as_posix()
            if not ran.get(key, False) and path.read_text().strip():
                out.append(key)
    return out


def _test_of_context(context: str) -> str | None:
    """``tests/test_x.py::test_f`` of a coverage.py ``test_function`` context
    (``test_x.test_f``, ``tests.test_x.TestC.test_m``)."""
    parts = context.split(".")
    for i, part in enumerate(parts):
        if part.startswith("test_") and i + 1 < len(parts):
            return "::".join([f"tests/{part}.py", *parts[i + 1:]])
    return None


def reached_by(report: dict) -> dict[str, set[str]]:
    """Per module (``gearsym/x.py``), the test functions that ran one of its functions, from
    a coverage.py JSON report with contexts (``dynamic_context = test_function``,
    ``coverage json --show-contexts``); a subprocess's lines carry no test."""
    out: dict[str, set[str]] = defaultdict(set)
    for name, info in report["files"].items():
        key = _module_key(name)
        contexts = info.get("contexts", {})
        if key is None or not contexts:
            continue
        for fname, f in info.get("functions", {}).items():
            if not fname:
                continue
            for line in f["executed_lines"]:
                for ctx in contexts.get(str(line), []):
                    test = _test_of_context(ctx)
                    if test:
                        out[key].add(test)
    return dict(out)


def pins_for(reach: dict[str, set[str]], seconds: dict[str, float]) -> dict[str, str]:
    """For every module, the cheapest test function that reaches it (a module that a pinned
    test already reaches needs no other)."""
    pins: dict[str, str] = {}
    chosen: set[str] = set()
    for module in sorted(reach, key=lambda m: len(reach[m])):   # the rarest first
        tests = reach[module]
        if tests & chosen:
            continue
        best = min(tests, key=lambda t: (seconds.get(t, float("inf")), t))
        chosen.add(best)
        pins[module] = best
    return pins


def modules(directory: Path, measured: Path | None = None) -> int:
    """Run the fast tier under coverage.py into ``directory`` and list the modules it misses;
    with ``measured`` (a ``--run`` directory) write ``tests/fast.txt``: for every module,
    the cheapest test that reaches it."""
    root = Path(__file__).resolve().parent.parent
    directory = directory.resolve()
    directory.mkdir(parents=True, exist_ok=True)
    rc = directory / "coveragerc"
    rc.write_text("[run]\nparallel = True\npatch = subprocess\n"
                  "dynamic_context = test_function\n"
                  f"data_file = {directory / '.coverage'}\nsource_pkgs = gearsym\n")
    env = dict(os.environ, COVERAGE_RCFILE=str(rc))
    cov = [sys.executable, "-m", "coverage"]
    test = subprocess.run(cov + ["run", "-m", "pytest", "-m", "not slow", "-q",
                                 "-p", "no:cacheprovider", "-n", "0"], cwd=root, env=env)
    subprocess.run(cov + ["combine", "-q"], cwd=root, env=env, check=True)
    subprocess.run(cov + ["json", "-q", "--show-contexts", "-o",
                          str(directory / "coverage.json")], cwd=root, env=env, check=True)
    report = json.loads((directory / "coverage.json").read_text())
    missed = uncovered(report, root)
    for name in missed:
        print(f"not reached by the fast tier: {name}")
    print(f"fast tier: pytest exit code {test.returncode}; {len(missed)} module(s) not reached")
    if measured is not None:
        seconds, _ = measure(measured)
        pins = pins_for(reached_by(report), seconds)
        lines = ["# Test functions kept in the fast tier: for each module of gearsym/ and",
                 "# derivation/, the cheapest test that reaches it (tests/tiers.py --modules)"]
        lines += [f"{t}  # {m}" for m, t in sorted(pins.items(), key=lambda kv: kv[1])]
        fast = root / "tests" / "fast.txt"
        by_hand = [ln for ln in fast.read_text().splitlines()
                   if "# by hand" in ln] if fast.exists() else []
        # a module only slow tests reach has no pin here: keep the ones added by hand
        fast.write_text("\n".join(lines + by_hand) + "\n")
    return 1 if missed or test.returncode else 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("measured", type=Path)
    ap.add_argument("files", nargs="*", type=Path,
                    help="with --run: the test files to measure (default every tests/test_*.py)")
    ap.add_argument("--run", action="store_true",
                    help="measure into MEASURED_DIR instead of choosing")
    ap.add_argument("--run-fast", action="store_true",
                    help="run the whole fast tier once into MEASURED_DIR (fast-<n>.txt): "
                         "choosing again then sees the set-ups that moved")
    ap.add_argument("--modules", action="store_true",
                    help="run the fast tier under coverage.py into MEASURED_DIR and list the "
                         "modules none of whose functions ran")
    ap.add_argument("--budget", type=float, default=60.0,
                    help="estimated idle seconds of the fast tier's tests (default 60: under "
                         "90 s with the collection and the set-ups that move)")
    args = ap.parse_args(argv)
    if args.modules:
        return modules(args.measured, args.files[0] if args.files else None)
    if args.run_fast:
        run_fast(args.measured)
        return 0
    if args.run:
        here = Path(__file__).resolve().parent
        run(args.measured, args.files or sorted(here.glob("test_*.py")))
        return 0
    seconds, load = measure(args.measured)
    slow = choose(seconds, args.budget, pinned(Path(__file__).resolve().parent / "fast.txt"))
    fast = sum(v for k, v in seconds.items() if k not in slow)
    print("# The test functions of the slow tier (python -m pytest -m slow), chosen by "
          "tests/tiers.py")
    print(f"# from the durations of every file's fast tier: {len(seconds)} functions, "
          f"{sum(seconds.values()):.0f} s estimated idle in all, {fast:.0f} s left in the fast "
          f"tier; load factors (wall / CPU) {min(load.values()):.1f} to "
          f"{max(load.values()):.1f}." if load else "# no measurement")
    for name in slow:
        print(f"{name}  # {seconds[name]:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
