"""The passive multilateral teleoperator: one master, N pneumatic slaves [THEORY §7, §6.2-6.3; laws R].

The controller family ``teleoperation``: stage 1 is derive/teleoperation.py's explicit O(N) law
(with its derivative along the design model); this module adds, per pneumatic actuator ``i``
(the master when it is pneumatic, and every slave), the amplifier's per-actuator pieces from
derive/hpa.py, unchanged:

- **stage 2** in §6.2's divided form with the *shared* virtual velocity ``xv'`` (§7: the cross
  term is ``E'^T M_E A e = rho e_m (xm' - xv') + sum_j e_j (xs_j' - xv')``, so each actuator's
  force error is driven exactly as the amplifier's)::

      delta_i = x_d,i - x_i,   N_i = k_d,i xv' + Fad_i' - lambda w_d,i,   u_i = sat(N_i / Gam_i(sign N_i))

  which gives ``V' = -E'^T K_D E' - lambda (rho W_e,m + sum_j W_e,j)`` on the design model
  without saturation (tests/test_teleoperator.py::test_lyapunov_identity_on_the_generated_c);
- **one flywheel per active port** with §6.3's measured, telescoping update
  ``E_f,i <- E_f,i - (W_i - W_i,prev) - 1/2 (Fa_i + Fa_i,prev)(x_i - x_i,prev) + beta_i Fa_i (xv_k - xv_k-1)``
  (clipped at ``E_max,i``), and the bound of docs/theory.md "Notes on the spec: the flywheel bound":
  the energy the valve commits for a command (the step plus the lag's tail) against the
  mid-step virtual exchange, first with ``beta_i = 1``, then ``beta_i = 0``, else the valve closes;
- **the virtual inertia** shared by all ports (§7)::

      Mv xv'' = rho eta f - rho beta_m Fam - sum_j beta_j Fas_j     (trapezoidal, so its kinetic energy
                                                                     changes by exactly that force times dxv)

  The master's exchange ``rho beta_m Fam dxv`` is booked in the master's tank, whose storage,
  tank and supply the certificate weights by ``rho`` (§7 "weighted by rho at the master"): the
  tank itself is kept in the master's own units, as the amplifier keeps it;
- **anti-windup** (§6.3 item 3, as the amplifier has it): while any valve saturates, is limited
  by its bound or is decoupled, ``xv`` is pulled towards the master and may lead it by at most
  ``aw_gap`` / ``aw_speed``; ``|xv'|`` never grows (passive);
- **bad measurements** (the amplifier's limits, per actuator) close every valve and set status
  bit 1; a **corrupted state** is re-initialised, every valve closes and bit 64 is set; a
  parameter outside its range is clamped and sets bit 128. The other bits are the amplifier's,
  set when any port has them.

An **electric master** (force command, ``Fam``; THEORY §7, [S-struct Fig. 6.4]) has no air: its
port's exchange is ``p_x,m = Fam (xm' - beta_m xv')`` and its tank is updated with the measured
work of the force held over the last interval, ``E_f,m <- E_f,m - Fam,prev (xm - xm,prev) + beta_m
Fam,prev dxv``. The
bound scales ``Fam,d`` towards zero (``Fam = s Fam,d``, ``s`` in [0, 1], always feasible with
``s = 0``) so that the predicted ``Fam (xm'_mid - beta_m xv'_mid) dt`` stays within the tank's
reserve; the force is also limited to the master's ``force_limit``.

Emitted: ``controller_init(meas, params) -> state`` and ``controller_step(state, meas, params) ->
(u, next_state, diag, command)``; ``u`` holds one valve opening per pneumatic actuator (and the
electric master's force first, when there is one), in the order of :func:`layout`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from . import command, equilibrium, hpa
from . import teleoperation as tele
from .spec import FunctionSpec, Port

TAKES_SYSTEM = True  # derive/catalog.py passes the whole model, not one actuator's rig

SHARED_STATE = ("xv", "xv_dot", "f", "f_dot")
PORT_STATE = ("E_f", "W_prev", "Fa_prev", "x_prev", "virtual_pending", "u_valve", "xdot_f")
ELECTRIC_STATE = ("E_f", "Fa_prev", "x_prev", "virtual_pending", "xdot_f")
PORT_MEAS = ("x", "xdot", "P1", "P2")
ELECTRIC_MEAS = ("x", "xdot")
SHARED_DIAG = ("status", "xv", "xv_dot", "f", "f_dot", "discarded", "virtual_work", "E_f_weighted", "F_scaled")
PORT_DIAG = ("Fad", "Fad_dot", "Fa", "W_act", "W_e", "E_f", "p_x", "beta", "u_des", "delta", "xdot_f")
ELECTRIC_DIAG = ("Fad", "Fad_dot", "Fa", "E_f", "p_x", "beta", "xdot_f")
SHARED_GAINS = ("rho", "eta", "Mv", "KP0", "KD0", "lam", "f_cutoff", "v_tau", "tau_v", "tau_aw", "dt", "aw_gap",
                "aw_speed")
UNITS = {"x": "m", "xdot": "m/s", "P1": "Pa", "P2": "Pa", "Fh": "N", "xv": "m", "xv_dot": "m/s", "f": "N",
         "f_dot": "N/s", "E_f": "J", "W_prev": "J", "Fa_prev": "N", "x_prev": "m", "virtual_pending": "J",
         "u_valve": "m^2", "xdot_f": "m/s", "status": "1", "discarded": "J", "virtual_work": "J",
         "E_f_weighted": "J", "F_scaled": "N", "Fad": "N", "Fad_dot": "N/s", "Fa": "N", "W_act": "J", "W_e": "J",
         "p_x": "W", "beta": "1", "u_des": "m^2", "delta": "m",
         "rho": "1", "eta": "1", "Mv": "kg", "KP": "N/m", "KD": "N s/m", "KP0": "N/m", "KD0": "N s/m",
         "lam": "1/s", "E_min": "J", "E_max": "J", "E_f0": "J", "f_cutoff": "Hz", "v_tau": "s", "tau_v": "s",
         "tau_aw": "s", "dt": "s", "aw_gap": "m", "aw_speed": "m/s"}
# clamps inside the C (a NaN becomes an end): rho divides in stage 1, so it stays above 1e-3
PARAM_RANGES = dict(hpa.PARAM_RANGES, rho=(1e-3, 100.0), eta=(0.0, 100.0), KP=(0.0, 1e7), KD=(0.0, 1e5),
                    KP0=(0.0, 1e7), KD0=(0.0, 1e5))
# what a scenario's [controller] may set (low, high, low_open, high_open, doc); the bound keeps g >= 0 for any
SCENARIO_GAINS = {
    "rho": (0.0, 10.0, True, False, "power scaling at the master (THEORY §7)"),
    "eta": (0.0, 10.0, False, False, "force amplification of the person's force at the virtual port"),
    "Mv": (0.0, 1e3, True, False, "virtual inertia"),
    "KP": (0.0, 1e6, False, False, "master-slave co-ordination stiffness of this slave"),
    "KD": (0.0, 1e4, False, False, "master-slave co-ordination damping of this slave"),
    "KP0": (0.0, 1e6, False, False, "master-virtual co-ordination stiffness"),
    "KD0": (0.0, 1e4, False, False, "master-virtual co-ordination damping"),
    "lam": (0.0, 1e6, False, False, "force-error energy decay rate lambda"),
    "E_min": (0.0, 1e4, False, False, "flywheel lower bound of this port"),
    "E_max": (0.0, 1e4, True, False, "flywheel upper bound of this port"),
    "E_f0": (0.0, 1e4, False, False, "initial flywheel energy of this port"),
    **{k: hpa.SCENARIO_GAINS[k] for k in ("f_cutoff", "v_tau", "tau_v", "tau_aw", "aw_gap", "aw_speed")},
}
MODE = "robust"  # THEORY §7's default design rule (omega_ms = 120 rad/s)
# the user's choices §7 leaves open: unit power scaling, the person's force amplified 3 times (§6's rho)
DEFAULT_RHO, DEFAULT_ETA = 1.0, 3.0
ELECTRIC_LIMITS = {"x": 1.0, "xdot": 10.0}  # m, m/s: beyond these an electric master's measurement is bad

STATUS_BITS = hpa.STATUS_BITS


@dataclass
class Side:
    """One active port: its actuator (or the electric master), load and design model."""

    name: str          # actuator name, or "master" for an electric master
    role: str          # "master" or "slave"
    kind: str          # "pneumatic" or "electric"
    load: str          # the load (port) it moves
    mass: float        # design mass (load, piston and rod; a slave's share of a coupled load)
    design: hpa.Design | None = None
    force_limit: float = 0.0
    tank_scale: float = 1.0
    key: tuple = ()  # equal keys: the same design (:func:`_design_key`)


def sides(model) -> list[Side]:
    """Master first, then the slaves in file order (the order of ``u``, meas, state, diag)."""
    master = model["master"]
    out = []
    shares = shared_masses(model)
    if master["kind"] == "electric":
        out.append(Side("master", "master", "electric", "master", float(master["mass"]),
                        force_limit=float(master["force_limit"])))
    for name in model.actuators:
        rig = model.rig(name)
        role = "master" if master["kind"] == "pneumatic" and master["actuator"] == name else "slave"
        side = Side(name, role, "pneumatic", rig["load"]["name"], float(rig["load"]["mass"]) + shares.get(name, 0.0),
                    hpa.Design(rig), tank_scale=hpa.tank_scale(rig), key=_design_key(rig))
        if role == "master":
            out.insert(0, side)
        else:
            out.append(side)
    return out


def shared_masses(model) -> dict[str, float]:
    """Each slave's share of a load coupled to several slaves (THEORY §7: ``Ms_j`` is the piston plus
    its share of the load): ``mass / (number of actuators coupled to it)``."""
    shares: dict[str, float] = {}
    couplings = model.data.get("couplings", {})
    for c in couplings.values():
        holders = sum(1 for o in couplings.values() if o["load"] == c["load"])
        shares[c["actuator"]] = shares.get(c["actuator"], 0.0) + float(model.loads[c["load"]]["mass"]) / holders
    return shares


def _prefixed(names, side: Side):
    return tuple(f"{n}_{side.name}" for n in names)


def layout(model) -> dict[str, tuple[str, ...]]:
    """Element names of every port of the emitted functions."""
    ss = sides(model)
    slaves = [s for s in ss if s.role == "slave"]
    meas, state, diag, u = [], list(SHARED_STATE), list(SHARED_DIAG), []
    for s in ss:
        meas += _prefixed(PORT_MEAS if s.kind == "pneumatic" else ELECTRIC_MEAS, s)
        if s.role == "master":
            meas.append("Fh")
        state += _prefixed(PORT_STATE if s.kind == "pneumatic" else ELECTRIC_STATE, s)
        diag += _prefixed(PORT_DIAG if s.kind == "pneumatic" else ELECTRIC_DIAG, s)
        u.append(f"u_{s.name}" if s.kind == "pneumatic" else f"F_{s.name}")
    params = list(SHARED_GAINS[:3])
    params += [f"KP_{s.name}" for s in slaves] + [f"KD_{s.name}" for s in slaves]
    params += list(SHARED_GAINS[3:])
    for s in ss:
        params += [f"E_min_{s.name}", f"E_max_{s.name}", f"E_f0_{s.name}"]
    return {"meas": tuple(meas), "state": tuple(state), "diag": tuple(diag), "u": tuple(u), "params": tuple(params)}


def default_gains(model) -> dict[str, float]:
    """THEORY §7's robust defaults for this model's masses, the amplifier's filters and rates, and
    per port the amplifier's tank values scaled to that port's cylinder (an electric master's
    tank is the amplifier's reference tank)."""
    ss = sides(model)
    master, slaves = ss[0], [s for s in ss if s.role == "slave"]
    g = tele.default_gains(master.mass, [s.mass for s in slaves], DEFAULT_RHO, DEFAULT_ETA, MODE, master.kind)
    out = {"rho": g["rho"], "eta": g["eta"], "Mv": g["Mv"]}
    out.update({f"KP_{s.name}": k for s, k in zip(slaves, g["KP"])})
    out.update({f"KD_{s.name}": k for s, k in zip(slaves, g["KD"])})
    out.update({"KP0": g["KP0"], "KD0": g["KD0"], "lam": g["lam"]})
    out.update({k: hpa.DEFAULT_GAINS[k] for k in SHARED_GAINS[6:]})
    for s in ss:
        for k in hpa.TANK_GAINS:
            out[f"{k}_{s.name}"] = hpa.DEFAULT_GAINS[k] * s.tank_scale
    names = layout(model)["params"]
    return {k: out[k] for k in names}


def _base(name: str) -> str:
    for k in ("KP_", "KD_", "E_min_", "E_max_", "E_f0_"):
        if name.startswith(k):
            return k[:-1]
    return name


def _parameters(vec, names):
    return hpa.clamped_parameters(vec, {n: PARAM_RANGES[_base(n)] for n in names})


def _all(conds):
    ok = conds[0]
    for c in conds[1:]:
        ok = ca.logic_and(ok, c)
    return ok


def _any(conds):
    out = conds[0]
    for c in conds[1:]:
        out = ca.logic_or(out, c)
    return out


def _electric_meas_ok(m):
    return _all([ca.fabs(m["x"]) <= ELECTRIC_LIMITS["x"], ca.fabs(m["xdot"]) <= ELECTRIC_LIMITS["xdot"]])


def _measurements(ss, m_raw):
    """Per side the measurement dict (with the person's ``Fh``), whether all are valid, and the safe
    substitutes every branch computes on."""
    per, oks = [], []
    for s in ss:
        m = {k: m_raw[f"{k}_{s.name}"] for k in (PORT_MEAS if s.kind == "pneumatic" else ELECTRIC_MEAS)}
        m["Fh"] = m_raw["Fh"]
        oks.append(hpa._measurement_ok(s.design, m) if s.kind == "pneumatic"
                   else ca.logic_and(_electric_meas_ok(m), ca.fabs(m["Fh"]) <= 1e4))
        per.append(m)
    ok = _all(oks)
    safe = []
    for s, m in zip(ss, per):
        if s.kind == "pneumatic":
            safe.append(hpa._safe_measurements(s.design, m, ok))
        else:
            safe.append({"x": ca.if_else(ok, m["x"], 0.0), "xdot": ca.if_else(ok, m["xdot"], 0.0),
                         "Fh": ca.if_else(ok, m["Fh"], 0.0)})
    return safe, ok


def _state_ok(ss, shared, port_states, prm):
    oks = []
    for s, ps in zip(ss, port_states):
        if s.kind == "pneumatic":
            oks.append(hpa._state_ok(s.design, {**shared, **ps}, {"E_max": prm[f"E_max_{s.name}"]}))
        else:
            E_max = prm[f"E_max_{s.name}"]
            oks.append(_all([ca.fabs(shared["xv"]) <= 2.0, ca.fabs(shared["xv_dot"]) <= 100.0,
                             ca.fabs(shared["f"]) <= 1e5, ca.fabs(shared["f_dot"]) <= 1e9,
                             ca.fabs(ps["x_prev"]) <= 2.0, ca.fabs(ps["xdot_f"]) <= 100.0,
                             ca.fabs(ps["Fa_prev"]) <= 1e7, ca.fabs(ps["virtual_pending"]) <= 1e6,
                             ps["E_f"] >= -1e12, ps["E_f"] <= E_max + 1e-9 * ca.fabs(E_max) + 1e-12]))
    return _all(oks)


# -- the per-actuator pieces, emitted once ------------------------------------------------------
# Each pneumatic actuator's equilibrium root and storage, and its stage 2 with its bound, are CasADi
# functions that are never inlined: the emitted C has one static function of each, called once per
# actuator (derive/emit_c.py), instead of a copy per actuator (8.4 KB of Cortex-M4F text each;
# issue 10's 32 KB for one master and four slaves). Actuators with the same design share them; the
# first design of a model gets them, any other is inlined (a C call names its callee by its sizes).
_SIDE_FUNCTIONS: dict[tuple, dict[str, ca.Function]] = {}  # (design key, inlined) ->


def _design_key(rig) -> tuple:
    """What :class:`hpa.Design` reads besides the load: two actuators with equal keys share code."""
    return (rig.design_process,) + tuple(
        (k, tuple(sorted(rig[k].items()))) for k in ("gas", "ambient", "supply", "cylinder", "valve"))


def _stage2(d: hpa.Design, x, P1, P2, Fad, Fad_dot, xv_dot, lam, Phi1, Phi2):
    """§6.2's divided stage 2 with the shared ``xv'``: ``(delta, W_e, u_des, saturated, g1+, g1-)``
    (derive/hpa.py's, term for term)."""
    T1, T2 = d.temperature(P1), d.temperature(P2)
    y1, y2 = d.L1o + x, d.L2o - x
    a, b = P1 * d.A1, P2 * d.A2
    delta = d.offset(x, P1, P2, d.Po * d.Ap + Fad)
    z1, z2 = delta / y1, -delta / y2
    k_d = a * d.K(z1) / y1 + b * d.K(z2) / y2
    w_d = a * d.g(z1) - b * d.g(z2)
    H1, H2 = d.H(z1), d.H(z2)
    fp1, fp2 = d.path_fluxes(P1, P2, T1, T2, True)
    fm1, fm2 = d.path_fluxes(P1, P2, T1, T2, False)
    gam_plus = fp1 * d.R * T1 * H1 / y1 + fp2 * d.R * T2 * H2 / y2
    gam_minus = fm1 * d.R * T1 * H1 / y1 + fm2 * d.R * T2 * H2 / y2
    N = k_d * xv_dot + Fad_dot - lam * w_d
    Gam = ca.fmax(ca.if_else(N >= 0, gam_plus, gam_minus), hpa.GAM_FLOOR)
    u_raw = N / Gam
    return (delta, delta * w_d, ca.fmin(ca.fmax(u_raw, -d.u_max), d.u_max), ca.fabs(u_raw) > d.u_max,
            fp1 * Phi1 - fp2 * Phi2, fm1 * Phi1 - fm2 * Phi2)


def _bound(d: hpa.Design, u_des, u_valve, g_plus, g_minus, alpha, hold, lag_ratio, avail, virtual):
    """The closest feasible command with ``beta = 1`` (the tank's reserve plus the virtual exchange
    ``virtual``) and with ``beta = 0``: ``(cmd_1, ok_1, cmd_0, ok_0)`` (docs/theory.md, the flywheel bound).

    When ``u_des`` itself is within the bound with ``beta = 1`` (the usual step) the searches are
    skipped, ``cmd_1 = u_des`` and ``(cmd_0, ok_0)`` are ``(u_des, 1)``: they are only read when
    ``ok_1`` is false. Every output is a select on that one condition (one ``if``/``else`` in the C)."""
    def power(cmd):
        return hpa._committed_power(cmd, u_valve, g_plus, g_minus, alpha, hold, lag_ratio)

    kinks = (-alpha * u_valve / (1 - alpha), -hold * u_valve / (1 - hold))
    cmd_1, ok_1 = hpa._closest_feasible(u_des, avail + virtual, power, kinks, d.u_max)
    cmd_0, ok_0 = hpa._closest_feasible(u_des, avail, power, kinks, d.u_max)
    direct = power(u_des) <= avail + virtual
    return (ca.if_else(direct, u_des, cmd_1), ca.if_else(direct, 1.0, ok_1), ca.if_else(direct, u_des, cmd_0),
            ca.if_else(direct, 1.0, ok_0))


def _side_functions(d: hpa.Design, key: tuple) -> dict[str, ca.Function]:
    """``energy: [x, P1, P2] -> [W_act, Phi1, Phi2]`` (hpa._actuator_energy) and ``side: [x, P1, P2,
    Fad, Fad', xv', lambda, Phi1, Phi2, u_v, alpha, hold, tau_v/dt, avail, Fa xv'_mid] -> [``
    :func:`_stage2`, :func:`_bound` ``]`` for one design, cached by ``key``."""
    inline = equilibrium.steps_inlined()  # the benchmark's CasADi comparators inline them
    if (key, inline) in _SIDE_FUNCTIONS:
        return _SIDE_FUNCTIONS[key, inline]
    opts = {} if inline else {"never_inline": True}
    v = ca.SX.sym("v", 3)
    energy = ca.Function("tele_actuator_energy", [v], [ca.vertcat(*hpa._actuator_energy(d, v[0], v[1], v[2]))], opts)
    v = ca.SX.sym("v", 15)
    stage2 = _stage2(d, *(v[k] for k in range(9)))
    bound = _bound(d, stage2[2], v[9], stage2[4], stage2[5], *(v[k] for k in range(10, 15)))
    side = ca.Function("tele_actuator_step", [v], [ca.vertcat(*stage2, *bound)], opts)
    _SIDE_FUNCTIONS[key, inline] = out = {"energy": energy, "side": side}
    return out


def _shared_code(ss) -> dict[str, dict[str, ca.Function] | None]:
    """Per side name, its design's shared functions, or None (electric, or inlined)."""
    first = next((s.key for s in ss if s.kind == "pneumatic"), None)
    return {s.name: _side_functions(s.design, s.key) if s.kind == "pneumatic" and s.key == first else None
            for s in ss}


def _step(model, ss, s_raw, m_raw, prm):
    names = layout(model)
    slaves = [s for s in ss if s.role == "slave"]
    master = ss[0]
    meas, ok = _measurements(ss, m_raw)
    Fh = meas[0]["Fh"]
    dt, rho, eta, Mv = prm["dt"], prm["rho"], prm["eta"], prm["Mv"]

    # per-side measured quantities
    shared_code = _shared_code(ss)
    sense = []
    for s, m in zip(ss, meas):
        if s.kind == "pneumatic":
            d = s.design
            a, b = m["P1"] * d.A1, m["P2"] * d.A2
            Fa = a - b - d.Po * d.Ap
            code = shared_code[s.name]
            if code:
                e = code["energy"](ca.vertcat(m["x"], m["P1"], m["P2"]))
                W, Phi1, Phi2 = e[0], e[1], e[2]
            else:
                W, Phi1, Phi2 = hpa._actuator_energy(d, m["x"], m["P1"], m["P2"])
            sense.append({"Fa": Fa, "W": W, "Phi1": Phi1, "Phi2": Phi2, "a": a, "b": b})
        else:
            sense.append({})

    # corrupted state: re-initialise (as controller_init at this measurement), close, bit 64
    shared_raw = {k: s_raw[k] for k in SHARED_STATE}
    ports_raw = [{k: s_raw[f"{k}_{s.name}"] for k in (PORT_STATE if s.kind == "pneumatic" else ELECTRIC_STATE)}
                 for s in ss]
    state_ok = _state_ok(ss, shared_raw, ports_raw, prm)
    reinit_shared = {"xv": meas[0]["x"], "xv_dot": meas[0]["xdot"], "f": Fh, "f_dot": 0.0}
    shared = {k: ca.if_else(state_ok, shared_raw[k], reinit_shared[k]) for k in SHARED_STATE}
    ports = []
    for s, m, se, pr in zip(ss, meas, sense, ports_raw):
        E_max = prm[f"E_max_{s.name}"]
        tank_ok = ca.logic_and(pr["E_f"] >= -1e12, pr["E_f"] <= E_max)
        re = {"E_f": ca.if_else(tank_ok, pr["E_f"], 0.0), "x_prev": m["x"], "virtual_pending": 0.0,
              "xdot_f": m["xdot"]}
        if s.kind == "pneumatic":
            re.update(W_prev=ca.if_else(ok, se["W"], hpa.REINIT_MARKER), Fa_prev=se["Fa"], u_valve=0.0)
        else:
            re.update(Fa_prev=0.0)
        ports.append({k: ca.if_else(state_ok, pr[k], re[k]) for k in pr})

    # flywheels: measured, telescoping update of the last interval (THEORY §6.3 item 1), per port
    tanks, dropped_tank, tank_full = [], [], []
    for s, m, se, ps in zip(ss, meas, sense, ports):
        E_max = prm[f"E_max_{s.name}"]
        if s.kind == "pneumatic":
            raw = (ps["E_f"] - (se["W"] - ps["W_prev"]) - 0.5 * (se["Fa"] + ps["Fa_prev"]) * (m["x"] - ps["x_prev"])
                   + ps["virtual_pending"])
        else:  # the force held over the last interval did this work on the master
            raw = ps["E_f"] - ps["Fa_prev"] * (m["x"] - ps["x_prev"]) + ps["virtual_pending"]
        tanks.append(ca.fmin(raw, E_max))
        dropped_tank.append(ca.fmax(raw - E_max, 0.0))
        tank_full.append(raw > E_max)

    # filters: the person's force (critically damped, exact for Fh held) and each velocity
    w = 2 * math.pi * prm["f_cutoff"]
    decay = ca.exp(-w * dt)
    e0 = shared["f"] - Fh
    slope = shared["f_dot"] + w * e0
    f = Fh + (e0 + slope * dt) * decay
    f_dot = (shared["f_dot"] - w * slope * dt) * decay
    v_gain = 1 - ca.exp(-dt / prm["v_tau"])
    xdot_f = [ps["xdot_f"] + v_gain * (m["xdot"] - ps["xdot_f"]) for ps, m in zip(ports, meas)]

    # stage 1 (THEORY §7, explicit O(N)) with its derivative along the design model
    xv, xv_dot = shared["xv"], shared["xv_dot"]
    xm, vm = meas[0]["x"], xdot_f[0]
    E = [xm - meas[1 + j]["x"] for j in range(len(slaves))] + [xm - xv]
    E_dot = [vm - xdot_f[1 + j] for j in range(len(slaves))] + [vm - xv_dot]
    gains = ca.vertcat(rho, eta, Mv, *[prm[f"KP_{s.name}"] for s in slaves], *[prm[f"KD_{s.name}"] for s in slaves],
                       prm["KP0"], prm["KD0"])
    Fa_meas = [se.get("Fa", 0.0) for se in sense]
    Fad, Fad_dot = tele.stage1(E, E_dot, f, f_dot, Fa_meas, master.mass, [s.mass for s in slaves], gains, master.kind)
    Fad = [Fad[i] for i in range(len(ss))]
    Fad_dot = [Fad_dot[i] for i in range(len(ss))]

    # stage 2 per pneumatic actuator (THEORY §6.2 divided form, shared xv') and its bound, per port,
    # against the mid-step virtual exchange predicted with every beta = 1; the electric force
    hold = ca.exp(-dt / prm["tau_v"])
    alpha = prm["tau_v"] / dt * (1 - hold)
    lag_ratio = prm["tau_v"] / dt
    weights = [rho if s.role == "master" else 1.0 for s in ss]

    def _virtual_force(forces, betas):
        return rho * eta * f - sum(w_ * b_ * F for w_, b_, F in zip(weights, betas, forces))

    Fa_now = [se["Fa"] if s.kind == "pneumatic" else None for s, se in zip(ss, sense)]
    # an electric master's force is its command; its prediction uses the desired (limited) force
    electric_des = {i: ca.fmin(ca.fmax(Fad[i], -s.force_limit), s.force_limit)
                    for i, s in enumerate(ss) if s.kind == "electric"}
    Fa_pred = [Fa_now[i] if ss[i].kind == "pneumatic" else electric_des[i] for i in range(len(ss))]
    xv_dot_mid = xv_dot + 0.5 * dt * _virtual_force(Fa_pred, [1.0] * len(ss)) / Mv
    u_des, saturated, st2 = [], [], []
    u_cmd, betas, limited, feasible0 = [], [], [], []
    for s, m, se, ps, i in zip(ss, meas, sense, ports, range(len(ss))):
        avail = (tanks[i] - prm[f"E_min_{s.name}"]) / dt
        if s.kind == "pneumatic":
            d = s.design
            x, P1, P2 = m["x"], m["P1"], m["P2"]
            u_valve = ps["u_valve"]
            code = shared_code[s.name]
            if code:
                o = code["side"](ca.vertcat(x, P1, P2, Fad[i], Fad_dot[i], xv_dot, prm["lam"], se["Phi1"], se["Phi2"],
                                            u_valve, alpha, hold, lag_ratio, avail, Fa_now[i] * xv_dot_mid))
                delta, W_e, u_d, sat, g1_plus, g1_minus = (o[k] for k in range(6))
                sat = sat != 0
                cmd_1, f1, cmd_0, f0 = o[6], o[7] != 0, o[8], o[9] != 0
            else:
                delta, W_e, u_d, sat, g1_plus, g1_minus = _stage2(d, x, P1, P2, Fad[i], Fad_dot[i], xv_dot,
                                                                   prm["lam"], se["Phi1"], se["Phi2"])
                cmd_1, f1, cmd_0, f0 = _bound(d, u_d, u_valve, g1_plus, g1_minus, alpha, hold, lag_ratio, avail,
                                              Fa_now[i] * xv_dot_mid)
            u_des.append(u_d)
            saturated.append(sat)
            st2.append({"W_e": W_e, "delta": delta, "g1_plus": g1_plus, "g1_minus": g1_minus})
            lim = ca.logic_and(f1, ca.fabs(cmd_1 - u_d) > 1e-15 * d.u_max)
        else:
            limit = s.force_limit
            u_des.append(electric_des[i])
            saturated.append(ca.fabs(Fad[i]) > limit)
            st2.append({})
            # predicted master velocity at mid-step, from the design model with the desired force
            vm_mid = xdot_f[i] + 0.5 * dt * (u_des[i] + f) / s.mass
            F_d = u_des[i]

            def scaled(rel_speed, F_d=F_d, avail=avail):
                p = F_d * rel_speed  # power at full force; the scaled force draws s p
                s_max = ca.if_else(p > 0, ca.fmin(1.0, ca.fmax(avail, 0.0) / ca.fmax(p, 1e-300)), 1.0)
                return s_max * F_d, ca.logic_or(p <= avail, avail >= 0)

            cmd_1, f1 = scaled(vm_mid - xv_dot_mid)
            cmd_0, f0 = scaled(vm_mid)
            lim = ca.logic_and(f1, ca.fabs(cmd_1 - F_d) > 1e-12 * (ca.fabs(F_d) + 1.0))
        beta = ca.if_else(f1, 1.0, 0.0)
        u_cmd.append(ca.if_else(f1, cmd_1, ca.if_else(f0, cmd_0, 0.0)))
        betas.append(beta)
        limited.append(lim)
        feasible0.append(f0)

    # virtual inertia (trapezoidal) with the actual gates
    Fa_used = [Fa_now[i] if ss[i].kind == "pneumatic" else u_cmd[i] for i in range(len(ss))]
    xv_dot_next = xv_dot + dt * _virtual_force(Fa_used, betas) / Mv
    xv_moved = xv + dt * (xv_dot + xv_dot_next) / 2
    dxv = xv_moved - xv
    virtual_work = rho * eta * f * dxv

    # anti-windup while any valve saturates, is limited or decoupled (THEORY §6.3 item 3)
    windup = _any([ca.logic_or(ca.logic_or(sat, lim), b < 1) for sat, lim, b in zip(saturated, limited, betas)])
    pull = dt / prm["tau_aw"]
    xv_pulled = xv_moved + pull * (xm - xv_moved)
    xv_next = ca.if_else(windup, ca.fmin(ca.fmax(xv_pulled, xm - prm["aw_gap"]), xm + prm["aw_gap"]), xv_moved)
    candidate = xv_dot_next + pull * (vm - xv_dot_next)
    candidate = ca.fmin(ca.fmax(candidate, vm - prm["aw_speed"]), vm + prm["aw_speed"])
    speed = ca.fabs(xv_dot_next)
    candidate = ca.fmin(ca.fmax(candidate, -speed), speed)
    xv_dot_final = ca.if_else(windup, candidate, xv_dot_next)
    dropped_windup = 0.5 * Mv * (xv_dot_next ** 2 - xv_dot_final ** 2)

    good = ca.logic_and(ok, state_ok)
    u_out = [ca.if_else(good, c, 0.0) for c in u_cmd]

    # next state: normal step; with a bad measurement the state holds (valves closing); corrupted: reinit
    nxt_shared = {"xv": xv_next, "xv_dot": xv_dot_final, "f": f, "f_dot": f_dot}
    out_state = {}
    for k in SHARED_STATE:
        out_state[k] = ca.if_else(state_ok, ca.if_else(ok, nxt_shared[k], shared[k]), reinit_shared[k])
    for s, m, se, ps, pr, i in zip(ss, meas, sense, ports, ports_raw, range(len(ss))):
        nxt = {"E_f": tanks[i], "x_prev": m["x"], "virtual_pending": betas[i] * Fa_used[i] * dxv,
               "xdot_f": xdot_f[i]}
        if s.kind == "pneumatic":
            nxt.update(W_prev=se["W"], Fa_prev=se["Fa"], u_valve=u_out[i] + (ps["u_valve"] - u_out[i]) * hold)
        else:
            nxt.update(Fa_prev=u_out[i])
        held = dict(ps)
        if s.kind == "pneumatic":
            held["u_valve"] = ps["u_valve"] * hold
        else:
            held["Fa_prev"] = 0.0  # the force is off while the measurement is bad
        for k in ps:
            out_state[f"{k}_{s.name}"] = ca.if_else(state_ok, ca.if_else(ok, nxt[k], held[k]), ps[k])

    meas_ok = ok
    any_ = lambda conds: ca.logic_and(good, _any(conds))  # noqa: E731
    status = (ca.if_else(state_ok, 0, hpa.CORRUPTED_STATE) + ca.if_else(prm["_clamped"], hpa.PARAMETER_CLAMPED, 0)
              + ca.if_else(meas_ok, 0, hpa.BAD_MEASUREMENT)
              + ca.if_else(any_(saturated), hpa.SATURATED, 0) + ca.if_else(any_(limited), hpa.BOUND_LIMITED, 0)
              + ca.if_else(any_([ca.logic_and(b < 1, f0) for b, f0 in zip(betas, feasible0)]), hpa.DECOUPLED, 0)
              + ca.if_else(any_([ca.logic_and(b < 1, ca.logic_not(f0)) for b, f0 in zip(betas, feasible0)]),
                           hpa.INFEASIBLE, 0)
              + ca.if_else(any_(tank_full), hpa.TANK_FULL, 0))
    discarded = sum(w_ * dr for w_, dr in zip(weights, dropped_tank)) + dropped_windup
    diag = {"status": status, "xv": xv_next, "xv_dot": xv_dot_final, "f": f, "f_dot": f_dot,
            "discarded": discarded, "virtual_work": virtual_work,
            "E_f_weighted": sum(w_ * t for w_, t in zip(weights, tanks)),
            "F_scaled": sum(w_ * F for w_, F in zip(weights, Fa_used))}
    for s, se, c2, i in zip(ss, sense, st2, range(len(ss))):
        mean = (1 - alpha) * u_out[i] + alpha * ports[i].get("u_valve", 0.0)
        pd = {"Fad": Fad[i], "Fad_dot": Fad_dot[i], "Fa": Fa_used[i], "E_f": tanks[i], "beta": betas[i],
              "xdot_f": xdot_f[i]}
        if s.kind == "pneumatic":
            pd.update(W_act=se["W"], W_e=c2["W_e"], u_des=u_des[i], delta=c2["delta"],
                      p_x=ca.if_else(mean >= 0, c2["g1_plus"], c2["g1_minus"]) * mean - betas[i] * Fa_now[i] * xv_dot_mid)
        else:
            vm_mid = xdot_f[i] + 0.5 * dt * (u_out[i] + f) / s.mass
            pd.update(p_x=u_out[i] * (vm_mid - betas[i] * xv_dot_mid))
        for k, v in pd.items():
            diag[f"{k}_{s.name}"] = v
    state_out = ca.vertcat(*[out_state[k] for k in names["state"]])
    diag_out = ca.vertcat(*[diag[k] if k == "status" else ca.if_else(good, diag[k], 0.0) for k in names["diag"]])
    return ca.vertcat(*u_out), state_out, diag_out


def _init(model, ss, m_raw, prm):
    names = layout(model)
    meas, ok = _measurements(ss, m_raw)
    init = {"xv": meas[0]["x"], "xv_dot": meas[0]["xdot"], "f": meas[0]["Fh"], "f_dot": 0.0}
    for s, m in zip(ss, meas):
        p = {"E_f": prm[f"E_f0_{s.name}"], "x_prev": m["x"], "virtual_pending": 0.0, "xdot_f": m["xdot"]}
        if s.kind == "pneumatic":
            d = s.design
            code = _shared_code(ss)[s.name]
            W = (code["energy"](ca.vertcat(m["x"], m["P1"], m["P2"]))[0] if code
                 else hpa._actuator_energy(d, m["x"], m["P1"], m["P2"])[0])
            p.update(W_prev=W, Fa_prev=m["P1"] * d.A1 - m["P2"] * d.A2 - d.Po * d.Ap, u_valve=0.0)
        else:
            p.update(Fa_prev=0.0)
        init.update({f"{k}_{s.name}": v for k, v in p.items()})
    return ca.vertcat(*[ca.SX(init[k]) if isinstance(init[k], float) else init[k] for k in names["state"]])


def _unit(name: str) -> str:
    if name.startswith("u_"):
        return "m^2"
    if name.startswith("F_"):
        return "N"
    for k in sorted(UNITS, key=len, reverse=True):
        if name == k or name.startswith(k + "_"):
            return UNITS[k]
    return UNITS[_base(name)]


def _component(name: str, ss) -> str:
    for s in ss:
        if name.endswith("_" + s.name):
            return s.name
    return "virtual" if name.startswith(("xv", "virtual")) else ("port" if name in ("Fh", "f", "f_dot") else
                                                                 "controller")


def _port(name, unit, doc, elements, ss, defaults=()):
    return Port(name, unit, doc, elements=elements, units=tuple(_unit(e) for e in elements),
                components=tuple(_component(e, ss) for e in elements), defaults=defaults)


def describe(model) -> dict:
    """The controller's part of the manifest's ``system`` block: scenario keys, the co-ordinated
    pairs (master-virtual; master-slave per slave), force scaling and the weighted energy terms
    (THEORY §7 "Passivity": storage, supply and tanks weighted by ``rho`` at the master)."""
    ss = sides(model)
    slaves = [s for s in ss if s.role == "slave"]
    master = ss[0]
    params = layout(model)["params"]
    keys = []
    for k in params:
        if k == "dt":  # always 1/run.control_rate
            continue
        lo, hi, lo_open, hi_open, doc = SCENARIO_GAINS[_base(k)]
        if k != _base(k):
            doc = f"{doc} ({k[len(_base(k)) + 1:]})"
        keys.append({"key": k, "unit": _unit(k), "doc": doc, "low": lo, "high": hi, "low_open": lo_open,
                     "high_open": hi_open, "target": k})

    def weight(s):
        return "rho" if s.role == "master" else None

    storage = [{"kinetic": "xv_dot", "mass": "Mv"}]
    tank = []
    for s in ss:
        if s.kind == "pneumatic":
            storage.append({"diag": f"W_act_{s.name}", "initial": f"W_prev_{s.name}", "weight": weight(s)})
        tank.append({"diag": f"E_f_{s.name}", "initial": f"E_f_{s.name}", "weight": weight(s)})
        tank.append({"state": f"virtual_pending_{s.name}", "initial": f"virtual_pending_{s.name}",
                     "weight": weight(s)})
    return {
        "family": "teleoperation",
        "controller_keys": keys,
        "control_period": "dt",
        "master": {"name": master.name, "kind": master.kind, "port": master.load},
        "slaves": [s.name for s in slaves],
        "coordination": [{"name": "virtual", "position": [f"x_{master.name}", "xv"],
                          "velocity": [f"xdot_{master.name}", "xv_dot"]}]
        + [{"name": s.name, "position": [f"x_{master.name}", f"x_{s.name}"],
            "velocity": [f"xdot_{master.name}", f"xdot_{s.name}"]} for s in slaves],
        "master_slave": [{"name": s.name, "master": f"x_{master.name}", "slave": f"x_{s.name}"} for s in slaves],
        # THEORY §7: rho Fam + sum Fas = rho eta Fh - Mv xv'' + rho eta (f - Fh), against the true Fh
        "force_scaling": [{"name": "virtual", "actual": "diag_F_scaled", "reference": "Fh_true",
                           "gain": ["rho", "eta"]}],
        "status_bits": STATUS_BITS,
        "energy": {
            "storage": storage,
            "tank": tank,
            "supply": [{"sum": "virtual_work"}],
            "dissipated": [{"sum": "discarded"}],
            "bounds": {"low": f"E_min_{master.name}", "high": f"E_max_{master.name}",
                       "initial": f"E_f0_{master.name}"},
        },
    }


def functions(model) -> list:
    ss = sides(model)
    names = layout(model)
    defaults = default_gains(model)
    state_port = _port("state", "mixed", "controller state (see elements)", names["state"], ss)
    meas_port = _port("meas", "mixed", "sensed positions [m], velocities [m/s], pressures [Pa] per actuator, "
                      "the person's force Fh [N]", names["meas"], ss)
    params_port = Port("params", "mixed", "gains and rates; units: " +
                       ", ".join(f"{k} [{_unit(k)}]" for k in names["params"]), elements=names["params"],
                       defaults=tuple(defaults[k] for k in names["params"]),
                       units=tuple(_unit(k) for k in names["params"]),
                       components=tuple("controller" for _ in names["params"]))
    diag_port = _port("diag", "mixed", "diagnostics; status bits " +
                      ", ".join(f"{v}={k}" for k, v in STATUS_BITS.items()), names["diag"], ss)
    u_port = _port("u", "mixed", "valve commands (signed effective areas) per pneumatic actuator"
                   + ("; the electric master's force first" if ss[0].kind == "electric" else ""), names["u"], ss)
    signals = []
    for s in ss:
        if s.kind == "pneumatic":
            signals.append(hpa._command_function(model.rig(s.name)))
        else:
            signals.append(lambda F: F)

    def step(sx):
        s_in = {n: sx["state"][i] for i, n in enumerate(names["state"])}
        m_in = {n: sx["meas"][i] for i, n in enumerate(names["meas"])}
        u, nxt, diag = _step(model, ss, s_in, m_in, _parameters(sx["params"], names["params"]))
        command = ca.vertcat(*[sig(u[i]) for i, sig in enumerate(signals)])
        return {"u": u, "next_state": nxt, "diag": diag, "command": command}

    def init(sx):
        m_in = {n: sx["meas"][i] for i, n in enumerate(names["meas"])}
        return {"state": _init(model, ss, m_in, _parameters(sx["params"], names["params"]))}

    return [
        FunctionSpec(
            name="controller_init", doc="initial teleoperator state from the first measurement",
            source="[R] THEORY §7; tests/test_teleoperator.py",
            inputs=[meas_port, params_port], outputs=[state_port], casadi_outputs=init),
        FunctionSpec(
            name="controller_step",
            doc=f"one fixed-step update of the passive teleoperator, {len(ss) - 1} slave(s)",
            source="[R] THEORY §7, §6.2-6.3; tests/test_teleoperator.py",
            inputs=[state_port, meas_port, params_port],
            outputs=[u_port, Port("next_state", "mixed", "state for the next call", elements=names["state"],
                                  units=state_port.units, components=state_port.components),
                     diag_port,
                     Port("command", "mixed", "valve signals that open u (derive/command.py), the electric "
                          "master's force as it is", elements=tuple("cmd_" + n for n in names["u"]),
                          units=tuple(command.signal_unit(model.rig(s.name)) if s.kind == "pneumatic" else "N"
                                      for s in ss), components=tuple(s.name for s in ss))],
            casadi_outputs=step),
    ]
