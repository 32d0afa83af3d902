"""The equation audit: the paper as printed vs. its own procedure vs. Lagrange's equations.

Every finding (:class:`Finding`, :mod:`.finding`) is the outcome of a check that runs on a
:class:`~gearsym.derivation.paper.Transcription`:

* **symbolic** (:mod:`.equations`, :mod:`.system`) — the printed eqs. (8)–(13) against
  ``lagrange.gear6()`` and the printed eqs. (16)–(19) against the paper's own reduction
  (:func:`paper.paper_procedure`) and against ``lagrange.gear4()``. All three are brought to
  one form (:mod:`.forms`): the mesh group ``C_m f'(u) + K_m(t) f(u)`` (Lagrange: the mesh force
  ``K_m f(u) + C_m h(u) u̇``) is one symbol ``F``, the loads are the atoms ``T_t(t)``,
  ``T_m(t)``, and each equation is written ``J q̈ = Σ N_a · a`` over the atoms ``a`` (states,
  ``F``, ``T_t``, ``T_m``), with ``J`` the effective inertia (for eqs. 16–19: the common
  denominator of the printed coefficients). ``J`` and every ``N_a`` are compared
  (:mod:`.compare`); each mesh coefficient is split (``as_independent``) into its β-free factor
  and its helix factor. Differences are classified by the parameters they involve (inertia,
  bearing stiffness, …) and by their pattern (``m r`` for ``m r²``, a spurious radius, the
  helix sign, a sign flip).
* **dimension** (:mod:`.homogeneity`) — every sum of every printed equation and coefficient
  definition is checked for homogeneity (:mod:`gearsym.derivation.dimensions`), with
  ``f'(u)`` read both ways.
* **physics** (:mod:`.physics`) — numeric and symbolic checks of consequences: the steady
  power flow of the 6-DOF model (which sign of ``T_m`` makes the generator absorb power), the
  rigid-body mode, what the no-slip constraint does to the bearing springs, the symmetry of the
  printed mesh stiffness, the singularity of eq. (4).
* **consistency** (:mod:`.text`, :mod:`.tables`) — the text, glossary, tables and captions:
  names with two meanings, a quantity spelled two ways, a "where …" clause describing symbols
  its equation lacks, symbols used and never given a value, values given and never used, table
  rows whose quantity has another dimension, caption values vs tables, claims of the text
  (averages, frequencies, dependences, rankings) vs the equations.

* **conventions** (:mod:`.conventions`) — eq. (15) read both ways (x3 = ±r3 θ3) and the two
  senses of the generator angle, each derived, with its consequences; the modelling choices
  the derived forms contain.
* **plausibility** (:mod:`.plausibility`) — can bodies of the tables' masses, radii, inertias and
  stiffnesses exist?
* **support** (:mod:`.support`) — the claims of the abstract, introduction and conclusions
  against what the printed model can do; what a reader needs to rerun the figures.

Every finding has a **root cause** (:mod:`.causes`: a table from each cause to the checks
whose findings follow from it, with each finding's severity); duplicates are folded into their
parents, checks that pass are set apart, and the causes are ranked by consequence.

The checks share a :class:`Context` (:mod:`.context`). :func:`run_audit` (:mod:`.run`) returns
the findings, :func:`audit_result` also the passed checks and the ranked causes;
:func:`write_reports` (:mod:`.report`) writes ``AUDIT.md`` and ``audit.json``
deterministically.
"""

from .causes import CAUSES, FOLD, RootCause
from .compare import Cmp, classify
from .context import Context
from .context import build_context as _context  # noqa: F401 (the tests use it)
from .finding import KINDS, SEVERITIES, VERIFIED, Finding
from .formatting import num, plain
from .forms import Row, assign_coordinates, lagrange_rows, printed_row, procedure_rows
from .physics import steady_power_flow
from .report import audit_markdown, findings_json, write_reports
from .run import AuditResult, _audit, audit_result, run_audit  # noqa: F401 (_audit: cache_clear)
from .system import printed_model_symbols

__all__ = [
    "CAUSES", "FOLD", "KINDS", "SEVERITIES", "VERIFIED", "AuditResult", "Cmp", "Context",
    "Finding", "RootCause", "Row", "assign_coordinates", "audit_result",
    "audit_markdown", "classify", "findings_json", "lagrange_rows", "num", "plain",
    "printed_model_symbols", "printed_row", "procedure_rows", "run_audit", "steady_power_flow",
    "write_reports",
]
