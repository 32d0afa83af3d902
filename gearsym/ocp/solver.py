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
from .replay import replay
from .solution import Solution, Verification
from .transcription import Context, Transcription, transcribe

__all__ = ["OCPSolver", "solve"]

IPOPT_OPTIONS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                 "ipopt.tol": 1e-8, "ipopt.max_iter": 300,
                 "ipopt.mu_strategy": "adaptive"}
SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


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
                 options: dict[str, Any] | None = None, context: Context | None = None) -> None:
        import casadi as ca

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
        res = self.solver(**args)
        wall = time.perf_counter() - t
        st = self.solver.stats()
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
        raw = self.solve_raw(P, guess)
        X, U, q, rate = (np.asarray(v) for v in tr.unpack(raw["x"], P))
        terms = dict(zip(("speed", "mesh", "effort"), q.ravel().tolist(), strict=True))
        terms["rate"] = float(rate.ravel()[0])
        status = raw["status"]
        success = status in SUCCESS
        message = "optimal" if success else f"no optimum ({status})"
        extra: dict[str, Any] = {}
        if not success and pr.rattle_free:
            message, extra["max_feasible_margin"] = self._infeasibility(raw, P)
        sol = Solution(problem=pr, success=success, status=status, message=message,
                       t=pr.boundaries(), u=U.ravel(), x=X.T.copy(), cost=raw["f"],
                       cost_terms=terms,
                       stats={"iterations": raw["iterations"], "solve_s": raw["wall_s"],
                              "build_s": self.build_s, "n_variables": tr.n_vars,
                              "n_constraints": int(len(tr.lbg)), **self.compile_info,
                              **extra},
                       state_names=tuple(ctx.exact.state_names),
                       raw={"guess": {"x0": raw["x"], "lam_x0": raw["lam_x"],
                                      "lam_g0": raw["lam_g"]}})
        if verify:
            sol.verification = verify_solution(ctx, sol)
        return sol

    def _infeasibility(self, raw: dict[str, Any], P: np.ndarray) -> tuple[str, float | None]:
        """Which constraint binds: the largest feasible contact margin (a max-margin NLP)."""
        import casadi as ca

        pr = self.problem
        probe = transcribe(self.ctx, probe=True)
        s = ca.nlpsol("probe", "ipopt", probe.nlp, IPOPT_OPTIONS)
        res = s(p=P, lbx=probe.lbx, ubx=probe.ubx, lbg=probe.lbg, ubg=probe.ubg,
                x0=probe.x_guess(P))
        best = float(np.asarray(res["x"]).ravel()[-1])
        ok = s.stats().get("return_status") in SUCCESS
        g = np.asarray(res["g"]).ravel()[probe.path_index]
        k = int(np.argmin(g))
        when = float(probe.path_times[k]) + pr.t0
        U = np.asarray(probe.unpack(res["x"], P)[1]).ravel()
        at_max = int(np.count_nonzero(U >= self.ctx.T_max * (1 - 1e-6)))
        at_min = int(np.count_nonzero(U <= pr.T_min + 1e-6 * self.ctx.T_max))
        if not ok:
            return (f"infeasible ({raw['status']}); the max-margin problem did not converge "
                    f"either ({s.stats().get('return_status')})"), None
        return (f"infeasible: the contact constraint u >= sigma + margin cannot hold — margin "
                f"{pr.margin:.4g} m requested, at most {best:.4g} m is feasible (max-margin "
                f"problem: the smallest mesh deflection at t = {when:.4g} s; {at_max} of "
                f"{len(U)} intervals at T_max, {at_min} at T_min)"), best


def verify_solution(ctx: Context, sol: Solution) -> Verification:
    """Replay ``sol`` on the exact model and compare (see :class:`Verification`)."""
    pr = ctx.problem
    kw = {"weights": pr.weights, "scales": pr.scales, "omega_op": ctx.omega_op,
          "F_op": ctx.F_op, "Tm_op": ctx.Tm_op, "u_prev": ctx.u_prev, "sigma": ctx.sigma,
          "disturbance": ctx.dist.source}
    rep = replay(ctx.exact, ctx.p_exact, ctx.x0, pr.t0, pr.control_interval, pr.substeps,
                 sol.u, **kw)
    const = replay(ctx.exact, ctx.p_exact, ctx.x0, pr.t0, pr.control_interval, pr.substeps,
                   np.full(pr.intervals, ctx.u_prev), **kw)
    diff = np.abs(sol.x - rep.boundaries)
    i, j = np.unravel_index(int(np.argmax(diff)), diff.shape)
    ref = ctx.x0[None, :] + (rep.t - pr.t0)[:, None] * ctx.vel[None, :]
    dev = rep.x - ref
    rng = np.maximum(np.ptp(dev, axis=0), 1e-300)
    rel = {n: float(diff[:, k].max() / rng[k]) for k, n in enumerate(sol.state_names)}
    tol = 1e-9 * max(1.0, ctx.T_max)
    du = np.diff(np.concatenate([[ctx.u_prev], sol.u]))
    kept_bounds = bool(np.all(sol.u >= pr.T_min - tol) and np.all(sol.u <= ctx.T_max + tol))
    kept_rate = pr.rate_max is None or bool(
        np.all(np.abs(du) <= pr.rate_max * pr.control_interval * (1 + 1e-9) + tol))
    margin = rep.min_contact_margin()
    kept_contact = (not pr.rattle_free) or margin >= pr.margin - 1e-9 * ctx.sigma
    kept = kept_bounds and kept_rate and kept_contact
    if not sol.success:
        msg = "no optimum: the replay is of the solver's last iterate"
    elif kept:
        msg = "holds on the exact model"
    else:
        broken = [n for n, ok in (("torque bounds", kept_bounds), ("rate limit", kept_rate),
                                  ("contact u >= sigma + margin", kept_contact)) if not ok]
        msg = f"holds on the smooth model only: the replay breaks {', '.join(broken)}"
    return Verification(max_state_difference=float(diff[i, j]),
                        worst_state=sol.state_names[j], state_differences=rel,
                        replay_cost=rep.cost, replay_cost_terms=rep.cost_terms,
                        constant_torque_cost=const.cost, min_contact_margin=margin,
                        separations=rep.separations(), constraints_kept=kept,
                        holds_on_exact_model=kept, message=msg, replay=rep)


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
