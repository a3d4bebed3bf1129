"""Truth plant of the crawler leg family: the leg (derive/leg_plant.py) and its PHANToM master [THEORY §8; R].

The leg is derive/leg_plant.py's truth model, unchanged (3-DOF linkage, §3.3 cylinders, ground
contact, payload, a person per joint with torque sensors). This module adds the **master**, the
electric PHANToM of derive/phantom.py, in the same RK4 step::

    M_m(q_m) q_m'' + C_m(q_m, q_m') q_m' = sat(tau_m) + tau_op - b_m q_m' + tau_stop
    tau_op,j = k_op,j (q_op,j + home_j - q_m,j) - b_op,j q_m,j'   the operator, per joint, towards an intent q_op
    sat(tau_m)_j = clip(tau_m,j, -tau_max, tau_max)               the motors' torque limit

The operator's intent ``q_op`` is in the leg's joint coordinates: the master maps onto the leg joint
to joint about the home posture :data:`MASTER_HOME` (THEORY §8: the PHANToM and the leg share the
yaw-pitch-pitch structure), ``q_m - home``, the output ``qm_leg<j>``.

**Drag on the body in stance** (THEORY §8's stepping cycle): the base is fixed, so the body's
resistance to being pushed along appears at the foot as a horizontal force against the foot's
motion while it touches the ground, ``F_drag = -drag v_t / sqrt(|v_t|^2 + v_slip^2)`` (``v_t`` the
foot's horizontal velocity), added to the external force; its work is in ``W_ext``.

``M_m = J^T M_p J`` with ``M_p = master.mass`` (the apparent tip mass) plus a small joint inertia
``I_m`` per joint (the motors' rotors; it keeps ``M_m`` regular where ``J`` is singular), no gravity
(the PHANToM is counterbalanced). Its joints have stops :data:`MASTER_STOP_MARGIN` beyond the leg's
joint travel (mapped), spring-dampers that only push (derive/plant.py ``end_stop_force``, ``k_mstop``,
``b_mstop``). Accumulators: ``W_op = int tau_op . q_m'``, ``W_motor = int sat(tau_m) . q_m'``,
``D_m = int b_m |q_m'|^2``, ``W_stop_master = int tau_stop . q_m'``, so
``d/dt (1/2 q_m'^T M_m q_m') = W_op' + W_motor' - D_m' + W_stop_master'`` (``M_m' - 2 C_m`` skew).

Inputs in the controller's order (derive/leg.py ``layout``): ``u_cmd = (u_<cylinder>..., tau_m1..3)``;
env ``(q_h1..3, F_ext_x..z, q_op1..3)``. The master's joint coordinates are the PHANToM's (yaw,
upper-arm pitch, forearm pitch from the horizontal); the controller maps them to the leg's joint
to joint about a home posture (derive/leg.py ``MASTER_HOME``).
"""
from __future__ import annotations

import math

import casadi as ca

from . import leg_plant, phantom, plant
from .spec import FunctionSpec, Port

TAKES_SYSTEM = True  # derive/catalog.py passes the whole model
N_SUBSTEPS = plant.N_SUBSTEPS
MASTER_STATE = ("qm1", "qm2", "qm3", "qmd1", "qmd2", "qmd3", "W_op", "W_motor", "D_m", "W_stop_master")
MASTER_STATE_UNITS = ("rad",) * 3 + ("rad/s",) * 3 + ("J",) * 4
MASTER_STOP_MARGIN = 0.1  # rad: the master's joint stops lie this far beyond the leg's joint travel (mapped)
MASTER_ENV = ("q_op1", "q_op2", "q_op3")
MASTER_OUTPUTS = ("qm1", "qm2", "qm3", "qmd1", "qmd2", "qmd3", "tau_m1", "tau_m2", "tau_m3", "tau_op1", "tau_op2",
                  "tau_op3", "E_mech_master", "qm_leg1", "qm_leg2", "qm_leg3", "knee_x", "knee_y", "knee_z",
                  "master_foot_x", "master_foot_y", "master_foot_z", "tau_payload1", "tau_payload2", "tau_payload3",
                  "F_drag_x", "F_drag_y", "contact")
ROTOR_INERTIA = 1e-4  # kg m^2 per PHANToM joint (its motors, through the cable drive)
MASTER_HOME = (0.0, math.radians(25.0), math.radians(10.0))  # rad: the PHANToM posture that maps to the leg's q = 0
JOINTS = 3


def master_parameters(model) -> tuple[leg_plant.LegParameter, ...]:
    m = model["master"]
    tau_max = float(m["force_limit"]) * float(phantom.L1)  # N m: the tip force at the upper arm's length
    return (
        *(leg_plant.LegParameter(f"k_op{j}", "N m/rad", f"operator's stiffness on master joint {j} towards q_op{j}", 0.0)
          for j in (1, 2, 3)),
        *(leg_plant.LegParameter(f"b_op{j}", "N m s/rad", f"operator's damping on master joint {j}", 0.0)
          for j in (1, 2, 3)),
        leg_plant.LegParameter("drag", "N", "drag of the body on the foot while it touches the ground", 0.0),
        leg_plant.LegParameter("b_m", "N m s/rad", "master joints' viscous friction", 1e-3),
        leg_plant.LegParameter("k_mstop", "N m/rad", "stiffness of the master's joint stops", 100.0),
        leg_plant.LegParameter("b_mstop", "N m s/rad", "damping of the master's joint stops", 1.0),
        leg_plant.LegParameter("tau_max", "N m", "master motors' torque limit (master.force_limit x l1)", tau_max),
        leg_plant.LegParameter("m_master", "kg", "master's apparent tip mass (master.mass)", float(m["mass"])),
    )


def parameters(model):
    return leg_plant.parameters(model) + master_parameters(model)


def state_names(model) -> tuple[str, ...]:
    return leg_plant.state_names(model) + MASTER_STATE


def state_units(model) -> tuple[str, ...]:
    return leg_plant.state_units(model) + MASTER_STATE_UNITS


def env_names(model) -> tuple[str, ...]:
    return leg_plant.env_names(model) + MASTER_ENV


def output_names(model) -> tuple[str, ...]:
    return leg_plant.output_names(model) + MASTER_OUTPUTS


def cylinders(model) -> tuple[str, ...]:
    mounts, _ = leg_plant._layout(model)
    return tuple(m.actuator for m in mounts)


def master_inertia(q, qd, M_p):
    """``(M_m, C_m)`` with the rotors' inertia on the diagonal."""
    M, C = phantom.casadi_functions()["master_inertia"](q, qd, M_p)
    return M + ROTOR_INERTIA * ca.SX.eye(3), C


def rhs_function(model) -> ca.Function:
    leg = leg_plant.rhs_function(model)
    n_leg_s, n_leg_e = len(leg_plant.state_names(model)), len(leg_plant.env_names(model))
    n_leg_p, k = len(leg_plant.parameters(model)), len(cylinders(model))
    names = state_names(model)
    pnames = [q.name for q in parameters(model)]
    X = ca.SX.sym("state", len(names))
    U = ca.SX.sym("u_cmd", k + 3)
    E = ca.SX.sym("env", len(env_names(model)))
    Pv = ca.SX.sym("params", len(pnames))
    p = {nm: Pv[i] for i, nm in enumerate(pnames)}
    lin = leg_plant._linkage(model)
    n = JOINTS
    q = X[:n]
    qd = X[n:2 * n]
    foot, Jf = lin["leg_foot"](q)
    vf = ca.mtimes(Jf, qd)
    touching = p["z_g"] - foot[2] > 0
    slip = ca.sqrt(vf[0] ** 2 + vf[1] ** 2 + ca.fmax(p["v_slip"], plant.RATE_FLOOR) ** 2)
    F_drag = ca.vertcat(ca.if_else(touching, -p["drag"] * vf[0] / slip, 0.0),
                        ca.if_else(touching, -p["drag"] * vf[1] / slip, 0.0), 0.0)
    env_leg = ca.vertcat(E[:n], E[n:n + 3] + F_drag)
    rate_leg, y_leg = leg(X[:n_leg_s], U[:k], env_leg, Pv[:n_leg_p])
    s = {nm: X[n_leg_s + i] for i, nm in enumerate(MASTER_STATE)}
    qm = ca.vertcat(s["qm1"], s["qm2"], s["qm3"])
    qmd = ca.vertcat(s["qmd1"], s["qmd2"], s["qmd3"])
    home = ca.DM(MASTER_HOME)
    q_op = E[n_leg_e:n_leg_e + 3] + home
    M, C = master_inertia(qm, qmd, p["m_master"])
    tau_m = ca.fmin(ca.fmax(U[k:k + 3], -p["tau_max"]), p["tau_max"])
    k_op = ca.vertcat(*[p[f"k_op{j}"] for j in (1, 2, 3)])
    b_op = ca.vertcat(*[p[f"b_op{j}"] for j in (1, 2, 3)])
    tau_op = k_op * (q_op - qm) - b_op * qmd
    ranges = [m.joint_range() for m in sorted(leg_plant._layout(model)[0], key=lambda m: m.joint)]
    q_rel = qm - home
    tau_stop = ca.vertcat(*[plant.end_stop_force(q_rel[j] - (lo - MASTER_STOP_MARGIN), qmd[j],
                                                 hi - lo + 2 * MASTER_STOP_MARGIN, p["k_mstop"], p["b_mstop"])
                            for j, (lo, hi) in enumerate(ranges)])
    qmdd = ca.solve(M, tau_m + tau_op - p["b_m"] * qmd - ca.mtimes(C, qmd) + tau_stop)
    rate = ca.vertcat(rate_leg, qmd, qmdd, ca.dot(tau_op, qmd), ca.dot(tau_m, qmd), p["b_m"] * ca.sumsqr(qmd),
                      ca.dot(tau_stop, qmd))
    knee = lin["leg_knee"](q) if "leg_knee" in lin else _knee(model, q)
    master_foot = lin["leg_foot"](qm - home)[0]
    tau_payload = lin["leg_gravity"](q, p["m_p"]) - lin["leg_gravity"](q, 0.0)
    y = ca.vertcat(y_leg, qm, qmd, tau_m, tau_op, 0.5 * ca.dot(qmd, ca.mtimes(M, qmd)), qm - home, knee,
                   master_foot, tau_payload, F_drag[0], F_drag[1], ca.if_else(touching, 1.0, 0.0))
    return ca.Function("crawler_plant_rhs", [X, U, E, Pv], [rate, y], ["state", "u_cmd", "env", "params"],
                       ["state_rate", "y"])


def _knee(model, q):
    """The knee's position (the origin of the third DH frame) in the base frame, for the stick figure."""
    from . import mechanism

    links = mechanism.links_from_model(model["mechanism"])
    T = ca.SX.eye(4)
    for i, link in enumerate(links[:2]):
        th = q[i] + float(link.theta_offset)
        ct, st, ca_, sa = ca.cos(th), ca.sin(th), math.cos(float(link.alpha)), math.sin(float(link.alpha))
        A = ca.vertcat(ca.horzcat(ct, -st * ca_, st * sa, float(link.a) * ct),
                       ca.horzcat(st, ct * ca_, -ct * sa, float(link.a) * st),
                       ca.horzcat(0, sa, ca_, float(link.d)), ca.horzcat(0, 0, 0, 1))
        T = ca.mtimes(T, A)
    return T[:3, 3]


def init_function(model, rhs: ca.Function) -> ca.Function:
    """``plant_init(q1, q2, q3, P2, T, env, params) -> (state, substeps)``: the leg at rest in torque balance
    (derive/leg_plant.py ``init_function``), the master at rest at the leg's posture mapped (``q + home``),
    accumulators zero."""
    leg_init = leg_plant.init_function(model, leg_plant.rhs_function(model))
    k = len(cylinders(model))
    n_leg_e, n_leg_p = len(leg_plant.env_names(model)), len(leg_plant.parameters(model))
    qs = [ca.SX.sym(f"q{j}") for j in (1, 2, 3)]
    P2, T = ca.SX.sym("P2"), ca.SX.sym("T")
    q = ca.vertcat(*qs)
    E = ca.SX.sym("env", len(env_names(model)))
    Pv = ca.SX.sym("params", len(parameters(model)))
    leg_state = leg_init(q, ca.DM.zeros(3), ca.repmat(P2, k, 1), T, E[:n_leg_e], Pv[:n_leg_p])
    state = ca.vertcat(leg_state, q + ca.DM(MASTER_HOME), ca.SX.zeros(3), ca.SX.zeros(len(MASTER_STATE) - 6))
    return ca.Function("plant_init", [*qs, P2, T, E, Pv], [state, ca.SX(float(N_SUBSTEPS)) + 0 * T],
                       ["q1", "q2", "q3", "P2", "T", "env", "params"], ["state", "substeps"])


def functions(model) -> list:
    params = parameters(model)
    p_names = tuple(q.name for q in params)
    dt_index = p_names.index("dt")
    names, outs = state_names(model), output_names(model)
    rhs = rhs_function(model)
    init = init_function(model, rhs)
    k = len(cylinders(model))

    def one_substep(sx):
        h = sx["params"][dt_index] / N_SUBSTEPS
        return {"next_state": plant.rk4_steps(rhs, sx["state"], sx["u_cmd"], sx["env"], sx["params"], h, 1)}

    def outputs_at_final_state(sx):
        return {"y": rhs(sx["state"], sx["u_cmd"], sx["env"], sx["params"])[1]}

    par_port = Port("params", "mixed", "; ".join(f"{q.name} ({q.unit}): {q.doc}" for q in params),
                    elements=p_names, defaults=tuple(q.default for q in params))
    env_port = Port("env", "mixed", "person's intent per leg joint (rad); external force on the foot (N, base "
                    "frame); operator's intent per master joint (rad)", elements=env_names(model))
    u_names = tuple(f"u_{c}" for c in cylinders(model)) + ("tau_m1", "tau_m2", "tau_m3")
    return [FunctionSpec(
        name="plant_step",
        doc=f"truth plant of the leg and its master: {N_SUBSTEPS} fixed RK4 sub-steps of dt/{N_SUBSTEPS} with "
            "energy accumulators",
        source="[R] tests/test_leg_plant.py, tests/test_crawler_plant.py",
        inputs=[Port("state", "mixed", "leg (derive/leg_plant.py) then master state", elements=names),
                Port("u_cmd", "mixed", "valve openings per cylinder (m^2), master torques (N m)", elements=u_names),
                env_port, par_port],
        outputs=[Port("next_state", "mixed", "state after dt", elements=names),
                 Port("y", "mixed", "outputs after dt", elements=outs)],
        casadi_outputs=one_substep, repeat=N_SUBSTEPS, finish_outputs=outputs_at_final_state, host_only=True,
    ), FunctionSpec(
        name="plant_init",
        doc="plant state at rest in torque balance (valves closed, accumulators zero) and the sub-step count",
        source="[R] tests/test_crawler_plant.py",
        inputs=[*(Port(f"q{j}", "rad", f"leg joint {j} angle (the master starts at it, mapped)") for j in (1, 2, 3)),
                Port("P2", "Pa", "chamber 2 pressure of every cylinder"), Port("T", "K", "gas temperature"),
                env_port, par_port],
        outputs=[Port("state", "mixed", "plant state", elements=names),
                 Port("substeps", "1", f"RK4 sub-steps built into each plant_step call (build constant N = "
                      f"{N_SUBSTEPS})")],
        casadi_outputs=lambda sx: dict(zip(("state", "substeps"), init(sx["q1"], sx["q2"], sx["q3"], sx["P2"], sx["T"],
                                                                        sx["env"], sx["params"]))),
        host_only=True,
    )]


def numeric_parameters(model, **changes) -> list[float]:
    """The parameter vector with defaults, some changed by name (tests and studies)."""
    return leg_plant.parameter_vector(parameters(model), changes)


def describe(model) -> dict:
    """The plant's part of the manifest's ``system`` block: the interaction ports (each leg joint, where a
    person on site acts, and each master joint, where the operator does; both in the leg's joint
    coordinates), the scenario keys, and the energy columns (the master's weighted by ``rho_m``, §7)."""
    mounts, _ = leg_plant._layout(model)
    cyls = cylinders(model)
    first = plant.describe(leg_plant.cylinder_rig(model, cyls[0]))
    plant_keys = [k for k in first["plant_keys"] if k["target"] in leg_plant.SHARED]
    key = plant._key
    plant_keys += [
        key("payload", "kg", "point mass at the foot (THEORY §8: up to 5 kg; the controller does not know it)",
            0.0, 5.0, target="m_p"),
        key("piston_mass", "kg", "moving mass of each piston and rod", 0.0, 0.5, target="m_pist"),
        key("ground_height", "m", "ground plane z_g in the base frame (z up; the foot is 0.07 m below the hip at "
            "the posture; -1: out of reach)", -1.0, 0.0, target="z_g"),
        key("ground_stiffness", "N/m", "ground contact stiffness", 1e4, 2e5, target="k_g"),
        key("ground_damping", "N s/m", "ground contact damping", 0.0, 600.0, target="b_g"),
        key("ground_friction", "1", "ground friction coefficient", 0.0, 1.2, target="mu_g"),
        key("ground_slip", "m/s", "regularisation velocity of the ground's friction and the drag", 5e-3, 5e-2,
            target="v_slip"),
        key("drag", "N", "drag of the body on the foot in stance (THEORY §8's stepping cycle: up to 5 N)", 0.0, 10.0,
            target="drag"),
        key("torque_sensor_bandwidth", "Hz", "bandwidth of the joint torque sensors (0: ideal)", 0.0, 1e4,
            target="f_force"),
        key("master_damping", "N m s/rad", "viscous friction of each master joint", 0.0, 0.05, target="b_m"),
    ]
    ports = {}
    for m in mounts:
        j = m.joint
        lo, hi = m.joint_range()
        env = {"force": f"tau_h{j}_true", "wall": None, "release": None}
        ports[f"joint{j}"] = {"component": m.actuator, "range": [lo, hi], "position": f"q{j}", "velocity": f"qd{j}",
                              "unit": "rad",
                              "human": {"force": f"tau_h{j}_true", "stiffness": f"k_h{j}", "damping": f"b_h{j}",
                                        "intent": f"q_h{j}"}, "environment": env}
        ports[f"master{j}"] = {"component": "master", "range": [lo, hi], "position": f"qm_leg{j}",
                               "velocity": f"qmd{j}", "unit": "rad",
                               "human": {"force": f"tau_op{j}", "stiffness": f"k_op{j}", "damping": f"b_op{j}",
                                         "intent": f"q_op{j}"}, "environment": env}
    initial = [key(f"q{j}", "rad", f"initial angle of leg joint {j} (the master starts at it)",
                   *ports[f"joint{j}"]["range"], target=f"q{j}", default=0.0) for j in (1, 2, 3)]
    initial += [key("pressure_2", "Pa", "initial chamber 2 pressure of every cylinder, from ambient to the supply; "
                    "chamber 1 balances the leg's weight", float(plant.Rig.from_model(
                        leg_plant.cylinder_rig(model, cyls[0])).Po), float(model["supply"]["Ps"]), target="P2",
                    default=3.0e5),
                key("temperature", "K", "initial gas temperature (a rig's air: -20 to +80 C)", 253.15, 353.15,
                    target="T", default=float(model["ambient"]["To"]))]
    return {
        "ports": ports, "human_port": "master2", "contact_ports": [], "plant_keys": plant_keys,
        "initial_keys": initial,
        "initial_pressures": {"outputs": [f"P1_true_{c}" for c in cyls], "range": [float(model["ambient"]["Po"]),
                                                                               float(model["supply"]["Ps"])]},
        "storage": [{"column": "E_mech"}, {"column": "E_g"}, {"column": "E_mech_master", "weight": "rho_m"}],
        "supply": [{"column": "W_h"}, {"column": "W_ext"}, {"column": "W_op", "weight": "rho_m"},
                   {"column": "W_stop_master", "weight": "rho_m"}]
        + [{"column": f"W_stop_{c}"} for c in cyls],
        "dissipated": [{"column": "D_g"}, {"column": "D_m", "weight": "rho_m"}] + [{"column": f"D_fric_{c}"}
                                                                                   for c in cyls],
        "leg": {"joints": [{"name": f"joint{j}", "leg": f"q{j}", "master": f"qm_leg{j}"} for j in (1, 2, 3)],
                "foot": ["foot_x", "foot_y", "foot_z"], "knee": ["knee_x", "knee_y", "knee_z"],
                "master_foot": ["master_foot_x", "master_foot_y", "master_foot_z"],
                "contact_force": ["F_g_x", "F_g_y", "F_g_z"], "contact": "contact",
                "person_torque": [f"tau_h{j}_true" for j in (1, 2, 3)],
                "payload_torque": [f"tau_payload{j}" for j in (1, 2, 3)]},
    }
