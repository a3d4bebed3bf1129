"""The true valve and sensors of the truth plant differ from the controller's as a real rig's do
(derive/plant.py ``valve_edges``, ``valve_flux``, the sensor states; issue 15 item 1).

Each mismatch key has its documented effect on the chamber flows or the sensor outputs; the ISO
6358-1 law equals the standard's formula, written out here independently, and the datasheet
conversion meets it; everything is NaN-free over the envelope; the defaults are today's plant bit
for bit; and the amplifier keeps its certificate with the mismatch drawn at random.
"""
import json
import math
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT
from derive import plant, valve
from derive.modelfile import ModelError, load_model, to_toml
from runtime.scenarios import random_scenario
from runtime.simulate import simulate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from golden import GOLDEN_DIR, evaluate  # noqa: E402

STATE = {n: k for k, n in enumerate(plant.STATE)}
OUT = {n: k for k, n in enumerate(plant.OUTPUTS)}

# the standard reference atmosphere of ISO 8778 (ANR), as ISO 6358-1 uses it
RHO0, T0 = 1.185, 293.15


def _params(model, **changes):
    values = {q.name: q.default for q in plant.parameters(model)}
    unknown = set(changes) - set(values)
    assert not unknown, unknown
    values.update(changes)
    return np.array([values[q.name] for q in plant.parameters(model)])


def _state(model, x, P1, P2, T1, T2, u_valve=0.0):
    rig = plant.Rig.from_model(model)
    V1, V2 = rig.A1 * (rig.L1o + x), rig.A2 * (rig.L2o - x)
    s = np.zeros(len(plant.STATE))
    s[[STATE[n] for n in ("x", "m1", "T1", "m2", "T2", "u_valve")]] = [
        x, P1 * V1 / (rig.R * T1), T1, P2 * V2 / (rig.R * T2), T2, u_valve]
    s[STATE["P1_sensor"]], s[STATE["P2_sensor"]] = P1, P2
    return s


@pytest.fixture(scope="module")
def rhs_of():
    cache = {}

    def get(model):
        if model.name not in cache or cache[model.name][0] is not model:
            cache[model.name] = (model, plant.rhs_function(model))
        return cache[model.name][1]
    return get


def _flows(model, rhs, P1, P2, u, T1=300.0, T2=290.0, x=None, **changes):
    """``(mdot1, mdot2)`` into the chambers at a valve opening ``u`` (the spool state; lag on)."""
    rig = plant.Rig.from_model(model)
    x = rig.stroke / 2 if x is None else x
    p = _params(model, tau_valve=3e-3, **changes)
    rate = np.array(rhs(_state(model, x, P1, P2, T1, T2, u), u, [x, 0.0], p)[0]).ravel()
    return rate[STATE["m1"]], rate[STATE["m2"]]


PRESSURES = [(2e5, 3e5), (4.5e5, 1.6e5), (1.2e5, 5.5e5), (5.9e5, 1.02e5)]


# ---------------------------------------------------------------------------------------------
# defaults: today's plant

@pytest.mark.parametrize("golden_model", sorted(p.stem for p in GOLDEN_DIR.glob("*.json")))
def test_defaults_reproduce_the_golden_plant_bit_for_bit(golden_model):
    """plant_step and plant_init at the committed golden points (taken before the mismatch was
    added; the new elements take their defaults) give exactly the committed numbers. Their outputs
    were re-recorded once since, at the same points, when the plant's valve took the fitted
    subsonic polynomial (derive/valve.py; at most 4.7e-16 relative, 8 of the numbers moved by an ulp)."""
    from runtime import load

    golden = json.loads((GOLDEN_DIR / f"{golden_model}.json").read_text())
    compiled = load(golden_model, "double")
    compared = 0
    for name in ("plant_step", "plant_init"):
        ref = golden["functions"][name]
        for want, got in zip(ref["outputs"], evaluate(compiled[name], ref["inputs"])):
            for key, value in want.items():
                assert got[key] == value, (name, key, got[key], value)
                compared += 1
    assert compared > 400


def test_defaults_are_the_controllers_valve(model, rhs_of):
    """With every mismatch key at its default the flows are the model's ``valve_flow`` on one open
    path per chamber, exactly (the closed edges and the leaks add exactly 0)."""
    from runtime import load

    rhs, rig = rhs_of(model), plant.Rig.from_model(model)
    flow = load(model.name, "double").valve_flow
    for P1, P2 in PRESSURES:
        for sign in (1.0, -1.0):
            u = 0.7 * sign * rig.u_max
            p = {"r_lam": model["valve"]["laminar_ratio"]}
            m1, m2 = _flows(model, rhs, P1, P2, u, T1=rig.Ts, T2=rig.Ts, **p)
            src1, src2 = ((rig.Ps, rig.Ts), (rig.Po, rig.To)) if sign > 0 else ((rig.Po, rig.To), (rig.Ps, rig.Ts))
            want1 = flow(Pu=src1[0], Pd=P1, Tu=src1[1] if src1[0] >= P1 else rig.Ts, u=abs(u))["mdot"]
            want2 = flow(Pu=src2[0], Pd=P2, Tu=src2[1] if src2[0] >= P2 else rig.Ts, u=abs(u))["mdot"]
            assert m1 == pytest.approx(want1, rel=1e-14) and m2 == pytest.approx(want2, rel=1e-14)


# ---------------------------------------------------------------------------------------------
# each key's effect on the flows

def test_area_error_scales_every_flow(model, rhs_of):
    rhs, rig = rhs_of(model), plant.Rig.from_model(model)
    for e in (0.25, -0.25):
        for P1, P2 in PRESSURES:
            for u in (0.6 * rig.u_max, -0.3 * rig.u_max):
                base = _flows(model, rhs, P1, P2, u)
                got = _flows(model, rhs, P1, P2, u, dA_valve=e)
                assert got == pytest.approx(tuple((1 + e) * f for f in base), rel=1e-14)


def test_asymmetry_scales_the_two_directions_oppositely(model, rhs_of):
    rhs, rig = rhs_of(model), plant.Rig.from_model(model)
    a = 0.2
    for P1, P2 in PRESSURES:
        for u, factor in ((0.5 * rig.u_max, 1 + a), (-0.5 * rig.u_max, 1 - a)):
            base = _flows(model, rhs, P1, P2, u)
            got = _flows(model, rhs, P1, P2, u, asym_valve=a)
            assert got == pytest.approx(tuple(factor * f for f in base), rel=1e-14)


def test_nonlinear_map_keeps_the_full_area_and_bends_the_partial_ones(model, rhs_of):
    rhs, rig = rhs_of(model), plant.Rig.from_model(model)
    for c in (0.5, -0.5):
        for s in (0.1, 0.4, 0.8, 1.0):
            for sign in (1, -1):
                u = sign * s * rig.u_max
                base = _flows(model, rhs, 3e5, 2e5, u)
                got = _flows(model, rhs, 3e5, 2e5, u, curv_valve=c)
                assert got == pytest.approx(tuple((1 + c * (s - 1)) * f for f in base), rel=1e-13)
    # monotone in the opening over the key's range
    openings = np.linspace(0.0, rig.u_max, 41)
    for c in (-0.9, 0.9):
        inflow = [_flows(model, rhs, 3e5, 3e5, u, curv_valve=c)[0] for u in openings]
        assert np.all(np.diff(inflow) > 0)


def test_overlap_is_a_dead_band_and_the_full_command_still_opens_fully(model, rhs_of):
    rhs, rig = rhs_of(model), plant.Rig.from_model(model)
    lap = 0.15
    for u in np.linspace(-lap, lap, 13) * rig.u_max:
        assert _flows(model, rhs, 3e5, 2e5, u, lap_valve=lap) == (0.0, 0.0)
    for P1, P2 in PRESSURES:
        for s in (0.3, 0.7, 1.0):
            for sign in (1, -1):
                u = sign * s * rig.u_max
                # the edges open by (|u| - lap u_max)/(1 - lap): the flow of that opening without lap
                equivalent = sign * (s - lap) / (1 - lap) * rig.u_max
                got = _flows(model, rhs, P1, P2, u, lap_valve=lap)
                assert got == pytest.approx(_flows(model, rhs, P1, P2, equivalent), rel=1e-13)
    assert _flows(model, rhs, 3e5, 2e5, rig.u_max, lap_valve=lap) == pytest.approx(
        _flows(model, rhs, 3e5, 2e5, rig.u_max), rel=1e-14)


def test_underlap_opens_all_four_edges_at_centre(model, rhs_of):
    """At ``u = 0`` each chamber is fed from the supply and vented to ambient through
    ``|l| u_max/(1 + |l|)`` each: a chamber between the two settles in between."""
    from runtime import load

    rhs, rig = rhs_of(model), plant.Rig.from_model(model)
    flow = load(model.name, "double").valve_flow
    lap = -0.1
    area = 0.1 * rig.u_max / 1.1
    T = rig.Ts
    for P in (1.5e5, 3e5, 5e5):
        m1, m2 = _flows(model, rhs, P, P, 0.0, T1=T, T2=T, lap_valve=lap, r_lam=model["valve"]["laminar_ratio"])
        want = (flow(Pu=rig.Ps, Pd=P, Tu=T, u=area)["mdot"] + flow(Pu=rig.Po, Pd=P, Tu=T, u=area)["mdot"])
        assert m1 == pytest.approx(want, rel=1e-13) and m2 == pytest.approx(want, rel=1e-13)
    # the supply and vent flows balance between ambient and supply
    assert _flows(model, rhs, 1.5e5, 1.5e5, 0.0, lap_valve=lap)[0] > 0
    assert _flows(model, rhs, 5.5e5, 5.5e5, 0.0, lap_valve=lap)[0] < 0
    assert _flows(model, rhs, 3e5, 2e5, 0.0) == (0.0, 0.0)  # no underlap: closed


def test_leakage_moves_mass_at_zero_command_with_the_right_sign(model, rhs_of):
    from runtime import load

    rhs, rig = rhs_of(model), plant.Rig.from_model(model)
    flow = load(model.name, "double").valve_flow
    r_lam = model["valve"]["laminar_ratio"]
    A = 0.02 * rig.u_max
    # across the piston: from the higher to the lower chamber, mass conserved exactly
    for P1, P2, T1, T2 in ((4e5, 2e5, 300.0, 280.0), (1.5e5, 5e5, 300.0, 280.0)):
        m1, m2 = _flows(model, rhs, P1, P2, 0.0, T1=T1, T2=T2, A_leak_12=A, r_lam=r_lam)
        assert m1 + m2 == 0.0
        T_up = T2 if P2 >= P1 else T1
        assert m1 == pytest.approx(flow(Pu=P2, Pd=P1, Tu=T_up, u=A)["mdot"], rel=1e-13)
        assert np.sign(m1) == np.sign(P2 - P1)
    # to ambient: a chamber above ambient loses mass, one below gains it; the other chamber is untouched
    for key, chamber in (("A_leak_1", 0), ("A_leak_2", 1)):
        for P, sign in ((4e5, -1), (0.8e5, 1)):
            m = _flows(model, rhs, P, P, 0.0, **{key: A})
            assert np.sign(m[chamber]) == sign and m[1 - chamber] == 0.0


def test_leakage_keeps_the_first_law(model, rhs_of):
    """Leaks carry enthalpy: the plant's accumulators still close the energy balance exactly."""
    rhs, rig = rhs_of(model), plant.Rig.from_model(model)
    A = 0.05 * rig.u_max
    p = _params(model, tau_valve=3e-3, A_leak_12=A, A_leak_1=A, A_leak_2=A, lap_valve=-0.1, b_valve=0.3,
                h_wall=0.0, F_coulomb=0.0, b_visc=0.0, k_h=0.0, b_h=0.0)
    s = _state(model, 0.5 * rig.stroke, 4e5, 1.5e5, 310.0, 280.0, 0.2 * rig.u_max)
    s[STATE["xdot"]] = 0.3
    rate = np.array(rhs(s, 0.2 * rig.u_max, [0.0, 0.0], p)[0]).ravel()
    m1, T1, m2, T2, v = (s[STATE[n]] for n in ("m1", "T1", "m2", "T2", "xdot"))
    lhs = (rig.M * v * rate[STATE["xdot"]] - rig.M * rig.g_x * v
           + rig.Cv * (T1 * rate[STATE["m1"]] + m1 * rate[STATE["T1"]] + T2 * rate[STATE["m2"]] + m2 * rate[STATE["T2"]]))
    rhs_side = rate[STATE["H_in"]] + rate[STATE["W_stop"]] - rig.Po * rig.Ap * v
    assert lhs == pytest.approx(rhs_side, rel=1e-12, abs=1e-9)


# ---------------------------------------------------------------------------------------------
# the ISO 6358-1 law and the datasheet conversion

def _iso_standard(C, p1, p2, T1, b, m):
    """ISO 6358-1:2013: ``qm = C rho0 p1 sqrt(T0/T1)`` (``p2/p1 <= b``), times
    ``[1 - ((p2/p1 - b)/(1 - b))^2]^m`` above, for ``p2 <= p1``; written out independently."""
    r = p2 / p1
    choked = C * RHO0 * p1 * math.sqrt(T0 / T1)
    return choked if r <= b else choked * (1 - ((r - b) / (1 - b)) ** 2) ** m


def _conductance(model, S):
    """The sonic conductance whose equivalent area is ``S`` (the inverse of valve.equivalent_area)."""
    g = model["gas"]
    gamma = g["gamma"]
    c1 = math.sqrt(gamma * (2 / (gamma + 1)) ** ((gamma + 1) / (gamma - 1)))
    return S * c1 / (RHO0 * math.sqrt(g["R"] * T0))


def test_equivalent_area_equals_the_choked_flow_of_the_standard(model):
    g = model["gas"]
    C = 1.7e-8  # 1.7 dm^3/(s bar)
    S = valve.equivalent_area(C, g["R"], g["gamma"])
    assert _conductance(model, S) == pytest.approx(C, rel=1e-15)
    gamma = g["gamma"]
    c1 = math.sqrt(gamma * (2 / (gamma + 1)) ** ((gamma + 1) / (gamma - 1)))
    for p1, T1 in ((2e5, 250.0), (6e5, 293.15), (9e5, 400.0)):
        assert S * c1 * p1 / math.sqrt(g["R"] * T1) == pytest.approx(_iso_standard(C, p1, 0.1 * p1, T1, 0.3, 0.5),
                                                                     rel=1e-14)
    # the catalogue rule "S [mm^2] = 5 C [dm^3/(s bar)]" for air
    assert valve.equivalent_area(1e-8, 287.05, 1.4) * 1e6 == pytest.approx(5.0, rel=0.01)


@pytest.mark.parametrize("b, m", [(0.3, 0.5), (0.15, 0.62), (0.5, 0.4), (0.0, 0.5), (0.8, 0.3)])
def test_iso_law_in_the_plant_equals_the_standards_formula(model, rhs_of, b, m):
    """The plant's flow through an edge of area ``S`` with ``b_valve = b``, ``m_valve = m`` equals
    ISO 6358-1's formula with ``C`` of that area, choked and subsonic (below the laminar end), in
    both directions; continuous at ``r = b`` and at ``r_lam``."""
    rhs, rig = rhs_of(model), plant.Rig.from_model(model)
    r_lam = 0.999
    u = 0.8 * rig.u_max
    C = _conductance(model, u)
    T = 300.0
    opts = dict(b_valve=b, m_valve=m, r_lam=r_lam, T1=T, T2=T)
    Ps = rig.Ps
    for r in (0.05, 0.2, b * 0.999, b * 1.001 + 1e-4, 0.6, 0.85, 0.95, 0.998):
        if r <= 0 or r >= r_lam:
            continue
        # supply -> chamber 1 (inflow), chamber 2 -> ambient (outflow) at the same ratio
        P1 = r * Ps
        P2 = rig.Po / r
        m1, m2 = _flows(model, rhs, P1, P2, u, **opts)
        assert m1 == pytest.approx(_iso_standard(C, Ps, P1, rig.Ts, b, m), rel=1e-12), r  # at the supply's Ts
        assert -m2 == pytest.approx(_iso_standard(C, P2, rig.Po, T, b, m), rel=1e-12), r
    # continuity at r = b and at the laminar end, both directions
    for r0 in (b, r_lam):
        if r0 <= 0:
            continue
        lo = _flows(model, rhs, r0 * (1 - 1e-12) * Ps, 3e5, u, **opts)[0]
        hi = _flows(model, rhs, r0 * (1 + 1e-12) * Ps, 3e5, u, **opts)[0]
        assert lo == pytest.approx(hi, rel=1e-8)  # the slope alone moves it by ~1e-9 there
    # reversal: a chamber above the supply pushes back with the same law
    m1 = _flows(model, rhs, Ps / 0.6, 3e5, u, **opts)[0]
    assert -m1 == pytest.approx(_iso_standard(C, Ps / 0.6, Ps, T, b, m), rel=1e-12)
    # the laminar end is linear in the drop and vanishes at equal pressures
    assert _flows(model, rhs, Ps, 3e5, u, **opts)[0] == 0.0


def test_nominal_flow_conversion_meets_the_standard_at_its_test_point():
    for b, m in ((0.3, 0.5), (0.2, 0.6)):
        qn = 700.0 / 60000  # 700 l/min
        C = valve.conductance_of_nominal_flow(qn, b, m)
        p1, p2 = valve.NOMINAL_FLOW_PRESSURES
        assert _iso_standard(C, p1, p2, T0, b, m) / RHO0 == pytest.approx(qn, rel=1e-14)
    # a 700 l/min valve with b = 0.3 has C = 2.75 dm^3/(s bar), S = 13.8 mm^2
    C = valve.conductance_of_nominal_flow(700.0 / 60000, 0.3, 0.5)
    assert C * 1e8 == pytest.approx(2.754, rel=1e-3)


def _write_model(tmp_path, base, **valve_keys):
    raw = tomllib.loads((ROOT / "models" / f"{base}.toml").read_text())
    (name, actuator), = raw["actuators"].items()
    v = actuator["valve"]
    for k, value in valve_keys.items():
        if value is None:
            v.pop(k, None)
        else:
            v[k] = value
    path = tmp_path / f"{base}.toml"
    path.write_text(to_toml(raw))
    return path


def test_a_datasheet_valve_gives_the_controllers_area_and_the_plants_law(tmp_path, rhs_of):
    C, b, m = 1.2e-8, 0.32, 0.55
    model = load_model(_write_model(tmp_path, "hpa_iso", u_max=None, sonic_conductance=C, critical_ratio=b,
                                    subsonic_index=m), note=None)
    S = valve.equivalent_area(C, model["gas"]["R"], model["gas"]["gamma"])
    assert model["valve"]["u_max"] == S
    defaults = {q.name: q.default for q in plant.parameters(model)}
    assert (defaults["b_valve"], defaults["m_valve"]) == (b, m)
    assert plant.Rig.from_model(model).area_scale == 1.0
    # full opening, default plant: the standard's flow with the datasheet's C, b, m
    rhs = rhs_of(model)
    Ps, T = model["supply"]["Ps"], 293.15
    for P1 in (1.5e5, 4.0e5, 5.5e5):
        m1, _ = _flows(model, rhs, P1, 3e5, S, T1=T, T2=T)
        assert m1 == pytest.approx(_iso_standard(C, Ps, P1, T, b, m), rel=1e-12)
    # a nominal flow alone: b of the isentropic nozzle, m = 1/2
    qn = 400.0 / 60000
    model = load_model(_write_model(tmp_path, "hpa_iso", u_max=None, nominal_flow=qn), note=None)
    gamma = model["gas"]["gamma"]
    pcr = (2 / (gamma + 1)) ** (gamma / (gamma - 1))
    C = valve.conductance_of_nominal_flow(qn, pcr, 0.5)
    assert model["valve"]["u_max"] == pytest.approx(valve.equivalent_area(C, model["gas"]["R"], gamma), rel=1e-15)
    assert {q.name: q.default for q in plant.parameters(model)}["b_valve"] == pytest.approx(pcr)
    # u_max given as well: the controller's; the plant's full area is still S (an area error S/u_max)
    model = load_model(_write_model(tmp_path, "hpa_iso", u_max=4e-6, sonic_conductance=1e-8), note=None)
    assert model["valve"]["u_max"] == 4e-6
    assert plant.Rig.from_model(model).area_scale == pytest.approx(valve.equivalent_area(1e-8, 287.05, 1.4) / 4e-6)


@pytest.mark.parametrize("keys, message", [
    ({"u_max": None, "critical_ratio": 0.3}, "only with sonic_conductance or nominal_flow"),
    ({"sonic_conductance": 1e-8, "nominal_flow": 1e-2}, "not both"),
    ({"u_max": None}, "u_max is missing"),
    ({"u_max": None, "sonic_conductance": -1e-8}, "sonic_conductance"),
    ({"u_max": None, "sonic_conductance": 1e-8, "critical_ratio": 0.95}, "critical_ratio"),
])
def test_bad_datasheet_keys_are_named(tmp_path, keys, message):
    with pytest.raises(ModelError, match=message):
        load_model(_write_model(tmp_path, "hpa_iso", **keys), note=None)


# ---------------------------------------------------------------------------------------------
# sensors

@pytest.mark.parametrize("sensor, truth, key", [("P1_sensor", "P1", "f_pressure"), ("P2_sensor", "P2", "f_pressure"),
                                                ("Fh_sensor", "Fh", "f_force")])
def test_sensor_is_first_order_with_its_bandwidth(model, compiled, sensor, truth, key):
    """Valve closed, the load held: the truth is constant and a sensor started off it decays with
    ``tau = 1/(2 pi f)``; ``f = 0`` and a time constant below one sub-step read the truth."""
    rig = plant.Rig.from_model(model)
    f = 150.0
    tau = 1 / (2 * math.pi * f)
    held = dict(dM=1e9, k_h=400.0, b_h=10.0, k_stop=1e6)
    env = [0.6 * rig.stroke, -(rig.M + 1e9) * rig.g_x]  # an external force carries the weight
    p = _params(model, **held, **{key: f})
    s0 = compiled.plant_init(x=0.5 * rig.stroke, xdot=0.0, P2=3e5, T=293.15, env=env, params=p)["state"]
    y_true = compiled.plant_step(state=s0, u_cmd=0.0, env=env, params=_params(model, **held, dt=0.0))["y"]
    true_value = y_true[OUT[truth]]
    offset = 0.1 * abs(true_value) + 1.0
    s = np.array(s0)
    s[STATE[sensor]] = true_value + offset
    dt = 1e-3
    for k in range(1, 9):
        out = compiled.plant_step(state=s, u_cmd=0.0, env=env, params=_params(model, **held, **{key: f}, dt=dt))
        s = out["next_state"]
        y = out["y"]
        assert y[OUT[truth + "_true"]] == pytest.approx(true_value, rel=1e-9)
        # RK4's own error on the exponential: (h/tau)^5/120 = 2e-9 per 50 us sub-step
        assert y[OUT[truth]] - true_value == pytest.approx(offset * math.exp(-k * dt / tau), rel=1e-6)
    for ideal in (0.0, 1.1 / (2 * math.pi * dt / plant.N_SUBSTEPS)):
        s = np.array(s0)
        s[STATE[sensor]] = true_value + offset
        y = compiled.plant_step(state=s, u_cmd=0.0, env=env, params=_params(model, **held, **{key: ideal}, dt=dt))["y"]
        assert y[OUT[truth]] == y[OUT[truth + "_true"]]


def test_the_loop_measures_the_sensors_not_the_truth(model_name):
    """In a closed loop with slow pressure and force sensors and no noise the controller's
    measurements are the plant outputs ``P1, P2, Fh`` (the sensor states), which lag the truth."""
    sc = random_scenario(np.random.default_rng(11), model_name, "free", duration=1.0,
                         plant={"pressure_sensor_bandwidth": 40.0, "force_sensor_bandwidth": 20.0,
                                "pressure_noise": 0.0, "force_noise": 0.0, "velocity_noise": 0.0,
                                "position_quantum": 0.0})
    result = simulate(sc, progress=False)
    log = result.log
    assert result.metrics["nan_count"] == 0
    for name in ("P1", "P2", "Fh"):
        assert np.array_equal(log[f"meas_{name}"], log[name])
        lag = np.sqrt(np.mean((log[name] - log[f"{name}_true"]) ** 2))
        assert lag > 1e-3 * np.sqrt(np.mean(log[f"{name}_true"] ** 2)), name


# ---------------------------------------------------------------------------------------------
# NaN-free everywhere

def test_no_nan_over_the_envelope_and_the_key_ranges(model, compiled, rhs_of):
    """Random states, commands and parameters of the envelope, with the mismatch parameters also
    at the ends of their scenario key ranges (and beyond, where the plant clamps): finite rates
    and outputs from the CasADi right-hand side and from the C plant_step."""
    rhs = rhs_of(model)
    env_ranges = plant.operating_envelope(model)
    keys = {k["target"]: k for k in plant.describe(model)["plant_keys"]}
    extremes = {n: (keys[n]["low"], keys[n]["high"]) for n in
                ("dA_valve", "asym_valve", "curv_valve", "lap_valve", "b_valve", "m_valve", "A_leak_12", "A_leak_1",
                 "A_leak_2", "f_pressure", "f_force")}
    extremes["lap_valve"] = (-3.0, 1.0)  # beyond the key's range: clamped, still finite
    extremes["b_valve"] = (-1.0, 2.0)
    names = [q.name for q in plant.parameters(model)]
    rng = np.random.default_rng(17)
    rig = plant.Rig.from_model(model)
    for k in range(400):
        s = np.array([rng.uniform(*env_ranges["state"][n]) for n in plant.STATE])
        s[STATE["x"]] = rng.uniform(-0.002, rig.stroke + 0.002)  # stops engaged sometimes
        p = {n: rng.uniform(*env_ranges["params"][n]) for n in names}
        if k % 2:
            for n, (lo, hi) in extremes.items():
                p[n] = float(rng.choice([lo, hi]))
        pv = np.array([p[n] for n in names])
        u = rng.uniform(*env_ranges["u_cmd"]["u_cmd"])
        e = [rng.uniform(0, rig.stroke), rng.uniform(-100, 100)]
        rate, y = rhs(s, u, e, pv)
        assert np.all(np.isfinite(np.array(rate))) and np.all(np.isfinite(np.array(y))), p
        out = compiled.plant_step(state=s, u_cmd=u, env=e, params=pv)
        assert np.all(np.isfinite(out["next_state"])) and np.all(np.isfinite(out["y"])), p
    # equal pressures on every path, full and zero openings, the ISO law on
    for u in (0.0, rig.u_max, -rig.u_max):
        s = _state(model, 0.5 * rig.stroke, rig.Ps, rig.Ps, 293.15, 293.15, u)
        pv = _params(model, b_valve=0.3, lap_valve=-0.1, A_leak_12=1e-7, A_leak_1=1e-7, A_leak_2=1e-7)
        assert np.all(np.isfinite(np.array(rhs(s, u, [0.05, 0.0], pv)[0])))


# ---------------------------------------------------------------------------------------------
# the amplifier with the valve mismatch in its plant

RUNS_PER_MODEL = 12
KINDS = ("free", "wall", "resist", "release")
# the suite's ranges: a servo valve's datasheet tolerances and what a real rig shows (docs/theory.md,
# "Valve mismatch and sensor dynamics"); leak areas as fractions of u_max
SUITE = {"valve_area_error": (-0.25, 0.25), "valve_asymmetry": (-0.15, 0.15), "valve_nonlinearity": (-0.5, 0.5),
         "valve_overlap": (-0.05, 0.15), "valve_critical_ratio": (0.2, 0.5), "valve_subsonic_index": (0.4, 0.6),
         "leak_across": (0.0, 0.005), "leak_ambient_1": (0.0, 0.005), "leak_ambient_2": (0.0, 0.005),
         "pressure_sensor_bandwidth": (200.0, 2000.0), "force_sensor_bandwidth": (100.0, 1000.0)}


def random_mismatch(rng, u_max) -> dict:
    """A draw over the suite's ranges; the ISO law and each sensor's dynamics in 3 of 4 draws."""
    out = {}
    for key, (lo, hi) in SUITE.items():
        value = rng.uniform(lo, hi)
        if key.startswith("leak_"):
            value *= u_max
        out[key] = float(value)
    if rng.uniform() < 0.25:
        del out["valve_critical_ratio"], out["valve_subsonic_index"]  # the controller's own law, other errors
    for key in ("pressure_sensor_bandwidth", "force_sensor_bandwidth"):
        if rng.uniform() < 0.25:
            del out[key]
    return out


def test_certificate_holds_with_valve_mismatch_in_the_plant(model_name):
    """The amplifier's passivity suite (people, walls, releases, resisting persons; THEORY §6.4's
    randomisation) with the true valve and sensors drawn over the suite's ranges: g >= 0, no NaN."""
    rng = np.random.default_rng(sum(map(ord, model_name)) + 15)
    u_max = load_model(ROOT / "models" / f"{model_name}.toml")["valve"]["u_max"]
    worst = {"g": math.inf, "acc": 0.0, "free": 0.0, "contact": 0.0}
    failures = []
    for k in range(RUNS_PER_MODEL):
        kind = KINDS[k % len(KINDS)]
        mismatch = random_mismatch(rng, u_max)
        sc = random_scenario(rng, model_name, kind, plant=mismatch)
        m = simulate(sc, progress=False).metrics
        assert m["nan_count"] == 0, (k, kind, mismatch)
        if m["passivity_certificate_min"] < 0.0:
            failures.append((k, kind, m["passivity_certificate_min"], sc.as_toml()))
        worst["g"] = min(worst["g"], m["passivity_certificate_min"])
        worst["acc"] = max(worst["acc"], m["energy_accounting_error"])
        group = "contact" if kind == "wall" else "free" if kind == "free" else None
        if group:
            worst[group] = max(worst[group], m["rms_position_error"])
    print(f"{model_name}: {RUNS_PER_MODEL} runs with valve mismatch: worst g {worst['g']:.3f} J, worst accounting "
          f"error {worst['acc']:.4f} J, worst RMS x - xv {worst['free'] * 1e3:.2f} mm free, "
          f"{worst['contact'] * 1e3:.2f} mm contact")
    assert not failures, "g < 0 with valve mismatch:\n" + "\n".join(
        f"run {k} ({kind}): g = {g:.4f} J\n{toml}" for k, kind, g, toml in failures)


# found by the suite above at a larger scale (200 paired runs per model; docs/theory.md): a true valve
# 10-20 % larger than the controller's model, with no other mismatch (the valve lag is the controller's,
# no noise), drains the tank in the first 15 ms of a resisting start; the bound then finds no feasible
# command and keeps the valve closed for the rest of the run (status 16) with E_f < 0
KNOWN_FAILURE = {
    "model": "hpa_iso", "description": "true valve 12 % larger than the controller's, resisting start",
    "run": {"duration": 0.3, "control_rate": 1000.0, "plant_substeps": 20, "seed": 0},
    "human": {"stiffness": 77.04898663762458, "damping": 145.9370440798384,
              "intent": {"kind": "sine", "amplitude": 0.028669749709994898, "frequency": 0.37065274110163277,
                         "offset": 0.05}},
    "initial": {"position": 0.05, "velocity": -0.3654110294281716},
    "controller": {"rho": 2.4833143256729198},
    "plant": {"friction_viscous": 4.603621539295534, "friction_coulomb": 2.3103044292790753,
              "heat_transfer": 14.697020786483563, "valve_lag": 0.003, "mass_mismatch": -0.1872678078560615,
              "supply_pressure_offset": -16490.163951786973, "valve_area_error": 0.12},
}


@pytest.mark.parametrize("overrides", [[], ["plant.valve_area_error=0.25"], ["controller.flow_margin=0.0"]])
def test_a_larger_true_valve_on_a_resisting_start_keeps_the_certificate(overrides):
    """The case that broke the bound before its flow margin and curvature term (g = -0.10 J): the
    closing valve's lag tail fills chamber 1 while its effort grows, so the energy the tail commits
    is convex in the opening, not linear (docs/theory.md "The bound's flow margin")."""
    from runtime.scenarios import scenario_from_dict

    m = simulate(scenario_from_dict(KNOWN_FAILURE, "KNOWN_FAILURE", overrides=overrides), progress=False).metrics
    assert m["nan_count"] == 0
    assert m["passivity_certificate_min"] >= 0.0, m
    assert m["tank_energy_min"] >= 0.0, m
