"""Air as an ideal gas, with the ambient reference state [THEORY §1].

``Cv = R/(gamma-1)``, ``Cp = gamma R/(gamma-1)``. Fields are sympy expressions: symbols for
derivation checks (:meth:`Gas.symbolic`) or exact rationals of a model file's numbers
(:meth:`Gas.from_model`), so exponents such as ``(gamma-1)/gamma = 2/7`` stay exact.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp


def exact(value: float) -> sp.Rational:
    """The decimal written in the model file as an exact rational (1.4 -> 7/5, 287.05 -> 5741/20)."""
    return sp.Rational(repr(float(value)))


@dataclass(frozen=True)
class Gas:
    R: sp.Expr
    gamma: sp.Expr
    Po: sp.Expr
    To: sp.Expr

    @property
    def Cv(self) -> sp.Expr:
        return self.R / (self.gamma - 1)

    @property
    def Cp(self) -> sp.Expr:
        return self.gamma * self.R / (self.gamma - 1)

    @classmethod
    def symbolic(cls) -> "Gas":
        R, gamma, Po, To = sp.symbols("R gamma P_o T_o", positive=True)
        return cls(R, gamma, Po, To)

    @classmethod
    def from_model(cls, model) -> "Gas":
        return cls(exact(model["gas"]["R"]), exact(model["gas"]["gamma"]),
                   exact(model["ambient"]["Po"]), exact(model["ambient"]["To"]))
