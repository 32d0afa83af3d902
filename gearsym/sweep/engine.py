"""Run a sweep: points in chunks, one :func:`gearsym.simulate_ensemble` call per chunk, on
Dask (a ``distributed.LocalCluster`` by default, or an existing cluster by address) or
serially, with a checkpoint per finished chunk.

>>> from gearsym.sweep import grid_design, run_sweep
>>> res = run_sweep(grid_design(["beta=0.2:0.6:5", "T_1=10:60:6"]), model="gear4",
...                 params="table1", t_end=20.0, dt=1e-3, every=10, discard=10.0,
...                 out="plane.nc")                                    # doctest: +SKIP
>>> res.dataset["regime"]                                              # doctest: +SKIP

Every point's metrics depend on that point alone (an ensemble member equals the same run alone
bit for bit), so the result does not depend on the chunking, the scheduler or the order in
which chunks finish: a Dask run equals a serial one and a resumed run an uninterrupted one, bit
for bit. The client process writes the checkpoint (workers need no shared file system); the
workers must have the same gearsym installed. The LocalCluster starts worker processes: in a
script, call :func:`run_sweep` under ``if __name__ == "__main__":``.
"""

from __future__ import annotations

import functools
import json
import math
import os
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import GearsymError, InputError
from ..params import Params
from .checkpoint import Checkpoint
from .design import SweepDesign, check_design
from .metrics import MetricSpec, check_spec, ensemble_metrics, extra_metrics, scalar_metric_names

if TYPE_CHECKING:  # pragma: no cover
    from ..model import Model

__all__ = ["SweepError", "SweepOutcome", "compute_chunk", "run_sweep"]

DEFAULT_CHUNK = 32


class SweepError(GearsymError, RuntimeError):
    """A sweep stopped by an error after it started (its finished chunks are kept)."""


@dataclass
class SweepOutcome:
    """What :func:`run_sweep` did.

    Attributes
    ----------
    dataset : xarray.Dataset
        The result (see :func:`gearsym.sweep.result.build_dataset`).
    path : Path or None
        Where it was saved.
    n_points, n_failed : int
        Points of the sweep, and those that failed (diverged or metrics not computable).
    n_computed, n_resumed : int
        Points computed by this call, and points taken from a checkpoint.
    wall_time_s : float
        Wall time of the call.
    """

    dataset: Any
    path: Path | None
    n_points: int
    n_failed: int
    n_computed: int
    n_resumed: int
    wall_time_s: float
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no arrays)."""
        return {"points": self.n_points, "failed": self.n_failed,
                "computed": self.n_computed, "resumed": self.n_resumed,
                "wall_time_s": self.wall_time_s,
                "output": None if self.path is None else str(self.path), **self.extra}


# ---------------------------------------------------------------------------------------------
# the work of one chunk (runs in a Dask worker)
# ---------------------------------------------------------------------------------------------
def _model_spec(model: Any) -> str:
    """How a worker loads ``model`` again (JSON): a shipped artifact by its name, an option
    set derived on demand by its variant and options; with its switches and backend."""
    from .. import _manifest

    shipped = model.name in _manifest.manifest()["variants"]
    return json.dumps({"name": model.name if shipped else model.variant,
                       "options": None if shipped else dict(model.options),
                       "switches": dict(model.switches), "backend": model.backend.name},
                      sort_keys=True)


@functools.lru_cache(maxsize=8)
def _model(spec_json: str) -> Any:
    from ..model import load_model

    spec = json.loads(spec_json)
    return load_model(spec["name"], backend=spec["backend"], options=spec["options"],
                      switches=spec["switches"])


def compute_chunk(task: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """Simulate one chunk (one ensemble call, one thread) and return its metrics.

    ``task`` holds ``model`` (:func:`_model_spec`), ``P`` (points ×
    parameters, ABI order), ``x0``, ``t_end``, ``dt``, ``every``, ``t0``, ``force`` and
    ``spec`` (a :class:`MetricSpec`). With ``spec.twin`` the twins of the points
    (:mod:`gearsym.sweep.twin`) are members of the same ensemble call, after the points.
    """
    from ..simulation import simulate_ensemble

    model, spec = _model(task["model"]), task["spec"]
    P, x0 = task["P"], task["x0"]
    if spec.twin is not None:
        from .twin import twin_states

        X0 = np.zeros((len(P), model.nx)) if x0 is None else np.repeat(
            np.asarray(x0, dtype=float)[None, :], len(P), 0)
        P, x0 = np.vstack([P, P]), np.vstack([X0, twin_states(X0, spec.twin)])
    ens = simulate_ensemble(model, P, t_end=task["t_end"], dt=task["dt"],
                            every=task["every"], x0=x0, t0=task["t0"], n_threads=1,
                            force=task["force"], contact_discard=spec.discard,
                            contact_events=False)
    return ensemble_metrics(ens, spec)


# ---------------------------------------------------------------------------------------------
# checks before anything runs
# ---------------------------------------------------------------------------------------------
def _check_time(t_end: float, dt: float, every: int, t0: float) -> int:
    """Number of steps; the same rules as :func:`gearsym.simulate` (InputError)."""
    for name, v in (("t_end", t_end), ("dt", dt), ("t0", t0)):
        if not (isinstance(v, int | float) and math.isfinite(v)):
            raise InputError(f"{name} must be a finite number, got {v!r}")
    if dt <= 0:
        raise InputError(f"dt must be positive, got {dt!r}")
    if t_end <= t0:
        raise InputError(f"t_end ({t_end}) must be after t0 ({t0})")
    if isinstance(every, bool) or int(every) != every or every < 1:
        raise InputError(f"every must be a positive integer, got {every!r}")
    n = round((t_end - t0) / dt)
    if n < 1 or abs(n * dt - (t_end - t0)) > 1e-9 * (t_end - t0):
        raise InputError(f"t_end - t0 = {t_end - t0:g} s is not a whole number of steps of "
                         f"dt = {dt:g} s")
    return int(n)


def _num(value: Any) -> Any:
    """A number as a float (its JSON form then does not depend on int or float); anything
    else as it is, for :func:`~gearsym.sweep.metrics.check_spec` to refuse."""
    ok = isinstance(value, int | float | np.floating | np.integer) and not isinstance(value, bool)
    return float(value) if ok else value


def _initial_state(x0: Any, names: Sequence[str]) -> np.ndarray | None:
    """``x0`` (None, a mapping name -> value, or values in state order) as a vector."""
    if x0 is None:
        return None
    if isinstance(x0, Mapping):
        unknown = sorted(set(x0) - set(names))
        if unknown:
            raise InputError(f"unknown state(s) {', '.join(unknown)} in x0 "
                             f"(states: {', '.join(names)})")
        return np.array([float(x0.get(n, 0.0)) for n in names])
    x = np.asarray(x0, dtype=float).ravel()
    if x.shape != (len(names),) or not np.isfinite(x).all():
        raise InputError(f"x0 must be {len(names)} finite values ({', '.join(names)})")
    return x


def estimate(n_points: int, n_peaks: int, n_axes: int, chunk: int, rows: int, nx: int,
             ny: int, local_workers: int, n_params: int = 0, n_extra: int = 0,
             twin: bool = False) -> dict[str, int]:
    """Bytes the sweep needs: ``disk`` (checkpoint parts and the result, written once each)
    and ``memory`` (the parameter vectors of every point and the result in the client,
    twice, plus one chunk's trajectories and outputs per local worker; twice the members
    with twins); ``n_extra`` opt-in metrics per point."""
    per_point = 8 * (len(scalar_metric_names()) + 2 * n_peaks + 2 + n_axes + n_extra) + 320
    result = n_points * (per_point + 16 * n_params)
    per_chunk = chunk * rows * (nx + ny + 2) * 8 * 2 * (2 if twin else 1)
    return {"disk": 2 * result + 2**20, "memory": 2 * result + local_workers * per_chunk,
            "result": result, "chunk": per_chunk}


def _check_room(out: Path | None, need: Mapping[str, int], n_points: int, chunk: int,
                workers: int) -> None:
    """Refuse a sweep that would not fit (:mod:`gearsym.limits`, ResourceLimitError)."""
    from .. import limits

    what = f"a sweep of {n_points:,} points"
    if out is not None:
        limits.check_disk(out, need["disk"], what)
    on = f" on {workers} local workers" if workers > 1 else ""
    limits.check_memory(need["memory"], f"{what} (chunks of {chunk} points{on})",
                        "a smaller --chunk, a larger --every or fewer --workers")


# ---------------------------------------------------------------------------------------------
# execution
# ---------------------------------------------------------------------------------------------
def _chunks(todo: np.ndarray, chunk: int) -> list[np.ndarray]:
    return [todo[i:i + chunk] for i in range(0, len(todo), chunk)]


def _serial(tasks: Sequence[dict[str, Any]]) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
    for i, task in enumerate(tasks):
        yield i, compute_chunk(task)


def _dask(tasks: Sequence[dict[str, Any]], client: Any) -> Iterator[tuple[int, Any]]:
    from distributed import as_completed

    futures = [client.submit(compute_chunk, task, pure=False) for task in tasks]
    which = {f.key: i for i, f in enumerate(futures)}
    try:
        for fut in as_completed(futures):
            yield which[fut.key], fut.result()
    finally:
        client.cancel(futures)


def _client(scheduler: str | None, workers: int | None, processes: bool) -> Any:
    import logging

    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            return Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as err:
            raise InputError(f"cannot connect to the Dask scheduler at {scheduler}: "
                             f"{' '.join(str(err).split()) or type(err).__name__}") from None
    n = workers or os.cpu_count() or 1
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                           dashboard_address=None, silence_logs=logging.ERROR)
    return Client(cluster)


def _close(client: Any, own_cluster: bool) -> None:
    cluster = client.cluster if own_cluster else None
    try:
        client.close()
    finally:
        if cluster is not None:
            cluster.close()


def run_sweep(design: SweepDesign, *, model: Model | str = "gear4",
              options: Mapping[str, str] | None = None,
              params: Params | Mapping[str, float] | str = "table1",
              switches: Mapping[str, float] | None = None, backend: str | None = None,
              t_end: float = 20.0, dt: float = 1e-3, every: int = 10, t0: float = 0.0,
              x0: Any = None,
              discard: float = 0.0, peak_signal: str = "theta4_dot", n_peaks: int = 3,
              lyapunov: bool = False, renorm: float | None = None,
              response_class: bool = False, period: float | None = None,
              wohler: float | None = None, f_eq: float = 1.0,
              twin: float | None = None, twin_rtol: float = 1e-2,
              out: str | os.PathLike[str] | None = None, chunk: int | None = None,
              serial: bool = False, scheduler: str | None = None, workers: int | None = None,
              processes: bool = True, resume: bool = False, force: bool = False,
              progress: bool = True,
              on_chunk: Callable[[int], None] | None = None) -> SweepOutcome:
    """Run the sweep ``design`` and return (and with ``out``, save) its result.

    Parameters
    ----------
    design
        From :func:`~gearsym.sweep.grid_design` or :func:`~gearsym.sweep.sample_design`.
    model, options, switches, backend
        A :class:`~gearsym.model.Model`, or a model name with its options, printed-error
        switches and backend (:func:`gearsym.load_model`).
    params
        The base parameter set: a name, a file, a :class:`~gearsym.params.Params` or a
        mapping.
    t_end, dt, every, t0, x0
        Integration of every point (RK4, as :func:`gearsym.simulate_ensemble`).
    discard, peak_signal, n_peaks
        The metrics (:class:`~gearsym.sweep.metrics.MetricSpec`).
    lyapunov, renorm
        The largest Lyapunov exponent per point after the transient, renormalised every
        ``renorm`` seconds (default 100 steps; :mod:`gearsym.sweep.dynamics`).
    response_class, period
        The response class and period multiple per point (computes the exponent too), from
        the stroboscopic section at ``period`` seconds (default: each point's excitation
        period, :func:`gearsym.nonlinear.excitation_period`).
    wohler, f_eq
        Damage-equivalent loads of the mesh force and the shaft torques for this Wöhler
        exponent and equivalent frequency [Hz] (:mod:`gearsym.sweep.loads`).
    twin, twin_rtol
        A twin per point started from a state perturbed by ``twin`` (max-norm), and the
        relative RMS change that flags a point ``sensitive`` (:mod:`gearsym.sweep.twin`).
    out
        ``FILE.nc`` (netCDF through h5netcdf) or ``DIR.zarr``; the checkpoint is
        ``OUT.parts/`` while the sweep runs. None: nothing is written.
    chunk
        Points per ensemble call (default 32).
    serial
        No Dask: the chunks one after the other in this process.
    scheduler, workers, processes
        An existing Dask scheduler's address, or a LocalCluster of ``workers`` (default: one
        per core) one-thread workers, processes (default) or threads.
    resume
        Continue the checkpoint of this sweep; refuses one of another sweep.
    force
        Overwrite ``out``, discard a checkpoint (without ``resume``), skip the disk and memory
        checks (here and in :func:`gearsym.simulate_ensemble`).
    progress
        A progress bar on stderr.
    on_chunk
        Called with the number of chunks finished by this call after each is checkpointed.

    Raises
    ------
    ParameterError, InputError
        Bad definition or settings, an existing output or checkpoint, no room (all before any
        work is done).
    KeyboardInterrupt
        Interrupted: the message says how many chunks were kept and how to resume.
    """
    from .result import artifact_hashes, assemble, build_dataset, check_out_path, save_dataset

    t_start = time.perf_counter()
    from ..model import Model, load_model

    if isinstance(model, Model):
        if options or switches or backend:
            raise InputError("give options, switches and backend to load_model, not with a "
                             "loaded Model")
        base = model
    else:
        base = load_model(model, backend=backend, options=options, switches=switches)
    if isinstance(params, os.PathLike):
        params = os.fspath(params)
    params = base.as_params(params)   # a name, a file, a mapping: validated
    check_design(design, params, base.param_names, base.switch_names)
    n_steps = _check_time(t_end, dt, every, t0)
    if (lyapunov or response_class) and renorm is None:
        renorm = 100 * float(dt)
    dyn = bool(lyapunov or response_class)
    spec = MetricSpec(float(discard), peak_signal, n_peaks, dyn,
                      _num(renorm) if dyn else None, bool(response_class), _num(wohler),
                      _num(f_eq), _num(twin), _num(twin_rtol),
                      _num(period) if response_class else None)
    check_spec(spec, base.state_names + base.output_names, t_end - t0, dt * every, dt)
    if spec.response_class:
        from ..nonlinear.model import excitation_period

        # refused here when the base set has no period; a section needs a few points
        period = spec.period or excitation_period(base, params)
        if t_end - t0 - spec.discard < 2 * period:
            raise InputError(f"--class: the {t_end - t0 - spec.discard:g} s after the transient "
                             f"hold fewer than 2 section periods of {period:g} s: a longer "
                             "--t-end or a shorter --discard")
    if chunk is None:
        chunk = DEFAULT_CHUNK
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise InputError(f"--chunk {chunk!r} must be a whole number >= 1")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise InputError(f"--workers {workers!r} must be a whole number >= 1")
    if scheduler is not None and (serial or workers is not None):
        raise InputError("--scheduler uses an existing cluster: it takes neither --serial "
                         "nor --workers")
    if serial and workers is not None:
        raise InputError("--workers sets the size of the local Dask cluster: not with --serial")
    p_base = base.pack(params)
    x0_arr = _initial_state(x0, base.state_names)
    model_spec = _model_spec(base)
    identity = {
        "format": 1, "model": base.ref.to_dict(), "artifact": base.name,
        "artifacts": artifact_hashes(base), "params": params.to_dict(),
        "design": design.to_dict(),
        "integration": {"t_end": float(t_end), "dt": float(dt), "every": int(every),
                        "t0": float(t0), "n_steps": n_steps,
                        "x0": None if x0_arr is None else x0_arr.tolist()},
        "metrics": spec.to_dict(),
    }
    path = None if out is None else check_out_path(out, force=force)
    ckpt = None if path is None else Checkpoint(f"{path}.parts", identity, design.n_points)
    if ckpt is not None and ckpt.exists() and not resume:
        if not force:
            raise InputError(f"{ckpt.directory} holds the checkpoint of an interrupted sweep: "
                             "add --resume to continue it, or --force to discard it")
        ckpt.remove()
    rows = n_steps // every + 2
    local = 0 if scheduler else (1 if serial else (workers or os.cpu_count() or 1))
    need = estimate(design.n_points, n_peaks, len(design.axes), chunk, rows, base.nx,
                    len(base.output_names), local, base.np, len(extra_metrics(spec)),
                    spec.twin is not None)
    if not force:
        _check_room(path, need, design.n_points, chunk, local)
    if ckpt is not None:
        ckpt.start(resume=resume)
    points = design.points()
    P = np.repeat(p_base[None, :], design.n_points, axis=0)
    for j, name in enumerate(design.names):
        P[:, base.param_names.index(name)] = points[:, j]

    parts = ckpt.load() if (ckpt is not None and resume) else []
    done = np.zeros(design.n_points, dtype=bool)
    for index, _ in parts:
        done[index] = True
    n_resumed = int(done.sum())
    todo = np.flatnonzero(~done)
    blocks = _chunks(todo, chunk)
    tasks = [{"model": model_spec, "P": P[idx], "x0": x0_arr, "t_end": float(t_end),
              "dt": float(dt), "every": int(every), "t0": float(t0), "spec": spec,
              "force": bool(force)} for idx in blocks]

    from tqdm import tqdm

    bar = tqdm(total=design.n_points, initial=n_resumed, unit="pt", desc="sweep",
               file=sys.stderr, disable=not progress, dynamic_ncols=True)
    client = None
    n_chunks = 0
    try:
        try:
            if serial or not tasks:
                results: Iterator[tuple[int, Any]] = _serial(tasks)
            else:
                client = _client(scheduler, workers, processes)
                results = _dask(tasks, client)
            for i, metrics in results:
                if ckpt is not None:
                    ckpt.save(blocks[i], metrics)
                parts.append((blocks[i], metrics))
                n_chunks += 1
                bar.update(len(blocks[i]))
                if on_chunk is not None:
                    on_chunk(n_chunks)
        finally:
            bar.close()
            if client is not None:
                _close(client, own_cluster=scheduler is None)
        metrics_all = assemble(parts, design.n_points, spec)
        ds = build_dataset(design, metrics_all, base, params, identity)
        if path is not None:
            save_dataset(ds, path, force=force)
    except KeyboardInterrupt:
        kept = sum(len(ix) for ix, _ in parts)
        where = (f"kept in {ckpt.directory}: run the same command with --resume to continue"
                 if ckpt is not None else "lost (no output file, so no checkpoint)")
        raise KeyboardInterrupt(f"{kept} of {design.n_points} points {where}") from None
    except Exception as err:
        if ckpt is None:
            raise
        kept = sum(len(ix) for ix, _ in parts)
        raise SweepError(f"the sweep stopped: {' '.join(str(err).split()) or type(err).__name__}"
                         f"; {kept} of {design.n_points} points kept in {ckpt.directory}: run "
                         "the same command with --resume to continue") from err
    if ckpt is not None:
        ckpt.remove()
    n_failed = int(np.count_nonzero(metrics_all["failed"]))
    return SweepOutcome(ds, path, design.n_points, n_failed, int(len(todo)), n_resumed,
                        time.perf_counter() - t_start)
