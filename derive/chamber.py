"""One chamber of air under the controller's design process [THEORY §3.1; seed Eqs. 3.76-3.82].

- isothermal [S 3.80-3.82]: ``T = To``, ``P V = m R To``, ``dP/dt = (R To mdot - P dV/dt)/V``;
- adiabatic [S 3.76-3.79]: on the isentrope through ``(Po, To)``, ``T = To (P/Po)^((gamma-1)/gamma)``,
  ``dP/dt = gamma (R T mdot - P dV/dt)/V``.

Both rate forms are ``P (mdot/m - V'/V)`` times the polytropic index ``n`` (1 or gamma) with
``m = P V/(R T)`` substituted, so no mass is needed; tests/test_chamber.py checks the equivalence.
"""
from __future__ import annotations

import sympy as sp

from .gas import Gas

PROCESSES = ("isothermal", "adiabatic")


def polytropic_index(process: str, gas: Gas) -> sp.Expr:
    """``n`` in ``P V^n = const``: 1 (isothermal) or gamma (adiabatic)."""
    if process == "isothermal":
        return sp.Integer(1)
    if process == "adiabatic":
        return gas.gamma
    raise ValueError(f"unknown design process {process!r}; allowed {PROCESSES}")


def temperature(P: sp.Expr, process: str, gas: Gas) -> sp.Expr:
    """Chamber temperature on the process curve through ``(Po, To)``."""
    if process == "isothermal":
        return gas.To
    return gas.To * sp.exp(sp.log(P / gas.Po) * (gas.gamma - 1) / gas.gamma)


def mass(P: sp.Expr, V: sp.Expr, process: str, gas: Gas) -> sp.Expr:
    """``m = P V/(R T(P))``: what a controller that measures ``P`` and ``x`` recovers [THEORY §3.1]."""
    return P * V / (gas.R * temperature(P, process, gas))


def pressure_rate(P, V, mdot, Vdot, process: str, gas: Gas) -> sp.Expr:
    """``dP/dt = n (R T(P) mdot - P dV/dt)/V`` [S 3.79, 3.82]."""
    n = polytropic_index(process, gas)
    return n * (gas.R * temperature(P, process, gas) * mdot - P * Vdot) / V


def functions(model) -> list:
    from .spec import FunctionSpec, Port, scalar_symbols

    gas = Gas.from_model(model)
    process = model.design_process
    s = scalar_symbols("P V mdot Vdot")
    return [FunctionSpec(
        name="chamber_pressure_rate",
        doc=f"pressure rate of one chamber under the {process} design model",
        source="[S 3.79]" if process == "adiabatic" else "[S 3.82]",
        inputs=[Port("P", "Pa", "chamber pressure"), Port("V", "m^3", "chamber volume"),
                Port("mdot", "kg/s", "inflow"), Port("Vdot", "m^3/s", "volume rate")],
        outputs=[Port("Pdot", "Pa/s", "dP/dt")],
        symbols=s,
        sympy_outputs={"Pdot": pressure_rate(s["P"], s["V"], s["mdot"], s["Vdot"], process, gas)},
    )]
