"""The backlash (dead-zone) nonlinearity of eq. (6), abstract and concrete.

The derivation works with three undefined SymPy functions so that Lagrange's equations stay
small and exactly comparable (no Piecewise inside ``simplify``):

* ``G(u)`` the mesh potential per unit stiffness, with ``G'(u) = f(u)``;
* ``f(u)`` the dead-zone deflection of eq. (6);
* ``h(u) = f'(u)`` its slope (1 in contact, 0 in the gap), which gates the mesh damping.

The gap is ``|u| <= sigma`` with ``sigma > 0``: a boundary point ``u = +-sigma`` belongs to it
(eq. 6 leaves it undefined; ``f`` is continuous there). Without backlash (``sigma = 0``) there is
no gap: ``f(u) = u`` and the teeth are always in contact, so the gate is 1 everywhere, ``u = 0``
included. The exact gate is therefore ``h(u) = 1`` if ``u > sigma`` or ``u < -sigma`` or
``sigma <= 0``, else 0 (and ``G``, ``f`` take their contact forms when ``sigma <= 0``).

:func:`concretize` replaces them by the exact piecewise forms or by a smooth (C-infinity)
approximation of width ``epsilon`` for gradient-based optimisation, just before code
generation.
"""

from __future__ import annotations

import functools

import sympy as sp

from .symbols import P


class hp(sp.Function):
    """Curvature of the dead zone, ``dh/du`` (abstract; zero almost everywhere when exact)."""

    nargs = 1


class h(sp.Function):
    """Slope of the dead zone, ``df/du`` (abstract)."""

    nargs = 1

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        return hp(self.args[0])


class f(sp.Function):
    """Dead-zone deflection of eq. (6) (abstract); ``f'(u) = h(u)``."""

    nargs = 1

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        return h(self.args[0])


class G(sp.Function):
    """Mesh potential per unit stiffness (abstract); ``G'(u) = f(u)``."""

    nargs = 1

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        return f(self.args[0])


@functools.lru_cache(maxsize=256)
def exact_forms(u: sp.Expr, ad: bool = False) -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """Exact piecewise ``(G, f, h, h')`` of eq. (6) at deflection ``u``.

    The gap (``G = f = h = 0``) is ``-sigma <= u <= sigma`` for ``sigma > 0``; for
    ``sigma <= 0`` it is empty: the contact forms ``G = u^2/2``, ``f = u``, ``h = 1`` hold
    everywhere, ``u = 0`` included. That third branch is reached only at ``sigma = 0``,
    ``u = 0``, where the values of ``G`` and ``f`` equal the gap's (0) and only ``h`` differs:
    ``h`` always has it. ``G`` and ``f`` have it only with ``ad`` (the forms an algorithmic
    derivative is taken of: CasADi's, whose derivative of ``f`` there is then 1, as the
    symbolic ``h``); the compiled forms leave it out, their values being the same — a
    three-level select in the mesh force made the ensemble's block kernel unvectorisable
    (4x slower per member).
    """
    s = P["sigma"]
    # sigma <= 0: no gap, always in contact (without it the gate is 0 at u = 0 exactly, and
    # a run from rest took its first RK4 stage without mesh damping: a first-order error)
    none = s <= 0
    he = sp.Piecewise((1, u > s), (1, u < -s), (1, none), (0, True))
    fe = sp.Piecewise((u - s, u > s), (u + s, u < -s), *([(u, none)] if ad else []), (0, True))
    Ge = sp.Piecewise(((u - s) ** 2 / 2, u > s), ((u + s) ** 2 / 2, u < -s),
                      *([(u**2 / 2, none)] if ad else []), (0, True))
    return Ge, fe, he, sp.Integer(0)


@functools.lru_cache(maxsize=256)
def smooth_forms(u: sp.Expr) -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Expr]:
    """Smooth ``(G, f, h, h')``: each kink of the dead zone rounded by a hyperbola of width epsilon.

    ``f_eps(u) = ((u-s) + sqrt((u-s)^2+eps^2))/2 + ((u+s) - sqrt((u+s)^2+eps^2))/2``, which
    tends to eq. (6) as ``eps -> 0`` (error at most ``eps/2``), is odd, and has the slope
    ``h_eps`` in (0, 1). ``G_eps`` is its exact antiderivative with ``G_eps(0) = 0``.
    """
    s, e = P["sigma"], P["epsilon"]
    a, b = u - s, u + s
    ra, rb = sp.sqrt(a**2 + e**2), sp.sqrt(b**2 + e**2)
    fs = (a + ra) / 2 + (b - rb) / 2
    hs = (1 + a / ra) / 2 + (1 - b / rb) / 2

    def prim(z: sp.Expr, r: sp.Expr) -> sp.Expr:  # antiderivative of sqrt(z^2+e^2)
        return (z * r + e**2 * sp.asinh(z / e)) / 2

    Gs = (a**2 / 2 + prim(a, ra)) / 2 + (b**2 / 2 - prim(b, rb)) / 2
    Gs = Gs - Gs.subs(u, 0) if u.is_Symbol else Gs - Gs.xreplace({u: 0})
    hps = (e**2 / ra**3 - e**2 / rb**3) / 2
    return Gs, fs, hs, hps


def concretize(expr: sp.Expr, backlash: str = "exact", ad: bool = False) -> sp.Expr:
    """Replace the abstract ``G, f, h, h'`` in ``expr`` by their ``exact`` or ``smooth`` forms
    (``ad``: the exact forms an algorithmic derivative is taken of, see :func:`exact_forms`)."""
    # the forms are memoized per argument
    forms = {"exact": lambda a: exact_forms(a, ad), "smooth": smooth_forms}[backlash]
    funcs = (G, f, h, hp)
    atoms = expr.atoms(*funcs)
    if any(a.args[0].has(*funcs) for a in atoms):  # nested: from the inside out, one by one
        for i, fn in enumerate(funcs):
            expr = expr.replace(fn, lambda a, i=i: forms(a)[i])
        return expr
    # one structural replacement (the arguments, mesh deflections, hold none of the functions)
    return expr.xreplace({a: forms(a.args[0])[funcs.index(type(a))] for a in atoms})
