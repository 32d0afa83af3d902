"""Verdicts on the paper's claims: a decision rule with a margin, judged against the spread.

A claim is split into *parts*, each a comparison "A > B" of two measured quantities (a count
of spectral peaks, a broadband level, a variance). Each part is measured under a baseline of
numerical choices and recomputed under the choices it should not depend on (step halved,
another window, another peak threshold, another transient). The decision rule:

- the *difference* is ``d = A - B`` (``scale="linear"``) or ``d = log10(A / B)``
  (``scale="log"``, for positive quantities that span decades), with A and B first raised to
  their measured numerical floor (a value below the floor is indistinguishable from it);
- the *spread* is the largest change of ``d`` over the recomputations;
- "holds" if ``d > spread`` (then every recomputation has the sign of ``d``), "does not hold"
  if ``d < -spread``, "inconclusive" otherwise — in particular whenever ``d = 0``, e.g. when
  A and B are equal or both at the floor;
- the *margin* is ``|d| - spread``: how far the verdict is from flipping to "inconclusive".

A claim of several parts holds if every part holds, does not hold if any part does not hold,
and is inconclusive otherwise.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError

HOLDS, FAILS, INCONCLUSIVE = "holds", "does not hold", "inconclusive"
SCALES = ("linear", "log")


@dataclass(frozen=True)
class Measured:
    """One quantity under the baseline choices and its recomputations.

    Attributes
    ----------
    base : float
        The value under the baseline numerical choices.
    alt : dict of str to float
        The value under each alternative choice (name -> value).
    floor : float
        The measured numerical floor of the quantity (0 if it has none): values below it are
        raised to it before comparing.
    """

    base: float
    alt: dict[str, float] = field(default_factory=dict)
    floor: float = 0.0

    def values(self) -> dict[str, float]:
        """Baseline and recomputations, ``{"baseline": ..., name: ...}``."""
        return {"baseline": self.base, **self.alt}


def _diff(a: float, b: float, fa: float, fb: float, scale: str) -> float:
    a, b = max(a, fa), max(b, fb)
    if scale == "linear":
        return float(a - b)
    if not (a > 0 and b > 0):
        if a == b:
            return 0.0
        raise InputError(f"log-scale comparison needs positive values (or floors), got {a}, {b}")
    return math.log10(a / b)


@dataclass(frozen=True)
class Part:
    """One judged comparison "A > B" of a claim.

    Attributes
    ----------
    claim : str
        What "A > B" means in the paper's words.
    a_label, b_label : str
        What A and B are.
    a, b : Measured
        Their values.
    scale : {"linear", "log"}
        How the difference is formed.
    """

    claim: str
    a_label: str
    b_label: str
    a: Measured
    b: Measured
    scale: str = "linear"

    def __post_init__(self) -> None:
        if self.scale not in SCALES:
            raise InputError(f"scale must be one of {SCALES}, not {self.scale!r}")
        missing = set(self.a.alt) ^ set(self.b.alt)
        if missing:
            raise InputError(f"A and B must be recomputed under the same choices; "
                             f"unmatched: {sorted(missing)}")
        self.differences  # noqa: B018 -- validates log-scale inputs now, not at first use

    @property
    def differences(self) -> dict[str, float]:
        """``d`` under the baseline and each recomputation."""
        a, b = self.a.values(), self.b.values()
        return {k: _diff(a[k], b[k], self.a.floor, self.b.floor, self.scale) for k in a}

    @property
    def difference(self) -> float:
        """``d`` under the baseline choices."""
        return self.differences["baseline"]

    @property
    def spread(self) -> float:
        """Largest change of ``d`` over the recomputations (0 without recomputations)."""
        d = self.differences
        return max((abs(v - d["baseline"]) for v in d.values()), default=0.0)

    @property
    def verdict(self) -> str:
        """"holds", "does not hold" or "inconclusive" (see the module docstring)."""
        d, s = self.difference, self.spread
        if d > s:
            return HOLDS
        if d < -s:
            return FAILS
        return INCONCLUSIVE

    @property
    def margin(self) -> float:
        """``|d| - spread`` (negative: inside the spread, hence inconclusive)."""
        return abs(self.difference) - self.spread

    @property
    def rule(self) -> str:
        """The decision rule in words."""
        d = "A - B" if self.scale == "linear" else "log10(A/B)"
        return (f"d = {d} (A, B raised to their measured floors); holds if d > spread of d "
                "over the recomputations, does not hold if d < -spread, else inconclusive")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary."""
        return {"claim": self.claim, "A": self.a_label, "B": self.b_label, "scale": self.scale,
                "A_values": self.a.values(), "B_values": self.b.values(),
                "A_floor": self.a.floor, "B_floor": self.b.floor,
                "differences": self.differences, "spread": self.spread,
                "verdict": self.verdict, "margin": self.margin, "rule": self.rule}


def combine(verdicts: Sequence[str]) -> str:
    """Verdict of a claim from those of its parts (all hold / any fails / else inconclusive)."""
    if not verdicts:
        raise InputError("a claim needs at least one judged part")
    bad = set(verdicts) - {HOLDS, FAILS, INCONCLUSIVE}
    if bad:
        raise InputError(f"unknown verdicts {sorted(bad)}")
    if all(v == HOLDS for v in verdicts):
        return HOLDS
    if any(v == FAILS for v in verdicts):
        return FAILS
    return INCONCLUSIVE


def measured(values: Mapping[str, float], floor: float = 0.0) -> Measured:
    """A :class:`Measured` from ``{"baseline": v0, choice: v, ...}``."""
    if "baseline" not in values:
        raise InputError("values need a 'baseline' entry")
    alt = {k: float(v) for k, v in values.items() if k != "baseline"}
    return Measured(float(values["baseline"]), alt, float(floor))
