"""Bring right-hand sides into a compact, code-friendly form, and split them into levels.

``compact`` collects each expression by its nonlinear atoms (the backlash functions and any
other function of the state) and, inside, linearly by the states, factoring every coefficient.
The coefficients are then functions of the parameters (and of time) only, so that the code
generator can hoist them out of the per-call work.

``Lifter`` splits an expression into three levels, which is what makes the generated C fast:

* **prepared** — maximal subexpressions of the parameters alone (computed once per parameter
  set: ``<v>_prepare``);
* **excitation** — maximal subexpressions of time and parameters (computed once per distinct
  time: the RK4 stages 2 and 3 share one); inside them every ``sin``/``cos`` of an argument
  affine in ``t`` becomes a *phasor* (sin, cos of ``a t + b``) that a fixed-step integrator
  advances by an exact rotation instead of calling ``sin``;
* **core** — everything that depends on the state.

Sums and products are regrouped so that all parameter-only (resp. time-only) operands of one
``Add``/``Mul`` become a single hoisted subexpression (coefficient folding).
"""

from __future__ import annotations

import functools

import sympy as sp
from sympy.functions.elementary.piecewise import ExprCondPair

KEY = sp.default_sort_key


def collect_by(expr: sp.Expr, atoms: list[sp.Expr]) -> dict[sp.Expr, sp.Expr]:
    """``sp.collect(expr, atoms, evaluate=False)``, with the atoms that are not symbols
    swapped for dummies by ``xreplace`` instead of ``subs`` (what ``collect`` does itself;
    ``subs`` on a large sum of a drivetrain with many meshes took most of the derivation's
    time). The same grouping and the same expressions."""
    from sympy.core.assumptions import assumptions

    nonsyms = [a for a in atoms if not (a.is_Symbol or (-a).is_Symbol)]
    if not nonsyms:
        return sp.collect(expr, atoms, evaluate=False)
    reps = {a: sp.Dummy(**assumptions(a)) for a in nonsyms}
    syms = [reps.get(a, a) for a in atoms]
    rv = sp.collect(expr.xreplace(reps), syms, evaluate=False)
    urep = {v: k for k, v in reps.items()}
    return {urep.get(k, k).xreplace(urep): v.xreplace(urep) for k, v in rv.items()}


def _nonlinear_atoms(expr: sp.Expr, states: set) -> list[sp.Expr]:
    out = set()
    for a in expr.atoms(sp.Function, sp.Pow):  # one traversal for both
        if not a.free_symbols & states:
            continue
        if isinstance(a, sp.Function) or not (a.exp.is_Integer and a.exp > 0):
            out.add(a)
    return sorted(out, key=KEY)


#: every expression :func:`_factor` returned: a coefficient that is one of them is factored
#: already (the Jacobian's entry of a row linear in the variable is that row's factored
#: coefficient, which expanding and factoring again only reproduces, at great cost where the
#: coefficients are floats)
_FACTORED: set[sp.Expr] = set()


@functools.lru_cache(maxsize=8192)
def _factor(e: sp.Expr) -> sp.Expr:
    """``sp.factor``, memoized: a Jacobian's entries are coefficients the rows have factored."""
    out = sp.factor(e)
    _FACTORED.add(out)
    return out


def _plainly_linear(em: sp.Expr, gens: set) -> bool:
    """Whether each term of the expanded ``em`` is a factor free of ``gens`` times at most one of
    them (then ``em`` is a polynomial of degree 1 in them). False means undecided: a term holds
    a product or power of them, or one of them otherwise (:func:`_poly_linear` decides)."""
    for term in sp.Add.make_args(em):
        n = 0
        for factor in sp.Mul.make_args(term):
            if factor in gens:
                n += 1
            elif not factor.free_symbols.isdisjoint(gens):
                return False
        if n > 1:
            return False
    return True


def _poly_linear(em: sp.Expr, present: list) -> bool:
    """Whether ``em`` is a polynomial of degree at most 1 in ``present`` (as SymPy's Poly)."""
    try:
        poly = sp.Poly(em, *present)
        return all(sum(m) <= 1 for m in poly.monoms())
    except sp.PolynomialError:
        return False


def _linear_collect(expr: sp.Expr, states: list) -> sp.Expr:
    """``expr`` collected linearly by ``states``, each coefficient factored (memoized)."""
    return _linear_collected(expr, tuple(states))


@functools.lru_cache(maxsize=8192)
def _linear_collected(expr: sp.Expr, states: tuple[sp.Symbol, ...]) -> sp.Expr:
    e = sp.expand(expr)
    sset = set(states)
    if e.free_symbols.isdisjoint(sset):
        return _factor(e)
    # a non-polynomial function of the states (sin(z2 theta2) of the rotating mesh) is held
    # as an opaque factor of its term: the terms are still collected by the states they are
    # linear in
    opaque = {a: sp.Symbol(f"_opaque{k}") for k, a in enumerate(_nonlinear_atoms(e, sset))}
    em = e.xreplace(opaque)
    syms = em.atoms(sp.Symbol)  # one traversal: em.has(s) for each state s
    present = [s for s in states if s in syms]
    if not (present and _plainly_linear(em, set(present)) or _poly_linear(em, present)):
        return e
    parts = sp.collect(em, list(states), evaluate=False)
    back = {d: a for a, d in opaque.items()}
    out = sp.Integer(0)
    for k in sorted(parts, key=KEY):
        out += _factor(parts[k]).xreplace(back) * k
    return out


def compact(expr: sp.Expr, states: list) -> sp.Expr:
    """Collect ``expr`` by nonlinear state atoms, then linearly by states, factoring coefficients.

    Memoized on ``(expr, states)`` (a function of the expression's structure alone): the
    option sets of a model that differ only in the backlash form (substituted after
    compaction), its Jacobian and its rows with and without the model inputs compact many of
    the same expressions.
    """
    return _compact(expr, tuple(states))


@functools.lru_cache(maxsize=8192)
def _compact(expr: sp.Expr, states: tuple[sp.Symbol, ...]) -> sp.Expr:
    if expr in _FACTORED:
        return expr  # a factored coefficient (free of the states) is compact
    sset = set(states)
    e = sp.expand(expr)
    atoms = _nonlinear_atoms(e, sset)
    if not atoms:
        return _linear_collect(e, states)
    # compact the arguments of the nonlinear atoms too (u, the mesh deflection, etc.)
    rep = {a: a.func(*[_linear_collect(arg, states) for arg in a.args]) for a in atoms}
    parts = collect_by(e, atoms)
    out = sp.Integer(0)
    for k in sorted(parts, key=KEY):
        # (a coefficient can hold an atom too: K_0 sin^2(z2 theta2) f(u) of the rotating mesh)
        out += _linear_collect(parts[k], states).xreplace(rep) * k.xreplace(rep)
    return out


class Lifter:
    """Split expressions into prepared (parameter-only), excitation (time) and core levels."""

    def __init__(self, params: list[sp.Symbol], t: sp.Symbol, prefix_pp: str = "PP",
                 prefix_e: str = "E", prefix_ph: str = "PH") -> None:
        self.params = set(params)
        self.t = t
        self.pp: dict[sp.Expr, sp.Symbol] = {}  # param-only expr -> symbol
        self.ex: dict[sp.Expr, sp.Symbol] = {}  # excitation expr (in pp, phasors) -> symbol
        self.phasors: list[tuple[sp.Expr, sp.Expr]] = []  # (a, b) of sin/cos(a t + b), lifted
        self._ph_sym: dict[tuple, tuple[sp.Symbol, sp.Symbol]] = {}
        self._names = (prefix_pp, prefix_e, prefix_ph)
        # each expression lifted once: lifting it again names nothing new (its prepared,
        # excitation and phasor symbols exist), so it gives the same expression
        self._lifted: dict[tuple[sp.Expr, bool], sp.Expr] = {}

    # -- classification --------------------------------------------------------------------
    def _level(self, e: sp.Expr) -> int:
        fs = e.free_symbols
        if fs <= self.params:
            return 0
        if fs <= self.params | {self.t}:
            return 1
        return 2

    def _pp_symbol(self, e: sp.Expr) -> sp.Expr:
        if e.is_Number:
            return e
        if e in self.pp:
            return self.pp[e]
        s = sp.Symbol(f"{self._names[0]}{len(self.pp)}", real=True)
        self.pp[e] = s
        return s

    def _phasor(self, fn: type, arg: sp.Expr) -> sp.Expr | None:
        a_ = sp.expand(arg)
        if not a_.has(self.t):
            return None
        a = a_.coeff(self.t, 1)
        b = sp.expand(a_ - a * self.t)
        if a.has(self.t) or a.free_symbols - self.params or b.free_symbols - self.params:
            return None
        key = (a, b)
        if key not in self._ph_sym:
            k = len(self.phasors)
            self.phasors.append((self.lift_params(a), self.lift_params(b)))
            self._ph_sym[key] = (sp.Symbol(f"{self._names[2]}S{k}", real=True),
                                 sp.Symbol(f"{self._names[2]}C{k}", real=True))
        s, c = self._ph_sym[key]
        return s if fn is sp.sin else c

    # -- lifting -------------------------------------------------------------------------------
    def lift_params(self, e: sp.Expr) -> sp.Expr:
        """Replace parameter symbols and parameter-only subexpressions by prepared symbols."""
        return self._lift(e, time_level=False)

    def lift(self, e: sp.Expr) -> sp.Expr:
        """Lift an expression of (t, x, p) to one of (x, prepared, excitation)."""
        return self._lift(e, time_level=True)

    def _excitation_symbol(self, e: sp.Expr) -> sp.Expr:
        inner = self._time_expr(e)
        if inner in self.ex:
            return self.ex[inner]
        s = sp.Symbol(f"{self._names[1]}{len(self.ex)}", real=True)
        self.ex[inner] = s
        return s

    def _time_expr(self, e: sp.Expr) -> sp.Expr:
        """An excitation expression rewritten in phasors and prepared symbols."""
        if self._level(e) == 0:
            return self._pp_symbol(e) if not e.is_Number else e
        if isinstance(e, (sp.sin, sp.cos)):
            ph = self._phasor(type(e), e.args[0])
            if ph is not None:
                return ph
        if e == self.t:
            return e
        if e.is_Add or e.is_Mul:
            lo = [a for a in e.args if self._level(a) == 0]
            hi = [a for a in e.args if self._level(a) != 0]
            args = [self._time_expr(a) for a in sorted(hi, key=KEY)]
            if lo:
                args.insert(0, self._pp_symbol(e.func(*lo)))
            return e.func(*args)
        return e.func(*[self._time_expr(a) for a in e.args])

    def _lift(self, e: sp.Expr, time_level: bool) -> sp.Expr:
        key = (e, time_level)
        if key not in self._lifted:
            self._lifted[key] = self._lift_new(e, time_level)
        return self._lifted[key]

    def _lift_new(self, e: sp.Expr, time_level: bool) -> sp.Expr:
        if isinstance(e, sp.logic.boolalg.BooleanAtom):
            return e
        if isinstance(e, ExprCondPair) or isinstance(e, sp.core.relational.Relational):
            return e.func(*[self._lift(a, time_level) for a in e.args])
        lvl = self._level(e)
        if lvl == 0:
            if e.is_Number:
                return e
            return self._pp_symbol(e)
        if lvl == 1 and time_level:
            return self._excitation_symbol(e)
        if e.is_Atom:
            return e
        if e.is_Add or e.is_Mul:
            groups: dict[int, list] = {0: [], 1: [], 2: []}
            for a in e.args:
                groups[self._level(a)].append(a)
            args = []
            if groups[1] and time_level:
                args.append(self._excitation_symbol(e.func(*(groups[0] + groups[1]))))
            else:
                if groups[0]:
                    args.append(self._pp_symbol(e.func(*groups[0])))
                args += [self._lift(a, time_level) for a in sorted(groups[1], key=KEY)]
            args += [self._lift(a, time_level) for a in sorted(groups[2], key=KEY)]
            return e.func(*args, evaluate=False) if len(args) > 1 else args[0]
        return e.func(*[self._lift(a, time_level) for a in e.args])
