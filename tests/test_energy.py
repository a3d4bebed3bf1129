"""Single-chamber storage functions and exergy [THEORY §4.1, §4.3; §11 items 2-4], on the generated C.

The checks themselves live in verify/obligations.py (``pneupass check`` runs the same ones); these
tests run them per model and show that each check fails on a wrong function.
"""
import dataclasses
import json
import subprocess

import numpy as np
import pytest
import sympy as sp

from conftest import ROOT
from verify import obligations as ob


@pytest.fixture(scope="module")
def ctx(model_name):
    return ob.context(model_name)


def _assert(outcome):
    assert outcome.passed, outcome


@pytest.mark.parametrize("name, expected", [("hpa_iso", 12.70), ("hpa_adb", 8.13)])
def test_eval_chamber_energy_at_3_bar_in_0_1_litre(name, expected):
    """The issue's acceptance values, through the command line."""
    proc = subprocess.run([str(ROOT / ".venv" / "bin" / "pneupass"), "eval", name, "chamber_energy",
                           "P=3e5", "V=1e-4"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["W"] == pytest.approx(expected, abs=0.005)


def test_chamber_energy_matches_the_printed_formula_by_hand(compiled, model):
    """3 bar, 0.1 l: isothermal ``P V (ln pi + 1/pi - 1)``; adiabatic [S 3.39] ``m Cv (T - To) - Po (Vo - V)``."""
    P, V, Po, To, gamma = 3e5, 1e-4, 101325.0, 293.15, 1.4
    pi = P / Po
    if model.design_process == "isothermal":
        want = P * V * (np.log(pi) + 1 / pi - 1)
    else:
        T = To * pi ** ((gamma - 1) / gamma)
        want = P * V / (gamma - 1) * (1 - To / T) - Po * (V * pi ** (1 / gamma) - V)
    assert compiled.chamber_energy(P=P, V=V)["W"] == pytest.approx(want, rel=1e-13)


def test_storage_is_nonnegative_and_positive_off_the_reference(ctx):
    _assert(ob.storage_nonnegative(ctx))


def test_storage_vanishes_at_the_reference(ctx):
    _assert(ob.storage_zero_at_reference(ctx))


def test_single_chamber_rate_law_and_port_identity_in_sympy(ctx):
    _assert(ob.symbolic_single(ctx))


def test_exergy_rate_law_heat_port_and_reductions_in_sympy(ctx):
    _assert(ob.symbolic_exergy_check(ctx))


def test_single_chamber_rate_law_on_the_c(ctx):
    _assert(ob.single_chamber_rate_on_c(ctx))


def test_port_identities_and_exergy_reductions_on_the_c(ctx):
    _assert(ob.identities_on_c(ctx))


def test_exergy_equals_work_along_adiabatic_then_isothermal_path(ctx):
    _assert(ob.exergy_path_quadrature(ctx))


def test_series_meet_closed_forms_at_the_switch():
    """At |z| = SERIES_RADIUS both branches of h_n and of eps - ln(1+eps) agree to 1e-16 relative (40 digits)."""
    import mpmath

    from derive import energy
    from reference import expm1, log1p  # noqa: F401  (the sympy codegen functions lambdify maps)

    z = sp.Symbol("z", real=True)
    modules = [{"expm1": mpmath.expm1, "log1p": mpmath.log1p}, "mpmath"]
    with mpmath.workdps(40):
        for n in (sp.Integer(1), sp.Rational(7, 5)):
            series = sp.lambdify(z, energy.work_shape_series(z, n), modules)
            closed = sp.lambdify(z, energy.work_shape_closed(z, n), modules)
            for zz in (-energy.SERIES_RADIUS, energy.SERIES_RADIUS):
                zz = mpmath.mpf(zz.p) / zz.q
                assert abs(series(zz) / closed(zz) - 1) < 1e-16
        series = sp.lambdify(z, energy.log_excess_series(z), modules)
        for zz in (mpmath.mpf(-1) / 100, mpmath.mpf(1) / 100):
            assert abs(series(zz) / (zz - mpmath.log1p(zz)) - 1) < 1e-16


# --- the checks can fail ---------------------------------------------------------------------

class _Scaled:
    """A compiled model whose one function returns ``factor`` times one output."""

    def __init__(self, compiled, function, output, factor=None, offset=0.0):
        self._c, self._function, self._output, self._factor, self._offset = compiled, function, output, factor, offset

    def __getattr__(self, name):
        fn = getattr(self._c, name)
        if name != self._function:
            return fn
        outer = self

        class Wrapped:
            def evaluate_many(self, **kw):
                out = dict(fn.evaluate_many(**kw))
                v = out[outer._output]
                out[outer._output] = v * (outer._factor or 1.0) + outer._offset
                return out

        return Wrapped()


def test_quadrature_check_catches_a_wrong_exergy(ctx):
    bad = dataclasses.replace(ctx, c=_Scaled(ctx.c, "chamber_exergy", "X", factor=1 + 1e-9))
    assert not ob.exergy_path_quadrature(bad).passed


def test_rate_check_catches_a_wrong_port_effort(ctx):
    bad = dataclasses.replace(ctx, c=_Scaled(ctx.c, "chamber_port_effort", "Phi", factor=1 + 1e-5))
    assert not ob.single_chamber_rate_on_c(bad).passed


def test_nonnegativity_check_catches_a_negative_storage(ctx):
    bad = dataclasses.replace(ctx, c=_Scaled(ctx.c, "chamber_energy", "W", offset=-1e-12))
    assert not ob.storage_nonnegative(bad).passed


def test_symbolic_check_catches_a_wrong_effort(monkeypatch):
    from derive import energy

    monkeypatch.setattr(energy, "chamber_effort", lambda P, process, gas: gas.Cp * (P / gas.Po - 1) * gas.To)
    ok, detail = ob.symbolic_single_chamber.__wrapped__("adiabatic")
    assert not ok and "effort" in detail


def test_the_isothermal_storage_overcounts_a_fast_compression():
    """docs/theory.md "The isothermal design and real air" [R]: along a closed isentropic process
    (``P V^gamma``, ``T V^(gamma-1)`` constant) the air's exergy ``X(P, T, V)`` changes by exactly the
    piston's work ``-(P - Po) V'``, and the isothermal design's ``W_act(P, V)`` by
    ``(gamma - 1) P ln(P/Po) (-V')`` more (an expansion refunds it). Checked to 40 digits at
    compressions and expansions, with the energy module's own functions."""
    from derive.energy import chamber_exergy, chamber_work
    from derive.gas import Gas

    gas = Gas(sp.Rational(28705, 100), sp.Rational(7, 5), sp.Integer(101325), sp.Rational(29315, 100))
    t = sp.Symbol("t", real=True)
    V = sp.Function("V", positive=True)(t)
    P0, V0, T0 = sp.Integer(400000), sp.Rational(1, 10000), sp.Rational(29315, 100)
    P = P0 * (V0 / V) ** gas.gamma
    T = T0 * (V0 / V) ** (gas.gamma - 1)
    Vd = sp.Derivative(V, t)
    work = -(P - gas.Po) * Vd
    iso_excess = sp.diff(chamber_work(P, V, "isothermal", gas), t) - work
    exergy_excess = sp.diff(chamber_exergy(P, T, V, gas), t) - work
    claim = -(gas.gamma - 1) * P * sp.log(P / gas.Po) * Vd
    for v, vd in [(sp.Rational(5, 100000), sp.Rational(-1, 10)), (sp.Rational(3, 100000), -1),
                  (sp.Rational(8, 100000), sp.Rational(1, 50)), (sp.Rational(12, 100000), sp.Rational(1, 5))]:
        at = {Vd: vd}
        e_iso = sp.N(iso_excess.subs(at).subs(V, v), 50)
        e_claim = sp.N(claim.subs(at).subs(V, v), 50)
        e_x = sp.N(exergy_excess.subs(at).subs(V, v), 50)
        assert abs(e_iso - e_claim) <= sp.Float("1e-40") * abs(e_claim), (v, vd, e_iso, e_claim)
        assert abs(e_x) <= sp.Float("1e-40") * abs(e_claim), (v, vd, e_x)
        assert (e_iso > 0) == (vd < 0)  # a debt on compression (P > Po here), a refund on expansion
