"""C99 code generation from a lowered model.

For a model with prefix ``v`` the generated ``v.h``/``v.c`` provide (documented in the header,
the ABI described once in :mod:`.abi`): the binding ABI ``v_rhs``/``v_jac``; the prepared-
parameter fast path (``v_prepare``, ``v_phasors``, ``v_excite``, ``v_rhs_prepared``,
``v_jac_prepared``, ``v_out_prepared``, the one-sided right-hand side ``v_rhs_side``); derived
outputs ``v_out``; a fixed-step RK4 (``v_rk4_step``, the whole trajectory loop ``v_rk4``, its
event-accurate variant and the ensemble ``v_rk4_ensemble``) and the variational equations
``v_rk4_monodromy`` for Floquet analysis.

Modules, by concept: :mod:`.printer` (the strict C99 printer and its CSE blocks),
:mod:`.functions` (the per-variant bodies on one state vector), :mod:`.sides` (the right-hand
side on each side of the contact), :mod:`.ensemble` (the fused SIMD ensemble kernel),
:mod:`.header` (``v.h``), :mod:`.abi` (the exported signatures, for the header and the
manifest), :mod:`.template` (the hand-written C, files in this package: the start of every
source ``prelude.c``, the contact-statistics accumulator of the RK4 loops ``contact.c``, the
integrator runtime ``runtime.c``, the ensemble loops ``ensemble.c``, the model-input entry
points and the RK4 loop with input sources ``inputs.c``, the entry-point documentation
``runtime.h``).

The state-level code of the right-hand side is emitted once as text with access macros
(``X(i)``, ``PP(i)``, ``E(i)``, ``OUT(i)``) and compiled twice: for one state vector, and
inside a loop over a block of ensemble members laid out as struct-of-arrays, where gcc
vectorises it. Both compile to the same IEEE operations in the same order (the fused
multiply-adds written out by the printer, ``MADD``; no implicit contraction, no
reassociation), so an ensemble member is bit-identical to the same run alone.
"""

from __future__ import annotations

from ..spec import Lowered
from . import abi, ensemble, functions, template
from .header import BLOCK, header
from .printer import c_string, enum_name, named_excitations, named_prepared

__all__ = ["BLOCK", "RESYNC", "abi", "generate"]

RESYNC = 256  # phasors are recomputed with sin/cos every RESYNC steps (bounds rounding drift)


def _index_names(lo: Lowered) -> str:
    """Enums naming the prepared values that are a parameter and the excitations that are a
    named output, as they are (the bodies print ``PP(<V>_PP_T_0)``, ``E(<V>_E_K_m)``)."""
    V = lo.spec.prefix.upper()
    out = ["/* prepared values pp[] that are a parameter, excitations e[] that are an output */\n"]
    for kind, named in (("PP", named_prepared(lo)), ("E", named_excitations(lo))):
        if named:
            out.append("enum {\n" + "".join(f"    {V}_{kind}_{n} = {i},\n"
                                            for i, n in sorted(named.items())) + "};\n")
    return "".join(out) + "\n" if len(out) > 1 else ""


def _mesh_constants(lo: Lowered, output_names: list[str]) -> str:
    """The meshes as the runtime template reads them: their count (at least 1 for array
    sizes), each one's half-backlash parameter, the first one's deflection in the outputs,
    and the generator's speed in its sense of rotation (what the controllers read)."""
    spec = lo.spec
    V = spec.prefix.upper()
    nm = len(spec.meshes)
    sig = ", ".join(f"{V}_P_{m['sigma']}" for m in spec.meshes) or "0"
    first = spec.meshes[0]["u"] if spec.meshes else None
    y = f"{V}_Y_{enum_name(first)}" if first else "-1"
    gen, sign = spec.generator
    omega = f"((x)[{V}_X_{enum_name(gen)}])" if sign > 0 else f"(-(x)[{V}_X_{enum_name(gen)}])"
    return (f"#define {V}_NM_ {max(nm, 1)}\n"
            f"/* each mesh's half backlash: its index in p[] */\n"
            f"static const int64_t {spec.prefix}_mesh_sigma[{V}_NM_] = {{{sig}}};\n"
            f"#define {V}_Y_MESH {y}  /* the first mesh's deflection in y[] */\n"
            f"/* the generator's speed in its sense of rotation */\n"
            f"#define {V}_GEN_OMEGA(x) {omega}\n\n")


def _surfaces(lo: Lowered) -> str:
    """The rotor performance surfaces the model calls (their data and evaluators)."""
    from ..drivetrain import surface

    exprs = (list(lo.rhs) + [e for row in lo.jac for e in row] + list(lo.outputs.values())
             + list(lo.rhs_in) + [e for row in lo.jac_in + lo.jacw_in for e in row]
             + list(lo.outputs_in.values()) + list(lo.builtin) + [e for _, e in lo.shared]
             + [e for _, e in lo.intermediates])
    return surface.c_code(surface.used_functions(exprs))


_NO_ENSEMBLES = "#ifndef GEARSYM_NO_ENSEMBLES\n"


def source(lo: Lowered, stamp: str, output_names: list[str]) -> str:
    """The text of ``<v>.c``."""
    spec = lo.spec
    v = spec.prefix
    V = v.upper()
    b = functions.bodies(lo, output_names)
    names = "".join(
        f"const char *const {v}_{what}_names[{V}_{n}] = {{"
        + ", ".join(c_string(s) for s in lst) + "};\n"
        for what, n, lst in (("state", "NX", spec.state_names),
                             ("param", "NP", spec.param_names),
                             ("output", "NY", output_names),
                             ("input", "NW", spec.input_names)))
    return "".join([
        f"/* {v}.c — generated by gearsym derive; do not edit.\n * {stamp}\n */\n",
        f'#include "{v}.h"\n',
        template.render("prelude.c", v),
        # array sizes (at least 1: C has no empty arrays), the phasor resynchronisation and
        # whether the right-hand side switches at the contact boundary (the event RK4 is
        # plain RK4 when it does not)
        f"#define {V}_NPP_ {max(len(lo.prepared), 1)}\n"
        f"#define {V}_NE_ {max(len(lo.excitation), 1)}\n"
        f"#define {V}_NPH_ {max(2 * len(lo.phasors), 1)}\n#define {V}_RESYNC {RESYNC}\n"
        f"#define {V}_SWITCHED {int(b.switched)}\n",
        _mesh_constants(lo, output_names),
        names + "\n",
        _index_names(lo),
        _surfaces(lo),
        functions.scalar_functions(v, len(spec.states), len(lo.inputs), b),
        # the ensembles' block kernels and loops, left out with -DGEARSYM_NO_ENSEMBLES (an FMU
        # calls none of them; the portable build compiles them once per x86-64 level)
        _NO_ENSEMBLES,
        ensemble.step_block(v, b, len(spec.states), 2 * len(lo.phasors)),
        ensemble.excite_block(v, b),
        ensemble.u_block(v, b),
        "#endif /* GEARSYM_NO_ENSEMBLES */\n\n",
        template.render("contact.c", v),
        "\n",
        template.render("runtime.c", v),
        "\n",
        _NO_ENSEMBLES,
        template.render("ensemble.c", v),
        "#endif /* GEARSYM_NO_ENSEMBLES */\n\n",
        template.render("inputs.c", v),
    ])


def generate(lo: Lowered, stamp: str, units: dict[str, str], descriptions: dict[str, str],
             output_names: list[str]) -> tuple[str, str]:
    """Return (header text, source text) for a lowered model.

    ``units``: engineering unit of every state, parameter and output ("" if dimensionless);
    ``descriptions``: of every parameter, without its unit; ``output_names`` in ABI order.
    """
    return header(lo, stamp, units, descriptions, output_names), source(lo, stamp, output_names)
