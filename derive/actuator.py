"""Double-acting cylinder: geometry and force [THEORY §3; seed Eqs. 3.1, 3.73, 3.85].

``V1(x) = A1 (L1o + x)``, ``V2(x) = A2 (L2o - x)`` with ``L2o`` = stroke + dead length 2, and
``Fa = P1 A1 - P2 A2 - Po Ap`` with the rod area ``Ap = A1 - A2`` open to ambient.
"""
from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from .gas import exact


@dataclass(frozen=True)
class Cylinder:
    A1: sp.Expr  # cap-side piston area, m^2
    A2: sp.Expr  # rod-side annulus area, m^2
    L1o: sp.Expr  # chamber 1 length at x = 0 (dead length), m
    L2o: sp.Expr  # chamber 2 length at x = 0 (stroke + dead length), m
    stroke: sp.Expr

    @property
    def Ap(self) -> sp.Expr:
        return self.A1 - self.A2

    def volumes(self, x: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        """``(V1, V2)`` [S 3.73]."""
        return self.A1 * (self.L1o + x), self.A2 * (self.L2o - x)

    def volume_rates(self, xdot: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        """``(dV1/dt, dV2/dt) = (A1 x', -A2 x')``."""
        return self.A1 * xdot, -self.A2 * xdot

    def force(self, P1: sp.Expr, P2: sp.Expr, Po: sp.Expr) -> sp.Expr:
        """``Fa = P1 A1 - P2 A2 - Po Ap`` [S 3.1, 3.85]."""
        return P1 * self.A1 - P2 * self.A2 - Po * self.Ap

    @classmethod
    def symbolic(cls) -> "Cylinder":
        A1, A2, L1o, L2o, L = sp.symbols("A_1 A_2 L_1o L_2o L", positive=True)
        return cls(A1, A2, L1o, L2o, L)

    @classmethod
    def from_model(cls, model) -> "Cylinder":
        c = model["cylinder"]
        bore, rod = exact(c["bore"]), exact(c["rod"])
        A1 = sp.pi * bore**2 / 4
        A2 = sp.pi * (bore**2 - rod**2) / 4
        stroke = exact(c["stroke"])
        return cls(A1, A2, exact(c["dead_length_1"]), stroke + exact(c["dead_length_2"]), stroke)


def functions(model) -> list:
    from .gas import exact
    from .spec import FunctionSpec, Port, scalar_symbols

    cyl = Cylinder.from_model(model)
    s = scalar_symbols("x P1 P2")
    return [FunctionSpec(
        name="actuator_force",
        doc="piston force of the double-acting cylinder",
        source="[S 3.1, 3.85]",
        inputs=[Port("x", "m", "piston position in [0, stroke]"), Port("P1", "Pa", "chamber 1 pressure"),
                Port("P2", "Pa", "chamber 2 pressure")],
        outputs=[Port("Fa", "N", "P1 A1 - P2 A2 - Po Ap")],
        symbols=s,
        sympy_outputs={"Fa": cyl.force(s["P1"], s["P2"], exact(model["ambient"]["Po"]))},
    )]
