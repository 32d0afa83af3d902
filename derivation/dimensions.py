"""Dimensional analysis of SymPy expressions: every sum must be homogeneous.

Each symbol (and each undefined function such as ``K_m(t)``) is declared with a
``sympy.physics.units`` dimension (``mass * length**2`` …); :func:`check` walks an expression
and reports every ``Add`` (and every equation, taken as the sum ``lhs - rhs``) whose terms do
not all have the same dimension, every transcendental function whose argument is not
dimensionless and every ``Piecewise`` whose branches disagree.

Conventions
-----------
* Angles are dimensionless (radians), so a torsional stiffness is N·m and a frequency 1/s.
* A literal ``0`` fits any dimension (it appears as a ``Piecewise`` branch).
* A term whose dimension cannot be determined because something inside it is already
  inhomogeneous is left out of the comparison at the outer levels, so one error is reported
  once, where it happens, and not again in every enclosing sum.
* ``f(u)`` (the dead zone) has the dimension of its argument, ``h(u) = f'(u)`` is
  dimensionless; other undefined functions are looked up by their name in the declarations.

Example
-------
>>> import sympy as sp
>>> from sympy.physics.units import length, mass
>>> I2, m2, r2 = sp.symbols("I2 m2 r2")
>>> dims = {I2: mass * length**2, m2: mass, r2: length}
>>> [str(d) for d in check(I2 + m2 * r2, dims)[0].dims]
['kg m^2', 'kg m']
>>> check(I2 + m2 * r2**2, dims)
[]
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from fractions import Fraction

import sympy as sp
from sympy.core.function import AppliedUndef
from sympy.physics.units import Dimension
from sympy.physics.units.systems.si import dimsys_SI

_BASE = ("mass", "length", "time")
_UNIT = {"mass": "kg", "length": "m", "time": "s"}


@dataclass(frozen=True, order=True)
class Dim:
    """A dimension as exponents of mass, length and time (SI base dimensions)."""

    mass: Fraction = Fraction(0)
    length: Fraction = Fraction(0)
    time: Fraction = Fraction(0)

    @classmethod
    def of(cls, dim: object) -> Dim:
        """Convert a ``sympy.physics.units`` dimension (or 1) into a :class:`Dim`."""
        if isinstance(dim, Dim):
            return dim
        if dim == 1:
            return cls()
        return _dim_of(dim)

    @classmethod
    def _convert(cls, dim: object) -> Dim:
        d = dim if isinstance(dim, Dimension) else Dimension(dim)
        dep = dimsys_SI.get_dimensional_dependencies(d)
        ex = {str(k.name): Fraction(str(sp.Rational(v))) for k, v in dep.items()}
        unknown = set(ex) - set(_BASE)
        if unknown:
            raise ValueError(f"dimension {dim} uses base dimensions {sorted(unknown)}")
        return cls(*(ex.get(b, Fraction(0)) for b in _BASE))

    def __mul__(self, other: Dim) -> Dim:
        return Dim(self.mass + other.mass, self.length + other.length, self.time + other.time)

    def __pow__(self, e: Fraction | int) -> Dim:
        e = Fraction(e)
        return Dim(self.mass * e, self.length * e, self.time * e)

    @property
    def dimensionless(self) -> bool:
        return self == Dim()

    def _parts(self) -> list[tuple[str, Fraction]]:
        return [(_UNIT[b], getattr(self, b)) for b in _BASE if getattr(self, b) != 0]

    def __str__(self) -> str:
        parts = [u if e == 1 else f"{u}^{e}" for u, e in self._parts()]
        return " ".join(parts) if parts else "1"

    def latex(self) -> str:
        """The SI unit in LaTeX, e.g. ``\\mathrm{kg\\,m^{2}}``."""
        parts = [u if e == 1 else f"{u}^{{{e}}}" for u, e in self._parts()]
        return r"\mathrm{" + r"\,".join(parts) + "}" if parts else "1"


DIMENSIONLESS = Dim()


@functools.lru_cache(maxsize=256)
def _dim_of(dim: object) -> Dim:
    return Dim._convert(dim)


@dataclass(frozen=True)
class Inhomogeneous:
    """One dimensional error found by :func:`check`.

    Attributes
    ----------
    where
        label of the checked expression (e.g. ``"eq. (12)"``).
    kind
        ``"sum"`` (terms of an Add or of an equation differ), ``"argument"`` (argument of a
        transcendental function is not dimensionless) or ``"piecewise"`` (branches differ).
    expr
        the offending sub-expression (the Add, the equation as ``lhs - rhs``, the function).
    terms
        the compared terms …
    dims
        … and their dimensions, in the same order.
    """

    where: str
    kind: str
    expr: sp.Basic
    terms: tuple[sp.Basic, ...]
    dims: tuple[Dim, ...]

    def describe(self) -> str:
        """One line: each term with its dimension."""
        return "; ".join(f"{sp.sstr(t)} [{d}]" for t, d in zip(self.terms, self.dims, strict=True))


class UndeclaredSymbolError(KeyError):
    """Symbols in a checked expression have no declared dimension (all of them listed)."""


#: a rule giving the dimension of an applied undefined function from its argument dimensions
FunctionRule = Callable[[tuple[Dim | None, ...]], Dim | None]

#: default rules for the dead-zone functions of :mod:`backlash`
DEFAULT_FUNCTION_RULES: dict[str, FunctionRule] = {
    "f": lambda a: a[0],
    "h": lambda a: DIMENSIONLESS,
    "G": lambda a: None if a[0] is None else a[0] ** 2,
}

_ZERO = object()  # a literal 0: fits any dimension


class DimensionChecker:
    """Walk expressions and collect :class:`Inhomogeneous` sums.

    Parameters
    ----------
    dims
        declared dimension of each symbol and of each undefined function (keyed by the
        function *class*, e.g. ``sp.Function("K_m")``, or by its name as a string). A value
        ``None`` declares a symbol whose dimension is undefined (e.g. a coefficient whose
        definition is itself inhomogeneous): terms containing it are left out of comparisons.
    function_rules
        rules for undefined functions whose dimension depends on their argument
        (defaults: ``f``, ``h``, ``G`` of the backlash).
    """

    def __init__(self, dims: Mapping[object, object],
                 function_rules: Mapping[str, FunctionRule] | None = None) -> None:
        self.dims: dict[object, Dim | None] = {}
        for k, v in dims.items():
            self.dims[k.__name__ if isinstance(k, type) else k] = None if v is None else Dim.of(v)
        self.rules = dict(DEFAULT_FUNCTION_RULES) | dict(function_rules or {})
        self.issues: list[Inhomogeneous] = []
        self.missing: set[str] = set()
        self._where = ""

    # -- public ------------------------------------------------------------------------------
    def check(self, expr: sp.Basic, where: str) -> Dim | None:
        """Check ``expr`` (an expression or an ``Eq``); return its dimension (None if unknown)."""
        self._where = where
        d = self._dim(expr)
        return None if d is _ZERO else d

    def dimension(self, expr: sp.Basic) -> Dim | None:
        """Dimension of ``expr`` without recording issues (None if inhomogeneous/unknown)."""
        saved, self.issues = self.issues, []
        try:
            d = self._dim(expr)
        finally:
            self.issues = saved
        return None if d is _ZERO else d

    # -- walking -----------------------------------------------------------------------------
    def _record(self, kind: str, expr: sp.Basic, terms: list, dims: list) -> None:
        self.issues.append(Inhomogeneous(self._where, kind, expr, tuple(terms), tuple(dims)))

    def _homogeneous(self, kind: str, expr: sp.Basic, terms: Iterable[sp.Basic]) -> object:
        terms = list(terms)
        ds = [self._dim(a) for a in terms]
        known = [(a, d) for a, d in zip(terms, ds, strict=True) if d is not None and d is not _ZERO]
        if not known:
            return _ZERO if all(d is _ZERO for d in ds) else None
        first = known[0][1]
        if any(d != first for _, d in known):
            self._record(kind, expr, [a for a, _ in known], [d for _, d in known])
            return None
        return first if all(d is not None for d in ds) else None

    def _dim(self, e: sp.Basic) -> object:  # Dim | None | _ZERO
        if e.is_Number or e in (sp.pi, sp.E):
            return _ZERO if e == 0 else DIMENSIONLESS
        if isinstance(e, sp.Symbol):
            if e in self.dims:
                return self.dims[e]
            self.missing.add(e.name)
            return None
        if isinstance(e, sp.Equality | sp.core.relational.Relational):
            return self._homogeneous("sum", e, [e.lhs, e.rhs])
        if isinstance(e, sp.Add):
            return self._homogeneous("sum", e, e.args)
        if isinstance(e, sp.Mul):
            ds = [self._dim(a) for a in e.args]  # every factor is checked
            if any(d is _ZERO for d in ds):
                return _ZERO
            if any(d is None for d in ds):
                return None
            out = DIMENSIONLESS
            for d in ds:
                out = out * d
            return out
        if isinstance(e, sp.Pow):
            b, x = e.args
            db = self._dim(b)
            dx = self._dim(x)
            if dx not in (None, _ZERO) and not dx.dimensionless:
                self._record("argument", e, [x], [dx])
                return None
            if db is None:
                return None
            if db is _ZERO:
                return _ZERO
            if db.dimensionless:
                return DIMENSIONLESS
            if x.is_Rational:
                return db ** Fraction(int(x.p), int(x.q))
            self._record("argument", e, [x], [DIMENSIONLESS])
            return None
        if isinstance(e, sp.Piecewise):
            for _, cond in e.args:
                self._dim(cond)
            return self._homogeneous("piecewise", e, [ex for ex, _ in e.args])
        if isinstance(e, sp.And | sp.Or | sp.Not):
            for a in e.args:
                self._dim(a)
            return DIMENSIONLESS
        if isinstance(e, sp.logic.boolalg.BooleanAtom):
            return DIMENSIONLESS
        if isinstance(e, AppliedUndef) or (isinstance(e, sp.Function) and (
                type(e).__name__ in self.rules or type(e).__name__ in self.dims)):
            name = type(e).__name__
            argd = tuple(self._dim(a) for a in e.args)
            argd = tuple(None if d is _ZERO else d for d in argd)
            if name in self.rules:
                return self.rules[name](argd)
            if name in self.dims:
                return self.dims[name]
            self.missing.add(name)
            return None
        if isinstance(e, sp.Function):  # sin, cos, exp, asinh, …: dimensionless argument
            for a in e.args:
                d = self._dim(a)
                if d not in (None, _ZERO) and not d.dimensionless:
                    self._record("argument", e, [a], [d])
                    return None
            if isinstance(e, sp.Abs | sp.sign | sp.Max | sp.Min | sp.re | sp.im):
                return self._homogeneous("sum", e, e.args)
            return DIMENSIONLESS
        raise TypeError(f"cannot take the dimension of {type(e).__name__}: {e}")


def check(expr: sp.Basic, dims: Mapping[object, object], where: str = "",
          function_rules: Mapping[str, FunctionRule] | None = None) -> list[Inhomogeneous]:
    """Every dimensional inhomogeneity of ``expr`` (empty list if it is homogeneous).

    Raises
    ------
    UndeclaredSymbolError
        if a symbol or undefined function has no declared dimension (all names listed).
    """
    ch = DimensionChecker(dims, function_rules)
    ch.check(expr, where)
    if ch.missing:
        raise UndeclaredSymbolError(f"no dimension declared for: {', '.join(sorted(ch.missing))}")
    return ch.issues


def dimension_of(expr: sp.Basic, dims: Mapping[object, object],
                 function_rules: Mapping[str, FunctionRule] | None = None) -> Dim | None:
    """Dimension of ``expr`` (None if it is inhomogeneous somewhere)."""
    ch = DimensionChecker(dims, function_rules)
    d = ch.check(expr, "")
    if ch.missing:
        raise UndeclaredSymbolError(f"no dimension declared for: {', '.join(sorted(ch.missing))}")
    return None if ch.issues else d




# ---------------------------------------------------------------------------------------------
# The paper's symbols
# ---------------------------------------------------------------------------------------------
#: the two readings of the printed ``f'(u)``: the derivative df/du, or the rate d/dt f(u)
FPRIME_READINGS = ("du", "dt")


def paper_dimensions(coefficients: Mapping[str, sp.Expr] | None = None,
                     reading: str = "dt") -> tuple[dict[object, object], dict[str, FunctionRule]]:
    """Dimensions of every symbol of the transcription, and the rule for ``f'(u)``.

    Parameters
    ----------
    coefficients
        the coefficient definitions under eq. (19) (``"beta1"`` → expression); each
        coefficient symbol gets the dimension of its definition, or ``None`` (undefined) if the
        definition is inhomogeneous.
    reading
        ``"du"``: ``f'(u) = df/du`` is dimensionless; ``"dt"``: ``f'(u) = d/dt f(u)`` has the
        dimension of ``u`` per time.
    """
    from sympy.physics.units import length, time

    from . import paper as pp
    from .symbols import COORD_DIMENSION, COORDS6, DIMENSION, FORCE, TORQUE, P, t

    if reading not in FPRIME_READINGS:
        raise ValueError(f"reading {reading!r} is not one of {FPRIME_READINGS}")
    dims: dict[object, object] = {P[n]: d for n, d in DIMENSION.items()}
    for n in COORDS6.names:
        d = COORD_DIMENSION[n]
        dims[pp.S[n]] = d
        dims[pp.S[n + "_dot"]] = d / time
        dims[pp.S[n + "_ddot"]] = d / time**2
    from sympy.physics.units import mass

    dims |= {pp.x1: length, pp.m1: mass, pp.m4: mass, pp.r1: length, pp.r4: length,
             pp.w_i: 1 / time, pp.omega: 1 / time, pp.tau: 1, pp.u: length, pp.u_i: length,
             pp.F: FORCE, t: time,
             "K_m": FORCE / length, "T_t": TORQUE, "T_m": TORQUE, "e_i": length}
    rules: dict[str, FunctionRule] = {
        "fp": (lambda a: DIMENSIONLESS) if reading == "du"
        else (lambda a: None if a[0] is None else a[0] * Dim.of(1 / time))}
    for name, expr in (coefficients or {}).items():
        dims[pp.COEF[name]] = dimension_of(expr, dims, rules)
    return dims, rules
