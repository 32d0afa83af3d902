"""Per-point dynamics of a sweep: the largest Lyapunov exponent and the response class.

Largest Lyapunov exponent (``lyapunov``, 1/s). From the member's stored state at the first
sample after the transient, ``t_s`` (the first ``t >= t0 + discard``), the exponent is
:func:`gearsym.nonlinear.model_lyapunov` over the whole renormalisation intervals that fit
before ``t_end``: one tangent vector advanced by the backend's variational RK4 in C (the
linearisation of the same RK4 map the state follows), renormalised every ``renorm``
seconds, no tangent transient. It is that function called with the member's parameters and
that state, so a sweep point's exponent equals a standalone call bit for bit (an ensemble
member equals the same single run bit for bit). The backend's variational RK4 advances one
trajectory: the members of a chunk are done one after the other in the chunk's task.

Its convergence estimate: ``lyapunov_stderr`` (block standard error of the local exponents,
ten blocks, NaN with fewer than 20 intervals) and ``lyapunov_spread`` (range of the running
estimate over the second half); ``lyapunov_contact_changes`` counts the intervals over which
the mesh changed contact side (where the gated mesh damping's missing saltation makes the
exponent approximate, see :mod:`gearsym.nonlinear.model`).

Response class (``response_class``: ``equilibrium``, ``periodic``, ``quasi-periodic`` or
``chaotic``, and ``period_multiple``, NaN unless periodic): :func:`gearsym.nonlinear.
classify_response` of the stroboscopic section of the rates at the given period, or at the
excitation period of the point's parameters (:func:`gearsym.nonlinear.excitation_period`), taken on the stored samples
after the transient (exact when the period is a whole number of stored samples, linear
interpolation otherwise), with the point's Lyapunov result as the evidence for a section that
does not recur.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["CLASS_METRICS", "LYAPUNOV_METRICS", "point_dynamics", "point_lyapunov"]

LYAPUNOV_METRICS = {
    "lyapunov": ("float", "largest Lyapunov exponent after the transient", "1/s"),
    "lyapunov_stderr": ("float", "block standard error of the largest Lyapunov exponent",
                        "1/s"),
    "lyapunov_spread": ("float", "range of the running Lyapunov estimate over its second half",
                        "1/s"),
    "lyapunov_contact_changes": ("float", "renormalisation intervals with a change of contact "
                                 "side (the exponent is approximate there)", ""),
}
CLASS_METRICS = {
    "response_class": ("text", "response class (equilibrium, periodic, quasi-periodic, "
                       "chaotic) from the section at the excitation period", ""),
    "period_multiple": ("float", "period of a periodic response in excitation periods", ""),
}


def point_lyapunov(rec: Any, i: int) -> Any:
    """:func:`~gearsym.nonlinear.model_lyapunov` of member ``i`` of the record (see the
    module docstring); returns its :class:`~gearsym.nonlinear.model.ModelLyapunov`."""
    from ..nonlinear.model import model_lyapunov

    ens, spec = rec.ens, rec.spec
    k = rec.k0
    t_s = float(ens.t[k])
    n_avg = math.floor((float(ens.t[-1]) - t_s) / spec.renorm + 1e-9)
    return model_lyapunov(rec.model, np.ascontiguousarray(ens.p[i]),
                          t_end=t_s + n_avg * spec.renorm, dt=ens.dt, renorm=spec.renorm,
                          x0=np.ascontiguousarray(ens.x[i, k]), t0=t_s, n_exponents=1)


def point_class(rec: Any, i: int, lyap: Any) -> tuple[str, float]:
    """Response class and period multiple (NaN unless periodic) of member ``i``."""
    from ..nonlinear.classify import classify_response
    from ..nonlinear.model import excitation_period
    from ..nonlinear.poincare import stroboscopic_section

    ens, model = rec.ens, rec.model
    period = rec.spec.period
    if period is None:
        period = excitation_period(model, model.as_params(np.ascontiguousarray(ens.p[i])))
    half = model.nx // 2
    n = rec.n_uniform   # a shorter last interval would make the samples non-uniform
    section = stroboscopic_section(ens.t[:n], ens.x[i, :n, half:], period,
                                   t0=float(ens.t[0]), discard=rec.spec.discard,
                                   names=model.state_names[half:])
    res = classify_response(section, largest_exponent=lyap)
    return res.label, float(res.period_multiple) if res.period_multiple else math.nan


def point_dynamics(rec: Any, i: int, out: dict[str, np.ndarray]) -> None:
    """Fill the Lyapunov (and, if asked, the class) metrics of point ``i``."""
    lyap = point_lyapunov(rec, i)
    res = lyap.result
    out["lyapunov"][i] = res.largest
    out["lyapunov_stderr"][i] = float(res.stderr[0])
    out["lyapunov_spread"][i] = float(res.spread[0])
    out["lyapunov_contact_changes"][i] = float(lyap.contact_changes)
    if rec.spec.response_class:
        out["response_class"][i], out["period_multiple"][i] = point_class(rec, i, res)
