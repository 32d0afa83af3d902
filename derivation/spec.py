"""What a generated model is made of: the variants and their lowering to code-ready levels.

A :class:`ModelSpec` is the derivation's hand-over to the code generators: the state and
parameter symbols in ABI order, the right-hand side with the abstract backlash functions, its
Jacobian and the named outputs. :func:`lower` turns it into a :class:`Lowered` model — the
same expressions split into prepared parameters, phasors, excitation signals and the state
level, concrete backlash forms substituted — which both the C and the CasADi printers use.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import sympy as sp

from . import backlash as bl
from .lagrange import EquationsOfMotion
from .physics import Options, builtin_inputs
from .shared_terms import share_backlash_terms
from .structure import KEY, Lifter, compact
from .symbols import CORE_PARAMS, P, W, input_names, t

VARIANTS = ("gear6", "gear4", "gear4-paper", "gear4-torsional")
#: the paper's variants that are shipped drivetrain descriptions (their names and parameter
#: order are binding: derivation/symbols.py)
PAPER_DESCRIPTIONS = ("gear6", "gear4", "gear4-torsional")
#: the paper's single mesh, as the runtime sees every mesh (manifest ``meshes``)
PAPER_MESH = {"name": "mesh", "gears": ["wheel1", "wheel2"], "kind": "external",
              "carrier": None, "sigma": "sigma", "backlash": "exact", "u": "u",
              "u_dot": "u_dot", "force": "mesh_force", "teeth": ["z2", None], "family": ""}

#: option sets generated and committed in generated/ besides each variant's defaults
SHIPPED_OPTIONS: dict[str, list[Options]] = {
    "gear6": [Options(), Options(backlash="smooth")],
    "gear4": [Options(), Options(backlash="smooth")],
    "gear4-paper": [Options()],
    "gear4-torsional": [Options()],
}

#: options that only some variants have (option -> variants); any other option applies to all
OPTION_VARIANTS: dict[str, tuple[str, ...]] = {
    "constraint": ("gear4",),
    "mesh": ("gear6", "gear4", "gear4-torsional"),
}


def check_applicable(variant: str, opts: Options) -> None:
    """Refuse a non-default option that ``variant`` does not have (it would change nothing).

    A drivetrain description (not one of the paper's variants) has every option but the
    ``constraint`` reading, which only ``gear4``'s constraint has."""
    for key in opts.non_default():
        allowed = OPTION_VARIANTS.get(key)
        if variant not in VARIANTS and key != "constraint":
            continue
        if allowed is not None and variant not in allowed:
            raise ValueError(f"option {key}={getattr(opts, key)!r} does not apply to {variant} "
                             f"(only to {', '.join(allowed)})")


@dataclass(frozen=True)
class Switch:
    """A printed error of ``gear4-paper`` that the runtime can switch off (1 = as printed)."""

    name: str
    finding: str
    description: str
    default: float = 1.0


@dataclass
class ModelSpec:
    """A model ready for code generation.

    ``rhs`` and ``outputs`` are in (t, x, p) with the built-in signals; ``rhs_in`` and
    ``outputs_in`` are the same in (t, x, w, p), the model inputs ``w`` (symbols ``inputs``, in
    ABI order) in place of their built-in signals ``builtin`` (one expression in (t, x, p) per
    input): ``rhs`` is ``rhs_in`` with ``w = builtin``.
    """

    variant: str
    options: Options
    states: list[sp.Symbol]
    params: list[sp.Symbol]
    rhs: list[sp.Expr]
    outputs: dict[str, sp.Expr]
    switches: list[Switch] = field(default_factory=list)
    description: str = ""
    inputs: list[sp.Symbol] = field(default_factory=list)
    builtin: list[sp.Expr] = field(default_factory=list)
    rhs_in: list[sp.Expr] = field(default_factory=list)
    outputs_in: dict[str, sp.Expr] = field(default_factory=dict)
    #: the meshes with a dead zone, in the order of their deflections U0, U1 … (manifest)
    meshes: list[dict] = field(default_factory=lambda: [dict(PAPER_MESH)])
    #: the backlash form of every mesh family (a form for all, or {family name: form})
    backlash_forms: str | dict[str, str] = "exact"
    #: the rotor's and the generator's speed state and running sign
    rotor: tuple[str, int] = ("theta1_dot", 1)
    generator: tuple[str, int] = ("theta4_dot", -1)
    #: a drivetrain description's model: its parameters' metadata (unit, description,
    #: constraint, default), output units, the description's content and its hash
    described: dict | None = None
    #: the periodic excitations and their parameters (what the averaged and the periodic
    #: systems of the linear analysis set to zero or to their means; their periods)
    excitations: list[dict] = field(default_factory=list)
    #: which inputs the model has (:func:`derivation.symbols.input_names`; "" = by the
    #: turbine option; "surface" for a rotor driven by a performance surface)
    inputs_kind: str = ""

    @property
    def name(self) -> str:
        """Artifact name: the variant, plus a tag for non-default options."""
        return self.variant + self.options.tag()

    @property
    def prefix(self) -> str:
        """C identifier prefix."""
        return self.name.replace("-", "_")

    @property
    def param_names(self) -> list[str]:
        return [str(s) for s in self.params]

    @property
    def state_names(self) -> list[str]:
        return [str(s) for s in self.states]

    @property
    def input_names(self) -> list[str]:
        return list(input_names(self.inputs_kind or self.options.turbine))


def _params_for(opts: Options, switches: list[Switch]) -> list[sp.Symbol]:
    names = list(CORE_PARAMS) + list(opts.extra_params())
    return [P[n] for n in names] + [sp.Symbol(s.name, real=True) for s in switches]


def paper_excitations(opts: Options) -> list[dict]:
    """The paper's excitations (eqs. 1-3, 5) as the runtime reads them."""
    follows = "angle" if opts.mesh == "rotation" else "time"
    return [
        {"kind": "stiffness", "mesh": "mesh", "form": "sin2", "mean": "K_m0",
         "amplitudes": ["K_0"], "frequency": "f_m" if follows == "time" else None,
         "follows": follows, "teeth": "z2"},
        {"kind": "error", "mesh": "mesh", "form": "sin", "amplitudes": ["e_0"],
         "frequency": "f_e" if follows == "time" else None, "follows": follows, "teeth": "z2"},
        {"kind": "gust", "form": "sin", "amplitudes": ["T_0"], "frequency": "f_i",
         "follows": "time"},
        {"kind": "ripple", "form": "sin", "amplitudes": ["T_j"], "frequency": "w_j",
         "follows": "time" if opts.generator == "time" else "angle", "angular": True},
    ]


def _description_excitations(desc, asm) -> list[dict]:
    """A description's periodic excitations (the meshes' stiffness and transmission error,
    the turbine's gust, the generator's ripple) with their parameters."""
    out = []
    for m in asm.meshes:
        mesh = m["mesh"]
        for kind, sig in (("stiffness", mesh.stiffness), ("error", mesh.te)):
            if sig is None or sig.form == "constant":
                continue
            follows = asm.signal_follows(mesh, sig)
            amps = ([sig.amplitude.name] if sig.amplitude is not None else []) + [
                q.name for q in sig.cos + sig.sin]
            out.append({"kind": kind, "mesh": mesh.name, "form": sig.form,
                        "mean": sig.mean.name if kind == "stiffness" and sig.mean else None,
                        "amplitudes": amps,
                        "frequency": sig.frequency.name if follows == "time" and sig.frequency
                        else None, "follows": follows,
                        "teeth": mesh.teeth_a.name if mesh.teeth_a is not None else None,
                        "harmonics": len(sig.cos) or len(sig.sin) or 1})
    for src in desc.sources.values():
        if src.kind == "turbine":
            out.append({"kind": "gust", "form": "sin", "amplitudes": [src.amplitude.name],
                        "frequency": src.frequency.name, "follows": "time"})
        else:
            out.append({"kind": "ripple", "form": "sin", "amplitudes": [src.amplitude.name],
                        "frequency": src.frequency.name,
                        "follows": asm.generator_follows(src), "angular": True})
    return out


def _from_eom(variant: str, eom: EquationsOfMotion, opts: Options, switches: list[Switch],
              description: str, params: list[sp.Symbol] | None = None,
              builtin: dict[sp.Symbol, sp.Expr] | None = None, **extra) -> ModelSpec:
    """The spec from the equations with the inputs as symbols (the built-in form by
    substituting the built-in signals)."""
    extra.setdefault("excitations", paper_excitations(opts))
    bi = builtin_inputs(opts) if builtin is None else builtin
    kind = extra.get("inputs_kind") or opts.turbine
    rhs_in = list(eom.rhs)
    outs_in = dict(eom.outputs)
    return ModelSpec(variant, opts, list(eom.states),
                     _params_for(opts, switches) if params is None else params,
                     [e.xreplace(bi) for e in rhs_in],
                     {k: v.xreplace(bi) for k, v in outs_in.items()}, switches, description,
                     [W[n] for n in input_names(kind)], list(bi.values()), rhs_in,
                     outs_in, **extra)


def description_spec(desc, opts: Options = Options(), variant: str | None = None) -> ModelSpec:
    """The :class:`ModelSpec` of a drivetrain description (:mod:`derivation.drivetrain`)."""
    from . import lagrange
    from .drivetrain.assemble import Assembly
    from .lagrange import state_symbols, to_states

    check_applicable(variant or desc.name, opts)
    eom = lagrange.description_equations(desc, opts, inputs=True)
    asm = Assembly(desc, opts, inputs=False)
    qs, qds = state_symbols(asm.names)

    def conv(e: sp.Expr) -> sp.Expr:
        return to_states(e, asm.q, asm.qd, qs, qds)

    src = {s.kind: s for s in desc.sources.values()}
    tt = src["turbine"].torque(asm)
    kind = "surface" if asm.turbine_form(src["turbine"]) == "surface" else ""
    sig = {"T_t": conv(tt), "v_wind": P_of(src["turbine"].aero["wind_speed"].name)
           if src["turbine"].aero else None,
           "T_m": conv(src["generator"].torque(asm))}
    if kind:
        sq = src["turbine"].surface["quantities"]
        sig["v_wind"] = P_of(sq["wind_speed"].name)
        sig["pitch"] = P_of(sq["pitch"].name)
    bi = {W[n]: sig[n] for n in input_names(kind or opts.turbine)}
    used: set[sp.Symbol] = set()
    for e in [*eom.rhs, *eom.outputs.values(), *bi.values()]:
        used |= e.free_symbols
    forms = asm.backlash_forms()
    for fam in asm.families:
        used.add(fam.sigma)
        if forms[fam.name] == "smooth":
            used.add(fam.epsilon)
    quantities = desc.quantities()
    names = [n for n in quantities if P_of(n) in used]
    for fam in asm.families:  # a generated width (no quantity of the description)
        if fam.epsilon in used and str(fam.epsilon) not in names:
            names.append(str(fam.epsilon))
    meshes = []
    for m in asm.meshes:
        if m["family"] is None:
            continue
        info = m["mesh"].info()
        info["family"] = m["family"].name
        info["backlash"] = m["form"]
        meshes.append(info)
    units = asm.output_units()
    from .drivetrain.elements.mesh import EPS

    params_info = {}
    for n in names:
        q = quantities.get(n)
        spec_ = q.spec if q is not None else EPS
        params_info[n] = {"unit": spec_.unit, "description": spec_.description,
                          "constraint": spec_.constraint,
                          "default": q.value if q is not None else spec_.default,
                          "where": q.where if q is not None else ""}
    gen_state = f"{desc.body(desc.generator).coordinate}_dot"
    rot_state = f"{desc.body(desc.rotor).coordinate}_dot"
    shafts = [[el.name, desc.body(el.a).coordinate, desc.body(el.b).coordinate,
               el.ratio.name if el.ratio is not None else None]
              for el in desc.elements["shafts"].values()]
    described = {"parameters": params_info, "output_units": units, "shafts": shafts,
                 "hash": desc.content_hash(), "source": desc.source,
                 "reference": desc.reference,
                 "coordinates": {n: (b, k) for n, b, k in desc.coordinates()},
                 "signs": asm.signs["bodies"], "ratios": asm.signs["ratio"],
                 "data": desc.data, "summary": desc.summary}
    return _from_eom(variant or desc.name, eom, opts, [], desc.summary or desc.name,
                     params=[P_of(n) for n in names], builtin=bi, meshes=meshes,
                     excitations=[e for e in _description_excitations(desc, asm)
                                  if all(P_of(a) in used for a in e["amplitudes"])],
                     backlash_forms=forms, rotor=(rot_state, 1),
                     generator=(gen_state, asm.running_sign(desc.generator)),
                     described=described, inputs_kind=kind)


def P_of(name: str) -> sp.Symbol:
    """The symbol of a parameter by name (the same for the paper's and a description's)."""
    return sp.Symbol(name, real=True)


@functools.lru_cache(maxsize=32)
def build_spec(variant: str, opts: Options = Options()) -> ModelSpec:
    """The :class:`ModelSpec` of a variant with the given options."""
    from . import lagrange

    if variant in VARIANTS:
        check_applicable(variant, opts)
    else:
        from .drivetrain import shipped, shipped_names

        if variant in shipped_names():
            return description_spec(shipped(variant), opts, variant)
    if variant == "gear6":
        return _from_eom(variant, lagrange.gear6(opts, inputs=True), opts, [],
                         "Lagrange's equations of the 6-DOF model (4 torsional + 2 axial DOF)")
    if variant == "gear4":
        x3 = "r3 th3" if opts.constraint == "printed" else "-r3 th3 (mirrored reading)"
        return _from_eom(variant, lagrange.gear4(opts, inputs=True), opts, [],
                         f"Lagrange's equations with the no-slip constraint x2 = r2 th2, x3 = {x3}")
    if variant == "gear4-torsional":
        return _from_eom(variant, lagrange.gear4_torsional(opts, inputs=True), opts, [],
                         "Lagrange's equations with the axial coordinates held at zero "
                         "(x2 = x3 = 0): the torsional model, which keeps its rigid-body mode")
    if variant == "gear4-paper":
        from . import paper

        eom = paper.gear4_paper(opts=opts, switches=True, inputs=True)
        sw = [Switch(r.switch, r.id, r.description) for r in paper.REPAIRS]
        return _from_eom(variant, eom, opts, sw,
                         "the paper's eqs. (16)-(19) as printed (eq. 19's left side read as "
                         "th4''), every other printed error switchable")
    raise ValueError(f"unknown variant {variant!r}")


# ---------------------------------------------------------------------------------------------
# lowering
# ---------------------------------------------------------------------------------------------
BACKLASH_FUNCS = (bl.G, bl.f, bl.h, bl.hp)


@dataclass
class Lowered:
    """A model split into levels, backlash concrete, ready to print.

    ``prepared``: list of (symbol, expression in parameters);
    ``phasors``: list of (a, b) with sin/cos(a t + b), a, b in prepared symbols;
    ``excitation``: list of (symbol, expression in t, phasor and prepared symbols);
    ``intermediates``: list of (symbol, expression) — the backlash arguments (mesh
    deflections) computed once at the state level;
    ``shared``: list of (symbol, expression) — the backlash terms several rows of ``rhs_in``
    share (the mesh force, :mod:`derivation.shared_terms`), computed once at the state level
    after the intermediates; ``rhs_in`` uses them, every other expression is written out;
    ``rhs``, ``jac`` (dense list of lists), ``outputs`` (name → expression) at the state level;
    the same with the model inputs (symbols ``inputs``) in place of their built-in signals:
    ``rhs_in``, ``jac_in`` (∂/∂x at fixed w), ``jacw_in`` (∂/∂w, nx × nw), ``outputs_in``; and
    ``builtin``, the built-in signal of each input at the state level.
    """

    spec: ModelSpec
    prepared: list[tuple[sp.Symbol, sp.Expr]]
    phasors: list[tuple[sp.Expr, sp.Expr]]
    phasor_symbols: list[tuple[sp.Symbol, sp.Symbol]]
    excitation: list[tuple[sp.Symbol, sp.Expr]]
    intermediates: list[tuple[sp.Symbol, sp.Expr]]
    rhs: list[sp.Expr]
    jac: list[list[sp.Expr]]
    outputs: dict[str, sp.Expr]
    # the concrete, unlifted expressions (for the oracle tests and CasADi)
    rhs_plain: list[sp.Expr]
    jac_plain: list[list[sp.Expr]]
    outputs_plain: dict[str, sp.Expr]
    inputs: list[sp.Symbol] = field(default_factory=list)
    builtin: list[sp.Expr] = field(default_factory=list)
    rhs_in: list[sp.Expr] = field(default_factory=list)
    jac_in: list[list[sp.Expr]] = field(default_factory=list)
    jacw_in: list[list[sp.Expr]] = field(default_factory=list)
    outputs_in: dict[str, sp.Expr] = field(default_factory=dict)
    builtin_plain: list[sp.Expr] = field(default_factory=list)
    rhs_in_plain: list[sp.Expr] = field(default_factory=list)
    outputs_in_plain: dict[str, sp.Expr] = field(default_factory=dict)
    shared: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    #: the family (mesh) of each backlash argument U<k>, by its symbol
    families: dict[sp.Symbol, str] = field(default_factory=dict)


def _intermediate_args(exprs: list[sp.Expr], funcs: tuple[type, ...]
                       ) -> tuple[list[sp.Expr], dict[sp.Expr, str]]:
    """The backlash arguments (mesh deflections) of ``exprs``, sorted, and each one's family."""
    args: dict[sp.Expr, str] = {}
    for e in exprs:
        for a in e.atoms(*funcs):  # one traversal for every function
            args.setdefault(a.args[0], bl.family_of(type(a)).name)
    keys = sorted(args, key=KEY)
    return keys, args


def lower(spec: ModelSpec) -> Lowered:
    """Compact, differentiate, name the backlash arguments, concretise and lift ``spec``."""
    states, ws = spec.states, spec.inputs
    d_term: dict[tuple[sp.Expr, sp.Symbol], sp.Expr] = {}  # each term differentiated once
    row_terms: dict[sp.Expr, list[tuple[sp.Expr, set]]] = {}  # a row's terms, their symbols

    def derivative(e: sp.Expr, x: sp.Symbol) -> sp.Expr:
        """``compact(sp.diff(e, x))``, the same expression: the derivative of a sum is the sum
        of its terms' (those free of ``x`` contribute the zeros ``Add`` drops), the terms
        differentiated once for every row they are in (the rows with and without the model
        inputs share most of theirs)."""
        if e not in row_terms:
            row_terms[e] = [(a, a.free_symbols) for a in sp.Add.make_args(e)]
        terms = [a for a, fs in row_terms[e] if x in fs]
        if not terms:
            return sp.Integer(0)
        for a in terms:
            if (a, x) not in d_term:
                d_term[(a, x)] = sp.diff(a, x)
        return compact(sp.Add(*[d_term[(a, x)] for a in terms]), states)

    def jacobian(exprs: list[sp.Expr], wrt: list[sp.Symbol]) -> list[list[sp.Expr]]:
        return [[derivative(e, x) for x in wrt] for e in exprs]

    rhs = [compact(e, states) for e in spec.rhs]
    jac = jacobian(rhs, states)
    outs = {k: compact(v, states) for k, v in spec.outputs.items()}
    rhs_in = [compact(e, states) for e in spec.rhs_in]
    # the rows of rhs_in as printed: the mesh force they share computed once
    funcs = bl.all_funcs()
    rhs_in_rows, shared = share_backlash_terms(rhs_in, states, ws, spec.params, funcs)
    jac_in, jacw_in = jacobian(rhs_in, states), jacobian(rhs_in, ws)
    outs_in = {k: compact(v, states) for k, v in spec.outputs_in.items()}
    builtin = [compact(e, states) for e in spec.builtin]
    flat_in = (rhs_in + [e for row in jac_in + jacw_in for e in row] + list(outs_in.values())
               + builtin)
    flat = rhs + [e for row in jac for e in row] + list(outs.values()) + flat_in
    args, fam_of = _intermediate_args(flat, funcs)
    usyms = [sp.Symbol(f"U{k}", real=True) for k in range(len(args))]
    to_u = {}
    for fn in funcs:
        for a, s in zip(args, usyms, strict=True):
            to_u[fn(a)] = fn(s)
    forms = spec.backlash_forms if spec.described else spec.options.backlash

    concrete: dict[tuple[sp.Expr, bool], sp.Expr] = {}  # each expression concretised once

    def conc(e: sp.Expr, ad: bool = False) -> sp.Expr:
        if (e, ad) not in concrete:
            concrete[(e, ad)] = bl.concretize(e.xreplace(to_u), forms, ad)
        return concrete[(e, ad)]

    back = dict(zip(usyms, args, strict=True))

    plains: dict[sp.Expr, sp.Expr] = {}

    def plain(e: sp.Expr) -> sp.Expr:  # what CasADi differentiates algorithmically
        if e not in plains:  # the rows with and without the inputs share most entries
            plains[e] = conc(e, ad=True).xreplace(back)
        return plains[e]

    lf = Lifter(spec.params, t)

    def lift(e: sp.Expr) -> sp.Expr:
        return lf.lift(conc(e))

    inter = [(s, lf.lift(a)) for s, a in zip(usyms, args, strict=True)]
    rhs_l = [lift(e) for e in rhs]
    jac_l = [[lift(e) for e in row] for row in jac]
    outs_l = {k: lift(v) for k, v in outs.items()}
    shared_l = [(sym, lift(e)) for sym, e, _ in shared]
    rhs_in_l = [lift(e) for e in rhs_in_rows]
    jac_in_l = [[lift(e) for e in row] for row in jac_in]
    jacw_in_l = [[lift(e) for e in row] for row in jacw_in]
    outs_in_l = {k: lift(v) for k, v in outs_in.items()}
    builtin_l = [lift(e) for e in builtin]
    prepared = [(s, e) for e, s in lf.pp.items()]
    excitation = [(s, e) for e, s in lf.ex.items()]
    ph_syms = [lf._ph_sym[k] for k in lf._ph_sym]
    return Lowered(spec, prepared, list(lf.phasors), ph_syms, excitation, inter, rhs_l, jac_l,
                   outs_l, [plain(e) for e in rhs], [[plain(e) for e in row] for row in jac],
                   {k: plain(v) for k, v in outs.items()}, list(ws), builtin_l, rhs_in_l,
                   jac_in_l, jacw_in_l, outs_in_l, [plain(e) for e in builtin],
                   [plain(e) for e in rhs_in], {k: plain(v) for k, v in outs_in.items()},
                   shared_l, {s: fam_of[a] for s, a in zip(usyms, args, strict=True)})
