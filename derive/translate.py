"""sympy -> CasADi SX translation.

Covers every construct the derivations use; anything else raises :class:`TranslationError`
naming the node, so a new construct cannot slip through as something approximate.

- numbers (Integer, Rational, Float, pi, E, exact radicals) -> double constants;
- ``Add``, ``Mul`` (negative powers become one division), ``Pow``: integer exponents become
  multiplications (``z**(2k)`` the square of ``z**k``, each power once; no ``pow`` call), ``1/2`` and ``-1/2`` become ``sqrt``,
  other exponents ``pow``;
- ``exp, log, sqrt, expm1, log1p, sin, cos, tan, tanh, atan2, Abs, sign, Min, Max``;
- relations, ``And/Or/Not/ITE``, and ``Piecewise`` -> nested ``if_else``. CasADi evaluates both sides
  of an SX ``if_else`` and its derivative multiplies the untaken side by 0, so an untaken branch
  that is NaN/Inf would poison the Jacobian: derivations must make every branch finite on the
  whole domain (clamp its argument), and tests/test_translate.py checks every Piecewise branch of
  every emitted expression for that.

Sub-expressions shared in the sympy tree are translated once (memoised), so the SX graph keeps
the sharing.
"""
from __future__ import annotations

from typing import Callable, Mapping

import casadi as ca
import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p
from sympy.core.function import AppliedUndef


class TranslationError(TypeError):
    pass


_UNARY: dict[type, Callable[[ca.SX], ca.SX]] = {
    sp.exp: ca.exp,
    sp.log: ca.log,
    sp.sin: ca.sin,
    sp.cos: ca.cos,
    sp.tan: ca.tan,
    sp.tanh: ca.tanh,
    sp.Abs: ca.fabs,
    sp.sign: ca.sign,
    expm1: ca.expm1,
    log1p: ca.log1p,
}


class Translator:
    """``functions``: an undefined sympy function applied in the expression (``sp.Function(name)(...)``)
    becomes a call of the CasADi function given for its name (a ``never_inline`` helper the emitted C
    calls: derive/hpa.py's design valve polynomial)."""

    def __init__(self, symbols: Mapping[sp.Symbol, ca.SX], functions: Mapping[str, ca.Function] | None = None):
        self.memo: dict[sp.Basic, ca.SX] = dict(symbols)
        self.powers: dict[tuple[sp.Basic, int], ca.SX] = {}
        self.functions = dict(functions or {})

    def __call__(self, expr: sp.Basic) -> ca.SX:
        expr = sp.sympify(expr)
        hit = self.memo.get(expr)
        if hit is not None:
            return hit
        out = self._translate(expr)
        self.memo[expr] = out
        return out

    def _translate(self, e: sp.Basic) -> ca.SX:
        if e.is_Symbol:
            raise TranslationError(f"free symbol {e} has no CasADi input")
        if isinstance(e, AppliedUndef):
            name = e.func.__name__
            if name not in self.functions:
                raise TranslationError(f"function {name} has no CasADi function to call")
            return self.functions[name](*[self(a) for a in e.args])
        if e is sp.true:
            return ca.SX(1.0)
        if e is sp.false:
            return ca.SX(0.0)
        if e.is_number and not e.has(sp.Piecewise):
            value = complex(e.evalf(30))
            if value.imag != 0:
                raise TranslationError(f"complex constant {e}")
            return ca.SX(value.real)
        if e.is_Add:
            return self._add(e)
        if e.is_Mul:
            num, den = [], []
            for a in e.args:
                if a.is_Pow and a.exp.is_Number and a.exp.is_negative:
                    den.append(self(a.base ** (-a.exp)))
                elif a.is_Number and a.is_Rational and not a.is_Integer and a.p in (1, -1):
                    num.append(ca.SX(float(a.p)))
                    den.append(ca.SX(float(a.q)))
                else:
                    num.append(self(a))
            out = num[0] if num else ca.SX(1.0)
            for t in num[1:]:
                out = out * t
            if den:
                d = den[0]
                for t in den[1:]:
                    d = d * t
                out = out / d
            return out
        if e.is_Pow:
            base, exponent = e.args
            if exponent.is_Integer:
                return self._integer_power(base, int(exponent))
            if exponent == sp.Rational(1, 2):
                return ca.sqrt(self(base))
            if exponent == sp.Rational(-1, 2):
                return 1.0 / ca.sqrt(self(base))
            if exponent.is_number:
                # b^c = exp(c log b) for b >= 0: one shared log per base, exp instead of pow
                return ca.exp(float(exponent) * self(sp.log(base)))
            return ca.power(self(base), self(exponent))
        func = type(e)
        if func in _UNARY:
            (arg,) = e.args
            return _UNARY[func](self(arg))
        if func is sp.atan2:
            return ca.atan2(self(e.args[0]), self(e.args[1]))
        if func in (sp.Min, sp.Max):
            op = ca.fmin if func is sp.Min else ca.fmax
            args = [self(a) for a in e.args]
            out = args[0]
            for a in args[1:]:
                out = op(out, a)
            return out
        if isinstance(e, sp.Piecewise):
            return self._piecewise(list(e.args))
        if isinstance(e, sp.core.relational.Relational):
            a, b = self(e.lhs), self(e.rhs)
            ops = {sp.StrictLessThan: lambda: a < b, sp.LessThan: lambda: a <= b,
                   sp.StrictGreaterThan: lambda: b < a, sp.GreaterThan: lambda: b <= a,
                   sp.Equality: lambda: a == b, sp.Unequality: lambda: a != b}
            return ops[func]()
        if func is sp.And:
            args = [self(a) for a in e.args]
            out = args[0]
            for a in args[1:]:
                out = ca.logic_and(out, a)
            return out
        if func is sp.Or:
            args = [self(a) for a in e.args]
            out = args[0]
            for a in args[1:]:
                out = ca.logic_or(out, a)
            return out
        if func is sp.ITE:
            c, a, b = (self(x) for x in e.args)
            return ca.if_else(c, a, b)
        if func is sp.Not:
            return ca.logic_not(self(e.args[0]))
        raise TranslationError(f"no CasADi translation for {func.__name__}: {e}")

    def _integer_power(self, base: sp.Basic, n: int) -> ca.SX:
        """``base**n``: ``base**(2k)`` the square of ``base**k``, ``base**(2k+1)`` that times ``base``,
        each power memoised per base (not through sympy, which would rewrite ``exp(y)**2`` as
        ``exp(2 y)``), so every power of a base is computed once however many polynomials use it
        (derive/polynomial.py), and no ``pow`` is called."""
        if n < 0:
            return 1.0 / self._integer_power(base, -n)
        if n == 0:
            return ca.SX(1.0)
        if n == 1:
            return self(base)
        key = (base, n)
        if key not in self.powers:
            if n % 2:
                self.powers[key] = self._integer_power(base, n - 1) * self(base)
            else:
                half = self._integer_power(base, n // 2)
                self.powers[key] = half * half
        return self.powers[key]

    def _add(self, e: sp.Add) -> ca.SX:
        # ``b^c - 1`` (c not an integer) -> expm1(c log b): exact where b^c is near 1
        terms = list(e.args)
        const = [t for t in terms if t.is_Number and abs(t) == 1]
        rest: list[ca.SX] = []
        if const:
            one = const[0]
            for t in terms:
                sign, core = (-1, -t) if t.could_extract_minus_sign() else (1, t)
                if (t is not one and core.is_Pow and core.exp.is_Rational and not core.exp.is_Integer
                        and sign == -one):
                    terms.remove(one)
                    terms.remove(t)
                    rest.append(sign * ca.expm1(float(core.exp) * self(sp.log(core.base))))
                    break
        parts = [self(a) for a in terms] + rest
        out = parts[0]
        for t in parts[1:]:
            out = out + t
        return out

    def _piecewise(self, pieces: list[tuple[sp.Basic, sp.Basic]]) -> ca.SX:
        value, cond = pieces[0]
        if cond is sp.true or len(pieces) == 1:
            if cond is not sp.true:
                raise TranslationError(f"Piecewise without a final True branch: {pieces}")
            return self(value)
        return ca.if_else(self(cond), self(value), self._piecewise(pieces[1:]))


def to_casadi(exprs, symbols: Mapping[sp.Symbol, ca.SX]) -> list[ca.SX]:
    """Translate sympy expressions that use ``symbols`` (sympy Symbol -> SX scalar)."""
    tr = Translator(symbols)
    return [tr(e) for e in exprs]


def piecewise_branches(expr: sp.Basic) -> list[sp.Basic]:
    """Every branch value of every Piecewise in ``expr`` (for the finite-branch check)."""
    out = []
    for node in sp.preorder_traversal(expr):
        if isinstance(node, sp.Piecewise):
            out.extend(value for value, _ in node.args)
    return out
