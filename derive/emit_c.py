"""C99 emission of CasADi SX functions, in double and true float32 flavours.

Each function becomes C over scalar locals without loops (straight-line but for the ``if`` blocks
of :func:`lazy_regions` and the calls of a static function for each CasADi function that is never
inlined), taking its inputs and outputs as flat arrays::

    int <model>_<name>(const real *in, real *out);   /* returns 0 */

No malloc, no globals, no state: ``in`` is the concatenation of the named inputs and ``out`` of
the outputs (column-major), with offsets given as macros in the header. The float flavour writes
``f``-suffixed literals and the ``f`` libm calls (``sqrtf``, ``expf``, ...), so its object needs
no double-precision routine (checked with ``nm -u`` in tests/test_codegen.py); CasADi's own
generator with ``casadi_real=float`` would still call ``pow``/``sqrt`` in double.

Both flavours are emitted in single assignment with CasADi's ``if_else`` as one select
(:func:`emit_function_fused`): same values, and for the controller step on a Cortex-M4F 17-27 %
fewer instructions and 27-29 % less code (docs/embedding.md); on x86-64 the double adiabatic
controller step takes 11 % fewer instructions, 6312 -> 5604 under callgrind (docs/performance.md).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

BANNER_RULE = "/* " + "=" * 90 + " */"


@dataclass(frozen=True)
class Flavour:
    suffix: str  # appended to the model prefix of every symbol: "" or "_f32"
    real: str
    fused_selects: bool = False  # emit with emit_function_fused

    def literal(self, value: float) -> str:
        if not np.isfinite(value):
            raise ValueError(f"non-finite constant {value} in an emitted expression")
        if self.real == "double":
            text = repr(float(value))
            return text if any(c in text for c in ".en") else text + ".0"
        text = np.format_float_scientific(np.float32(value), unique=True, trim="0")
        if "." not in text:
            text = text.replace("e", ".0e")
        return text + "f"

    def math(self, name: str) -> str:
        return name if self.real == "double" else name + "f"


DOUBLE = Flavour("", "double", fused_selects=True)
FLOAT32 = Flavour("_f32", "float", fused_selects=True)
FLAVOURS = (DOUBLE, FLOAT32)

# op -> (category for the operation count, C template with {0}, {1} for the operands)
_OPS = {
    ca.OP_ASSIGN: (None, "{0}"),
    ca.OP_ADD: ("add", "{0} + {1}"),
    ca.OP_SUB: ("add", "{0} - {1}"),
    ca.OP_MUL: ("mul", "{0} * {1}"),
    ca.OP_DIV: ("div", "{0} / {1}"),
    ca.OP_NEG: ("add", "-{0}"),
    ca.OP_TWICE: ("add", "{0} + {0}"),
    ca.OP_SQ: ("mul", "{0} * {0}"),
    ca.OP_INV: ("div", "{one} / {0}"),
    ca.OP_EXP: ("transcendental", "{exp}({0})"),
    ca.OP_LOG: ("transcendental", "{log}({0})"),
    ca.OP_EXPM1: ("transcendental", "{expm1}({0})"),
    ca.OP_LOG1P: ("transcendental", "{log1p}({0})"),
    ca.OP_POW: ("transcendental", "{pow}({0}, {1})"),
    ca.OP_CONSTPOW: ("transcendental", "{pow}({0}, {1})"),
    ca.OP_SIN: ("transcendental", "{sin}({0})"),
    ca.OP_COS: ("transcendental", "{cos}({0})"),
    ca.OP_TAN: ("transcendental", "{tan}({0})"),
    ca.OP_TANH: ("transcendental", "{tanh}({0})"),
    ca.OP_ATAN2: ("transcendental", "{atan2}({0}, {1})"),
    ca.OP_SQRT: ("sqrt", "{sqrt}({0})"),
    ca.OP_FABS: ("compare", "{fabs}({0})"),
    # min/max as selects: libm's fmin/fmax are calls on x86-64 and on a Cortex-M4F (which has no
    # vminnm); they differ only for NaN operands, which the emitted functions never see
    ca.OP_FMIN: ("compare", "({0} < {1} ? {0} : {1})"),
    ca.OP_FMAX: ("compare", "({0} > {1} ? {0} : {1})"),
    ca.OP_SIGN: ("compare", "({0} > {zero} ? {one} : ({0} < {zero} ? -{one} : {zero}))"),
    ca.OP_COPYSIGN: ("compare", "{copysign}({0}, {1})"),
    ca.OP_LT: ("compare", "({0} < {1})"),
    ca.OP_LE: ("compare", "({0} <= {1})"),
    ca.OP_EQ: ("compare", "({0} == {1})"),
    ca.OP_NE: ("compare", "({0} != {1})"),
    ca.OP_NOT: ("compare", "(!{0})"),
    ca.OP_AND: ("compare", "({0} && {1})"),
    ca.OP_OR: ("compare", "({0} || {1})"),
    ca.OP_IF_ELSE_ZERO: ("select", "({0} ? {1} : {zero})"),
}
_MATH = ("exp", "log", "expm1", "log1p", "pow", "sin", "cos", "tan", "tanh", "atan2", "sqrt",
         "fabs", "fmin", "fmax", "copysign")
CATEGORIES = ("add", "mul", "div", "sqrt", "transcendental", "compare", "select")


@dataclass
class EmittedFunction:
    c_name: str
    body: str
    operations: dict[str, int]
    n_work: int
    # static C functions the body calls (CasADi calls of ``never_inline`` functions): C name -> body,
    # to be placed before it in the same translation unit (the same name always has the same body)
    helpers: dict[str, str] = field(default_factory=dict)

    @property
    def source(self) -> str:
        """The helpers, then the function: C that compiles on its own (after ``#include <math.h>``)."""
        return "".join(text + "\n" for text in self.helpers.values()) + self.body


def callees(f: ca.Function) -> dict[tuple[int, int], ca.Function]:
    """The functions ``f``'s SX algorithm calls (``OP_CALL``), keyed by ``(nnz in, nnz out)``.

    An SX call instruction lists the nonzeros of the callee's inputs and outputs but not its name;
    the sizes identify it, so two callees of one function must differ in them."""
    out: dict[tuple[int, int], ca.Function] = {}
    for name in f.get_function():
        g = f.get_function(name)
        key = (g.nnz_in(), g.nnz_out())
        if key in out:
            raise NotImplementedError(f"{f.name()}: calls {out[key].name()} and {name} of the same sizes")
        out[key] = g
    return out


def _callee(f: ca.Function, k: int, table: dict) -> ca.Function:
    key = (len(f.instruction_input(k)), len(f.instruction_output(k)))
    if key not in table:
        raise NotImplementedError(f"{f.name()}: instruction {k} calls a function of sizes {key} not found")
    return table[key]


def _call_statement(callee_c: str, real: str, k: int, args: list[str], outs: list[str | None],
                    indent: str = "  ") -> list[str]:
    """``{ real in_k[n], out_k[m]; in_k[i] = ...; callee(in_k, out_k); w = out_k[j]; }``."""
    lines = [f"{indent}{{",
             f"{indent}  {real} call{k}_in[{len(args)}], call{k}_out[{len(outs)}];"]
    lines += [f"{indent}  call{k}_in[{i}] = {a};" for i, a in enumerate(args)]
    lines.append(f"{indent}  (void){callee_c}(call{k}_in, call{k}_out);")
    lines += [f"{indent}  {w} = call{k}_out[{j}];" for j, w in enumerate(outs) if w is not None]
    lines.append(f"{indent}}}")
    return lines


def _emit_helpers(f: ca.Function, flavour: "Flavour", prefix: str) -> tuple[dict, dict[str, str]]:
    """``(callee table, helpers)``: every callee of ``f`` emitted once as a static function."""
    table = callees(f) if any(f.instruction_id(k) == ca.OP_CALL for k in range(f.n_instructions())) else {}
    helpers: dict[str, str] = {}
    for g in table.values():
        emitted = emit_function(g, prefix + g.name(), flavour,
                                f"/* {prefix + g.name()}: {g.name()} (called from the functions below) */",
                                storage="static ", prefix=prefix)
        helpers.update(emitted.helpers)
        helpers[emitted.c_name] = emitted.body
    return table, helpers


def operation_count(f: ca.Function) -> dict[str, int]:
    """Arithmetic operations of an SX function by category, plus their total (a call counts the
    callee's operations)."""
    counts = {c: 0 for c in CATEGORIES}
    table = None
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op in (ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER):
            continue
        if op == ca.OP_CALL:  # the callee's operations, once per call
            table = callees(f) if table is None else table
            inner = operation_count(_callee(f, k, table))
            for c in CATEGORIES:
                counts[c] += inner[c]
            continue
        if op not in _OPS:
            raise NotImplementedError(f"{f.name()}: CasADi operation {op} has no C template")
        cat = _OPS[op][0]
        if cat:
            counts[cat] += 1
    counts["total"] = sum(counts[c] for c in CATEGORIES)
    return counts


def _layout(f: ca.Function, flavour: Flavour):
    """Offsets of the inputs in ``in`` and of the outputs in ``out``, and the flavour's C names."""
    names = {m: flavour.math(m) for m in _MATH}
    names["zero"] = flavour.literal(0.0)
    names["one"] = flavour.literal(1.0)
    return (_offsets([f.nnz_in(i) for i in range(f.n_in())]),
            _offsets([f.nnz_out(i) for i in range(f.n_out())]), names)


def _offsets(sizes: list[int]) -> list[int]:
    out, acc = [], 0
    for s in sizes:
        out.append(acc)
        acc += s
    return out


def emit_repeated(step: ca.Function, finish: ca.Function, c_name: str, flavour: Flavour, comment: str,
                  repeat: int) -> EmittedFunction:
    """C that applies ``step`` ``repeat`` times to the carried first input, then ``finish``.

    For fixed-step integrators: one sub-step is emitted once (``static``) and called in a loop
    instead of unrolling ``repeat`` copies; ``finish`` computes the other outputs once from the
    final state. ``out`` is the final state followed by ``finish``'s outputs."""
    carry = step.nnz_in(0)
    if step.nnz_out(0) != carry:
        raise ValueError(f"{step.name()}: the step's output must have the size of its first input")
    once = emit_function(step, c_name + "_substep", flavour, f"/* one of the {repeat} sub-steps of {c_name} */",
                         storage="static ")
    tail = emit_function(finish, c_name + "_finish", flavour, f"/* the other outputs of {c_name} */",
                         storage="static ")
    real = flavour.real
    n_in = sum(step.nnz_in(i) for i in range(step.n_in()))
    body = (
        f"{once.body}\n{tail.body}\n{comment}\n"
        f"int {c_name}(const {real} *in, {real} *out)\n{{\n"
        f"  {real} arg[{n_in}];\n  int i, k;\n"
        f"  for (i = 0; i < {n_in}; ++i) arg[i] = in[i];\n"
        f"  for (k = 0; k < {repeat}; ++k) {{\n"
        f"    {c_name}_substep(arg, out);\n"
        f"    for (i = 0; i < {carry}; ++i) arg[i] = out[i];\n"
        f"  }}\n"
        f"  return {c_name}_finish(arg, out + {carry});\n}}\n"
    )
    step_ops, finish_ops = operation_count(step), operation_count(finish)
    ops = {k: step_ops[k] * repeat + finish_ops[k] for k in step_ops}
    return EmittedFunction(c_name, body, ops, max(once.n_work, tail.n_work) + n_in, {**once.helpers, **tail.helpers})


def emit_function(f: ca.Function, c_name: str, flavour: Flavour, comment: str,
                  storage: str = "", prefix: str | None = None) -> EmittedFunction:
    """Straight-line C for the SX function ``f`` (dense inputs and outputs).

    A call of a ``never_inline`` CasADi function becomes a call of a static C function
    ``<prefix><callee name>`` (``prefix`` defaults to ``c_name + "_"``; one per translation unit
    lets functions share it), returned in ``helpers``."""
    for i in range(f.n_in()):
        if not f.sparsity_in(i).is_dense():
            raise ValueError(f"{f.name()}: input {f.name_in(i)} must be dense")
    for i in range(f.n_out()):
        if not f.sparsity_out(i).is_dense():
            raise ValueError(f"{f.name()}: output {f.name_out(i)} must be dense")
    prefix = c_name + "_" if prefix is None else prefix
    if flavour.fused_selects:
        return emit_function_fused(f, c_name, flavour, comment, storage, prefix)
    table, helpers = _emit_helpers(f, flavour, prefix)
    in_off, out_off, names = _layout(f, flavour)
    real = flavour.real
    lines = []
    used: set[int] = set()
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins = f.instruction_input(k)
        outs = f.instruction_output(k)
        if op == ca.OP_CALL:
            g = _callee(f, k, table)
            lines += _call_statement(prefix + g.name(), real, k, [f"w{i}" for i in ins],
                                     [f"w{o}" if o >= 0 else None for o in outs])
            used.update(o for o in outs if o >= 0)
        elif op == ca.OP_INPUT:
            lines.append(f"  w{outs[0]} = in[{in_off[ins[0]] + ins[1]}];")
            used.add(outs[0])
        elif op == ca.OP_OUTPUT:
            lines.append(f"  out[{out_off[outs[0]] + outs[1]}] = w{ins[0]};")
        elif op == ca.OP_CONST:
            lines.append(f"  w{outs[0]} = {flavour.literal(f.instruction_constant(k))};")
            used.add(outs[0])
        else:
            template = _OPS[op][1]
            operands = [f"w{i}" for i in ins]
            lines.append(f"  w{outs[0]} = " + template.format(*operands, **names) + ";")
            used.add(outs[0])
    decl = ""
    if used:
        ws = [f"w{i}" for i in sorted(used)]
        decl_lines = []
        for j in range(0, len(ws), 12):
            decl_lines.append(f"  {real} " + ", ".join(ws[j:j + 12]) + ";")
        decl = "\n".join(decl_lines) + "\n"
    body = (
        f"{comment}\n"
        f"{storage}int {c_name}(const {real} *in, {real} *out)\n{{\n"
        f"{decl}  (void)in;\n" + "\n".join(lines) + "\n  return 0;\n}\n"
    )
    return EmittedFunction(c_name, body, operation_count(f), len(used), helpers)


# Operations whose result is a truth value (0 or 1): emitted into ``int`` variables.
_TRUTH_RESULTS = frozenset({ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_NOT, ca.OP_AND, ca.OP_OR})
# Operand positions that are only tested for truth (so an ``int`` goes in without a cast).
_TRUTH_OPERANDS = {ca.OP_NOT: (0, ), ca.OP_AND: (0, 1), ca.OP_OR: (0, 1), ca.OP_IF_ELSE_ZERO: (0, )}


def fused_selects(instructions: dict[int, tuple], uses: dict[int, int]) -> tuple[dict[int, tuple], set[int]]:
    """Where CasADi's expansion of ``if_else(c, a, b)`` can be one select.

    SX ``if_else`` is ``(c ? a : 0) + (!c ? b : 0)``. For an addition of two such selects on ``c``
    and ``!c``, returns ``{add: (c, a, b)}`` and the instructions the fused form no longer needs:
    the two selects, and ``!c``, when nothing else uses them (a half that CasADi's common
    subexpressions share between several ``if_else``, such as ``(!c ? lo : 0)`` of two searches on
    the same bracket, stays for the uses that are not fused).
    ``instructions``: value -> ``(op, argument values, extra)``; ``uses``: value -> use count
    (updated for the removed uses).
    """
    fused: dict[int, tuple] = {}
    halves: list[tuple[int, int, int]] = []  # (select on c, select on !c, !c) of each fused addition
    dropped_halves: set[int] = set()
    for k, (op, args, _) in instructions.items():
        if op != ca.OP_ADD or args[0] == args[1]:
            continue
        x, y = args
        if instructions[x][0] != ca.OP_IF_ELSE_ZERO or instructions[y][0] != ca.OP_IF_ELSE_ZERO:
            continue
        (cx, ax), (cy, ay) = instructions[x][1], instructions[y][1]
        for c, a, not_c, b, on_c, on_not_c in ((cx, ax, cy, ay, x, y), (cy, ay, cx, ax, y, x)):
            if instructions[not_c][0] == ca.OP_NOT and instructions[not_c][1][0] == c:
                fused[k] = (c, a, b)
                uses[x] -= 1
                uses[y] -= 1
                halves.append((on_c, on_not_c, not_c))
                break
    dropped: set[int] = set()
    for on_c, on_not_c, not_c in halves:
        dropped.update(v for v in (on_c, on_not_c) if uses[v] == 0)
        if uses[on_not_c] == 0 and on_not_c not in dropped_halves:
            dropped_halves.add(on_not_c)
            uses[not_c] -= 1  # the dropped half was a use of !c
            if uses[not_c] == 0:
                dropped.add(not_c)
    return fused, dropped


# Weights of the operations when deciding whether a branch of a select is worth a real branch:
# a libm call costs tens of instructions, a division or square root several, the rest one.
_BRANCH_WEIGHTS = {"transcendental": 20, "div": 4, "sqrt": 4}
# A side of a select whose own work weighs at least this is computed only when taken (an ``if``
# in the C); lighter sides stay branch-free selects (a mispredicted branch costs more than they do).
# 40 before issue 17's second round; 20 took the controller steps' x86 instructions on the shipped
# closed loops from 3484 to 3378 (hpa_adb) and 2411 to 2345 (hpa_iso) with no slower call measured
# (docs/performance.md); 10 saved 1-2 % more.
LAZY_BRANCH_WEIGHT = 20


def _weight(op) -> int:
    category = _OPS.get(op, (None, ""))[0]
    return _BRANCH_WEIGHTS.get(category, 1) if category else 0


def lazy_regions(instructions: dict[int, tuple], fused: dict[int, tuple], dropped: set[int],
                 threshold: int = LAZY_BRANCH_WEIGHT, weights: dict[int, int] | None = None,
                 group_conditions: set[int] | frozenset = frozenset(), group_of: dict[int, int] | None = None
                 ) -> tuple[dict[int, tuple | None], set[tuple]]:
    """Where each value is computed: in the main line (``None``) or inside a side of a select.

    A side ``(k, 0)`` / ``(k, 1)`` of the fused select ``k = c ? a : b`` holds the values that only
    that side needs: each value is placed in the innermost side containing all its uses (the least
    common ancestor of the sides of its uses; the sides form a tree, a side's parent is where its
    select is). Sides whose work (nested sides included) weighs less than ``threshold``
    (:func:`_weight`) are merged into their parent. Returns the placement of every emitted value and
    the set of sides that stay (each becomes an ``if``/``else`` block around its select); ``weights``
    overrides :func:`_weight` per value (a call weighs its callee's operations). The values
    are the same as in the main line: a value skipped is one no output uses on the path taken.

    The selects of the main line whose condition is in ``group_conditions`` share their sides
    with the other main-line selects on the same condition (a group; ``group_of`` is filled with
    select -> the group's representative, whose sides they are): a value that only their true
    (false) sides need is computed once inside one ``if`` (``else``) block for all of them, where
    each select alone would leave it in the main line (the quotients of derive/divided.py: ``K``,
    ``g`` and ``H`` of one ``z`` share its ``log1p``).
    """
    parent: dict[tuple, tuple | None] = {}
    depth: dict[tuple | None, int] = {None: 0}
    uses: dict[int, list] = {}
    place: dict[int, tuple | None] = {}
    reps: dict[int, int] = {}  # condition -> representative of its group

    def common(a, b):
        while depth[a] > depth[b]:
            a = parent[a]
        while depth[b] > depth[a]:
            b = parent[b]
        while a != b:
            a, b = parent[a], parent[b]
        return a

    for k in reversed(list(instructions)):
        if k in dropped:
            continue
        op, args, _ = instructions[k]
        here = None
        if op != ca.OP_OUTPUT:
            regions = uses.get(k, [])
            here = regions[0] if regions else None
            for r in regions[1:]:
                here = common(here, r)
        place[k] = here
        if k in fused:
            c, a, b = fused[k]
            rep = k
            if here is None and c in group_conditions:
                rep = reps.setdefault(c, k)
            if group_of is not None:
                group_of[k] = rep
            for side in ((rep, 0), (rep, 1)):
                parent[side] = here
                depth[side] = depth[here] + 1
            for v, r in ((c, here), (a, (rep, 0)), (b, (rep, 1))):
                uses.setdefault(v, []).append(r)
        else:
            for v in args:
                uses.setdefault(v, []).append(here)
    total: dict[tuple, int] = {side: 0 for side in parent}
    weights = weights or {}
    for k, r in place.items():
        w = weights[k] if k in weights else _weight(instructions[k][0])
        while r is not None:
            total[r] += w
            r = parent[r]
    kept = {side for side, w in total.items() if w >= threshold}

    def effective(r):
        while r is not None and r not in kept:
            r = parent[r]
        return r

    return {k: effective(r) for k, r in place.items()}, kept


class GroupCycle(Exception):
    """A group of selects that cannot be one block: a value its sides need depends on one of them."""

    def __init__(self, conditions: set[int]):
        super().__init__(conditions)
        self.conditions = conditions


def interleaved_calls(instructions: dict[int, tuple], fused: dict[int, tuple], place: dict, kept: set,
                      group_of: dict[int, int] | None = None) -> list[int]:
    """The main line (values placed in ``None``) in an order that interleaves independent calls.

    Calls are ranked by their depth in the chain of calls that feed them (a root's first Halley
    step 1, the next 2, ...). Each rank's calls are emitted together, the first rank first, each
    just after the values it needs (its operand cone, those of the select sides it contains
    included). Two roots that do not depend on each other then alternate step by step, so an
    out-of-order core overlaps their dependent chains (libm latency) instead of running one after
    the other.

    The rest follows for fewer spilled values: first the main line's libm calls, each after its
    operand cone (a call clobbers every floating-point register on x86-64, so whatever is live
    across it goes to the stack and back: the controllers' parameter-only ``exp`` then run before
    the measurements are loaded), then the outputs in order, each just after the values it needs
    that are not yet computed (a value is computed near its first use, not where CasADi's
    construction order put it). Measured on the shipped closed loops: hpa_iso 1,544 -> 1,507 x86
    instructions per call, hpa_adb 2,639 -> 2,588 (docs/performance.md, fifth round). Any order
    that respects the operands gives the same values.

    A group of selects (``group_of``, :func:`lazy_regions`) is emitted as one block where its first
    member comes, after everything its members and their sides need; raises :class:`GroupCycle`
    (with the groups' conditions) when such a value depends on a member of the group itself."""
    group_of = group_of or {}
    main = [k for k in instructions if k in place and place[k] is None]
    calls = [k for k in main if instructions[k][0] == ca.OP_CALL]
    group_members: dict[int, list[int]] = {}
    for k in main:
        if k in fused:
            group_members.setdefault(group_of.get(k, k), []).append(k)

    def sides(k) -> tuple:
        rep = group_of.get(k, k)
        return (rep, 0), (rep, 1)

    grouped = {k for members in group_members.values() if len(members) > 1
               and any(side in kept for side in sides(members[0])) for k in members}
    position = {k: i for i, k in enumerate(main)}
    side_deps: dict[tuple, set[int]] = {}

    def operands(k) -> tuple:
        return fused[k] if k in fused else instructions[k][1]

    for k in instructions:  # members of a side come before its select (topological order)
        r = place.get(k)
        if r is None or k not in place:
            continue
        deps = side_deps.setdefault(r, set())
        deps.update(v for v in operands(k) if place.get(v, 0) is None)
        if k in fused:
            for side in sides(k):
                deps.update(side_deps.get(side, ()))

    def needs(k) -> list[int]:
        members = group_members[group_of.get(k, k)] if k in grouped else [k]
        deps = {v for j in members for v in operands(j) if place.get(v, 0) is None}
        if k in fused:
            for side in sides(k):
                if side in kept:
                    deps.update(side_deps.get(side, ()))
        deps.difference_update(members)  # a member may use another: in order inside the block
        return sorted(deps, key=position.get, reverse=True)

    def cone_order(roots, done: set[int], order: list[int]) -> None:
        """Append each root's not yet emitted operand cone, then the root (a group: all its members)."""
        for k in roots:
            stack = [(k, False)]
            path: list[int] = []  # the values being expanded: the current chain of dependencies
            while stack:
                v, expanded = stack.pop()
                if v in done:
                    continue
                if expanded:
                    path.pop()
                    members = group_members[group_of.get(v, v)] if v in grouped else [v]
                    done.update(members)
                    order.extend(members)
                    continue
                if v in path:
                    cycle = path[path.index(v):]
                    raise GroupCycle({fused[u][0] for u in cycle if u in grouped})
                path.append(v)
                stack.append((v, True))
                stack.extend((u, False) for u in needs(v) if u not in done)

    plain: list[int] = []
    cone_order(main, set(), plain)  # a topological order of the main line, groups as blocks
    rank: dict[int, int] = {}
    for k in plain:
        r = max((rank.get(v, 0) for v in needs(k)), default=0)
        rank[k] = r + (instructions[k][0] == ca.OP_CALL)
    done: set[int] = set()
    order: list[int] = []
    for level in sorted({rank[k] for k in calls}):
        cone_order([k for k in calls if rank[k] == level], done, order)
    libm = [k for k in main if _OPS.get(instructions[k][0], (None, ))[0] == "transcendental"]
    outputs = [k for k in main if instructions[k][0] == ca.OP_OUTPUT]
    cone_order(libm + outputs + main, done, order)
    return order


def _call_weight(g: ca.Function) -> int:
    ops = operation_count(g)
    return sum(ops[c] * _BRANCH_WEIGHTS.get(c, 1) for c in CATEGORIES)


_CALL_OUTPUT = -1  # pseudo operation of the fused emitter: output ``extra`` of the call ``args[0]``


def emit_function_fused(f: ca.Function, c_name: str, flavour: Flavour, comment: str,
                        storage: str = "", prefix: str | None = None) -> EmittedFunction:
    """Straight-line C for ``f`` in single assignment, with each ``if_else`` as one select.

    Every instruction result gets its own variable (CasADi reuses work slots; the C compiler
    allocates registers better without that), truth values live in ``int``, and CasADi's
    ``(c ? a : 0) + (!c ? b : 0)`` becomes ``c ? a : b`` (:func:`fused_selects`). The value is the
    same except that a zero result keeps its sign (``-0 + 0`` is ``+0``): the emitted functions are
    the same numbers as :func:`emit_function` gives, for every input
    (tests/test_firmware.py::test_fused_emission_gives_the_same_numbers). A side of a select with
    enough work of its own (:func:`lazy_regions`: a root iteration only a fall-back needs, a
    libm call only one branch uses) is computed inside an ``if``, only when it is taken, instead of
    on every call as CasADi's expansion would. Independent calls (the two roots of the controller
    step) are interleaved (:func:`interleaved_calls`).
    """
    prefix = c_name + "_" if prefix is None else prefix
    table, helpers = _emit_helpers(f, flavour, prefix)
    in_off, out_off, names = _layout(f, flavour)
    real = flavour.real
    latest: dict[int, int] = {}  # CasADi work slot -> the value (instruction) it holds
    slots: set[int] = set()
    instructions: dict[int, tuple] = {}  # value -> (op, argument values, input/output offset or constant)
    weights: dict[int, int] = {}
    next_value = f.n_instructions()  # values of call outputs are numbered after the instructions
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins, outs = f.instruction_input(k), f.instruction_output(k)
        if op == ca.OP_CALL:
            g = _callee(f, k, table)
            instructions[k] = (op, tuple(latest[i] for i in ins), (prefix + g.name(), len(outs)))
            weights[k] = _call_weight(g)
            for j, slot in enumerate(outs):
                if slot >= 0:
                    instructions[next_value] = (_CALL_OUTPUT, (k, ), j)
                    latest[slot] = next_value
                    slots.add(slot)
                    next_value += 1
            continue
        if op == ca.OP_OUTPUT:
            instructions[k] = (op, (latest[ins[0]], ), out_off[outs[0]] + outs[1])
            continue
        if op == ca.OP_INPUT:
            instructions[k] = (op, (), in_off[ins[0]] + ins[1])
        elif op == ca.OP_CONST:
            instructions[k] = (op, (), f.instruction_constant(k))
        else:
            instructions[k] = (op, tuple(latest[i] for i in ins), None)
        latest[outs[0]] = k
        slots.add(outs[0])
    uses: dict[int, int] = {}
    for _, args, _ in instructions.values():
        for a in args:
            uses[a] = uses.get(a, 0) + 1
    fused, dropped = fused_selects(instructions, uses)
    truth = {k for k, (op, _, _) in instructions.items() if op in _TRUTH_RESULTS}
    conditions = {c for c, _, _ in fused.values()}  # group the selects on each condition ...
    while True:
        group_of: dict[int, int] = {}
        place, kept = lazy_regions(instructions, fused, dropped, weights=weights, group_conditions=conditions,
                                   group_of=group_of)
        try:
            main_order = interleaved_calls(instructions, fused, place, kept, group_of)
            break
        except GroupCycle as cycle:  # ... unless a value their sides need depends on one of them
            conditions -= cycle.conditions
    members: dict[tuple | None, list[int]] = {}
    for k in instructions:
        if k not in dropped:
            members.setdefault(place[k], []).append(k)
    members[None] = main_order
    order_index = {k: i for i, k in enumerate(instructions)}
    group_members: dict[int, list[int]] = {}  # representative -> the main-line selects of its group
    for k in members[None]:
        if k in fused:
            group_members.setdefault(group_of.get(k, k), []).append(k)
    emitted_groups: set[int] = set()

    def operand(value: int, as_truth: bool = False) -> str:
        return f"w{value}" if as_truth or value not in truth else f"({real})w{value}"

    lines, reals, ints = [], [], []
    arrays: dict[str, tuple[str, str]] = {}  # callee C name -> (array tag, declaration)
    call_outputs: dict[int, list[tuple[int, int]]] = {}  # call -> its (value, output index)
    for k, (op, args, extra) in instructions.items():
        if op == _CALL_OUTPUT:
            call_outputs.setdefault(args[0], []).append((k, extra))

    def emit(region, indent: str, selects: list[int] = (), branch: int = 0) -> None:
        """The values placed in ``region``; in a side, with the assignments of its ``selects`` (their
        operand ``branch``: 1 true, 2 false) in the order of the instructions."""
        items = members.get(region, [])
        if selects:
            items = sorted([*items, *selects], key=order_index.get)
        for k in items:
            if k in selects:
                lines.append(f"{indent}w{k} = {operand(fused[k][branch])};")
                continue
            op, args, extra = instructions[k]
            if op == ca.OP_OUTPUT:
                lines.append(f"{indent}out[{extra}] = {operand(args[0])};")
                continue
            if op == ca.OP_CALL:  # one argument and result array per callee, reused by every call
                callee_c, n_out = extra
                if callee_c not in arrays:
                    arrays[callee_c] = (f"call{len(arrays)}", f"call{len(arrays)}_in[{len(args)}], "
                                        f"call{len(arrays)}_out[{n_out}]")
                tag = arrays[callee_c][0]
                lines.extend(f"{indent}{tag}_in[{i}] = {operand(v)};" for i, v in enumerate(args))
                lines.append(f"{indent}(void){callee_c}({tag}_in, {tag}_out);")
                for value, j in call_outputs.get(k, ()):  # read at once: the next call reuses the array
                    reals.append(f"w{value}")
                    lines.append(f"{indent}w{value} = {tag}_out[{j}];")
                continue
            if op == _CALL_OUTPUT:
                continue  # with its call
            rep = group_of.get(k, k)
            if k in fused and ((rep, 0) in kept or (rep, 1) in kept):
                if rep in emitted_groups:
                    continue  # emitted with the first select of its group
                emitted_groups.add(rep)
                group = sorted(group_members.get(rep, [k]) if region is None else [k], key=order_index.get)
                for j in group:
                    (ints if j in truth else reals).append(f"w{j}")
                lines.append(f"{indent}if ({operand(fused[k][0], True)}) {{")
                emit((rep, 0), indent + "  ", group, 1)
                lines.append(f"{indent}}} else {{")
                emit((rep, 1), indent + "  ", group, 2)
                lines.append(f"{indent}}}")
                continue
            (ints if k in truth else reals).append(f"w{k}")
            if op == ca.OP_INPUT:
                text = f"in[{extra}]"
            elif op == ca.OP_CONST:
                text = flavour.literal(extra)
            elif k in fused:
                c, a, b = fused[k]
                text = f"{operand(c, True)} ? {operand(a)} : {operand(b)}"
            else:
                tested = _TRUTH_OPERANDS.get(op, ())
                text = _OPS[op][1].format(*[operand(v, i in tested) for i, v in enumerate(args)], **names)
            lines.append(f"{indent}w{k} = {text};")

    emit(None, "  ")
    reals.sort(key=lambda v: int(v[1:]))
    ints.sort(key=lambda v: int(v[1:]))
    decl = []
    for kind, variables in ((real, reals), ("int", ints), (real, [d for _, d in arrays.values()])):
        for j in range(0, len(variables), 12):
            decl.append(f"  {kind} " + ", ".join(variables[j:j + 12]) + ";\n")
    body = (
        f"{comment}\n"
        f"{storage}int {c_name}(const {real} *in, {real} *out)\n{{\n"
        + "".join(decl) + "  (void)in;\n" + "\n".join(lines) + "\n  return 0;\n}\n"
    )
    return EmittedFunction(c_name, body, operation_count(f), len(slots), helpers)
