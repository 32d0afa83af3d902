"""Floquet analysis of linear T-periodic systems ``x' = A(t)·x``.

Model-independent. The monodromy matrix ``M = Φ(t0 + T)`` is the value after one period of
the fundamental matrix, ``Φ' = A(t)·Φ``, ``Φ(t0) = I``. Its eigenvalues are the Floquet
*multipliers* ``μ``; the system is asymptotically stable iff every ``|μ| < 1``. The Floquet
*exponents* are ``log(μ)/T`` (principal branch; their imaginary parts are defined modulo
``2π/T``).

Three entry points, from most to least work done here:

- :func:`floquet` integrates the monodromy matrix from a Python ``A(t)`` and analyses it;
- :func:`floquet_from_monodromy` analyses a monodromy matrix computed elsewhere (e.g. by the
  generated C variational equations);
- :func:`stability_chart` maps the spectral radius over a 2-D parameter grid; its
  ``monodromy_fn`` argument lets any monodromy routine be plugged in.

Example
-------
>>> import numpy as np
>>> from gearsym.floquet import floquet
>>> def mathieu(t, a=1.5, q=0.1):  # x'' + (a - 2q cos 2t) x = 0, inside a stable band
...     return np.array([[0.0, 1.0], [-(a - 2 * q * np.cos(2 * t)), 0.0]])
>>> floquet(mathieu, np.pi).verdict
'marginal'
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import time
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import scipy.integrate

from .errors import InputError, SimulationError

__all__ = [
    "FloquetResult",
    "StabilityChart",
    "monodromy",
    "floquet",
    "floquet_from_monodromy",
    "stability_chart",
    "load_chart",
]

MatrixFunction = Callable[[float], np.ndarray]

_METHODS = ("rk4", "dop853")
#: default RK4 step: |h·λ_max| ≤ 0.02, a local error of ~(0.02)^5/120 ≈ 3e-11 a step
_RK4_H_LAMBDA = 0.02
_RK4_MIN_STEPS = 100


def _complex_json(z: np.ndarray) -> dict[str, Any]:
    z = np.asarray(z)
    return {"real": z.real.tolist(), "imag": z.imag.tolist()}


def _eval_A(A_of_t: MatrixFunction, t: float, dim: int | None = None) -> np.ndarray:
    a = np.asarray(A_of_t(t), dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or (dim is not None and a.shape[0] != dim):
        raise InputError(f"A(t) must return a square matrix of fixed size, got shape {a.shape}")
    return a


#: RK4 is unstable beyond |h·λ| ≈ 2.8 (2.785 on the negative real axis, 2.83 on the imaginary)
_RK4_H_LAMBDA_MAX = 2.5


def _max_eig_modulus(A_of_t: MatrixFunction, t0: float, period: float) -> float:
    """Largest eigenvalue modulus of A(t) sampled at 16 instants of the period."""
    ts = t0 + period * np.arange(16) / 16
    return max(float(np.max(np.abs(np.linalg.eigvals(_eval_A(A_of_t, t))))) for t in ts)


def monodromy(
    A_of_t: MatrixFunction,
    period: float,
    *,
    n_steps: int | None = None,
    method: str = "rk4",
    rtol: float = 1e-10,
    atol: float | None = None,
    t0: float = 0.0,
) -> np.ndarray:
    """Monodromy matrix of ``x' = A(t)·x`` over one period.

    Parameters
    ----------
    A_of_t : callable
        ``A_of_t(t) -> (n, n) array``, T-periodic.
    period : float
        The period ``T`` > 0.
    n_steps : int, optional
        Fixed steps of classical RK4 (``method="rk4"``). Default: enough that
        ``h·max|eig A(t)| ≤ 0.02`` (sampled at 16 instants), at least 100. The global error
        is ``O(h⁴)``. Fewer steps than keep ``h·max|eig A| ≤ 2.5`` (RK4's stability limit)
        are rejected.
    method : {"rk4", "dop853"}
        Fixed-step RK4 on the matrix ODE, or scipy's adaptive DOP853 with ``rtol``/``atol``.
    rtol, atol : float
        Tolerances of DOP853 (``atol`` defaults to ``rtol/100``; entries of Φ start at 0 or
        1). Ignored by RK4.
    t0 : float
        Start of the period (the multipliers do not depend on it; ``M`` does).

    Returns
    -------
    ndarray, shape (n, n)
        ``Φ(t0 + T)`` with ``Φ(t0) = I``.

    Raises
    ------
    InputError
        Bad arguments, or ``n_steps`` beyond RK4's stability limit.
    SimulationError
        If the integration fails or gives non-finite values (overflow of a violently
        unstable system, or a stiff ``A`` whose eigenvalues the 16 samples missed).
    """
    if not (np.isfinite(period) and period > 0):
        raise InputError(f"period must be a positive finite number, got {period!r}")
    if method not in _METHODS:
        raise InputError(f"method must be one of {_METHODS}, not {method!r}")
    a0 = _eval_A(A_of_t, t0)
    dim = a0.shape[0]
    if method == "rk4":
        lam = _max_eig_modulus(A_of_t, t0, period)
        if n_steps is None:
            n_steps = max(_RK4_MIN_STEPS, int(np.ceil(period * lam / _RK4_H_LAMBDA)))
        n_steps = int(n_steps)
        if n_steps < 1:
            raise InputError(f"n_steps must be at least 1, got {n_steps}")
        if period / n_steps * lam > _RK4_H_LAMBDA_MAX:
            raise InputError(
                f"n_steps={n_steps} is too few: h·max|eig A(t)| = {period / n_steps * lam:.3g} "
                f"> {_RK4_H_LAMBDA_MAX}, where RK4 is unstable "
                f"(use n_steps >= {int(np.ceil(period * lam / _RK4_H_LAMBDA_MAX))})"
            )
        h = period / n_steps
        phi = np.eye(dim)
        a_start = a0
        with np.errstate(over="ignore", invalid="ignore"):  # non-finite Φ is reported below
            for k in range(n_steps):
                t = t0 + k * h
                a_mid = _eval_A(A_of_t, t + 0.5 * h, dim)
                a_end = _eval_A(A_of_t, t0 + (k + 1) * h, dim)
                k1 = a_start @ phi
                k2 = a_mid @ (phi + (0.5 * h) * k1)
                k3 = a_mid @ (phi + (0.5 * h) * k2)
                k4 = a_end @ (phi + h * k3)
                phi = phi + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                a_start = a_end
        if not np.all(np.isfinite(phi)):
            raise SimulationError(
                f"RK4 monodromy is not finite with {n_steps} steps; "
                "increase n_steps or use method='dop853'"
            )
        return phi
    if n_steps is not None:
        raise InputError("n_steps applies to method='rk4' only")
    if not (rtol > 0):
        raise InputError(f"rtol must be positive, got {rtol!r}")

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        return (_eval_A(A_of_t, t, dim) @ y.reshape(dim, dim)).ravel()

    sol = scipy.integrate.solve_ivp(
        rhs,
        (t0, t0 + period),
        np.eye(dim).ravel(),
        method="DOP853",
        rtol=rtol,
        atol=rtol * 1e-2 if atol is None else atol,
        t_eval=[t0 + period],
    )
    if not sol.success or not np.all(np.isfinite(sol.y)):
        raise SimulationError(f"DOP853 monodromy integration failed: {sol.message}")
    return sol.y[:, -1].reshape(dim, dim)


@dataclass(frozen=True)
class FloquetResult:
    """Floquet multipliers and exponents of a periodic linear system.

    Attributes
    ----------
    multipliers : ndarray of complex, shape (n,)
        Eigenvalues of the monodromy matrix, by modulus descending (conjugate pairs: positive
        imaginary part first).
    exponents : ndarray of complex, shape (n,)
        ``log(μ)/T`` in the same order (real part: growth rate per unit time).
    eigenvectors : ndarray of complex, shape (n, n)
        Columns: eigenvectors of the monodromy matrix (Floquet modes at ``t0``).
    spectral_radius : float
        ``max |μ|``.
    verdict : str
        ``"stable"`` (``ρ < 1 − tol``), ``"unstable"`` (``ρ > 1 + tol``) or ``"marginal"``.
    stable : bool
        ``verdict == "stable"``.
    period : float
    monodromy : ndarray, shape (n, n)
    tol : float
        Half width of the marginal band around ``|μ| = 1``.
    """

    multipliers: np.ndarray
    exponents: np.ndarray
    eigenvectors: np.ndarray
    spectral_radius: float
    verdict: str
    stable: bool
    period: float
    monodromy: np.ndarray
    tol: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (complex arrays as ``{"real": [...], "imag": [...]}``)."""
        return {
            "multipliers": _complex_json(self.multipliers),
            "exponents": _complex_json(self.exponents),
            "eigenvectors": _complex_json(self.eigenvectors),
            "spectral_radius": float(self.spectral_radius),
            "verdict": self.verdict,
            "stable": bool(self.stable),
            "period": float(self.period),
            "monodromy": np.asarray(self.monodromy).tolist(),
            "tol": float(self.tol),
        }

    def plot(self, path: str | None = None, ax: Any = None) -> Any:
        """Multipliers in the complex plane with the unit circle. Returns the Axes."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(4.5, 4.5))
        else:
            fig = ax.figure
        phi = np.linspace(0, 2 * np.pi, 361)
        ax.plot(np.cos(phi), np.sin(phi), "k-", lw=0.8)
        mu = self.multipliers
        ax.plot(mu.real, mu.imag, "x", ms=8, mew=2, color="C3")
        r = max(1.1, 1.1 * self.spectral_radius) if np.isfinite(self.spectral_radius) else 1.1
        ax.set_xlim(-r, r)
        ax.set_ylim(-r, r)
        ax.set_aspect("equal")
        ax.axhline(0, color="0.8", lw=0.5)
        ax.axvline(0, color="0.8", lw=0.5)
        ax.set_xlabel("Re μ")
        ax.set_ylabel("Im μ")
        ax.set_title(f"Floquet multipliers: {self.verdict}, ρ = {self.spectral_radius:.6g}")
        if path is not None:
            fig.savefig(path, dpi=120, bbox_inches="tight")
        return ax


def floquet_from_monodromy(M: np.ndarray, period: float, *, tol: float = 1e-6) -> FloquetResult:
    """Floquet multipliers, exponents and verdict from a monodromy matrix.

    Parameters
    ----------
    M : array_like, shape (n, n)
        Monodromy matrix (from :func:`monodromy` or any other integrator).
    period : float
        The period ``T`` > 0.
    tol : float
        Spectral radii within ``tol`` of 1 are ``"marginal"`` (a conservative system, or a
        stability boundary, up to the integration error).

    Returns
    -------
    FloquetResult
    """
    M = np.asarray(M, dtype=float)
    if M.ndim != 2 or M.shape[0] != M.shape[1] or M.shape[0] == 0:
        raise InputError(f"monodromy must be a non-empty square matrix, got shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise InputError("monodromy matrix has non-finite entries")
    if not (np.isfinite(period) and period > 0):
        raise InputError(f"period must be a positive finite number, got {period!r}")
    if not (tol >= 0):
        raise InputError(f"tol must be non-negative, got {tol!r}")
    mu, vecs = np.linalg.eig(M)
    mu = mu.astype(complex)
    modulus = np.abs(mu)
    key_mod = np.round(modulus, 12 - int(np.floor(np.log10(max(modulus.max(), 1e-300)))))
    order = np.lexsort((-mu.imag, -key_mod))
    mu, vecs = mu[order], vecs[:, order].astype(complex)
    with np.errstate(divide="ignore"):
        exponents = np.log(mu) / period
    rho = float(np.max(np.abs(mu)))
    verdict = "stable" if rho < 1 - tol else "unstable" if rho > 1 + tol else "marginal"
    return FloquetResult(
        multipliers=mu,
        exponents=exponents,
        eigenvectors=vecs,
        spectral_radius=rho,
        verdict=verdict,
        stable=verdict == "stable",
        period=float(period),
        monodromy=M,
        tol=float(tol),
    )


def floquet(
    A_of_t: MatrixFunction,
    period: float,
    *,
    n_steps: int | None = None,
    method: str = "rk4",
    rtol: float = 1e-10,
    atol: float | None = None,
    t0: float = 0.0,
    tol: float = 1e-6,
) -> FloquetResult:
    """Floquet analysis of ``x' = A(t)·x``: :func:`monodromy`, then
    :func:`floquet_from_monodromy`. Parameters as there."""
    M = monodromy(A_of_t, period, n_steps=n_steps, method=method, rtol=rtol, atol=atol, t0=t0)
    return floquet_from_monodromy(M, period, tol=tol)


@dataclass(frozen=True)
class StabilityChart:
    """Spectral radius of the monodromy matrix over a 2-D parameter grid.

    Attributes
    ----------
    x_values, y_values : ndarray
        Grid axes.
    spectral_radius : ndarray, shape (len(x_values), len(y_values))
        ``spectral_radius[i, j]`` at ``(x_values[i], y_values[j])`` ("ij" indexing); NaN
        where the monodromy could not be computed.
    tol : float
        Marginal band, as in :class:`FloquetResult`.
    x_label, y_label : str
        Axis names for plots.
    n_failed : int
        Grid points whose monodromy failed (NaN).
    n_pending : int
        Grid points not computed yet (NaN): non-zero only for a chart loaded from the
        checkpoint of an interrupted run.
    """

    x_values: np.ndarray
    y_values: np.ndarray
    spectral_radius: np.ndarray
    tol: float
    x_label: str
    y_label: str
    n_failed: int
    n_pending: int = 0
    #: which points are done and which failed (NaN alone cannot tell them apart)
    done_mask: np.ndarray | None = field(default=None, repr=False, compare=False)
    failed_mask: np.ndarray | None = field(default=None, repr=False, compare=False)

    @property
    def stable(self) -> np.ndarray:
        """Boolean grid: ``spectral_radius < 1 − tol`` (False where NaN)."""
        with np.errstate(invalid="ignore"):
            return self.spectral_radius < 1 - self.tol

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (arrays as lists; NaN stays NaN)."""
        return {
            "x_values": self.x_values.tolist(),
            "y_values": self.y_values.tolist(),
            "spectral_radius": self.spectral_radius.tolist(),
            "tol": float(self.tol),
            "x_label": self.x_label,
            "y_label": self.y_label,
            "n_failed": int(self.n_failed),
            "n_pending": int(self.n_pending),
        }

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the chart to ``path`` (``.npz``; read it back with :func:`load_chart`)."""
        computed = np.isfinite(self.spectral_radius)
        done = self.done_mask if self.done_mask is not None else np.ones_like(computed)
        failed = self.failed_mask if self.failed_mask is not None else done & ~computed
        _write_chart(Path(path), "", self.x_values, self.y_values, self.spectral_radius,
                     done, failed, self.tol, self.x_label, self.y_label)

    def plot(self, path: str | None = None, ax: Any = None) -> Any:
        """Colour map of ``log10 ρ`` (blue stable, red unstable) with the ``|μ| = 1`` contour.

        Returns the Axes.
        """
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.colors import TwoSlopeNorm

        if ax is None:
            fig, ax = plt.subplots(figsize=(6, 4.5))
        else:
            fig = ax.figure
        with np.errstate(divide="ignore", invalid="ignore"):
            z = np.log10(self.spectral_radius).T
        finite = z[np.isfinite(z)]
        lo = float(finite.min()) if finite.size else -1.0
        hi = float(finite.max()) if finite.size else 1.0
        lo, hi = min(lo, -1e-3), max(hi, 1e-3)
        # failed points: grey, distinct from the white of |μ| ≈ 1
        cmap = matplotlib.colormaps["RdBu_r"].with_extremes(bad="0.55")
        mesh = ax.pcolormesh(
            self.x_values,
            self.y_values,
            np.ma.masked_invalid(z),
            shading="nearest",
            cmap=cmap,
            norm=TwoSlopeNorm(vmin=lo, vcenter=0.0, vmax=hi),
        )
        fig.colorbar(mesh, ax=ax, label="log10 spectral radius")
        if finite.size and finite.min() < 0 < finite.max() and min(z.shape) > 1:
            ax.contour(self.x_values, self.y_values, z, levels=[0.0], colors="k", linewidths=1)
        from .units import label

        ax.set_xlabel(label(self.x_label))
        ax.set_ylabel(label(self.y_label))
        failed = int(np.isnan(self.spectral_radius).sum())
        ax.set_title("Floquet stability chart (|μ| = 1 in black"
                     + (f"; grey: {failed} point(s) without a result)" if failed else ")"))
        if path is not None:
            fig.savefig(path, dpi=120, bbox_inches="tight")
        return ax


def stability_chart(
    build_A: Callable[[float, float], Any],
    period_of: Callable[[float, float], float],
    x_values: Sequence[float] | np.ndarray,
    y_values: Sequence[float] | np.ndarray,
    *,
    progress: bool = True,
    n_steps: int | None = None,
    method: str = "rk4",
    rtol: float = 1e-10,
    tol: float = 1e-6,
    monodromy_fn: Callable[[Any, float], np.ndarray] | None = None,
    x_label: str = "x",
    y_label: str = "y",
    checkpoint: str | os.PathLike[str] | None = None,
    checkpoint_key: str = "",
    checkpoint_every: float = 5.0,
) -> StabilityChart:
    """Spectral radius of the monodromy matrix on a grid of two parameters.

    With ``checkpoint`` the chart is saved to that ``.npz`` file while it runs (every
    ``checkpoint_every`` seconds, at the end, and when the run is interrupted or fails), and
    a run that finds a checkpoint of the same chart there resumes from it: the points already
    done are not computed again. The file of a finished run is the chart itself
    (:func:`load_chart`).

    Parameters
    ----------
    build_A : callable
        ``build_A(x, y)`` returns the system at that grid point: by default a callable
        ``A(t)``; with ``monodromy_fn`` anything that function accepts.
    period_of : callable
        ``period_of(x, y)`` returns the period ``T`` at that grid point.
    x_values, y_values : sequence of float
        Grid axes.
    progress : bool
        Show a tqdm progress bar on stderr.
    n_steps, method, rtol
        Passed to :func:`monodromy` (ignored with ``monodromy_fn``).
    tol : float
        Marginal band of the verdict.
    monodromy_fn : callable, optional
        ``monodromy_fn(system, period) -> M``, e.g. a compiled variational integrator.
    x_label, y_label : str
        Axis names for the plot.
    checkpoint : path, optional
        Checkpoint and result file (written atomically).
    checkpoint_key : str
        What else identifies the chart besides the grid, ``tol`` and the integration
        settings (e.g. the model and its parameters): a checkpoint written with another key
        is refused with :class:`~gearsym.errors.InputError`, never mixed in.
    checkpoint_every : float
        Seconds between checkpoint writes.

    Returns
    -------
    StabilityChart
        Points whose integration fails (:class:`~gearsym.errors.SimulationError`, or a
        non-finite monodromy matrix) are NaN and counted in ``n_failed``.
    """
    from tqdm import tqdm

    xs = np.asarray(x_values, dtype=float).ravel()
    ys = np.asarray(y_values, dtype=float).ravel()
    if xs.size == 0 or ys.size == 0:
        raise InputError("x_values and y_values must not be empty")
    default_monodromy = monodromy_fn is None
    if monodromy_fn is None:
        if method not in _METHODS:
            raise InputError(f"method must be one of {_METHODS}, not {method!r}")

        def monodromy_fn(system: Any, period: float) -> np.ndarray:
            return monodromy(system, period, n_steps=n_steps, method=method, rtol=rtol)

    rho = np.full((xs.size, ys.size), np.nan)
    done = np.zeros(rho.shape, dtype=bool)
    failed = np.zeros(rho.shape, dtype=bool)
    path = None if checkpoint is None else Path(checkpoint)
    key = ""
    if path is not None:
        settings = {"grid": [xs.tolist(), ys.tolist()], "tol": float(tol),
                    "labels": [x_label, y_label], "extra": checkpoint_key}
        if default_monodromy:
            settings["integration"] = [method, n_steps, float(rtol)]
        key = hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()
        if path.exists():
            rho, done, failed = _resume_chart(path, key, rho.shape)
            if done.all():
                print(f"{path} holds this chart, complete: nothing to compute", file=sys.stderr)
            elif done.any():
                print(f"resuming {path}: {int(done.sum())} of {done.size} points done",
                      file=sys.stderr)

    def save() -> None:
        if path is not None:
            _write_chart(path, key, xs, ys, rho, done, failed, tol, x_label, y_label)

    save()  # an unwritable checkpoint fails now, not after the first points
    last = time.monotonic()
    try:
        with tqdm(
            total=xs.size * ys.size, initial=int(done.sum()), disable=not progress,
            file=sys.stderr, desc="Floquet",
        ) as bar:
            for i, x in enumerate(xs):
                for j, y in enumerate(ys):
                    if done[i, j]:
                        continue
                    period = float(period_of(x, y))
                    try:
                        M = np.asarray(monodromy_fn(build_A(x, y), period), dtype=float)
                    except SimulationError:
                        M = None
                    ok = M is not None and bool(np.all(np.isfinite(M)))
                    if ok:
                        rho[i, j] = floquet_from_monodromy(M, period, tol=tol).spectral_radius
                    failed[i, j] = not ok
                    done[i, j] = True
                    bar.update(1)
                    if path is not None and time.monotonic() - last > checkpoint_every:
                        save()
                        last = time.monotonic()
    except KeyboardInterrupt:
        if path is None:
            raise
        save()
        raise KeyboardInterrupt(f"{int(done.sum())} of {done.size} points saved in {path}; "
                                "run the same chart again to resume") from None
    except BaseException:
        try:
            save()
        except OSError:
            pass  # the original error is the one to report
        raise
    save()
    return StabilityChart(
        x_values=xs,
        y_values=ys,
        spectral_radius=rho,
        tol=float(tol),
        x_label=x_label,
        y_label=y_label,
        n_failed=int(failed.sum()),
        done_mask=done,
        failed_mask=failed,
    )


_CHART_FORMAT = "gearsym-stability-chart-1"


def _write_chart(path: Path, key: str, xs: np.ndarray, ys: np.ndarray, rho: np.ndarray,
                 done: np.ndarray, failed: np.ndarray, tol: float, x_label: str,
                 y_label: str) -> None:
    """Write a (partial) chart atomically: a temporary file in the same folder, renamed."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as fh:
            np.savez(fh, format=np.array(_CHART_FORMAT), key=np.array(key),
                     x_values=xs, y_values=ys, spectral_radius=rho, done=done, failed=failed,
                     tol=np.array(float(tol)), x_label=np.array(x_label),
                     y_label=np.array(y_label))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _read_chart(path: Path) -> dict[str, Any]:
    try:
        with np.load(path, allow_pickle=False) as f:
            data = {k: f[k] for k in f.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        why = "pickled objects" if "pickled" in str(err) else " ".join(str(err).split())
        raise InputError(f"{path} is not a readable stability chart ({why})") from None
    if str(data.get("format", "")) != _CHART_FORMAT:
        raise InputError(f"{path} is not a gearsym stability chart")
    return data


def _resume_chart(path: Path, key: str,
                  shape: tuple[int, int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    data = _read_chart(path)
    if str(data["key"]) != key or data["spectral_radius"].shape != shape:
        raise InputError(f"{path} holds a different chart (grid, model, parameters or settings); "
                         "remove it or choose another file to start afresh")
    return (data["spectral_radius"].astype(float), data["done"].astype(bool),
            data["failed"].astype(bool))


def load_chart(path: str | os.PathLike[str]) -> StabilityChart:
    """Read a chart written by :meth:`StabilityChart.save` or by a checkpointed
    :func:`stability_chart` (finished or interrupted: ``n_pending`` counts the points an
    interrupted run did not reach).

    Raises
    ------
    InputError
        The file is missing, unreadable or not a stability chart.
    """
    data = _read_chart(Path(path))
    return StabilityChart(
        x_values=data["x_values"].astype(float),
        y_values=data["y_values"].astype(float),
        spectral_radius=data["spectral_radius"].astype(float),
        tol=float(data["tol"]),
        x_label=str(data["x_label"]),
        y_label=str(data["y_label"]),
        n_failed=int(data["failed"].sum()),
        n_pending=int((~data["done"]).sum()),
        done_mask=data["done"].astype(bool),
        failed_mask=data["failed"].astype(bool),
    )
