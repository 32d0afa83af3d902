"""The compiled loops in chunks of steps, so that Ctrl-C stops a long run within a fraction of
a second and keeps what was computed.

A ctypes call into a C loop cannot be interrupted: Python handles SIGINT only when the call
returns. The loops take the state to continue from and their contact-statistics accumulators
carry over between calls, so a run of ``n_steps`` is made of calls of at most
:func:`chunk_length` steps (:data:`CHUNK_STEPS`, rounded up to a multiple of the output stride
and of the loops' phasor re-synchronisation, 256 steps, so that every chunk starts on a stored
row and a re-synchronisation step); a run that fits in one chunk is one call, as before. While
a run is in progress a SIGINT only sets a flag (:class:`interrupt_flag`); the flag is looked at
between chunks, and the run stops there with its samples so far
(:class:`~gearsym.errors.Interrupted`).

Each chunk starts at ``t0 + k·dt`` for its first step ``k`` (the time the single call computes
there, to the bit), but counts its steps' times from there: a run longer than one chunk equals
one call over the whole span up to rounding of the step times, not to the bit. Runs of the
same grid are chunked alike (the chunks depend only on ``n_steps`` and ``every``), so an
ensemble member equals the same run alone bit for bit. A loop with a built-in controller is
one call (the controller's state lives inside the call), and so is a loop on the CasADi
backend, whose Python loop Python interrupts by itself.

Measured (gear4, Table 1, ``simulate`` of 10^6 steps with every = 10: four chunks against one
call, interleaved, 15 rounds, load 2–3 on the shared 2-core machine): minima 74.4 ms both,
medians 84 and 88 ms: no difference beyond the noise (a call costs microseconds, a chunk
~10 ms).
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
from collections.abc import Callable
from typing import Any

import numpy as np

from .errors import LoopStopped as Stop

__all__ = ["CHUNK_STEPS", "Stop", "chunk_length", "interrupt_flag", "rows_view", "run_chunks"]

#: steps per call of a compiled loop (~10 ms of gear4's RK4): the longest a Ctrl-C waits
CHUNK_STEPS = 2**18
#: the loops re-synchronise their phasors every this many steps
_RESYNC = 256


def chunk_length(n_steps: int, every: int) -> int:
    """Steps per call for a run of ``n_steps`` stored every ``every`` steps: a multiple of
    ``every`` and of 256 near :data:`CHUNK_STEPS` (``n_steps`` when the run fits in one).

    Parameters
    ----------
    n_steps
        The steps of the run.
    every
        Steps per stored sample.
    """
    unit = math.lcm(max(1, int(every)), _RESYNC)
    n = unit * max(1, round(CHUNK_STEPS / unit))
    return int(n_steps) if n >= n_steps else n


class interrupt_flag(contextlib.AbstractContextManager):  # noqa: N801 - used like a function
    """While active (in the main thread), SIGINT sets :attr:`requested` instead of raising
    KeyboardInterrupt; a second SIGINT raises it at once. Elsewhere it does nothing.

    Attributes
    ----------
    requested : bool
        A SIGINT arrived while the flag was active.
    """

    def __init__(self) -> None:
        self.requested = False
        self._old: Any = None
        self._active = False

    def _handler(self, signum: int, frame: Any) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __enter__(self) -> interrupt_flag:
        if threading.current_thread() is threading.main_thread():
            try:
                self._old = signal.signal(signal.SIGINT, self._handler)
                self._active = True
            except (ValueError, OSError):  # no signals here (embedded interpreters)
                self._active = False
        return self

    def __exit__(self, exc_type: Any, exc: BaseException | None, tb: Any) -> None:
        if self._active:
            signal.signal(signal.SIGINT, self._old)
            self._active = False
            if self.requested and exc is None:
                # a SIGINT during the last chunk (no chunk boundary left to stop at): delivered
                # again to the handler in place now, not lost with this flag
                signal.raise_signal(signal.SIGINT)


def run_chunks(call: Callable[[int, int], tuple[int, int]], n_steps: int, every: int,
               flag: interrupt_flag | None = None) -> tuple[int, int]:
    """Run ``call(first_step, n)`` over ``n_steps`` in chunks; ``call`` returns
    ``(steps done, events)`` of its chunk and stops the run by doing fewer than ``n``
    (a divergence). Returns ``(steps done, events)``.

    Parameters
    ----------
    call
        ``call(first_step, n) -> (steps done, events)``: one chunk of the loop.
    n_steps
        The steps of the run.
    every
        Steps per stored sample.
    flag
        The interrupt flag looked at between chunks (None: not looked at).


    Raises
    ------
    Stop
        ``flag.requested`` between two chunks: the steps done so far (all stored rows of the
        finished chunks are written).
    """
    n = chunk_length(n_steps, every)
    done = events = 0
    while done < n_steps:
        m = min(n, n_steps - done)
        got, ev = call(done, m)
        done += got
        events += ev
        if got < m:
            break
        if flag is not None and flag.requested and done < n_steps:
            raise Stop(done, events)
    return done, events


def rows_view(a: np.ndarray | None, first_step: int, every: int) -> np.ndarray | None:
    """The rows of ``a`` (stored every ``every`` steps) from the one of ``first_step`` on.

    Parameters
    ----------
    a
        An array of stored rows (or None).
    first_step
        The first step of a chunk (a multiple of ``every``).
    every
        Steps per stored sample.
    """
    return None if a is None else a[first_step // every:]
