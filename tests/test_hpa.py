"""The amplifier controller (derive/hpa.py) on the generated C [THEORY §6, §11.6, §11.10]."""
import math

import numpy as np
import pytest

from derive import hpa
from derive.hpa import DEFAULT_GAINS, DIAGNOSTICS, MEASUREMENTS, STATE

PARAM_NAMES = tuple(DEFAULT_GAINS)


def _vec(values, names):
    return np.array([values[n] for n in names], dtype=float)


def _design(model):
    return hpa.Design(model)


def _random_point(rng, d, gains):
    x = rng.uniform(0.005, d.stroke - 0.005)
    meas = {"x": x, "xdot": rng.uniform(-0.3, 0.3), "P1": rng.uniform(1.5e5, 5.5e5),
            "P2": rng.uniform(1.5e5, 5.5e5), "Fh": rng.uniform(-60, 60)}
    state = {"xv": x + rng.uniform(-2e-3, 2e-3), "xv_dot": meas["xdot"] + rng.uniform(-0.05, 0.05),
             "f": meas["Fh"] + rng.uniform(-5, 5), "f_dot": rng.uniform(-300, 300), "E_f": 1e6,
             "W_prev": 0.0, "Fa_prev": 0.0, "x_prev": x, "virtual_pending": 0.0, "u_valve": 0.0,
             "xdot_f": meas["xdot"] + rng.uniform(-0.01, 0.01)}
    return state, meas


def _port_efforts(d, x, P1, P2, delta):
    """``Phi(P_i, P_id)`` from the process curves, written from THEORY §4.1/§5 (not from divided.py)."""
    y1, y2 = d.L1o + x, d.L2o - x
    v1, v2 = 1 + delta / y1, 1 - delta / y2
    if d.process == "isothermal":
        return d.R * d.To * math.log(v1), d.R * d.To * math.log(v2)  # ln(P/Pd) = n ln(V(x_d)/V(x))
    cp = d.gamma * d.R / (d.gamma - 1)
    T1 = d.To * (P1 / d.Po) ** ((d.gamma - 1) / d.gamma)
    T2 = d.To * (P2 / d.Po) ** ((d.gamma - 1) / d.gamma)
    return cp * T1 * (1 - v1 ** (1 - d.gamma)), cp * T2 * (1 - v2 ** (1 - d.gamma))


def test_lyapunov_identity_at_random_points_in_the_c(model, compiled):
    """§11.6: without saturation and Fe, V' = -KE xE'^2 - lambda W_e on the design model.

    ``Fad'`` and ``W_e`` are not the controller's own (they would cancel whatever they were):
    ``Fad'`` is stage 1 differentiated by hand along the design model written out here
    (``x'' = (Fa + f)/M + g_x``, ``xv'' = (rho f - Fa)/Mv``), ``W_e`` comes from
    ``force_error_energy`` (derive/energy.py, its own root and quadrature-proven form); the test
    also checks that the controller's values equal them."""
    d = _design(model)
    gains = dict(DEFAULT_GAINS, E_max=1e7)
    step = compiled.controller_step
    flows = compiled.design_flows
    rng = np.random.default_rng(3)
    checked = 0
    worst = 0.0
    for _ in range(1200):  # the larger rigs saturate at more of the random points
        state, meas = _random_point(rng, d, gains)
        out = step(state=_vec(state, STATE), meas=_vec(meas, MEASUREMENTS), params=_vec(gains, PARAM_NAMES))
        diag = dict(zip(DIAGNOSTICS, out["diag"]))
        assert diag["status"] == 0 or int(diag["status"]) & hpa.SATURATED
        if int(diag["status"]) != 0:
            continue
        u = out["u"]
        assert u == pytest.approx(diag["u_des"], rel=1e-12, abs=1e-18)
        mdot = flows(P1=meas["P1"], P2=meas["P2"], u=u)
        Mv = gains["Mv"]
        ME = d.M * Mv / (d.M + Mv)
        c = ME * (1 / d.M - gains["rho"] / Mv)
        xE, xE_dot, f = diag["xE"], diag["xE_dot"], diag["f"]
        Fa, Fad, delta = diag["Fa"], diag["Fad"], diag["delta"]
        xdot = diag["xdot_f"]  # the controller's velocity is the model's velocity
        Phi1, Phi2 = _port_efforts(d, meas["x"], meas["P1"], meas["P2"], delta)
        xE_ddot = (Fa + f) / d.M + d.g_x - (gains["rho"] * f - Fa) / Mv  # the design model, Fe = 0, Fh = f
        Fad_dot = -c * diag["f_dot"] - gains["KE"] * xE_ddot - gains["KP"] * xE_dot
        We = compiled.force_error_energy(x=meas["x"], P1=meas["P1"], P2=meas["P2"], Fad=Fad)["We"]
        assert diag["Fad_dot"] == pytest.approx(Fad_dot, rel=1e-9, abs=1e-9 * (abs(gains["KP"] * xE_dot) + 1.0))
        assert diag["W_e"] == pytest.approx(We, rel=1e-8, abs=1e-12)
        We_dot = mdot["mdot1"] * Phi1 + mdot["mdot2"] * Phi2 - (Fa - Fad) * xdot - Fad_dot * delta
        V_dot = xE_dot * (Fa + c * f + ME * d.g_x) + gains["KP"] * xE * xE_dot + We_dot  # shape dynamics, gravity
        want = -gains["KE"] * xE_dot**2 - gains["lam"] * We
        scale = abs(mdot["mdot1"] * Phi1) + abs(mdot["mdot2"] * Phi2) + abs(xE_dot * (Fa + c * f + ME * d.g_x)) + abs(want)
        worst = max(worst, abs(V_dot - want) / scale)
        checked += 1
    assert checked >= 100
    assert worst < 1e-9, worst


def test_force_error_energy_is_nonnegative_and_zero_at_the_desired_force(model, compiled):
    d = _design(model)
    step = compiled.controller_step
    rng = np.random.default_rng(8)
    for _ in range(200):
        state, meas = _random_point(rng, d, DEFAULT_GAINS)
        out = step(state=_vec(state, STATE), meas=_vec(meas, MEASUREMENTS), params=_vec(DEFAULT_GAINS, PARAM_NAMES))
        diag = dict(zip(DIAGNOSTICS, out["diag"]))
        assert diag["W_e"] >= 0
        assert diag["W_act"] >= 0
        assert np.sign(diag["delta"]) == np.sign(diag["Fa"] - diag["Fad"])  # Fa falls as x grows


@pytest.mark.parametrize("field, value", [("x", float("nan")), ("P1", -1e5), ("P2", float("inf")),
                                          ("x", 0.5), ("Fh", float("nan")), ("xdot", float("-inf"))])
def test_bad_measurements_close_the_valve_and_hold_the_state(model, compiled, field, value):
    d = _design(model)
    gains = dict(DEFAULT_GAINS, E_max=1e7)  # the random point's tank (1e6 J) is valid under this E_max
    state, meas = _random_point(np.random.default_rng(1), d, gains)
    meas[field] = value
    s = _vec(state, STATE)
    out = compiled.controller_step(state=s, meas=_vec(meas, MEASUREMENTS), params=_vec(gains, PARAM_NAMES))
    diag = dict(zip(DIAGNOSTICS, out["diag"]))
    assert out["u"] == 0.0
    assert int(diag["status"]) & hpa.BAD_MEASUREMENT
    assert np.all(np.isfinite(out["next_state"])) and np.all(np.isfinite(out["diag"]))
    held = [k for k in STATE if k != "u_valve"]
    idx = [STATE.index(k) for k in held]
    assert np.array_equal(out["next_state"][idx], s[idx])


def test_outputs_are_finite_over_a_wide_random_envelope(model, compiled):
    """§11.10: no NaN/Inf for any valid measurement and any state the loop can reach (and more)."""
    d = _design(model)
    rng = np.random.default_rng(21)
    step = compiled.controller_step.bind()
    for _ in range(3000):
        meas = {"x": rng.uniform(-0.004, d.stroke + 0.004), "xdot": rng.uniform(-3, 3),
                "P1": 10 ** rng.uniform(3.1, 6.9), "P2": 10 ** rng.uniform(3.1, 6.9), "Fh": rng.uniform(-2e3, 2e3)}
        state = {k: rng.uniform(-1, 1) for k in STATE}
        state.update(xv=rng.uniform(-0.1, 0.2), E_f=rng.uniform(-1, 3), x_prev=rng.uniform(0, d.stroke),
                     u_valve=rng.uniform(-d.u_max, d.u_max), W_prev=rng.uniform(0, 50), Fa_prev=rng.uniform(-500, 500))
        gains = dict(DEFAULT_GAINS, rho=rng.uniform(1, 6), Mv=rng.uniform(0.3, 3), KP=rng.uniform(0, 1e4))
        if rng.uniform() < 0.2:  # nonsense parameters are clamped, never a division by zero
            gains[rng.choice(PARAM_NAMES)] = rng.choice([0.0, -1.0, float("nan"), float("inf"), 1e30])
        step.inputs["state"][:] = _vec(state, STATE)
        step.inputs["meas"][:] = _vec(meas, MEASUREMENTS)
        step.inputs["params"][:] = _vec(gains, PARAM_NAMES)
        out = step()
        assert np.all(np.isfinite(out)), (meas, state)
        assert abs(out[0]) <= d.u_max


def test_controller_init_starts_co_ordinated_with_a_full_tank(model, compiled):
    meas = {"x": 0.05, "xdot": 0.0, "P1": 3e5, "P2": 3.2e5, "Fh": 4.0}
    st = compiled.controller_init(meas=_vec(meas, MEASUREMENTS), params=_vec(DEFAULT_GAINS, PARAM_NAMES))["state"]
    state = dict(zip(STATE, st))
    assert state["xv"] == 0.05 and state["f"] == 4.0 and state["E_f"] == DEFAULT_GAINS["E_f0"]
    assert state["W_prev"] > 0


def test_float32_controller_matches_double_at_unsaturated_points(model, compiled, compiled_f32):
    """Budget 1e-4 of each output's scale over the sample (float inputs for both builds)."""
    d = _design(model)
    rng = np.random.default_rng(17)
    rows_d, rows_f = [], []
    for _ in range(300):
        state, meas = _random_point(rng, d, DEFAULT_GAINS)
        state["E_f"] = 1.5
        args = {k: v.astype(np.float32).astype(float) for k, v in
                dict(state=_vec(state, STATE), meas=_vec(meas, MEASUREMENTS), params=_vec(DEFAULT_GAINS, PARAM_NAMES)).items()}
        a = compiled.controller_step(**args)
        b = compiled_f32.controller_step(**args)
        if int(a["diag"][DIAGNOSTICS.index("status")]) != int(b["diag"][DIAGNOSTICS.index("status")]):
            continue  # a branch decided differently at float resolution
        rows_d.append(np.concatenate([[a["u"]], a["next_state"], a["diag"]]))
        rows_f.append(np.concatenate([[b["u"]], b["next_state"], b["diag"]]))
    D, F = np.array(rows_d), np.array(rows_f)
    assert len(D) >= 250
    scale = np.max(np.abs(D), axis=0)
    names = ["u"] + [f"next_state.{k}" for k in STATE] + [f"diag.{k}" for k in DIAGNOSTICS]
    err = np.max(np.abs(F - D), axis=0) / np.where(scale > 0, scale, 1.0)
    worst = int(np.argmax(err))
    assert err[worst] <= 1e-4, (names[worst], float(err[worst]))


def test_controller_root_satisfies_the_force_balance_on_the_controller_envelope(model, compiled):
    """The offset delta in the C (5 Newton steps when adiabatic) puts the actuator at Fad."""
    d = _design(model)
    rng = np.random.default_rng(33)
    step = compiled.controller_step.bind()
    gains = dict(DEFAULT_GAINS, E_max=1e7)  # the random point's tank (1e6 J) is valid under this E_max
    step.inputs["params"][:] = _vec(gains, PARAM_NAMES)
    worst = 0.0
    for _ in range(3000):
        state, meas = _random_point(rng, d, gains)
        meas.update(x=rng.uniform(-0.05, 1.05) * d.stroke, P1=rng.uniform(0.8e5, 6.5e5), P2=rng.uniform(0.8e5, 6.5e5))
        state["xv"] = meas["x"] + rng.uniform(-0.03, 0.03)  # |Fad| up to several hundred N
        step.inputs["state"][:] = _vec(state, STATE)
        step.inputs["meas"][:] = _vec(meas, MEASUREMENTS)
        out = step()
        diag = dict(zip(DIAGNOSTICS, out[1 + len(STATE):]))
        if abs(diag["Fad"]) > 600:
            continue
        y1, y2 = d.L1o + meas["x"], d.L2o - meas["x"]
        delta = diag["delta"]
        a, b = meas["P1"] * d.A1, meas["P2"] * d.A2
        force = a * (1 + delta / y1) ** -d.n - b * (1 - delta / y2) ** -d.n - d.Po * d.Ap
        worst = max(worst, abs(force - diag["Fad"]) / (a + b))
    assert worst < 1e-12, worst


def test_gravity_stage1_holds_the_load_amplified():
    """On a vertical axis the shape dynamics carry ``M g``: co-ordinated and at rest with the person
    holding ``M g/(1 + rho)``, stage 1 asks for exactly ``rho Fh`` (so the virtual inertia does not
    accelerate and the load does not sag); without the gravity term it would ask for
    ``rho Fh - ME g``, about 9 N less for this rig."""
    from conftest import ROOT
    from derive.modelfile import load_model
    from runtime import load

    model = load_model(ROOT / "models" / "hpa_vertical.toml")
    d = hpa.Design(model.rig())
    c = load("hpa_vertical")
    params = np.array(list(DEFAULT_GAINS.values()))
    rho, Mv = DEFAULT_GAINS["rho"], DEFAULT_GAINS["Mv"]
    weight = -d.M * d.g_x
    Fh = weight / (1 + rho)
    P2 = 2.5e5
    P1 = (rho * Fh + P2 * d.A2 + d.Po * d.Ap) / d.A1  # the actuator already gives rho Fh
    meas = np.array([0.1, 0.0, P1, P2, Fh])
    state = c.controller_init(meas=meas, params=params)["state"]
    diag = dict(zip(DIAGNOSTICS, c.controller_step(state=state, meas=meas, params=params)["diag"]))
    assert diag["xE"] == 0.0 and diag["xE_dot"] == 0.0
    assert diag["Fad"] == pytest.approx(rho * Fh, rel=1e-12)
    assert abs(diag["Fad"] - diag["Fa"]) < 1e-9 * weight
    ME = d.M * Mv / (d.M + Mv)
    assert ME * weight / d.M > 8.0  # the term the test would miss


def _search_only_step(model):
    """The controller step of derive/hpa.py without its first test of the desired command: the bound's
    chord search decides every step (``_step(direct_first=False)``), as CasADi SX."""
    import casadi as ca

    d = _design(model)
    s, m, p = ca.SX.sym("s", len(STATE)), ca.SX.sym("m", len(MEASUREMENTS)), ca.SX.sym("p", len(PARAM_NAMES))
    u, _, diag = hpa._step(d, hpa._unpack(s, STATE), hpa._unpack(m, MEASUREMENTS), hpa._parameters(p),
                           direct_first=False)
    return ca.Function("search_only", [s, m, p], [u, diag])


def test_the_desired_command_is_taken_when_it_meets_the_bound_else_the_search_decides(model, compiled):
    """The bound's first test (docs/theory.md, the flywheel bound item 6): the generated step takes
    ``u_des`` wherever the chord search would (the same command, bit for bit) and, where the search
    would have moved it, ``u_des`` only if that meets the bound exactly; everywhere else it is the
    search's command. Points with a low tank and an open lagging valve, where the bound acts."""
    d = _design(model)
    gains = hpa.default_gains(model)
    reference = _search_only_step(model)
    step = compiled.controller_step.bind()
    rng = np.random.default_rng(17)
    counts = {"search took u_des": 0, "search moved it, u_des meets the bound": 0, "search decided": 0}
    status_of = DIAGNOSTICS.index("status")
    for _ in range(1500):
        state, meas = _random_point(rng, d, gains)
        state["E_f"] = gains["E_min"] + rng.uniform(-0.02, 0.3) * (gains["E_f0"] - gains["E_min"])
        state["u_valve"] = rng.uniform(-1, 1) * d.u_max
        s, m, p = _vec(state, STATE), _vec(meas, MEASUREMENTS), _vec(gains, PARAM_NAMES)
        step.inputs["state"][:], step.inputs["meas"][:], step.inputs["params"][:] = s, m, p
        out = step()
        u_new, diag_new = out[0], out[1 + len(STATE):1 + len(STATE) + len(DIAGNOSTICS)]
        u_ref, diag_ref = (np.asarray(v, float).ravel() for v in reference(s, m, p))
        u_des = diag_new[DIAGNOSTICS.index("u_des")]
        ref_status = int(diag_ref[status_of])
        if u_ref[0] == u_des:
            assert u_new == u_des
            counts["search took u_des"] += 1
        elif u_new == u_des:
            # moved by the search only because the chord lies above the convex power: the bound held
            assert ref_status & hpa.BOUND_LIMITED or ref_status & (hpa.DECOUPLED | hpa.INFEASIBLE)
            assert not int(diag_new[status_of]) & (hpa.BOUND_LIMITED | hpa.DECOUPLED | hpa.INFEASIBLE)
            counts["search moved it, u_des meets the bound"] += 1
        else:
            assert u_new == pytest.approx(u_ref[0], rel=1e-12, abs=1e-15 * d.u_max)
            assert int(diag_new[status_of]) == ref_status
            counts["search decided"] += 1
    assert min(counts.values()) >= 5, counts  # every branch exercised
