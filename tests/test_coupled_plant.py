"""The truth plant of several actuators (derive/coupled_plant.py) [THEORY §3.3, §7; R]."""
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from derive import coupled_plant as cp
from derive import plant
from derive.modelfile import load_model

ROOT = Path(__file__).resolve().parent.parent


def _model(name):
    return load_model(ROOT / "models" / f"{name}.toml")


def _defaults(model):
    return {q.name: q.default for q in cp.parameters(model)}


def _vec(d, names):
    return np.array([d[n] for n in names], dtype=float)


def _random_state(rng, model, names):
    s = {}
    for a in cp.actuator_order(model):
        env = plant.operating_envelope(model.rig(a))["state"]
        s.update({f"{n}_{a}": rng.uniform(*env[n]) for n in plant.STATE})
    if model["master"]["kind"] == "electric":
        s.update({"x_master": rng.uniform(0.02, 0.08), "xdot_master": rng.uniform(-0.3, 0.3), "W_h_master": 0.0,
                  "W_stop_master": 0.0, "Fh_sensor_master": 0.0})
    for load in cp.coupled_loads(model):
        s.update({f"x_{load}": rng.uniform(0.04, 0.06), f"xdot_{load}": rng.uniform(-0.3, 0.3), f"W_env_{load}": 0.0})
    return _vec(s, names)


@pytest.mark.parametrize("name", ["tele_iso", "tele_plate4"])
def test_each_block_is_the_single_actuator_plant(name):
    """Every actuator's rates and outputs are derive/plant.py's for that rig, with its own parameters
    and the coupling force as its external force (so the plant's physics is written once)."""
    model = _model(name)
    s_names, y_names, e_names = cp._names(model)
    rhs = cp.rhs_function(model)
    p = _defaults(model)
    p.update(k_h=250.0, b_h=15.0, dM=0.2, h_wall=30.0, F_coulomb=3.0)
    rng = np.random.default_rng(1)
    for _ in range(20):
        X = _random_state(rng, model, s_names)
        U = rng.uniform(-5e-6, 5e-6, len(cp.actuator_order(model)))
        E = rng.uniform(-5.0, 5.0, len(e_names))
        E[0] = 0.05
        rate, y = (np.array(v).ravel() for v in rhs(X, U, E, _vec(p, [q.name for q in cp.parameters(model)])))
        s = dict(zip(s_names, X))
        for i, a in enumerate(cp.actuator_order(model)):
            rig = model.rig(a)
            single = plant.rhs_function(rig)
            own = {q.name: p.get(q.name, q.default) for q in plant.parameters(rig)}
            coupled = {c["load"]: n for n, c in cp.couplings(model).items() if c["actuator"] == a}
            own.update(k_h=p["k_h"] if i == 0 else 0.0, b_h=p["b_h"] if i == 0 else 0.0,
                       dM=0.0 if (i == 0 or coupled) else p["dM"],
                       x_wall=p[f"x_wall_{a}"], k_wall=p[f"k_wall_{a}"], b_wall=p[f"b_wall_{a}"])
            F = E[e_names.index(f"F_ext_{a}")]
            for load, c in coupled.items():
                F += (p[f"k_c_{c}"] * (s[f"x_{load}"] - s[f"x_{a}"])
                      + p[f"b_c_{c}"] * (s[f"xdot_{load}"] - s[f"xdot_{a}"]))
            r1, y1 = (np.array(v).ravel() for v in single(
                [s[f"{n}_{a}"] for n in plant.STATE], U[i], [E[0] if i == 0 else 0.0, F],
                [own[q.name] for q in plant.parameters(rig)]))
            mine = np.array([rate[s_names.index(f"{n}_{a}")] for n in plant.STATE])
            assert np.allclose(mine, r1, rtol=1e-12, atol=1e-15), a
            for k, n in enumerate(plant.OUTPUTS):
                key = n if n in ("Fh", "Fh_true") and i == 0 else f"{n}_{a}"
                if key in y_names:
                    assert y[y_names.index(key)] == pytest.approx(y1[k], rel=1e-12, abs=1e-15), (a, n)


def test_couplings_conserve_momentum():
    """The springs are internal to slaves + plate: with friction, stops, walls and the valves'
    forces aside, ``sum_j M_j xs_j'' + Mp xp''`` is the sum of the actuator forces."""
    model = _model("tele_plate4")
    s_names, y_names, e_names = cp._names(model)
    rhs = cp.rhs_function(model)
    p = _defaults(model)
    p.update(b_visc=0.0, F_coulomb=0.0, k_stop=0.0, b_stop=0.0)
    rng = np.random.default_rng(2)
    slaves = cp.actuator_order(model)[1:]
    for _ in range(20):
        X = _random_state(rng, model, s_names)
        rate, y = (np.array(v).ravel() for v in rhs(X, np.zeros(5), np.zeros(len(e_names)),
                                                   _vec(p, [q.name for q in cp.parameters(model)])))
        momentum_rate = sum(model.rig(a)["load"]["mass"] * rate[s_names.index(f"xdot_{a}")] for a in slaves)
        momentum_rate += model.loads["plate"]["mass"] * rate[s_names.index("xdot_plate")]
        forces = sum(y[y_names.index(f"Fa_{a}")] for a in slaves)
        assert momentum_rate == pytest.approx(forces, rel=1e-9, abs=1e-9)
        coupling = sum(y[y_names.index(f"Fe_{a}")] for a in slaves)  # the springs' force on the slaves
        assert abs(coupling) > 1e-3  # the test is not of relaxed springs


@pytest.mark.parametrize("name", ["tele_iso", "tele_electric", "tele_plate4"])
def test_init_state_is_at_rest_in_force_balance(name):
    model = _model(name)
    s_names, _, e_names = cp._names(model)
    rhs = cp.rhs_function(model)
    init = cp.init_function(model, rhs)
    p = _vec(_defaults(model), [q.name for q in cp.parameters(model)])
    E = np.zeros(len(e_names))
    E[0] = 0.06  # the person pulls towards 60 mm
    X = np.array(init(0.05, 0.0, 3e5, 293.15, E, p)).ravel()
    n_u = len(cp.actuator_order(model)) + (model["master"]["kind"] == "electric")
    rate = np.array(rhs(X, np.zeros(n_u), E, p)[0]).ravel()
    for n in s_names:
        if n.startswith("xdot_") and not (model["master"]["kind"] == "electric" and n == "xdot_master"):
            assert abs(rate[s_names.index(n)]) < 1e-9, n  # every pneumatic actuator and load balanced
