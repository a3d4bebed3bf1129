"""The truth plant with a supply reservoir and two 3/2 valves (derive/reservoir_plant.py, THEORY §9),
evaluated on the generated C of hpa_im_iso (3/2 pair) and hpa_rs_iso (5/3 valve)."""
import math

import numpy as np
import pytest

from conftest import ROOT
from derive import reservoir_plant
from derive.modelfile import load_model
from derive.plant import Rig
from runtime import load


@pytest.fixture(scope="module", params=("hpa_im_iso", "hpa_rs_iso"))
def setup(request):
    model = load_model(ROOT / "models" / f"{request.param}.toml")
    return model, load(request.param, "double")


def _params(model, **values):
    names = [q.name for q in reservoir_plant.parameters(model)]
    p = np.array([q.default for q in reservoir_plant.parameters(model)])
    for k, v in values.items():
        p[names.index(k)] = v
    return p, names


def _run(compiled, state, u, params, steps, env=(0.05, 0.0)):
    S = [state]
    Y = []
    for _ in range(steps):
        out = compiled.plant_step(state=S[-1], u_cmd=u, env=env, params=params)
        S.append(np.asarray(out["next_state"], dtype=float))
        Y.append(np.asarray(out["y"], dtype=float))
    return np.array(S), np.array(Y)


def _drain(model, compiled, **extra):
    """Valves driving chamber 1 from the supply and venting chamber 2, with a leak from chamber 1 to
    ambient so that air keeps flowing out of the reservoir; a stiff person (1e5 N/m) holds the load
    off the end stops (their damper's force step costs RK4 its order, tests/test_plant.py)."""
    rig = Rig.from_model(model)
    params, names = _params(model, A_leak_1=2 * rig.u_max, h_wall=30.0, k_h=1e5, b_h=200.0, dPs=4e6, **extra)
    state = np.asarray(compiled.plant_init(x=0.05, xdot=0.0, P2=2e5, T=293.15, env=(0.05, 0.0),
                                           params=params)["state"], dtype=float)
    u = [rig.u_max, -rig.u_max] if reservoir_plant.is_pair(model) else [rig.u_max]
    return rig, params, names, state, u


def test_mass_and_first_law_balance_of_reservoir_and_chambers(setup):
    """``m1 + m2 + m_r - M_amb`` constant, and ``E_mech + sum m_i Cv T_i + m_r Cv T_r`` changes by
    ``(H_in - H_sup) + Q_wall + Q_res + W_h + W_env + W_stop - D_fric - Po Ap (x - x0)``, to round-off
    and RK4 error, over a run that drains the reservoir by a few bar (regulator wide open)."""
    model, compiled = setup
    rig, params, names, state, u = _drain(model, compiled, hA_res=5.0)
    S, Y = _run(compiled, state, u, params, steps=1500)
    i = {n: k for k, n in enumerate(reservoir_plant.state_names(model))}
    assert np.all(np.isfinite(S))
    assert S[0, i["m_r"]] - S[-1, i["m_r"]] > 0.2 * S[0, i["m_r"]]  # a real blow-down
    mass = S[:, i["m1"]] + S[:, i["m2"]] + S[:, i["m_r"]] - S[:, i["M_amb"]]
    assert np.max(np.abs(mass - mass[0])) < 1e-12 * mass[0]
    M = rig.M
    energy = (0.5 * M * S[:, i["xdot"]] ** 2 + rig.Cv * (S[:, i["m1"]] * S[:, i["T1"]] + S[:, i["m2"]] * S[:, i["T2"]]
                                                          + S[:, i["m_r"]] * S[:, i["T_r"]]))
    accounted = (S[:, i["H_in"]] - S[:, i["H_sup"]] + S[:, i["Q_wall"]] + S[:, i["Q_res"]] + S[:, i["W_h"]]
                 + S[:, i["W_env"]] + S[:, i["W_stop"]] - S[:, i["D_fric"]] - rig.Po * rig.Ap * (S[:, i["x"]] - S[0, i["x"]]))
    residual = (energy - energy[0]) - accounted
    scale = rig.Cv * S[0, i["m_r"]] * S[0, i["T_r"]]
    assert np.max(np.abs(residual)) < 1e-9 * scale, np.max(np.abs(residual)) / scale
    assert S[-1, i["Q_res"]] > 0  # the expanding gas cooled and takes heat from the wall


def test_adiabatic_blow_down_follows_the_isentrope(setup):
    """With no wall heat transfer the gas left in the vessel expands reversibly, whatever the flow:
    ``T_r = T_r0 (P_r/P_r0)^((gamma-1)/gamma)`` and ``m_r = m_r0 (P_r/P_r0)^(1/gamma)`` (closed form)."""
    model, compiled = setup
    rig, params, names, state, u = _drain(model, compiled, hA_res=0.0)
    S, Y = _run(compiled, state, u, params, steps=1500)
    i = {n: k for k, n in enumerate(reservoir_plant.state_names(model))}
    y = {n: k for k, n in enumerate(reservoir_plant.output_names(model))}
    gamma = rig.Cp / rig.Cv
    P0, T0, m0 = float(model["supply"]["charge_pressure"]), S[0, i["T_r"]], S[0, i["m_r"]]
    P_r = Y[:, y["P_r"]]
    assert P_r[-1] < 0.7 * P0
    T_closed = T0 * (P_r / P0) ** ((gamma - 1) / gamma)
    m_closed = m0 * (P_r / P0) ** (1 / gamma)
    assert np.max(np.abs(S[1:, i["T_r"]] - T_closed) / T_closed) < 1e-9
    assert np.max(np.abs(S[1:, i["m_r"]] - m_closed) / m_closed) < 1e-9
    cooled = T0 - S[-1, i["T_r"]]
    assert cooled > 20.0
    # and with a strong wall (1e4 W/K) the vessel stays within 0.5 % of that cooling of ambient
    rig, params, names, state, u = _drain(model, compiled, hA_res=1e4)
    S, _ = _run(compiled, state, u, params, steps=1500)
    assert np.max(np.abs(S[:, i["T_r"]] - rig.To)) < 0.005 * cooled


def test_regulator_and_exergy(setup):
    """``P_sup = min(P_set, P_r)`` is the supply pressure output ``Ps``; ``X_r`` is THEORY §9's exergy
    (zero at ambient, positive when charged)."""
    model, compiled = setup
    rig = Rig.from_model(model)
    y = {n: k for k, n in enumerate(reservoir_plant.output_names(model))}
    n_u = 2 if reservoir_plant.is_pair(model) else 1
    for P_res0, dPs in ((8e5, 0.0), (4e5, 0.0), (8e5, 3e5)):
        params, names = _params(model, P_res0=P_res0, dPs=dPs, dt=0.0)
        state = compiled.plant_init(x=0.05, xdot=0.0, P2=2e5, T=293.15, env=(0.05, 0.0), params=params)["state"]
        out = np.asarray(compiled.plant_step(state=state, u_cmd=[0.0] * n_u, env=(0.05, 0.0), params=params)["y"])
        assert out[y["P_r"]] == pytest.approx(P_res0, rel=1e-12)
        assert out[y["Ps"]] == pytest.approx(min(rig.Ps + dPs, P_res0), rel=1e-12)
        m = P_res0 * 1e-3 / (rig.R * 293.15)
        X = m * (rig.Po * (rig.R * 293.15 / P_res0 - rig.R * rig.To / rig.Po) + rig.To * rig.R * math.log(P_res0 / rig.Po))
        assert out[y["X_r"]] == pytest.approx(X, rel=1e-10)
    params, _ = _params(model, P_res0=rig.Po, T_res0=rig.To, dt=0.0)
    state = compiled.plant_init(x=0.05, xdot=0.0, P2=2e5, T=293.15, env=(0.05, 0.0), params=params)["state"]
    out = np.asarray(compiled.plant_step(state=state, u_cmd=[0.0] * n_u, env=(0.05, 0.0), params=params)["y"])
    assert abs(out[y["X_r"]]) < 1e-12


def test_each_3_2_valve_meters_its_own_chamber():
    """u1 > 0 fills chamber 1 only; u2 < 0 vents chamber 2 only; closed valves leave the masses alone."""
    model = load_model(ROOT / "models" / "hpa_im_iso.toml")
    compiled = load("hpa_im_iso", "double")
    rig = Rig.from_model(model)
    i = {n: k for k, n in enumerate(reservoir_plant.state_names(model))}
    params, names = _params(model, tau_valve=0.0, k_h=0.0, b_h=0.0)
    state = np.asarray(compiled.plant_init(x=0.05, xdot=0.0, P2=2e5, T=293.15, env=(0.05, 0.0),
                                           params=params)["state"], dtype=float)
    for u, d1, d2 in (([rig.u_max, 0.0], 1, 0), ([0.0, -rig.u_max], 0, -1), ([-rig.u_max, 0.0], -1, 0),
                      ([0.0, rig.u_max], 0, 1), ([0.0, 0.0], 0, 0)):
        nxt = np.asarray(compiled.plant_step(state=state, u_cmd=u, env=(0.05, 0.0), params=params)["next_state"])
        for name, sign in (("m1", d1), ("m2", d2)):
            change = nxt[i[name]] - state[i[name]]
            assert np.sign(change) == sign if sign else abs(change) < 1e-15, (u, name, change)
