"""The equilibrium / virtual-position root of derive/equilibrium.py [THEORY §4.2, §5, §6.2; R].

- the generated C's ``xbar`` and ``x_d`` equal the bisection root of the printed force balance to
  ADIABATIC_TOLERANCE on a dense grid of the envelope (1 kPa..Ps in each chamber, the whole stroke
  with both ends, forces +-1.25 Ps A1), for both models;
- ADIABATIC_ITERATIONS is needed: one Halley step fewer misses the tolerance on the same envelope;
  the controller's ROOT_ITERATIONS likewise on the controller's envelope (derive/hpa.py);
- the isothermal closed form, on both of its branches (``B < 0`` occurs in the envelope), and at
  ``G = 0`` (a through rod, or ``Fad = -Po Ap``).
"""
import casadi as ca
import mpmath
import numpy as np
import pytest
import sympy as sp

from derive.actuator import Cylinder
from derive.equilibrium import (ADIABATIC_ITERATIONS, ADIABATIC_TOLERANCE, equilibrium_offset,
                                isothermal_offset)
from derive.gas import Gas
from derive.modelfile import load_model
from verify import obligations as ob
from conftest import ROOT


def test_generated_root_is_within_tolerance_on_the_envelope(model_name):
    outcome = ob.equilibrium_root(ob.context(model_name))
    assert outcome.passed, outcome


def _offset_function(process, iterations, settled=None, balance_start=None):
    model = load_model(ROOT / "models" / "hpa_adb.toml")
    cyl, gas = Cylinder.from_model(model), Gas.from_model(model)
    x, P1, P2, G = (ca.SX.sym(n) for n in ("x", "P1", "P2", "G"))
    delta = equilibrium_offset(x, P1, P2, G, cyl, process, gas, iterations=iterations, settled=settled,
                               balance_start=balance_start)
    return ca.Function("delta", [x, P1, P2, G], [delta])


def _envelope_errors(iterations):
    ctx = ob.context("hpa_adb")
    g = ob.envelope_grid(ctx, 25, 21, forces=13)
    G = ctx.Po * ctx.Ap + g["Fad"]
    f = _offset_function("adiabatic", iterations).map(g["x"].size)
    delta = np.asarray(f(g["x"], g["P1"], g["P2"], G)).ravel()
    root = ob.force_balance_root(ctx, g["x"], g["P1"], g["P2"], G)
    return np.abs(g["x"] + delta - root)


def test_the_iteration_count_is_needed_and_enough():
    assert np.max(_envelope_errors(ADIABATIC_ITERATIONS)) <= ADIABATIC_TOLERANCE
    assert np.max(_envelope_errors(ADIABATIC_ITERATIONS - 1)) > ADIABATIC_TOLERANCE


def _controller_envelope_errors(iterations, n=200000, settled=None, balance_start=None):
    """|x + delta - root| on random points of the controller's envelope (derive/hpa.py ROOT_ITERATIONS,
    stopping early at ``settled``, from the balance start within ``balance_start`` (default: the
    controller's ROOT_BALANCE_START)): chambers 0.8-6.5 bar, the stroke and 5 % beyond either end,
    |Fad| <= 600 N."""
    from derive.hpa import ROOT_BALANCE_START

    balance_start = ROOT_BALANCE_START if balance_start is None else balance_start
    ctx = ob.context("hpa_adb")
    rng = np.random.default_rng(17)
    x = rng.uniform(-0.05, 1.05, n) * ctx.stroke
    P1, P2 = rng.uniform(0.8e5, 6.5e5, n), rng.uniform(0.8e5, 6.5e5, n)
    G = ctx.Po * ctx.Ap + rng.uniform(-600.0, 600.0, n)
    delta = np.asarray(_offset_function("adiabatic", iterations, settled, balance_start).map(n)(x, P1, P2, G)).ravel()
    return np.abs(x + delta - ob.force_balance_root(ctx, x, P1, P2, G))


def test_the_controller_iteration_count_is_needed_and_enough():
    from derive.hpa import ROOT_ITERATIONS, ROOT_SETTLED

    assert np.max(_controller_envelope_errors(ROOT_ITERATIONS, settled=ROOT_SETTLED)) <= ADIABATIC_TOLERANCE
    assert np.max(_controller_envelope_errors(ROOT_ITERATIONS - 1, settled=ROOT_SETTLED)) > ADIABATIC_TOLERANCE


def test_the_controller_root_stops_early_within_the_tolerance():
    """derive/hpa.py ROOT_SETTLED: a Halley step after the first is taken only while the one before
    moved the root by more than ROOT_SETTLED. Ten times that still keeps the tolerance on the
    controller's envelope (the margin: Halley's error goes with the cube of the last step); a hundred
    times does not, so the early stop acts on these points and its threshold is what keeps it."""
    from derive.hpa import ROOT_ITERATIONS, ROOT_SETTLED

    assert np.max(_controller_envelope_errors(ROOT_ITERATIONS, settled=10 * ROOT_SETTLED)) <= ADIABATIC_TOLERANCE
    assert np.max(_controller_envelope_errors(ROOT_ITERATIONS, settled=100 * ROOT_SETTLED)) > ADIABATIC_TOLERANCE


def test_the_controller_root_trusts_the_balance_start_only_where_it_is_nearly_newtons(monkeypatch):
    """derive/equilibrium.py::_halley_from_balance: the start is one Halley step from the balance,
    trusted only where ``|t| < 1/2``. With that test it may be used at any distance (a bound of 1e9
    instead of the controller's ROOT_BALANCE_START) and the three steps keep the tolerance on the
    controller's envelope; without it, where the curvature shrinks the step far below the root, the
    next step barely moves, the early stop ends the iteration, and the root is centimetres off."""
    from derive import equilibrium
    from derive.hpa import ROOT_ITERATIONS, ROOT_SETTLED

    assert np.max(_controller_envelope_errors(ROOT_ITERATIONS, settled=ROOT_SETTLED,
                                              balance_start=1e9)) <= ADIABATIC_TOLERANCE
    halley = equilibrium._halley_from_balance
    monkeypatch.setattr(equilibrium, "_halley_from_balance", lambda *args: (halley(*args)[0], ca.SX(1)))
    assert np.max(_controller_envelope_errors(ROOT_ITERATIONS, settled=ROOT_SETTLED)) > 1e-3


def test_the_power_series_of_the_root_step_is_accurate_inside_its_radius():
    """derive/equilibrium.py POWER_SERIES_*: near the balance the Halley step takes
    ``(1 + z)^gamma`` from its binomial series (Estrin's order). The coefficients are the exact
    binomials rounded once, the first omitted term is a hundredth of an ulp at the radius, and in double the
    series is within 2 ulp of the exact power on the whole disc it is used on."""
    from derive.equilibrium import POWER_SERIES_RADIUS, POWER_SERIES_TERMS, binomial_coefficients
    from derive.polynomial import estrin

    gamma = sp.Rational(7, 5)
    c = binomial_coefficients(1.4)
    assert c == [float(sp.binomial(gamma, k)) for k in range(POWER_SERIES_TERMS)]
    assert abs(float(sp.binomial(gamma, POWER_SERIES_TERMS))) * POWER_SERIES_RADIUS ** POWER_SERIES_TERMS \
        < np.finfo(float).eps / 100
    mpmath.mp.dps = 40
    worst = 0.0
    for z in np.linspace(-POWER_SERIES_RADIUS, POWER_SERIES_RADIUS, 4001)[1:-1]:
        exact = mpmath.power(1 + mpmath.mpf(float(z)), mpmath.mpf(7) / 5)
        worst = max(worst, float(abs((estrin(c, float(z)) - exact) / exact)))
    assert worst <= 2 * np.finfo(float).eps



def test_adiabatic_halley_is_finite_with_finite_gradient_at_the_stroke_ends():
    f = _offset_function("adiabatic", ADIABATIC_ITERATIONS)
    x, P1, P2, G = (ca.SX.sym(n) for n in ("x", "P1", "P2", "G"))
    J = ca.Function("J", [x, P1, P2, G], [ca.jacobian(f(x, P1, P2, G), ca.vertcat(x, P1, P2, G))])
    for args in ((0.0, 1e3, 6e5, 11.0), (0.1, 6e5, 1e3, 11.0), (0.1, 1e3, 1e3, 600.0), (0.0, 6e5, 6e5, -600.0)):
        assert np.isfinite(float(f(*args))) and np.all(np.isfinite(np.array(J(*args))))


def _iso_root_mp(a, b, G, y1, y2):
    """The root of a y1/(y1 + d) - b y2/(y2 - d) = G by 50-digit bisection."""
    with mpmath.workdps(50):
        a, b, G, y1, y2 = (mpmath.mpf(float(v)) for v in (a, b, G, y1, y2))
        f = lambda d: a * y1 / (y1 + d) - b * y2 / (y2 - d) - G
        lo, hi = -y1, y2
        for _ in range(200):
            mid = (lo + hi) / 2
            lo, hi = (mid, hi) if f(mid) > 0 else (lo, mid)
        return float((lo + hi) / 2)


@pytest.mark.parametrize("a, b, G, y1, y2, branch", [
    (300.0, 100.0, 11.5, 0.05, 0.066, "B>0"),
    (0.8, 400.0, 11.5, 0.108, 0.008, "B>0"),  # chamber 1 near vacuum, compressed
    (0.8, 0.7, 400.0, 0.108, 0.008, "B<0"),  # near vacuum against a large force: B < 0
    (0.5, 0.9, -450.0, 0.008, 0.108, "B<0"),
    (200.0, 150.0, 0.0, 0.04, 0.07, "G=0"),  # through rod / Fad = -Po Ap: linear equation
    (200.0, 150.0, 50.0, 0.04, 0.07, "e=0"),  # already balanced: delta = 0 exactly
])
def test_isothermal_root_on_both_branches(a, b, G, y1, y2, branch):
    d, e = sp.symbols("d e")
    expr = isothermal_offset(*(sp.Float(v, 30) for v in (a, b, G, y1, y2)))
    B = G * (y2 - y1) + a * y1 + b * y2
    assert (B < 0) == (branch == "B<0")
    got = float(expr)
    want = _iso_root_mp(a, b, G, y1, y2) if branch != "e=0" else 0.0
    assert got == pytest.approx(want, rel=1e-14, abs=1e-18)


def test_isothermal_root_in_double_on_the_b_negative_branch():
    """The emitted double root where B < 0: B + sqrt(D) would cancel; the rewritten branch does not."""
    x, P1, P2, G = (ca.SX.sym(n) for n in ("x", "P1", "P2", "G"))
    f = _offset_function("isothermal", 0)
    ctx = ob.context("hpa_iso")
    # x at the far end, chamber 1 near vacuum, a large desired force: B < 0
    for xv, p1, p2, g in ((0.1, 1e3, 900.0, 400.0), (0.1, 2e3, 1e3, 300.0), (0.0, 1e3, 1e3, -450.0)):
        y1, y2 = ctx.L1o + xv, ctx.L2o - xv
        a, b = p1 * ctx.A1, p2 * ctx.A2
        assert g * (y2 - y1) + a * y1 + b * y2 < 0
        assert float(f(xv, p1, p2, g)) == pytest.approx(_iso_root_mp(a, b, g, y1, y2), rel=1e-13)
