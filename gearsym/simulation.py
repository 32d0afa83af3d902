"""Time integration: fixed-step RK4 in C (single runs and ensembles) and adaptive references.

>>> import gearsym
>>> model = gearsym.load_model("gear4")                              # doctest: +SKIP
>>> run = gearsym.simulate(model, gearsym.load_params("table1"),
...                        t_end=200.0, dt=0.01, every=10)              # doctest: +SKIP
>>> run.x.shape, run.signal("u").shape                                 # doctest: +SKIP
((2001, 8), (2001,))

Methods
-------
``rk4``         classic RK4 in C, the whole trajectory in one call (no Python per step);
``rk4-events``  RK4 whose steps are split where the mesh deflection crosses ±sigma (contact
                loss, impact), located on the step's Hermite interpolant;
``dop853``, ``radau``, ``rk45``   SciPy ``solve_ivp`` with error control (Radau uses the
                generated Jacobian);
``cvodes``      CasADi's CVODES integrator on the CasADi functions.

A run that becomes non-finite raises :class:`~gearsym.errors.SimulationError` naming the step,
the time and the offending states; ``err.result`` holds the samples computed until then.
"""

from __future__ import annotations

import csv
import ctypes
import json
import time
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InputError, ModelError, SimulationError
from .model import Model, load_model
from .units import label

_DP = ctypes.POINTER(ctypes.c_double)
_LP = ctypes.POINTER(ctypes.c_long)
METHODS = ("rk4", "rk4-events", "dop853", "radau", "rk45", "cvodes")


def _ptr(a: np.ndarray) -> Any:
    return a.ctypes.data_as(_DP)


@dataclass
class Run:
    """A simulated trajectory.

    Attributes
    ----------
    t : ndarray, shape (n,)
        sample times [s].
    x : ndarray, shape (n, nx)
        states at those times, columns named ``state_names``.
    model : str
        artifact name of the model.
    params : dict
        parameter values used (physical parameters and switches).
    method, dt : str, float
        integrator and its step (``nan`` for adaptive methods).
    success : bool
        False when the run stopped early (``message`` says why).
    """

    t: np.ndarray
    x: np.ndarray
    state_names: tuple[str, ...]
    model: str
    params: dict[str, float]
    method: str = "rk4"
    dt: float = float("nan")
    success: bool = True
    message: str = ""
    stats: dict[str, Any] = field(default_factory=dict)
    _signals: dict[str, np.ndarray] | None = field(default=None, repr=False)
    _model: Model | None = field(default=None, repr=False)
    #: the mesh deflection u at every step of a fixed-step run, for contact diagnostics that
    #: do not miss what happens between the stored samples (8 bytes per step)
    _u_steps: np.ndarray | None = field(default=None, repr=False)

    # ------------------------------------------------------------------ signals
    def _load_model(self) -> Model:
        if self._model is None:
            self._model = load_model(self.model)
        return self._model

    def _outputs(self) -> dict[str, np.ndarray]:
        if self._signals is None:
            m = self._load_model()
            p = np.array([self.params[n] for n in m.param_names])
            self._signals = m.outputs(self.t, self.x, p) if len(self.t) else {}
        return self._signals

    @property
    def signal_names(self) -> tuple[str, ...]:
        """Every signal :meth:`signal` knows: states, model outputs and ``contact``."""
        m = self._load_model()
        return tuple(self.state_names) + tuple(m.output_names) + ("contact",)

    def signal(self, name: str) -> np.ndarray:
        """A state column, a model output (``u``, ``mesh_force``, …) or ``contact`` (+1/0/−1)."""
        if name in self.state_names:
            return self.x[:, self.state_names.index(name)]
        if name == "contact":
            from .contact import contact_state

            return contact_state(self.signal("u"), self.params["sigma"])
        outs = self._outputs()
        if name in outs:
            return outs[name]
        raise InputError(f"unknown signal {name!r} (known: {', '.join(self.signal_names)})")

    @property
    def speeds(self) -> np.ndarray:
        """The rates q̇ (the second half of the state)."""
        return self.x[:, self.x.shape[1] // 2:]

    def u_steps(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(t, u)`` at every integration step of a fixed-step run, or None (adaptive
        methods, runs too long to keep every step, CSV files)."""
        if self._u_steps is None:
            return None
        return self.t[0] + self.dt * np.arange(len(self._u_steps)), self._u_steps

    def contact(self, discard: float = 0.0) -> Any:
        """Contact diagnostics (:func:`gearsym.contact.contact_diagnostics`) of the run.

        For fixed-step runs every integration step is analysed, not only the stored samples,
        so that no contact loss or impact between samples is missed (``resolution`` of the
        result says what was analysed).
        """
        from .contact import contact_diagnostics

        steps = self.u_steps()
        t, u = steps if steps is not None else (self.t, self.signal("u"))
        return contact_diagnostics(t, u, self.params["sigma"], discard=discard)

    def spectrum(self, name: str, discard: float = 0.0, **kw: Any) -> Any:
        """Amplitude spectrum of a signal (uniform sampling required; a shorter last interval,
        which ends the record at ``t_end``, is left out)."""
        from .spectra import amplitude_spectrum

        y = self.signal(name)
        dts = np.diff(self.t)
        if len(dts) > 1 and dts[-1] < dts[0] * (1 - 1e-9):
            dts, y = dts[:-1], y[:-1]
        if len(dts) == 0 or not np.allclose(dts, dts[0], rtol=1e-9, atol=0):
            raise InputError("the spectrum needs uniformly sampled data (use a fixed-step run)")
        return amplitude_spectrum(y, float(dts[0]), discard=discard, **kw)

    # ------------------------------------------------------------------ I/O
    def to_dict(self, samples: bool = True) -> dict[str, Any]:
        d: dict[str, Any] = {
            "model": self.model, "method": self.method, "dt": self.dt,
            "success": self.success, "message": self.message, "n_samples": len(self.t),
            "t_start": float(self.t[0]) if len(self.t) else None,
            "t_end": float(self.t[-1]) if len(self.t) else None,
            "state_names": list(self.state_names), "params": dict(self.params),
            "final_state": dict(zip(self.state_names, map(float, self.x[-1]), strict=True))
            if len(self.t) else {},
            "stats": self.stats,
        }
        if samples:
            d["t"] = self.t.tolist()
            d["x"] = self.x.tolist()
        return d

    def save(self, path: str | Path) -> Path:
        """Save to ``.npz`` (everything) or ``.csv`` (t and the states, named columns)."""
        path = Path(path)
        meta = self.to_dict(samples=False)
        if path.suffix == ".npz":
            steps = self.u_steps()
            extra = {} if steps is None else {"u_steps": steps[1]}
            np.savez_compressed(path, t=self.t, x=self.x, meta=json.dumps(meta), **extra)
        elif path.suffix == ".csv":
            with open(path, "w", newline="") as fh:
                fh.write("# gearsym run " + json.dumps(meta) + "\n")
                w = csv.writer(fh)
                w.writerow(["t", *self.state_names])
                for ti, xi in zip(self.t, self.x, strict=True):
                    w.writerow([repr(float(ti)), *(repr(float(v)) for v in xi)])
        else:
            raise InputError(f"cannot save to {path.name!r}: use a .npz or .csv file name")
        return path

    def plot(self, path: str | Path | None = None, signals: Sequence[str] | None = None) -> Any:
        """Time series of a few signals (default: θ̇1, θ̇4, u, contact)."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        names = list(signals) if signals else ["theta1_dot", "theta4_dot", "u", "mesh_force"]
        fig, axes = plt.subplots(len(names), 1, sharex=True, figsize=(8, 1.8 * len(names)))
        axes = np.atleast_1d(axes)
        for ax, n in zip(axes, names, strict=True):
            ax.plot(self.t, self.signal(n), lw=0.8)
            ax.set_ylabel(label(n))
            ax.grid(alpha=0.3)
            if n == "u":
                s = self.params["sigma"]
                ax.axhline(s, color="k", ls=":", lw=0.7)
                ax.axhline(-s, color="k", ls=":", lw=0.7)
        axes[-1].set_xlabel("t [s]")
        axes[0].set_title(f"{self.model} ({self.method}, dt={self.dt:g})")
        fig.tight_layout()
        if path is not None:
            fig.savefig(path, dpi=120)
            plt.close(fig)
        return fig


def load_run(path: str | Path) -> Run:
    """Read a run saved by :meth:`Run.save` (``.npz`` or ``.csv``)."""
    path = Path(path)
    if path.is_dir():
        raise InputError(f"{path} is a directory, not a run file")
    if not path.is_file():
        raise InputError(f"no such file: {path}")
    try:
        if path.suffix == ".npz":
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z["meta"]))
                t, x = z["t"], z["x"]
                u_steps = z["u_steps"] if "u_steps" in z.files else None
        elif path.suffix == ".csv":
            with open(path) as fh:
                first = fh.readline()
                if not first.startswith("# gearsym run "):
                    raise InputError(f"{path} is not a gearsym run (no header line)")
                meta = json.loads(first[len("# gearsym run "):])
                data = np.loadtxt(fh, delimiter=",", skiprows=1, ndmin=2)
            t, x = data[:, 0], data[:, 1:]
            u_steps = None
        else:
            raise InputError(f"cannot read {path.name!r}: use a .npz or .csv file")
    except (ValueError, KeyError, OSError, EOFError, zipfile.BadZipFile) as err:
        what = ("not a gearsym run (it holds pickled objects)" if "pickled" in str(err)
                else _one_line(err))
        raise InputError(f"cannot read run {path}: {what}") from None
    if x.ndim != 2 or t.shape != (x.shape[0],) or len(meta.get("state_names", ())) != x.shape[1]:
        raise InputError(f"cannot read run {path}: inconsistent shapes t {t.shape}, x {x.shape}")
    return Run(t, x, tuple(meta["state_names"]), meta["model"], meta["params"],
               meta.get("method", "rk4"), meta.get("dt", float("nan")), meta.get("success", True),
               meta.get("message", ""), meta.get("stats", {}), _u_steps=u_steps)


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split()) or type(err).__name__


# ---------------------------------------------------------------------------------------------
def _resolve_model(model: Model | str) -> Model:
    return load_model(model) if isinstance(model, str) else model


def _x0(model: Model, x0: Any) -> np.ndarray:
    if x0 is None:
        return np.zeros(model.nx)
    if isinstance(x0, Mapping):
        unknown = sorted(set(x0) - set(model.state_names))
        if unknown:
            raise InputError(f"unknown state(s) {', '.join(unknown)} in x0 "
                             f"(states: {', '.join(model.state_names)})")
        x = np.zeros(model.nx)
        for k, v in x0.items():
            x[model.state_names.index(k)] = float(v)
    else:
        x = np.array(x0, dtype=float).ravel()
        if x.shape != (model.nx,):
            raise InputError(f"x0 has {x.size} values; {model.name} has {model.nx} states "
                             f"({', '.join(model.state_names)})")
    if not np.all(np.isfinite(x)):
        raise InputError("x0 must be finite")
    return x


def _check_aero(model: Model, p: np.ndarray, x: np.ndarray) -> None:
    if model.options.get("turbine") == "aero":
        reg = p[model.param_names.index("omega_reg")]
        if reg == 0.0 and x[model.nx // 2] == 0.0:
            raise InputError("the unregularised aerodynamic torque (eq. 4, omega_reg = 0) is "
                             "singular at zero turbine speed: give theta1_dot(0) != 0 or "
                             "omega_reg > 0")


def _param_dict(model: Model, p: np.ndarray) -> dict[str, float]:
    return {n: float(v) for n, v in zip(model.param_names, p, strict=True)}


def _divergence(model: Model, t: np.ndarray, x: np.ndarray, step: int, time_: float,
                bad: np.ndarray, p: np.ndarray, method: str, dt: float) -> SimulationError:
    names = [model.state_names[i] for i in np.flatnonzero(~np.isfinite(bad))]
    run = Run(t, x, model.state_names, model.name, _param_dict(model, p), method, dt, False)
    from .rk4_steps import RK4_STABLE_IMAGINARY, RK4_STABLE_RADIUS

    msg = (f"the state became non-finite at step {step + 1} (t = {time_:.6g} s): "
           f"{', '.join(names)}; {len(t)} samples up to t = {t[-1]:.6g} s kept"
           + ("" if not np.isfinite(dt) else
              "; fixed-step RK4 can be unstable once dt times the fastest natural angular "
              f"frequency exceeds {RK4_STABLE_RADIUS:.3g} ({RK4_STABLE_IMAGINARY:.3g} for an "
              "undamped mode; 'gearsym modes' lists them): try a smaller dt"))
    run.message = msg
    return SimulationError(msg, run)


def simulate(model: Model | str, params: Mapping[str, float] | np.ndarray, t_end: float = 200.0,
             dt: float = 0.01, every: int = 10, x0: Any = None, t0: float = 0.0,
             method: str = "rk4", switches: Mapping[str, float] | None = None,
             rtol: float = 1e-10, atol: float = 1e-12) -> Run:
    """Integrate ``model`` from ``t0`` to ``t_end``.

    Parameters
    ----------
    model
        a :class:`~gearsym.model.Model` or its name.
    params
        parameter mapping (:func:`gearsym.load_params`) or packed vector.
    t_end, dt, every
        end time [s], step [s] (fixed-step methods; the sampling interval of the output is
        ``every * dt`` for all methods), store every ``every``-th state
        and the state at ``t_end``; ``t_end - t0`` must be a whole number of steps ``dt``.
    x0
        initial state: array, mapping name → value, or None (rest, zeros).
    method
        one of ``rk4`` (default), ``rk4-events``, ``dop853``, ``radau``, ``rk45``, ``cvodes``.
    switches
        printed-error switches of ``gear4-paper`` (1 = as printed, 0 = repaired).
    rtol, atol
        tolerances of the adaptive methods.

    Returns
    -------
    Run

    Raises
    ------
    SimulationError
        the state became non-finite; ``err.result`` is the partial :class:`Run`.
    """
    model = _resolve_model(model)
    if method not in METHODS:
        raise InputError(f"unknown method {method!r} (known: {', '.join(METHODS)})")
    n_steps, every = _time_grid(t0, t_end, dt, every)
    p = model.pack(params, switches)
    x = _x0(model, x0)
    _check_aero(model, p, x)
    t_start = time.perf_counter()
    if method in ("rk4", "rk4-events"):
        run = _fixed_step(model, p, x, t0, dt, n_steps, every, method)
    else:
        run = _adaptive(model, p, x, t0, dt, _sample_steps(n_steps, every), method, rtol, atol)
    run.stats["wall_time_s"] = time.perf_counter() - t_start
    return run


#: a fixed-step run stores every step (a transient buffer, for the mesh deflection its contact
#: diagnostics analyse) up to this many bytes; longer runs analyse their samples
_STEPS_BYTES = 256 * 2**20


def _time_grid(t0: float, t_end: float, dt: float, every: int) -> tuple[int, int]:
    """``(n_steps, every)`` of a run from ``t0`` to ``t_end`` in steps of ``dt``; refuses a
    span that is not a whole number of steps (the run would silently end elsewhere)."""
    for name, v in (("t_end", t_end), ("dt", dt), ("t0", t0)):
        if not np.isfinite(v):
            raise InputError(f"{name} must be finite, got {v!r}")
    if dt <= 0:
        raise InputError(f"dt must be positive, got {dt!r}")
    if t_end <= t0:
        raise InputError(f"t_end ({t_end}) must be after t0 ({t0})")
    if int(every) != every or every < 1:
        raise InputError(f"every must be a positive integer, got {every!r}")
    every = int(every)
    return _n_steps(t0, t_end, dt), every


def _n_steps(t0: float, t_end: float, dt: float) -> int:
    span = t_end - t0
    ratio = span / dt
    if not np.isfinite(ratio) or ratio > 2**53:
        raise InputError(f"(t_end - t0)/dt = {ratio:g} steps: too many (dt = {dt:g} s)")
    n = int(round(ratio))
    if n < 1:
        raise InputError(f"t_end - t0 = {span:g} s is shorter than one step dt = {dt:g} s")
    if abs(n * dt - span) > 1e-9 * span:
        raise InputError(f"t_end - t0 = {span:g} s is not a whole number of steps of "
                         f"dt = {dt:g} s ({ratio:.6g}): choose t_end = {t0 + n * dt:g}, "
                         f"or a dt that divides the span")
    return n


def _sample_steps(n_steps: int, every: int) -> np.ndarray:
    """Step indices of the stored samples: 0, every, 2·every, …, and always the last step."""
    idx = np.arange(0, n_steps + 1, every)
    return idx if idx[-1] == n_steps else np.append(idx, n_steps)


def _fixed_step(model: Model, p: np.ndarray, x: np.ndarray, t0: float, dt: float,
                n_steps: int, every: int, method: str) -> Run:
    idx = _sample_steps(n_steps, every)
    keep_all = model.backend == "c" and (n_steps + 1) * model.nx * 8 <= _STEPS_BYTES
    k = 1 if keep_all else every  # the stride the integrator stores
    # the integrator stores 1 + n_steps // k rows; one more for the final state if needed
    out = np.empty((n_steps // k + 1 + (n_steps % k > 0), model.nx))
    xw = x.copy()
    stats: dict[str, Any] = {"n_steps": n_steps}
    if model.backend == "c":
        if method == "rk4":
            done = model.cfunc("rk4")(t0, dt, n_steps, k, _ptr(xw), _ptr(p), _ptr(out))
        else:
            nev = ctypes.c_long(0)
            done = model.cfunc("rk4_events")(t0, dt, n_steps, k, _ptr(xw), _ptr(p),
                                             _ptr(out), ctypes.byref(nev))
            stats["n_events"] = int(nev.value)
    else:
        if method == "rk4-events":
            raise ModelError("rk4-events needs the C backend (no working C compiler)")
        whole = n_steps - n_steps % every
        done = _casadi_rk4(model, p, xw, t0, dt, whole, every, out[: whole // every + 1])
        if done == whole < n_steps:  # the last, shorter output interval
            tail = np.empty((2, model.nx))
            rest = n_steps - whole
            done += _casadi_rk4(model, p, xw, t0 + whole * dt, dt, rest, rest, tail)
    finished = done >= n_steps
    if keep_all:
        steps = idx[idx <= done]
        # every = 1: the samples are the buffer itself (no copy of a large run)
        x_out = out[: done + 1] if every == 1 else out[steps]
    else:
        steps = idx[idx <= (done if finished else done - done % every)]
        x_out = out[: len(steps)]
        if finished and n_steps % every:
            x_out[-1] = xw  # the final state, after the last whole output interval
    t = t0 + dt * steps
    if not finished:
        raise _divergence(model, t, x_out, done, t0 + (done + 1) * dt, xw, p, method, dt)
    u_steps = None
    if keep_all:  # u at every step (the full states are not kept: 8 bytes a step, not 8 nx)
        u_steps = np.empty(len(out))
        model.cfunc("mesh_u_n")(len(out), t0, dt, _ptr(out), _ptr(p), _ptr(u_steps))
    return Run(t, x_out, model.state_names, model.name, _param_dict(model, p), method, dt,
               stats=stats, _model=model, _u_steps=u_steps)


def _casadi_rk4(model: Model, p: np.ndarray, x: np.ndarray, t0: float, dt: float,
                n_steps: int, every: int, out: np.ndarray) -> int:
    """Fixed-step RK4 on the CasADi functions (the no-compiler fallback), ``every`` at a time."""
    import casadi as ca

    f = model.casadi_functions()["rhs"]
    ts, xs, ps = ca.MX.sym("t"), ca.MX.sym("x", model.nx), ca.MX.sym("p", model.np)
    k1 = f(ts, xs, ps)
    k2 = f(ts + dt / 2, xs + dt / 2 * k1, ps)
    k3 = f(ts + dt / 2, xs + dt / 2 * k2, ps)
    k4 = f(ts + dt, xs + dt * k3, ps)
    step = ca.Function("step", [ts, xs, ps], [xs + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)])
    # one output row = `every` steps, unrolled by mapaccum over a time grid
    tt, xx = ca.MX.sym("t"), ca.MX.sym("x", model.nx)
    acc = xx
    for k in range(every):
        acc = step(tt + k * dt, acc, ps)
    row = ca.Function("row", [tt, xx, ps], [acc])
    rows = out.shape[0] - 1
    out[0] = x
    chunk = 1000
    done_rows = 0
    while done_rows < rows:
        m = min(chunk, rows - done_rows)
        seq = row.mapaccum("seq", m, [1], [0])
        tgrid = t0 + dt * every * (done_rows + np.arange(m))
        # mapaccum accumulates input 1 (x); t and p are mapped/broadcast
        res = np.asarray(seq(tgrid[None, :], out[done_rows], np.repeat(p[:, None], m, 1)))
        res = res.reshape(model.nx, m).T
        finite = np.all(np.isfinite(res), axis=1)
        if not finite.all():
            k = int(np.argmin(finite))
            out[done_rows + 1: done_rows + 1 + k] = res[:k]
            # redo the bad output interval one step at a time: the step that went non-finite
            xk = out[done_rows + k].copy()
            t_k = t0 + dt * every * (done_rows + k)
            for j in range(every):
                xk = np.asarray(step(t_k + j * dt, xk, p), dtype=float).ravel()
                if not np.all(np.isfinite(xk)):
                    break
            x[:] = xk
            return (done_rows + k) * every + j
        out[done_rows + 1: done_rows + 1 + m] = res
        done_rows += m
    x[:] = out[-1]
    return n_steps


def _adaptive(model: Model, p: np.ndarray, x: np.ndarray, t0: float, dt: float,
              steps: np.ndarray, method: str, rtol: float, atol: float) -> Run:
    t_eval = t0 + dt * steps
    if method == "cvodes":
        import casadi as ca

        f = model.casadi_functions()["rhs"]
        xs, ps, ts = ca.SX.sym("x", model.nx), ca.SX.sym("p", model.np), ca.SX.sym("t")
        dae = {"x": xs, "p": ps, "t": ts, "ode": f(ts, xs, ps)}
        integ = ca.integrator("ref", "cvodes", dae, float(t_eval[0]), t_eval[1:].tolist(),
                              {"reltol": rtol, "abstol": atol, "max_num_steps": 10_000_000})
        try:
            res = integ(x0=x, p=p)
        except RuntimeError as err:
            raise SimulationError(f"CVODES failed: {str(err).splitlines()[-1]}") from err
        xs_out = np.vstack([x, np.asarray(res["xf"]).T])
        return Run(t_eval, xs_out, model.state_names, model.name, _param_dict(model, p),
                   method, stats={"rtol": rtol, "atol": atol}, _model=model)
    from scipy.integrate import solve_ivp

    nfev = [0]

    def fun(t: float, y: np.ndarray) -> np.ndarray:
        nfev[0] += 1
        return model.rhs(t, y, p)

    kw: dict[str, Any] = {}
    if method == "radau":
        kw["jac"] = lambda t, y: model.jac(t, y, p)
    sol = solve_ivp(fun, (t_eval[0], t_eval[-1]), x, method=method.upper() if method != "radau"
                    else "Radau", t_eval=t_eval, rtol=rtol, atol=atol, **kw)
    xs_out = sol.y.T
    stats = {"rtol": rtol, "atol": atol, "nfev": int(sol.nfev), "njev": int(sol.njev),
             "status": int(sol.status)}
    run = Run(sol.t, xs_out, model.state_names, model.name, _param_dict(model, p), method,
              stats=stats, _model=model)
    if not sol.success or not np.all(np.isfinite(xs_out)):
        run.success = False
        run.message = f"{method} failed: {sol.message}"
        raise SimulationError(run.message, run)
    return run


def solve_reference(model: Model | str, params: Mapping[str, float] | np.ndarray,
                    t_end: float, dt_out: float, x0: Any = None, method: str = "dop853",
                    rtol: float = 1e-12, atol: float = 1e-14,
                    switches: Mapping[str, float] | None = None) -> Run:
    """A tight adaptive reference solution sampled every ``dt_out`` (verification)."""
    model = _resolve_model(model)
    return simulate(model, params, t_end=t_end, dt=dt_out, every=1, x0=x0, method=method,
                    rtol=rtol, atol=atol, switches=switches)


# ---------------------------------------------------------------------------------------------
@dataclass
class EnsembleRun:
    """Many runs of one model integrated together (``x`` has shape (members, n, nx))."""

    t: np.ndarray
    x: np.ndarray
    p: np.ndarray
    status: np.ndarray
    state_names: tuple[str, ...]
    param_names: tuple[str, ...]
    model: str
    dt: float
    stats: dict[str, Any] = field(default_factory=dict)

    def member(self, i: int) -> Run:
        """Member ``i`` as a :class:`Run`."""
        return Run(self.t, self.x[i], self.state_names, self.model,
                   dict(zip(self.param_names, map(float, self.p[i]), strict=True)),
                   "rk4", self.dt, bool(self.status[i] == self.stats.get("n_steps")))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (arrays as lists): status, sample times and final states."""
        return {"model": self.model, "dt": self.dt, "n_members": int(self.x.shape[0]),
                "state_names": list(self.state_names), "status": self.status.tolist(),
                "stats": self.stats, "t": self.t.tolist(),
                "final_states": self.x[:, -1, :].tolist()}


def simulate_ensemble(model: Model | str, params: Sequence[Mapping[str, float]] | np.ndarray,
                      t_end: float = 200.0, dt: float = 0.01, every: int = 10,
                      x0: Any = None, t0: float = 0.0, n_threads: int = 0,
                      switches: Mapping[str, float] | None = None) -> EnsembleRun:
    """Integrate many parameter sets and/or initial states in one C call (RK4, all cores).

    ``params`` is a sequence of mappings, an array (members × np), or one mapping for every
    member; ``x0`` is None, one state for all, or an array (members × nx). The samples are at
    every ``every``-th step and at ``t_end``. Members are integrated in SIMD blocks on
    ``n_threads`` OpenMP threads (0 = all cores); each equals the same run through
    :func:`simulate` bit for bit. Members that diverge have ``status < n_steps``.
    """
    model = _resolve_model(model)
    if model.backend != "c":
        raise ModelError("ensembles need the C backend (no working C compiler)")
    if isinstance(params, np.ndarray) and params.ndim == 2:
        P = np.ascontiguousarray(params, dtype=float)
        if P.shape[1] != model.np:
            raise InputError(f"parameter array has {P.shape[1]} columns, expected {model.np}")
    elif isinstance(params, Mapping):  # one parameter set for every initial state
        n_x0 = 1 if x0 is None or np.ndim(x0) < 2 else len(x0)
        P = np.repeat(model.pack(params, switches)[None, :], n_x0, 0)
    else:
        P = np.array([model.pack(pm, switches) for pm in params])
    nm = P.shape[0]
    if nm < 1:
        raise InputError("an ensemble needs at least one member")
    if x0 is None:
        X = np.zeros((nm, model.nx))
    else:
        X = np.array(x0, dtype=float)
        X = np.repeat(X[None, :], nm, 0) if X.ndim == 1 else X
        if X.shape != (nm, model.nx):
            raise InputError(f"x0 has shape {X.shape}, expected ({nm}, {model.nx})")
    X = np.ascontiguousarray(X)
    n_steps, every = _time_grid(t0, t_end, dt, every)
    rows = n_steps // every + 1
    out = np.full((nm, rows, model.nx), np.nan)
    status = np.zeros(nm, dtype=np.int64)
    t_start = time.perf_counter()
    model.cfunc("rk4_ensemble")(nm, t0, dt, n_steps, every, _ptr(X), _ptr(P), _ptr(out),
                                status.ctypes.data_as(_LP), int(n_threads))
    wall = time.perf_counter() - t_start
    steps = _sample_steps(n_steps, every)
    if n_steps % every:  # the final state, after the last whole output interval
        last = np.where((status >= n_steps)[:, None], X, np.nan)
        out = np.concatenate([out, last[:, None, :]], axis=1)
    t = t0 + dt * steps
    return EnsembleRun(t, out, P, status, model.state_names, model.param_names, model.name, dt,
                       {"n_steps": n_steps, "wall_time_s": wall, "n_threads": n_threads})
