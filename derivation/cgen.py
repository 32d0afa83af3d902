"""C99 code generation from a lowered model.

For a model with prefix ``v`` the generated ``v.h``/``v.c`` provide (see the header text
written by :func:`header`): the binding ABI ``v_rhs``/``v_jac``; the prepared-parameter fast
path (``v_prepare``, ``v_phasors``, ``v_excite``, ``v_rhs_prepared``, ``v_jac_prepared``,
``v_out_prepared``); derived outputs ``v_out``; a fixed-step RK4 (``v_rk4_step``, the whole
trajectory loop ``v_rk4``, its event-accurate variant and the ensemble ``v_rk4_ensemble``) and
the variational equations ``v_rk4_monodromy`` for Floquet analysis.

The state-level code of the right-hand side is emitted once as text with access macros
(``X(i)``, ``PP(i)``, ``E(i)``, ``OUT(i)``) and compiled twice: for one state vector, and
inside a loop over a block of ensemble members laid out as struct-of-arrays, where gcc
vectorises it. Both compile to the same IEEE operations in the same order (no FP contraction,
no reassociation), so an ensemble member is bit-identical to the same run alone.
"""

from __future__ import annotations

import re

import sympy as sp
from sympy.printing.c import C99CodePrinter

from .spec import Lowered

RESYNC = 256  # phasors are recomputed with sin/cos every RESYNC steps (bounds rounding drift)
BLOCK = 16  # ensemble members per SIMD block (measured: 16 beats 4, 8, 32 with AVX-512)


class _Printer(C99CodePrinter):
    """C99 printer: strict, array-mapped symbols, cheap small powers."""

    def __init__(self, mapping: dict[sp.Symbol, str]) -> None:
        super().__init__({"strict": True})
        self._map = mapping

    def _print_Symbol(self, expr: sp.Symbol) -> str:  # noqa: N802 (SymPy printer protocol)
        name = self._map.get(expr)
        if name is not None:
            return name
        return super()._print_Symbol(expr)

    def _print_Pi(self, expr: sp.Expr) -> str:  # noqa: N802 (M_PI is not ISO C99)
        return "3.14159265358979323846"

    def _print_Exp1(self, expr: sp.Expr) -> str:  # noqa: N802
        return "2.71828182845904523536"

    def _print_Pow(self, expr: sp.Pow) -> str:  # noqa: N802
        b, e = expr.base, expr.exp
        if e.is_Integer:
            n = int(e)
            if 1 < n <= 4:
                s = self.parenthesize(b, 100)
                return "(" + "*".join([s] * n) + ")"
            if n == -1:
                return f"(1.0/{self.parenthesize(b, 100)})"
            if -4 <= n < -1:
                s = self.parenthesize(b, 100)
                return "(1.0/(" + "*".join([s] * (-n)) + "))"
        if e == sp.Rational(1, 2):
            return f"sqrt({self._print(b)})"
        if e == sp.Rational(-1, 2):
            return f"(1.0/sqrt({self._print(b)}))"
        if e == sp.Rational(3, 2):
            return f"(({self._print(b)})*sqrt({self._print(b)}))"
        if e == sp.Rational(-3, 2):
            return f"(1.0/(({self._print(b)})*sqrt({self._print(b)})))"
        return super()._print_Pow(expr)

    def _print_Piecewise(self, expr: sp.Piecewise) -> str:  # noqa: N802
        if expr.args[-1].cond != True:  # noqa: E712 (SymPy boolean)
            raise ValueError("Piecewise without a default branch cannot be printed")
        out = self._print(expr.args[-1].expr)
        for e, c in reversed(expr.args[:-1]):
            out = f"(({self._print(c)}) ? ({self._print(e)}) : ({out}))"
        return out


def _cse_block(assign: list[tuple[str, sp.Expr]], printer: _Printer, tmp: str,
               indent: str = "    ") -> list[str]:
    """CSE over all right-hand sides; returns C statements ``target = expr;``."""
    exprs = [e for _, e in assign]
    if not exprs:
        return []
    reps, red = sp.cse(exprs, symbols=sp.numbered_symbols(tmp, real=True), order="canonical")
    lines = []
    for s, e in reps:
        printer._map[s] = str(s)
        lines.append(f"{indent}const double {s} = {printer.doprint(e)};")
    for (target, _), e in zip(assign, red, strict=True):
        lines.append(f"{indent}{target} = {printer.doprint(e)};")
    return lines


def _mapping(lo: Lowered) -> dict[sp.Symbol, str]:
    m: dict[sp.Symbol, str] = {}
    for i, s in enumerate(lo.spec.states):
        m[s] = f"X({i})"
    for i, s in enumerate(lo.spec.params):
        m[s] = f"P({i})"
    for i, (s, _) in enumerate(lo.prepared):
        m[s] = f"PP({i})"
    for i, (s, _) in enumerate(lo.excitation):
        m[s] = f"E({i})"
    for k, (ss, cc) in enumerate(lo.phasor_symbols):
        m[ss] = f"PH({2 * k})"
        m[cc] = f"PH({2 * k + 1})"
    for s, _ in lo.intermediates:
        m[s] = str(s)
    m[sp.Symbol("t")] = "t"
    return m


def _state_body(lo: Lowered, targets: list[tuple[str, sp.Expr]], tmp: str) -> list[str]:
    pr = _Printer(_mapping(lo))
    lines = []
    used = set().union(*[e.free_symbols for _, e in targets]) if targets else set()
    for s, e in lo.intermediates:
        if s in used or any(s in e2.free_symbols for _, e2 in targets):
            lines.append(f"    const double {s} = {pr.doprint(e)};")
    return lines + _cse_block(targets, pr, tmp)


def _c_comment(text: str) -> str:
    return text.replace("*/", "* /")


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def generate(lo: Lowered, stamp: str, units: dict[str, str], descriptions: dict[str, str],
             output_names: list[str]) -> tuple[str, str]:
    """Return (header text, source text) for a lowered model."""
    spec = lo.spec
    v = spec.prefix
    V = v.upper()
    nx, np_ = len(spec.states), len(spec.params)
    npp, ne, nph = len(lo.prepared), len(lo.excitation), 2 * len(lo.phasors)
    ny = len(output_names)
    nq = nx // 2

    # ---------------------------------------------------------------- state-level bodies
    rhs_t = [(f"OUT({i})", e) for i, e in enumerate(lo.rhs)]
    jac_t = [(f"OUT({i * nx + j})", e) for i, row in enumerate(lo.jac)
             for j, e in enumerate(row) if e != 0]
    out_t = [(f"OUT({i})", lo.outputs[n]) for i, n in enumerate(output_names)]
    rhs_body = _state_body(lo, rhs_t, "w")
    jac_body = _state_body(lo, jac_t, "w")
    out_body = _state_body(lo, out_t, "w")
    # the mesh deflection and its rate (the event-located RK4 interpolates u with both)
    u_body = _state_body(lo, [("OUT(0)", lo.outputs["u"]), ("OUT(1)", lo.outputs["u_dot"])],
                         "w")

    pr = _Printer(_mapping(lo))
    prep_body = _cse_block([(f"PP({i})", e) for i, (_, e) in enumerate(lo.prepared)], pr, "q")
    pr = _Printer(_mapping(lo))
    exc_body = _cse_block([(f"E({i})", e) for i, (_, e) in enumerate(lo.excitation)], pr, "z")
    # the excitations the right-hand side needs (the integrators compute only those)
    used = set().union(*[e.free_symbols for e in lo.rhs], lo.outputs["u"].free_symbols,
                       lo.outputs["u_dot"].free_symbols,
                       *[e.free_symbols for _, e in lo.intermediates])
    pr = _Printer(_mapping(lo))
    exc_rhs_body = _cse_block([(f"E({i})", e) for i, (s, e) in enumerate(lo.excitation)
                               if s in used], pr, "z")
    pr = _Printer(_mapping(lo))
    ph_lines, rot_lines = [], []
    for k, (a, b) in enumerate(lo.phasors):
        arg = pr.doprint(a) + "*t" + ("" if b == 0 else " + " + pr.doprint(b))
        ph_lines.append(f"    PH({2 * k}) = sin({arg});")
        ph_lines.append(f"    PH({2 * k + 1}) = cos({arg});")
        rot_lines.append(f"    ROT({2 * k}) = sin({pr.doprint(a)}*half_h);")
        rot_lines.append(f"    ROT({2 * k + 1}) = cos({pr.doprint(a)}*half_h);")
    # the simple public call computes only what the right-hand side needs: the sin/cos its
    # excitations use and the prepared parameters of those and of the state level
    exc_used = [e for s_, e in lo.excitation if s_ in used]
    ph_used = set().union(*[e.free_symbols for e in exc_used]) if exc_used else set()
    ph_rhs_lines = []
    pp_used = set(used)
    for e in exc_used:
        pp_used |= e.free_symbols
    for k, ((a, b), (ss, cc)) in enumerate(zip(lo.phasors, lo.phasor_symbols, strict=True)):
        arg = pr.doprint(a) + "*t" + ("" if b == 0 else " + " + pr.doprint(b))
        if ss in ph_used:
            ph_rhs_lines.append(f"    PH({2 * k}) = sin({arg});")
        if cc in ph_used:
            ph_rhs_lines.append(f"    PH({2 * k + 1}) = cos({arg});")
        if ss in ph_used or cc in ph_used:
            pp_used |= a.free_symbols | sp.sympify(b).free_symbols
    pr = _Printer(_mapping(lo))
    prep_rhs_body = _cse_block([(f"PP({i})", e) for i, (s_, e) in enumerate(lo.prepared)
                                if s_ in pp_used], pr, "q")

    def fn(sig: str, body: list[str], macros: dict[str, str], loop: bool = False) -> str:
        d = "".join(f"#define {k} {val}\n" for k, val in macros.items())
        u = "".join(f"#undef {k.split('(')[0]}\n" for k in macros)
        if loop:
            inner = "\n".join("    " + ln for ln in body)
            text = f"{sig}\n{{\n    int b;\n    for (b = 0; b < {V}_BLOCK; ++b) {{\n{inner}\n    }}\n}}\n"
        else:
            text = f"{sig}\n{{\n" + "\n".join(body) + "\n}\n"
        return d + text + u

    scal = {"X(i)": "x[i]", "PP(i)": "pp[i]", "E(i)": "e[i]", "OUT(i)": "out[i]"}
    cx = "const double *restrict"
    src: list[str] = []
    src.append(f"/* {v}.c — generated by gearsym derive; do not edit.\n * {stamp}\n */\n")
    src.append(f'#include "{v}.h"\n#include <float.h>\n#include <math.h>\n#include <stdint.h>\n#include <string.h>\n'
               "#ifdef _OPENMP\n#include <omp.h>\n#endif\n\n")
    src.append("/* 512-bit vectors pay off in the ensemble blocks only (measured; the scalar RK4\n"
               "   loop is faster without them), so they are asked for per function */\n"
               "#if defined(__GNUC__) && !defined(__clang__) && defined(__AVX512F__)\n"
               "#define GEARSYM_WIDE __attribute__((target(\"prefer-vector-width=512\")))\n"
               "#else\n#define GEARSYM_WIDE\n#endif\n\n")
    src.append(f"#define {V}_NPP_ {max(npp, 1)}\n#define {V}_NE_ {max(ne, 1)}\n"
               f"#define {V}_NPH_ {max(nph, 1)}\n#define {V}_RESYNC {RESYNC}\n\n")
    # names
    src.append(f"const char *const {v}_state_names[{V}_NX] = {{"
               + ", ".join(_c_string(n) for n in spec.state_names) + "};\n")
    src.append(f"const char *const {v}_param_names[{V}_NP] = {{"
               + ", ".join(_c_string(n) for n in spec.param_names) + "};\n")
    src.append(f"const char *const {v}_output_names[{V}_NY] = {{"
               + ", ".join(_c_string(n) for n in output_names) + "};\n\n")
    src.append(fn(f"void {v}_prepare(const double *p, double *pp)", prep_body,
                  {"P(i)": "p[i]", "PP(i)": "pp[i]"}))
    src.append(fn(f"static void {v}_prepare_rhs(const double *p, double *pp)",
                  ["    (void)p; (void)pp;"] + prep_rhs_body, {"P(i)": "p[i]", "PP(i)": "pp[i]"}))
    src.append(fn(f"static void {v}_phasors_rhs(double t, const double *pp, double *ph)",
                  ["    (void)t; (void)pp; (void)ph;"] + ph_rhs_lines,
                  {"PP(i)": "pp[i]", "PH(i)": "ph[i]"}))
    src.append(fn(f"void {v}_phasors(double t, const double *pp, double *ph)",
                  ph_lines + ["    (void)t; (void)pp; (void)ph;"] if not ph_lines else ph_lines,
                  {"PP(i)": "pp[i]", "PH(i)": "ph[i]"}))
    exc_pre = ["    (void)t; (void)ph; (void)pp; (void)e;"]
    src.append(fn(f"void {v}_excite(double t, const double *ph, const double *pp, double *e)",
                  exc_pre + exc_body, {"PP(i)": "pp[i]", "PH(i)": "ph[i]", "E(i)": "e[i]"}))
    pre = ["    (void)x; (void)pp; (void)e;"]
    src.append(fn(f"static inline void {v}_rhs_core({cx} x, {cx} pp, {cx} e, "
                  "double *restrict out)", pre + rhs_body, scal))
    src.append(f"void {v}_rhs_prepared({cx} x, {cx} pp, {cx} e, double *restrict out)\n"
               f"{{\n    {v}_rhs_core(x, pp, e, out);\n}}\n")
    src.append(fn(f"static inline void {v}_u_core({cx} x, {cx} pp, {cx} e, double *out)",
                  pre + u_body, scal))
    src.append(fn(f"static inline void {v}_excite_rhs(double t, {cx} ph, {cx} pp, "
                  "double *restrict e)", exc_pre + exc_rhs_body,
                  {"PP(i)": "pp[i]", "PH(i)": "ph[i]", "E(i)": "e[i]"}))
    src.append(fn(f"void {v}_jac_prepared({cx} x, {cx} pp, {cx} e, double *restrict out)",
                  pre + [f"    memset(out, 0, sizeof(double)*{nx * nx});"] + jac_body, scal))
    src.append(fn(f"void {v}_out_prepared({cx} x, {cx} pp, {cx} e, double *restrict out)",
                  pre + out_body, scal))
    # block versions (static, vectorised across members)
    # one whole RK4 step per member inside one loop over the block: the stage values stay in
    # registers (no memory traffic between four separate kernels); the operations and their
    # order are those of the scalar path, so results stay bit-identical
    stage = []
    specs = [("x", "e0", "k1", None), ("xs", "eh", "k2", "hh * k1"), ("xs", "eh", "k3", "hh * k2"),
             ("xs", "e1", "k4", "h * k3")]
    stage.append(f"double xs[{V}_NX], k1[{V}_NX], k2[{V}_NX], k3[{V}_NX], k4[{V}_NX];")
    stage.append(f"double phh[{V}_NPH_], ph1[{V}_NPH_], eh[{V}_NE_], e1[{V}_NE_];")
    stage.append("int i, j;")
    # phasors advanced by the same rotation expressions as the scalar path
    for src_ph, dst in (("ph0[j * " + V + "_BLOCK + b]", "phh"), ("phh[j]", "ph1")):
        s_ = src_ph
        c_ = src_ph.replace("[j", "[(j + 1)") if "BLOCK" in src_ph else "phh[j + 1]"
        stage.append(f"for (j = 0; j + 1 < {V}_NPH; j += 2) {{")
        stage.append(f"    const double s = {s_}, c = {c_};")
        stage.append(f"    const double rs = rot[j * {V}_BLOCK + b], "
                     f"rc = rot[(j + 1) * {V}_BLOCK + b];")
        stage.append(f"    {dst}[j] = s * rc + c * rs;")
        stage.append(f"    {dst}[j + 1] = c * rc - s * rs;")
        stage.append("}")
        e_dst = "eh" if dst == "phh" else "e1"
        stage.append("{")
        stage.append(f"#define PH(i) {dst}[i]\n#define E(i) {e_dst}[i]")
        stage += [ln for ln in exc_rhs_body]
        stage.append("#undef PH\n#undef E")
        stage.append("}")
    for src_x, e_name, k_name, comb in specs:
        if comb is not None:
            kk, ko = comb.split(" * ")
            stage.append(f"for (i = 0; i < {V}_NX; ++i) xs[i] = xb[i * {V}_BLOCK + b] + "
                         f"{kk} * {ko}[i];")
        xm = "xb[(i)*" + V + "_BLOCK + b]" if src_x == "x" else "xs[i]"
        em = f"e0[(i)*{V}_BLOCK + b]" if e_name == "e0" else f"{e_name}[i]"
        stage.append("{")
        stage.append(f"#define X(i) {xm}\n#define E(i) {em}\n#define OUT(i) {k_name}[i]")
        stage += [ln for ln in rhs_body if not ln.strip().startswith("(void)")]
        stage.append("#undef X\n#undef E\n#undef OUT")
        stage.append("}")
    stage.append(f"for (i = 0; i < {V}_NX; ++i) xb[i * {V}_BLOCK + b] = xb[i * {V}_BLOCK + b] "
                 "+ h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);")
    # the next step starts from the phasors and excitations at t + h
    stage.append(f"for (j = 0; j < {V}_NPH; ++j) ph0[j * {V}_BLOCK + b] = ph1[j];")
    used_idx = [i for i, (sym, _) in enumerate(lo.excitation) if sym in used]
    stage += [f"e0[{k} * {V}_BLOCK + b] = e1[{k}];" for k in used_idx]
    step_blk = ("#define PP(i) pp[(i)*" + V + "_BLOCK + b]\n"
                f"GEARSYM_WIDE static void {v}_step_block(double *restrict xb, {cx} pp, "
                f"{cx} rot, double *restrict ph0, double *restrict e0, double t, double h)\n{{\n"
                "    const double hh = 0.5 * h, h6 = h / 6.0;\n    int b;\n    (void)t;\n"
                f"    for (b = 0; b < {V}_BLOCK; ++b) {{\n"
                + "\n".join("        " + ln for ln in stage)
                + "\n    }\n}\n#undef PP\n")
    src.append(step_blk)
    exc_blk = {"PP(i)": f"pp[(i)*{V}_BLOCK + b]", "PH(i)": f"ph[(i)*{V}_BLOCK + b]",
               "E(i)": f"e[(i)*{V}_BLOCK + b]"}
    src.append(fn(f"GEARSYM_WIDE static void {v}_excite_block(double t, {cx} ph, {cx} pp, double *restrict e)",
                  exc_pre + exc_rhs_body, exc_blk, loop=True))
    src.append(_RUNTIME.replace("@v@", v).replace("@V@", V).replace("@NQ@", str(nq))
               .replace("@ROT@", "\n".join(rot_lines) if rot_lines else "    (void)pp; (void)half_h; (void)rot;"))
    source = "".join(src)

    # ------------------------------------------------------------------ header
    hdr = [f"/* {v}.h — generated by gearsym derive; do not edit.\n * {stamp}\n *\n"]
    hdr.append(f" * Model {spec.name}: {_c_comment(spec.description)}.\n")
    opts = spec.options
    hdr.append(f" * Options: mesh_damping={opts.mesh_damping}, backlash={opts.backlash}, "
               f"generator={opts.generator}, turbine={opts.turbine}.\n")
    hdr.append(" * Units: SI (kg, m, s, N); angles in rad; frequencies f_* in Hz.\n")
    hdr.append(" * Sign convention (eq. 7): u = r2 cos(beta) th2 + r3 cos(beta) th3 + sin(beta) x2"
               " - sin(beta) x3 - e(t);\n *   th3 and th4 run negative when th1 runs positive.\n *\n")
    hdr.append(" * States x[] (index: name):\n")
    for i, n in enumerate(spec.state_names):
        hdr.append(f" *   {i:2d}  {n}\n")
    hdr.append(" * Parameters p[] (index: name [unit] description):\n")
    for i, n in enumerate(spec.param_names):
        hdr.append(f" *   {i:2d}  {n} [{units.get(n, '1')}] {_c_comment(descriptions.get(n, ''))}\n")
    hdr.append(" * Outputs y[] of _out (index: name):\n")
    for i, n in enumerate(output_names):
        hdr.append(f" *   {i:2d}  {n}\n")
    hdr.append(_HEADER_DOC.replace("@v@", v).replace("@V@", V))
    hdr.append(" */\n")
    guard = f"GEARSYM_{V}_H"
    hdr.append(f"#ifndef {guard}\n#define {guard}\n\n#ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n")
    hdr.append(f"#define {V}_NX {nx}\n#define {V}_NP {np_}\n#define {V}_NY {ny}\n"
               f"#define {V}_NPP {npp}  /* prepared parameters */\n"
               f"#define {V}_NE {ne}  /* excitation signals */\n"
               f"#define {V}_NPH {nph}  /* phasor values (sin, cos pairs) */\n"
               f"#define {V}_BLOCK {BLOCK}  /* ensemble members per SIMD block */\n\n")
    hdr.append("enum {\n" + "".join(f"    {V}_X_{re.sub(r'[^A-Za-z0-9]', '_', n).upper()} = {i},\n"
                                   for i, n in enumerate(spec.state_names)) + "};\n")
    hdr.append("enum {\n" + "".join(f"    {V}_P_{n} = {i},\n" for i, n in enumerate(spec.param_names))
               + "};\n")
    hdr.append("enum {\n" + "".join(f"    {V}_Y_{n.upper()} = {i},\n" for i, n in enumerate(output_names))
               + "};\n\n")
    hdr.append(_PROTOS.replace("@v@", v).replace("@V@", V))
    hdr.append("\n#ifdef __cplusplus\n}\n#endif\n\n#endif\n")
    return "".join(hdr), source


_HEADER_DOC = r""" *
 * Entry points (all thread-safe: no globals, no allocation; arrays are caller-owned):
 *   @v@_rhs(t, x, p, dxdt)     dx/dt at (t, x) for parameters p             (binding ABI)
 *   @v@_jac(t, x, p, J)        J = d(dx/dt)/dx, @V@_NX x @V@_NX, row-major  (binding ABI)
 *   @v@_out(t, x, p, y)        derived outputs y (mesh deflection, force, energies, ...)
 *   @v@_out_n(n, t, x, p, y)   the outputs at n points (t[n], x: n x NX, y: n x NY), the
 *                              parameters prepared once
 *   @v@_mesh_u_n(n, t0, h, x, p, u)  the mesh deflection u at the n states x (n x NX) of a
 *                              trajectory on the grid t0 + i h
 * Fast path (what the integrators use): parameters are prepared once, time signals once per
 * distinct time, from phasors (sin, cos pairs) that a fixed-step loop advances by rotation:
 *   @v@_prepare(p, pp)          pp[@V@_NPP] <- parameter-only subexpressions
 *   @v@_phasors(t, pp, ph)      ph[@V@_NPH] <- sin/cos of every a*t + b in the model
 *   @v@_excite(t, ph, pp, e)    e[@V@_NE]   <- excitation signals
 *   @v@_rhs_prepared(x, pp, e, dxdt), @v@_jac_prepared(x, pp, e, J), @v@_out_prepared(...)
 * Integrators (classic fixed-step RK4):
 *   @v@_rk4_step(t, h, x, p)    one step in place (sin/cos evaluated directly)
 *   @v@_rk4(t0, h, n_steps, every, x, p, out)
 *       n_steps steps from x (in/out), storing x0 and every every-th state in out
 *       (1 + n_steps/every rows of @V@_NX); returns the number of steps completed: less than
 *       n_steps when the state became non-finite (x then holds that state).
 *   @v@_rk4_events(t0, h, n_steps, every, x, p, out, n_events)
 *       as _rk4, but a step in which the mesh deflection crosses +-sigma is split at the
 *       crossing (located by bisection-safeguarded secant on the step's cubic Hermite
 *       interpolant) so that accuracy does not collapse at contact loss or impact; a step
 *       whose ends lie on one side is also split when the cubic Hermite of u (values and
 *       rates at the ends) crosses and returns inside it (a brief separation or contact).
 *   @v@_rk4_ensemble(n_members, t0, h, n_steps, every, x, p, out, status, n_threads)
 *       n_members independent runs (x: n_members x NX, p: n_members x NP, out: n_members x
 *       rows x NX, status[m] = steps completed); blocks of @V@_BLOCK members are integrated
 *       as struct-of-arrays (vectorised) on n_threads OpenMP threads (0 = default); every
 *       member is bit-identical to the same run through @v@_rk4.
 *   @v@_rk4_monodromy(t0, period, n_steps, x, p, M)
 *       integrates the state and the variational equations dPhi/dt = J Phi, Phi(t0) = I,
 *       over one period with RK4; M (NX x NX, row-major) is the monodromy matrix.
"""

_PROTOS = r"""extern const char *const @v@_state_names[@V@_NX];
extern const char *const @v@_param_names[@V@_NP];
extern const char *const @v@_output_names[@V@_NY];

void @v@_rhs(double t, const double *x, const double *p, double *dxdt);
void @v@_jac(double t, const double *x, const double *p, double *J);
void @v@_out(double t, const double *x, const double *p, double *y);
void @v@_out_n(long n, const double *t, const double *x, const double *p, double *y);
void @v@_mesh_u_n(long n, double t0, double h, const double *x, const double *p, double *u);

void @v@_prepare(const double *p, double *pp);
void @v@_phasors(double t, const double *pp, double *ph);
void @v@_excite(double t, const double *ph, const double *pp, double *e);
void @v@_rhs_prepared(const double *x, const double *pp, const double *e, double *dxdt);
void @v@_jac_prepared(const double *x, const double *pp, const double *e, double *J);
void @v@_out_prepared(const double *x, const double *pp, const double *e, double *y);

void @v@_rk4_step(double t, double h, double *x, const double *p);
long @v@_rk4(double t0, double h, long n_steps, long every, double *x, const double *p,
             double *out);
long @v@_rk4_events(double t0, double h, long n_steps, long every, double *x, const double *p,
                    double *out, long *n_events);
long @v@_rk4_ensemble(long n_members, double t0, double h, long n_steps, long every, double *x,
                      const double *p, double *out, long *status, int n_threads);
long @v@_rk4_monodromy(double t0, double period, long n_steps, double *x, const double *p,
                       double *M);
int @v@_mesh_index(void);  /* output index of the mesh deflection u */
"""

_RUNTIME = r"""
/* ---------------------------------------------------------------- public simple calls */
void @v@_rhs(double t, const double *x, const double *p, double *dxdt)
{
    /* only what the right-hand side needs (the prepared path shares the results) */
    double pp[@V@_NPP_], ph[@V@_NPH_], e[@V@_NE_];
    @v@_prepare_rhs(p, pp);
    @v@_phasors_rhs(t, pp, ph);
    @v@_excite_rhs(t, ph, pp, e);
    @v@_rhs_core(x, pp, e, dxdt);
}

void @v@_jac(double t, const double *x, const double *p, double *J)
{
    double pp[@V@_NPP_], ph[@V@_NPH_], e[@V@_NE_];
    @v@_prepare(p, pp);
    @v@_phasors(t, pp, ph);
    @v@_excite(t, ph, pp, e);
    @v@_jac_prepared(x, pp, e, J);
}

void @v@_out(double t, const double *x, const double *p, double *y)
{
    double pp[@V@_NPP_], ph[@V@_NPH_], e[@V@_NE_];
    @v@_prepare(p, pp);
    @v@_phasors(t, pp, ph);
    @v@_excite(t, ph, pp, e);
    @v@_out_prepared(x, pp, e, y);
}

void @v@_out_n(long n, const double *t, const double *x, const double *p, double *y)
{
    double pp[@V@_NPP_], ph[@V@_NPH_], e[@V@_NE_];
    long i;
    @v@_prepare(p, pp);
    for (i = 0; i < n; ++i) {
        @v@_phasors(t[i], pp, ph);
        @v@_excite(t[i], ph, pp, e);
        @v@_out_prepared(x + i * @V@_NX, pp, e, y + i * @V@_NY);
    }
}

int @v@_mesh_index(void) { return @V@_Y_U; }

/* ---------------------------------------------------------------- RK4 */
#define ROT(i) rot[i]
#define PP(i) pp[i]
static void @v@_rotations(const double *pp, double half_h, double *rot)
{
    (void)pp;
@ROT@
}
#undef ROT
#undef PP

/* advance phasor pairs by the rotation (sin a, cos a): exact up to rounding */
static void @v@_rotate(const double *ph, const double *rot, double *out)
{
    int k;
    for (k = 0; k + 1 < @V@_NPH; k += 2) {
        const double s = ph[k], c = ph[k + 1];
        out[k] = s * rot[k + 1] + c * rot[k];
        out[k + 1] = c * rot[k + 1] - s * rot[k];
    }
    (void)ph; (void)rot; (void)out;
}

/* one RK4 step with the excitations at t, t+h/2, t+h given */
static void @v@_stages(double *x, const double *pp, const double *e0, const double *eh,
                       const double *e1, double h)
{
    double k1[@V@_NX], k2[@V@_NX], k3[@V@_NX], k4[@V@_NX], xs[@V@_NX];
    const double hh = 0.5 * h, h6 = h / 6.0;
    int i;
    @v@_rhs_core(x, pp, e0, k1);
    for (i = 0; i < @V@_NX; ++i) xs[i] = x[i] + hh * k1[i];
    @v@_rhs_core(xs, pp, eh, k2);
    for (i = 0; i < @V@_NX; ++i) xs[i] = x[i] + hh * k2[i];
    @v@_rhs_core(xs, pp, eh, k3);
    for (i = 0; i < @V@_NX; ++i) xs[i] = x[i] + h * k3[i];
    @v@_rhs_core(xs, pp, e1, k4);
    for (i = 0; i < @V@_NX; ++i) x[i] = x[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

void @v@_rk4_step(double t, double h, double *x, const double *p)
{
    double pp[@V@_NPP_], ph[@V@_NPH_], e0[@V@_NE_], eh[@V@_NE_], e1[@V@_NE_];
    @v@_prepare(p, pp);
    @v@_phasors(t, pp, ph);
    @v@_excite(t, ph, pp, e0);
    @v@_phasors(t + 0.5 * h, pp, ph);
    @v@_excite(t + 0.5 * h, ph, pp, eh);
    @v@_phasors(t + h, pp, ph);
    @v@_excite(t + h, ph, pp, e1);
    @v@_stages(x, pp, e0, eh, e1, h);
}

static int @v@_finite(const double *x)
{
    /* inf or NaN <=> all exponent bits set: integer tests without branches, vectorisable */
    int bad = 0, i;
    for (i = 0; i < @V@_NX; ++i) {
        uint64_t b;
        memcpy(&b, x + i, sizeof b);
        bad |= (~b & UINT64_C(0x7ff0000000000000)) == 0;
    }
    return !bad;
}

long @v@_rk4(double t0, double h, long n_steps, long every, double *x, const double *p,
             double *out)
{
    double pp[@V@_NPP_], rot[@V@_NPH_], phA[@V@_NPH_], phh[@V@_NPH_], phB[@V@_NPH_];
    double eA[@V@_NE_], eh[@V@_NE_], eB[@V@_NE_];
    double *ph0 = phA, *ph1 = phB, *e0 = eA, *e1 = eB, *swap;  /* swapped, not copied */
    long n, row = 1;
    if (every < 1) every = 1;
    @v@_prepare(p, pp);
    @v@_rotations(pp, 0.5 * h, rot);
    @v@_phasors(t0, pp, ph0);
    @v@_excite_rhs(t0, ph0, pp, e0);
    if (out) memcpy(out, x, sizeof(double) * @V@_NX);
    for (n = 0; n < n_steps; ++n) {
        const double t = t0 + (double)n * h;
        if (n % @V@_RESYNC == 0 && n > 0) {
            @v@_phasors(t, pp, ph0);
            @v@_excite_rhs(t, ph0, pp, e0);
        }
        @v@_rotate(ph0, rot, phh);
        @v@_excite_rhs(t + 0.5 * h, phh, pp, eh);
        @v@_rotate(phh, rot, ph1);
        @v@_excite_rhs(t + h, ph1, pp, e1);
        @v@_stages(x, pp, e0, eh, e1, h);
        if (!@v@_finite(x)) return n;
        swap = ph0; ph0 = ph1; ph1 = swap;
        swap = e0; e0 = e1; e1 = swap;
        if (out && (n + 1) % every == 0) {
            memcpy(out + row * @V@_NX, x, sizeof(double) * @V@_NX);
            ++row;
        }
    }
    return n_steps;
}

/* ------------------------------------------------ RK4 with the backlash events located */
static double @v@_mesh_u(const double *x, const double *pp, const double *e)
{
    double u[2];
    @v@_u_core(x, pp, e, u);
    return u[0];
}

/* the mesh deflection u and its rate du/dt */
static void @v@_mesh_u2(const double *x, const double *pp, const double *e, double *u,
                        double *du)
{
    double w[2];
    @v@_u_core(x, pp, e, w);
    *u = w[0];
    *du = w[1];
}

/* Does u cross the level c inside a step although both ends lie on the same side of it (a
   contact lost and regained, or a gap crossed and left, within one step)? The test is on the
   cubic Hermite of u through its values a, b and rates da, db (per unit s = (t - ta)/h, so
   h du/dt) at the ends: returns the first s in (0, 1) where that cubic turns back beyond c,
   or 0 when it does not. */
static double @v@_dip(double a, double da, double b, double db, double c)
{
    /* p(s) = a + da s + B2 s^2 + B3 s^3, p'(s) = 3 B3 s^2 + 2 B2 s + da */
    const double B2 = 3.0 * (b - a) - 2.0 * da - db, B3 = da + db - 2.0 * (b - a);
    const double qa = 3.0 * B3, qb = 2.0 * B2, qc = da;
    double r[2];
    int nr = 0, k;
    if ((a - c) * (b - c) <= 0.0) return 0.0;  /* not this case (or touching at an end) */
    /* p departs from its chord a + (b - a) s by h10 (da - (b - a)) + h11 (db - (b - a)) with
       |h10|, |h11| <= 4/27, and the chord comes closest to c at an end: when even that bound
       cannot reach c there is no crossing (the usual case, decided without a division) */
    if ((4.0 / 27.0) * (fabs(da - (b - a)) + fabs(db - (b - a)))
        < fmin(fabs(a - c), fabs(b - c))) return 0.0;
    if (fabs(qa) <= 1e-14 * (fabs(qb) + fabs(qc))) {
        if (qb != 0.0) r[nr++] = -qc / qb;
    } else {
        const double disc = qb * qb - 4.0 * qa * qc;
        if (disc >= 0.0) {
            const double q = -0.5 * (qb + copysign(sqrt(disc), qb));
            r[nr++] = q / qa;
            if (q != 0.0) r[nr++] = qc / q;
        }
    }
    if (nr == 2 && r[1] < r[0]) { const double tmp = r[0]; r[0] = r[1]; r[1] = tmp; }
    for (k = 0; k < nr; ++k) {
        const double sx = r[k];
        if (sx > 0.0 && sx < 1.0) {
            const double px = a + sx * (da + sx * (B2 + sx * B3));
            if ((px - c) * (a - c) < 0.0) return sx;
        }
    }
    return 0.0;
}

/* the state along a step from its cubic Hermite interpolant */
static void @v@_hermite(const double *x0, const double *f0, const double *x1, const double *f1,
                        double h, double s, double *xs)
{
    const double s2 = s * s, s3 = s2 * s;
    const double h00 = 2.0 * s3 - 3.0 * s2 + 1.0, h10 = s3 - 2.0 * s2 + s;
    const double h01 = -2.0 * s3 + 3.0 * s2, h11 = s3 - s2;
    int i;
    for (i = 0; i < @V@_NX; ++i)
        xs[i] = h00 * x0[i] + h10 * h * f0[i] + h01 * x1[i] + h11 * h * f1[i];
}

/* one RK4 substep of length h from (t, x) with exact sin/cos */
static void @v@_substep(double t, double h, double *x, const double *pp)
{
    double ph[@V@_NPH_], e0[@V@_NE_], eh[@V@_NE_], e1[@V@_NE_];
    @v@_phasors(t, pp, ph);
    @v@_excite(t, ph, pp, e0);
    @v@_phasors(t + 0.5 * h, pp, ph);
    @v@_excite(t + 0.5 * h, ph, pp, eh);
    @v@_phasors(t + h, pp, ph);
    @v@_excite(t + h, ph, pp, e1);
    @v@_stages(x, pp, e0, eh, e1, h);
}

/* root of u(s) - c on the Hermite interpolant, s in (0, shi) with u(shi) = uhi on the other
   side of c; returns the bracket end past the crossing, so that the substep lands just
   beyond the threshold */
static double @v@_event_root(double ta, double hs, const double *xa, const double *fa,
                             const double *xb, const double *fb, const double *pp,
                             double ua, double shi, double uhi, double c)
{
    double ph[@V@_NPH_], e[@V@_NE_], xs[@V@_NX];
    double lo = 0.0, hi = shi, glo = ua - c, ghi = uhi - c;
    int k, side = 0;
    for (k = 0; k < 100 && (hi - lo) * hs > 1e-13 * hs + 1e-300; ++k) {
        double s = (lo * ghi - hi * glo) / (ghi - glo), g;
        if (!(s > lo && s < hi)) s = 0.5 * (lo + hi);
        @v@_hermite(xa, fa, xb, fb, hs, s, xs);
        @v@_phasors(ta + s * hs, pp, ph);
        @v@_excite(ta + s * hs, ph, pp, e);
        g = @v@_mesh_u(xs, pp, e) - c;
        if (g == 0.0) return s;
        if ((g < 0.0) == (glo < 0.0)) {
            lo = s; glo = g;
            if (side == -1) ghi *= 0.5;  /* Illinois */
            side = -1;
        } else {
            hi = s; ghi = g;
            if (side == +1) glo *= 0.5;
            side = +1;
        }
    }
    return hi;
}

/* the rest of one step, from (ta, xa) to t1, split at every crossing of +-sigma (exact
   sin/cos in the substeps); returns the number of events located */
static long @v@_event_step(double ta, double t1, double *xa, const double *pp, double sig)
{
    double ph[@V@_NPH_], e[@V@_NE_];
    double xb[@V@_NX], fa[@V@_NX], fb[@V@_NX], xs[@V@_NX];
    const double h0 = t1 - ta;
    double last_c = 0.0, c_ev = 0.0;
    long nev = 0;
    int guard, side, have_last = 0;
    for (guard = 0; guard < 16 && ta < t1; ++guard) {
        const double hs = t1 - ta;
        double ua, dua, ub, dub, s = 1.0;
        int found = 0;
        memcpy(xb, xa, sizeof xb);
        @v@_substep(ta, hs, xb, pp);
        @v@_phasors(ta, pp, ph); @v@_excite(ta, ph, pp, e);
        @v@_mesh_u2(xa, pp, e, &ua, &dua);
        @v@_rhs_core(xa, pp, e, fa);
        @v@_phasors(t1, pp, ph); @v@_excite(t1, ph, pp, e);
        @v@_mesh_u2(xb, pp, e, &ub, &dub);
        @v@_rhs_core(xb, pp, e, fb);
        for (side = 0; side < 2; ++side) {
            const double c = side == 0 ? sig : -sig;
            double shi = 1.0, uhi = ub, sr;
            if (!((ua - c) * (ub - c) < 0.0)) {
                /* both ends on one side: look for a crossing and return inside the step */
                shi = @v@_dip(ua, hs * dua, ub, hs * dub, c);
                if (shi <= 0.0) continue;
                @v@_hermite(xa, fa, xb, fb, hs, shi, xs);
                @v@_phasors(ta + shi * hs, pp, ph); @v@_excite(ta + shi * hs, ph, pp, e);
                uhi = @v@_mesh_u(xs, pp, e);
                if (!((ua - c) * (uhi - c) < 0.0)) continue;  /* the cubic of u misled */
            }
            sr = @v@_event_root(ta, hs, xa, fa, xb, fb, pp, ua, shi, uhi, c);
            if (sr < s) { s = sr; c_ev = c; }
            found = 1;
        }
        if (!found) {
            memcpy(xa, xb, sizeof xb);
            return nev;
        }
        /* the substep to an event lands on the crossing of the interpolant, and the
           recomputed state may lie a hair short of it: the same crossing found again at once
           is stepped over (a tiny substep) but is not a new event */
        if (!(have_last && c_ev == last_c && s * hs <= 1e-3 * h0)) ++nev;
        if (s >= 1.0) {
            memcpy(xa, xb, sizeof xb);
            return nev;
        }
        @v@_substep(ta, s * hs, xa, pp);
        ta = ta + s * hs;
        last_c = c_ev;
        have_last = 1;
    }
    if (ta < t1) @v@_substep(ta, t1 - ta, xa, pp);  /* more than 16 substeps in one step */
    return nev;
}

long @v@_rk4_events(double t0, double h, long n_steps, long every, double *x, const double *p,
                    double *out, long *n_events)
{
    /* the plain RK4 loop (phasor recurrences, excitations the RHS needs) with the mesh
       deflection checked at the end of each step; only a step in which u crosses +-sigma is
       redone with its events located */
    double pp[@V@_NPP_], rot[@V@_NPH_], ph0[@V@_NPH_], phh[@V@_NPH_], ph1[@V@_NPH_];
    double e0[@V@_NE_], eh[@V@_NE_], e1[@V@_NE_], xb[@V@_NX];
    const double sig = p[@V@_P_sigma];
    double ua, dua, ub, dub;
    long n, row = 1, nev = 0;
    if (every < 1) every = 1;
    @v@_prepare(p, pp);
    @v@_rotations(pp, 0.5 * h, rot);
    @v@_phasors(t0, pp, ph0);
    @v@_excite_rhs(t0, ph0, pp, e0);
    @v@_mesh_u2(x, pp, e0, &ua, &dua);
    if (out) memcpy(out, x, sizeof(double) * @V@_NX);
    for (n = 0; n < n_steps; ++n) {
        const double t = t0 + (double)n * h;
        if (n % @V@_RESYNC == 0 && n > 0) {
            @v@_phasors(t, pp, ph0);
            @v@_excite_rhs(t, ph0, pp, e0);
        }
        @v@_rotate(ph0, rot, phh);
        @v@_excite_rhs(t + 0.5 * h, phh, pp, eh);
        @v@_rotate(phh, rot, ph1);
        @v@_excite_rhs(t + h, ph1, pp, e1);
        memcpy(xb, x, sizeof xb);
        @v@_stages(xb, pp, e0, eh, e1, h);
        @v@_mesh_u2(xb, pp, e1, &ub, &dub);
        if ((ua - sig) * (ub - sig) < 0.0 || (ua + sig) * (ub + sig) < 0.0
            || @v@_dip(ua, h * dua, ub, h * dub, sig) > 0.0
            || @v@_dip(ua, h * dua, ub, h * dub, -sig) > 0.0) {
            nev += @v@_event_step(t, t0 + (double)(n + 1) * h, x, pp, sig);
            @v@_mesh_u2(x, pp, e1, &ub, &dub);
        } else {
            memcpy(x, xb, sizeof xb);
        }
        ua = ub;
        dua = dub;
        if (!@v@_finite(x)) { if (n_events) *n_events = nev; return n; }
        memcpy(ph0, ph1, sizeof ph0);
        memcpy(e0, e1, sizeof e0);
        if (out && (n + 1) % every == 0) {
            memcpy(out + row * @V@_NX, x, sizeof(double) * @V@_NX);
            ++row;
        }
    }
    if (n_events) *n_events = nev;
    return n_steps;
}

/* the mesh deflection along a trajectory on the step grid t0 + i h (phasors advanced by
   rotation, resynchronised as in the RK4 loop): what contact statistics need of every step */
void @v@_mesh_u_n(long n, double t0, double h, const double *x, const double *p, double *u)
{
    double pp[@V@_NPP_], rot[@V@_NPH_], ph[@V@_NPH_], ph1[@V@_NPH_], e[@V@_NE_];
    long i;
    @v@_prepare(p, pp);
    @v@_rotations(pp, h, rot);  /* rotation by a*h (the argument is the angle's time) */
    @v@_phasors(t0, pp, ph);
    for (i = 0; i < n; ++i) {
        const double t = t0 + (double)i * h;
        if (i % @V@_RESYNC == 0 && i > 0) @v@_phasors(t, pp, ph);
        @v@_excite_rhs(t, ph, pp, e);
        u[i] = @v@_mesh_u(x + i * @V@_NX, pp, e);
        @v@_rotate(ph, rot, ph1);
        memcpy(ph, ph1, sizeof ph);
    }
}

/* ---------------------------------------------------------------- ensembles */
#define B_ @V@_BLOCK
GEARSYM_WIDE static void @v@_block_run(long m0, long n_members, double t0, double h, long n_steps,
                          long every, double *x, const double *p, double *out, long *status)
{
    double xb[@V@_NX * B_];
    double ppb[@V@_NPP_ * B_], phb0[@V@_NPH_ * B_];
    double rotb[@V@_NPH_ * B_], e0[@V@_NE_ * B_];
    double pp[@V@_NPP_], ph[@V@_NPH_], rot[@V@_NPH_];
    long alive[B_], n, row = 1, n_dead = 0;
    const long rows = n_steps / (every < 1 ? 1 : every) + 1;
    int b, i;
    if (every < 1) every = 1;
    for (b = 0; b < B_; ++b) {
        const long m = (m0 + b < n_members) ? m0 + b : n_members - 1;
        @v@_prepare(p + m * @V@_NP, pp);
        @v@_rotations(pp, 0.5 * h, rot);
        @v@_phasors(t0, pp, ph);
        for (i = 0; i < @V@_NPP; ++i) ppb[i * B_ + b] = pp[i];
        for (i = 0; i < @V@_NPH; ++i) { phb0[i * B_ + b] = ph[i]; rotb[i * B_ + b] = rot[i]; }
        for (i = 0; i < @V@_NX; ++i) xb[i * B_ + b] = x[m * @V@_NX + i];
        alive[b] = (m0 + b < n_members) ? 1 : 0;
        if (m0 + b < n_members && out) memcpy(out + m * rows * @V@_NX, x + m * @V@_NX, sizeof(double) * @V@_NX);
    }
    @v@_excite_block(t0, phb0, ppb, e0);
    for (n = 0; n < n_steps; ++n) {
        const double t = t0 + (double)n * h;
        if (n % @V@_RESYNC == 0 && n > 0) {
            for (b = 0; b < B_; ++b) {
                for (i = 0; i < @V@_NPP; ++i) pp[i] = ppb[i * B_ + b];
                @v@_phasors(t, pp, ph);
                for (i = 0; i < @V@_NPH; ++i) phb0[i * B_ + b] = ph[i];
            }
            @v@_excite_block(t, phb0, ppb, e0);
        }
        @v@_step_block(xb, ppb, rotb, phb0, e0, t, h);
        {
            /* cheap vectorisable test first: any non-finite value in the block? */
            int bad = 0;
            for (i = 0; i < @V@_NX * B_; ++i) bad |= !(fabs(xb[i]) <= DBL_MAX);
            if (bad || n_dead) {
                for (b = 0; b < B_; ++b) {
                    const long m = m0 + b;
                    int ok = 1;
                    if (!alive[b]) continue;
                    for (i = 0; i < @V@_NX; ++i) if (!isfinite(xb[i * B_ + b])) ok = 0;
                    if (!ok) {
                        alive[b] = 0;
                        ++n_dead;
                        status[m] = n;
                        for (i = 0; i < @V@_NX; ++i) x[m * @V@_NX + i] = xb[i * B_ + b];
                    }
                }
            }
            if (out && (n + 1) % every == 0)
                for (b = 0; b < B_; ++b) {
                    const long m = m0 + b;
                    if (!alive[b]) continue;
                    for (i = 0; i < @V@_NX; ++i)
                        out[(m * rows + row) * @V@_NX + i] = xb[i * B_ + b];
                }
        }
        if ((n + 1) % every == 0) ++row;
    }
    for (b = 0; b < B_; ++b) {
        const long m = m0 + b;
        if (!alive[b]) continue;
        status[m] = n_steps;
        for (i = 0; i < @V@_NX; ++i) x[m * @V@_NX + i] = xb[i * B_ + b];
    }
}
#undef B_

long @v@_rk4_ensemble(long n_members, double t0, double h, long n_steps, long every, double *x,
                      const double *p, double *out, long *status, int n_threads)
{
    long blk, n_blocks = (n_members + @V@_BLOCK - 1) / @V@_BLOCK, ok = 0, m;
#ifdef _OPENMP
    if (n_threads <= 0) n_threads = omp_get_max_threads();
#pragma omp parallel for schedule(dynamic, 1) num_threads(n_threads)
#endif
    for (blk = 0; blk < n_blocks; ++blk)
        @v@_block_run(blk * @V@_BLOCK, n_members, t0, h, n_steps, every, x, p, out, status);
    (void)n_threads;
    for (m = 0; m < n_members; ++m) if (status[m] == n_steps) ++ok;
    return ok;
}

/* ------------------------------------------------------- variational equations (Floquet) */
static void @v@_var_rhs(const double *z, const double *pp, const double *e, double *dz)
{
    double J[@V@_NX * @V@_NX];
    int i, j, k;
    @v@_rhs_prepared(z, pp, e, dz);
    @v@_jac_prepared(z, pp, e, J);
    for (i = 0; i < @V@_NX; ++i)
        for (j = 0; j < @V@_NX; ++j) {
            double s = 0.0;
            for (k = 0; k < @V@_NX; ++k) s += J[i * @V@_NX + k] * z[@V@_NX + k * @V@_NX + j];
            dz[@V@_NX + i * @V@_NX + j] = s;
        }
}

long @v@_rk4_monodromy(double t0, double period, long n_steps, double *x, const double *p,
                       double *M)
{
    enum { NZ = @V@_NX + @V@_NX * @V@_NX };
    double pp[@V@_NPP_], ph[@V@_NPH_], e0[@V@_NE_], eh[@V@_NE_], e1[@V@_NE_];
    double z[NZ], zs[NZ], k1[NZ], k2[NZ], k3[NZ], k4[NZ];
    const double h = period / (double)n_steps, hh = 0.5 * h, h6 = h / 6.0;
    long n;
    int i;
    @v@_prepare(p, pp);
    memcpy(z, x, sizeof(double) * @V@_NX);
    for (i = 0; i < @V@_NX * @V@_NX; ++i) z[@V@_NX + i] = 0.0;
    for (i = 0; i < @V@_NX; ++i) z[@V@_NX + i * @V@_NX + i] = 1.0;
    for (n = 0; n < n_steps; ++n) {
        const double t = t0 + (double)n * h;
        @v@_phasors(t, pp, ph); @v@_excite(t, ph, pp, e0);
        @v@_phasors(t + hh, pp, ph); @v@_excite(t + hh, ph, pp, eh);
        @v@_phasors(t + h, pp, ph); @v@_excite(t + h, ph, pp, e1);
        @v@_var_rhs(z, pp, e0, k1);
        for (i = 0; i < NZ; ++i) zs[i] = z[i] + hh * k1[i];
        @v@_var_rhs(zs, pp, eh, k2);
        for (i = 0; i < NZ; ++i) zs[i] = z[i] + hh * k2[i];
        @v@_var_rhs(zs, pp, eh, k3);
        for (i = 0; i < NZ; ++i) zs[i] = z[i] + h * k3[i];
        @v@_var_rhs(zs, pp, e1, k4);
        for (i = 0; i < NZ; ++i) z[i] = z[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        for (i = 0; i < NZ; ++i) if (!isfinite(z[i])) return n;
    }
    memcpy(x, z, sizeof(double) * @V@_NX);
    memcpy(M, z + @V@_NX, sizeof(double) * @V@_NX * @V@_NX);
    return n_steps;
}
"""
