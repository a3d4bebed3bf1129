"""Truth plant of the amplifier rig with a supply reservoir and a 5/3 valve or two 3/2 valves [THEORY §3.3, §9; R].

derive/plant.py's rig (chambers with real upstream temperatures and wall heat transfer, friction,
end stops, valve lag, person, wall, valve mismatch, sensors) with two additions the metering
family needs, each chosen by the model file:

- **Valve arrangement** (``valve.kind``): ``"5/3"`` is plant.py's valve; ``"3/2 pair"`` is one
  proportional 3/2 valve per chamber [THEORY §2, §9; S-struct ch. 8], ``u_cmd = (u1, u2)``,
  ``u_i > 0``: supply -> chamber ``i``, ``u_i < 0``: chamber ``i`` -> ambient, each with its own
  first-order lag ``u_vi' = (sat(u_i) - u_vi)/tau_v`` and the metering edges of plant.py's
  ``valve_edges`` (supply edge ``a_plus(u_vi)``, ambient edge ``a_minus(u_vi)``).
- **Supply** (``supply.kind``): ``"constant"`` is ``P_sup = Ps + dPs``, ``T_sup = Ts``;
  ``"reservoir"`` is a vessel ``V_r`` behind a regulator set to ``P_set = Ps + dPs`` [THEORY §9]::

      m_r' = -sum_i mdot_is                                            (mdot_is: supply -> chamber i, signed)
      d(m_r Cv T_r)/dt = -H_s + hA_r (To - T_r),   H_s = sum_i Cp T_up,is mdot_is
      =>  m_r Cv T_r' = -H_s + Cv T_r sum_i mdot_is + hA_r (To - T_r)
      P_r = m_r R T_r / V_r,   P_sup = min(P_set, P_r),   T_sup = T_r
      X_r = m_r [Cv (T_r - To) + Po (R T_r/P_r - R To/Po) - To (Cp ln(T_r/To) - R ln(P_r/Po))]

  With flow out of the reservoir ``T_up = T_r`` and this is THEORY §9's
  ``m_r Cv T_r' = -sum mdot_is (Cp T_r - Cv T_r) + hA_r (To - T_r)``. The regulator is
  isenthalpic (ideal gas: ``T_sup = T_r``) and lossless; flow back from a chamber above ``P_sup``
  returns to the vessel at the chamber's temperature (mass and energy conserved either way).

Extra accumulators make the balances checkable (tests/test_reservoir_plant.py): ``H_sup = int H_s``
(enthalpy the supply delivered), ``M_amb = int`` (mass in from ambient through the valves and
leaks), ``Q_res = int hA_r (To - T_r)``. Mass: ``m1 + m2 + m_r - M_amb`` is constant; first law::

    d/dt (E_mech + sum_i m_i Cv T_i + m_r Cv T_r)
        = (H_in' - H_sup') + Q_wall' + Q_res' + W_h' + W_env' + W_stop' - D_fric' - Po Ap x'

(``H_in - H_sup``: the enthalpy from ambient). The reservoir's states are absent with a constant
supply, as is the second valve with a 5/3 valve; ``Ps`` (the supply pressure at the valves,
``P_sup``, what a supply pressure sensor reads; the runtime adds the scenario's pressure noise)
is an output in every arrangement, the controller's ``Ps_hat``.

Reservoir numbers (``V_res``, ``P_res0``, ``T_res0``, ``hA_res``) are ``plant_step`` parameters with
the model file's ``supply`` values as defaults, so a scenario or the operation-time experiment
(runtime/experiment.py) can vary them without regenerating.
"""
from __future__ import annotations

import math

import casadi as ca

from . import plant
from .plant import (MASS_FLOOR, RATE_FLOOR, TEMPERATURE_FLOOR, LENGTH_FLOOR, N_SUBSTEPS, PlantParameter, Rig,
                    branch_flow, end_stop_force, flux_function, rk4_steps, valve_edges, valve_flux, wall_force, _key)

RESERVOIR_VOLUME_FLOOR = 1e-9  # m^3: keeps P_r = m_r R T_r/V_r finite for any parameter


def is_pair(model) -> bool:
    return model["valve"]["kind"] == "3/2 pair"


def has_reservoir(model) -> bool:
    return model["supply"]["kind"] == "reservoir"


def state_names(model) -> tuple[str, ...]:
    names = list(plant.STATE)
    if is_pair(model):
        names.append("u_valve_2")
    names += ["H_sup", "M_amb"]
    if has_reservoir(model):
        names += ["m_r", "T_r", "Q_res"]
    return tuple(names)


def state_units(model) -> tuple[str, ...]:
    units = dict(zip(plant.STATE, plant.STATE_UNITS))
    units.update(u_valve_2="m^2", H_sup="J", M_amb="kg", m_r="kg", T_r="K", Q_res="J")
    return tuple(units[n] for n in state_names(model))


def output_names(model) -> tuple[str, ...]:
    out = list(plant.OUTPUTS)
    out.insert(out.index("Fh") + 1, "Ps")  # next to the other measurements (contiguous for the loop)
    if has_reservoir(model):
        out += ["P_r", "T_r", "X_r", "m_r"]
    return tuple(out)


def output_units(model) -> tuple[str, ...]:
    units = dict(zip(plant.OUTPUTS, plant.OUTPUT_UNITS))
    units.update(Ps="Pa", P_r="Pa", T_r="K", X_r="J", m_r="kg")
    return tuple(units[n] for n in output_names(model))


def valve_inputs(model) -> tuple[str, ...]:
    return ("u1", "u2") if is_pair(model) else ("u",)


def parameters(model) -> tuple[PlantParameter, ...]:
    """plant.py's parameters, plus the reservoir's (defaults from the model file's ``supply``)."""
    out = list(plant.parameters(model))
    if has_reservoir(model):
        s = model["supply"]
        out += [PlantParameter("V_res", "m^3", "reservoir volume V_r", float(s["volume"])),
                PlantParameter("P_res0", "Pa", "reservoir pressure at the start, absolute", float(s["charge_pressure"])),
                PlantParameter("T_res0", "K", "reservoir temperature at the start", float(s["charge_temperature"])),
                PlantParameter("hA_res", "W/K", "reservoir wall heat transfer h A_r", float(s["heat_transfer"]))]
    return tuple(out)


def reservoir_exergy(m_r, T_r, P_r, rig: Rig):
    """``X_r`` of THEORY §9 (closed-system exergy of the vessel's gas against ``(Po, To)``, §4.3)."""
    R, Cv, Cp, Po, To = rig.R, rig.Cv, rig.Cp, rig.Po, rig.To
    return m_r * (Cv * (T_r - To) + Po * (R * T_r / P_r - R * To / Po)
                  - To * (Cp * ca.log(T_r / To) - R * ca.log(P_r / Po)))


def rhs_function(model) -> ca.Function:
    """``rhs(state, u_cmd, env, params) -> (state_rate, y)``: the truth model of the module docstring."""
    rig = Rig.from_model(model)
    R, Cv, Cp, Po, To = rig.R, rig.Cv, rig.Cp, rig.Po, rig.To
    A1, A2, L1o, L2o, stroke = rig.A1, rig.A2, rig.L1o, rig.L2o, rig.stroke
    psi = flux_function(model)
    flux = valve_flux(model)
    names_s, names_y = state_names(model), output_names(model)
    pair, reservoir = is_pair(model), has_reservoir(model)

    X = ca.SX.sym("state", len(names_s))
    U = ca.SX.sym("u_cmd", 2 if pair else 1)
    E = ca.SX.sym("env", len(plant.ENV))
    pnames = [q.name for q in parameters(model)]
    Pv = ca.SX.sym("params", len(pnames))
    s = {n: X[k] for k, n in enumerate(names_s)}
    env = {n: E[k] for k, n in enumerate(plant.ENV)}
    p = {n: Pv[k] for k, n in enumerate(pnames)}

    x, v = s["x"], s["xdot"]
    m1, m2 = ca.fmax(s["m1"], MASS_FLOOR), ca.fmax(s["m2"], MASS_FLOOR)
    T1, T2 = ca.fmax(s["T1"], TEMPERATURE_FLOOR), ca.fmax(s["T2"], TEMPERATURE_FLOOR)
    y1 = ca.fmax(L1o + x, LENGTH_FLOOR)
    y2 = ca.fmax(L2o - x, LENGTH_FLOOR)
    P1, P2 = m1 * R * T1 / (A1 * y1), m2 * R * T2 / (A2 * y2)
    Vdot1, Vdot2 = A1 * v, -A2 * v
    P_set = rig.Ps + p["dPs"]
    if reservoir:
        m_r, T_r = ca.fmax(s["m_r"], MASS_FLOOR), ca.fmax(s["T_r"], TEMPERATURE_FLOOR)
        P_r = m_r * R * T_r / ca.fmax(p["V_res"], RESERVOIR_VOLUME_FLOOR)
        P_sup, T_sup = ca.fmin(P_set, P_r), T_r
    else:
        P_sup, T_sup = P_set, rig.Ts

    h_sub = p["dt"] / N_SUBSTEPS
    tau = ca.fmax(ca.fmax(p["tau_valve"], h_sub), RATE_FLOOR)
    lagless = p["tau_valve"] < h_sub

    def lagged(cmd, state):
        u_sat = ca.fmin(ca.fmax(cmd, -rig.u_max), rig.u_max)
        return (u_sat - state) / tau, ca.if_else(lagless, u_sat, state)

    valve = lambda Pu, Pd, Tu, r: flux(Pu, Pd, Tu, p)  # noqa: E731  (r_lam is in p)
    if pair:
        du1, o1 = lagged(U[0], s["u_valve"])
        du2, o2 = lagged(U[1], s["u_valve_2"])
        A_s1, A_1o, _, _ = valve_edges(o1, p, rig)
        A_s2, A_2o, _, _ = valve_edges(o2, p, rig)
        valve_rates = [du1, du2]
    else:
        du1, o1 = lagged(U[0], s["u_valve"])
        A_s1, A_1o, A_s2, A_2o = valve_edges(o1, p, rig)
        valve_rates = [du1]
    m_s1, H_s1 = branch_flow(valve, P_sup, T_sup, P1, T1, A_s1, Cp, p["r_lam"])
    m_1o, H_1o = branch_flow(valve, Po, To, P1, T1, A_1o, Cp, p["r_lam"])
    m_s2, H_s2 = branch_flow(valve, P_sup, T_sup, P2, T2, A_s2, Cp, p["r_lam"])
    m_2o, H_2o = branch_flow(valve, Po, To, P2, T2, A_2o, Cp, p["r_lam"])
    m_l1, H_l1 = branch_flow(psi, Po, To, P1, T1, p["A_leak_1"], Cp, p["r_lam"])
    m_l2, H_l2 = branch_flow(psi, Po, To, P2, T2, p["A_leak_2"], Cp, p["r_lam"])
    m_21, H_21 = branch_flow(psi, P2, T2, P1, T1, p["A_leak_12"], Cp, p["r_lam"])
    mdot1 = m_s1 + m_1o + m_l1 + m_21
    H1 = H_s1 + H_1o + H_l1 + H_21
    mdot2 = m_s2 + m_2o + m_l2 - m_21
    H2 = H_s2 + H_2o + H_l2 - H_21
    m_sup, H_sup = m_s1 + m_s2, H_s1 + H_s2
    m_amb = m_1o + m_2o + m_l1 + m_l2

    Aw1 = 2 * A1 + math.pi * rig.bore * y1
    Aw2 = 2 * A2 + math.pi * (rig.bore + rig.rod) * y2
    Q1, Q2 = p["h_wall"] * Aw1 * (To - T1), p["h_wall"] * Aw2 * (To - T2)
    dT1 = (H1 - P1 * Vdot1 + Q1 - Cv * T1 * mdot1) / (m1 * Cv)
    dT2 = (H2 - P2 * Vdot2 + Q2 - Cv * T2 * mdot2) / (m2 * Cv)

    Fa = P1 * A1 - P2 * A2 - Po * rig.Ap  # [S 3.1, 3.85]
    Fh = p["k_h"] * (env["x_h"] - x) - p["b_h"] * v
    Fe = wall_force(x, v, p["x_wall"], p["k_wall"], p["b_wall"]) + env["F_ext"]
    F_stop = end_stop_force(x, v, stroke, p["k_stop"], p["b_stop"])
    F_fric = p["b_visc"] * v + p["F_coulomb"] * ca.tanh(v / ca.fmax(p["v_coulomb"], RATE_FLOOR))
    M_true = rig.M + p["dM"]
    acc = (Fa + Fh + Fe - F_fric + F_stop) / M_true
    if rig.g_x:
        acc = acc + rig.g_x
    E_mech = 0.5 * M_true * v * v - (M_true * rig.g_x * x if rig.g_x else 0.0)

    truth = {"P1_true": P1, "P2_true": P2, "Fh_true": Fh}
    sensed, sensor_rates = {}, []
    for state_name, bandwidth in (("P1_sensor", "f_pressure"), ("P2_sensor", "f_pressure"), ("Fh_sensor", "f_force")):
        w = 2 * math.pi * ca.fmax(p[bandwidth], 0.0)
        ideal = ca.logic_or(w <= 0, w * h_sub > 1)
        y_true = truth[plant.SENSORS[state_name]]
        sensor_rates.append((y_true - s[state_name]) * ca.fmin(w, 1 / ca.fmax(h_sub, RATE_FLOOR)))
        sensed[state_name] = ca.if_else(ideal, y_true, s[state_name])

    rates = {"x": v, "xdot": acc, "m1": mdot1, "T1": dT1, "m2": mdot2, "T2": dT2, "u_valve": valve_rates[0],
             "W_h": Fh * v, "W_env": Fe * v, "W_stop": F_stop * v, "D_fric": F_fric * v, "Q_wall": Q1 + Q2,
             "H_in": H1 + H2, "H_sup": H_sup, "M_amb": m_amb}
    for name, rate in zip(plant.SENSORS, sensor_rates):
        rates[name] = rate
    if pair:
        rates["u_valve_2"] = valve_rates[1]
    outputs = {"x": x, "xdot": v, "P1": sensed["P1_sensor"], "P2": sensed["P2_sensor"], "Fh": sensed["Fh_sensor"],
               "Ps": P_sup, "Fe": Fe, "Fa": Fa, "T1": T1, "T2": T2, "E_mech": E_mech, **truth}
    if reservoir:
        Q_r = p["hA_res"] * (To - T_r)
        rates["m_r"] = -m_sup
        rates["T_r"] = (-H_sup + Cv * T_r * m_sup + Q_r) / (m_r * Cv)
        rates["Q_res"] = Q_r
        outputs.update(P_r=P_r, T_r=T_r, X_r=reservoir_exergy(m_r, T_r, P_r, rig), m_r=m_r)
    rate = ca.vertcat(*[rates[n] for n in names_s])
    y = ca.vertcat(*[outputs[n] for n in names_y])
    return ca.Function("plant_rhs", [X, U, E, Pv], [rate, y], ["state", "u_cmd", "env", "params"],
                       ["state_rate", "y"])


def init_function(model, rhs: ca.Function) -> ca.Function:
    """``plant_init(x, xdot, P2, T, env, params) -> state``: plant.py's rest state in force balance
    (valves closed, accumulators zero, sensors at the truth), the reservoir at ``(P_res0, T_res0)``
    with ``m_r = P_res0 V_res/(R T_res0)``."""
    rig = Rig.from_model(model)
    names_s = state_names(model)
    pnames = [q.name for q in parameters(model)]
    x, v, P2, T = (ca.SX.sym(n) for n in ("x", "xdot", "P2", "T"))
    E = ca.SX.sym("env", len(plant.ENV))
    Pv = ca.SX.sym("params", len(pnames))
    p = {n: Pv[k] for k, n in enumerate(pnames)}
    V1 = rig.A1 * ca.fmax(rig.L1o + x, LENGTH_FLOOR)
    V2 = rig.A2 * ca.fmax(rig.L2o - x, LENGTH_FLOOR)
    m2 = P2 * V2 / (rig.R * T)
    n_u = 2 if is_pair(model) else 1

    def state_with(m1):
        values = {n: 0.0 for n in names_s}
        values.update(x=x, xdot=v, m1=m1, T1=T, m2=m2, T2=T)
        if has_reservoir(model):
            values["m_r"] = p["P_res0"] * p["V_res"] / (rig.R * ca.fmax(p["T_res0"], TEMPERATURE_FLOOR))
            values["T_r"] = p["T_res0"]
        return values

    m1_zero_force = (P2 * rig.A2 + rig.Po * rig.Ap) / rig.A1 * V1 / (rig.R * T)
    probe = state_with(m1_zero_force)
    acc_without_actuator = rhs(ca.vertcat(*[probe[n] for n in names_s]), ca.DM.zeros(n_u), E, Pv)[0][1]
    M = rig.M + p["dM"]
    Fa = -M * acc_without_actuator
    P1 = ca.fmax((Fa + P2 * rig.A2 + rig.Po * rig.Ap) / rig.A1, 1e3)
    core = state_with(P1 * V1 / (rig.R * T))
    y = rhs(ca.vertcat(*[core[n] for n in names_s]), ca.DM.zeros(n_u), E, Pv)[1]
    names_y = output_names(model)
    for n, t in plant.SENSORS.items():
        core[n] = y[names_y.index(t)]
    state = ca.vertcat(*[core[n] for n in names_s])
    return ca.Function("plant_init", [x, v, P2, T, E, Pv], [state], ["x", "xdot", "P2", "T", "env", "params"],
                       ["state"])


def functions(model) -> list:
    from .spec import FunctionSpec, Port

    params = parameters(model)
    pnames = tuple(q.name for q in params)
    dt_index = pnames.index("dt")
    rhs = rhs_function(model)
    init = init_function(model, rhs)
    names_s, names_y = state_names(model), output_names(model)

    def one_substep(sx):
        h = sx["params"][dt_index] / N_SUBSTEPS
        return {"next_state": rk4_steps(rhs, sx["state"], sx["u_cmd"], sx["env"], sx["params"], h, 1)}

    def outputs_at_final_state(sx):
        return {"y": rhs(sx["state"], sx["u_cmd"], sx["env"], sx["params"])[1]}

    state_doc = "; ".join(f"{n} ({u})" for n, u in zip(names_s, state_units(model)))
    y_doc = "; ".join(f"{n} ({u})" for n, u in zip(names_y, output_units(model)))
    param_doc = "; ".join(f"{q.name} ({q.unit}): {q.doc}" for q in params)
    u_names = valve_inputs(model)
    u_port = (Port("u_cmd", "m^2", "commanded openings of the 3/2 valves (> 0 supply -> chamber i), saturated "
                   "at u_max inside", elements=u_names) if is_pair(model)
              else Port("u_cmd", "m^2", "commanded signed valve opening (saturated at u_max inside)"))
    supply = "a reservoir behind a regulator" if has_reservoir(model) else "a constant supply"
    return [FunctionSpec(
        name="plant_step",
        doc=f"truth plant of the rig ({model['valve']['kind']} valve, {supply}): {N_SUBSTEPS} fixed RK4 sub-steps "
            f"of dt/{N_SUBSTEPS} with energy and mass accumulators",
        source="[R] THEORY §3.3, §9; tests/test_reservoir_plant.py",
        inputs=[Port("state", "mixed", state_doc, elements=names_s), u_port,
                Port("env", "mixed", "x_h (m): person's intent position, held over the call; "
                                     "F_ext (N): external force on the load", elements=plant.ENV),
                Port("params", "mixed", param_doc, elements=pnames, defaults=tuple(q.default for q in params))],
        outputs=[Port("next_state", "mixed", "state after dt", elements=names_s),
                 Port("y", "mixed", "outputs after dt (P1, P2, Fh as the sensors read them; *_true the truth; "
                                       "Ps the supply pressure at the valves): " + y_doc, elements=names_y)],
        casadi_outputs=one_substep, repeat=N_SUBSTEPS, finish_outputs=outputs_at_final_state, host_only=True,
    ), FunctionSpec(
        name="plant_init",
        doc="plant state in force balance (valves closed, accumulators zero, P1 from the balance, reservoir "
            "charged) and the sub-step count",
        source="[R] tests/test_reservoir_plant.py",
        inputs=[Port("x", "m", "initial position"), Port("xdot", "m/s", "initial velocity"),
                Port("P2", "Pa", "initial chamber 2 pressure"), Port("T", "K", "initial temperature of both chambers"),
                Port("env", "mixed", "as plant_step", elements=plant.ENV),
                Port("params", "mixed", "as plant_step", elements=pnames, defaults=tuple(q.default for q in params))],
        outputs=[Port("state", "mixed", "plant state", elements=names_s),
                 Port("substeps", "1", f"RK4 sub-steps built into each plant_step call (build constant N = {N_SUBSTEPS})")],
        casadi_outputs=lambda sx: {"state": init(sx["x"], sx["xdot"], sx["P2"], sx["T"], sx["env"], sx["params"]),
                                   "substeps": ca.SX(float(N_SUBSTEPS)) + 0 * sx["x"]},
        host_only=True,
    )]


def describe(model) -> dict:
    """plant.py's ``describe`` (ports, mismatch and initial keys), with the reservoir's scenario keys
    and the logged supply outputs."""
    out = plant.describe(model)
    if has_reservoir(model):
        rig = Rig.from_model(model)
        out["plant_keys"] = out["plant_keys"] + [
            _key("reservoir_volume", "m^3", "supply reservoir volume V_r", 0.0, 10.0, low_open=True, target="V_res"),
            _key("reservoir_pressure", "Pa", "reservoir pressure at the start, absolute; at least ambient.Po",
                 rig.Po, 1e8, target="P_res0"),
            _key("reservoir_temperature", "K", "reservoir temperature at the start", 100.0, 1000.0, target="T_res0"),
            _key("reservoir_heat_transfer", "W/K", "reservoir wall heat transfer h A_r", 0.0, 1e6, target="hA_res"),
        ]
        out["reservoir"] = {"pressure": "P_r", "temperature": "T_r", "exergy": "X_r", "mass": "m_r"}
    out["supply_pressure"] = "Ps"
    return out
