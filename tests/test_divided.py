"""[R] The divided forms of THEORY §6.2 (derive/divided.py): exact, series-continuous, finite."""
import math

import casadi as ca
import mpmath
import numpy as np
import pytest
import sympy as sp

from derive import divided as dv
from derive.translate import Translator
from reference import _MODULES

N_VALUES = (sp.Integer(1), sp.Rational(7, 5))
NAMES = ("K", "g", "H")
EXACT = {"K": dv.force_quotient_exact, "g": dv.energy_quotient_exact, "H": dv.effort_quotient_exact}
SAFE = {"K": dv.force_quotient, "g": dv.energy_quotient, "H": dv.effort_quotient}


@pytest.mark.parametrize("n", N_VALUES)
@pytest.mark.parametrize("name", NAMES)
def test_closed_forms_equal_their_definitions(n, name):
    want = dv.definitions(n)[name]
    got = EXACT[name](dv.z, n)
    for value in ("-0.9", "-0.3", "0.002", "0.7", "3"):
        a = sp.Float(value, 50)
        assert abs(sp.N(got.subs(dv.z, a), 40) - sp.N(want.subs(dv.z, a), 40)) < 1e-35


@pytest.mark.parametrize("n", N_VALUES)
@pytest.mark.parametrize("name", NAMES)
def test_series_branch_meets_the_exact_branch_at_the_switch(n, name):
    poly = dv.series_polynomial(dv.definitions(n)[name])
    for zs in (dv.Z_SERIES, -dv.Z_SERIES):
        exact = sp.N(dv.definitions(n)[name].subs(dv.z, zs), 40)
        approx = sp.N(poly.subs(dv.z, zs), 40)
        assert abs(approx - exact) <= 1e-15 * abs(exact) + 1e-300


def test_spec_series_leading_terms():
    g = sp.Rational(7, 5)
    assert dv.series_polynomial(dv.definitions(1)["g"], 2) == dv.z / 2
    assert sp.expand(dv.series_polynomial(dv.definitions(g)["K"], 2) - (g - g * (g + 1) * dv.z / 2)) == 0
    assert sp.expand(dv.series_polynomial(dv.definitions(g)["H"], 2) - (g - g**2 * dv.z / 2)) == 0
    assert sp.expand(dv.series_polynomial(dv.definitions(1)["H"], 2) - (1 - dv.z / 2)) == 0


@pytest.mark.parametrize("n", N_VALUES)
@pytest.mark.parametrize("name", NAMES)
def test_safe_forms_are_accurate_in_double_everywhere_including_zero(n, name):
    f = sp.lambdify([dv.z], SAFE[name](dv.z, n), modules="numpy")
    ref = sp.lambdify([dv.z], dv.definitions(n)[name], modules=_MODULES)
    mpmath.mp.dps = 50
    for zz in np.concatenate([np.linspace(-0.95, 4, 397), [0.0, 1e-300, -1e-12, 1e-8, 0.00999, 0.01001]]):
        with np.errstate(divide="ignore", invalid="ignore"):  # NumPy's select evaluates every branch
            got = float(f(zz))
        if abs(zz) < 1e-20:  # the definition cancels completely: compare with its limit
            want = float(sp.limit(dv.definitions(n)[name], dv.z, 0))
        else:
            want = float(ref(mpmath.mpf(zz)))
        assert got == pytest.approx(want, rel=5e-14, abs=1e-300), (name, zz)


def test_isothermal_force_quotient_is_one_division():
    """``K_iso = 1/(1+z)``: no libm call and no series branch (the isothermal steps' ``K`` was a
    ``log1p`` and an ``expm1`` per evaluation), still clamped at ``Z_FLOOR``."""
    from sympy.codegen.cfunctions import expm1, log1p

    k = dv.force_quotient(dv.z, sp.Integer(1))
    assert not k.atoms(log1p, expm1, sp.Piecewise, sp.log, sp.exp)
    assert sp.simplify(dv.force_quotient_exact(dv.z, sp.Integer(1)) - dv.definitions(1)["K"]) == 0
    assert k.subs(dv.z, -2) == 1 / (1 + dv.Z_FLOOR)


def _longest_chain(f) -> int:
    """Operations on the longest dependent chain of a CasADi SX function (inputs and constants 0)."""
    depth: dict[int, int] = {}
    longest = 0
    for k in range(f.n_instructions()):
        op, i, o = f.instruction_id(k), f.instruction_input(k), f.instruction_output(k)
        if op in (ca.OP_CONST, ca.OP_INPUT):
            depth[o[0]] = 0
        elif op == ca.OP_OUTPUT:
            longest = max(longest, depth[i[0]])
        else:
            depth[o[0]] = 1 + max(depth[j] for j in i if j >= 0)
    return longest


@pytest.mark.parametrize("n, name", [(sp.Integer(1), "g"), (sp.Integer(1), "H"), (sp.Rational(7, 5), "g"),
                                     (sp.Rational(7, 5), "H"), (sp.Rational(7, 5), "K")])
def test_series_are_evaluated_in_estrins_order(n, name):
    """The Taylor polynomial of SERIES_ORDER terms is the same polynomial, and its chain is
    ``2 ceil(log2 SERIES_ORDER)`` operations long, not Horner's ``2 (SERIES_ORDER - 1)``."""
    definition = dv.definitions(n)[name]
    poly = dv.series_polynomial(definition)
    assert sp.expand(poly - sp.series(definition, dv.z, 0, dv.SERIES_ORDER).removeO()) == 0
    x = ca.SX.sym("z")
    f = ca.Function("p", [x], [Translator({dv.z: x})(poly)])
    levels = math.ceil(math.log2(dv.SERIES_ORDER))
    assert _longest_chain(f) <= 2 * levels < 2 * (dv.SERIES_ORDER - 1)
    assert float(f(0.005)) == pytest.approx(float(poly.subs(dv.z, sp.Rational(1, 200))), rel=1e-15)
