"""Independent metering (derive/metering.py, THEORY §9) on the generated C of hpa_im_* (two 3/2 valves)
and hpa_rs_* (one 5/3 valve, measured supply pressure)."""
import math
import re

import numpy as np
import pytest

from conftest import ROOT
from derive import hpa, metering
from derive.modelfile import load_model
from runtime import load

PAIR_MODELS = ("hpa_im_iso", "hpa_im_adb")
FIVE_THREE = {"hpa_rs_iso": "hpa_iso", "hpa_rs_adb": "hpa_adb"}


def _model(name):
    return load_model(ROOT / "models" / f"{name}.toml")


def _vec(values, names):
    return np.array([values[n] for n in names], dtype=float)


def _point(rng, d, pair, Ps=6e5):
    x = rng.uniform(0.005, d.stroke - 0.005)
    meas = {"x": x, "xdot": rng.uniform(-0.3, 0.3), "P1": rng.uniform(1.1e5, 5.0e5),
            "P2": rng.uniform(1.1e5, 5.0e5), "Fh": rng.uniform(-40, 40), "Ps": Ps}
    state = {"xv": x + rng.uniform(-2e-3, 2e-3), "xv_dot": meas["xdot"] + rng.uniform(-0.05, 0.05),
             "f": meas["Fh"] + rng.uniform(-5, 5), "f_dot": rng.uniform(-300, 300), "E_f": 1e6,
             "W_prev": 0.0, "Fa_prev": 0.0, "x_prev": x, "virtual_pending": 0.0, "u_valve": 0.0,
             "xdot_f": meas["xdot"] + rng.uniform(-0.01, 0.01)}
    if pair:
        state.update(u_valve_2=0.0, low=float(rng.choice([1.0, 2.0])), dwell=rng.choice([0.0, 1.0]))
    return state, meas


def _names(model):
    pair = metering.is_pair(model)
    return (metering.PAIR_STATE if pair else hpa.STATE, metering.PAIR_DIAGNOSTICS if pair else hpa.DIAGNOSTICS,
            tuple(metering.gains(model)))


def _call(compiled, model, state, meas, gains):
    S, D, P = _names(model)
    out = compiled.controller_step(state=_vec(state, S), meas=_vec(meas, metering.MEASUREMENTS), params=_vec(gains, P))
    return np.atleast_1d(out["u"]), np.asarray(out["next_state"]), dict(zip(D, out["diag"]))


@pytest.mark.parametrize("name", sorted(FIVE_THREE))
def test_five_three_law_is_the_amplifier_with_the_measured_supply(name):
    """At ``Ps_hat`` = the model's 6 bar the metering 5/3 controller is hpa.py's amplifier: exactly
    (same valve command, state and diagnostics) on the isothermal design, to the root's accuracy on
    the adiabatic one (hpa.py's root, its accumulated rounding); at another ``Ps_hat`` every unsaturated
    command differs (each branch of the 5/3 valve has one supply path)."""
    model = _model(name)
    c, ref = load(name, "double"), load(FIVE_THREE[name], "double")
    d = metering.Design(model)
    gains = dict(metering.gains(model), E_max=1e7)
    rng = np.random.default_rng(5)
    differ = unsaturated = 0
    for _ in range(200):
        state, meas = _point(rng, d, False)
        u, nxt, diag = _call(c, model, state, meas, gains)
        r = ref.controller_step(state=_vec(state, hpa.STATE), meas=_vec(meas, hpa.MEASUREMENTS),
                                params=_vec(gains, tuple(hpa.DEFAULT_GAINS)))
        if model.design_process == "isothermal":
            assert u[0] == r["u"] and np.array_equal(nxt, r["next_state"])
            assert np.array_equal(list(diag.values()), r["diag"])
        else:
            assert u[0] == pytest.approx(r["u"], rel=1e-9, abs=1e-12 * d.u_max)
            assert np.allclose(nxt, r["next_state"], rtol=1e-9, atol=1e-12)
            assert np.allclose(list(diag.values()), r["diag"], rtol=1e-8, atol=1e-9)
        meas["Ps"] = 4e5
        u2, _, _ = _call(c, model, state, meas, gains)
        if 0 < abs(u[0]) < 0.99 * d.u_max and 0 < abs(u2[0]) < 0.99 * d.u_max:
            unsaturated += 1
            differ += u2[0] != u[0]
    assert unsaturated > 20 and differ == unsaturated


@pytest.mark.parametrize("name", ["hpa_im_iso"])
def test_stage_two_requirement_holds_with_the_drive_valve_cancelling_the_low_valve(name):
    """Without saturation and with the bound inactive, ``Gam_1(u1) u1 - Gam_2(u2) u2 = N`` (THEORY §9),
    with ``Gam_i = Psi_i R To H(z_i)/y_i`` computed here from the generated ``valve_flow_32`` (with
    ``Ps_hat``) and ``H_iso(z) = ln(1+z)/z``, ``delta`` from the diagnostics; and the low chamber is
    the one of ``low`` (its valve's command is ``u_low``)."""
    model = _model(name)
    c = load(name, "double")
    d = metering.Design(model)
    gains = dict(metering.gains(model), E_min=-1e9, E_max=1e7)
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(1500):  # most random points saturate the drive valve
        state, meas = _point(rng, d, True, Ps=rng.uniform(3e5, 6e5))
        u, _, diag = _call(c, model, state, meas, gains)
        if int(diag["status"]) & (hpa.SATURATED | hpa.BOUND_LIMITED | hpa.DECOUPLED | hpa.INFEASIBLE):
            continue
        x, delta = meas["x"], diag["delta"]
        y1, y2 = d.L1o + x, d.L2o - x
        z1, z2 = delta / y1, -delta / y2

        def gam(P, zi, yi, ui):
            # mdot/u through the chamber's 3/2 valve at the measured supply, per unit opening
            unit = 1e-7 if ui >= 0 else -1e-7
            psi = c.valve_flow_32(P=P, T=d.To, u=unit, Ps=meas["Ps"])["mdot"] / unit
            return psi * d.R * d.To * (math.log1p(zi) / zi if abs(zi) > 1e-12 else 1.0) / yi

        lhs = gam(meas["P1"], z1, y1, u[0]) * u[0] - gam(meas["P2"], z2, y2, u[1]) * u[1]
        assert lhs == pytest.approx(diag["N"], rel=1e-7, abs=1e-9 * abs(diag["Gam"]) * d.u_max)
        low = int(diag["low"])
        assert u[low - 1] == diag["u_low"]
        checked += 1
    assert checked > 100, checked


@pytest.mark.parametrize("name", PAIR_MODELS)
def test_low_chamber_switch_has_a_band_and_a_minimum_dwell(name):
    """``L <- 2`` above ``+F_sw``, ``L <- 1`` below ``-F_sw``, kept inside the band, and never within
    ``t_dwell`` of the last switch."""
    model = _model(name)
    c = load(name, "double")
    d = metering.Design(model)
    gains = dict(metering.gains(model), E_max=1e7)
    rng = np.random.default_rng(2)
    seen = set()
    for _ in range(400):
        state, meas = _point(rng, d, True)
        u, nxt, diag = _call(c, model, state, meas, gains)
        S = metering.PAIR_STATE
        Fad, before, after = diag["Fad"], state["low"], nxt[S.index("low")]
        if state["dwell"] + gains["dt"] < gains["t_dwell"]:
            assert after == before
            seen.add("dwell")
        elif Fad > gains["F_sw"]:
            assert after == 2.0
            seen.add("up")
        elif Fad < -gains["F_sw"]:
            assert after == 1.0
            seen.add("down")
        else:
            assert after == before
            seen.add("band")
        assert diag["switched"] == float(after != before)
        assert nxt[S.index("dwell")] == (0.0 if after != before else min(state["dwell"] + gains["dt"], 1e3))
    assert seen == {"dwell", "up", "down", "band"}


@pytest.mark.parametrize("name", PAIR_MODELS)
@pytest.mark.parametrize("field, value", [("Ps", float("nan")), ("Ps", -1.0), ("Ps", 1e9), ("x", float("nan")),
                                          ("P1", -1e5), ("Fh", float("inf"))])
def test_bad_measurements_close_both_valves(name, field, value):
    model = _model(name)
    c = load(name, "double")
    d = metering.Design(model)
    gains = dict(metering.gains(model), E_max=1e7)
    state, meas = _point(np.random.default_rng(1), d, True)
    meas[field] = value
    u, nxt, diag = _call(c, model, state, meas, gains)
    assert np.all(u == 0.0)
    assert int(diag["status"]) & hpa.BAD_MEASUREMENT
    assert np.all(np.isfinite(nxt)) and np.all(np.isfinite(list(diag.values())))
    S = metering.PAIR_STATE
    held = [S.index(k) for k in S if k not in ("u_valve", "u_valve_2")]
    assert np.array_equal(nxt[held], _vec(state, S)[held])


@pytest.mark.parametrize("name", PAIR_MODELS)
@pytest.mark.parametrize("field, value", [("low", 3.0), ("low", float("nan")), ("dwell", -1.0),
                                          ("u_valve_2", 1.0), ("xv", float("nan"))])
def test_corrupted_state_closes_both_valves(name, field, value):
    model = _model(name)
    c = load(name, "double")
    d = metering.Design(model)
    gains = dict(metering.gains(model), E_max=1e7)
    state, meas = _point(np.random.default_rng(4), d, True)
    state["E_f"] = 1.0
    state[field] = value
    u, nxt, diag = _call(c, model, state, meas, gains)
    assert np.all(u == 0.0) and int(diag["status"]) & hpa.CORRUPTED_STATE
    assert np.all(np.isfinite(nxt))
    state2 = dict(zip(metering.PAIR_STATE, nxt))
    _, _, diag2 = _call(c, model, state2, meas, gains)
    assert not int(diag2["status"]) & hpa.CORRUPTED_STATE


@pytest.mark.parametrize("name", PAIR_MODELS)
def test_outputs_are_finite_over_a_wide_random_envelope(name):
    model = _model(name)
    c = load(name, "double")
    d = metering.Design(model)
    S, D, P = _names(model)
    rng = np.random.default_rng(21)
    step = c.controller_step.bind()
    for _ in range(2000):
        meas = {"x": rng.uniform(-0.004, d.stroke + 0.004), "xdot": rng.uniform(-3, 3),
                "P1": 10 ** rng.uniform(3.1, 6.9), "P2": 10 ** rng.uniform(3.1, 6.9), "Fh": rng.uniform(-2e3, 2e3),
                "Ps": 10 ** rng.uniform(3.1, 6.9)}
        state = {k: rng.uniform(-1, 1) for k in S}
        state.update(xv=rng.uniform(-0.1, 0.2), E_f=rng.uniform(-1, 3), x_prev=rng.uniform(0, d.stroke),
                     u_valve=rng.uniform(-d.u_max, d.u_max), u_valve_2=rng.uniform(-d.u_max, d.u_max),
                     W_prev=rng.uniform(0, 50), Fa_prev=rng.uniform(-500, 500), low=float(rng.choice([1, 2])),
                     dwell=rng.uniform(0, 0.1))
        gains = dict(metering.gains(model), rho=rng.uniform(1, 6), Mv=rng.uniform(0.3, 3))
        if rng.uniform() < 0.2:
            gains[rng.choice(P)] = rng.choice([0.0, -1.0, float("nan"), float("inf"), 1e30])
        step.inputs["state"][:] = _vec(state, S)
        step.inputs["meas"][:] = _vec(meas, metering.MEASUREMENTS)
        step.inputs["params"][:] = _vec(gains, P)
        out = step()
        assert np.all(np.isfinite(out)), (meas, state)
        assert abs(out[0]) <= d.u_max and abs(out[1]) <= d.u_max


def _transcendental_calls(model):
    text = (ROOT / "generated" / model / f"{model}.c").read_text()
    start = text.index(f"int {model}_controller_step(")
    body = text[start:text.index("\n}\n", start)]
    return sum(len(re.findall(rf"\b{f}\(", body)) for f in ("exp", "log", "log1p", "expm1", "pow", "sqrt", "tanh",
                                                            "sin", "cos", "atan2"))


@pytest.mark.parametrize("pair, five_three", [("hpa_im_iso", "hpa_iso"), ("hpa_im_adb", "hpa_adb")])
def test_transcendental_calls_are_no_more_than_the_5_3_law(pair, five_three):
    n_pair, n_53 = _transcendental_calls(pair), _transcendental_calls(five_three)
    assert 0 < n_pair <= n_53, (n_pair, n_53)


@pytest.mark.parametrize("scenario, limit", [("hpa_im_iso_free", 0.5e-3), ("hpa_im_adb_free", 0.5e-3),
                                             ("hpa_im_iso_wall", 2.0e-3), ("hpa_im_adb_wall", 2.0e-3)])
def test_shipped_pair_scenarios_co_ordinate_and_are_passive(scenario, limit):
    from runtime.scenarios import load_scenario
    from runtime.simulate import simulate

    r = simulate(load_scenario(ROOT / "scenarios" / f"{scenario}.toml"), progress=False)
    m = r.metrics
    assert m["nan_count"] == 0
    assert m["rms_position_error"] <= limit, m["rms_position_error"]
    assert m["passivity_certificate_min"] >= 0.0
    # the reservoir supplied the air: it lost mass, and its pressure is the supply the controller saw
    assert r.log["m_r"][-1] < r.log["m_r"][0]
    assert np.max(np.abs(r.log["Ps"] - np.minimum(6e5, r.log["P_r"]))) < 1e-6


@pytest.mark.parametrize("name", PAIR_MODELS)
def test_force_reversal_switches_twice_per_cycle_without_chatter(name):
    """The experiment's reversing task (viscous load moved back and forth at 1 Hz): the low chamber
    changes at most twice per cycle, in every cycle, with sensor noise; g >= 0."""
    from runtime.experiment import task_scenario
    from runtime.simulate import simulate

    r = simulate(task_scenario(name, "reverse", 8.0, None, None), progress=False)
    sw = r.log["diag_switched"]
    per_cycle = [int(sw[k:k + 1000].sum()) for k in range(1000, 8000, 1000)]
    assert all(1 <= n <= 2 for n in per_cycle), per_cycle
    assert r.metrics["passivity_certificate_min"] >= 0.0 and r.metrics["nan_count"] == 0


EDGES = [
    ["controller.dP_low=1e5", "controller.F_sw=0.0"], ["controller.dP_low=1.0", "controller.F_sw=1000.0"],
    ["controller.t_dwell=0.0", "controller.k_low=1000.0"], ["controller.t_dwell=1.0", "controller.k_low=0.0"],
    ["controller.dP_drive=5e5", "controller.fill_fraction=1.0"], ["controller.dP_drive=0.0", "controller.fill_fraction=0.0"],
    ["plant.reservoir_volume=1e-5", "plant.reservoir_heat_transfer=0.0"],
    ["plant.reservoir_pressure=1e8", "plant.reservoir_heat_transfer=1e6", "plant.reservoir_temperature=1000.0"],
    ["plant.reservoir_pressure=101325.0", "plant.reservoir_temperature=100.0"],
]


@pytest.mark.parametrize("overrides", EDGES, ids=lambda o: ",".join(o))
def test_every_accepted_metering_setting_keeps_the_certificate(overrides):
    """The edges of every key the pair and the reservoir add (docs/scenarios.md): g >= 0, no NaN,
    on the hard-surface scenario (where the bound works hardest)."""
    from runtime.scenarios import load_scenario
    from runtime.simulate import simulate

    m = simulate(load_scenario("hpa_im_adb_wall", overrides=overrides + ["run.duration=4.0"]), progress=False).metrics
    assert m["nan_count"] == 0 and m["passivity_certificate_min"] >= 0.0, m["passivity_certificate_min"]


def test_docs_list_the_metering_keys():
    from runtime.scenarios import read_manifest, schema_markdown

    base = set(schema_markdown().splitlines())
    rows = [r for r in schema_markdown(read_manifest("hpa_im_iso")).splitlines() if r not in base]
    text = (ROOT / "docs" / "scenarios.md").read_text()
    assert len(rows) >= 10 and all(r in text for r in rows)


@pytest.mark.parametrize("name", ["hpa_im_adb", "hpa_rs_adb"])
def test_adiabatic_root_satisfies_the_force_balance(name):
    """The offset delta of the adiabatic metering controllers (hpa.py's root, THEORY §6.2) puts the
    actuator at Fad: over 1.02-6 bar, |Fad| <= 300 N and the stroke, to 1e-12 of the chamber forces."""
    model = _model(name)
    c = load(name, "double")
    d = metering.Design(model)
    pair = metering.is_pair(model)
    S, D, P = _names(model)
    gains = dict(metering.gains(model), E_max=1e7)
    rng = np.random.default_rng(33)
    worst, checked = 0.0, 0
    for _ in range(3000):
        state, meas = _point(rng, d, pair)
        meas.update(x=rng.uniform(0.0, d.stroke), P1=rng.uniform(1.02e5, 6e5), P2=rng.uniform(1.02e5, 6e5))
        state["xv"] = meas["x"] + rng.uniform(-0.03, 0.03)
        _, _, diag = _call(c, model, state, meas, gains)
        if abs(diag["Fad"]) > 300:
            continue
        y1, y2 = d.L1o + meas["x"], d.L2o - meas["x"]
        delta = diag["delta"]
        a, b = meas["P1"] * d.A1, meas["P2"] * d.A2
        force = a * (1 + delta / y1) ** -d.n - b * (1 - delta / y2) ** -d.n - d.Po * d.Ap
        worst = max(worst, abs(force - diag["Fad"]) / (a + b))
        checked += 1
    assert checked > 1000 and worst < 1e-12, (checked, worst)


@pytest.mark.parametrize("scenario", ["hpa_im_iso_wall", "hpa_im_adb_wall", "hpa_rs_adb_wall"])
def test_float32_controller_on_the_truth_plant(scenario):
    """The firmware's code (float32 C) against the double plant: passive, co-ordinated, no NaN."""
    from runtime.scenarios import load_scenario
    from runtime.simulate import simulate

    m = simulate(load_scenario(ROOT / "scenarios" / f"{scenario}.toml"), progress=False, flavour="float32").metrics
    assert m["flavour"] == "float32" and m["nan_count"] == 0
    assert m["passivity_certificate_min"] >= 0.0 and m["rms_position_error"] <= 2.0e-3, m
