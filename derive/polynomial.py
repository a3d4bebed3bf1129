"""Evaluation order of the series polynomials: Estrin's scheme.

Horner's rule ``c0 + z (c1 + z (c2 + ...))`` is one chain of ``n - 1`` dependent multiply-adds: on
a pipelined core its latency, not its operation count, sets the time. Estrin's scheme pairs the
terms, ``(c0 + c1 z) + z^2 (c2 + c3 z) + ...``, then the pairs with ``z^4``, and so on: the same
number of multiplies and adds plus one square per level, in ``ceil(log2 n)`` levels, the powers
``z^2, z^4, ...`` shared by every polynomial in the same variable (derive/translate.py translates
``z**(2k)`` as the square of ``z**k``).

Used where the variable is a symbol of its own (derive/divided.py's quotients are CasADi functions
of ``z``) or a CasADi SX value (derive/equilibrium.py's binomial series of ``(1+z)^gamma`` in the
root's Halley step, whose powers the SX graph shares as built). Where a sympy variable is a compound expression, sympy distributes each level's numeric coefficient
into it (``c (P - Po)/Po`` becomes ``c P/Po - c``, and ``z^8`` brings ``Po^8``, beyond float32), so
derive/energy.py's series, whose ``z`` is such an expression, stay in Horner's form.
"""
from __future__ import annotations


def estrin(coefficients, z):
    """``sum_k coefficients[k] z^k`` in Estrin's order (sympy, CasADi SX or float)."""
    terms = list(coefficients)
    power = z
    while len(terms) > 1:
        terms = [terms[i] + power * terms[i + 1] if i + 1 < len(terms) else terms[i]
                 for i in range(0, len(terms), 2)]
        power = power * power
    return terms[0]
