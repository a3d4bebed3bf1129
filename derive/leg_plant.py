"""Truth plant of the crawler leg: 3-DOF linkage, cylinders, ground contact, payload [THEORY §3.3, §8; R].

What the leg controller (derive/leg.py) is tested against; never its design model.

**Cylinders, by import of the amplifier's plant** (derive/plant.py, unchanged). Each cylinder is the
§3.3 single-DOF rig of its actuator with a **unit load mass, no person, no wall and no gravity**:
``plant.rhs_function`` then returns, for the piston position ``x_i = x(q_j)`` and speed
``x_i' = r_i q_j'`` (derive/transmission.py), the rates of its chamber states (valve law with the
mismatch of ``plant.valve_edges``/``valve_flux``, leaks, chamber mass and energy balance with the
real upstream temperatures and wall heat, the valve's first-order lag, the pressure sensors) and of
its accumulators ``W_stop, D_fric, Q_wall, H_in``, and as its "acceleration" the net piston force
per kilogram::

    F_i = 1 kg * x_i''|_(M = 1) = Fa_i - b x_i' - Fc tanh(x_i'/v_s) + F_stop,i            (N)

(tests/test_leg_plant.py::test_cylinder_force_is_the_amplifier_plant_force checks it against
``Fa`` from the true pressures, the friction law and the stop law written out.) All cylinders share
the plant parameters that apply to a cylinder (friction, stops, valve mismatch and lag, leaks,
heat transfer, pressure sensors); the amplifier's person, wall and load-mass parameters are fixed
at zero.

**Linkage** (derive/mechanism.py, the model file's DH table, a point payload ``m_p`` at the foot)::

    (M(q) + M_pist(q)) q'' + (C + C_pist) q' + g(q) = B(q) F + tau_h + J_f^T (F_g + F_ext)
    M_pist = m_pist diag(r_j^2),   C_pist = m_pist diag(r_j r_j' q_j')          (piston and rod, reflected)
    tau_h,j = k_h,j (q_h,j - q_j) - b_h,j q_j'                                   the person, per joint

The person's torque is measured per joint (THEORY §8: a force sensor on joint 2 for on-site
amplification) by a first-order sensor of bandwidth ``f_force``, ``s' = 2 pi f (tau_h - s)``, as the
amplifier plant's ``Fh`` sensor (ideal for ``f = 0`` or a time constant below one sub-step); the
outputs ``tau_h<j>`` are the sensors, ``tau_h<j>_true`` the truth.

``B`` maps piston forces to joint torques (``B_ji = r_i``, transmission.py); ``M_pist' - 2 C_pist = 0``.
Gravity acts on the links and the payload (``-z_0``); the cylinder bodies are part of the links.

**Ground contact at the foot** ``p_f`` (stiff spring-damper that only pushes, regularised Coulomb
friction; the ground is the plane ``z = z_g``, penetration ``delta = z_g - p_f,z``)::

    F_n = max(0, k_g delta + b_g delta')   while delta > 0, else 0
    F_t = -mu F_n v_t / sqrt(|v_t|^2 + v_slip^2)      (v_t: the foot's horizontal velocity)
    F_g = (F_t, F_n)
    E_g = 1/2 k_g max(delta, 0)^2,   D_g' = -F_g . v_f - E_g'  >= 0

``F_ext`` is an external force on the foot (``env``), e.g. a wall pushed by a person.

**Energy accumulators**, integrated by the same RK4 (``W_h = int tau_h . q'``, ``W_ext = int F_ext . v_f``,
``W_g = int F_g . v_f``, ``D_g``, and each cylinder's ``W_stop, D_fric, Q_wall, H_in``); the first law::

    d/dt (T + V + sum_i [Cv (m1 T1 + m2 T2) + Po Ap x]_i)
        = sum_i (H_in + Q_wall + W_stop - D_fric)_i' + W_h' + W_ext' + W_g'
    W_g' = -E_g' - D_g'

(tests/test_leg_plant.py: the rate identity at random states, and the integrated balance closing
to the integrator's order; ``D_g' >= 0``; no NaN/Inf over the envelope.)

``leg_plant_step`` integrates one call of ``dt`` with ``plant.N_SUBSTEPS`` RK4 sub-steps
(plant.rk4_steps). The contact's spring and the friction's ``mu F_n / v_slip`` bound the sub-step in
principle; with 50 us sub-steps a landing with the valves driven hard stays finite for ``v_slip`` down to
0.5 mm/s (docs/theory.md, "Crawler leg", note 9). Defaults ``k_g = 1e5 N/m``, ``b_g = 300 N s/m``,
``v_slip = 10 mm/s``; the default ground ``z_g = -1 m`` is out of reach (no contact).

The family's plant (derive/crawler_plant.py) adds the PHANToM master to this model in the same RK4 step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from . import mechanism, modelfile, plant, transmission

CYLINDER_STATE = ("m1", "T1", "m2", "T2", "u_valve", "W_stop", "D_fric", "Q_wall", "H_in", "P1_sensor", "P2_sensor")
CYLINDER_STATE_UNITS = ("kg", "K", "kg", "K", "m^2", "J", "J", "J", "J", "Pa", "Pa")
LEG_ACCUMULATORS = ("W_h", "W_ext", "W_g", "D_g")
TORQUE_SENSOR = "tau_h{}_sensor"  # per joint, after the accumulators
# the amplifier plant's parameters a cylinder of the leg takes from the leg's (the others are fixed)
SHARED = ("dt", "b_visc", "F_coulomb", "v_coulomb", "h_wall", "k_stop", "b_stop", "tau_valve", "dPs", "r_lam",
          "dA_valve", "asym_valve", "curv_valve", "lap_valve", "b_valve", "m_valve", "A_leak_12", "A_leak_1",
          "A_leak_2", "f_pressure")
# the amplifier's person, wall, load mismatch and Fh sensor are not a cylinder's (the leg's own f_force is
# its joint torque sensors' bandwidth, below)
FIXED = {"dM": 0.0, "k_h": 0.0, "b_h": 0.0, "x_wall": 1.0, "k_wall": 0.0, "b_wall": 0.0, "f_force": 0.0}
UNIT_MASS = 1.0  # kg: the cylinder's "load", so its acceleration output is the net piston force in N


@dataclass(frozen=True)
class LegParameter:
    name: str
    unit: str
    doc: str
    default: float


def cylinder_rig(model, actuator: str) -> modelfile.Rig:
    """The actuator as the amplifier plant's rig: its cylinder, valve and supply on a 1 kg load, no gravity."""
    rig = model.rig(actuator)
    sections = dict(rig.sections)
    sections["load"] = {"mass": UNIT_MASS, "gravity_x": 0.0, "name": actuator}
    return modelfile.Rig(model, actuator, sections)


def _layout(model):
    mounts = transmission.mounts_from_model(model)
    joints = sorted(m.joint for m in mounts)
    n = len(model["mechanism"]["links"])
    if joints != list(range(1, n + 1)):
        raise ValueError(f"{model.path}: the leg plant needs exactly one cylinder per joint (joints {joints}, "
                         f"{n} links)")
    return tuple(sorted(mounts, key=lambda m: m.joint)), n


def state_names(model) -> tuple[str, ...]:
    mounts, n = _layout(model)
    names = [f"q{j + 1}" for j in range(n)] + [f"qd{j + 1}" for j in range(n)]
    for m in mounts:
        names += [f"{s}_{m.actuator}" for s in CYLINDER_STATE]
    return tuple(names) + LEG_ACCUMULATORS + tuple(TORQUE_SENSOR.format(j + 1) for j in range(n))


def state_units(model) -> tuple[str, ...]:
    mounts, n = _layout(model)
    return (("rad",) * n + ("rad/s",) * n + CYLINDER_STATE_UNITS * len(mounts) + ("J",) * len(LEG_ACCUMULATORS)
            + ("N m",) * n)


def env_names(model) -> tuple[str, ...]:
    _, n = _layout(model)
    return tuple(f"q_h{j + 1}" for j in range(n)) + ("F_ext_x", "F_ext_y", "F_ext_z")


def output_names(model) -> tuple[str, ...]:
    mounts, n = _layout(model)
    per_joint = lambda p: tuple(f"{p}{j + 1}" for j in range(n))  # noqa: E731
    per_cyl = lambda p: tuple(f"{p}_{m.actuator}" for m in mounts)  # noqa: E731
    return (per_joint("q") + per_joint("qd") + per_cyl("P1") + per_cyl("P2") + per_joint("tau_h")
            + ("foot_x", "foot_y", "foot_z", "F_g_x", "F_g_y", "F_g_z") + per_cyl("Fa") + per_cyl("x")
            + per_cyl("T1") + per_cyl("T2") + ("E_mech", "E_g") + per_cyl("P1_true") + per_cyl("P2_true")
            + tuple(f"tau_h{j + 1}_true" for j in range(n)))


def parameters(model) -> tuple[LegParameter, ...]:
    """Runtime parameters of ``leg_plant_step``: the cylinders' shared ones (defaults as derive/plant.py's,
    the valve lag the first actuator's) and the leg's."""
    mounts, n = _layout(model)
    cyl = {q.name: q for q in plant.parameters(cylinder_rig(model, mounts[0].actuator))}
    out = [LegParameter(k, cyl[k].unit, cyl[k].doc + " (every cylinder)", cyl[k].default) for k in SHARED]
    out += [
        LegParameter("m_pist", "kg", "moving mass of each piston and rod (reflected inertia m r^2)", 0.2),
        LegParameter("m_p", "kg", "payload: a point mass at the foot", 0.0),
        LegParameter("z_g", "m", "ground height in the base frame (z up)", -1.0),
        LegParameter("k_g", "N/m", "ground contact stiffness", 1e5),
        LegParameter("b_g", "N s/m", "ground contact damping", 300.0),
        LegParameter("mu_g", "1", "ground friction coefficient", 0.8),
        LegParameter("v_slip", "m/s", "regularisation velocity of the ground friction", 0.01),
    ]
    out += [LegParameter(f"k_h{j + 1}", "N m/rad", f"person's stiffness on joint {j + 1} towards q_h{j + 1}", 0.0)
            for j in range(n)]
    out += [LegParameter(f"b_h{j + 1}", "N m s/rad", f"person's damping on joint {j + 1}", 0.0) for j in range(n)]
    out += [LegParameter("f_force", "Hz", "bandwidth of the joint torque sensors (first order; 0: ideal)", 0.0)]
    return tuple(out)


def _linkage(model):
    # mechanism.derive is cached by the DH rows; the translation to CasADi takes 0.1 s
    return mechanism.casadi_functions(mechanism.derive(mechanism.links_from_model(model["mechanism"])))


def rhs_function(model) -> ca.Function:
    """``leg_rhs(state, u_cmd[k], env, params) -> (state_rate, y)``: the truth model above."""
    mounts, n = _layout(model)
    k = len(mounts)
    lin = _linkage(model)
    trans = transmission.transmission_function(mounts, n)
    rigs = [cylinder_rig(model, m.actuator) for m in mounts]
    cyl_rhs = [plant.rhs_function(r) for r in rigs]
    cyl_par_names = [q.name for q in plant.parameters(rigs[0])]
    names = state_names(model)
    pnames = [q.name for q in parameters(model)]

    X = ca.SX.sym("state", len(names))
    U = ca.SX.sym("u_cmd", k)
    E = ca.SX.sym("env", len(env_names(model)))
    Pv = ca.SX.sym("params", len(pnames))
    s = {nm: X[i] for i, nm in enumerate(names)}
    p = {nm: Pv[i] for i, nm in enumerate(pnames)}
    q = ca.vertcat(*[s[f"q{j + 1}"] for j in range(n)])
    qd = ca.vertcat(*[s[f"qd{j + 1}"] for j in range(n)])
    q_h = E[:n]
    F_ext = E[n:n + 3]
    m_p = p["m_p"]

    x, r, B = trans(q)
    xd = r * qd  # one cylinder per joint, in joint order
    dr = ca.jtimes(r, q, ca.DM.ones(n))  # r_j'(q_j): each r depends on its own joint only
    cyl_params = ca.vertcat(*[p[nm] if nm in SHARED else ca.SX(FIXED[nm]) for nm in cyl_par_names])
    forces, cyl_rates, cyl_y = [], [], []
    for i, (m, f) in enumerate(zip(mounts, cyl_rhs)):
        st = {nm: s[f"{nm}_{m.actuator}"] for nm in CYLINDER_STATE}
        full = ca.vertcat(*[x[i] if nm == "x" else xd[i] if nm == "xdot" else st[nm] if nm in st else ca.SX(0)
                            for nm in plant.STATE])
        rate, y = f(full, U[i], ca.DM.zeros(len(plant.ENV)), cyl_params)
        forces.append(UNIT_MASS * rate[plant.STATE.index("xdot")])
        cyl_rates.append(ca.vertcat(*[rate[plant.STATE.index(nm)] for nm in CYLINDER_STATE]))
        cyl_y.append({nm: y[plant.OUTPUTS.index(nm)] for nm in ("Fa", "T1", "T2", "P1", "P2", "P1_true", "P2_true")})
    F = ca.vertcat(*forces)

    M = lin["leg_mass_matrix"](q, m_p) + ca.diag(p["m_pist"] * r * r)
    C = lin["leg_coriolis"](q, qd, m_p) + ca.diag(p["m_pist"] * r * dr * qd)
    g = lin["leg_gravity"](q, m_p)
    foot, Jf = lin["leg_foot"](q)
    vf = ca.mtimes(Jf, qd)

    kh = ca.vertcat(*[p[f"k_h{j + 1}"] for j in range(n)])
    bh = ca.vertcat(*[p[f"b_h{j + 1}"] for j in range(n)])
    tau_h = kh * (q_h - q) - bh * qd

    delta = p["z_g"] - foot[2]
    ddelta = -vf[2]
    F_n = ca.if_else(delta > 0, ca.fmax(0, p["k_g"] * delta + p["b_g"] * ddelta), 0)
    v_slip = ca.fmax(p["v_slip"], plant.RATE_FLOOR)
    slip = ca.sqrt(vf[0] ** 2 + vf[1] ** 2 + v_slip ** 2)
    F_g = ca.vertcat(-p["mu_g"] * F_n * vf[0] / slip, -p["mu_g"] * F_n * vf[1] / slip, F_n)
    pen = ca.fmax(delta, 0)
    E_g = 0.5 * p["k_g"] * pen * pen
    dE_g = p["k_g"] * pen * ddelta
    P_g = ca.dot(F_g, vf)
    D_g = -P_g - dE_g

    tau = ca.mtimes(B, F) + tau_h + ca.mtimes(Jf.T, F_g + F_ext) - ca.mtimes(C, qd) - g
    qdd = mechanism.cholesky_solve(M, tau)  # M + M_pist is symmetric positive definite
    T_kin, V_pot = lin["leg_energy"](q, qd, m_p)
    E_mech = T_kin + 0.5 * p["m_pist"] * ca.sumsqr(r * qd) + V_pot

    # torque sensors (as derive/plant.py's Fh sensor): s' = w (tau_h - s), ideal for w <= 0 or w h > 1
    h_sub = p["dt"] / plant.N_SUBSTEPS
    w = 2 * math.pi * ca.fmax(p["f_force"], 0.0)
    ideal = ca.logic_or(w <= 0, w * h_sub > 1)
    sensor = ca.vertcat(*[s[TORQUE_SENSOR.format(j + 1)] for j in range(n)])
    sensor_rate = (tau_h - sensor) * ca.fmin(w, 1 / ca.fmax(h_sub, plant.RATE_FLOOR))
    sensed = ca.if_else(ideal, tau_h, sensor)

    rate = ca.vertcat(qd, qdd, *cyl_rates, ca.dot(tau_h, qd), ca.dot(F_ext, vf), P_g, D_g, sensor_rate)
    out = {}
    for j in range(n):
        out[f"q{j + 1}"], out[f"qd{j + 1}"] = q[j], qd[j]
        out[f"tau_h{j + 1}"], out[f"tau_h{j + 1}_true"] = sensed[j], tau_h[j]
    for i, m in enumerate(mounts):
        for nm in ("P1", "P2", "Fa", "T1", "T2", "P1_true", "P2_true"):
            out[f"{nm}_{m.actuator}"] = cyl_y[i][nm]
        out[f"x_{m.actuator}"] = x[i]
    out.update(foot_x=foot[0], foot_y=foot[1], foot_z=foot[2], F_g_x=F_g[0], F_g_y=F_g[1], F_g_z=F_g[2],
               E_mech=E_mech, E_g=E_g)
    y = ca.vertcat(*[out[nm] for nm in output_names(model)])
    return ca.Function("leg_plant_rhs", [X, U, E, Pv], [rate, y], ["state", "u_cmd", "env", "params"],
                       ["state_rate", "y"])


def init_function(model, rhs: ca.Function) -> ca.Function:
    """``leg_plant_init(q, qd, P2[k], T, env, params) -> state``: at rest in torque balance.

    Chambers at ``T``, valves closed, accumulators zero, sensors at the truth; each cylinder's ``P1`` is
    chosen so that ``q'' = 0``: with every ``Fa = 0`` the rhs gives ``q''_0``, the cylinders must add the
    joint torques ``(M + M_pist) (-q''_0)``, i.e. piston forces ``F_j = tau_j / r_j`` (one cylinder per
    joint), ``P1 = (F + P2 A2 + Po Ap)/A1`` floored at 1 kPa. Not in balance if a floor or a stop acts.
    """
    mounts, n = _layout(model)
    k = len(mounts)
    names = state_names(model)
    lin = _linkage(model)
    trans = transmission.transmission_function(mounts, n)
    pnames = [q.name for q in parameters(model)]
    q, qd, P2, T = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("P2", k), ca.SX.sym("T")
    E = ca.SX.sym("env", len(env_names(model)))
    Pv = ca.SX.sym("params", len(pnames))
    p = {nm: Pv[i] for i, nm in enumerate(pnames)}
    x, r, _ = trans(q)
    cyls = [plant.Rig.from_model(cylinder_rig(model, m.actuator)) for m in mounts]

    kh = ca.vertcat(*[p[f"k_h{j + 1}"] for j in range(n)])
    bh = ca.vertcat(*[p[f"b_h{j + 1}"] for j in range(n)])
    tau_h = kh * (E[:n] - q) - bh * qd  # the torque sensors start at the truth

    def state(P1):
        vals = {f"q{j + 1}": q[j] for j in range(n)}
        vals.update({TORQUE_SENSOR.format(j + 1): tau_h[j] for j in range(n)})
        vals.update({f"qd{j + 1}": qd[j] for j in range(n)})
        for i, (m, c) in enumerate(zip(mounts, cyls)):
            V1 = c.A1 * ca.fmax(c.L1o + x[i], plant.LENGTH_FLOOR)
            V2 = c.A2 * ca.fmax(c.L2o - x[i], plant.LENGTH_FLOOR)
            vals.update({f"m1_{m.actuator}": P1[i] * V1 / (c.R * T), f"T1_{m.actuator}": T,
                         f"m2_{m.actuator}": P2[i] * V2 / (c.R * T), f"T2_{m.actuator}": T,
                         f"P1_sensor_{m.actuator}": P1[i], f"P2_sensor_{m.actuator}": P2[i]})
        return ca.vertcat(*[vals.get(nm, ca.SX(0)) for nm in names])

    P1_zero = ca.vertcat(*[(P2[i] * c.A2 + c.Po * c.Ap) / c.A1 for i, c in enumerate(cyls)])
    qdd0 = rhs(state(P1_zero), ca.DM.zeros(k), E, Pv)[0][n:2 * n]
    M = lin["leg_mass_matrix"](q, p["m_p"]) + ca.diag(p["m_pist"] * r * r)
    tau = -ca.mtimes(M, qdd0)
    Fa = tau / r
    P1 = ca.vertcat(*[ca.fmax((Fa[i] + P2[i] * c.A2 + c.Po * c.Ap) / c.A1, 1e3) for i, c in enumerate(cyls)])
    return ca.Function("leg_plant_init", [q, qd, P2, T, E, Pv], [state(P1)], ["q", "qd", "P2", "T", "env", "params"],
                       ["state"])


def operating_envelope(model) -> dict[str, dict[str, tuple[float, float]]]:
    """Physical ranges of every input element (random-point tests): joints over their travel and 5 %
    beyond (the stops act), chambers at 1.5-5 bar around mid-stroke, parameters over THEORY §8's suite."""
    mounts, n = _layout(model)
    state = {}
    for m in mounts:
        lo, hi = m.joint_range()
        pad = 0.05 * (hi - lo)
        state[f"q{m.joint}"] = (lo - pad, hi + pad)
        state[f"qd{m.joint}"] = (-3.0, 3.0)
    for m in mounts:
        c = plant.Rig.from_model(cylinder_rig(model, m.actuator))
        mid = c.stroke / 2
        V1, V2 = c.A1 * (c.L1o + mid), c.A2 * (c.L2o - mid)
        mass = lambda V: (1.5e5 * V / (c.R * c.To), 5e5 * V / (c.R * c.To))  # noqa: E731
        a = m.actuator
        state.update({f"m1_{a}": mass(V1), f"T1_{a}": (270.0, 330.0), f"m2_{a}": mass(V2), f"T2_{a}": (270.0, 330.0),
                      f"u_valve_{a}": (-c.u_max, c.u_max), f"W_stop_{a}": (-1.0, 1.0), f"D_fric_{a}": (-1.0, 1.0),
                      f"Q_wall_{a}": (-1.0, 1.0), f"H_in_{a}": (-1.0, 1.0), f"P1_sensor_{a}": (1.5e5, 5e5),
                      f"P2_sensor_{a}": (1.5e5, 5e5)})
    state.update({nm: (-1.0, 1.0) for nm in LEG_ACCUMULATORS})
    state.update({TORQUE_SENSOR.format(j + 1): (-30.0, 30.0) for j in range(n)})
    u_max = max(plant.Rig.from_model(cylinder_rig(model, m.actuator)).u_max for m in mounts)
    base = plant.operating_envelope(cylinder_rig(model, mounts[0].actuator))["params"]
    params = {nm: base[nm] for nm in SHARED}
    params.update({"m_pist": (0.0, 0.5), "m_p": (0.0, 5.0), "z_g": (-0.25, 0.0), "k_g": (1e4, 2e5),
                   "b_g": (0.0, 600.0), "mu_g": (0.0, 1.2), "v_slip": (5e-3, 5e-2)})
    params.update({f"k_h{j + 1}": (0.0, 50.0) for j in range(n)})
    params.update({f"b_h{j + 1}": (0.0, 2.0) for j in range(n)})
    params["f_force"] = base["f_force"]
    env = {f"q_h{j + 1}": state[f"q{j + 1}"] for j in range(n)}
    env.update({"F_ext_x": (-50.0, 50.0), "F_ext_y": (-50.0, 50.0), "F_ext_z": (-50.0, 50.0)})
    return {"state": state, "u_cmd": (-1.2 * u_max, 1.2 * u_max), "env": env, "params": params}


def functions(model) -> list:
    """``leg_plant_step`` and ``leg_plant_init`` as FunctionSpecs (host only), for the emit path."""
    from .spec import FunctionSpec, Port

    mounts, n = _layout(model)
    params = parameters(model)
    dt_index = [q.name for q in params].index("dt")
    rhs = rhs_function(model)
    init = init_function(model, rhs)
    names, units, outs = state_names(model), state_units(model), output_names(model)

    def one_substep(sx):
        h = sx["params"][dt_index] / plant.N_SUBSTEPS
        return {"next_state": plant.rk4_steps(rhs, sx["state"], sx["u_cmd"], sx["env"], sx["params"], h, 1)}

    def outputs_at_final_state(sx):
        return {"y": rhs(sx["state"], sx["u_cmd"], sx["env"], sx["params"])[1]}

    state_doc = "; ".join(f"{a} ({b})" for a, b in zip(names, units))
    par_port = Port("params", "mixed", "; ".join(f"{q.name} ({q.unit}): {q.doc}" for q in params),
                    elements=tuple(q.name for q in params), defaults=tuple(q.default for q in params))
    env_port = Port("env", "mixed", "person's intent per joint (rad); external force on the foot (N, base frame)",
                    elements=env_names(model))
    return [FunctionSpec(
        name="leg_plant_step",
        doc=f"truth plant of the leg: {plant.N_SUBSTEPS} fixed RK4 sub-steps of dt/{plant.N_SUBSTEPS} with energy accumulators",
        source="[R] tests/test_leg_plant.py",
        inputs=[Port("state", "mixed", state_doc, elements=names),
                Port("u_cmd", "m^2", "commanded valve openings, one per cylinder", size=len(mounts)),
                env_port, par_port],
        outputs=[Port("next_state", "mixed", "state after dt", elements=names),
                 Port("y", "mixed", "outputs after dt", elements=outs)],
        casadi_outputs=one_substep, repeat=plant.N_SUBSTEPS, finish_outputs=outputs_at_final_state, host_only=True,
    ), FunctionSpec(
        name="leg_plant_init",
        doc="leg plant state at rest in torque balance (valves closed, accumulators zero)",
        source="[R] tests/test_leg_plant.py::test_init_state_is_at_rest_in_balance",
        inputs=[Port("q", "rad", "joint angles", size=n), Port("qd", "rad/s", "joint velocities", size=n),
                Port("P2", "Pa", "chamber 2 pressure of each cylinder", size=len(mounts)),
                Port("T", "K", "gas temperature"), env_port, par_port],
        outputs=[Port("state", "mixed", "plant state", elements=names)],
        casadi_outputs=lambda sx: {"state": init(sx["q"], sx["qd"], sx["P2"], sx["T"], sx["env"], sx["params"])},
        host_only=True,
    )]


def numeric_parameters(model, **changes) -> list[float]:
    """The parameter vector with defaults, some changed by name (tests and studies)."""
    return parameter_vector(parameters(model), changes)


def parameter_vector(params, changes: dict) -> list[float]:
    """``params`` (:class:`LegParameter` rows) as a vector of their defaults, some changed by name."""
    values = {q.name: q.default for q in params}
    unknown = set(changes) - set(values)
    if unknown:
        raise KeyError(sorted(unknown))
    values.update(changes)
    return [float(values[q.name]) for q in params]


__all__ = ["cylinder_rig", "functions", "init_function", "numeric_parameters", "operating_envelope", "parameters",
           "rhs_function", "state_names", "output_names", "env_names"]
