"""Truth plant of several actuators: a master, N slave cylinders, their loads and couplings [THEORY §3.3, §7; R].

Each pneumatic actuator is derive/plant.py's truth model, unchanged (real upstream temperatures,
wall heat transfer, friction, end stops, valve lag, the true valve's mismatch, sensor lags, its
energy accumulators), with its own state block, valve command and parameters. The blocks are
coupled only through each load's external force ``F_ext``: a released load, and the couplings of
the model file (``[couplings.<name>]``): a coupled load ``Mc`` (a plate carried by several slaves)
on spring-dampers to each slave it is coupled to::

    F_j  = k_c (x_c - x_j) + b_c (x_c' - x_j')                 (on slave j, towards the load)
    (Mc + dM) x_c'' = -sum_j F_j + F_wall(x_c) + F_ext,c       (the load's own wall: a surface it is set down on)

The coupled load and its springs are environment of the slaves' ports (THEORY §7 "the couplings
and the load belong to the environment ports"): each slave's ``W_env`` accumulates the work of
``F_j`` on it. The person acts at the master's port only (``k_h``, ``b_h``, intent ``x_h``).

An **electric master** is a mass ``Mm`` driven by the commanded force (limited to the master's
``force_limit``), the person and spring-damper end stops at ``0`` and ``range``::

    Mm xm'' = sat(F_cmd) + Fh + F_stop,     accumulators W_h = int Fh xm',  W_stop = int F_stop xm'

Everything is integrated by one RK4 (``plant_step``: ``N_SUBSTEPS`` sub-steps of ``dt/N_SUBSTEPS``).
The runtime weights each port's storage and supply as the manifest's ``system`` block says (by
``rho`` at the master, THEORY §7).
"""
from __future__ import annotations

import casadi as ca

from . import plant
from .plant import N_SUBSTEPS, rk4_steps
from .spec import FunctionSpec, Port

TAKES_SYSTEM = True  # derive/catalog.py passes the whole model
PORT_KEYS = ("dM", "k_h", "b_h", "x_wall", "k_wall", "b_wall")  # set per actuator, not shared
MEAS = ("x", "xdot", "P1", "P2")
ELECTRIC_STATE = ("x", "xdot", "W_h", "W_stop", "Fh_sensor")
COUPLED_STATE = ("x", "xdot", "W_env")
COUPLING_PARAMS = ("k_c", "b_c")


def _master(model):
    m = model["master"]
    return m["actuator"] if m["kind"] == "pneumatic" else None


def actuator_order(model) -> list[str]:
    """The pneumatic actuators, master first (the controller's order, derive/teleoperator.py)."""
    master = _master(model)
    return ([master] if master else []) + [a for a in model.actuators if a != master]


def electric_range(model) -> float:
    """An electric master's travel: the first slave's stroke."""
    return float(model.rig(actuator_order(model)[0])["cylinder"]["stroke"])


def couplings(model) -> dict[str, dict]:
    """The model file's ``[couplings.<name>]``: one spring-damper each, between a load and a slave."""
    return model.data.get("couplings", {})


def coupled_loads(model) -> dict[str, list[str]]:
    """Load name -> the couplings that hold it (loads that no actuator moves directly)."""
    out: dict[str, list[str]] = {}
    for name, c in couplings(model).items():
        out.setdefault(c["load"], []).append(name)
    return out


def _names(model):
    acts = actuator_order(model)
    electric = model["master"]["kind"] == "electric"
    state, y_first, y_rest, env = [], [], [], ["x_h"]
    if electric:
        state += [f"{n}_master" for n in ELECTRIC_STATE]
        y_first += ["x_master", "xdot_master", "Fh"]
        y_rest += ["Fa_master", "E_mech_master", "Fh_true"]
        env.append("F_ext_master")
    for i, a in enumerate(acts):
        state += [f"{n}_{a}" for n in plant.STATE]
        y_first += [f"{n}_{a}" for n in MEAS]
        if i == 0 and not electric:
            y_first.append("Fh")
        y_rest += [f"{n}_{a}" for n in plant.OUTPUTS if n not in MEAS + ("Fh", "Fh_true")]
        if i == 0 and not electric:
            y_rest.append("Fh_true")
        env.append(f"F_ext_{a}")
    for load in coupled_loads(model):
        state += [f"{n}_{load}" for n in COUPLED_STATE]
        y_rest += [f"x_{load}", f"xdot_{load}", f"Fe_{load}"]
        env.append(f"F_ext_{load}")
    return state, y_first + y_rest, env


def parameters(model) -> tuple[plant.PlantParameter, ...]:
    """``plant_step`` parameters: derive/plant.py's shared ones (of the first actuator), then per
    port the mass mismatch, the person (master) and a wall, then per coupling its spring."""
    acts = actuator_order(model)
    base = plant.parameters(model.rig(acts[0]))
    shared = [q for q in base if q.name not in PORT_KEYS]
    out = list(shared)
    out += [plant.PlantParameter("k_h", "N/m", "person's stiffness towards the intent x_h (master)", 300.0),
            plant.PlantParameter("b_h", "N s/m", "person's damping (master)", 20.0),
            plant.PlantParameter("dM", "kg", "load-mass mismatch added to every slave's load (to the coupled load "
                                 "when there is one)", 0.0)]
    ports = (["master"] if model["master"]["kind"] == "electric" else []) + acts + list(coupled_loads(model))
    for p in ports:
        out += [plant.PlantParameter(f"x_wall_{p}", "m", f"wall position at {p}: blocks motion towards +x", 1.0),
                plant.PlantParameter(f"k_wall_{p}", "N/m", f"wall stiffness at {p}", 0.0),
                plant.PlantParameter(f"b_wall_{p}", "N s/m", f"wall damping at {p}", 0.0)]
    for name, c in couplings(model).items():
        out += [plant.PlantParameter(f"k_c_{name}", "N/m", f"stiffness of coupling {name} ({c['load']} to "
                                     f"{c['actuator']})", float(c["stiffness"])),
                plant.PlantParameter(f"b_c_{name}", "N s/m", f"damping of coupling {name}", float(c["damping"]))]
    return tuple(out)


def rhs_function(model) -> ca.Function:
    """``rhs(state, u_cmd, env, params) -> (state_rate, y)`` of the whole system."""
    acts = actuator_order(model)
    electric = model["master"]["kind"] == "electric"
    s_names, y_names, e_names = _names(model)
    params = parameters(model)
    p_names = [q.name for q in params]
    n_u = len(acts) + (1 if electric else 0)
    X = ca.SX.sym("state", len(s_names))
    U = ca.SX.sym("u_cmd", n_u)
    E = ca.SX.sym("env", len(e_names))
    Pv = ca.SX.sym("params", len(p_names))
    s = {n: X[k] for k, n in enumerate(s_names)}
    env = {n: E[k] for k, n in enumerate(e_names)}
    p = {n: Pv[k] for k, n in enumerate(p_names)}
    coupled_to = {c["actuator"]: c["load"] for c in couplings(model).values()}
    rates, y = {}, {}

    # coupling forces on each slave (towards its load) from the current state
    F_couple, F_on_load = {}, {}
    for name, c in couplings(model).items():
        load, a = c["load"], c["actuator"]
        F = (p[f"k_c_{name}"] * (s[f"x_{load}"] - s[f"x_{a}"])
             + p[f"b_c_{name}"] * (s[f"xdot_{load}"] - s[f"xdot_{a}"]))
        F_couple[a] = F_couple.get(a, 0.0) + F
        F_on_load[load] = F_on_load.get(load, 0.0) - F

    u_index = 0
    if electric:
        limit = float(model["master"]["force_limit"])
        Mm = float(model["master"]["mass"])
        x, v = s["x_master"], s["xdot_master"]
        F = ca.fmin(ca.fmax(U[0], -limit), limit)
        Fh = p["k_h"] * (env["x_h"] - x) - p["b_h"] * v
        F_stop = plant.end_stop_force(x, v, electric_range(model), p["k_stop"], p["b_stop"])
        Fe = plant.wall_force(x, v, p["x_wall_master"], p["k_wall_master"], p["b_wall_master"]) + env["F_ext_master"]
        h_sub = p["dt"] / N_SUBSTEPS
        w = 2 * ca.pi * ca.fmax(p["f_force"], 0.0)
        ideal = ca.logic_or(w <= 0, w * h_sub > 1)
        rates.update({"x_master": v, "xdot_master": (F + Fh + F_stop + Fe) / Mm, "W_h_master": Fh * v,
                      "W_stop_master": (F_stop + Fe) * v,
                      "Fh_sensor_master": (Fh - s["Fh_sensor_master"]) * ca.fmin(w, 1 / ca.fmax(h_sub, 1e-9))})
        y.update({"x_master": x, "xdot_master": v, "Fh": ca.if_else(ideal, Fh, s["Fh_sensor_master"]),
                  "Fa_master": F, "E_mech_master": 0.5 * Mm * v * v, "Fh_true": Fh})
        u_index = 1

    for i, a in enumerate(acts):
        rig = model.rig(a)
        rhs = plant.rhs_function(rig)
        own = [q.name for q in plant.parameters(rig)]
        is_master = i == 0 and not electric
        load = coupled_to.get(a)
        port_values = {"dM": 0.0 if (is_master or load) else p["dM"],
                       "k_h": p["k_h"] if is_master else 0.0, "b_h": p["b_h"] if is_master else 0.0,
                       "x_wall": p[f"x_wall_{a}"], "k_wall": p[f"k_wall_{a}"], "b_wall": p[f"b_wall_{a}"]}
        p_a = ca.vertcat(*[port_values[n] if n in port_values else p[n] for n in own])
        F_ext = env[f"F_ext_{a}"] + (F_couple[a] if a in F_couple else 0.0)
        e_a = ca.vertcat(env["x_h"] if is_master else 0.0, F_ext)
        X_a = ca.vertcat(*[s[f"{n}_{a}"] for n in plant.STATE])
        rate_a, y_a = rhs(X_a, U[u_index + i], e_a, p_a)
        for k, n in enumerate(plant.STATE):
            rates[f"{n}_{a}"] = rate_a[k]
        for k, n in enumerate(plant.OUTPUTS):
            if n in ("Fh", "Fh_true"):
                if is_master:
                    y[n] = y_a[k]
                continue
            y[f"{n}_{a}"] = y_a[k]

    for load in coupled_loads(model):
        M = float(model.loads[load]["mass"]) + p["dM"]
        x, v = s[f"x_{load}"], s[f"xdot_{load}"]
        Fe = plant.wall_force(x, v, p[f"x_wall_{load}"], p[f"k_wall_{load}"], p[f"b_wall_{load}"]) + env[f"F_ext_{load}"]
        rates.update({f"x_{load}": v, f"xdot_{load}": (Fe + F_on_load[load]) / M,
                      f"W_env_{load}": Fe * v})
        y.update({f"x_{load}": x, f"xdot_{load}": v, f"Fe_{load}": Fe})

    rate = ca.vertcat(*[rates[n] for n in s_names])
    out = ca.vertcat(*[y[n] for n in y_names])
    return ca.Function("coupled_rhs", [X, U, E, Pv], [rate, out], ["state", "u_cmd", "env", "params"],
                       ["state_rate", "y"])


def init_function(model, rhs: ca.Function) -> ca.Function:
    """``plant_init(x, xdot, P2, T, env, params) -> state``: every actuator (and coupled load) at
    ``x`` with velocity ``xdot``, each in force balance as derive/plant.py's ``plant_init`` makes it
    (couplings relaxed), valves closed, accumulators zero."""
    acts = actuator_order(model)
    electric = model["master"]["kind"] == "electric"
    s_names, _, e_names = _names(model)
    params = parameters(model)
    p_names = [q.name for q in params]
    x, v, P2, T = (ca.SX.sym(n) for n in ("x", "xdot", "P2", "T"))
    E = ca.SX.sym("env", len(e_names))
    Pv = ca.SX.sym("params", len(p_names))
    env = {n: E[k] for k, n in enumerate(e_names)}
    p = {n: Pv[k] for k, n in enumerate(p_names)}
    coupled_to = {c["actuator"]: c["load"] for c in couplings(model).values()}
    state = {}
    if electric:
        Fh = p["k_h"] * (env["x_h"] - x) - p["b_h"] * v
        state.update({"x_master": x, "xdot_master": v, "W_h_master": 0.0, "W_stop_master": 0.0,
                      "Fh_sensor_master": Fh})
    for i, a in enumerate(acts):
        rig = model.rig(a)
        own = [q.name for q in plant.parameters(rig)]
        is_master = i == 0 and not electric
        port_values = {"dM": 0.0 if (is_master or a in coupled_to) else p["dM"],
                       "k_h": p["k_h"] if is_master else 0.0, "b_h": p["b_h"] if is_master else 0.0,
                       "x_wall": p[f"x_wall_{a}"], "k_wall": p[f"k_wall_{a}"], "b_wall": p[f"b_wall_{a}"]}
        p_a = ca.vertcat(*[port_values[n] if n in port_values else p[n] for n in own])
        e_a = ca.vertcat(env["x_h"] if is_master else 0.0, env[f"F_ext_{a}"])
        init = plant.init_function(rig, plant.rhs_function(rig))
        X_a = init(x, v, P2, T, e_a, p_a)
        state.update({f"{n}_{a}": X_a[k] for k, n in enumerate(plant.STATE)})
    for load in coupled_loads(model):
        state.update({f"x_{load}": x, f"xdot_{load}": v, f"W_env_{load}": 0.0})
    X = ca.vertcat(*[state[n] if not isinstance(state[n], float) else ca.SX(state[n]) for n in s_names])
    return ca.Function("coupled_init", [x, v, P2, T, E, Pv], [X], ["x", "xdot", "P2", "T", "env", "params"],
                       ["state"])


def functions(model) -> list:
    params = parameters(model)
    p_names = tuple(q.name for q in params)
    dt_index = p_names.index("dt")
    s_names, y_names, e_names = _names(model)
    rhs = rhs_function(model)
    init = init_function(model, rhs)
    n_u = len(actuator_order(model)) + (1 if model["master"]["kind"] == "electric" else 0)

    def one_substep(sx):
        h = sx["params"][dt_index] / N_SUBSTEPS
        return {"next_state": rk4_steps(rhs, sx["state"], sx["u_cmd"], sx["env"], sx["params"], h, 1)}

    def outputs_at_final_state(sx):
        return {"y": rhs(sx["state"], sx["u_cmd"], sx["env"], sx["params"])[1]}

    param_doc = "; ".join(f"{q.name} ({q.unit}): {q.doc}" for q in params)
    env_doc = "x_h (m): person's intent at the master, held over the call; F_ext_<port> (N): external force"
    return [FunctionSpec(
        name="plant_step",
        doc=f"truth plant of the system: {N_SUBSTEPS} fixed RK4 sub-steps of dt/{N_SUBSTEPS} with energy accumulators",
        source="[R] tests/test_coupled_plant.py",
        inputs=[Port("state", "mixed", "state of every actuator (derive/plant.py's, suffixed), coupled loads",
                     elements=tuple(s_names)),
                Port("u_cmd", "mixed", "commands in the controller's u order (saturated inside)",
                     elements=tuple(f"u_{i}" for i in range(n_u))),
                Port("env", "mixed", env_doc, elements=tuple(e_names)),
                Port("params", "mixed", param_doc, elements=p_names, defaults=tuple(q.default for q in params))],
        outputs=[Port("next_state", "mixed", "state after dt", elements=tuple(s_names)),
                 Port("y", "mixed", "outputs after dt (P1_*, P2_*, Fh as the sensors read them; *_true the truth)",
                      elements=tuple(y_names))],
        casadi_outputs=one_substep, repeat=N_SUBSTEPS, finish_outputs=outputs_at_final_state, host_only=True,
    ), FunctionSpec(
        name="plant_init",
        doc="plant state in force balance (valves closed, accumulators zero) and the sub-step count",
        source="[R] tests/test_coupled_plant.py",
        inputs=[Port("x", "m", "initial position of every port"), Port("xdot", "m/s", "initial velocity"),
                Port("P2", "Pa", "initial chamber 2 pressure"), Port("T", "K", "initial temperature of the chambers"),
                Port("env", "mixed", "as plant_step", elements=tuple(e_names)),
                Port("params", "mixed", "as plant_step", elements=p_names, defaults=tuple(q.default for q in params))],
        outputs=[Port("state", "mixed", "plant state", elements=tuple(s_names)),
                 Port("substeps", "1", f"RK4 sub-steps built into each plant_step call (build constant N = {N_SUBSTEPS})")],
        casadi_outputs=lambda sx: {"state": init(sx["x"], sx["xdot"], sx["P2"], sx["T"], sx["env"], sx["params"]),
                                   "substeps": ca.SX(float(N_SUBSTEPS)) + 0 * sx["x"]},
        host_only=True,
    )]


def describe(model) -> dict:
    """Ports, scenario keys and the energy columns of this plant for the manifest's ``system`` block.

    The shared ``[plant]`` keys are derive/plant.py's (ranges from the first actuator); the load
    mismatch goes to every slave's load (or the coupled load). Storage, supply and dissipation
    are per port, the master's weighted by ``rho`` (THEORY §7)."""
    acts = actuator_order(model)
    electric = model["master"]["kind"] == "electric"
    slaves = acts if electric else acts[1:]
    first = plant.describe(model.rig(acts[0]))
    shared = {q.name for q in parameters(model)}
    plant_keys = []
    for k in first["plant_keys"]:
        if k["target"] in shared:
            k = dict(k)
            if k["target"] == "dM":
                lightest = min([float(model.rig(a)["load"]["mass"]) for a in slaves]
                               + [float(model.loads[load]["mass"]) for load in coupled_loads(model)])
                k.update(low=-lightest, doc="added to every slave's load mass (to the coupled load when there is "
                         "one; the controller keeps the model's); the sum must stay positive")
            plant_keys.append(k)
    initial = first["initial_keys"]
    ports = {}

    def port(name, component, position, velocity, lo, hi, force, release):
        return {"component": component, "range": [lo, hi], "position": position, "velocity": velocity,
                "environment": {"force": force, "wall": {"position": f"x_wall_{name}", "stiffness": f"k_wall_{name}",
                                                         "damping": f"b_wall_{name}"},
                                "release": f"F_ext_{name}", "release_force_limit": release}}

    storage, supply, dissipated = [], [], []
    if electric:
        rng = electric_range(model)
        ports["master"] = port("master", "master", "x_master", "xdot_master", 0.0, rng, "Fh", 0.5 *
                               float(model["master"]["force_limit"]))
        storage.append({"column": "E_mech_master", "weight": "rho"})
        supply += [{"column": "W_h_master", "weight": "rho"}, {"column": "W_stop_master", "weight": "rho"}]
    for i, a in enumerate(acts):
        rig = model.rig(a)
        one = plant.describe(rig)["ports"][rig["load"]["name"]]
        ports[a] = port(a, rig["load"]["name"], f"x_{a}", f"xdot_{a}", *one["range"], f"Fe_{a}",
                        one["environment"]["release_force_limit"])
        w = "rho" if (i == 0 and not electric) else None
        storage.append({"column": f"E_mech_{a}", "weight": w})
        supply += [{"column": f"W_{k}_{a}", "weight": w} for k in ("h", "env", "stop")]
        dissipated.append({"column": f"D_fric_{a}", "weight": w})
    human = acts[0] if not electric else "master"
    ports[human]["human"] = {"force": "Fh", "stiffness": "k_h", "damping": "b_h", "intent": "x_h"}
    for load in coupled_loads(model):
        ports[load] = port(load, load, f"x_{load}", f"xdot_{load}", -1.0, 2.0, f"Fe_{load}",
                           0.25 * ports[acts[-1]]["environment"]["release_force_limit"] * len(acts))
    contact = list(coupled_loads(model)) or slaves  # where the environment is met: the slaves' loads
    return {"ports": ports, "human_port": human, "contact_ports": contact, "plant_keys": plant_keys,
            "initial_keys": initial, "storage": storage, "supply": supply, "dissipated": dissipated}
