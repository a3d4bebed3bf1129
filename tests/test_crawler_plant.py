"""The leg family's truth plant (derive/crawler_plant.py): the leg of derive/leg_plant.py with the PHANToM.

- ``plant_init`` puts the leg at rest in torque balance and the master at rest at the leg's posture mapped
  (``q + home``), every accumulator at zero;
- the master's first law closes along a run with its motors, the operator and its joint stops acting:
  ``1/2 q_m'^T M_m q_m'`` changes by ``W_op + W_motor - D_m + W_stop_master`` to the integrator's order;
- the drag acts only while the foot touches the ground, against the foot's horizontal motion, and its
  work is in ``W_ext`` (the leg's external work).

The generated C is what is run (runtime.library), with the plant's own parameter names.
"""
from __future__ import annotations

import numpy as np
import pytest

from derive import crawler_plant
from runtime.library import load
from runtime.scenarios import read_manifest

MODEL = "leg_iso"


def _plant():
    lib = load(MODEL)
    step, init = lib["plant_step"], lib["plant_init"]
    ports = {p.name: p for p in step.input_ports}
    return lib, step, init, ports


def _params(ports, **changes):
    names = ports["params"].elements
    values = dict(zip(names, ports["params"].defaults))
    unknown = set(changes) - set(values)
    assert not unknown, unknown
    values.update(changes)
    return np.array([values[n] for n in names]), list(names)


def _run(step, state, u, env, params, n):
    out = {p.name: p for p in step.output_ports}
    s_names, y_names = out["next_state"].elements, out["y"].elements
    rows_s, rows_y = [], []
    for k in range(n):
        o = step(state=state, u_cmd=u(k), env=env(k), params=params)
        state = np.asarray(o["next_state"])
        rows_s.append(state)
        rows_y.append(np.asarray(o["y"]))
    return np.array(rows_s), np.array(rows_y), list(s_names), list(y_names)


def test_init_is_at_rest_with_the_master_at_the_mapped_posture():
    _, step, init, ports = _plant()
    params, p_names = _params(ports, dt=1e-3)
    env = np.zeros(ports["env"].size)
    q = np.array([0.1, -0.2, 0.15])
    state = np.asarray(init(q1=q[0], q2=q[1], q3=q[2], P2=3e5, T=293.15, env=env, params=params)["state"])
    names = list(ports["state"].elements)
    home = np.array(read_manifest(MODEL)["system"]["master"]["home"])
    for j in range(3):
        assert state[names.index(f"q{j + 1}")] == q[j]
        assert state[names.index(f"qm{j + 1}")] == pytest.approx(q[j] + home[j], abs=1e-15)
        assert state[names.index(f"qmd{j + 1}")] == 0.0 and state[names.index(f"qd{j + 1}")] == 0.0
    for acc in ("W_op", "W_motor", "D_m", "W_stop_master", "W_h", "W_ext", "W_g", "D_g"):
        assert state[names.index(acc)] == 0.0
    # at rest: one short step with the valves closed leaves the leg and the master (almost) still
    s, y, s_names, y_names = _run(step, state, lambda k: np.zeros(ports["u_cmd"].size), lambda k: env, params, 5)
    for j in range(3):
        assert abs(y[-1, y_names.index(f"qd{j + 1}")]) < 1e-3
        assert y[-1, y_names.index(f"qmd{j + 1}")] == 0.0


@pytest.mark.parametrize("h", (1e-3, 5e-4))
def test_the_masters_first_law_closes_to_the_integrators_order(h):
    """Motors (sines), the operator (a spring towards a moving intent) and a stop (the intent drives joint
    2 past the master's stop): the master's kinetic energy against its accumulators."""
    _, step, init, ports = _plant()
    params, p_names = _params(ports, dt=h, k_op1=5.0, k_op2=5.0, k_op3=5.0, b_op1=0.1, b_op2=0.1, b_op3=0.1,
                              b_m=0.01)
    e_names = list(ports["env"].elements)
    n = int(round(1.0 / h))
    t = np.arange(n) * h

    def env(k):
        e = np.zeros(len(e_names))
        e[e_names.index("q_op1")] = 0.3 * np.sin(2 * np.pi * t[k])
        e[e_names.index("q_op2")] = 1.5 * np.sin(np.pi * t[k])  # past the stop (the leg's travel + 0.1 rad)
        e[e_names.index("q_op3")] = -0.2 * np.sin(3 * np.pi * t[k])
        return e

    u_names = list(ports["u_cmd"].elements)

    def u(k):
        v = np.zeros(len(u_names))
        for j in (1, 2, 3):
            v[u_names.index(f"tau_m{j}")] = 0.5 * np.sin(2 * np.pi * (j + 1) * t[k])
        return v

    state = np.asarray(init(q1=0.0, q2=0.0, q3=0.0, P2=3e5, T=293.15, env=env(0), params=params)["state"])
    s, y, s_names, y_names = _run(step, state, u, env, params, n)
    E = y[:, y_names.index("E_mech_master")]
    books = sum(s[:, s_names.index(k)] for k in ("W_op", "W_motor", "W_stop_master")) - s[:, s_names.index("D_m")]
    residual = np.max(np.abs(E - books))
    scale = np.max(np.abs(books)) + np.max(E)
    assert scale > 0.05  # the master moved and the stop was hit
    assert np.max(s[:, s_names.index("W_stop_master")]) != 0.0 or np.min(s[:, s_names.index("W_stop_master")]) != 0.0
    assert residual <= 1e-6 * scale, (residual, scale)


def test_drag_acts_only_in_contact_and_against_the_foot():
    _, step, init, ports = _plant()
    params, p_names = _params(ports, dt=1e-3, z_g=-0.075, drag=5.0, mu_g=0.0, k_h1=5.0)
    e_names = list(ports["env"].elements)
    n = 1500
    t = np.arange(n) * 1e-3

    def env(k):  # the person on site swings the hip while the foot rests on the ground
        e = np.zeros(len(e_names))
        e[e_names.index("q_h1")] = 0.2 * np.sin(2 * np.pi * t[k])
        return e

    state = np.asarray(init(q1=0.0, q2=-0.03, q3=0.0, P2=3e5, T=293.15, env=env(0), params=params)["state"])
    s, y, s_names, y_names = _run(step, state, lambda k: np.zeros(ports["u_cmd"].size), env, params, n)
    contact = y[:, y_names.index("contact")] > 0.5
    drag = y[:, [y_names.index("F_drag_x"), y_names.index("F_drag_y")]]
    assert np.any(contact)
    assert np.all(drag[~contact] == 0.0)
    assert np.max(np.linalg.norm(drag, axis=1)) <= 5.0 + 1e-12
    assert s[-1, s_names.index("W_ext")] < 0.0  # the drag took energy out of the leg


def test_master_parameters_follow_the_model_file():
    from derive import modelfile
    from derive.generate import MODELS_DIR

    model = modelfile.load_model(MODELS_DIR / f"{MODEL}.toml", note=None)
    p = {q.name: q.default for q in crawler_plant.master_parameters(model)}
    assert p["m_master"] == model["master"]["mass"]
    assert p["tau_max"] == pytest.approx(model["master"]["force_limit"] * 0.215)
    vec = crawler_plant.numeric_parameters(model, k_op1=3.0)
    names = [q.name for q in crawler_plant.parameters(model)]
    assert vec[names.index("k_op1")] == 3.0 and vec[names.index("m_master")] == model["master"]["mass"]
    with pytest.raises(KeyError):
        crawler_plant.numeric_parameters(model, k_op4=1.0)
