"""Valve flow law [THEORY §2, §10, §11.1], evaluated on the generated C."""
import math

import numpy as np
import pytest
import sympy as sp

from derive import valve
from derive.gas import Gas


def test_critical_ratio_and_coefficients_match_theory_table():
    g = sp.Rational(7, 5)
    assert float(valve.critical_ratio(g)) == pytest.approx(0.5282818, abs=1e-7)
    assert float(valve.choked_coefficient(g)) == pytest.approx(0.68473, abs=1e-5)
    assert float(valve.subsonic_coefficient(g)) == pytest.approx(2.64575, abs=1e-5)


def test_choked_flow_vector_of_section_10(compiled):
    out = compiled.valve_flow(Pu=6e5, Pd=1e5, Tu=293.15, u=1e-6)
    assert out["mdot"] == pytest.approx(1.41628e-3, abs=0.5e-8)  # the table gives 6 digits


def test_isentropic_shape_is_continuous_at_the_critical_ratio():
    g = sp.Rational(7, 5)
    pcr = valve.critical_ratio(g)
    subsonic_at_pcr = valve.isentropic_shape(pcr, g)
    assert sp.simplify(subsonic_at_pcr - valve.choked_coefficient(g)) == 0


def test_flow_is_continuous_at_pcr_in_the_c(compiled):
    Pu = 5e5
    pcr = float(valve.critical_ratio(sp.Rational(7, 5)))
    lo = compiled.valve_flow(Pu=Pu, Pd=Pu * pcr * (1 - 1e-12), Tu=300.0, u=1e-6)["mdot"]
    hi = compiled.valve_flow(Pu=Pu, Pd=Pu * pcr * (1 + 1e-12), Tu=300.0, u=1e-6)["mdot"]
    assert abs(hi - lo) <= 1e-10 * abs(lo)


def test_flow_is_monotone_decreasing_in_downstream_pressure(compiled, model):
    Pd = np.linspace(0.2e5, 8e5, 4001)
    m = compiled.valve_flow.evaluate_many(Pu=5e5, Pd=Pd, Tu=293.15, u=2e-6)["mdot"]
    assert np.all(np.diff(m) <= 0)
    assert m[0] > 0 > m[-1]


def test_reverse_flow_is_antisymmetric(compiled):
    a = compiled.valve_flow(Pu=4e5, Pd=2e5, Tu=310.0, u=1e-6)["mdot"]
    b = compiled.valve_flow(Pu=2e5, Pd=4e5, Tu=310.0, u=1e-6)["mdot"]
    assert b == pytest.approx(-a, rel=1e-15)


def test_laminar_segment_matches_in_value_and_makes_flow_c1_at_equal_pressures(model):
    """[R] The laminar region: value matched at r_lam; slope at Pd = Pu equal from both sides."""
    gas = Gas.from_model(model)
    r_lam = sp.Rational(repr(model["valve"]["laminar_ratio"]))
    Pu, Pd, T = sp.symbols("P_u P_d T", positive=True)
    flux = valve.mass_flux(Pu, Pd, T, gas, r_lam)
    at = {Pu: sp.Integer(300000), T: sp.Rational(29315, 100)}
    # value match at r_lam: the subsonic and laminar branches agree there
    sub = valve.isentropic_shape(r_lam, gas.gamma)
    lam = valve.flow_shape((1 - r_lam) * (1 - sp.Rational(1, 10**30)), gas.gamma, r_lam)
    assert abs(float(sub - lam)) < 1e-25
    # slope in Pd on either side of Pd = Pu
    eps = sp.Rational(1, 10**6)
    d = sp.diff(flux.subs(at), Pd)
    slope_fwd = d.subs(Pd, 300000 * (1 - eps))
    slope_rev = d.subs(Pd, 300000 * (1 + eps))
    assert math.isfinite(float(slope_fwd))
    assert float(slope_rev) == pytest.approx(float(slope_fwd), rel=1e-5)


def test_five_three_valve_branches(compiled, model):
    Ps, Po = model["supply"]["Ps"], model["ambient"]["Po"]
    P1, P2, T1, T2, u = 3e5, 2.5e5, 300.0, 290.0, 2e-6
    out = compiled.valve_flows(P1=P1, P2=P2, T1=T1, T2=T2, u=u)
    assert out["mdot1"] == pytest.approx(compiled.valve_flow(Pu=Ps, Pd=P1, Tu=T1, u=u)["mdot"], rel=1e-14)
    assert out["mdot2"] == pytest.approx(-compiled.valve_flow(Pu=P2, Pd=Po, Tu=T2, u=u)["mdot"], rel=1e-14)
    out = compiled.valve_flows(P1=P1, P2=P2, T1=T1, T2=T2, u=-u)
    assert out["mdot1"] == pytest.approx(-compiled.valve_flow(Pu=P1, Pd=Po, Tu=T1, u=u)["mdot"], rel=1e-14)
    assert out["mdot2"] == pytest.approx(compiled.valve_flow(Pu=Ps, Pd=P2, Tu=T2, u=u)["mdot"], rel=1e-14)
    closed = compiled.valve_flows(P1=P1, P2=P2, T1=T1, T2=T2, u=0.0)
    assert closed == {"mdot1": 0.0, "mdot2": 0.0}


def test_emitted_subsonic_form_equals_the_textbook_law():
    """The log1p/expm1 form (one fewer transcendental) is the same function as THEORY §2's."""
    g = sp.Rational(7, 5)
    for d in ("0.0001", "0.005", "0.1", "0.3", "0.47"):
        dd = sp.Float(d, 50)
        a = sp.N(valve.isentropic_shape_of_drop(dd, g), 40)
        b = sp.N(valve.isentropic_shape(1 - dd, g), 40)
        assert abs(a - b) < 1e-35 * abs(b)


@pytest.mark.parametrize("gamma, fit_ratio", [(sp.Rational(7, 5), sp.Rational(995, 1000)),
                                              (sp.Rational(5, 3), sp.Rational(99, 100)),
                                              (sp.Rational(7, 5), valve.PLANT_FIT_RATIO)],
                         ids=["air", "helium", "air, the plant's fit down to d = 0"])
def test_fitted_subsonic_polynomial_is_the_law_to_rounding(gamma, fit_ratio):
    """[R] valve.fitted_flow_shape, the controller's design valve (fitted to its laminar ratio) and the
    truth plant's (fitted down to d = 0, any laminar ratio): its subsonic branch, the polynomial of
    valve.subsonic_polynomial evaluated in double as the C does, is the law within
    SUBSONIC_FIT_TOLERANCE relative at 3000 drops the fit never saw (40-digit reference), meets the
    choked and laminar branches at the ends to rounding, and calls no libm; with a symbolic laminar
    ratio (the plant's parameter) the laminar end's value comes from the polynomial too."""
    import mpmath
    from sympy.codegen.cfunctions import expm1, log1p

    centre, inv_h, a = valve.subsonic_polynomial(gamma, fit_ratio)
    lo, hi = float(1 - fit_ratio), float(1 - valve.critical_ratio(gamma))
    rng = np.random.default_rng(7)
    drops = np.concatenate([[max(lo, 1e-12), hi], rng.uniform(lo, hi, 3000)])
    with mpmath.workdps(40):
        def law(d):
            return float(valve.isentropic_shape(1 - sp.Float(d, 60), gamma).evalf(40))

        worst = max(abs(math.sqrt(d) * valve.split_horner(a, (d - centre) * inv_h) - law(d)) / law(d)
                    for d in drops)
    assert worst <= valve.SUBSONIC_FIT_TOLERANCE
    assert math.sqrt(hi) * valve.split_horner(a, (hi - centre) * inv_h) == pytest.approx(
        float(valve.choked_coefficient(gamma)), rel=5e-16)
    d, r = sp.Symbol("d", positive=True), sp.Symbol("r_lam", positive=True)
    for r_lam in {fit_ratio, sp.Rational(95, 100)} - {sp.Integer(1)}:
        fitted = valve.fitted_flow_shape(d, gamma, r_lam, fit_ratio)
        symbolic = valve.fitted_flow_shape(d, gamma, r, fit_ratio).subs(r, r_lam)
        assert not (fitted.atoms(log1p, expm1, sp.log, sp.exp) or symbolic.atoms(log1p, expm1, sp.log, sp.exp))
        for value in (0.001, float(1 - r_lam), 0.2, hi, 0.8):  # the same branches as the closed form
            if value < lo:
                continue
            want = float(valve.flow_shape(d, gamma, r_lam).subs(d, value))
            assert float(fitted.subs(d, value)) == pytest.approx(want, rel=5e-16)
            assert float(symbolic.subs(d, value)) == pytest.approx(want, rel=5e-16)


def test_three_two_valve_meters_one_chamber_from_the_given_supply():
    """The 3/2 valve (THEORY §2, §9): ``u > 0`` supply -> chamber with the supply pressure an input,
    ``u < 0`` chamber -> ambient, closed at 0; the same law as valve_flow on the selected path."""
    from runtime import load

    c = load("hpa_im_iso", "double")
    Po = 101325.0
    rng = np.random.default_rng(7)
    for _ in range(200):
        P, T, Ps, u = rng.uniform(0.9e5, 7e5), rng.uniform(260, 340), rng.uniform(1.5e5, 8e5), rng.uniform(1e-8, 5e-6)
        fill = c.valve_flow_32(P=P, T=T, u=u, Ps=Ps)["mdot"]
        assert fill == pytest.approx(c.valve_flow(Pu=Ps, Pd=P, Tu=T, u=u)["mdot"], rel=1e-14)
        assert np.sign(fill) == np.sign(Ps - P)  # reverses when the chamber is above the supply
        vent = c.valve_flow_32(P=P, T=T, u=-u, Ps=Ps)["mdot"]
        assert vent == pytest.approx(-c.valve_flow(Pu=P, Pd=Po, Tu=T, u=u)["mdot"], rel=1e-14)
        assert c.valve_flow_32(P=P, T=T, u=0.0, Ps=Ps)["mdot"] == 0.0
    # the supply pressure is an input, not the model's constant
    a = c.valve_flow_32(P=3e5, T=293.15, u=1e-6, Ps=6e5)["mdot"]
    b = c.valve_flow_32(P=3e5, T=293.15, u=1e-6, Ps=4e5)["mdot"]
    assert a > b > 0


def test_three_two_valve_is_finite_on_degenerate_inputs():
    from runtime import load

    c = load("hpa_im_iso", "double")
    for P in (1e3, 101325.0, 6e5, 1e7):
        for Ps in (1e3, 101325.0, P, 1e7):
            for u in (-5e-6, -1e-300, 0.0, 1e-300, 5e-6):
                assert math.isfinite(c.valve_flow_32(P=P, T=293.15, u=u, Ps=Ps)["mdot"])
