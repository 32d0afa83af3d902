"""``gearsym derive [--check] [--out DIR]``: regenerate generated/ or check that it is fresh."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

from ..errors import GearsymError, InputError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--check", action="store_true",
                        help="do not write: exit 1 and name the stale files if generated/ "
                             "differs from what the derivation produces")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="output directory (default: the checkout's generated/)")
    parser.add_argument("--serial", action="store_true", help="use one process")


def _is_checkout(root: Path) -> bool:
    return (root / "derivation").is_dir() and (root / "pyproject.toml").is_file() \
        and (root / "generated").is_dir()


def _default_out() -> Path:
    """The checkout's ``generated/``: the checkout this gearsym runs from (editable install),
    else the current directory when it is a gearsym checkout."""
    for root in (Path(__file__).resolve().parents[2], Path.cwd()):
        if _is_checkout(root):
            return root / "generated"
    raise InputError("not in a gearsym source checkout (no derivation/, generated/ and "
                     "pyproject.toml here): run from the checkout root or give --out DIR")


def run(args: argparse.Namespace) -> int:
    if os.environ.get("PYTHONHASHSEED") != "0":
        # determinism: no hash-ordered iteration may leak into generated text
        env = dict(os.environ, PYTHONHASHSEED="0")
        # -P: the current directory is not put on sys.path, so that a checkout's source tree
        # (whose gearsym/ lacks the mapped gearsym.derivation) never shadows the installation
        if not args.out:
            _default_out()  # fail here, in one line, outside a checkout
        argv = [sys.executable, "-P", "-m", "gearsym", "derive"]
        argv += ["--out", args.out] if args.out else []
        argv += ["--check"] if args.check else []
        argv += ["--serial"] if args.serial else []
        return subprocess.run(argv, env=env).returncode
    from ..derivation import derive as dv

    out = Path(args.out) if args.out else _default_out()
    t0 = time.perf_counter()
    files = dv.build_artifacts(parallel=1 if args.serial else None,
                               progress=lambda n: print(f"derived {n}", file=sys.stderr))
    dt = time.perf_counter() - t0
    if args.check:
        bad = dv.check(out, files)
        if bad:
            where = f"{out}/" if args.out else "generated/"
            print(f"gearsym: {where} is stale: " + ", ".join(bad), file=sys.stderr)
            print("run 'gearsym derive" + (f" --out {args.out}" if args.out else "")
                  + "' to regenerate", file=sys.stderr)
            return 1
        where = f"{out}/" if args.out else "generated/"
        print(f"{where} is up to date ({len(files)} files, derived in {dt:.1f} s)")
        return 0
    try:
        changed = dv.write(out, files)
    except OSError as err:
        raise GearsymError(f"cannot write {out}: {err}") from err
    print(f"wrote {len(changed)} changed file(s) of {len(files)} to {out} in {dt:.1f} s")
    for c in changed:
        print(f"  {c}")
    return 0
