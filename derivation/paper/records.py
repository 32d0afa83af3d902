"""Records of the paper's text: statements of meaning, table entries, figure values, the
figure–table links, the caption's scalings and the checkable claims."""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


@dataclass(frozen=True)
class Statement:
    """A statement of meaning: the text says printed ``name`` denotes ``referent``.

    ``referent`` is a binding name (``"x2"`` = axial displacement of gear wheel 1, ``"r3"`` …)
    or a tag for a quantity without one (``"pressure angle"``). ``follows`` names the
    equations a "where …" clause belongs to (empty for glossary, tables, captions).
    """

    name: str
    referent: str
    where: str
    quote: str
    follows: tuple[str, ...] = ()


@dataclass(frozen=True)
class TableEntry:
    """One printed value of Table 1 or 2: the row it sits in and its printed name."""

    table: str
    row: str
    name: str
    value: sp.Expr
    unit: str | None = None


@dataclass(frozen=True)
class FigureValue:
    """A parameter value given by a figure caption (``source="caption"``) or by §3's text."""

    figure: str
    panels: str
    name: str
    value: sp.Expr
    source: str = "caption"
    unit: str | None = None


@dataclass(frozen=True)
class FigureTable:
    """"The other parameters … are presented in Table n" (caption) or a table's title."""

    figure: str
    table: str
    source: str


@dataclass(frozen=True)
class Scaling:
    """"In (c,d) the damping and torsional terms have been increased by a factor of 10"."""

    figure: str
    panels: str
    factor: sp.Expr
    rows: tuple[str, ...]  # the table rows the phrase covers (our reading)
    quote: str


@dataclass(frozen=True)
class Claim:
    """A claim of the text that can be checked against the printed equations.

    kind
        ``"average"`` (``subject`` is the time average of ``signal``), ``"frequency"`` /
        ``"angular frequency"`` (``subject`` is the cyclic / angular frequency of ``signal``),
        ``"depends on"`` (``signal`` depends on ``subject``), ``"constant"`` (``subject`` is a
        constant), ``"influence"`` (the results rank the influence of the ``subject`` symbols).
    """

    kind: str
    equation: str
    subject: tuple[sp.Basic, ...]
    signal: sp.Basic | None
    where: str
    quote: str


@dataclass(frozen=True)
class RunSetting:
    """A setting a reader needs to rerun the figures, and what the paper says about it.

    ``given`` is the paper's value or statement (None: the paper gives none); ``where`` the
    place it is given or would have to be.
    """

    name: str
    where: str
    given: str | None = None


@dataclass(frozen=True)
class ModelClaim:
    """A claim of the abstract, introduction or conclusions about what the model does.

    ``needs`` names the model property the claim requires (a key of the audit's
    ``support.REQUIREMENTS``, each a computation on the printed model).
    """

    where: str
    quote: str
    needs: str
