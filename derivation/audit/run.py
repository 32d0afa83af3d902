"""Running the audit: every check on a transcription, and the link from findings to the
gear4-paper switches whose repair removes them."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable

import sympy as sp

from .. import paper as pp
from .context import Context, build_context
from .equations import symbolic_findings
from .finding import KINDS, SEVERITIES, Finding
from .formatting import eq_key
from .homogeneity import dimension_findings
from .physics import (
    constraint_findings,
    eq4_findings,
    nonconservative_findings,
    rigid_body_findings,
)
from .system import coefficient_findings, eq6_findings, lhs_findings, u_findings
from .tables import caption_findings, table_findings, usage_findings
from .text import claim_findings, meaning_findings, spelling_findings, where_findings

#: a check: the findings of one concern on the shared context
Check = Callable[[Context], list[Finding]]

#: every check, in the order the findings are produced
CHECKS: tuple[Check, ...] = (
    symbolic_findings, lhs_findings, u_findings, coefficient_findings,
    dimension_findings,
    rigid_body_findings, constraint_findings, nonconservative_findings, eq4_findings,
    meaning_findings, spelling_findings, where_findings, usage_findings, table_findings,
    caption_findings, claim_findings, eq6_findings,
)

#: checks whose outcome can change under a repair of eqs. (7), (16)–(19) (used to link findings
#: to switches); the others do not read those equations' printed errors
LINK_CHECKS: tuple[Check, ...] = (symbolic_findings, u_findings, dimension_findings,
                                  nonconservative_findings, usage_findings, claim_findings)

_SEV = {s: i for i, s in enumerate(SEVERITIES)}
_KIND = {k: i for i, k in enumerate(KINDS)}


def _run_checks(tr: pp.Transcription, checks: Iterable[Check],
                brief: bool = False) -> list[tuple[Check, Finding]]:
    """(producing check, finding) for every finding of ``checks``."""
    ctx = build_context(tr, brief)
    out: list[tuple[Check, Finding]] = []
    for chk in checks:
        out += [(chk, f) for f in chk(ctx)]
    ids = [f.id for _, f in out]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise RuntimeError(f"duplicate finding ids: {dup}")
    return out


def run_audit(tr: pp.Transcription | None = None, *,
              link_switches: bool = True) -> list[Finding]:
    """Run every check on the transcription (default: the paper as printed).

    Each finding's ``switch`` is the gear4-paper switch whose repair (applied at 0 to the
    transcription, :data:`paper.REPAIRS`) makes the finding disappear, determined by re-running
    the checks that read the repaired equations (``link_switches=False`` skips this and leaves
    every ``switch`` None). Findings are ordered by severity, then kind, then equation, then id.
    The result is memoized per transcription (``_audit.cache_clear()`` forgets it).
    """
    return list(_audit(tr or pp.transcription(), link_switches))


@functools.lru_cache(maxsize=8)
def _audit(tr: pp.Transcription, link_switches: bool) -> tuple[Finding, ...]:
    found = _run_checks(tr, CHECKS)
    switch_of: dict[str, str] = {}
    for rep in (pp.REPAIRS if link_switches else ()):
        after = {f.id for _, f in _run_checks(rep.apply(tr, sp.Integer(0)), LINK_CHECKS,
                                              brief=True)}
        for producer, f in found:
            if producer in LINK_CHECKS and f.id not in after:
                switch_of.setdefault(f.id, rep.switch)
    out = [Finding(**{**f.to_dict(), "switch": switch_of.get(f.id)}) for _, f in found]
    return tuple(sorted(out, key=lambda f: (_SEV[f.severity], _KIND[f.kind], eq_key(f.equation),
                                            f.id)))
