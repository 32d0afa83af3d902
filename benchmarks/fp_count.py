"""Floating-point arithmetic executed by a program: callgrind's per-instruction counts joined
with the program's disassembly.

``valgrind --tool=callgrind --dump-instr=yes`` counts how often every instruction address ran;
``objdump -d`` names the instruction at each address. An instruction is floating-point
arithmetic when its mnemonic is a double-precision add, subtract, multiply, divide, square
root or fused multiply-add, scalar (``sd``) or packed (``pd``); its flops are its lanes (2 for
an ``xmm`` operand, 4 for ``ymm``, 8 for ``zmm``, 1 for scalar) times 2 for a fused one.
Comparisons, selects, sign flips (``xorpd``), moves and conversions are not counted. Only the
instructions of the executable itself are classified (build it with ``-no-pie`` so that the
addresses callgrind reports are those of the disassembly); a libm call is not followed.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

_ARITH = re.compile(r"^v?(add|sub|mul|div|sqrt|max|min)(s|p)d$")
_FMA = re.compile(r"^vf(n?m)(add|sub)(sub|add)?(132|213|231)(s|p)d$")
_LANES = {"%xmm": 2, "%ymm": 4, "%zmm": 8}


def _kind(mnemonic: str, operands: str) -> tuple[int, int] | None:
    """(instructions, flops) of one executed instruction, or None when not FP arithmetic."""
    m = _ARITH.match(mnemonic)
    fused = 1
    if m is None:
        m = _FMA.match(mnemonic)
        fused = 2
    if m is None:
        return None
    if m.groups()[-1] == "s":
        return 1, fused
    lanes = max((n for reg, n in _LANES.items() if reg in operands), default=2)
    return 1, lanes * fused


def disassembly(exe: Path) -> dict[int, tuple[str, str]]:
    """Address → (mnemonic, operands) of every instruction of ``exe``."""
    r = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(exe)], capture_output=True,
                       text=True, check=True)
    out: dict[int, tuple[str, str]] = {}
    row = re.compile(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$")
    for line in r.stdout.splitlines():
        m = row.match(line)
        if m:
            out[int(m.group(1), 16)] = (m.group(2), m.group(3))
    return out


def executed(cg_out: Path) -> dict[int, int]:
    """Address → times executed, from a callgrind file written with ``--dump-instr=yes
    --compress-pos=no`` (self cost only: the inclusive cost line after ``calls=`` is skipped)."""
    counts: dict[int, int] = {}
    skip = False
    for line in cg_out.read_text().splitlines():
        if line.startswith("calls="):
            skip = True
            continue
        if line.startswith("0x"):
            if skip:
                skip = False
                continue
            parts = line.split()
            if len(parts) >= 3:
                addr = int(parts[0], 16)
                counts[addr] = counts.get(addr, 0) + int(parts[2])
    return counts


def fp_counts(exe: Path, cg_out: Path) -> dict[str, int]:
    """``{"fp_instructions", "flops"}`` executed in ``exe`` during the callgrind run."""
    dis = disassembly(exe)
    n_ins = n_flops = 0
    for addr, times in executed(cg_out).items():
        ins = dis.get(addr)
        if ins is None:
            continue
        k = _kind(*ins)
        if k is not None:
            n_ins += k[0] * times
            n_flops += k[1] * times
    return {"fp_instructions": n_ins, "flops": n_flops}


def run_fp_count(exe: Path, args: list[str], out: Path) -> dict[str, int]:
    """Run ``exe args`` under callgrind and count its floating-point arithmetic."""
    r = subprocess.run(["valgrind", "--tool=callgrind", "--dump-instr=yes",
                        "--compress-pos=no", "--compress-strings=no",
                        f"--callgrind-out-file={out}", str(exe), *args],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"valgrind failed on {exe.name}:\n{r.stderr[-3000:]}")
    return fp_counts(exe, out)
