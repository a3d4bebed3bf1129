"""The sympy -> CasADi translator is exact for every construct it covers."""
import casadi as ca
import mpmath
import numpy as np
import pytest
import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p

from derive.catalog import functions_for
from derive.translate import TranslationError, Translator, piecewise_branches, to_casadi
from envelope import sample
from reference import _MODULES

x, y = sp.symbols("x y", real=True)
CASES = {
    "add_mul_div": (3 * x - y / 7 + x * y / (1 + y**2), (0.1, 3.0)),
    "integer_powers": (x**5 - x**-3 + y**2 * x**-1, (0.2, 2.0)),
    "rational_powers": (x ** sp.Rational(5, 7) + y ** sp.Rational(-2, 7) + x ** sp.Rational(3, 2), (0.01, 5.0)),
    "sqrt": (sp.sqrt(x * y) + 1 / sp.sqrt(x), (0.01, 5.0)),
    "exp_log": (sp.exp(x / 3) * sp.log(y) - sp.log(x * y + 1), (0.05, 4.0)),
    "expm1_log1p": (expm1(x * 1e-9) * 1e9 + log1p(y * 1e-12) * 1e12, (0.05, 4.0)),
    "power_minus_one_is_expm1": (x ** sp.Rational(2, 7) - 1, (0.999999, 1.000001)),
    "one_minus_power": (1 - y ** sp.Rational(2, 7), (0.999999, 1.000001)),
    "trig_tanh": (sp.sin(x) * sp.cos(y) + sp.tanh(x - y) + sp.atan2(y, x), (-3.0, 3.0)),
    "abs_sign_min_max": (sp.Abs(x - y) + sp.sign(x - 1) + sp.Min(x, y, 1) + sp.Max(x, 2 * y), (-3.0, 3.0)),
    "piecewise": (sp.Piecewise((x**2, x < y), (y - x, sp.And(x >= y, y > 0)), (sp.exp(y), True)), (-2.0, 2.0)),
    "boolean_ops": (sp.Piecewise((1, sp.Or(x > 1, sp.Not(y < 0))), (0, True)), (-2.0, 2.0)),
    "ite": (sp.Piecewise((x, sp.ITE(x > 0, y > 0, y < 0)), (-x, True)), (-2.0, 2.0)),
    "constants": (sp.pi * x + sp.E * y + sp.sqrt(2), (0.0, 1.0)),  # positive: no cancellation
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_translation_is_exact(name):
    expr, (lo, hi) = CASES[name]
    X, Y = ca.SX.sym("x"), ca.SX.sym("y")
    (out,) = to_casadi([expr], {x: X, y: Y})
    f = ca.Function("f", [X, Y], [out])
    ref = sp.lambdify([x, y], expr, modules=_MODULES)
    rng = np.random.default_rng(7)
    for a, b in rng.uniform(lo, hi, size=(200, 2)):
        want = float(ref(mpmath.mpf(a), mpmath.mpf(b)))
        got = float(f(a, b))
        assert got == pytest.approx(want, rel=1e-13, abs=1e-300), (name, a, b)


def test_power_minus_one_keeps_relative_accuracy_near_one():
    X = ca.SX.sym("x")
    (out,) = to_casadi([x ** sp.Rational(2, 7) - 1], {x: X})
    f = ca.Function("f", [X], [out])
    a = 1 + 1e-12
    want = float(mpmath.power(mpmath.mpf(a), mpmath.mpf(2) / 7) - 1)
    assert float(f(a)) == pytest.approx(want, rel=1e-12)  # pow(a, 2/7) - 1 would lose ~4 digits here


def test_unknown_construct_is_refused():
    X = ca.SX.sym("x")
    with pytest.raises(TranslationError, match="gamma"):
        to_casadi([sp.gamma(x)], {x: X})
    with pytest.raises(TranslationError, match="free symbol"):
        to_casadi([x + y], {x: X})


def test_every_piecewise_branch_is_finite_with_finite_gradient_on_the_envelope(model):
    """Untaken if_else branches must not be NaN/Inf: CasADi's derivative multiplies them by 0."""
    rng = np.random.default_rng(11)
    checked = 0
    for spec in functions_for(model):
        if spec.sympy_outputs is None:
            continue
        syms = [spec.symbols[p.name] for p in spec.inputs]
        sx = [ca.SX.sym(p.name) for p in spec.inputs]
        points = sample(spec, model, 300, rng)
        grid = np.column_stack([points[p.name] for p in spec.inputs])
        for out in spec.sympy_outputs.values():
            for branch in piecewise_branches(out):
                if not branch.free_symbols:
                    continue
                (b,) = to_casadi([branch], dict(zip(syms, sx)))
                g = ca.Function("g", sx, [b, ca.gradient(b, ca.vertcat(*sx))])
                val, grad = g.map(grid.shape[0])(*grid.T)
                assert np.all(np.isfinite(np.array(val))), (spec.name, branch)
                assert np.all(np.isfinite(np.array(grad))), (spec.name, branch)
                checked += 1
    assert checked > 5


def test_an_undefined_function_becomes_a_call_of_the_casadi_function_named():
    """``Translator(..., functions)``: ``sp.Function(name)(args)`` calls the CasADi function given for
    ``name`` (never inlined: an OP_CALL in the SX), and a name without one is refused."""
    import casadi as ca

    t = ca.SX.sym("t")
    helper = ca.Function("helper", [t], [t * t + 1.0], {"never_inline": True})
    xs = ca.SX.sym("x")
    out = Translator({x: xs}, {"helper": helper})(3 * sp.Function("helper")(x + 1))
    f = ca.Function("f", [xs], [out])
    assert any(f.instruction_id(k) == ca.OP_CALL for k in range(f.n_instructions()))
    assert float(f(2.0)) == 30.0
    with pytest.raises(TranslationError, match="other has no CasADi function"):
        Translator({x: xs})(sp.Function("other")(x))


def test_every_integer_power_of_a_base_is_computed_once():
    """``z**8`` is the square of ``z**4``, which the ``z**4`` term shares, and so on: four
    multiplications for the four powers (repeated squaring per power would take eight)."""
    z = sp.Symbol("z")
    x = ca.SX.sym("z")
    f = ca.Function("f", [x], [Translator({z: x})(z**2 + z**3 + z**4 + z**8)])
    muls = sum(f.instruction_id(k) in (ca.OP_MUL, ca.OP_SQ) for k in range(f.n_instructions()))
    assert muls == 4
    assert float(f(1.1)) == pytest.approx(1.1**2 + 1.1**3 + 1.1**4 + 1.1**8, rel=1e-15)
    inverse = ca.Function("g", [x], [Translator({z: x})(z**-3)])
    assert float(inverse(2.0)) == 0.125
