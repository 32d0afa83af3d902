"""The CasADi backend: the serialised CasADi functions of a model, and the one Python/CasADi
implementation of the fixed-step loops that stands in for the C ones.

Every loop (trajectory, ensemble member, periodic orbit, monodromy) is the same classic RK4,
built as a CasADi function of one output interval (``every`` steps unrolled) and run in chunks
with ``mapaccum``; a chunk that turns non-finite is redone one step at a time so that the
failing step is named exactly, as the C loops do. Event-accurate RK4 exists in C only.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ModelError
from . import Backend

__all__ = ["CasadiBackend", "load_functions"]

#: output intervals integrated per ``mapaccum`` call
_CHUNK = 1000


@functools.lru_cache(maxsize=32)
def load_functions(path: Path) -> dict[str, Any]:
    """The CasADi functions serialised in ``path`` (``rhs``, ``jac_x``, ``jac_p``, ``out``)."""
    import casadi as ca

    if not path.is_file():
        raise ModelError(f"CasADi artifact missing: {path}")
    d = ca.FileDeserializer(str(path))
    out = {}
    while len(out) < 4:
        try:
            f = d.unpack()
        except RuntimeError:
            break
        out[f.name()] = f
    return out


class CasadiBackend(Backend):
    """The model's CasADi functions (see the module docstring)."""

    name = "casadi"

    def __init__(self, entry: dict[str, Any], directory: Path) -> None:
        super().__init__(entry, directory)
        self.casadi_functions()
        self._loops: dict[tuple[str, float, int], Any] = {}

    # ------------------------------------------------------------------ evaluation
    def rhs(self, t: float, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        return np.asarray(self.casadi_functions()["rhs"](t, x, p), dtype=float).ravel()

    def jac(self, t: float, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        J = self.casadi_functions()["jac_x"](t, x, p)
        return np.asarray(J, dtype=float).reshape(self.nx, self.nx)

    def out(self, t: float, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        return np.asarray(self.casadi_functions()["out"](t, x, p), dtype=float).ravel()

    def outputs(self, t: np.ndarray, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        n = len(t)
        f = self.casadi_functions()["out"].map(n)
        return np.asarray(f(t[None, :], x.T, np.repeat(p[:, None], n, 1)), dtype=float).T

    def mesh_u(self, t0: float, h: float, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        t = t0 + h * np.arange(len(x))
        return self.outputs(t, x, p)[:, self.entry["outputs"].index("u")]

    # ------------------------------------------------------------------ integration
    def _loop(self, kind: str, h: float, every: int) -> Any:
        """CasADi function ``(t, z, p) -> z`` advancing ``every`` RK4 steps of ``kind``
        (``"x"``: the state; ``"var"``: state and variational equations)."""
        key = (kind, h, every)
        fn = self._loops.get(key)
        if fn is not None:
            return fn
        import casadi as ca

        fs = self.casadi_functions()
        nx, np_ = self.nx, self.np
        ts, ps = ca.MX.sym("t"), ca.MX.sym("p", np_)
        if kind == "x":
            zs = ca.MX.sym("z", nx)
            rhs = ca.Function("f", [ts, zs, ps], [fs["rhs"](ts, zs, ps)])
        else:  # z = [x, vec(Phi) row-major]; dPhi/dt = J Phi
            zs = ca.MX.sym("z", nx + nx * nx)
            xs = zs[:nx]
            phi = ca.reshape(zs[nx:], nx, nx).T  # row-major storage
            dphi = ca.mtimes(fs["jac_x"](ts, xs, ps), phi)
            rhs = ca.Function("f", [ts, zs, ps],
                              [ca.vertcat(fs["rhs"](ts, xs, ps), ca.reshape(dphi.T, -1, 1))])
        k1 = rhs(ts, zs, ps)
        k2 = rhs(ts + h / 2, zs + h / 2 * k1, ps)
        k3 = rhs(ts + h / 2, zs + h / 2 * k2, ps)
        k4 = rhs(ts + h, zs + h * k3, ps)
        step = ca.Function("step", [ts, zs, ps], [zs + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
        acc = zs
        for k in range(every):
            acc = step(ts + k * h, acc, ps)
        fn = (step, ca.Function("row", [ts, zs, ps], [acc]))
        self._loops[key] = fn
        return fn

    def _integrate(self, kind: str, t0: float, h: float, n_steps: int, every: int,
                   z: np.ndarray, p: np.ndarray, out: np.ndarray | None) -> int:
        """RK4 of ``kind`` as the C loops do it: rows of ``every`` steps into ``out``, the
        remainder after the last whole row, ``z`` updated in place; returns steps done."""
        step, row = self._loop(kind, h, every)
        rows = n_steps // every
        if out is not None:
            out[0] = z
        done_rows = 0
        while done_rows < rows:
            m = min(_CHUNK, rows - done_rows)
            seq = row.mapaccum("seq", m, [1], [0])
            tgrid = t0 + h * every * (done_rows + np.arange(m))
            res = np.asarray(seq(tgrid[None, :], z, np.repeat(p[:, None], m, 1)), dtype=float)
            res = res.reshape(len(z), m).T
            finite = np.all(np.isfinite(res), axis=1)
            if not finite.all():
                k = int(np.argmin(finite))
                if out is not None:
                    out[done_rows + 1: done_rows + 1 + k] = res[:k]
                if k:
                    z[:] = res[k - 1]
                return (done_rows + k) * every + self._steps(
                    step, t0 + h * every * (done_rows + k), h, every, z, p)
            if out is not None:
                out[done_rows + 1: done_rows + 1 + m] = res
            z[:] = res[-1]
            done_rows += m
        rest = n_steps - rows * every
        return rows * every + self._steps(step, t0 + h * rows * every, h, rest, z, p)

    @staticmethod
    def _steps(step: Any, t: float, h: float, n: int, z: np.ndarray, p: np.ndarray) -> int:
        """``n`` single steps from ``z`` (in place); stops at the first non-finite state."""
        for j in range(n):
            z[:] = np.asarray(step(t + j * h, z, p), dtype=float).ravel()
            if not np.all(np.isfinite(z)):
                return j
        return n

    def rk4(self, t0: float, h: float, n_steps: int, every: int, x: np.ndarray,
            p: np.ndarray, out: np.ndarray | None) -> int:
        return self._integrate("x", t0, h, n_steps, max(1, every), x, p, out)

    def rk4_events(self, t0: float, h: float, n_steps: int, every: int, x: np.ndarray,
                   p: np.ndarray, out: np.ndarray | None) -> tuple[int, int]:
        raise ModelError("rk4-events needs the C backend (no working C compiler): use "
                         "method 'rk4' with a smaller dt, or 'dop853'")

    def rk4_ensemble(self, t0: float, h: float, n_steps: int, every: int, X: np.ndarray,
                     P: np.ndarray, out: np.ndarray, status: np.ndarray,
                     n_threads: int) -> None:
        for m in range(len(X)):
            status[m] = self.rk4(t0, h, n_steps, every, X[m], P[m], out[m])

    def monodromy(self, t0: float, period: float, n_steps: int, x: np.ndarray,
                  p: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
        nx = self.nx
        z = np.concatenate([np.asarray(x, dtype=float), np.eye(nx).ravel()])
        done = self._integrate("var", t0, period / n_steps, n_steps, 1, z, p, None)
        return z[:nx].copy(), z[nx:].reshape(nx, nx).copy(), done
