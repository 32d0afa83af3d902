"""The sample array of an ensemble's compiled loop: its row count, its allocation, and the rows
a diverged member never wrote.

The loops (``<v>_rk4_ensemble``, ``<v>_rk4_in_ensemble`` and the CasADi backend's) write
member ``m``'s row ``r`` at ``(m * rows + r) * nx``: the states of steps ``0, every,
2 every, …`` and, when ``every`` does not divide ``n_steps``, one more row, the state at
``t_end``, written by the loop for a member that completed every step. The result is the
loop's array itself, ``(members, rows, nx)``; only a diverged member's rows are finished here.
"""

from __future__ import annotations

import numpy as np

__all__ = ["allocate", "count", "finish"]


def count(n_steps: int, every: int) -> int:
    """The rows per member: ``n_steps // every + 1``, one more when ``every`` does not divide
    ``n_steps`` (the final state's)."""
    return n_steps // every + 1 + int(n_steps % every != 0)


def allocate(members: int, n_steps: int, every: int, nx: int) -> np.ndarray:
    """The loop's array, shape ``(members, count(n_steps, every), nx)``, C-contiguous. Not
    filled: the loop writes every row of a member that completes, :func:`finish` the rest."""
    return np.empty((members, count(n_steps, every), nx))


def finish(out: np.ndarray, status: np.ndarray, n_steps: int, every: int) -> np.ndarray:
    """``out`` once the loop has run, NaN in the rows a diverged member never wrote: those
    after its last finite stored state (the loops stop at the first non-finite one,
    ``status`` being the steps completed), the final row included."""
    for m in np.flatnonzero(status < n_steps):
        out[m, int(status[m]) // every + 1:] = np.nan
    return out
