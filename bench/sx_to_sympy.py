"""CasADi SX function -> sympy expressions: the reverse of :mod:`derive.translate`.

Functions built directly in CasADi (``casadi_outputs``: the adiabatic Newton solvers, the
controller) have no sympy expression; the benchmark needs one to time ``sympy.lambdify``. This
walks the SX algorithm instruction by instruction (``instruction_id/input/output/constant``, as
:mod:`derive.emit_c` does) and builds one sympy expression per output element.

Nodes are built unevaluated and keep CasADi's operand order, so translating the result back with
:class:`derive.translate.Translator` gives a function that computes bit for bit what the original
does (tests/test_bench.py checks this round trip). Comparisons and logic produce sympy booleans;
``if_else_zero(c, x)`` becomes ``Piecewise((x, c), (0, True))``; a comparison used as a number
becomes ``Piecewise((1, c), (0, True))``. Constants are ``Float`` with 53 bits, i.e. exactly the
double CasADi holds.

Each operand of a comparison that is not a symbol or a number is bound to an intermediate symbol
(an ``assignments`` entry): sympy folds any Piecewise inside a Piecewise condition, which
multiplies out (and evaluates) the whole sub-graph, and walks conditions as trees, which is
exponential on a shared graph. :func:`lambdify` prints those assignments, together with what
``sympy.cse`` finds in the rest, as straight-line NumPy code.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p


class ReverseTranslationError(TypeError):
    pass


def _add(a, b):
    return sp.Add(a, b, evaluate=False)


def _mul(a, b):
    return sp.Mul(a, b, evaluate=False)


def _neg(a):
    return sp.Mul(sp.Integer(-1), a, evaluate=False)


def _inv(a):
    return sp.Pow(a, sp.Integer(-1), evaluate=False)


def _unevaluated(function):
    return lambda *args: function(*args, evaluate=False)


_NUMERIC = {
    ca.OP_ASSIGN: lambda a: a,
    ca.OP_ADD: _add,
    ca.OP_SUB: lambda a, b: _add(a, _neg(b)),
    ca.OP_MUL: _mul,
    ca.OP_DIV: lambda a, b: _mul(a, _inv(b)),
    ca.OP_NEG: _neg,
    ca.OP_TWICE: lambda a: _add(a, a),
    ca.OP_SQ: lambda a: sp.Pow(a, sp.Integer(2), evaluate=False),
    ca.OP_INV: _inv,
    ca.OP_EXP: _unevaluated(sp.exp),
    ca.OP_LOG: _unevaluated(sp.log),
    ca.OP_EXPM1: _unevaluated(expm1),
    ca.OP_LOG1P: _unevaluated(log1p),
    ca.OP_POW: lambda a, b: sp.Pow(a, b, evaluate=False),
    ca.OP_CONSTPOW: lambda a, b: sp.Pow(a, b, evaluate=False),
    ca.OP_SIN: _unevaluated(sp.sin),
    ca.OP_COS: _unevaluated(sp.cos),
    ca.OP_TAN: _unevaluated(sp.tan),
    ca.OP_TANH: _unevaluated(sp.tanh),
    ca.OP_ATAN2: _unevaluated(sp.atan2),
    ca.OP_SQRT: lambda a: sp.Pow(a, sp.Rational(1, 2), evaluate=False),
    ca.OP_FABS: _unevaluated(sp.Abs),
    ca.OP_SIGN: _unevaluated(sp.sign),
    ca.OP_FMIN: _unevaluated(sp.Min),
    ca.OP_FMAX: _unevaluated(sp.Max),
}
_RELATIONS = {
    ca.OP_LT: sp.StrictLessThan,
    ca.OP_LE: sp.LessThan,
    ca.OP_EQ: sp.Equality,
    ca.OP_NE: sp.Unequality,
}


class _Slot:
    """One work-vector entry: a numeric expression, a condition, or both views of one value."""

    __slots__ = ("number", "condition")

    def __init__(self, number=None, condition=None):
        self.number = number
        self.condition = condition

    def as_number(self):
        if self.number is None:
            self.number = sp.Piecewise((sp.Integer(1), self.condition), (sp.Integer(0), True),
                                       evaluate=False)
        return self.number

    def as_condition(self):
        if self.condition is None:
            self.condition = sp.Unequality(self.number, sp.Integer(0), evaluate=False)
        return self.condition


@dataclass
class SympyProgram:
    """``inputs``: per input its element symbols; ``assignments``: ``(symbol, expression)`` in order;
    ``outputs``: per output its element expressions (over inputs and assigned symbols)."""

    inputs: list[list[sp.Symbol]]
    outputs: list[list[sp.Basic]]
    assignments: list[tuple[sp.Symbol, sp.Basic]] = field(default_factory=list)

    @property
    def flat_inputs(self) -> list[sp.Symbol]:
        return [s for group in self.inputs for s in group]

    @property
    def flat_outputs(self) -> list[sp.Basic]:
        return [e for group in self.outputs for e in group]


def to_sympy(f: ca.Function, input_symbols: list[list[sp.Symbol]] | None = None) -> SympyProgram:
    """The sympy program of the SX function ``f``.

    ``input_symbols`` (one list of scalar symbols per input, in nonzero order) defaults to
    symbols named ``<input name>_<k>`` (or ``<input name>`` for scalars).
    """
    if not f.is_a("SXFunction"):
        raise ReverseTranslationError(f"{f.name()}: not an SX function")
    if input_symbols is None:
        input_symbols = []
        for i in range(f.n_in()):
            n, name = f.nnz_in(i), f.name_in(i)
            input_symbols.append([sp.Symbol(name, real=True)] if n == 1
                                 else [sp.Symbol(f"{name}_{k}", real=True) for k in range(n)])
    assignments: list[tuple[sp.Symbol, sp.Basic]] = []
    outputs = _translate(f, input_symbols, assignments)
    return SympyProgram(input_symbols, outputs, assignments)


def _translate(f: ca.Function, input_symbols, assignments) -> list[list[sp.Basic]]:
    """Output expressions of ``f`` over ``input_symbols``; intermediate symbols go to ``assignments``
    (shared with the callers, so a called function's symbols do not clash with theirs)."""
    outputs = [[sp.Integer(0)] * f.nnz_out(i) for i in range(f.n_out())]
    table = None

    def atomic(slot: _Slot) -> sp.Basic:
        """The slot's number as a symbol or a number, binding it to a new symbol if need be."""
        value = slot.as_number()
        if not (value.is_Symbol or value.is_Number):
            symbol = sp.Symbol(f"_w{len(assignments)}", real=True)
            assignments.append((symbol, value))
            slot.number = value = symbol
        return value

    uses = _use_counts(f)
    work: dict[int, _Slot] = {}
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins = f.instruction_input(k)
        outs = f.instruction_output(k)
        if op == ca.OP_CALL:  # a never_inline function (derive/equilibrium.py's Halley step): its expressions
            from derive.emit_c import _callee, callees

            table = callees(f) if table is None else table
            g = _callee(f, k, table)
            args, groups = [atomic(work[i]) for i in ins], []
            for i in range(g.n_in()):
                groups.append(args[:g.nnz_in(i)])
                args = args[g.nnz_in(i):]
            results = [e for group in _translate(g, groups, assignments) for e in group]
            for slot, value in zip(outs, results):
                if slot >= 0:
                    work[slot] = _Slot(number=value)
                    atomic(work[slot])
            continue
        if op == ca.OP_INPUT:
            work[outs[0]] = _Slot(number=input_symbols[ins[0]][ins[1]])
        elif op == ca.OP_OUTPUT:
            outputs[outs[0]][outs[1]] = work[ins[0]].as_number()
        elif op == ca.OP_CONST:
            work[outs[0]] = _Slot(number=sp.Float(f.instruction_constant(k), precision=53))
        elif op in _NUMERIC:
            args = [work[i].as_number() for i in ins]
            work[outs[0]] = _Slot(number=_NUMERIC[op](*args))
        elif op in _RELATIONS:
            a, b = (atomic(work[i]) for i in ins)
            work[outs[0]] = _Slot(condition=_RELATIONS[op](a, b, evaluate=False))
        elif op == ca.OP_NOT:
            work[outs[0]] = _Slot(condition=sp.Not(_condition(work[ins[0]], atomic)))
        elif op in (ca.OP_AND, ca.OP_OR):
            a, b = (_condition(work[i], atomic) for i in ins)
            work[outs[0]] = _Slot(condition=(sp.And if op == ca.OP_AND else sp.Or)(a, b, evaluate=False))
        elif op == ca.OP_IF_ELSE_ZERO:
            cond = _condition(work[ins[0]], atomic)
            value = work[ins[1]].as_number()
            work[outs[0]] = _Slot(number=sp.Piecewise((value, cond), (sp.Integer(0), True), evaluate=False))
        else:
            raise ReverseTranslationError(f"{f.name()}: CasADi operation {op} has no sympy translation")
        if uses.get(k, 0) > 1 and (op in _NUMERIC or op == ca.OP_IF_ELSE_ZERO):
            atomic(work[outs[0]])  # read more than once: bind it once, as CSE would
    return outputs


def _use_counts(f: ca.Function) -> dict[int, int]:
    """How often the value computed by each instruction is read (work slots are reused, so by instruction)."""
    writer: dict[int, int] = {}
    uses: dict[int, int] = {}
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins = f.instruction_input(k)
        if op not in (ca.OP_INPUT, ca.OP_CONST):
            for i in ins:
                uses[writer[i]] = uses.get(writer[i], 0) + 1
        if op != ca.OP_OUTPUT:
            for slot in f.instruction_output(k) if op == ca.OP_CALL else f.instruction_output(k)[:1]:
                writer[slot] = k
    return uses


def _condition(slot: _Slot, atomic) -> sp.Basic:
    if slot.condition is None:
        slot.condition = sp.Unequality(atomic(slot), sp.Integer(0), evaluate=False)
    return slot.condition


def _ordered(pairs: list[tuple[sp.Symbol, sp.Basic]]) -> list[tuple[sp.Symbol, sp.Basic]]:
    """``pairs`` in an order where every symbol is assigned before it is used (stable)."""
    defined = {s for s, _ in pairs}
    pending = [(s, e, e.free_symbols & defined) for s, e in pairs]
    done: set = set()
    out = []
    while pending:
        rest = []
        for s, e, needs in pending:
            if needs <= done:
                out.append((s, e))
                done.add(s)
            else:
                rest.append((s, e, needs))
        if len(rest) == len(pending):
            raise ReverseTranslationError("cyclic assignments")
        pending = rest
    return out


class _Broadcasting:
    """A NumPy logical ufunc whose ``reduce`` broadcasts its arguments first: sympy prints ``And(a, b, c)`` as
    ``logical_and.reduce((a, b, c))``, which fails when some are arrays and others constants (a check that
    CasADi folded to ``True``; the leg's controller has them)."""

    def __init__(self, ufunc):
        self.ufunc = ufunc

    def __call__(self, *args, **kwargs):
        return self.ufunc(*args, **kwargs)

    def reduce(self, args, *rest, **kwargs):
        return self.ufunc.reduce(np.broadcast_arrays(*args), *rest, **kwargs)


def lambdify(program: SympyProgram, modules="numpy"):
    """``sympy.lambdify`` of the program's outputs with its assignments and ``sympy.cse`` of the rest."""
    def cse(exprs):
        rhs = [e for _, e in program.assignments]
        replacements, reduced = sp.cse(rhs + list(exprs))
        mine = [(s, e) for (s, _), e in zip(program.assignments, reduced[:len(rhs)])]
        return _ordered(replacements + mine), reduced[len(rhs):]

    if modules == "numpy":
        modules = [{"logical_and": _Broadcasting(np.logical_and), "logical_or": _Broadcasting(np.logical_or)}, "numpy"]
    return sp.lambdify(program.flat_inputs, program.flat_outputs, modules=modules, cse=cse)


def to_casadi(program: SympyProgram, sx_inputs: list[ca.SX]) -> list[ca.SX]:
    """The program translated forward again with :class:`derive.translate.Translator` (for the round trip)."""
    from derive.translate import Translator

    tr = Translator({s: sx_inputs[i][k] for i, group in enumerate(program.inputs) for k, s in enumerate(group)})
    for symbol, expr in program.assignments:
        tr.memo[symbol] = tr(expr)
    return [ca.vertcat(*[tr(e) for e in group]) for group in program.outputs]
