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
"""
from __future__ import annotations

import casadi as ca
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
    ca.OP_EXP: sp.exp,
    ca.OP_LOG: sp.log,
    ca.OP_EXPM1: expm1,
    ca.OP_LOG1P: log1p,
    ca.OP_POW: lambda a, b: sp.Pow(a, b, evaluate=False),
    ca.OP_CONSTPOW: lambda a, b: sp.Pow(a, b, evaluate=False),
    ca.OP_SIN: sp.sin,
    ca.OP_COS: sp.cos,
    ca.OP_TAN: sp.tan,
    ca.OP_TANH: sp.tanh,
    ca.OP_ATAN2: sp.atan2,
    ca.OP_SQRT: lambda a: sp.Pow(a, sp.Rational(1, 2), evaluate=False),
    ca.OP_FABS: sp.Abs,
    ca.OP_SIGN: sp.sign,
    ca.OP_FMIN: lambda a, b: sp.Min(a, b, evaluate=False),
    ca.OP_FMAX: lambda a, b: sp.Max(a, b, evaluate=False),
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


def to_sympy(f: ca.Function, input_symbols: list[list[sp.Symbol]] | None = None) -> tuple[list, list]:
    """``(inputs, outputs)``: per input the list of its element symbols, per output its element expressions.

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
    outputs = [[sp.Integer(0)] * f.nnz_out(i) for i in range(f.n_out())]
    work: dict[int, _Slot] = {}
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins = f.instruction_input(k)
        outs = f.instruction_output(k)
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
            a, b = (work[i].as_number() for i in ins)
            work[outs[0]] = _Slot(condition=_RELATIONS[op](a, b, evaluate=False))
        elif op == ca.OP_NOT:
            work[outs[0]] = _Slot(condition=sp.Not(work[ins[0]].as_condition()))
        elif op in (ca.OP_AND, ca.OP_OR):
            a, b = (work[i].as_condition() for i in ins)
            work[outs[0]] = _Slot(condition=(sp.And if op == ca.OP_AND else sp.Or)(a, b, evaluate=False))
        elif op == ca.OP_IF_ELSE_ZERO:
            cond = work[ins[0]].as_condition()
            value = work[ins[1]].as_number()
            work[outs[0]] = _Slot(number=sp.Piecewise((value, cond), (sp.Integer(0), True), evaluate=False))
        else:
            raise ReverseTranslationError(f"{f.name()}: CasADi operation {op} has no sympy translation")
    return input_symbols, outputs
