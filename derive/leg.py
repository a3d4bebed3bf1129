"""The crawler leg's passive controller: a PHANToM master, three cylinders, a person on site [THEORY §8; laws R].

The controller family ``leg``. Three ports in joint space, chained (our [R] variant of THEORY §8's
two stage-1 laws in one; docs/theory.md "Crawler leg: the controller"):

    master (electric):   rho_m M_m(q_m) q_m'' = rho_m (tau_m + tau_op)        (tau_op, the operator: not measured)
    leg (3 cylinders):   M(q) q'' + C q' + g(q) = tau_a + f                   (f: the on-site person, measured)
    virtual:             Mv q_v'' = rho f + g(q_v) - rho_m beta_m tau_m - sum_i beta_i tau_a,i

``q_m`` is the master's joint vector mapped joint to joint onto the leg's (``q_m - MASTER_HOME``;
THEORY §8: the PHANToM and the leg share the yaw-pitch-pitch structure), ``M_m`` its apparent
inertia (derive/phantom.py), ``M, C, g`` the leg's without a payload (THEORY §8: treat the load as
unknown), ``Mv`` diagonal, and the virtual carries the leg's own weight (``g(q_v)``, stored as
``-U(q_v)``), so a payload is what the person and the amplification share.

**Stage 1.** Locked acceleration and two couplings, master-leg ``tau_1`` on ``E_1 = q_m - q`` and
leg-virtual ``tau_0`` on ``E_0 = q - q_v``::

    ML = rho_m M_m + M + Mv,        aL = ML^-1 ((1 + rho) f - C q' - g(q) + g(q_v))      (a Cholesky solve)
    tau_1 = KPm E_1 + KDm E_1',     tau_0 = KP E_0 + KD E_0'
    tau_a,d = M aL + C q' + g(q) - f + tau_1 - tau_0 + tau_ff,     tau_m,d = M_m aL - tau_1 / rho_m
    tau_ff,i = r_i F_ff tanh(r_i q_v,i' / V_FF)    friction feedforward (THEORY §8), on the leg only: the virtual
                                                 feels the cylinders' torques without it (docs/theory.md item 8)

On the design model this gives ``q_m'' = aL - (rho_m M_m)^-1 tau_1``, ``q'' = aL + M^-1 (tau_1 - tau_0)``,
``q_v'' = aL + Mv^-1 tau_0`` (tests/test_leg.py::test_stage1_gives_the_chained_closed_loop): the three move
together with the locked acceleration, the couplings pull them together. At rest with a payload
(master free, ``q_v = q``) the only equilibrium has ``(1 + rho) f = g_payload``: the person holds
``1/(1 + rho)`` of it (on-site amplification, THEORY §8); with the operator holding the master the
coupling ``tau_1`` carries it (teleoperation). ``tau_a,d'`` is CasADi ``jtimes`` along the design
model's accelerations (measured cylinder forces, the master's command); per cylinder
``Fad = tau_a,d / r``, ``Fad' = (tau_a,d' - Fad r' q')/r`` (derive/transmission.py's ``r(q)``).

**Stage 2 and the bounds** are the teleoperator's per-actuator helpers (derive/teleoperator.py
``tele_actuator_energy``/``tele_actuator_step``, derive/hpa.py's laws) with the virtual velocity
``r_i q_v,j'`` (THEORY §8) and the mid-step virtual exchange ``Fa_i r_i q_v,j'_mid``. The
electric master's torque is scaled towards zero as an electric master's force is (§7), against
``tau_m . (q_m'_mid - beta_m q_v'_mid)``, and limited to ``tau_max``.

**Flywheels**, one per port, with §6.3's measured, telescoping update (the master's weighted by
``rho_m`` in the certificate). **The virtual's energy is exact**: the trapezoidal step changes its
kinetic energy by exactly the force times ``dq_v``; the gravity force (evaluated at the mid-step, and
only on the joints whose cylinder is coupled, ``beta_j = 1``: a decoupled joint's virtual would
otherwise "fall up" under the leg's inverted weight, which ran it 80 degrees away in a hard press) and
any anti-windup pull of ``q_v`` (which changes ``U(q_v)``, THEORY §8) make a difference between the
virtual's energy and what the step books, ``S_v + F . dq_v`` with ``F`` the forces of the ports. When
the difference is a gain it is taken out of the virtual's kinetic energy, and when it is a loss it is
reported as ``discarded``; a pull that the kinetic energy and the master's tank reserve cannot pay
together is skipped; what the kinetic energy cannot pay is charged to the master's tank.
**The master-leg coupling** is limited to ``rho_m tau_max`` per joint: the master can reflect no
more, and a leg pushing harder than the operator feels drained the thigh's tank in a hard press.
**Anti-windup** (§6.3 item 3) pulls ``q_v`` towards ``q`` while any valve saturates, is limited or
decoupled, within ``aw_gap`` / ``aw_speed`` and without letting any ``|q_v,j'|`` grow.

**Bad measurements** (a joint or master angle beyond pi, a speed beyond 20 rad/s, a pressure or a
piston position out of the amplifier's limits, a torque beyond 1 kN m, NaN) close every valve, zero
the master's torque and set status bit 1; a corrupted state is re-initialised (bit 64); a
parameter outside its range is clamped (bit 128). The other bits are the amplifier's.

Emitted: ``controller_init(meas, params) -> state``, ``controller_step(state, meas, params) ->
(u, next_state, diag, command)``; ``u = (u_<cylinder>..., tau_m1..3)``, derive/crawler_plant.py's order.
"""
from __future__ import annotations

import math

import casadi as ca

from . import command, crawler_plant, hpa, leg_plant, mechanism, transmission
from . import teleoperator as tele_ctl
from .spec import FunctionSpec, Port

TAKES_SYSTEM = True  # derive/catalog.py passes the whole model

JOINTS = 3
MASTER_HOME = crawler_plant.MASTER_HOME  # rad: the PHANToM posture that maps to q = 0
SHARED_STATE = tuple(f"{k}{j}" for k in ("qv", "qvd", "f", "fd", "qd_f", "qmd_f") for j in (1, 2, 3)) + ("S_virtual",)
PORT_STATE = ("E_f", "W_prev", "Fa_prev", "x_prev", "virtual_pending", "u_valve")
MASTER_STATE = ("E_f_master", "tau_prev1", "tau_prev2", "tau_prev3", "qm_prev1", "qm_prev2", "qm_prev3",
                "virtual_pending_master")
SHARED_DIAG = (("status",) + tuple(f"{k}{j}" for k in ("qv", "qvd", "f", "tau_1_", "tau_0_") for j in (1, 2, 3))
               + ("discarded", "virtual_work", "S_virtual", "E_f_weighted"))
PORT_DIAG = ("Fad", "Fad_dot", "Fa", "tau_a", "W_act", "W_e", "E_f", "beta", "u_des", "delta")
MASTER_DIAG = ("tau_md1", "tau_md2", "tau_md3", "E_f_master", "beta_master")
PER_JOINT_GAINS = ("Mv", "KP", "KD", "KPm", "KDm")
SHARED_GAINS = ("lam", "f_cutoff", "v_tau", "tau_v", "tau_aw", "dt", "aw_gap", "aw_speed", "tau_max", "friction_ff",
                "master_locked")
TANK_GAINS = hpa.TANK_GAINS
# clamps inside the C (a NaN becomes an end)
PARAM_RANGES = {"rho": (0.0, 100.0), "rho_m": (1e-3, 100.0), "Mv": (1e-5, 10.0), "KP": (0.0, 1e5), "KD": (0.0, 1e3),
                "KPm": (0.0, 1e5), "KDm": (0.0, 1e3), "lam": (0.0, 1e6), "f_cutoff": (1e-3, 1e4),
                "v_tau": (1e-6, 1.0), "tau_v": (1e-6, 1.0), "tau_aw": (1e-6, 100.0), "dt": (1e-6, 1.0),
                "aw_gap": (1e-6, 1.0), "aw_speed": (1e-6, 100.0), "tau_max": (0.0, 100.0), "friction_ff": (0.0, 100.0),
                "master_locked": (0.0, 1.0),
                "E_min": (-1e12, 1e12), "E_max": (-1e12, 1e12), "E_f0": (-1e12, 1e12)}
UNITS = {"rho": "1", "rho_m": "1", "Mv": "kg m^2", "KP": "N m/rad", "KD": "N m s/rad", "KPm": "N m/rad",
         "KDm": "N m s/rad", "lam": "1/s", "f_cutoff": "Hz", "v_tau": "s", "tau_v": "s", "tau_aw": "s", "dt": "s",
         "aw_gap": "rad", "aw_speed": "rad/s", "tau_max": "N m", "friction_ff": "N", "master_locked": "1", "E_min": "J", "E_max": "J", "E_f0": "J"}
# what a scenario may set (low, high, low_open, high_open, doc)
SCENARIO_GAINS = {
    "rho": (0.0, 5.0, False, False, "on-site amplification: the leg adds rho times the person's torque"),
    "rho_m": (0.1, 10.0, False, False, "power scaling at the master (THEORY §7)"),
    "Mv": (1e-4, 1.0, False, False, "virtual inertia of this joint"),
    "KP": (0.0, 2e3, False, False, "leg-virtual stiffness of this joint"),
    "KD": (0.0, 50.0, False, False, "leg-virtual damping of this joint"),
    "KPm": (0.0, 2e3, False, False, "master-leg stiffness of this joint"),
    "KDm": (0.0, 50.0, False, False, "master-leg damping of this joint"),
    "lam": (0.0, 1e4, False, False, "force-error energy decay rate lambda"),
    "f_cutoff": (1.0, 200.0, False, False, "torque sensors' filter cut-off"),
    "v_tau": (1e-4, 0.02, False, False, "velocity filter time constant"),
    "tau_v": (1e-3, 8e-3, False, False, "valve lag the controller assumes"),
    "tau_aw": (1e-3, 1.0, False, False, "anti-windup pull time constant"),
    "aw_gap": (1e-3, 0.2, False, False, "largest lead of the virtual joint over the leg's"),
    "aw_speed": (1e-3, 5.0, False, False, "largest speed of the virtual joint relative to the leg's"),
    "tau_max": (0.0, 5.0, False, False, "master motors' torque limit the controller commands"),
    "friction_ff": (0.0, 20.0, False, False, "Coulomb friction of each cylinder fed forward along the virtual's motion"),
    "master_locked": (0.0, 1.0, False, False, "1: the master moves with the locked system (teleoperation, §7); 0: it "
                      "only follows the leg (on-site amplification: an unknown payload's steady acceleration of the "
                      "locked system drove a free master into its stops)"),
    "E_min": (0.0, 1e3, False, False, "flywheel lower bound of this port"),
    "E_max": (0.0, 1e3, True, False, "flywheel upper bound of this port"),
    "E_f0": (0.0, 1e3, False, False, "initial flywheel energy of this port"),
}
LIMITS = {"q": math.pi, "qd": 20.0, "tau": 1e3}
# Defaults per joint (docs/theory.md "Crawler leg: the controller", items 1-2), tuned on the shipped
# scenarios with valve lags of 2-5 ms against the controller's 3 ms and friction 2-6 N:
# - virtual inertia Mv = 6 r^2 (r the moment arm at q = 0; THEORY §8 starts at 1.5 r^2);
# - the leg-virtual stiffness puts that mode at OMEGA_V on each joint's shape mass
#   M_E = (1/M_jj + 1/Mv)^-1, KP = OMEGA_V^2 M_E, with no damping (KD = 0): with KD = 2 OMEGA_V M_E
#   the knee limit-cycled at a 5 ms lag and 2 N of friction (62 mrad on leg_adb), with KD = 0 it
#   stays at 1.7 mrad. THEORY §8's 8 x 4500 r^2 with 1.5 r^2 put the mode at 155 rad/s and saturated
#   every valve (148 mrad on the knee); a rule in r alone left the light knee at 87 rad/s;
# - the master-leg mode at OMEGA_MS on mu = (1/(rho_m Mm_jj) + 1/M_jj)^-1, KPm = OMEGA_MS^2 mu,
#   KDm = 0.004 KPm (0.002, THEORY §7's ratio, also limit-cycled at 5 ms); 130 rather than §7's
#   120 rad/s puts hard contact on the thigh within 0.6 mrad/N, and the thigh's 136 rad/s its free
#   motion within 1 mrad at 6 N of friction in the randomised runs (146 limit-cycles at 2 N and 5 ms).
MV_PER_R2, OMEGA_V, KDM_RATIO = 6.0, 40.0, 0.004
OMEGA_MS = (130.0, 136.0, 130.0)  # rad/s per joint
FRICTION_FF = 1.0  # N: fed forward along the virtual's motion (docs/theory.md "Crawler leg: the controller" item 8)
DEFAULT_RHO = 0.0  # teleoperation; on-site amplification sets rho (THEORY §8's lift: 3)
STATUS_BITS = hpa.STATUS_BITS


def cylinders(model) -> tuple[str, ...]:
    return crawler_plant.cylinders(model)


def _mounts(model):
    return leg_plant._layout(model)[0]


def _designs(model):
    return [hpa.Design(leg_plant.cylinder_rig(model, a)) for a in cylinders(model)]


def _keys(model):
    return [tele_ctl._design_key(leg_plant.cylinder_rig(model, a)) for a in cylinders(model)]


def layout(model) -> dict[str, tuple[str, ...]]:
    cyls = cylinders(model)
    meas = [f"q{j}" for j in (1, 2, 3)] + [f"qd{j}" for j in (1, 2, 3)]
    meas += [f"P1_{a}" for a in cyls] + [f"P2_{a}" for a in cyls] + [f"tau_h{j}" for j in (1, 2, 3)]
    meas += [f"qm{j}" for j in (1, 2, 3)] + [f"qmd{j}" for j in (1, 2, 3)]
    state = list(SHARED_STATE) + [f"{k}_{a}" for a in cyls for k in PORT_STATE] + list(MASTER_STATE)
    diag = list(SHARED_DIAG) + [f"{k}_{a}" for a in cyls for k in PORT_DIAG] + list(MASTER_DIAG)
    params = ["rho", "rho_m"] + [f"{k}{j}" for k in PER_JOINT_GAINS for j in (1, 2, 3)] + list(SHARED_GAINS)
    params += [f"{k}_{p}" for p in (*cyls, "master") for k in TANK_GAINS]
    u = [f"u_{a}" for a in cyls] + ["tau_m1", "tau_m2", "tau_m3"]
    return {"meas": tuple(meas), "state": tuple(state), "diag": tuple(diag), "u": tuple(u), "params": tuple(params)}


def _base(name: str) -> str:
    for k in TANK_GAINS:
        if name.startswith(k + "_"):
            return k
    for k in PER_JOINT_GAINS:
        if name[:-1] == k and name[-1] in "123":
            return k
    return name


def _linkage(model):
    return leg_plant._linkage(model)


def posture_numbers(model) -> dict:
    """Moment arms and the diagonals of ``M`` and ``M_m`` at the posture ``q = 0`` (the defaults' scale)."""
    trans = transmission.transmission_function(_mounts(model), JOINTS)
    r = [float(v) for v in ca.DM(trans(ca.DM.zeros(JOINTS))[1]).full().ravel()]
    M = ca.DM(_linkage(model)["leg_mass_matrix"](ca.DM.zeros(JOINTS), 0.0)).full()
    Mm = ca.DM(crawler_plant.master_inertia(ca.DM(MASTER_HOME), ca.DM.zeros(3), float(model["master"]["mass"]))[0])
    Mm = ca.evalf(Mm).full()
    return {"r": r, "M": [float(M[j, j]) for j in range(JOINTS)], "Mm": [float(Mm[j, j]) for j in range(JOINTS)]}


def default_gains(model) -> dict[str, float]:
    """THEORY §8's starting values (module constants), the amplifier's rates and filters, and per port
    the amplifier's tank values scaled to that cylinder (the master's: the amplifier's reference tank)."""
    pn = posture_numbers(model)
    rho_m = 1.0
    out = {"rho": DEFAULT_RHO, "rho_m": rho_m}
    for j in range(JOINTS):
        r2 = pn["r"][j] ** 2
        mu = 1.0 / (1.0 / (rho_m * pn["Mm"][j]) + 1.0 / pn["M"][j])
        Mv = MV_PER_R2 * r2
        M_E = 1.0 / (1.0 / pn["M"][j] + 1.0 / Mv)
        out.update({f"Mv{j + 1}": Mv, f"KP{j + 1}": OMEGA_V ** 2 * M_E, f"KD{j + 1}": 0.0,
                    f"KPm{j + 1}": OMEGA_MS[j] ** 2 * mu, f"KDm{j + 1}": KDM_RATIO * OMEGA_MS[j] ** 2 * mu})
    out.update({k: hpa.DEFAULT_GAINS[k] for k in SHARED_GAINS if k in hpa.DEFAULT_GAINS})
    out["aw_gap"], out["aw_speed"] = 0.05, 1.0  # rad, rad/s
    out["tau_max"] = float(model["master"]["force_limit"]) * float(crawler_plant.phantom.L1)
    out["friction_ff"] = FRICTION_FF
    out["master_locked"] = 1.0
    for a in cylinders(model):
        scale = hpa.tank_scale(leg_plant.cylinder_rig(model, a))
        for k in TANK_GAINS:
            out[f"{k}_{a}"] = hpa.DEFAULT_GAINS[k] * scale
    for k in TANK_GAINS:
        out[f"{k}_master"] = hpa.DEFAULT_GAINS[k]
    return {k: out[k] for k in layout(model)["params"]}


def _parameters(vec, names):
    return hpa.clamped_parameters(vec, {n: PARAM_RANGES[_base(n)] for n in names})


def _vec(d, prefix):
    return ca.vertcat(*[d[f"{prefix}{j}"] for j in (1, 2, 3)])


STAGE1_GAINS = ("rho", "rho_m", *(f"{k}{j}" for k in PER_JOINT_GAINS for j in (1, 2, 3)), "dt", "tau_max",
                "friction_ff", "master_locked")
V_FF = 0.01  # m/s: the friction feedforward's regularisation, tanh(r q_v' / V_FF)


def stage1_function(model) -> ca.Function:
    """``leg_stage1(z, fd, Fa, r, gains) -> (tau_a,d, tau_a,d', tau_m,d, tau_1, tau_0, q_m''_model, g(q_v,mid))``,
    ``z = (q, q', q_m - home, q_m', q_v, q_v', f)``, ``gains`` in :data:`STAGE1_GAINS` order; ``tau_a,d'`` by
    ``jtimes`` along ``z' = (q', q''_model, q_m', q_m''_model, q_v', q_v''_model, f')``."""
    lin = _linkage(model)
    M_p = float(model["master"]["mass"])
    z, fd, Fa, r = ca.SX.sym("z", 21), ca.SX.sym("fd", 3), ca.SX.sym("Fa", 3), ca.SX.sym("r", 3)
    G = ca.SX.sym("gains", len(STAGE1_GAINS))
    g = {k: G[i] for i, k in enumerate(STAGE1_GAINS)}
    q, qd, qm, qmd, qv, qvd, f = (z[3 * i:3 * i + 3] for i in range(7))
    rho, rho_m, dt = g["rho"], g["rho_m"], g["dt"]
    Mv = _vec(g, "Mv")
    M = lin["leg_mass_matrix"](q, 0.0)
    h = ca.mtimes(lin["leg_coriolis"](q, qd, 0.0), qd) + lin["leg_gravity"](q, 0.0)
    Mm = crawler_plant.master_inertia(qm + ca.DM(MASTER_HOME), qmd, M_p)[0]
    g_v = lin["leg_gravity"](qv + 0.5 * dt * qvd, 0.0)
    kappa = g["master_locked"]  # 1: the master moves with the locked system (§7); 0: it only follows the leg
    ML = kappa * rho_m * Mm + M + ca.diag(Mv)
    aL = mechanism.cholesky_solve(ML, (1 + rho) * f - h + g_v)
    # the master reflects at most tau_max: the leg pushes through the coupling no harder (rho_m tau_max)
    limit = rho_m * g["tau_max"]
    tau_1 = ca.fmin(ca.fmax(_vec(g, "KPm") * (qm - q) + _vec(g, "KDm") * (qmd - qd), -limit), limit)
    tau_0 = _vec(g, "KP") * (q - qv) + _vec(g, "KD") * (qd - qvd)
    # friction feedforward on each cylinder, along the virtual's motion (smooth: the measured speed is noisy)
    tau_ff = r * g["friction_ff"] * ca.tanh(r * qvd / V_FF)
    tau_a = ca.mtimes(M, aL) + h - f + tau_1 - tau_0 + tau_ff
    tau_m = kappa * ca.mtimes(Mm, aL) - tau_1 / rho_m
    # design-model accelerations: the measured cylinder torques, the master's own command, no operator
    tau_meas = r * Fa
    qdd = mechanism.cholesky_solve(M, tau_meas + f - h)
    qmdd = mechanism.cholesky_solve(Mm, tau_m)
    qvdd = (rho * f + g_v - rho_m * tau_m - (tau_meas - tau_ff)) / Mv
    z_dot = ca.vertcat(qd, qdd, qmd, qmdd, qvd, qvdd, fd)
    return ca.Function("leg_stage1", [z, fd, Fa, r, G],
                       [tau_a, ca.jtimes(tau_a, z, z_dot), tau_m, tau_1, tau_0, qmdd, g_v, tau_ff],
                       ["z", "fd", "Fa", "r", "gains"],
                       ["tau_a", "tau_a_dot", "tau_m", "tau_1", "tau_0", "qm_ddot", "g_v", "tau_ff"])


def stage1(model, q, qd, qm, qmd, qv, qvd, f, fd, Fa, r, prm):
    """:func:`stage1_function` on the controller's expressions."""
    G = ca.vertcat(*[prm[k] for k in STAGE1_GAINS])
    return stage1_function(model)(ca.vertcat(q, qd, qm, qmd, qv, qvd, f), fd, Fa, r, G)


def _meas_ok(designs, m, x, r):
    checks = []
    for j in (1, 2, 3):
        checks += [ca.fabs(m[f"q{j}"]) <= LIMITS["q"], ca.fabs(m[f"qd{j}"]) <= LIMITS["qd"],
                   ca.fabs(m[f"qm{j}"]) <= LIMITS["q"], ca.fabs(m[f"qmd{j}"]) <= LIMITS["qd"],
                   ca.fabs(m[f"tau_h{j}"]) <= LIMITS["tau"]]
    for i, (d, a) in enumerate(designs):
        checks.append(hpa._measurement_ok(d, {"x": x[i], "xdot": 0.0, "P1": m[f"P1_{a}"], "P2": m[f"P2_{a}"],
                                              "Fh": 0.0}))
    return tele_ctl._all(checks)


def _safe(m, ok, cyls):
    out = {}
    for k, v in m.items():
        if k.startswith(("P1_", "P2_")):
            out[k] = ca.if_else(ok, v, 2e5)
        elif k.startswith("qm") and not k.startswith("qmd"):
            out[k] = ca.if_else(ok, v, MASTER_HOME[int(k[-1]) - 1])
        else:
            out[k] = ca.if_else(ok, v, 0.0)
    return out


def _state_ok(s, prm, cyls, designs):
    checks = [ca.fabs(s[f"qv{j}"]) <= 2 * LIMITS["q"] for j in (1, 2, 3)]
    checks += [ca.fabs(s[f"{k}{j}"]) <= 100.0 for k in ("qvd", "qd_f", "qmd_f") for j in (1, 2, 3)]
    checks += [ca.fabs(s[f"f{j}"]) <= 1e5 for j in (1, 2, 3)] + [ca.fabs(s[f"fd{j}"]) <= 1e9 for j in (1, 2, 3)]
    checks.append(ca.fabs(s["S_virtual"]) <= 1e6)
    for a, d in zip(cyls, designs):
        ps = {k: s[f"{k}_{a}"] for k in PORT_STATE}
        checks += [ca.logic_and(ps["E_f"] >= -1e12, ps["E_f"] <= prm[f"E_max_{a}"] + 1e-9 * ca.fabs(prm[f"E_max_{a}"])
                                + 1e-12),
                   ca.logic_and(ps["W_prev"] >= 0.5 * hpa.REINIT_MARKER, ps["W_prev"] <= 1e9),
                   ca.fabs(ps["x_prev"]) <= 1 + 2 * d.stroke, ca.fabs(ps["Fa_prev"]) <= 1e7,
                   ca.fabs(ps["virtual_pending"]) <= 1e6, ca.fabs(ps["u_valve"]) <= 2 * d.u_max]
    E_max = prm["E_max_master"]
    checks += [s["E_f_master"] >= -1e12, s["E_f_master"] <= E_max + 1e-9 * ca.fabs(E_max) + 1e-12,
               ca.fabs(s["virtual_pending_master"]) <= 1e6]
    checks += [ca.fabs(s[f"tau_prev{j}"]) <= 1e3 for j in (1, 2, 3)]
    checks += [ca.fabs(s[f"qm_prev{j}"]) <= 2 * LIMITS["q"] for j in (1, 2, 3)]
    return tele_ctl._all(checks)


def _virtual_energy(lin, Mv, qv, qvd):
    """``S_v = 1/2 qv'^T Mv qv' - U(qv)``: the virtual's kinetic energy and its inverted gravity potential."""
    return 0.5 * ca.dot(Mv * qvd, qvd) - lin["leg_energy"](qv, ca.DM.zeros(3), 0.0)[1]


def _step(model, s_raw, m_raw, prm):
    cyls = cylinders(model)
    designs = _designs(model)
    keys = _keys(model)
    lin = _linkage(model)
    trans = transmission.transmission_function(_mounts(model), JOINTS)
    dt, rho, rho_m = prm["dt"], prm["rho"], prm["rho_m"]
    Mv = _vec(prm, "Mv")

    q_raw = _vec(m_raw, "q")
    x_raw = trans(ca.if_else(ca.logic_and(ca.fabs(q_raw[0]) <= 4, ca.logic_and(ca.fabs(q_raw[1]) <= 4,
                                                                                ca.fabs(q_raw[2]) <= 4)),
                             q_raw, ca.DM.zeros(JOINTS)))[0]
    ok = _meas_ok(list(zip(designs, cyls)), m_raw, x_raw, None)
    m = _safe(m_raw, ok, cyls)
    q, qd_raw = _vec(m, "q"), _vec(m, "qd")
    qm = _vec(m, "qm") - ca.DM(MASTER_HOME)
    qmd_raw = _vec(m, "qmd")
    tau_h = _vec(m, "tau_h")
    x, r_raw, _ = trans(q)
    r0 = posture_numbers(model)["r"]
    r = ca.vertcat(*[ca.if_else(r_raw[i] >= 0, ca.fmax(r_raw[i], 0.2 * abs(r0[i])), ca.fmin(r_raw[i], -0.2 * abs(r0[i])))
                     for i in range(JOINTS)])
    q_sym = ca.SX.sym("q", JOINTS)
    dr = ca.Function("dr", [q_sym], [ca.jtimes(trans(q_sym)[1], q_sym, ca.DM.ones(JOINTS))])(q)  # r_j'(q_j)

    # shared helpers of the teleoperator (one C function per cylinder design)
    first = keys[0]
    code = [tele_ctl._side_functions(d, k) if k == first else None for d, k in zip(designs, keys)]
    sense = []
    for i, (a, d) in enumerate(zip(cyls, designs)):
        P1, P2 = m[f"P1_{a}"], m[f"P2_{a}"]
        Fa = P1 * d.A1 - P2 * d.A2 - d.Po * d.Ap
        if code[i]:
            e = code[i]["energy"](ca.vertcat(x[i], P1, P2))
            W, Phi1, Phi2 = e[0], e[1], e[2]
        else:
            W, Phi1, Phi2 = hpa._actuator_energy(d, x[i], P1, P2)
        sense.append({"Fa": Fa, "W": W, "Phi1": Phi1, "Phi2": Phi2, "P1": P1, "P2": P2})

    # corrupted state: re-initialise at this measurement, close, bit 64
    state_ok = _state_ok(s_raw, prm, cyls, designs)
    init = _init_state(model, m, prm, x, sense, lin, ok)
    s = {k: ca.if_else(state_ok, s_raw[k], init[k]) for k in s_raw}

    # flywheels: measured, telescoping update of the last interval (THEORY §6.3 item 1)
    tanks, dropped, full = {}, [], []
    for i, a in enumerate(cyls):
        raw = (s[f"E_f_{a}"] - (sense[i]["W"] - s[f"W_prev_{a}"])
               - 0.5 * (sense[i]["Fa"] + s[f"Fa_prev_{a}"]) * (x[i] - s[f"x_prev_{a}"]) + s[f"virtual_pending_{a}"])
        tanks[a] = ca.fmin(raw, prm[f"E_max_{a}"])
        dropped.append(ca.fmax(raw - prm[f"E_max_{a}"], 0.0))
        full.append(raw > prm[f"E_max_{a}"])
    raw = s["E_f_master"] - ca.dot(_vec(s, "tau_prev"), qm - _vec(s, "qm_prev")) + s["virtual_pending_master"]
    tanks["master"] = ca.fmin(raw, prm["E_max_master"])
    dropped_master = ca.fmax(raw - prm["E_max_master"], 0.0)
    full.append(raw > prm["E_max_master"])

    # filters: the person's torques (critically damped), the velocities (first order)
    w = 2 * math.pi * prm["f_cutoff"]
    decay = ca.exp(-w * dt)
    e0 = _vec(s, "f") - tau_h
    slope = _vec(s, "fd") + w * e0
    f = tau_h + (e0 + slope * dt) * decay
    fd = (_vec(s, "fd") - w * slope * dt) * decay
    v_gain = 1 - ca.exp(-dt / prm["v_tau"])
    qd = _vec(s, "qd_f") + v_gain * (qd_raw - _vec(s, "qd_f"))
    qmd = _vec(s, "qmd_f") + v_gain * (qmd_raw - _vec(s, "qmd_f"))

    qv, qvd = _vec(s, "qv"), _vec(s, "qvd")
    Fa_now = ca.vertcat(*[se["Fa"] for se in sense])
    tau_a_d, tau_a_dot, tau_m_d, tau_1, tau_0, qmdd, g_v, tau_ff = stage1(model, q, qd, qm, qmd, qv, qvd, f, fd,
                                                                          Fa_now, r, prm)
    Fad = tau_a_d / r
    Fad_dot = (tau_a_dot - Fad * dr * qd) / r
    tau_lim = prm["tau_max"]
    tau_m_des = ca.fmin(ca.fmax(tau_m_d, -tau_lim), tau_lim)

    # bounds per port against the mid-step virtual exchange predicted with every beta = 1
    hold = ca.exp(-dt / prm["tau_v"])
    alpha = prm["tau_v"] / dt * (1 - hold)
    lag_ratio = prm["tau_v"] / dt
    tau_meas = r * Fa_now
    # the virtual feels the cylinders' torques without the friction feedforward: that part is the
    # cylinders' own (their tanks pay it through the measured update), not an exchange with the virtual
    tau_virt = tau_meas - tau_ff
    F_pred = rho * f + g_v - rho_m * tau_m_des - tau_virt
    qvd_mid = qvd + 0.5 * dt * F_pred / Mv
    u_cmd, betas, limited, saturated, feasible0, st2 = [], [], [], [], [], []
    for i, (a, d) in enumerate(zip(cyls, designs)):
        se = sense[i]
        avail = (tanks[a] - prm[f"E_min_{a}"]) / dt
        args = (x[i], se["P1"], se["P2"], Fad[i], Fad_dot[i], r[i] * qvd[i], prm["lam"], se["Phi1"], se["Phi2"],
                s[f"u_valve_{a}"], alpha, hold, lag_ratio, avail, tau_virt[i] * qvd_mid[i])
        if code[i]:
            o = code[i]["side"](ca.vertcat(*args))
            delta, W_e, u_d, sat, cmd_1, f1, cmd_0, f0 = o[0], o[1], o[2], o[3] != 0, o[6], o[7] != 0, o[8], o[9] != 0
        else:
            delta, W_e, u_d, sat, g1p, g1m = tele_ctl._stage2(d, *args[:9])
            cmd_1, f1, cmd_0, f0 = tele_ctl._bound(d, u_d, args[9], g1p, g1m, *args[10:])
        lim = ca.logic_and(f1, ca.fabs(cmd_1 - u_d) > 1e-15 * d.u_max)
        betas.append(ca.if_else(f1, 1.0, 0.0))
        u_cmd.append(ca.if_else(f1, cmd_1, ca.if_else(f0, cmd_0, 0.0)))
        limited.append(lim)
        saturated.append(sat)
        feasible0.append(f0)
        st2.append({"delta": delta, "W_e": W_e, "u_des": u_d})

    # the electric master: its torque scaled towards zero within its tank's reserve (THEORY §7)
    avail_m = (tanks["master"] - prm["E_min_master"]) / dt
    qmd_mid = qmd + 0.5 * dt * qmdd

    def scaled(rel):
        p = ca.dot(tau_m_des, rel)
        s_max = ca.if_else(p > 0, ca.fmin(1.0, ca.fmax(avail_m, 0.0) / ca.fmax(p, 1e-300)), 1.0)
        return s_max * tau_m_des, ca.logic_or(p <= avail_m, avail_m >= 0)

    cmd_1, f1 = scaled(qmd_mid - qvd_mid)
    cmd_0, f0 = scaled(qmd_mid)
    beta_m = ca.if_else(f1, 1.0, 0.0)
    tau_m = ca.if_else(f1, cmd_1, ca.if_else(f0, cmd_0, ca.DM.zeros(3)))
    betas.append(beta_m)
    limited.append(ca.logic_and(f1, ca.norm_1(cmd_1 - tau_m_d) > 1e-12 * (ca.norm_1(tau_m_d) + 1.0)))
    saturated.append(ca.norm_inf(tau_m_d) > tau_lim)
    feasible0.append(f0)

    # the virtual (trapezoidal) with the actual gates
    beta_c = ca.vertcat(*betas[:JOINTS])
    F_ng = rho * f - rho_m * beta_m * tau_m - beta_c * tau_virt
    F_v = F_ng + beta_c * g_v  # a decoupled joint's virtual does not carry the leg's weight (it would fall up)
    qvd_next = qvd + dt * F_v / Mv
    qv_moved = qv + dt * (qvd + qvd_next) / 2
    dqv = qv_moved - qv
    virtual_work = rho * ca.dot(f, dqv)

    # anti-windup while any port saturates, is limited or decoupled (THEORY §6.3 item 3, §8)
    windup = tele_ctl._any([ca.logic_or(ca.logic_or(sa, li), b < 1) for sa, li, b in zip(saturated, limited, betas)])
    pull = dt / prm["tau_aw"]
    qv_pulled = ca.fmin(ca.fmax(qv_moved + pull * (q - qv_moved), q - prm["aw_gap"]), q + prm["aw_gap"])
    cand = qvd_next + pull * (qd - qvd_next)
    cand = ca.fmin(ca.fmax(cand, qd - prm["aw_speed"]), qd + prm["aw_speed"])
    speed = ca.fabs(qvd_next)
    qvd_w = ca.if_else(windup, ca.fmin(ca.fmax(cand, -speed), speed), qvd_next)

    # the virtual's energy made exact: what the step books is S_v + F_ng . dqv
    allowed = s["S_virtual"] + ca.dot(F_ng, dqv)
    K_w = 0.5 * ca.dot(Mv * qvd_w, qvd_w)
    V_pulled = -lin["leg_energy"](qv_pulled, ca.DM.zeros(3), 0.0)[1]
    V_moved = -lin["leg_energy"](qv_moved, ca.DM.zeros(3), 0.0)[1]
    excess_pulled = K_w + V_pulled - allowed
    reserve_master = rho_m * ca.fmax(tanks["master"] - prm["E_min_master"], 0.0)
    use_pull = ca.logic_and(windup, excess_pulled <= K_w + reserve_master)
    qv_next = ca.if_else(use_pull, qv_pulled, qv_moved)
    excess = ca.if_else(use_pull, excess_pulled, K_w + V_moved - allowed)
    scale = ca.sqrt(ca.fmax(0.0, 1.0 - ca.fmax(excess, 0.0) / ca.fmax(K_w, 1e-300)))
    qvd_final = ca.if_else(excess > 0, scale * qvd_w, qvd_w)
    leftover = ca.fmax(excess - K_w, 0.0)  # the kinetic energy could not pay: the master's tank does
    tank_master = tanks["master"] - leftover / rho_m
    S_next = allowed + ca.fmin(excess, 0.0) + leftover  # = K_final + V_final
    lost = ca.fmax(-excess, 0.0)

    good = ca.logic_and(ok, state_ok)
    u_out = [ca.if_else(good, c, 0.0) for c in u_cmd] + [ca.if_else(good, tau_m[j], 0.0) for j in range(JOINTS)]
    tau_out = ca.vertcat(*u_out[JOINTS:])

    nxt = {f"qv{j + 1}": qv_next[j] for j in range(JOINTS)}
    nxt.update({f"qvd{j + 1}": qvd_final[j] for j in range(JOINTS)})
    for j in range(JOINTS):
        nxt.update({f"f{j + 1}": f[j], f"fd{j + 1}": fd[j], f"qd_f{j + 1}": qd[j], f"qmd_f{j + 1}": qmd[j],
                    f"tau_prev{j + 1}": tau_out[j], f"qm_prev{j + 1}": qm[j]})
    nxt["S_virtual"] = S_next
    for i, a in enumerate(cyls):
        nxt.update({f"E_f_{a}": tanks[a], f"W_prev_{a}": sense[i]["W"], f"Fa_prev_{a}": sense[i]["Fa"],
                    f"x_prev_{a}": x[i], f"virtual_pending_{a}": betas[i] * tau_virt[i] * dqv[i],
                    f"u_valve_{a}": u_out[i] + (s[f"u_valve_{a}"] - u_out[i]) * hold})
    nxt["E_f_master"] = tank_master
    nxt["virtual_pending_master"] = beta_m * ca.dot(tau_m, dqv)
    held = dict(s)  # bad measurement: hold (the telescoping update spans the gap), valves closing, torque off
    for a in cyls:
        held[f"u_valve_{a}"] = s[f"u_valve_{a}"] * hold
    for j in (1, 2, 3):
        held[f"tau_prev{j}"] = 0.0
    out_state = {k: ca.if_else(state_ok, ca.if_else(ok, nxt[k], held[k]), s[k]) for k in s_raw}

    any_ = lambda conds: ca.logic_and(good, tele_ctl._any(conds))  # noqa: E731
    status = (ca.if_else(state_ok, 0, hpa.CORRUPTED_STATE) + ca.if_else(prm["_clamped"], hpa.PARAMETER_CLAMPED, 0)
              + ca.if_else(ok, 0, hpa.BAD_MEASUREMENT)
              + ca.if_else(any_(saturated), hpa.SATURATED, 0) + ca.if_else(any_(limited), hpa.BOUND_LIMITED, 0)
              + ca.if_else(any_([ca.logic_and(b < 1, f0_) for b, f0_ in zip(betas, feasible0)]), hpa.DECOUPLED, 0)
              + ca.if_else(any_([ca.logic_and(b < 1, ca.logic_not(f0_)) for b, f0_ in zip(betas, feasible0)]),
                           hpa.INFEASIBLE, 0)
              + ca.if_else(any_(full), hpa.TANK_FULL, 0))
    # the anti-windup's kinetic energy drop is inside ``excess`` (K_w is after it), so ``lost`` holds it
    discarded = sum(dropped) + rho_m * dropped_master + lost
    diag = {"status": status, "discarded": discarded, "virtual_work": virtual_work, "S_virtual": S_next,
            "E_f_weighted": sum(tanks[a] for a in cyls) + rho_m * tank_master}
    for j in range(JOINTS):
        diag.update({f"qv{j + 1}": qv_next[j], f"qvd{j + 1}": qvd_final[j], f"f{j + 1}": f[j],
                     f"tau_1_{j + 1}": tau_1[j], f"tau_0_{j + 1}": tau_0[j], f"tau_md{j + 1}": tau_m_d[j]})
    for i, a in enumerate(cyls):
        diag.update({f"Fad_{a}": Fad[i], f"Fad_dot_{a}": Fad_dot[i], f"Fa_{a}": sense[i]["Fa"],
                     f"tau_a_{a}": tau_meas[i], f"W_act_{a}": sense[i]["W"], f"W_e_{a}": st2[i]["W_e"],
                     f"E_f_{a}": tanks[a], f"beta_{a}": betas[i], f"u_des_{a}": st2[i]["u_des"],
                     f"delta_{a}": st2[i]["delta"]})
    diag.update({"E_f_master": tank_master, "beta_master": beta_m})
    names = layout(model)
    state_out = ca.vertcat(*[out_state[k] for k in names["state"]])
    diag_out = ca.vertcat(*[diag[k] if k == "status" else ca.if_else(good, diag[k], 0.0) for k in names["diag"]])
    return ca.vertcat(*u_out), state_out, diag_out


def _init_state(model, m, prm, x, sense, lin, ok):
    """controller_init's state at the (safe) measurement ``m``: the virtual at the leg, at rest."""
    cyls = cylinders(model)
    q = _vec(m, "q")
    Mv = _vec(prm, "Mv")
    out = {}
    for j in range(JOINTS):
        out.update({f"qv{j + 1}": q[j], f"qvd{j + 1}": 0.0, f"f{j + 1}": m[f"tau_h{j + 1}"], f"fd{j + 1}": 0.0,
                    f"qd_f{j + 1}": m[f"qd{j + 1}"], f"qmd_f{j + 1}": m[f"qmd{j + 1}"], f"tau_prev{j + 1}": 0.0,
                    f"qm_prev{j + 1}": m[f"qm{j + 1}"] - MASTER_HOME[j]})
    out["S_virtual"] = _virtual_energy(lin, Mv, q, ca.DM.zeros(3))
    for i, a in enumerate(cyls):
        out.update({f"E_f_{a}": prm[f"E_f0_{a}"], f"W_prev_{a}": ca.if_else(ok, sense[i]["W"], hpa.REINIT_MARKER),
                    f"Fa_prev_{a}": sense[i]["Fa"], f"x_prev_{a}": x[i], f"virtual_pending_{a}": 0.0,
                    f"u_valve_{a}": 0.0})
    out["E_f_master"] = prm["E_f0_master"]
    out["virtual_pending_master"] = 0.0
    return out


def _init(model, m_raw, prm):
    cyls = cylinders(model)
    designs = _designs(model)
    lin = _linkage(model)
    trans = transmission.transmission_function(_mounts(model), JOINTS)
    q_raw = _vec(m_raw, "q")
    ok0 = tele_ctl._all([ca.fabs(q_raw[j]) <= LIMITS["q"] for j in range(JOINTS)])
    x_raw = trans(ca.if_else(ok0, q_raw, ca.DM.zeros(JOINTS)))[0]
    ok = _meas_ok(list(zip(designs, cyls)), m_raw, x_raw, None)
    m = _safe(m_raw, ok, cyls)
    x = trans(_vec(m, "q"))[0]
    sense = []
    for i, (a, d) in enumerate(zip(cyls, designs)):
        P1, P2 = m[f"P1_{a}"], m[f"P2_{a}"]
        sense.append({"W": hpa._actuator_energy(d, x[i], P1, P2)[0], "Fa": P1 * d.A1 - P2 * d.A2 - d.Po * d.Ap})
    init = _init_state(model, m, prm, x, sense, lin, ok)
    return ca.vertcat(*[ca.SX(init[k]) if isinstance(init[k], float) else init[k] for k in layout(model)["state"]])


def _unit(name: str) -> str:
    fixed = {"status": "1", "discarded": "J", "virtual_work": "J", "S_virtual": "J", "E_f_weighted": "J",
             "E_f_master": "J", "beta_master": "1", "virtual_pending_master": "J"}
    if name in fixed:
        return fixed[name]
    if name.startswith("u_"):
        return "m^2"
    for k, unit in (("qvd", "rad/s"), ("qv", "rad"), ("qd_f", "rad/s"), ("qmd_f", "rad/s"), ("qmd", "rad/s"),
                    ("qm_prev", "rad"), ("qm", "rad"), ("qd", "rad/s"), ("q", "rad"), ("fd", "N m/s"), ("f", "N m"),
                    ("tau_prev", "N m"), ("tau_h", "N m"), ("tau_m", "N m"), ("tau_1_", "N m"), ("tau_0_", "N m"),
                    ("tau_a_", "N m"), ("Fad_dot_", "N/s"), ("Fad_", "N"), ("Fa_prev_", "N"), ("Fa_", "N"),
                    ("P1_", "Pa"), ("P2_", "Pa"), ("E_f_", "J"), ("W_prev_", "J"), ("W_act_", "J"), ("W_e_", "J"),
                    ("x_prev_", "m"), ("virtual_pending_", "J"), ("u_valve_", "m^2"), ("beta_", "1"),
                    ("u_des_", "m^2"), ("delta_", "m")):
        if name.startswith(k):
            return unit
    return UNITS[_base(name)]


def _component(name: str, cyls) -> str:
    for a in cyls:
        if name.endswith("_" + a):
            return a
    if "master" in name or name.startswith(("qm", "tau_m", "tau_prev", "tau_md")):
        return "master"
    if name.startswith(("qv", "virtual", "S_virtual")):
        return "virtual"
    if name.startswith(("q", "tau_h", "f")):
        return "leg"
    return "controller"


def _port(name, unit, doc, elements, cyls, defaults=()):
    return Port(name, unit, doc, elements=elements, units=tuple(_unit(e) for e in elements),
                components=tuple(_component(e, cyls) for e in elements), defaults=defaults)


def describe(model) -> dict:
    """The controller's part of the manifest's ``system`` block: scenario keys, the co-ordinated
    joints and the energy terms (the master's weighted by ``rho_m``)."""
    cyls = cylinders(model)
    keys = []
    for k in layout(model)["params"]:
        if k == "dt":
            continue
        lo, hi, lo_open, hi_open, doc = SCENARIO_GAINS[_base(k)]
        if k != _base(k):
            doc = f"{doc} ({k[len(_base(k)):].lstrip('_')})"
        keys.append({"key": k, "unit": _unit(k), "doc": doc, "low": lo, "high": hi, "low_open": lo_open,
                     "high_open": hi_open, "target": k})
    storage = [{"diag": "S_virtual", "initial": "S_virtual"}]
    tank = []
    for a in cyls:
        storage.append({"diag": f"W_act_{a}", "initial": f"W_prev_{a}"})
        tank += [{"diag": f"E_f_{a}", "initial": f"E_f_{a}"},
                 {"state": f"virtual_pending_{a}", "initial": f"virtual_pending_{a}"}]
    tank += [{"diag": "E_f_master", "initial": "E_f_master", "weight": "rho_m"},
             {"state": "virtual_pending_master", "initial": "virtual_pending_master", "weight": "rho_m"}]
    return {
        "family": "leg",
        "controller_keys": keys,
        "control_period": "dt",
        "master": {"name": "master", "kind": "electric", "home": list(MASTER_HOME)},
        "joints": [{"name": f"joint{j}", "leg": f"q{j}", "master": f"qm{j}", "virtual": f"qv{j}",
                    "offset": MASTER_HOME[j - 1]} for j in (1, 2, 3)],
        "status_bits": STATUS_BITS,
        "energy": {"storage": storage, "tank": tank, "supply": [{"sum": "virtual_work"}],
                   "dissipated": [{"sum": "discarded"}],
                   "bounds": {"low": f"E_min_{cyls[1]}", "high": f"E_max_{cyls[1]}", "initial": f"E_f0_{cyls[1]}"}},
    }


def functions(model) -> list:
    cyls = cylinders(model)
    names = layout(model)
    defaults = default_gains(model)
    state_port = _port("state", "mixed", "controller state (see elements)", names["state"], cyls)
    meas_port = _port("meas", "mixed", "leg joints [rad, rad/s], chamber pressures [Pa], joint torque sensors [N m], "
                      "master joints [rad, rad/s]", names["meas"], cyls)
    params_port = Port("params", "mixed", "gains and rates; units: " +
                       ", ".join(f"{k} [{_unit(k)}]" for k in names["params"]), elements=names["params"],
                       defaults=tuple(defaults[k] for k in names["params"]),
                       units=tuple(_unit(k) for k in names["params"]),
                       components=tuple("controller" for _ in names["params"]))
    diag_port = _port("diag", "mixed", "diagnostics; status bits " +
                      ", ".join(f"{v}={k}" for k, v in STATUS_BITS.items()), names["diag"], cyls)
    u_port = _port("u", "mixed", "valve commands (signed effective areas) per cylinder, then the master's joint torques",
                   names["u"], cyls)
    signals = [hpa._command_function(leg_plant.cylinder_rig(model, a)) for a in cyls] + [lambda t: t] * JOINTS

    def step(sx):
        s_in = {n: sx["state"][i] for i, n in enumerate(names["state"])}
        m_in = {n: sx["meas"][i] for i, n in enumerate(names["meas"])}
        u, nxt, diag = _step(model, s_in, m_in, _parameters(sx["params"], names["params"]))
        command = ca.vertcat(*[sig(u[i]) for i, sig in enumerate(signals)])
        return {"u": u, "next_state": nxt, "diag": diag, "command": command}

    def init(sx):
        m_in = {n: sx["meas"][i] for i, n in enumerate(names["meas"])}
        return {"state": _init(model, m_in, _parameters(sx["params"], names["params"]))}

    return [
        FunctionSpec(name="controller_init", doc="initial leg controller state from the first measurement",
                     source="[R] THEORY §8; tests/test_leg.py", inputs=[meas_port, params_port], outputs=[state_port],
                     casadi_outputs=init),
        FunctionSpec(
            name="controller_step", doc="one fixed-step update of the passive crawler-leg controller",
            source="[R] THEORY §8, §6.2-6.3, §7; tests/test_leg.py",
            inputs=[state_port, meas_port, params_port],
            outputs=[u_port, Port("next_state", "mixed", "state for the next call", elements=names["state"],
                                  units=state_port.units, components=state_port.components),
                     diag_port,
                     Port("command", "mixed", "valve signals that open u (derive/command.py), the master's torques",
                          elements=tuple("cmd_" + n for n in names["u"]),
                          units=tuple(command.signal_unit(leg_plant.cylinder_rig(model, a)) for a in cyls) + ("N m",) * JOINTS,
                          components=tuple(cyls) + ("master",) * JOINTS)],
            casadi_outputs=step),
    ]
