"""Solve a :class:`~gearsym.ocp.problem.Problem` with IPOPT and verify it on the exact model.

>>> from gearsym.ocp import Problem, solve                      # doctest: +SKIP
>>> sol = solve(Problem.create("gear6", "table1", horizon=2.0, intervals=20))  # doctest: +SKIP
>>> sol.success, sol.verification.max_state_difference          # doctest: +SKIP
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from .compiled import compiled_solver
from .problem import Problem
from .solution import Solution, Verification
from .transcription import Context, Transcription, transcribe

__all__ = ["OCPSolver", "check_size", "solve"]

IPOPT_OPTIONS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                 "ipopt.tol": 1e-8, "ipopt.max_iter": 300,
                 "ipopt.mu_strategy": "adaptive"}
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
#: IPOPT's status when an interrupt (Ctrl-C) stopped it between iterations (inside a
#: function evaluation CasADi reports ``NonIpopt_Exception_Thrown``: :class:`SigintWatch`
#: tells the two apart)
INTERRUPTED = "User_Requested_Stop"


class SigintWatch:
    """Records a SIGINT that arrives while a solver runs (CasADi turns it into an IPOPT
    status — ``User_Requested_Stop`` between iterations, ``NonIpopt_Exception_Thrown``
    inside a function evaluation — and returns): ``with SigintWatch() as w: …; w.fired``.
    The previous handler is called as well (by default it raises KeyboardInterrupt, which is
    how CasADi notices). Outside the main thread it records nothing."""

    def __init__(self) -> None:
        self.fired = False
        self._old: Any = None

    def __enter__(self) -> SigintWatch:
        import signal
        import threading

        if threading.current_thread() is threading.main_thread():
            self._old = signal.getsignal(signal.SIGINT)

            def handler(signum: int, frame: Any) -> None:
                self.fired = True
                if callable(self._old):
                    self._old(signum, frame)
                else:
                    raise KeyboardInterrupt

            signal.signal(signal.SIGINT, handler)
        return self

    def __exit__(self, exc_type: Any, exc: BaseException | None, tb: Any) -> None:
        import signal

        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)
        if self.fired and exc is not None and not isinstance(exc, KeyboardInterrupt):
            # a KeyboardInterrupt raised while CasADi converts a call's arguments comes out of
            # its overload dispatch as NotImplementedError ("Wrong number or type of
            # arguments"): after a Ctrl-C, the error that ends the block is the interrupt
            raise KeyboardInterrupt from None


def interrupted(status: str, watch: SigintWatch) -> bool:
    """Whether a solve that ended with ``status`` was stopped by Ctrl-C."""
    return status == INTERRUPTED or watch.fired
#: rough cost of the NLP per RK4 step of the horizon (interpreted, 20 IPOPT iterations),
#: and bytes per RK4 step (the expression graph, IPOPT's sparse matrices), for the estimate
#: made before any work (gear6, 20 x 25 steps: 2.2 s; memory measured at 200 x 25 steps)
SECONDS_PER_STEP = 5e-3
BYTES_PER_STEP = 40_000


def check_size(problem: Problem, *, force: bool = False, solves: int = 1) -> None:
    """Refuse, before any work, a problem whose NLP cannot fit in memory or would take
    longer than :data:`gearsym.limits.TIME_LIMIT_S` (``solves``: how many times it is
    solved, NMPC).

    Raises
    ------
    ResourceLimitError
        with the estimate; ``force=True`` runs it anyway.
    """
    from ..limits import check_memory, check_time

    steps = problem.intervals * (problem.substeps if problem.transcription == "shooting"
                                 else problem.elements * problem.degree)
    what = (f"an NLP of {problem.intervals} intervals x {steps // problem.intervals} steps"
            + (f", solved {solves} times," if solves > 1 else ""))
    fix = "shorten the horizon, or use fewer intervals or steps"
    seconds = SECONDS_PER_STEP * steps * max(1, min(solves, 1) + 0.05 * (solves - 1))
    check_memory(BYTES_PER_STEP * steps, what, fix, force=force, seconds=seconds)
    check_time(seconds, what, fix, force=force)


class OCPSolver:
    """The parametric NLP of a problem, built once and solved (warm) many times.

    Parameters
    ----------
    problem
        the problem.
    compiled
        compile the NLP's functions to C (cached by content hash); falls back to interpreted.
    plugin
        ``ipopt`` (default) or ``sqpmethod`` (with ``qrqp``; ``max_iter=1`` is a real-time
        iteration).
    options
        extra solver options.
    """

    def __init__(self, problem: Problem, compiled: bool = False, plugin: str = "ipopt",
                 options: dict[str, Any] | None = None, context: Context | None = None,
                 force: bool = False) -> None:
        import casadi as ca

        check_size(problem, force=force)
        self.problem = problem
        self.ctx = context or Context(problem)
        t = time.perf_counter()
        self.tr: Transcription = transcribe(self.ctx, expand=not compiled)
        opts = dict(IPOPT_OPTIONS) if plugin == "ipopt" else {
            "qpsol": "qrqp", "print_header": False, "print_iteration": False,
            "print_time": False, "print_status": False,
            "qpsol_options": {"print_iter": False, "print_header": False,
                              "error_on_fail": False},
            "error_on_fail": False}
        opts.update(options or {})
        self.build_s = time.perf_counter() - t
        if compiled:
            self.solver, self.compile_info = compiled_solver("ocp", plugin, self.tr.nlp, opts)
        else:
            self.solver = ca.nlpsol("ocp", plugin, self.tr.nlp, opts)
            self.compile_info = {"compiled": False, "library": None, "compile_s": 0.0,
                                 "note": "interpreted"}
        self._last: dict[str, Any] | None = None
        self._notes: list[str] | None = None
        self.probe_info: dict[str, Any] = {}

    # ------------------------------------------------------------------ solve
    def solve_raw(self, P: np.ndarray, guess: dict[str, Any] | None = None,
                  lbx: np.ndarray | None = None, ubx: np.ndarray | None = None
                  ) -> dict[str, Any]:
        """One NLP solve at parameters ``P``; ``guess``: ``x0``/``lam_x0``/``lam_g0``."""
        tr = self.tr
        args = {"p": P, "lbx": tr.lbx if lbx is None else lbx,
                "ubx": tr.ubx if ubx is None else ubx, "lbg": tr.lbg, "ubg": tr.ubg,
                "x0": tr.x_guess(P)}
        if guess:
            args.update({k: v for k, v in guess.items() if v is not None})
        t = time.perf_counter()
        with SigintWatch() as watch:
            res = self.solver(**args)
        wall = time.perf_counter() - t
        st = self.solver.stats()
        if interrupted(str(st.get("return_status", "")), watch):
            # CasADi turns Ctrl-C into IPOPT's user stop: an interrupt, not a result
            raise KeyboardInterrupt(f"the NLP solve was stopped after "
                                    f"{st.get('iter_count', '?')} iterations")
        out = {"x": np.asarray(res["x"]).ravel(), "lam_x": np.asarray(res["lam_x"]).ravel(),
               "lam_g": np.asarray(res["lam_g"]).ravel(), "g": np.asarray(res["g"]).ravel(),
               "f": float(res["f"]), "status": str(st.get("return_status", "")),
               "success": bool(st.get("success", False)),
               "iterations": int(st.get("iter_count", -1)), "wall_s": wall}
        self._last = out
        return out

    def solve(self, warm: Solution | dict[str, Any] | None = None,
              verify: bool = True) -> Solution:
        """Solve at the problem's own start and (default) verify on the exact model."""
        ctx, tr, pr = self.ctx, self.tr, self.problem
        P = ctx.parameters()
        guess = None
        if isinstance(warm, Solution):
            guess = warm.raw.get("guess")
        elif isinstance(warm, dict):
            guess = warm
        raw = None
        if pr.rattle_free and guess is None:
            # the largest feasible margin first: an infeasible margin is reported after one
            # NLP with a linear objective instead of IPOPT's restoration phase; a feasible one
            # starts from the max-margin iterate
            probe = self._probe(P)
            self.probe_info = {"max_feasible_margin": probe["largest"],
                               "probe_s": probe["wall_s"]}
            if probe["ok"] and probe["best"] < 0:
                n = len(probe["x"])
                raw = {"x": probe["x"], "lam_x": np.zeros(n), "lam_g": np.zeros(len(tr.lbg)),
                       "f": float("nan"), "status": "Infeasible_Problem_Detected",
                       "iterations": probe["iterations"], "wall_s": probe["wall_s"],
                       "success": False}
                self.probe_info["probe_message"] = probe["message"]
            elif probe["ok"]:
                guess = {"x0": probe["x"]}
        if raw is None:
            raw = self.solve_raw(P, guess)
        X, U, q, rate = (np.asarray(v) for v in tr.unpack(raw["x"], P))
        if not np.isfinite(raw["f"]):
            raw["f"] = float(np.sum(q) + rate.ravel()[0])
        terms = dict(zip(ctx.cost_names, q.ravel().tolist(), strict=True))
        terms["rate"] = float(rate.ravel()[0])
        status = raw["status"]
        success = status in SUCCESS
        message = {"Solve_Succeeded": "optimal",
                   "Solved_To_Acceptable_Level": "acceptable (IPOPT's acceptable tolerances, "
                                                 "not its optimality tolerance)"}.get(
            status, f"no optimum ({status})")
        extra: dict[str, Any] = dict(self.probe_info)
        if "probe_message" in extra:
            message = extra.pop("probe_message")
        elif not success and pr.rattle_free and extra.get("max_feasible_margin") is None:
            message, extra["max_feasible_margin"] = self._infeasibility(raw, P)
        sol = Solution(problem=pr, success=success, status=status, message=message,
                       t=pr.boundaries(), T_m=U.ravel(), x=X.T.copy(), cost=raw["f"],
                       cost_terms=terms,
                       stats={"iterations": raw["iterations"], "solve_s": raw["wall_s"],
                              "build_s": self.build_s, "n_variables": tr.n_vars,
                              "n_constraints": int(len(tr.lbg)), **self.compile_info,
                              "notes": list(self.ctx.notes) + list(self.notes), **extra},
                       state_names=tuple(ctx.exact.state_names),
                       generator_speed=ctx.exact.generator_speed,
                       raw={"guess": {"x0": raw["x"], "lam_x0": raw["lam_x"],
                                      "lam_g0": raw["lam_g"]}})
        if verify:
            sol.verification = verify_solution(ctx, sol)
        return sol

    @property
    def notes(self) -> list[str]:
        """What the step rule says of the prediction's RK4 steps (:mod:`gearsym.ocp.steps`):
        one line per lightly damped mode they leave unresolved."""
        from .steps import step_notes

        if self._notes is None:
            pr = self.problem
            self._notes = [] if pr.transcription != "shooting" else step_notes(
                self.ctx.modes(), pr.control_interval, pr.substeps, "prediction")
        return self._notes

    def _probe(self, P: np.ndarray) -> dict[str, Any]:
        """The max-margin NLP: the largest contact margin any admissible torque keeps
        (``best``), its iterate (``x``, the main NLP's layout), whether it converged
        (``ok``), the message of an infeasible margin and the wall time."""
        import casadi as ca

        pr = self.problem
        t = time.perf_counter()
        probe = transcribe(self.ctx, probe=True)
        s = ca.nlpsol("probe", "ipopt", probe.nlp, IPOPT_OPTIONS)
        with SigintWatch() as watch:
            res = s(p=P, lbx=probe.lbx, ubx=probe.ubx, lbg=probe.lbg, ubg=probe.ubg,
                    x0=probe.x_guess(P))
        st = s.stats()
        if interrupted(str(st.get("return_status", "")), watch):
            raise KeyboardInterrupt("the max-margin NLP was stopped")
        x = np.asarray(res["x"]).ravel()
        best = float(x[-1])
        ok = st.get("return_status") in SUCCESS
        ctx = self.ctx
        g = np.asarray(res["g"]).ravel()[probe.path_index]
        k = int(np.argmin(g))
        when = float(probe.path_times[k]) + pr.t0
        mesh = ctx.mesh_names[int(probe.path_mesh[k])]
        U = np.asarray(probe.unpack(res["x"], P)[1]).ravel()
        at_max = int(np.count_nonzero(U >= ctx.T_max * (1 - 1e-6)))
        at_min = int(np.count_nonzero(U <= pr.T_min + 1e-6 * ctx.T_max))
        uniform = bool(np.all(ctx.margins == ctx.margins[0]))
        largest = float(ctx.margins[0] + best) if uniform else None
        where = (f"the smallest {'mesh deflection' if ctx.n_meshes == 1 else 'margin'} "
                 f"{'' if ctx.n_meshes == 1 else f'({mesh}) '}at t = {when:.4g} s")
        if uniform:
            asked = f"margin {ctx.margins[0]:.4g} m requested, at most {largest:.4g} m"
        else:
            asked = (f"margins {dict(zip(ctx.mesh_names, ctx.margins.tolist(), strict=True))}"
                     f" m requested, short by {-best:.4g} m")
        msg = (f"infeasible: the contact constraint u >= sigma + margin cannot hold — "
               f"{asked} is feasible (max-margin problem: {where}; {at_max} of {len(U)} "
               f"intervals at T_max, {at_min} at T_min)")
        if not uniform:
            msg = msg.replace(" m is feasible", " m")
        return {"best": best if ok else None, "largest": largest if ok else None,
                "ok": ok, "x": x[:-1], "message": msg,
                "status": str(st.get("return_status")), "iterations": int(
                    st.get("iter_count", -1)), "wall_s": time.perf_counter() - t}

    def _infeasibility(self, raw: dict[str, Any], P: np.ndarray) -> tuple[str, float | None]:
        """Which constraint binds: the largest feasible contact margin (a max-margin NLP)."""
        pr = self._probe(P)
        if not pr["ok"]:
            return (f"infeasible ({raw['status']}); the max-margin problem did not converge "
                    f"either ({pr['status']})"), None
        return pr["message"], pr["largest"]


def verify_solution(ctx: Context, sol: Solution) -> Verification:
    """Verify ``sol`` on the converged exact replay (:func:`gearsym.ocp.verify.verify_controls`)."""
    from .verify import verify_controls

    return verify_controls(ctx, sol.T_m, sol.x, success=sol.success)


def solve(problem: Problem, *, compiled: bool = False, warm: Solution | None = None,
          verify: bool = True) -> Solution:
    """Solve ``problem`` with IPOPT (see :class:`OCPSolver`) and verify it on the exact model.

    Parameters
    ----------
    problem
        the problem.
    compiled
        compile the NLP's functions to C through CasADi (cached by content hash).
    warm
        a previous solution of a problem of the same shape: its iterate and multipliers
        start IPOPT.
    verify
        replay on the exact model (default).

    Returns
    -------
    Solution
    """
    solver = OCPSolver(problem, compiled=compiled,
                       options={"ipopt.warm_start_init_point": "yes",
                                "ipopt.warm_start_bound_push": 1e-9,
                                "ipopt.warm_start_mult_bound_push": 1e-9,
                                "ipopt.mu_init": 1e-6} if warm is not None else None)
    return solver.solve(warm=warm, verify=verify)
