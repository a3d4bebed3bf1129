"""Truth plant of the single-DOF amplifier rig: what the controllers are tested against [THEORY §3.3; R].

Never a controller's design model: real upstream temperatures, wall heat transfer, friction, end
stops, valve lag, a person and a wall. The model file gives the rig (geometry, load mass, supply,
ambient, valve size); everything an experiment varies is a runtime parameter.

Per chamber ``i`` the states are ``m_i, T_i`` with [R, standard control-volume model]::

    dm_i/dt         = sum_b mdot_ib                                (b: the valve branches of chamber i)
    d(m_i Cv T_i)/dt = sum_b Cp T_up,ib mdot_ib - P_i dV_i/dt + h A_w,i (To - T_i)
    =>  dT_i/dt     = (sum_b Cp T_up,ib mdot_ib - P_i dV_i/dt + Q_i - Cv T_i dm_i/dt) / (m_i Cv)

``mdot_ib`` is signed (into the chamber) and ``T_up`` is the temperature of the gas that flows:
the supply's ``Ts`` or the ambient ``To`` when it flows in, the chamber's ``T_i`` when it flows
out. Flows through the 5/3 valve [S 3.83-3.84] use ``valve.mass_flux`` with the real upstream
pressure and temperature; the supply pressure is ``Ps + dPs``. The true valve differs from the
controller's as a real one does (:func:`valve_edges`, :func:`valve_flux`, all off by default): an
effective-area error, an asymmetric and nonlinear opening-to-area map, an overlap (dead band) or
underlap, the ISO 6358 flow law with its own critical ratio ``b`` and subsonic index ``m``, and
leakage from chamber to chamber and from each chamber to ambient. Wall area
``A_w1 = 2 A1 + pi bore (L1o + x)``, ``A_w2 = 2 A2 + pi (bore + rod) (L2o - x)``.

Mechanics::

    (M + dM) x'' = Fa + Fh + Fe - b x' - Fc tanh(x'/v_s) + F_stop + (M + dM) g_x
    Fa     = P1 A1 - P2 A2 - Po Ap                                       [S 3.1, 3.85]
    Fh     = k_h (x_h - x) - b_h x'                                      person, towards the intent x_h
    Fe     = -max(0, k_w (x - x_w) + b_w x') if x > x_w else 0,  + F_ext  wall above x_w (blocks +x)
    F_stop = max(0, -k_s x - b_s x') if x < 0;  -max(0, k_s (x - L) + b_s x') if x > L;  else 0

``g_x`` is gravity's acceleration along +x: 0 on a horizontal axis, ``-g`` on a vertical one
(+x up; the model file's ``loads.<name>.axis``). The output ``E_mech = 1/2 (M+dM) x'^2 - (M+dM) g_x x``
is the load's mechanical storage (kinetic plus gravity's potential, zero at x = 0).

Both the wall and the stops are spring-dampers that only push. The valve opening follows the
saturated command with a first-order lag, ``u_v' = (sat(u_cmd) - u_v)/tau_v``; a lag shorter than
one sub-step is treated as none (the flows use ``sat(u_cmd)``), because RK4 cannot resolve it.

Sensors: the pressure and force sensors are first-order low-passes of bandwidth ``f`` (Hz),
``s' = 2 pi f (y - s)`` for ``y = P1, P2, Fh``; the outputs ``P1, P2, Fh`` (which the runtime's
measurements read) are the sensor states, ``P1_true, P2_true, Fh_true`` the truth. ``f = 0`` (the
default) or a time constant ``1/(2 pi f)`` below one sub-step is an ideal sensor (output = truth).

Energy accumulators, integrated by the same RK4 so the bookkeeping is exact to integration error::

    W_h = int Fh x',  W_env = int Fe x',  W_stop = int F_stop x',  D_fric = int (b x'^2 + Fc tanh(x'/v_s) x'),
    Q_wall = int sum_i h A_w,i (To - T_i),   H_in = int sum_ib Cp T_up,ib mdot_ib

With them the first law reads (tests/test_plant.py::test_first_law_rate_identity, exact, and
test_first_law_holds_over_a_run, integrated)::

    d/dt (E_mech + sum_i m_i Cv T_i) = H_in' + Q_wall' + W_h' + W_env' + W_stop' - D_fric' - Po Ap x'

``plant_step`` integrates one call of duration ``dt`` with ``N_SUBSTEPS`` fixed RK4 sub-steps of
``dt/N_SUBSTEPS`` (a build constant; ``dt = 0`` returns the outputs of the given state).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import sympy as sp

from .actuator import Cylinder
from .gas import Gas
from .valve import (ISO_LARGEST_CRITICAL_RATIO, ISO_SUBSONIC_INDEX, PLANT_FIT_RATIO, datasheet, iso6358_mass_flux,
                    mass_flux)

N_SUBSTEPS = 20  # RK4 sub-steps per plant_step call: 50 us at a 1 kHz control rate

STATE = ("x", "xdot", "m1", "T1", "m2", "T2", "u_valve",
         "W_h", "W_env", "W_stop", "D_fric", "Q_wall", "H_in", "P1_sensor", "P2_sensor", "Fh_sensor")
STATE_UNITS = ("m", "m/s", "kg", "K", "kg", "K", "m^2", "J", "J", "J", "J", "J", "J", "Pa", "Pa", "N")
SENSORS = {"P1_sensor": "P1_true", "P2_sensor": "P2_true", "Fh_sensor": "Fh_true"}  # state -> what it senses
ENV = ("x_h", "F_ext")
OUTPUTS = ("x", "xdot", "P1", "P2", "Fh", "Fe", "Fa", "T1", "T2", "E_mech", "P1_true", "P2_true", "Fh_true")
OUTPUT_UNITS = ("m", "m/s", "Pa", "Pa", "N", "N", "N", "K", "K", "J", "Pa", "Pa", "N")
LAP_RANGE = (-0.5, 0.9)  # the overlap fraction is clamped into this inside (1 - lap divides)

MASS_FLOOR = 1e-12  # kg: keeps P = m R T/V and dT/dt finite for any state (physically never reached)
TEMPERATURE_FLOOR = 1.0  # K: same, for T in P and in the flow law
LENGTH_FLOOR = 1e-6  # m: chamber length floor, far beyond the stops (keeps V > 0)
RATE_FLOOR = 1e-9  # s and m/s: floors of the valve lag and of the Coulomb smoothing velocity


@dataclass(frozen=True)
class PlantParameter:
    name: str
    unit: str
    doc: str
    default: float


def parameters(model) -> tuple[PlantParameter, ...]:
    """Runtime parameters of ``plant_step`` with their defaults (the valve lag default is the model's;
    for a datasheet valve, ``b_valve`` and ``m_valve`` are the datasheet's)."""
    lag = float(model["valve"]["lag"])
    sheet = datasheet(model["valve"], float(model["gas"]["R"]), float(model["gas"]["gamma"]))
    b_default, m_default = (sheet.b, sheet.m) if sheet else (-1.0, ISO_SUBSONIC_INDEX)
    return (
        PlantParameter("dt", "s", "duration of one call (N_SUBSTEPS RK4 sub-steps of dt/N_SUBSTEPS)", 1e-3),
        PlantParameter("b_visc", "N s/m", "viscous friction coefficient b", 2.0),
        PlantParameter("F_coulomb", "N", "Coulomb friction level Fc", 4.0),
        PlantParameter("v_coulomb", "m/s", "smoothing velocity v_s of Fc tanh(x'/v_s)", 1e-3),
        PlantParameter("h_wall", "W/(m^2 K)", "wall heat-transfer coefficient h", 20.0),
        PlantParameter("k_stop", "N/m", "end-stop stiffness", 1e6),
        PlantParameter("b_stop", "N s/m", "end-stop damping", 2e3),
        PlantParameter("tau_valve", "s", "valve spool time constant", lag),
        PlantParameter("dM", "kg", "load-mass mismatch added to the model's load.mass", 0.0),
        PlantParameter("dPs", "Pa", "supply pressure offset added to the model's supply.Ps", 0.0),
        PlantParameter("r_lam", "1", "pressure ratio above which the true valve flow is linear", 0.999),
        PlantParameter("k_h", "N/m", "person's stiffness towards the intent x_h", 300.0),
        PlantParameter("b_h", "N s/m", "person's damping", 20.0),
        PlantParameter("x_wall", "m", "wall position: blocks motion towards +x beyond it", 1.0),
        PlantParameter("k_wall", "N/m", "wall stiffness", 0.0),
        PlantParameter("b_wall", "N s/m", "wall damping", 0.0),
        PlantParameter("dA_valve", "1", "relative error of the true valve's effective area: (1 + dA) times", 0.0),
        PlantParameter("asym_valve", "1", "asymmetry: area (1 + a) times on the u > 0 edges, (1 - a) on u < 0", 0.0),
        PlantParameter("curv_valve", "1", "nonlinearity c of an edge's area z (1 + c (z/u_max - 1))", 0.0),
        PlantParameter("lap_valve", "1", "overlap (> 0, dead band |u| < lap u_max) or underlap (< 0), of u_max",
                       0.0),
        PlantParameter("b_valve", "1", "ISO 6358 critical pressure ratio b of the true valve; < 0: the "
                       "controller's isentropic law", b_default),
        PlantParameter("m_valve", "1", "ISO 6358 subsonic index m (with b_valve >= 0)", m_default),
        PlantParameter("A_leak_12", "m^2", "leakage orifice between the chambers (piston seal)", 0.0),
        PlantParameter("A_leak_1", "m^2", "leakage orifice from chamber 1 to ambient", 0.0),
        PlantParameter("A_leak_2", "m^2", "leakage orifice from chamber 2 to ambient (rod seal)", 0.0),
        PlantParameter("f_pressure", "Hz", "pressure sensors' bandwidth (first order; 0: ideal)", 0.0),
        PlantParameter("f_force", "Hz", "force sensor's bandwidth (first order; 0: ideal)", 0.0),
    )


@dataclass(frozen=True)
class Rig:
    """The model file's rig in SI floats (the plant is built numerically, in CasADi)."""

    R: float
    Cv: float
    Cp: float
    Po: float
    To: float
    A1: float
    A2: float
    L1o: float
    L2o: float
    stroke: float
    bore: float
    rod: float
    M: float
    g_x: float  # gravity's acceleration along +x (m/s^2)
    Ps: float
    Ts: float
    u_max: float
    area_scale: float = 1.0  # the true valve's full area over u_max: S/u_max for a datasheet valve

    @property
    def Ap(self) -> float:
        return self.A1 - self.A2

    @classmethod
    def from_model(cls, model) -> "Rig":
        gas, cyl = Gas.from_model(model), Cylinder.from_model(model)
        c = model["cylinder"]
        u_max = float(model["valve"]["u_max"])
        sheet = datasheet(model["valve"], float(model["gas"]["R"]), float(model["gas"]["gamma"]))
        return cls(float(gas.R), float(gas.Cv), float(gas.Cp), float(gas.Po), float(gas.To),
                   float(cyl.A1), float(cyl.A2), float(cyl.L1o), float(cyl.L2o), float(cyl.stroke),
                   float(c["bore"]), float(c["rod"]), float(model["load"]["mass"]), float(model["load"].get("gravity_x", 0.0)),
                   float(model["supply"]["Ps"]), float(model["supply"]["Ts"]), u_max,
                   sheet.S / u_max if sheet else 1.0)


def flux_function(model) -> ca.Function:
    """``psi(Pu, Pd, Tu, r_lam)``: ``valve.mass_flux`` [S 3.26-3.28] as a CasADi function of its arguments,
    its subsonic branch the polynomial fitted down to ``d = 0`` (``valve.PLANT_FIT_RATIO``: any laminar
    ratio the plant accepts)."""
    from .translate import Translator

    gas = Gas.from_model(model)
    Pu, Pd, Tu, r = sp.symbols("Pu Pd Tu r_lam", real=True)
    args = [ca.SX.sym(n) for n in ("Pu", "Pd", "Tu", "r_lam")]
    psi = Translator(dict(zip((Pu, Pd, Tu, r), args)))(mass_flux(Pu, Pd, Tu, gas, r, fit_ratio=PLANT_FIT_RATIO))
    return ca.Function("psi", args, [psi])


def iso_flux_function(model) -> ca.Function:
    """``psi_iso(Pu, Pd, Tu, b, m, r_lam)``: ``valve.iso6358_mass_flux`` (ISO 6358-1) as a CasADi function."""
    from .translate import Translator

    gas = Gas.from_model(model)
    syms = sp.symbols("Pu Pd Tu b m r_lam", real=True)
    args = [ca.SX.sym(n) for n in ("Pu", "Pd", "Tu", "b", "m", "r_lam")]
    psi = Translator(dict(zip(syms, args)))(iso6358_mass_flux(*syms[:3], gas, *syms[3:]))
    return ca.Function("psi_iso", args, [psi])


def valve_flux(model):
    """``flux(Pu, Pd, Tu, p) -> Psi``: the true valve's flux per unit area [R].

    ``b_valve < 0`` (the default without a datasheet): the controller's law ``valve.mass_flux``
    [S 3.26-3.28] with the plant's ``r_lam``; ``b_valve >= 0``: ISO 6358-1's law with
    ``b = min(b_valve, 0.9)`` and ``m_valve``, choking like the isentropic orifice of the same area.
    Both are finite on every input (``b`` clamped), so the select is NaN-free.
    """
    psi, psi_iso = flux_function(model), iso_flux_function(model)

    def flux(Pu, Pd, Tu, p):
        b = ca.fmin(ca.fmax(p["b_valve"], 0.0), ISO_LARGEST_CRITICAL_RATIO)
        return ca.if_else(p["b_valve"] >= 0, psi_iso(Pu, Pd, Tu, b, p["m_valve"], p["r_lam"]),
                          psi(Pu, Pd, Tu, p["r_lam"]))
    return flux


def branch_flow(psi, P_src, T_src, P_ch, T_ch, area, Cp, r_lam):
    """``(mdot, Cp T_up mdot)`` into a chamber through one open path to a source ``(P_src, T_src)``.

    ``T_up`` is the temperature of the gas that flows: the source's when it flows in, the chamber's
    when it flows out. ``psi(Pu, Pd, Tu, r_lam)`` is the flux law of the path.
    """
    T_up = ca.if_else(P_src >= P_ch, T_src, T_ch)
    mdot = area * psi(P_src, P_ch, T_up, r_lam)
    return mdot, Cp * T_up * mdot


def edge_area(z, gain, c, u_max):
    """Area of one metering edge with opening ``z`` (m^2; closed for ``z <= 0``) [R].

    ``gain max(z, 0) (1 + c (max(z, 0)/u_max - 1))``: linear for ``c = 0``; for ``|c| < 1`` monotone
    with the full area ``gain u_max`` at ``z = u_max`` and the slope ``gain (1 - c)`` at ``z = 0``
    (``c > 0`` progressive, ``c < 0`` degressive). With ``gain = 1, c = 0`` it is ``max(z, 0)`` exactly.
    """
    zp = ca.fmax(z, 0.0)
    return gain * zp * (1 + c * (zp / u_max - 1))


def valve_edges(opening, p, rig: "Rig"):
    """Areas ``(A_s1, A_1o, A_s2, A_2o)`` of the true 5/3 valve's four metering edges at a spool
    opening ``opening`` (m^2, in [-u_max, u_max]) [R].

    Edges supply -> 1 and 2 -> ambient open with ``u > 0``, 1 -> ambient and supply -> 2 with
    ``u < 0`` [S 3.83-3.84]. A lap ``l = lap_valve`` (clamped into [-0.5, 0.9]) shifts every edge:
    openings ``z+ = (u - l u_max)/(1 - l)`` and ``z- = (-u - l u_max)/(1 - l)``, so an overlap
    (``l > 0``) is a dead band ``|u| <= l u_max`` with no flow, an underlap (``l < 0``) leaves all four
    edges open by ``|l| u_max/(1 + |l|)`` at ``u = 0``, and the full command still opens the full
    area. Each edge's area is :func:`edge_area` with the gain ``k (1 + dA)(1 +- a)`` (``+`` on the
    ``u > 0`` edges) and the nonlinearity ``c = curv_valve``; ``k = S/u_max`` for a datasheet valve,
    else 1. All defaults 0: ``A_s1 = A_2o = max(u, 0)``, ``A_1o = A_s2 = max(-u, 0)`` exactly, today's valve.
    """
    lap = ca.fmin(ca.fmax(p["lap_valve"], LAP_RANGE[0]), LAP_RANGE[1])
    shift = lap * rig.u_max
    z_plus = (opening - shift) / (1 - lap)
    z_minus = (-opening - shift) / (1 - lap)
    size = 1 + p["dA_valve"]
    if rig.area_scale != 1.0:
        size = rig.area_scale * size
    g_plus, g_minus = size * (1 + p["asym_valve"]), size * (1 - p["asym_valve"])
    c = p["curv_valve"]
    a_plus, a_minus = edge_area(z_plus, g_plus, c, rig.u_max), edge_area(z_minus, g_minus, c, rig.u_max)
    return a_plus, a_minus, a_minus, a_plus


def end_stop_force(x, xdot, stroke, k, b):
    """Spring-damper stops at 0 and ``stroke`` that only push [R]."""
    return (ca.if_else(x < 0, ca.fmax(0, -k * x - b * xdot), 0)
            - ca.if_else(x > stroke, ca.fmax(0, k * (x - stroke) + b * xdot), 0))


def wall_force(x, xdot, x_w, k, b):
    """One-sided wall above ``x_w``: ``-max(0, k (x - x_w) + b x')`` while ``x > x_w`` [R]."""
    return -ca.if_else(x > x_w, ca.fmax(0, k * (x - x_w) + b * xdot), 0)


def rhs_function(model) -> ca.Function:
    """``rhs(state[16], u_cmd, env[2], params[NP]) -> (state_rate[16], y[13])``: the truth model above."""
    rig = Rig.from_model(model)
    R, Cv, Cp, Po, To = rig.R, rig.Cv, rig.Cp, rig.Po, rig.To
    A1, A2, L1o, L2o, stroke = rig.A1, rig.A2, rig.L1o, rig.L2o, rig.stroke
    psi = flux_function(model)
    flux = valve_flux(model)

    X = ca.SX.sym("state", len(STATE))
    u_cmd = ca.SX.sym("u_cmd")
    E = ca.SX.sym("env", len(ENV))
    names = [q.name for q in parameters(model)]
    Pv = ca.SX.sym("params", len(names))
    s = {n: X[k] for k, n in enumerate(STATE)}
    env = {n: E[k] for k, n in enumerate(ENV)}
    p = {n: Pv[k] for k, n in enumerate(names)}

    x, v = s["x"], s["xdot"]
    m1, m2 = ca.fmax(s["m1"], MASS_FLOOR), ca.fmax(s["m2"], MASS_FLOOR)
    T1, T2 = ca.fmax(s["T1"], TEMPERATURE_FLOOR), ca.fmax(s["T2"], TEMPERATURE_FLOOR)
    y1 = ca.fmax(L1o + x, LENGTH_FLOOR)
    y2 = ca.fmax(L2o - x, LENGTH_FLOOR)
    P1, P2 = m1 * R * T1 / (A1 * y1), m2 * R * T2 / (A2 * y2)
    Vdot1, Vdot2 = A1 * v, -A2 * v
    Ps = rig.Ps + p["dPs"]

    # valve: saturated command, first-order lag; a lag shorter than a sub-step is ignored
    h_sub = p["dt"] / N_SUBSTEPS
    u_sat = ca.fmin(ca.fmax(u_cmd, -rig.u_max), rig.u_max)
    tau = ca.fmax(ca.fmax(p["tau_valve"], h_sub), RATE_FLOOR)
    du_valve = (u_sat - s["u_valve"]) / tau
    opening = ca.if_else(p["tau_valve"] < h_sub, u_sat, s["u_valve"])

    # u > 0: supply -> 1, 2 -> ambient; u < 0: 1 -> ambient, supply -> 2  [S 3.83-3.84]. Four
    # metering edges (valve_edges); with the defaults the closed edge of each chamber has area 0 and
    # adds exactly 0, so the flows are bit for bit those of one open path per chamber
    A_s1, A_1o, A_s2, A_2o = valve_edges(opening, p, rig)
    valve = lambda Pu, Pd, Tu, r: flux(Pu, Pd, Tu, p)  # noqa: E731  (r_lam is in p)
    m_s1, H_s1 = branch_flow(valve, Ps, rig.Ts, P1, T1, A_s1, Cp, p["r_lam"])
    m_1o, H_1o = branch_flow(valve, Po, To, P1, T1, A_1o, Cp, p["r_lam"])
    m_s2, H_s2 = branch_flow(valve, Ps, rig.Ts, P2, T2, A_s2, Cp, p["r_lam"])
    m_2o, H_2o = branch_flow(valve, Po, To, P2, T2, A_2o, Cp, p["r_lam"])
    # leakage: fixed orifices (the isentropic law) from chamber 2 into 1 and from ambient into each
    m_l1, H_l1 = branch_flow(psi, Po, To, P1, T1, p["A_leak_1"], Cp, p["r_lam"])
    m_l2, H_l2 = branch_flow(psi, Po, To, P2, T2, p["A_leak_2"], Cp, p["r_lam"])
    m_21, H_21 = branch_flow(psi, P2, T2, P1, T1, p["A_leak_12"], Cp, p["r_lam"])
    mdot1 = m_s1 + m_1o + m_l1 + m_21
    H1 = H_s1 + H_1o + H_l1 + H_21
    mdot2 = m_s2 + m_2o + m_l2 - m_21
    H2 = H_s2 + H_2o + H_l2 - H_21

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
    if rig.g_x:  # only on an inclined axis, so a horizontal rig's C is unchanged
        acc = acc + rig.g_x
    E_mech = 0.5 * M_true * v * v - (M_true * rig.g_x * x if rig.g_x else 0.0)

    # sensors: first-order low-passes s' = w (y - s), w = 2 pi f; ideal (output = truth) for f <= 0 or
    # a time constant below one sub-step, where the state follows at the sub-step's rate (RK4-stable)
    truth = {"P1_true": P1, "P2_true": P2, "Fh_true": Fh}
    sensed, sensor_rates = {}, []
    for state_name, bandwidth in (("P1_sensor", "f_pressure"), ("P2_sensor", "f_pressure"), ("Fh_sensor", "f_force")):
        w = 2 * math.pi * ca.fmax(p[bandwidth], 0.0)
        ideal = ca.logic_or(w <= 0, w * h_sub > 1)
        y_true = truth[SENSORS[state_name]]
        sensor_rates.append((y_true - s[state_name]) * ca.fmin(w, 1 / ca.fmax(h_sub, RATE_FLOOR)))
        sensed[state_name] = ca.if_else(ideal, y_true, s[state_name])

    rate = ca.vertcat(v, acc, mdot1, dT1, mdot2, dT2, du_valve,
                      Fh * v, Fe * v, F_stop * v, F_fric * v, Q1 + Q2, H1 + H2, *sensor_rates)
    outputs = {"x": x, "xdot": v, "P1": sensed["P1_sensor"], "P2": sensed["P2_sensor"], "Fh": sensed["Fh_sensor"],
               "Fe": Fe, "Fa": Fa, "T1": T1, "T2": T2, "E_mech": E_mech, **truth}
    y = ca.vertcat(*[outputs[n] for n in OUTPUTS])
    return ca.Function("plant_rhs", [X, u_cmd, E, Pv], [rate, y], ["state", "u_cmd", "env", "params"],
                       ["state_rate", "y"])


def rk4_steps(rhs: ca.Function, state, u, env, params, h, n: int):
    """``n`` classical RK4 steps of length ``h``; returns the final state."""
    X = state
    for _ in range(n):
        k1 = rhs(X, u, env, params)[0]
        k2 = rhs(X + (h / 2) * k1, u, env, params)[0]
        k3 = rhs(X + (h / 2) * k2, u, env, params)[0]
        k4 = rhs(X + h * k3, u, env, params)[0]
        X = X + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    return X


def init_function(model, rhs: ca.Function) -> ca.Function:
    """``plant_init(x, xdot, P2, T, env, params) -> state``: a state at rest in force balance.

    Both chambers at temperature ``T``, valve closed, accumulators zero, sensors reading the truth
    (``P1``, ``P2``, ``Fh``); ``P1`` is chosen so the net
    force on the load vanishes, ``Fa = -(Fh + Fe - F_fric + F_stop)`` (so ``x'' = 0`` at the start),
    i.e. ``P1 = (Fa + P2 A2 + Po Ap)/A1``, floored at 1 kPa. Masses ``m_i = P_i V_i/(R T)``.
    """
    rig = Rig.from_model(model)
    x, v, P2, T = (ca.SX.sym(n) for n in ("x", "xdot", "P2", "T"))
    E = ca.SX.sym("env", len(ENV))
    Pv = ca.SX.sym("params", len(parameters(model)))
    V1 = rig.A1 * ca.fmax(rig.L1o + x, LENGTH_FLOOR)
    V2 = rig.A2 * ca.fmax(rig.L2o - x, LENGTH_FLOOR)
    m2 = P2 * V2 / (rig.R * T)
    # the net force with the actuator force removed: evaluate the rhs at P1 A1 = P2 A2 + Po Ap (Fa = 0)
    m1_zero_force = (P2 * rig.A2 + rig.Po * rig.Ap) / rig.A1 * V1 / (rig.R * T)
    rest = [0] * (len(STATE) - 6)  # valve closed, accumulators and sensors zero
    probe = ca.vertcat(x, v, m1_zero_force, T, m2, T, *rest)
    acc_without_actuator = rhs(probe, 0, E, Pv)[0][1]
    M = rig.M + Pv[[q.name for q in parameters(model)].index("dM")]
    Fa = -M * acc_without_actuator
    P1 = ca.fmax((Fa + P2 * rig.A2 + rig.Po * rig.Ap) / rig.A1, 1e3)
    m1 = P1 * V1 / (rig.R * T)
    core = ca.vertcat(x, v, m1, T, m2, T, *rest)
    y = rhs(core, 0, E, Pv)[1]  # the sensors start at the truth they sense
    sensors = {n: y[OUTPUTS.index(t)] for n, t in SENSORS.items()}
    state = ca.vertcat(*[core[k] if n not in SENSORS else sensors[n] for k, n in enumerate(STATE)])
    return ca.Function("plant_init", [x, v, P2, T, E, Pv], [state], ["x", "xdot", "P2", "T", "env", "params"],
                       ["state"])


def operating_envelope(model) -> dict[str, dict[str, tuple[float, float]]]:
    """Physical ranges of every plant input element (for random-point tests of the generated C).

    Masses are those of 1.5-5 bar at 293 K around mid-stroke, where the random positions lie.
    """
    rig = Rig.from_model(model)
    mid = rig.stroke / 2
    V1, V2 = rig.A1 * (rig.L1o + mid), rig.A2 * (rig.L2o - mid)
    mass = lambda V: (1.5e5 * V / (rig.R * rig.To), 5e5 * V / (rig.R * rig.To))  # noqa: E731
    acc = (-1.0, 1.0)
    state = {"x": (0.4 * rig.stroke, 0.6 * rig.stroke), "xdot": (-0.5, 0.5), "m1": mass(V1), "T1": (270.0, 330.0),
             "m2": mass(V2), "T2": (270.0, 330.0), "u_valve": (-rig.u_max, rig.u_max),
             "W_h": acc, "W_env": acc, "W_stop": acc, "D_fric": acc, "Q_wall": acc, "H_in": acc,
             "P1_sensor": (1.5e5, 5e5), "P2_sensor": (1.5e5, 5e5), "Fh_sensor": (-100.0, 100.0)}
    leak = (0.0, 0.05 * rig.u_max)
    params = {"dt": (0.0, 2e-3), "b_visc": (0.0, 20.0), "F_coulomb": (0.0, 8.0), "v_coulomb": (5e-4, 1e-2),
              "h_wall": (0.0, 100.0), "k_stop": (1e5, 1e7), "b_stop": (0.0, 5e3), "tau_valve": (0.0, 1e-2),
              "dM": (-1.0, 2.0), "dPs": (-5e4, 5e4), "r_lam": (0.99, 0.9995), "k_h": (0.0, 600.0),
              "b_h": (0.0, 50.0), "x_wall": (0.0, rig.stroke), "k_wall": (0.0, 2e5), "b_wall": (0.0, 500.0),
              # valve mismatch and sensors: b_valve < 0 half the time (the isentropic law)
              "dA_valve": (-0.25, 0.25), "asym_valve": (-0.2, 0.2), "curv_valve": (-0.5, 0.5),
              "lap_valve": (-0.05, 0.2), "b_valve": (-0.6, 0.6), "m_valve": (0.3, 0.8), "A_leak_12": leak,
              "A_leak_1": leak, "A_leak_2": leak, "f_pressure": (0.0, 2e3), "f_force": (0.0, 2e3)}
    return {"state": state, "u_cmd": {"u_cmd": (-1.2 * rig.u_max, 1.2 * rig.u_max)},
            "env": {"x_h": (0.0, rig.stroke), "F_ext": (-100.0, 100.0)}, "params": params,
            "x": {"x": (0.0, rig.stroke)}, "xdot": {"xdot": (-0.5, 0.5)}, "P2": {"P2": (1.5e5, 5e5)},
            "T": {"T": (270.0, 330.0)}}


def functions(model) -> list:
    from .spec import FunctionSpec, Port

    params = parameters(model)
    dt_index = [q.name for q in params].index("dt")
    rhs = rhs_function(model)
    init = init_function(model, rhs)

    def one_substep(sx):
        h = sx["params"][dt_index] / N_SUBSTEPS
        return {"next_state": rk4_steps(rhs, sx["state"], sx["u_cmd"], sx["env"], sx["params"], h, 1)}

    def outputs_at_final_state(sx):
        return {"y": rhs(sx["state"], sx["u_cmd"], sx["env"], sx["params"])[1]}

    state_doc = "; ".join(f"{n} ({u})" for n, u in zip(STATE, STATE_UNITS))
    y_doc = "; ".join(f"{n} ({u})" for n, u in zip(OUTPUTS, OUTPUT_UNITS))
    param_doc = "; ".join(f"{q.name} ({q.unit}): {q.doc}" for q in params)
    return [FunctionSpec(
        name="plant_step",
        doc=f"truth plant of the rig: {N_SUBSTEPS} fixed RK4 sub-steps of dt/{N_SUBSTEPS} with energy accumulators",
        source="[R] tests/test_plant.py",
        inputs=[Port("state", "mixed", state_doc, elements=STATE),
                Port("u_cmd", "m^2", "commanded signed valve opening (saturated at u_max inside)"),
                Port("env", "mixed", "x_h (m): person's intent position, held over the call; "
                                     "F_ext (N): external force on the load", elements=ENV),
                Port("params", "mixed", param_doc, elements=tuple(q.name for q in params),
                     defaults=tuple(q.default for q in params))],
        outputs=[Port("next_state", "mixed", "state after dt", elements=STATE),
                 Port("y", "mixed", "outputs after dt (P1, P2, Fh as the sensors read them; "
                                       "*_true the truth): " + y_doc, elements=OUTPUTS)],
        casadi_outputs=one_substep, repeat=N_SUBSTEPS, finish_outputs=outputs_at_final_state, host_only=True,
    ), FunctionSpec(
        name="plant_init",
        doc="plant state in force balance (valve closed, accumulators zero, P1 from the balance) and the sub-step count",
        source="[R] tests/test_plant.py::test_init_state_is_in_force_balance",
        inputs=[Port("x", "m", "initial position"), Port("xdot", "m/s", "initial velocity"),
                Port("P2", "Pa", "initial chamber 2 pressure"), Port("T", "K", "initial temperature of both chambers"),
                Port("env", "mixed", "as plant_step", elements=ENV),
                Port("params", "mixed", "as plant_step", elements=tuple(q.name for q in params),
                     defaults=tuple(q.default for q in params))],
        outputs=[Port("state", "mixed", "plant state", elements=STATE),
                 Port("substeps", "1", f"RK4 sub-steps built into each plant_step call (build constant N = {N_SUBSTEPS})")],
        casadi_outputs=lambda sx: {"state": init(sx["x"], sx["xdot"], sx["P2"], sx["T"], sx["env"], sx["params"]),
                                   "substeps": ca.SX(float(N_SUBSTEPS)) + 0 * sx["x"]},
        host_only=True,
    )]


def _key(key, unit, doc, low=None, high=None, low_open=False, high_open=False, target=None, default=None):
    """One scenario key as the manifest carries it (runtime/scenarios.py builds its Field from it)."""
    out = {"key": key, "unit": unit, "doc": doc, "low": low, "high": high, "low_open": low_open,
           "high_open": high_open, "target": target}
    if default is not None:
        out["default"] = default
    return out


def describe(model) -> dict:
    """What the runtime needs to drive this plant from a scenario, for the manifest's ``system`` block.

    - ``ports``: the mechanical interaction ports (here the one load): which plant outputs are the
      port's position, velocity and forces, and which ``plant_step`` parameter or ``env`` element
      the person's impedance and intent, a wall and a released load set;
    - ``scenario``: the model-specific scenario keys, ``[plant]`` (mismatch, each mapped to a
      ``plant_step`` parameter) and ``[initial]`` (mapped to ``plant_init`` inputs), with ranges
      computed from this model's numbers (a mass mismatch cannot make the load massless, the
      supply must stay above ambient, the start lies on the stroke).
    """
    rig = Rig.from_model(model)
    port = model["load"]["name"]
    stroke = rig.stroke
    plant_keys = [
        _key("friction_viscous", "N s/m", "viscous friction b; at 1 m/s at most half of what the actuator "
             "pushes on its weaker side (1e4 N s/m broke the certificate in the hostile campaign; the operation-time "
             "experiment's reversing task is a 150 N s/m load)", 0.0,
             0.5 * (rig.Ps - rig.Po) * min(rig.A1, rig.A2), target="b_visc"),
        _key("friction_coulomb", "N", "Coulomb friction Fc (smoothed: Fc tanh(x'/v_s)); at most a quarter of "
             "what the actuator pushes on its weaker side (a load it can still move)", 0.0,
             0.25 * (rig.Ps - rig.Po) * min(rig.A1, rig.A2), target="F_coulomb"),
        _key("friction_velocity", "m/s", "Coulomb smoothing velocity v_s", 0.0, 1.0, low_open=True,
             target="v_coulomb"),
        _key("heat_transfer", "W/(m^2 K)", "wall heat-transfer coefficient", 0.0, 1e4, target="h_wall"),
        _key("stop_stiffness", "N/m", "end-stop stiffness: at least 1e5 N/m (a stop that holds the load within "
             "millimetres; 1e3 N/m let a 10 kg load run far past the stroke)", 1e5, 1e9, target="k_stop"),
        _key("stop_damping", "N s/m", "end-stop damping, at most 1e4 N s/m (RK4 at 50 us integrates it on a "
             "0.5 kg load; 1e6 diverged)", 0.0, 1e4, target="b_stop"),
        dict(_key("valve_lag", "s", "true valve time constant (0: none); at most 6 ms and 5/3 of the controller's "
                  "valve model controller.tau_v (a 6.7 ms valve gave g < 0 with a 3 ms and with a 6.7 ms model)",
                  0.0, 0.006, target="tau_valve"), at_most={"controller": "tau_v", "factor": 5.0 / 3.0}),
        _key("mass_mismatch", "kg", "added to the model's load mass (the controller keeps the model's): "
             "the true load from half to twice the model's", -0.5 * rig.M, rig.M, target="dM"),
        _key("supply_pressure_offset", "Pa", "added to the model's supply.Ps: a regulator's error, up to "
             "10 % of the supply pressure", -0.1 * rig.Ps, 0.1 * rig.Ps,
             target="dPs"),
        _key("laminar_ratio", "1", "pressure ratio above which the true valve flow is linear", 0.9, 1.0,
             high_open=True, target="r_lam"),
        # the true valve (derive/plant.py valve_edges, valve_flux; docs/theory.md "Valve mismatch")
        _key("valve_area_error", "1", "relative error of the true valve's effective area (discharge "
             "coefficient): the true area is (1 + e) times the controller's (with asymmetry and nonlinearity at "
             "most controller.flow_margin)", -0.5, 0.5, target="dA_valve"),
        _key("valve_asymmetry", "1", "the true area is (1 + a) times on the u > 0 edges (supply -> 1, 2 -> "
             "ambient) and (1 - a) times on the u < 0 edges", -0.5, 0.5, target="asym_valve"),
        _key("valve_nonlinearity", "1", "curvature c of the true opening-to-area map z (1 + c (z/u_max - 1)): "
             "> 0 progressive, < 0 degressive, full area at full opening", -0.9, 0.9, target="curv_valve"),
        _key("valve_overlap", "1", "spool lap as a fraction of u_max: > 0 overlap, no flow while |u| <= "
             "overlap u_max (a dead band); < 0 underlap, every edge open at u = 0, down to -0.05 (an "
             "underlap is a leak the closed valve cannot stop: -0.2 drove the load from the supply and "
             "drained the tank, g = -0.04 J)", -0.05, 0.5, target="lap_valve"),
        _key("valve_critical_ratio", "1", "ISO 6358 critical pressure ratio b: the true valve follows ISO "
             "6358-1's law (default: the controller's isentropic law, or the model's datasheet valve)", 0.0, 0.9,
             target="b_valve"),
        _key("valve_subsonic_index", "1", "ISO 6358 subsonic index m of that law (default 0.5, or the "
             "datasheet's)", 0.1, 1.0, target="m_valve"),
        _key("leak_across", "m^2", "effective area of a leak from chamber to chamber (piston seal), up to "
             "0.5 % of the valve's u_max (a worn seal; 2 % with a stiff person drained the tank)", 0.0,
             0.005 * rig.u_max, target="A_leak_12"),
        _key("leak_ambient_1", "m^2", "effective area of a leak from chamber 1 to ambient, up to 0.5 % of u_max",
             0.0, 0.005 * rig.u_max, target="A_leak_1"),
        _key("leak_ambient_2", "m^2", "effective area of a leak from chamber 2 to ambient (rod seal), up to "
             "0.5 % of u_max", 0.0, 0.005 * rig.u_max, target="A_leak_2"),
        _key("pressure_sensor_bandwidth", "Hz", "bandwidth of the first-order pressure sensors (0: ideal)", 0.0,
             1e6, target="f_pressure"),
        _key("force_sensor_bandwidth", "Hz", "bandwidth of the first-order force sensor (0: ideal)", 0.0, 1e6,
             target="f_force"),
    ]
    initial = [
        _key("position", "m", "initial position (default: the intent at t = 0)", 0.0, stroke, target="x",
             default="intent"),
        _key("velocity", "m/s", "initial velocity; beyond 1 m/s the first impact on an end stop outruns the "
             "flywheel's bound (2 m/s gave g = -0.40 J on hpa_iso)", -1.0, 1.0, target="xdot", default=0.0),
        _key("pressure_2", "Pa", "initial chamber 2 pressure, from ambient to the supply; chamber 1 balances "
             "the forces", rig.Po, rig.Ps, target="P2", default=3.0e5),
        _key("temperature", "K", "initial gas temperature of both chambers (a rig's air: -20 to +80 C)",
             253.15, 353.15, target="T", default=rig.To),
    ]
    return {
        "ports": {port: {
            "component": port, "range": [0.0, stroke], "position": "x", "velocity": "xdot",
            "human": {"force": "Fh", "stiffness": "k_h", "damping": "b_h", "intent": "x_h"},
            "environment": {"force": "Fe", "wall": {"position": "x_wall", "stiffness": "k_wall",
                                                    "damping": "b_wall"},
                            "release": "F_ext",
                            # a released load the actuator can hold with margin: half of what it pushes
                            # on its weaker side (400 N on hpa_iso drove it into a stop, g = -1.08 J)
                            "release_force_limit": 0.5 * (rig.Ps - rig.Po) * min(rig.A1, rig.A2)},
            # what the actuator pushes on its weaker side: a person (stiffness x the largest distance
            # between the intent and the stroke) may not push harder
            "push_limit": (rig.Ps - rig.Po) * min(rig.A1, rig.A2),
        }},
        "human_port": port,
        "plant_keys": plant_keys,
        "initial_keys": initial,
        # plant_init balances the forces with chamber 1; a start it cannot balance within ambient to
        # supply (P1 floored at 1 kPa: a person pushing 225 N at the start gave g = -7.7 J on hpa_iso,
        # the chamber's measurement flickering at its 1 kPa validity limit) is rejected
        "initial_pressures": {"outputs": ["P1_true", "P2_true"], "range": [rig.Po, rig.Ps]},
        "storage": "E_mech",  # plant output: the load's mechanical storage
        "supply": ["W_h", "W_env", "W_stop"],  # plant accumulators: work done on the plant by its ports
        "dissipated": ["D_fric"],
    }
