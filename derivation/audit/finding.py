"""The result type of the audit: :class:`Finding`, its severities and kinds."""

from __future__ import annotations

from dataclasses import asdict, dataclass

SEVERITIES = ("error", "warning", "info")
KINDS = ("symbolic", "dimension", "physics", "consistency")


@dataclass(frozen=True)
class Finding:
    """One result of the audit.

    Attributes
    ----------
    id
        stable slug (``"effective-inertia"``, ``"eq18-helix"`` …).
    equation
        where: ``"18"``, ``"11 vs 19"``, ``"17, 18"``, ``"Table 1"`` …
    kind
        ``"symbolic" | "dimension" | "physics" | "consistency"``.
    severity
        ``"error" | "warning" | "info"``.
    title
        one line.
    printed, derived
        the printed form and the derived (Lagrange / consistent) form, LaTeX.
    evidence
        what the check computed (LaTeX and text; Markdown tables allowed).
    consequence
        what it changes, with numbers at Table 1 / Table 2 values where it helps.
    switch
        the gear4-paper switch that repairs it (``err_*``), or None.
    """

    id: str
    equation: str
    kind: str
    severity: str
    title: str
    printed: str = ""
    derived: str = ""
    evidence: str = ""
    consequence: str = ""
    switch: str | None = None

    def to_dict(self) -> dict:
        return asdict(self)
