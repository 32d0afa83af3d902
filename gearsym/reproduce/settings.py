"""Settings of the reproduction and the numerical choices its verdicts must not depend on."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

#: the four models of the reproduction, side by side
VARIANTS = ("gear4-paper", "gear4", "gear4-torsional", "gear6")
#: the models that rotate (no axial spring tied to ground by the no-slip constraint)
ROTATING = ("gear4-torsional", "gear6")
#: the largest RK4 step [s] of each model. gear6 and gear4-torsional have a mesh mode near
#: 50 Hz (omega ~ 330 rad/s with the assumed K_m0): RK4 is unstable for omega*h > 2.83, so they
#: run at h <= 0.002 s (omega*h ~ 0.7) and are sampled on the same output grid as the others.
#: The constrained models (no mesh mode) run at the paper's 0.01 s. The recomputation with
#: dt halved halves every step, and the report measures what it changes.
MAX_STEP = {"gear4-paper": 0.01, "gear4": 0.01, "gear4-torsional": 0.002, "gear6": 0.002}
#: excitations of the paper (a run with all of them off measures the numerical floor)
EXCITATIONS = {"gust (T_0)": "T_0", "transmission error (e_0)": "e_0",
               "mesh-stiffness variation (K_0)": "K_0", "back-EMF (T_j)": "T_j"}


@dataclass
class Settings:
    """Integration and analysis settings of the reproduction (the baseline choices).

    Attributes
    ----------
    t_end, dt, every : float, float, int
        Record length [s], output-grid step unit [s] (each model integrates at
        ``dt / substeps(model)``) and samples every ``every`` steps of ``dt``.
    discard : float
        Transient left out of every spectrum and verdict [s].
    window, alt_window : str
        Baseline and alternative FFT windows.
    rel_height, alt_rel_height : float
        Baseline and alternative peak thresholds (fraction of the largest line).
    """

    t_end: float = 1000.0
    dt: float = 0.01
    every: int = 5
    discard: float = 500.0
    window: str = "hann"
    alt_window: str = "blackman"
    rel_height: float = 1e-5
    alt_rel_height: float = 1e-4

    def __post_init__(self) -> None:
        if not (np.isfinite(self.t_end) and np.isfinite(self.dt) and self.dt > 0
                and self.t_end > self.discard >= 0):
            raise InputError("need t_end > discard >= 0 and dt > 0 (finite)")
        if int(self.every) != self.every or self.every < 1:
            raise InputError(f"every must be a positive integer, got {self.every!r}")
        if not (0 < self.rel_height < 1 and 0 < self.alt_rel_height < 1):
            raise InputError("peak thresholds must be between 0 and 1")
        # the spectra need uniform samples: the record must end on the output grid
        dt_out = self.dt * self.every
        n = round(self.t_end / dt_out)
        if abs(n * dt_out - self.t_end) > 1e-9 * self.t_end:
            raise InputError(f"t_end = {self.t_end:g} s is not a whole number of output "
                             f"intervals dt * every = {dt_out:g} s (e.g. {n * dt_out:g})")

    @property
    def dt_out(self) -> float:
        """Output-grid step [s] (every model is sampled on it)."""
        return self.dt * self.every

    @property
    def nyquist_hz(self) -> float:
        """Upper end of the sampled band [Hz]."""
        return 0.5 / self.dt_out

    @property
    def alt_discard(self) -> float:
        """The other transient: half-way between ``discard`` and ``t_end``."""
        return 0.5 * (self.discard + self.t_end)

    def substeps(self, variant: str) -> int:
        """Integration steps per ``dt`` for ``variant`` (the rule of :data:`MAX_STEP`)."""
        return max(1, int(np.ceil(self.dt / MAX_STEP[variant] - 1e-9)))

    def choices(self) -> list[Choice]:
        """The baseline and the recomputations of every verdict."""
        base = Choice("baseline", 1, self.window, self.rel_height, self.discard)
        return [base,
                Choice("dt/2", 2, self.window, self.rel_height, self.discard),
                Choice(f"window {self.alt_window}", 1, self.alt_window, self.rel_height,
                       self.discard),
                Choice(f"threshold {self.alt_rel_height:g}", 1, self.window,
                       self.alt_rel_height, self.discard),
                Choice(f"transient {self.alt_discard:g} s", 1, self.window, self.rel_height,
                       self.alt_discard)]


@dataclass(frozen=True)
class Choice:
    """One set of numerical choices: step refinement, window, peak threshold, transient."""

    name: str
    refine: int
    window: str
    rel_height: float
    discard: float
