"""Optimal control and NMPC of the generator torque, every optimum verified on the exact model.

* :class:`Problem` — the problem as data (JSON round trip);
* :func:`solve` / :class:`OCPSolver` — direct multiple shooting (RK4) or Radau collocation,
  IPOPT, warm starts, compiled NLP functions;
* :class:`Solution` with its :class:`Verification`: the replay in C on the exact model;
* :mod:`gearsym.ocp.mpc` — receding-horizon NMPC and real-time iterations.
"""

from .problem import Problem
from .solution import Solution, Verification
from .solver import OCPSolver, solve

__all__ = ["OCPSolver", "Problem", "Solution", "Verification", "solve"]
