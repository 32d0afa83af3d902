"""Ctrl-C in ``gearsym ocp`` and ``gearsym mpc``: a SIGINT sent to the running command (its
stderr a terminal, so that it shows its progress and the signal comes while it works) stops
it within a fraction of a second with one line, and ``mpc`` writes the intervals done to
``--out``."""

from __future__ import annotations

import json
import os
import pty
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals and ptys")


def _start(args: list[str], cwd: Path) -> tuple[subprocess.Popen, int]:
    """``gearsym ARGS`` with stderr on a pseudo-terminal (read through the returned fd)."""
    master, slave = pty.openpty()
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "gearsym", *args], cwd=cwd,
                            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=slave,
                            env=env)
    os.close(slave)
    return proc, master


def _read_until(fd: int, proc: subprocess.Popen, marker: str, timeout: float) -> str:
    """What the command writes to the terminal until ``marker`` appears."""
    seen, end = "", time.monotonic() + timeout
    while marker not in seen:
        left = end - time.monotonic()
        if left <= 0 or proc.poll() is not None:
            raise AssertionError(f"{marker!r} not seen (exit {proc.poll()}): {seen[-2000:]!r}")
        ready, _, _ = select.select([fd], [], [], min(left, 0.5))
        if ready:
            try:
                seen += os.read(fd, 4096).decode(errors="replace")
            except OSError:     # the terminal closed: the process ended
                continue
    return seen


def _cpu_seconds(pid: int) -> float:
    """The CPU time (user + system, every thread) process ``pid`` has used so far; the wall
    clock where there is no /proc. The work done after a signal is measured in CPU time, which
    a loaded machine does not stretch."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return time.monotonic()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _interrupt(proc: subprocess.Popen, fd: int) -> tuple[float, float, str]:
    """SIGINT; the CPU seconds the command spent until its one-line message, the wall seconds
    until the process ended, and everything it wrote after the signal."""
    t = time.monotonic()
    cpu0 = _cpu_seconds(proc.pid)
    proc.send_signal(signal.SIGINT)
    rest, said = "", None
    while True:
        ready, _, _ = select.select([fd], [], [], 0.05)
        if ready:
            try:
                chunk = os.read(fd, 4096)
            except OSError:        # the terminal closed: the process ended
                chunk = b""
            rest += chunk.decode(errors="replace")
            if said is None and "gearsym: interrupted" in rest:
                said = _cpu_seconds(proc.pid) - cpu0
            if not chunk:
                break
        elif proc.poll() is not None:
            break
        if time.monotonic() - t > 30:
            proc.kill()
            raise AssertionError(f"still running 30 s after SIGINT: {rest[-2000:]!r}")
    proc.wait(timeout=30)
    os.close(fd)
    return (float("inf") if said is None else said), time.monotonic() - t, rest


def _lines(text: str) -> list[str]:
    """The terminal's text as lines, progress-bar redraws (carriage returns) dropped."""
    out = []
    for line in text.replace("\r\n", "\n").split("\n"):
        line = line.split("\r")[-1].strip()
        if line:
            out.append(line)
    return out


def test_sigint_stops_mpc_and_keeps_the_intervals_done(tmp_path: Path) -> None:
    out = tmp_path / "loop.json"
    proc, fd = _start(["mpc", "--t-end", "60", "--out", str(out)], tmp_path)
    try:
        _read_until(fd, proc, "3/1200", timeout=240)   # inside the closed loop
        said, ended, rest = _interrupt(proc, fd)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    # the work stops and the line is out within a fraction of a second of work; the exit
    # follows when the interpreter has freed the solver's expression graphs
    assert said < 1.0, f"{said:.2f} CPU s from SIGINT to the message"
    assert ended < 15.0, f"{ended:.2f} s from SIGINT to the exit"
    lines = [ln for ln in _lines(rest) if ln.startswith("gearsym:")]
    assert len(lines) == 1, rest
    assert lines[0].startswith("gearsym: interrupted: NMPC stopped after ")
    assert str(out) in lines[0] and "Traceback" not in rest
    saved = json.loads(out.read_text())
    assert saved["partial"] is True
    loop = next(iter(saved["runs"].values()))
    k = len(loop["T_m"])
    assert 3 <= k < 1200                       # the intervals done, not the whole run
    assert f"after {k} of 1200" in lines[0]
    assert loop["stats"]["interrupted"] is True
    assert proc.stdout is not None and proc.stdout.read() == b""


def test_sigint_stops_an_ocp_solve_in_ipopt(tmp_path: Path) -> None:
    out = tmp_path / "ocp.json"
    # 80 intervals x 70 RK4 steps, interpreted: IPOPT works for many seconds
    proc, fd = _start(["ocp", "--horizon", "4", "--intervals", "80", "--out", str(out)],
                      tmp_path)
    try:
        _read_until(fd, proc, "solve (IPOPT)", timeout=240)
        time.sleep(1.0)                          # IPOPT is iterating
        assert proc.poll() is None
        said, ended, rest = _interrupt(proc, fd)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130
    # the work stops and the line is out within a fraction of a second of work; the exit
    # follows when the interpreter has freed the solver's expression graphs
    assert said < 1.0, f"{said:.2f} CPU s from SIGINT to the message"
    assert ended < 15.0, f"{ended:.2f} s from SIGINT to the exit"
    lines = [ln for ln in _lines(rest) if ln.startswith("gearsym:")]
    assert len(lines) == 1, rest
    assert lines[0].startswith("gearsym: interrupted: the NLP solve was stopped after ")
    assert lines[0].endswith("nothing was written") and "Traceback" not in rest
    assert not out.exists()


def test_an_error_after_a_ctrl_c_in_a_watched_block_is_the_interrupt() -> None:
    """CasADi's argument conversion turns a KeyboardInterrupt raised inside it into
    NotImplementedError: after a SIGINT the watch makes that the interrupt; without one the
    error stays what it is."""
    from gearsym.ocp.solver import SigintWatch

    with pytest.raises(KeyboardInterrupt):
        with SigintWatch() as w:
            w.fired = True
            raise NotImplementedError("Wrong number or type of arguments")
    with pytest.raises(NotImplementedError):
        with SigintWatch():
            raise NotImplementedError("Wrong number or type of arguments")


def test_a_sigint_in_the_last_chunk_of_a_run_is_not_lost() -> None:
    """A SIGINT that sets the interrupt flag when no chunk boundary is left reaches the
    handler in place after the flag (here Python's: KeyboardInterrupt)."""
    import signal as sig

    from gearsym.chunks import interrupt_flag

    with pytest.raises(KeyboardInterrupt):
        with interrupt_flag() as f:
            sig.raise_signal(sig.SIGINT)
            assert f.requested
    with interrupt_flag() as f:   # no SIGINT: nothing afterwards
        pass
    assert not f.requested
