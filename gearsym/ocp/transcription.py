"""Transcriptions of a :class:`~gearsym.ocp.problem.Problem` into a parametric NLP.

Both transcriptions share the decision variables' layout idea: states are deviations from a
reference ``x0 + (t − t0)·v_op`` (the operating point's rates, zero for a static equilibrium;
this keeps the large rotation angles of a rotating drivetrain out of the variables), the
controls ``U_k`` are the generator torque per interval. The NLP parameters are
``P = [t0, x0, u_prev, W]`` so that one NLP serves every start of a receding horizon: ``W``
holds the disturbance (the first input, :mod:`gearsym.ocp.disturbance`) at every time the
transcription evaluates the dynamics, so any source — the built-in gust, a table, an IEC
gust — enters the generated ``rhs_in`` the same way and the NLP does not depend on it.

``shooting``
    direct multiple shooting: one node state per interval boundary, the interval integrated
    with ``substeps`` classic RK4 steps (the simulator's scheme) with the cost integrand as
    quadrature states; path constraints at every RK4 step end; ``W``: the disturbance at
    every half step of each interval (``2 substeps + 1`` values).
``collocation``
    direct collocation: ``elements`` finite elements per interval, Radau points of degree
    ``degree``; the cost by the Radau quadrature; path constraints at every collocation point;
    ``W``: the disturbance at every collocation point.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model import Model, load_model
from .disturbance import Disturbance
from .dynamics import dynamics_in, input_names, outputs_in
from .problem import Problem

__all__ = ["Context", "Transcription", "transcribe"]

NQ = 3  # quadrature terms: speed, mesh, effort


def _load(variant: str, options: dict[str, str], switches: dict[str, float]) -> Model:
    """The model of ``variant`` with ``options``: a shipped artifact when one matches (found
    by its manifest options), else derived on demand."""
    from .. import _manifest

    entries = _manifest.manifest()["variants"]
    default = next((e["options"] for e in entries.values()
                    if e["variant"] == variant and entries.get(variant) is e), None)
    if default is not None:
        wanted = {**default, **options}
        for key, e in entries.items():
            if e["variant"] == variant and e["options"] == wanted:
                return load_model(key, switches=switches)
    return load_model(variant, options=options, switches=switches)


class Context:
    """The models, parameter vectors, disturbance and references of a problem (built once).

    ``t_end``: the last start of a receding horizon (NMPC); the disturbance must cover
    ``[t0, t_end + horizon]``. The operating point (start state and cost references) is the
    built-in disturbance's, or that of any other disturbance's value at ``t0``
    (:meth:`~gearsym.ocp.disturbance.Disturbance.operating_params`).
    """

    def __init__(self, problem: Problem, t_end: float | None = None) -> None:
        from ..linear import operating_point

        self.problem = problem
        base = {k: v for k, v in problem.options.items() if k != "backlash"}
        self.smooth: Model = _load(problem.model, {**base, "backlash": "smooth"},
                                   problem.switches)
        self.exact: Model = _load(problem.model, {**base, "backlash": "exact"},
                                  problem.switches)
        self.p_smooth = self.smooth.pack(problem.params)
        self.p_exact = self.exact.pack(problem.params)
        last = max(problem.t0, problem.t0 if t_end is None else t_end) + problem.horizon
        self.dist = Disturbance(problem.disturbance, input_names(self.exact)[0],
                                problem.params, problem.t0, last)
        op = operating_point(self.exact, self.dist.operating_params(problem.params,
                                                                    problem.t0))
        self.op = op
        nx = self.exact.nx
        n = nx // 2
        self.vel = np.zeros(nx)
        if op.is_rotating:
            self.vel[:n] = op.x[n:]
        names = self.exact.state_names
        self.i_w4 = names.index("theta4_dot")
        self.omega_op = -float(op.x[self.i_w4])
        self.F_op = float(op.mesh_force)
        self.Tm_op = float(problem.params["T_m0"])
        self.sigma = float(problem.params["sigma"])
        self.x0 = op.x.copy() if problem.x0 is None else np.asarray(problem.x0, dtype=float)
        if self.x0.shape != (nx,):
            from ..errors import InputError

            raise InputError(f"x0 has {self.x0.size} values, {problem.model} has {nx} states "
                             f"({', '.join(names)})")
        self.u_prev = self.Tm_op if problem.u_prev is None else float(problem.u_prev)
        self.T_max = 3.0 * self.Tm_op if problem.T_max is None else float(problem.T_max)
        outs = self.smooth.output_names
        self.i_u, self.i_F = outs.index("u"), outs.index("mesh_force")
        self.w_offsets = self.disturbance_offsets()

    def parameters(self, t0: float | None = None, x0: np.ndarray | None = None,
                   u_prev: float | None = None) -> np.ndarray:
        """The NLP parameter vector ``[t0, x0, u_prev, W]`` (defaults: the problem's); ``W``
        the disturbance at the transcription's evaluation times after ``t0``."""
        t0 = self.problem.t0 if t0 is None else float(t0)
        return np.concatenate([[t0], self.x0 if x0 is None else x0,
                               [self.u_prev if u_prev is None else u_prev],
                               self.dist(t0 + self.w_offsets)])

    def integrand(self, t: Any, x: Any, u: Any, w_tt: Any) -> tuple[Any, Any]:
        """(cost integrand (3,), mesh deflection) of the smooth model at one point."""
        import casadi as ca

        pr = self.problem
        y = self._out(t, x, ca.vertcat(w_tt, u), self.p_smooth)
        wg = -x[self.i_w4]
        W, S = pr.weights, pr.scales
        L = ca.vertcat(W["speed"] * ((wg - self.omega_op) / S["speed"]) ** 2,
                       W["mesh"] * ((y[self.i_F] - self.F_op) / S["mesh"]) ** 2,
                       W["effort"] * ((u - self.Tm_op) / S["torque"]) ** 2)
        return L, y[self.i_u]

    def functions(self) -> None:
        self._f = dynamics_in(self.smooth)
        self._out = outputs_in(self.smooth)

    def disturbance_offsets(self) -> np.ndarray:
        """The times after ``t0`` at which the transcription evaluates the disturbance, in
        the order of ``W``: per control interval (shooting) or finite element
        (collocation), its half steps or collocation points."""
        pr = self.problem
        if pr.transcription == "shooting":
            return (pr.control_interval * np.arange(pr.intervals)[:, None]
                    + 0.5 * pr.step * np.arange(2 * pr.substeps + 1)[None, :]).ravel()
        he = pr.control_interval / pr.elements
        tau, _, _ = _radau(pr.degree)
        return (he * np.arange(pr.intervals * pr.elements)[:, None]
                + he * tau[1:][None, :]).ravel()


@dataclass
class Transcription:
    """A transcribed problem: the NLP and how to read its solution."""

    nlp: dict[str, Any]
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    x_guess: Any            # callable(P) -> initial guess of the variables
    unpack: Any             # casadi.Function V, P -> (X boundaries nx×(N+1), U, q terms, rate)
    path_index: np.ndarray  # indices into g of the contact constraints
    path_times: np.ndarray  # their times relative to t0
    n_vars: int
    kind: str
    g_blocks: tuple[int, ...] = ()   # entries per control interval of each block of g


def _rk4_step(ctx: Context, h: float) -> Any:
    """SX function (t, x, q, u, w0, wh, w1) -> (x+, q+, mesh deflection at the step end);
    ``w0, wh, w1`` the disturbance at ``t``, ``t + h/2``, ``t + h``."""
    import casadi as ca

    nx = ctx.smooth.nx
    t, x, u = ca.SX.sym("t"), ca.SX.sym("x", nx), ca.SX.sym("u")
    q = ca.SX.sym("q", NQ)
    w0, wh, w1 = ca.SX.sym("w0"), ca.SX.sym("wh"), ca.SX.sym("w1")
    f, p = ctx._f, ctx.p_smooth

    def rhs(tt: Any, xx: Any, wt: Any) -> tuple[Any, Any]:
        L, _ = ctx.integrand(tt, xx, u, wt)
        return f(tt, xx, ca.vertcat(wt, u), p), L

    k1, l1 = rhs(t, x, w0)
    k2, l2 = rhs(t + h / 2, x + h / 2 * k1, wh)
    k3, l3 = rhs(t + h / 2, x + h / 2 * k2, wh)
    k4, l4 = rhs(t + h, x + h * k3, w1)
    xn = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    qn = q + h / 6 * (l1 + 2 * l2 + 2 * l3 + l4)
    _, un = ctx.integrand(t + h, xn, u, w1)
    return ca.Function("rk4_step", [t, x, q, u, w0, wh, w1], [xn, qn, un])


def _shooting_interval(ctx: Context) -> Any:
    """(t_k, x_k, u_k, W_k) -> (x_{k+1}, q over the interval, mesh deflection at each RK4
    step); ``W_k`` the disturbance at the interval's half steps."""
    import casadi as ca

    pr = ctx.problem
    step = _rk4_step(ctx, pr.step)
    nx = ctx.smooth.nx
    t, x, u = ca.MX.sym("t"), ca.MX.sym("x", nx), ca.MX.sym("u")
    W = ca.MX.sym("W", 2 * pr.substeps + 1)
    q = ca.MX.zeros(NQ)
    xs, path = x, []
    for i in range(pr.substeps):
        xs, q, ui = step(t + i * pr.step, xs, q, u, W[2 * i], W[2 * i + 1], W[2 * i + 2])
        path.append(ui)
    return ca.Function("interval", [t, x, u, W], [xs, q, ca.vertcat(*path)])


def _radau(d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Collocation times (0 and the Radau points), derivative matrix C, quadrature B."""
    import casadi as ca

    tau = np.array([0.0, *ca.collocation_points(d, "radau")])
    C = np.zeros((d + 1, d + 1))
    B = np.zeros(d + 1)
    for j in range(d + 1):
        poly = np.poly1d([1.0])
        for r in range(d + 1):
            if r != j:
                poly *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        der = np.polyder(poly)
        C[j] = [der(tau[r]) for r in range(d + 1)]
        B[j] = np.polyint(poly)(1.0)
    return tau, C, B


def _collocation_element(ctx: Context) -> Any:
    """(t_e, x_start, Z (nx×d), u, W_e) -> (defects nx×d, q, mesh deflection at the d
    points); ``W_e`` the disturbance at the d points."""
    import casadi as ca

    pr = ctx.problem
    d, nx = pr.degree, ctx.smooth.nx
    h = pr.control_interval / pr.elements
    tau, C, B = _radau(d)
    t, xs, u = ca.SX.sym("t"), ca.SX.sym("xs", nx), ca.SX.sym("u")
    Z = ca.SX.sym("Z", nx, d)
    W = ca.SX.sym("W", d)
    pts = [xs] + [Z[:, j] for j in range(d)]
    defects, q, path = [], ca.SX.zeros(NQ), []
    for r in range(1, d + 1):
        tr = t + tau[r] * h
        wt = W[r - 1]
        xp = sum(C[j, r] * pts[j] for j in range(d + 1))
        defects.append(h * ctx._f(tr, pts[r], ca.vertcat(wt, u), ctx.p_smooth) - xp)
        L, um = ctx.integrand(tr, pts[r], u, wt)
        q = q + B[r] * h * L
        path.append(um)
    return ca.Function("element", [t, xs, Z, u, W],
                       [ca.vertcat(*defects), q, ca.vertcat(*path)])


def transcribe(ctx: Context, probe: bool = False, expand: bool = True) -> Transcription:
    """The NLP of ``ctx.problem``; ``probe``: maximise the contact margin instead (the largest
    feasible margin of a rattle-free problem); ``expand``: the shooting interval as an SX
    function (about 2x faster interpreted; for code generation keep it MX, whose calls keep
    the generated C small)."""
    import casadi as ca

    ctx.functions()
    pr = ctx.problem
    N, H, nx = pr.intervals, pr.control_interval, ctx.smooth.nx
    ctx.w_offsets = ctx.disturbance_offsets()
    nw = len(ctx.w_offsets)
    P = ca.MX.sym("P", 2 + nx + nw)
    t0, x0, u_prev = P[0], P[1:1 + nx], P[1 + nx]
    Wd = P[2 + nx:]
    vel = ca.DM(ctx.vel)
    U = ca.MX.sym("U", N)
    tk = [t0 + k * H for k in range(N + 1)]

    def ref(t: Any) -> Any:
        return x0 + (t - t0) * vel

    g, lbg, ubg = [], [], []
    if pr.transcription == "shooting":
        dX = ca.MX.sym("dX", nx, N)
        V = ca.vertcat(ca.vec(dX), U)
        Xb = ca.horzcat(x0, *[ref(tk[k + 1]) + dX[:, k] for k in range(N)])
        F = _shooting_interval(ctx)
        F = (F.expand() if expand else F).map(N)
        Tk = ca.horzcat(*tk[:N])
        Xe, Q, PATH = F(Tk, Xb[:, :N], U.T, ca.reshape(Wd, 2 * pr.substeps + 1, N))
        g.append(ca.vec(Xe - Xb[:, 1:]))
        ptimes = (np.arange(N)[:, None] * H + pr.step * np.arange(1, pr.substeps + 1)[None, :])
        pathv = ca.vec(PATH)           # column k = interval k: substep order within
        n_per = pr.substeps
    else:
        d, E = pr.degree, pr.elements
        NE = N * E
        he = H / E
        tau, _, _ = _radau(d)
        dZ = ca.MX.sym("dZ", nx, d * NE)
        V = ca.vertcat(ca.vec(dZ), U)
        te = [t0 + e * he for e in range(NE)]
        Zs, starts = [], []
        for e in range(NE):
            Ze = ca.horzcat(*[ref(te[e] + tau[r + 1] * he) + dZ[:, e * d + r]
                              for r in range(d)])
            Zs.append(Ze)
        starts = [x0] + [Zs[e][:, d - 1] for e in range(NE - 1)]
        G = _collocation_element(ctx).map(NE)
        Ue = ca.vec(ca.repmat(U.T, E, 1)).T      # control of each element
        DEF, Q, PATH = G(ca.horzcat(*te), ca.horzcat(*starts), ca.horzcat(*Zs), Ue,
                         ca.reshape(Wd, d, NE))
        g.append(ca.vec(DEF))
        Xb = ca.horzcat(x0, *[Zs[(k + 1) * E - 1][:, d - 1] for k in range(N)])
        ptimes = (np.arange(NE)[:, None] * he + tau[1:][None, :] * he)
        pathv = ca.vec(PATH)
        n_per = d * E
    ndyn = g[0].shape[0]
    blocks = [ndyn // N]
    lbg.append(np.zeros(ndyn))
    ubg.append(np.zeros(ndyn))
    # rate limit
    dU = U - ca.vertcat(u_prev, U[:N - 1])
    if pr.rate_max is not None:
        g.append(dU)
        blocks.append(1)
        lbg.append(np.full(N, -pr.rate_max * H))
        ubg.append(np.full(N, pr.rate_max * H))
    q_terms = ca.sum2(ca.reshape(Q, NQ, -1))
    rate = pr.weights["rate"] * ca.sumsqr(dU / pr.scales["torque"]) / H
    J = ca.sum1(q_terms) + rate
    path_index = np.arange(0)
    s = None
    if pr.rattle_free or probe:
        s = ca.MX.sym("s") if probe else pr.margin
        start = sum(len(a) for a in lbg)
        g.append(pathv - ctx.sigma - s)
        npath = pathv.shape[0]
        lbg.append(np.zeros(npath))
        ubg.append(np.full(npath, np.inf))
        path_index = start + np.arange(npath)
        blocks.append(npath // N)
    if probe:
        V = ca.vertcat(V, s)
        J = -s
    nv = V.shape[0]
    nU = N
    nX = nv - nU - (1 if probe else 0)
    lbx = np.concatenate([np.full(nX, -np.inf), np.full(nU, pr.T_min)]
                         + ([[-np.inf]] if probe else []))
    ubx = np.concatenate([np.full(nX, np.inf), np.full(nU, ctx.T_max)]
                         + ([[np.inf]] if probe else []))
    nlp = {"x": V, "p": P, "f": J, "g": ca.vertcat(*g)}
    unpack = ca.Function("unpack", [V, P], [Xb, U, q_terms, rate])

    u0 = float(np.clip(ctx.u_prev, pr.T_min, ctx.T_max))

    def x_guess(_P: np.ndarray) -> np.ndarray:
        return np.concatenate([np.zeros(nX), np.full(nU, u0)] + ([[0.0]] if probe else []))

    del n_per
    return Transcription(nlp=nlp, lbx=lbx, ubx=ubx, lbg=np.concatenate(lbg),
                         ubg=np.concatenate(ubg), x_guess=x_guess, unpack=unpack,
                         path_index=path_index, path_times=ptimes.ravel(), n_vars=nv,
                         kind=pr.transcription, g_blocks=tuple(blocks))
