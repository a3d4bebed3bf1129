"""Truth plant of the crawler leg (derive/leg_plant.py) [THEORY §3.3, §8; R].

Rig: tests/data/leg_rig.toml. The mechanics are checked against the linkage functions
(derive/mechanism.py, proven in tests/test_mechanism.py) and the cylinder force written out here
from THEORY §3.3; the first law at random states (rate identity) and along runs (integrated, two
step sizes).
"""
import functools
import itertools
import math

import casadi as ca
import numpy as np
import pytest

from derive import leg_plant, mechanism, plant, transmission
from leg_rig import load_leg_rig

ACTUATORS = ("hip", "thigh", "knee")


@functools.lru_cache(maxsize=None)
def _setup():
    model = load_leg_rig()
    rhs = leg_plant.rhs_function(model)
    return model, rhs, leg_plant.init_function(model, rhs)


def _index(names):
    return {n: i for i, n in enumerate(names)}


def _cyl(model, a):
    return plant.Rig.from_model(leg_plant.cylinder_rig(model, a))


def _random_inputs(n, seed):
    model, _, _ = _setup()
    env = leg_plant.operating_envelope(model)
    rng = np.random.default_rng(seed)

    def draw(ranges, names):
        return np.array([[rng.uniform(*ranges[nm]) for nm in names] for _ in range(n)])

    S = draw(env["state"], leg_plant.state_names(model))
    U = rng.uniform(*env["u_cmd"], size=(n, 3))
    E = draw(env["env"], leg_plant.env_names(model))
    P = draw(env["params"], [q.name for q in leg_plant.parameters(model)])
    return S, U, E, P


def test_the_cylinders_hold_5_kg_at_the_foot_over_the_joint_travel():
    """At 6 bar with the other chamber at ambient a cylinder pushes ``(Ps - Po) A1`` out and pulls
    ``(Ps - Po) A2`` in; the gravity torque of leg + 5 kg needs at most 63 % (thigh) and 74 % (knee) of it
    anywhere in the joint travel (25^3 grid), so the leg can hold and still accelerate the load."""
    model, _, _ = _setup()
    lin = mechanism.casadi_functions(mechanism.derive(mechanism.links_from_model(model["mechanism"])))
    mounts = sorted(transmission.mounts_from_model(model), key=lambda m: m.joint)
    tr = transmission.transmission_function(tuple(mounts), 3)
    push = np.array([(_cyl(model, m.actuator).Ps - _cyl(model, m.actuator).Po) * _cyl(model, m.actuator).A1
                     for m in mounts])
    pull = np.array([(_cyl(model, m.actuator).Ps - _cyl(model, m.actuator).Po) * _cyl(model, m.actuator).A2
                     for m in mounts])
    worst = np.zeros(3)
    for q in itertools.product(*[np.linspace(*m.joint_range(), 25) for m in mounts]):
        F = np.array(lin["leg_gravity"](q, 5.0)).ravel() / np.array(tr(q)[1]).ravel()
        worst = np.maximum(worst, np.where(F > 0, F / push, -F / pull))
    assert worst[0] == 0.0  # the hip yaw carries no weight
    assert worst[1] < 0.65 and worst[2] < 0.75, worst
    assert worst[1] > 0.6  # the stretched pose is in the grid (a 32 mm thigh cylinder would need 98 %)


def test_cylinder_force_is_the_amplifier_plant_force():
    """The leg's joint accelerations solve ``(M + M_pist) q'' + (C + C_pist) q' + g = B F + tau_h + J^T (F_g +
    F_ext)`` with each piston force written out from THEORY §3.3: ``F = P1 A1 - P2 A2 - Po Ap - b x' -
    Fc tanh(x'/v_s) + F_stop`` (true pressures), ``F_stop`` the one-sided stop spring-dampers."""
    model, rhs, _ = _setup()
    lin = mechanism.casadi_functions(mechanism.derive(mechanism.links_from_model(model["mechanism"])))
    mounts = sorted(transmission.mounts_from_model(model), key=lambda m: m.joint)
    tr = transmission.transmission_function(tuple(mounts), 3)
    Y, P = _index(leg_plant.output_names(model)), _index([q.name for q in leg_plant.parameters(model)])
    for s, u, e, p in zip(*_random_inputs(40, seed=11)):
        rate, y = (np.array(v).ravel() for v in rhs(s, u, e, p))
        q, qd, qdd = s[:3], s[3:6], rate[3:6]
        x, r, B = (np.array(v) for v in tr(q))
        x, r = x.ravel(), r.ravel()
        h = 1e-7
        dr = (np.array(tr(q + h)[1]).ravel() - np.array(tr(q - h)[1]).ravel()) / (2 * h)
        F = []
        for i, a in enumerate(ACTUATORS):
            c = _cyl(model, a)
            v = r[i] * qd[i]
            Fa = y[Y[f"P1_true_{a}"]] * c.A1 - y[Y[f"P2_true_{a}"]] * c.A2 - c.Po * c.Ap
            fric = p[P["b_visc"]] * v + p[P["F_coulomb"]] * math.tanh(v / p[P["v_coulomb"]])
            k, b = p[P["k_stop"]], p[P["b_stop"]]
            stop = max(0.0, -k * x[i] - b * v) if x[i] < 0 else (-max(0.0, k * (x[i] - c.stroke) + b * v)
                                                               if x[i] > c.stroke else 0.0)
            assert y[Y[f"Fa_{a}"]] == pytest.approx(Fa, rel=1e-12, abs=1e-9)
            F.append(Fa - fric + stop)
        m_p, m_pist = p[P["m_p"]], p[P["m_pist"]]
        M = np.array(lin["leg_mass_matrix"](q, m_p)) + np.diag(m_pist * r * r)
        C = np.array(lin["leg_coriolis"](q, qd, m_p)) + np.diag(m_pist * r * dr * qd)
        g = np.array(lin["leg_gravity"](q, m_p)).ravel()
        J = np.array(lin["leg_foot"](q)[1])
        tau_h = np.array([p[P[f"k_h{j}"]] * (e[j - 1] - q[j - 1]) - p[P[f"b_h{j}"]] * qd[j - 1] for j in (1, 2, 3)])
        F_g = np.array([y[Y["F_g_x"]], y[Y["F_g_y"]], y[Y["F_g_z"]]])
        lhs = M @ qdd + C @ qd + g
        rhs_ = B @ np.array(F) + tau_h + J.T @ (F_g + e[3:6])
        np.testing.assert_allclose(lhs, rhs_, rtol=1e-9, atol=1e-9 * np.max(np.abs(rhs_)))


def _energy_terms(model):
    """CasADi: the stored energy ``E`` (mechanical + internal + ``Po Ap x``) and the accounted supply of a state."""
    _, rhs, _ = _setup()
    names = leg_plant.state_names(model)
    S = _index(names)
    Y = _index(leg_plant.output_names(model))
    X, U = ca.SX.sym("X", len(names)), ca.SX.sym("U", 3)
    Ev, Pv = ca.SX.sym("E", len(leg_plant.env_names(model))), ca.SX.sym("P", len(leg_plant.parameters(model)))
    rate, y = rhs(X, U, Ev, Pv)
    stored = y[Y["E_mech"]]
    supplied = X[S["W_h"]] + X[S["W_ext"]] + X[S["W_g"]]
    for a in ACTUATORS:
        c = _cyl(model, a)
        stored += c.Cv * (X[S[f"m1_{a}"]] * X[S[f"T1_{a}"]] + X[S[f"m2_{a}"]] * X[S[f"T2_{a}"]]) \
            + c.Po * c.Ap * y[Y[f"x_{a}"]]
        supplied += X[S[f"H_in_{a}"]] + X[S[f"Q_wall_{a}"]] + X[S[f"W_stop_{a}"]] - X[S[f"D_fric_{a}"]]
    rates = ca.Function("rates", [X, U, Ev, Pv], [ca.jtimes(stored, X, rate), ca.jtimes(supplied, X, rate),
                                                  ca.jtimes(y[Y["E_g"]], X, rate), rate[S["W_g"]], rate[S["D_g"]]])
    levels = ca.Function("levels", [X, U, Ev, Pv], [stored, supplied, y[Y["E_g"]]])
    return rates, levels


def test_first_law_rate_identity_and_ground_dissipation():
    """At random states over the envelope (contact or not, stops, valves on both branches):
    ``E' = sum (H_in + Q_wall + W_stop - D_fric)' + W_h' + W_ext' + W_g'``, ``W_g' = -E_g' - D_g'`` and
    ``D_g' >= 0``."""
    model, _, _ = _setup()
    rates, _ = _energy_terms(model)
    contacts = 0
    for s, u, e, p in zip(*_random_inputs(300, seed=12)):
        dE, dS, dEg, Wg, Dg = (float(v) for v in rates(s, u, e, p))
        assert dE == pytest.approx(dS, rel=1e-9, abs=1e-9 * (abs(dE) + 1.0))
        assert Wg == pytest.approx(-dEg - Dg, rel=1e-12, abs=1e-12)
        assert Dg >= -1e-12 * (abs(Wg) + 1.0)
        contacts += dEg != 0.0
    assert contacts > 30  # the envelope's ground heights put the foot in contact often


def _simulate(model, substeps, steps=250, dt=1e-3):
    """The leg released at the posture with 3 kg on the foot just above the ground, valves driven by
    sines, a person on joint 2, a side push on the foot: it lands, slides and bounces on the ground."""
    _, rhs, init = _setup()
    par = leg_plant.numeric_parameters(model, m_p=3.0, k_h2=20.0, b_h2=0.5, dt=dt, F_coulomb=4.0)
    lin = mechanism.casadi_functions(mechanism.derive(mechanism.links_from_model(model["mechanism"])))
    foot_z = float(lin["leg_foot"](np.zeros(3))[0][2])
    par[[q.name for q in leg_plant.parameters(model)].index("z_g")] = foot_z - 0.004
    env = [0.0, 0.15, 0.0, 5.0, 0.0, 0.0]
    state = np.array(init(np.zeros(3), np.zeros(3), [3e5] * 3, 293.15, env, par)).ravel()
    X, U = ca.MX.sym("X", state.size), ca.MX.sym("U", 3)
    h = dt / substeps
    step = ca.Function("step", [X, U], [plant.rk4_steps(rhs, X, U, ca.DM(env), ca.DM(par), h, 1)])
    u_max = 5e-6
    t = np.arange(steps * substeps) * h
    u = np.vstack([0.6 * u_max * np.sin(2 * np.pi * 7 * t + ph) for ph in (0.0, 2.0, 4.0)])
    traj = np.array(step.mapaccum(steps * substeps)(state, u))
    return np.hstack([state[:, None], traj[:, substeps - 1::substeps]]), env, par


def test_first_law_closes_over_a_run_to_the_integrators_order():
    """Stored energy minus what the accumulators say entered stays constant along the run; its drift
    falls when the RK4 sub-step is halved (fourth order is lost at the contact's and the flows'
    kinks, so the ratio is at least 4, not 16)."""
    model, _, _ = _setup()
    _, levels = _energy_terms(model)
    S = _index(leg_plant.state_names(model))
    drifts = []
    for substeps in (10, 20):
        states, env, par = _simulate(model, substeps)
        lv = np.array([[float(v) for v in levels(s, np.zeros(3), env, par)] for s in states.T])
        residual = (lv[:, 0] - lv[0, 0]) - (lv[:, 1] - lv[0, 1])
        throughput = np.max(np.abs(lv[:, 1] - lv[0, 1]))
        assert throughput > 10.0  # joules moved through the ports (enthalpy, heat, friction, ground)
        assert np.max(states[S["D_g"]]) > 1e-3 and np.max(lv[:, 2]) > 1e-3  # it touched the ground
        drifts.append(np.max(np.abs(residual)))
    assert drifts[1] < 1e-6 * throughput
    assert drifts[0] / drifts[1] > 4.0, drifts


def test_init_state_is_at_rest_in_balance():
    model, rhs, init = _setup()
    rng = np.random.default_rng(13)
    mounts = sorted(transmission.mounts_from_model(model), key=lambda m: m.joint)
    for _ in range(20):
        q = np.array([rng.uniform(*m.joint_range()) * 0.8 for m in mounts])
        par = leg_plant.numeric_parameters(model, m_p=rng.uniform(0, 5), k_h2=rng.uniform(0, 30))
        env = [0.0, rng.uniform(-0.3, 0.3), 0.0, 0.0, 0.0, 0.0]
        s = init(q, np.zeros(3), [3e5] * 3, 293.15, env, par)
        rate = np.array(rhs(s, np.zeros(3), env, par)[0]).ravel()
        np.testing.assert_allclose(rate[3:6], 0.0, atol=1e-9)


def test_no_nan_or_inf_over_the_envelope():
    """The right-hand side at 2000 random points and a full 1 ms ``leg_plant_step`` (20 RK4 sub-steps)
    from 100 of them, with every parameter over its envelope, commands 20 % beyond ``u_max``."""
    model, rhs, _ = _setup()
    S, U, E, P = _random_inputs(2000, seed=14)
    rates, ys = rhs.map(2000)(S.T, U.T, E.T, P.T)
    assert np.all(np.isfinite(np.array(rates))) and np.all(np.isfinite(np.array(ys)))
    X, Uv, Ev, Pv = (ca.MX.sym(n, k) for n, k in (("X", S.shape[1]), ("U", 3), ("E", E.shape[1]), ("P", P.shape[1])))
    dt_index = [q.name for q in leg_plant.parameters(model)].index("dt")
    step = ca.Function("step", [X, Uv, Ev, Pv],
                       [plant.rk4_steps(rhs, X, Uv, Ev, Pv, Pv[dt_index] / plant.N_SUBSTEPS, plant.N_SUBSTEPS)])
    P[:100, dt_index] = 1e-3
    nxt = np.array(step.map(100)(S[:100].T, U[:100].T, E[:100].T, P[:100].T))
    assert np.all(np.isfinite(nxt))


def test_each_cylinder_follows_the_amplifier_plants_independent_reference():
    """Per cylinder, the chamber mass and temperature rates, the valve lag and the piston force equal
    tests/test_plant.py's reference right-hand side (THEORY §2/§3.3 written out in plain Python, no
    derive/ code) at ``x = x(q)``, ``x' = r q'`` and that cylinder's command: the wiring of joints,
    commands and chambers, and the mass balance ``m_i' = sum of the valve flows``. Valve mismatch, leaks
    and sensors off (the reference has none); the lag longer than a sub-step."""
    from test_plant import _reference_rhs

    model, rhs, _ = _setup()
    names = leg_plant.state_names(model)
    S, Pn = _index(names), _index([q.name for q in leg_plant.parameters(model)])
    mounts = sorted(transmission.mounts_from_model(model), key=lambda m: m.joint)
    tr = transmission.transmission_function(tuple(mounts), 3)
    off = ("dA_valve", "asym_valve", "curv_valve", "lap_valve", "A_leak_12", "A_leak_1", "A_leak_2", "f_pressure")
    states, us, envs, params = _random_inputs(60, seed=15)
    for s, u, e, p in zip(states, us, envs, params):
        for k in off:
            p[Pn[k]] = 0.0
        p[Pn["b_valve"]] = -1.0
        p[Pn["tau_valve"]] = max(p[Pn["tau_valve"]], 2e-3)
        p[Pn["dt"]] = 1e-3
        rate = np.array(rhs(s, u, e, p)[0]).ravel()
        x, r, _ = (np.array(v).ravel() for v in tr(s[:3]))
        pd = {k: p[Pn[k]] for k in ("dPs", "tau_valve", "r_lam", "h_wall", "b_visc", "F_coulomb", "v_coulomb",
                                     "k_stop", "b_stop")}
        pd.update(k_h=0.0, b_h=0.0, dM=0.0)
        for i, a in enumerate(ACTUATORS):
            rig = leg_plant.cylinder_rig(model, a)
            cs = [x[i], r[i] * s[3 + i]] + [s[S[f"{k}_{a}"]] for k in ("m1", "T1", "m2", "T2", "u_valve")]
            ref = _reference_rhs(rig, cs, u[i], 0.0, pd)
            got = [rate[S[f"{k}_{a}"]] for k in ("m1", "T1", "m2", "T2", "u_valve")]
            np.testing.assert_allclose(got, ref[2:], rtol=1e-9, atol=1e-12)


def test_mass_is_conserved_exactly_with_closed_valves():
    """Valves closed, no leaks: the chamber masses do not change by a single bit over a run in which the
    leg moves under gravity, the person and the ground."""
    model, rhs, init = _setup()
    S = _index(leg_plant.state_names(model))
    par = leg_plant.numeric_parameters(model, m_p=2.0, k_h2=10.0, z_g=-0.08, tau_valve=0.0)
    env = [0.1, -0.2, 0.2, 0.0, 0.0, 0.0]
    state = np.array(init(np.zeros(3), [0.5, -0.5, 1.0], [3e5] * 3, 293.15, env, par)).ravel()
    X = ca.MX.sym("X", state.size)
    step = ca.Function("step", [X], [plant.rk4_steps(rhs, X, ca.DM.zeros(3), ca.DM(env), ca.DM(par), 5e-5, 1)])
    traj = np.array(step.mapaccum(4000)(state))
    for a in ACTUATORS:
        for k in ("m1", "m2", "H_in"):
            assert np.all(traj[S[f"{k}_{a}"]] == state[S[f"{k}_{a}"]]), (a, k)
    assert np.ptp(traj[S["q2"]]) > 5e-3 and np.ptp(traj[S["q3"]]) > 5e-3  # it moved, on its air springs


@pytest.mark.parametrize("f_force", [0.0, 40.0])
def test_joint_torque_sensor_is_first_order(f_force):
    """The person's torque on joint 2 as its sensor reads it (THEORY §8's force sensor): ideal at
    ``f = 0``; at 40 Hz the response to a step of the person's intent, with the leg held by its closed
    valves, lags the truth as ``s' = 2 pi f (tau_h - s)`` (the sensor's state integrated here from the
    plant's own truth output)."""
    model, rhs, init = _setup()
    Y = _index(leg_plant.output_names(model))
    par = leg_plant.numeric_parameters(model, k_h2=30.0, b_h2=0.2, f_force=f_force, tau_valve=0.0)
    env0, env1 = [0.0] * 6, [0.0, 0.2, 0.0, 0.0, 0.0, 0.0]
    state = np.array(init(np.zeros(3), np.zeros(3), [3e5] * 3, 293.15, env0, par)).ravel()
    X = ca.MX.sym("X", state.size)
    h = 5e-5
    step = ca.Function("step", [X], [plant.rk4_steps(rhs, X, ca.DM.zeros(3), ca.DM(env1), ca.DM(par), h, 1)])
    traj = np.hstack([state[:, None], np.array(step.mapaccum(400)(state))])
    ys = np.array(rhs.map(traj.shape[1])(traj, np.zeros((3, traj.shape[1])), np.tile(env1, (traj.shape[1], 1)).T,
                                         np.tile(par, (traj.shape[1], 1)).T)[1])
    true, sensed = ys[Y["tau_h2_true"]], ys[Y["tau_h2"]]
    assert true[1] > 5.0  # the step: 30 N m/rad x 0.2 rad
    if f_force == 0.0:
        np.testing.assert_array_equal(sensed, true)
        return
    s = traj[_index(leg_plant.state_names(model))["tau_h2_sensor"], 0]
    assert s == 0.0 and sensed[0] == 0.0  # it started at the truth before the step
    w = 2 * np.pi * f_force
    expected = [s]
    for k in range(len(true) - 1):  # exact first-order hold over each sub-step, truth linear in between
        a = math.exp(-w * h)
        slope = (true[k + 1] - true[k]) / h
        s = true[k + 1] - slope / w + (s - true[k] + slope / w) * a
        expected.append(s)
    np.testing.assert_allclose(sensed, expected, rtol=0, atol=1e-6 * np.max(np.abs(true)))
    assert sensed[int(1 / (w * h))] < 0.7 * true[int(1 / (w * h))]  # one time constant: about 63 %
