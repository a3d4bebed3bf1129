"""chamber_pressure_rate [S 3.79, 3.82]: ``n (R T mdot - P V')/V`` is ``n P (mdot/m - V'/V)`` and the
time derivative of the process curve's pressure ``P(m, V)`` (sympy, symbolic gas)."""
import pytest
import sympy as sp

from derive.chamber import mass, pressure_rate, temperature
from derive.gas import Gas


@pytest.mark.parametrize("process", ["isothermal", "adiabatic"])
def test_pressure_rate_is_the_derivative_of_the_process_curve(process):
    gas = Gas.symbolic()
    m, V = sp.symbols("m V", positive=True)
    mdot, Vdot = sp.symbols("mdot Vdot", real=True)
    n = 1 if process == "isothermal" else gas.gamma
    # the process curve through (Po, To): P V^n = Po (m R To/Po)^n
    P = gas.Po * (m * gas.R * gas.To / (gas.Po * V)) ** n
    along = sp.diff(P, m) * mdot + sp.diff(P, V) * Vdot
    Ps = sp.Symbol("P", positive=True)
    printed = n * Ps * (mdot / mass(Ps, V, process, gas) - Vdot / V)
    emitted = pressure_rate(Ps, V, mdot, Vdot, process, gas)
    assert sp.simplify(sp.powsimp(sp.expand(emitted - printed), force=True)) == 0
    assert sp.simplify(sp.powsimp(sp.expand(emitted.subs(Ps, P) - along), force=True)) == 0
    T = temperature(P, process, gas)
    assert sp.simplify(sp.powsimp(P * V / (gas.R * T) - m, force=True)) == 0  # mass() inverts the curve
