"""The sample array of an ensemble's compiled loop: allocated once, for the loop's rows and the
final state's row, and finished in place.

The loops write member ``m``'s row ``r`` (the state of step ``r * every``) at
``(m * rows + r) * nx``: ``rows = n_steps // every + 1`` rows per member, back to back. When
``n_steps`` is not a multiple of ``every`` the result has one more row per member, the state at
``t_end``; the loop's rows are then moved apart inside the same memory (the result is
``(members, rows + 1, nx)``) rather than copied into a new array, so a large ensemble's
samples are neither copied nor held twice.
"""

from __future__ import annotations

import numpy as np

__all__ = ["allocate", "finish"]


def allocate(members: int, rows: int, nx: int, final: bool) -> tuple[np.ndarray, np.ndarray]:
    """``(out, loop)``: the result, shape ``(members, rows + final, nx)``, and the loop's
    array, shape ``(members, rows, nx)``, C-contiguous at the start of the same memory. Not
    filled: the loop writes every row of a member that completes, :func:`finish` the rest."""
    flat = np.empty(members * (rows + int(final)) * nx)
    return (flat.reshape(members, rows + int(final), nx),
            flat[: members * rows * nx].reshape(members, rows, nx))


def finish(out: np.ndarray, loop: np.ndarray, X: np.ndarray, status: np.ndarray,
           n_steps: int, every: int) -> np.ndarray:
    """The result of :func:`allocate` once the loop has run: NaN in the rows a diverged member
    never wrote (those after its last finite state: the loops stop at the first non-finite
    one, ``status`` being the steps completed) and, when ``out`` has the final row, the loop's
    rows moved into place and the final states ``X`` (NaN for a diverged member) after them."""
    for m in np.flatnonzero(status < n_steps):
        loop[m, int(status[m]) // every + 1:] = np.nan
    if out.shape[1] == loop.shape[1]:
        return out
    rows, nx = loop.shape[1:]
    flat, size = out.reshape(-1), rows * nx
    # member m moves from m * rows to m * (rows + 1) rows: the last member first, so that no
    # member is overwritten before it has moved (a member may overlap its new place: NumPy
    # copies overlapping slices as if through a buffer)
    for m in range(len(out) - 1, 0, -1):
        flat[m * (size + nx): m * (size + nx) + size] = flat[m * size: (m + 1) * size]
    out[:, rows] = np.where((status >= n_steps)[:, None], X, np.nan)
    return out
