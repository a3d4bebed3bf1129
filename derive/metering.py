"""Independent metering: the amplifier's passive controller with the measured supply pressure, on a
5/3 valve or on two 3/2 valves [THEORY §9; S-struct ch. 8; laws R].

The task, stage 1, the virtual inertia, the flywheel's measured update, the anti-windup, the
bad-input and corrupted-state guards and the status word are derive/hpa.py's (imported, not
copied; THEORY §6). What differs:

**Measured supply pressure.** Every supply-branch flow of the design model uses the measurement
``Ps_hat`` (the sixth measurement, ``Ps``) instead of the model file's constant ``Ps``: THEORY §9
(a constant 6 bar biases any comparison of a draining reservoir). A ``Ps_hat`` outside
[1 kPa, 10 MPa] or NaN is a bad measurement (valves closed, status bit 1).

**5/3 valve** (``valve.kind = "5/3"``): hpa.py's stage 2 and bound, with ``Ps_hat``.

**Adiabatic root**: hpa.py's (``hpa.Design.offset``: 3 Halley steps from the balance start, the later
ones only while the root still moves; proven over hpa.py's wider envelope, which holds this one).

**Two 3/2 valves** (``valve.kind = "3/2 pair"``, ``u = (u1, u2)``, ``u_i > 0`` supply -> ``i``,
``u_i < 0`` ``i`` -> ambient), THEORY §9 with the adiabatic design as in §6::

    switch:  L <- 2 if Fad > +F_sw;  L <- 1 if Fad < -F_sw;  else keep; and only once t_dw has passed
             since the last switch (state ``low``, ``dwell``)
    target:  P_Lt = max(Po, min(P_L*, P_f)),  P_L* = Po + dP_low
             P_f = ((Ps_hat - dP) A1 - Po Ap - Fad)/A2  (L = 2),   (Fad + (Ps_hat - dP) A2 + Po Ap)/A1  (L = 1)
    low:     mdot_L* = (P_L V_L' - k_L V_L (P_L - P_Lt)/n)/(R T_L),   V_1' = A1 x',  V_2' = -A2 x'
             (n = 1 isothermal, gamma adiabatic: the design model's dP/dt = n P (mdot/m - V'/V))
             one way only: through the ambient port when that moves air the right way (vent for
             mdot_L* < 0 with P_L > Po, admit for mdot_L* > 0 with P_L < Po); from the supply only
             while Po <= P_L < P_fill = Po + fill_fraction dP_low; else closed
    stage 2: Gam_i(s) = Psi_i(s) R T_i H(z_i)/y_i,   Gam_1 u1 - Gam_2 u2 = N   (N of §6.2)
             L = 2: N1 = N + Gam_2(u2) u2,  u1 = sat(N1/Gam_1(sign N1))
             L = 1: N2 = Gam_1(u1) u1 - N,  u2 = sat(N2/Gam_2(sign N2))

With ``u1 = u = -u2`` the requirement is hpa.py's ``Gam(s) u = N`` (tests/test_metering.py).
**Flywheel bound over both valves**: each valve's committed power (hpa.py ``_committed_power``:
the step's mean opening plus the lag's tail, ``G_i = Psi_i(sign) Phi_i u``), summed, minus the
virtual exchange at the mid-step virtual velocity, must not exceed ``avail = (E_f - E_min)/dt``.
If the stage-2 pair violates it, both valves move along ``u(th) = u0 + th (r - u0)`` towards ``r_i``,
the setting in ``{-u_max, 0, u_max}`` of least committed power. THEORY §9 takes the smallest
feasible ``th`` (the power is piecewise linear with up to four kinks); here ``th`` is where the
chord of a convex majorant ``Q >= P`` (each branch term ``g(sign l) l <= max(g+ l, g- l)``) meets
the limit, which is feasible but may stop short of the smallest ``th``; else ``th = 1`` if that is
feasible. The exact search cost 380 more operations and broke the 16 KB firmware text budget of
the adiabatic controller (docs/theory.md "The bound over two valves"). First with ``beta = 1``,
then ``beta = 0``; else both valves close (hpa.py's rule, docs/theory.md "the flywheel bound"). Status bits, the
anti-windup (on saturation of the drive valve, a limited bound or ``beta < 1``) and the energy
bookkeeping are the amplifier's, so ``g >= 0`` is proved by the same certificate
(tests/test_metering.py: edges of every setting; tests/test_metering_suite.py: 24 randomised
runs per model).

Transcendental calls: the pair needs the same four path fluxes as the 5/3 law (supply -> 1,
1 -> ambient, supply -> 2, 2 -> ambient) and the same quotients; the low chamber's terms select
among them (tests/test_metering.py::test_transcendental_calls_*).
"""
from __future__ import annotations

import math

import casadi as ca

from . import command, hpa
from .hpa import (BAD_MEASUREMENT, BIG, BOUND_LIMITED, CORRUPTED_STATE, DECOUPLED, GAM_FLOOR, INFEASIBLE,
                  PARAMETER_CLAMPED, REINIT_MARKER, SATURATED, STATUS_BITS, TANK_FULL, _actuator_energy,
                  _command_function, _committed_power, _components, _safe_measurements, _stage1, _state_ok,
                  _unpack)
from .spec import FunctionSpec, Port

MEASUREMENTS = hpa.MEASUREMENTS + ("Ps",)
MEASUREMENT_INFO = {**hpa.MEASUREMENT_INFO, "Ps": ("Pa", "supply")}
PS_RANGE = (1e3, 1e7)  # Pa: a supply pressure measurement outside it is a bad measurement

PAIR_STATE = hpa.STATE + ("u_valve_2", "low", "dwell")
PAIR_STATE_INFO = {**hpa.STATE_INFO, "u_valve_2": ("m^2", "actuator"), "low": ("1", "controller"),
                   "dwell": ("s", "controller")}
# THEORY §9 defaults: F_sw = 0.4 (P_L* - Po) A2 (set per rig in default_gains), dwell 20 ms,
# k_L = 20 1/s, P_fill = Po + 0.5 (P_L* - Po), dP = 0.3 bar; P_L* = Po + 0.15 bar, inside §9's 0.1-0.3 bar:
# its default 0.2 bar saved 1.97x the air pressing on the isothermal design, 0.15 bar 2.04x; 0.1 bar
# saved 2.1x but took the adiabatic pair's worst free co-ordination to 0.504 mm, over the 0.5 mm aim
# (docs/theory.md, the operation-time experiment; tests/test_metering_suite.py)
PAIR_GAINS = {"dP_low": 1.5e4, "F_sw": math.nan, "t_dwell": 0.02, "k_low": 20.0, "dP_drive": 3.0e4,
              "fill_fraction": 0.5}
PAIR_UNITS = {"dP_low": "Pa", "F_sw": "N", "t_dwell": "s", "k_low": "1/s", "dP_drive": "Pa", "fill_fraction": "1"}
PAIR_RANGES = {"dP_low": (0.0, 1e6), "F_sw": (0.0, 1e5), "t_dwell": (0.0, 100.0), "k_low": (0.0, 1e4),
               "dP_drive": (0.0, 1e7), "fill_fraction": (0.0, 1.0)}
PAIR_SCENARIO_GAINS = {
    "dP_low": (0.0, 1e5, True, False, "low-chamber pressure target above ambient, P_L* - Po (THEORY §9: 0.1-0.3 bar)"),
    "F_sw": (0.0, 1e3, False, False, "half-width of the low-chamber switch's force band; 3 sigma(Fad) < F_sw < "
             "dP_low A_L avoids chatter and a force dead zone"),
    "t_dwell": (0.0, 1.0, False, False, "minimum time between two switches of the low chamber"),
    "k_low": (0.0, 1e3, False, False, "rate of the low chamber's pressure regulation"),
    "dP_drive": (0.0, 5e5, False, False, "pressure margin dP below Ps_hat the drive chamber keeps in the target"),
    "fill_fraction": (0.0, 1.0, False, False, "the low chamber takes supply air only below Po + fill_fraction dP_low"),
}
PAIR_DIAGNOSTICS = hpa.DIAGNOSTICS + ("low", "P_target", "mdot_low", "u_low", "switched")
PAIR_DIAGNOSTIC_INFO = {**hpa.DIAGNOSTIC_INFO, "low": ("1", "controller"), "P_target": ("Pa", "actuator"),
                        "mdot_low": ("kg/s", "actuator"), "u_low": ("m^2", "actuator"), "switched": ("1", "controller")}
PSI_FLOOR = 1e-6  # kg/(m^2 s): a path flux below it counts as no flow (real ones are ~1e2-1e3)


def is_pair(model) -> bool:
    return model["valve"]["kind"] == "3/2 pair"


def gains(model) -> dict[str, float]:
    """Parameter defaults: hpa.py's (tank scaled to the rig), and for the pair THEORY §9's."""
    out = hpa.default_gains(model)
    if is_pair(model):
        extra = dict(PAIR_GAINS)
        A2 = math.pi * (model["cylinder"]["bore"] ** 2 - model["cylinder"]["rod"] ** 2) / 4
        extra["F_sw"] = 0.4 * extra["dP_low"] * A2
        out.update(extra)
    return out


def units(model) -> dict[str, str]:
    return {**hpa.PARAM_UNITS, **(PAIR_UNITS if is_pair(model) else {})}


def ranges(model) -> dict[str, tuple[float, float]]:
    return {**hpa.PARAM_RANGES, **(PAIR_RANGES if is_pair(model) else {})}




class Design(hpa.Design):
    """hpa.py's design model; ``Ps`` is replaced by the measured ``Ps_hat`` while a step is built."""

    def __init__(self, model):
        super().__init__(model)
        self.Ps_nominal = self.Ps
        self.pair = is_pair(model)



def _parameters(vec, model):
    """The parameter vector by name, clamped into its ranges (a NaN goes to an end); ``_clamped`` sets bit 128."""
    rng = ranges(model)
    return hpa.clamped_parameters(vec, {n: rng[n] for n in gains(model)})


def _supply_ok(m):
    return ca.logic_and(m["Ps"] >= PS_RANGE[0], m["Ps"] <= PS_RANGE[1])


def _step_five_three(d: Design, s_raw, m_raw, prm):
    """hpa.py's step with ``Ps_hat``; a bad ``Ps_hat`` replaces ``x`` by an out-of-stroke value, so hpa.py's
    bad-measurement guard takes over (valve closed, status bit 1)."""
    ps_ok = _supply_ok(m_raw)
    d.Ps = ca.if_else(ps_ok, m_raw["Ps"], d.Ps_nominal)
    m5 = {k: m_raw[k] for k in hpa.MEASUREMENTS}
    m5["x"] = ca.if_else(ps_ok, m_raw["x"], BIG)
    try:
        return hpa._step(d, s_raw, m5, prm)
    finally:
        d.Ps = d.Ps_nominal


def _majorant(cmd, u_valve, g_plus, g_minus, alpha, hold, lag_ratio):
    """A convex upper bound of hpa.py ``_committed_power`` in ``cmd``: each branch-selected term
    ``g(sign l) l`` (``l`` the mean or the end opening, linear in ``cmd``) is at most
    ``max(g_plus l, g_minus l)``, which is convex; equal to it where the branch with the larger
    slope is the one taken."""
    mean = (1 - alpha) * cmd + alpha * u_valve
    end = (1 - hold) * cmd + hold * u_valve
    return ca.fmax(g_plus * mean, g_minus * mean) + lag_ratio * ca.fmax(g_plus * end, g_minus * end)


def _feasible_theta(p0, p1, q0, q1, rhs):
    """A ``th`` in [0, 1] along the path with committed power ``<= rhs`` (docs/theory.md "The bound
    over two valves"): 0 if the stage-2 pair ``p0 = P(0)`` is feasible; else the chord of the convex
    majorant ``Q >= P`` through ``q0 = Q(0)``, ``q1 = Q(1)``, where ``Q(th) <= rhs`` (so ``P <= rhs``);
    else 1 if ``p1 = P(1) <= rhs``; returns ``(th, feasible)``."""
    chord = (q0 - rhs) / ca.if_else(q0 - q1 > 0, q0 - q1, 1.0)
    th = ca.if_else(p0 <= rhs, 0.0, ca.if_else(q1 <= rhs, ca.fmin(ca.fmax(chord, 0.0), 1.0), 1.0))
    return th, ca.logic_or(p0 <= rhs, ca.logic_or(q1 <= rhs, p1 <= rhs))


def _pair_measurements_ok(d, m_raw):
    return ca.logic_and(hpa._measurement_ok(d, m_raw), _supply_ok(m_raw))


def _pair_state_ok(d, s, prm):
    ok = _state_ok(d, s, prm)
    for c in (ca.fabs(s["u_valve_2"]) <= 2.0 * d.u_max, ca.logic_or(s["low"] == 1.0, s["low"] == 2.0),
              ca.logic_and(s["dwell"] >= 0.0, s["dwell"] <= 1e4)):
        ok = ca.logic_and(ok, c)
    return ok


def _low_flow_command(d, L2, P1, P2, T1, T2, y1, y2, xdot, Fad, psi, Ps_hat, prm):
    """The low chamber's target, its one-way mass-flow demand and the opening of its valve (THEORY §9)."""
    P_L = ca.if_else(L2, P2, P1)
    T_L = ca.if_else(L2, T2, T1)
    V_L = ca.if_else(L2, d.A2 * y2, d.A1 * y1)
    Vdot_L = ca.if_else(L2, -d.A2 * xdot, d.A1 * xdot)
    top = Ps_hat - prm["dP_drive"]
    P_f = ca.if_else(L2, (top * d.A1 - d.Po * d.Ap - Fad) / d.A2, (Fad + top * d.A2 + d.Po * d.Ap) / d.A1)
    P_star = d.Po + prm["dP_low"]
    P_t = ca.fmax(d.Po, ca.fmin(P_star, P_f))
    mdot = (P_L * Vdot_L - prm["k_low"] * V_L * (P_L - P_t) / d.n) / (d.R * T_L)
    psi_sup = ca.if_else(L2, psi["2+"], psi["1+"])
    psi_amb = ca.if_else(L2, psi["2-"], psi["1-"])
    usable = ca.fabs(psi_amb) > PSI_FLOOR
    through_ambient = ca.if_else(usable, ca.fmin(mdot / ca.if_else(usable, psi_amb, 1.0), 0.0), 0.0)
    P_fill = d.Po + prm["fill_fraction"] * prm["dP_low"]
    from_supply = ca.if_else(ca.logic_and(P_L < P_fill, psi_sup > PSI_FLOOR),
                             mdot / ca.fmax(psi_sup, PSI_FLOOR), 0.0)
    raw = ca.if_else(ca.logic_and(mdot > 0, P_L >= d.Po), from_supply, through_ambient)
    return P_t, mdot, ca.fmin(ca.fmax(raw, -d.u_max), d.u_max)


def _step_pair(d: Design, s_raw, m_raw, prm):
    ok = _pair_measurements_ok(d, m_raw)
    m = _safe_measurements(d, m_raw, ok)
    Ps_hat = ca.if_else(ok, m_raw["Ps"], d.Ps_nominal)
    d.Ps = Ps_hat
    x, xdot, P1, P2, Fh = (m[k] for k in hpa.MEASUREMENTS)
    dt = prm["dt"]
    a, b = P1 * d.A1, P2 * d.A2
    Fa = a - b - d.Po * d.Ap
    T1, T2 = d.temperature(P1), d.temperature(P2)
    y1, y2 = d.L1o + x, d.L2o - x
    W, Phi1, Phi2 = _actuator_energy(d, x, P1, P2)

    state_ok = _pair_state_ok(d, s_raw, prm)
    tank_ok = ca.logic_and(s_raw["E_f"] >= -1e12, s_raw["E_f"] <= prm["E_max"])
    reinit = {"xv": x, "xv_dot": xdot, "f": Fh, "f_dot": 0.0, "E_f": ca.if_else(tank_ok, s_raw["E_f"], 0.0),
              "W_prev": ca.if_else(ok, W, REINIT_MARKER), "Fa_prev": Fa, "x_prev": x, "virtual_pending": 0.0,
              "u_valve": 0.0, "xdot_f": xdot, "u_valve_2": 0.0, "low": 2.0, "dwell": 1e3}
    s = {k: ca.if_else(state_ok, s_raw[k], reinit[k]) for k in PAIR_STATE}

    # flywheel: hpa.py's measured, telescoping update (THEORY §6.3 item 1)
    tank_raw = s["E_f"] - (W - s["W_prev"]) - 0.5 * (Fa + s["Fa_prev"]) * (x - s["x_prev"]) + s["virtual_pending"]
    E_f = ca.fmin(tank_raw, prm["E_max"])
    dropped_by_tank = ca.fmax(tank_raw - prm["E_max"], 0.0)

    w = 2 * math.pi * prm["f_cutoff"]
    decay = ca.exp(-w * dt)
    e0 = s["f"] - Fh
    slope = s["f_dot"] + w * e0
    f = Fh + (e0 + slope * dt) * decay
    f_dot = (s["f_dot"] - w * slope * dt) * decay
    xdot_f = s["xdot_f"] + (1 - ca.exp(-dt / prm["v_tau"])) * (xdot - s["xdot_f"])

    xv, xv_dot = s["xv"], s["xv_dot"]
    xE, xE_dot = x - xv, xdot_f - xv_dot
    Fad, Fad_dot = _stage1(d, xE, xE_dot, f, f_dot, Fa, prm)

    # low-chamber selection: hysteresis band and minimum dwell
    dwell = ca.fmin(s["dwell"] + dt, 1e3)
    want = ca.if_else(Fad > prm["F_sw"], 2.0, ca.if_else(Fad < -prm["F_sw"], 1.0, s["low"]))
    low = ca.if_else(dwell >= prm["t_dwell"], want, s["low"])
    switched = low != s["low"]
    dwell_next = ca.if_else(switched, 0.0, dwell)
    L2 = low == 2.0

    # stage 2 (divided form), per valve
    delta = d.offset(x, P1, P2, d.Po * d.Ap + Fad)
    z1, z2 = delta / y1, -delta / y2
    k_d = a * d.K(z1) / y1 + b * d.K(z2) / y2
    w_d = a * d.g(z1) - b * d.g(z2)
    W_e = delta * w_d
    H1, H2 = d.H(z1), d.H(z2)
    fp1, fp2 = d.path_fluxes(P1, P2, T1, T2, True)   # supply -> 1, 2 -> ambient
    fm1, fm2 = d.path_fluxes(P1, P2, T1, T2, False)  # 1 -> ambient, supply -> 2
    psi = {"1+": fp1, "1-": fm1, "2+": fm2, "2-": fp2}
    N = k_d * xv_dot + Fad_dot - prm["lam"] * w_d
    c1, c2 = d.R * T1 * H1 / y1, d.R * T2 * H2 / y2
    gam = {"1+": psi["1+"] * c1, "1-": psi["1-"] * c1, "2+": psi["2+"] * c2, "2-": psi["2-"] * c2}

    P_t, mdot_low, u_low = _low_flow_command(d, L2, P1, P2, T1, T2, y1, y2, xdot_f, Fad, psi, Ps_hat, prm)
    gam_low = ca.if_else(L2, ca.if_else(u_low >= 0, gam["2+"], gam["2-"]),
                         ca.if_else(u_low >= 0, gam["1+"], gam["1-"]))
    N_drive = ca.if_else(L2, N + gam_low * u_low, gam_low * u_low - N)
    gam_drive = ca.if_else(L2, ca.if_else(N_drive >= 0, gam["1+"], gam["1-"]),
                           ca.if_else(N_drive >= 0, gam["2+"], gam["2-"]))
    gam_drive = ca.fmax(gam_drive, GAM_FLOOR)
    u_drive_raw = N_drive / gam_drive
    u_drive = ca.fmin(ca.fmax(u_drive_raw, -d.u_max), d.u_max)
    saturated = ca.fabs(u_drive_raw) > d.u_max
    u1_des = ca.if_else(L2, u_drive, u_low)
    u2_des = ca.if_else(L2, u_low, u_drive)

    # flywheel bound over both valves, lag tail included
    hold = ca.exp(-dt / prm["tau_v"])
    alpha = prm["tau_v"] / dt * (1 - hold)
    lag_ratio = prm["tau_v"] / dt
    uv1, uv2 = s["u_valve"], s["u_valve_2"]
    g = {"1+": psi["1+"] * Phi1, "1-": psi["1-"] * Phi1, "2+": psi["2+"] * Phi2, "2-": psi["2-"] * Phi2}

    def power1(cmd):
        return _committed_power(cmd, uv1, g["1+"], g["1-"], alpha, hold, lag_ratio)

    def power2(cmd):
        return _committed_power(cmd, uv2, g["2+"], g["2-"], alpha, hold, lag_ratio)

    def least(power):
        """The setting in {-u_max, 0, u_max} of least committed power, and that power."""
        best, p_best = ca.SX(0.0), power(0.0)
        for r in (-d.u_max, d.u_max):
            pr = power(r)
            better = pr < p_best
            best, p_best = ca.if_else(better, r, best), ca.if_else(better, pr, p_best)
        return best, p_best

    (r1, p1_least), (r2, p2_least) = least(power1), least(power2)

    def majorant1(cmd):
        return _majorant(cmd, uv1, g["1+"], g["1-"], alpha, hold, lag_ratio)

    def majorant2(cmd):
        return _majorant(cmd, uv2, g["2+"], g["2-"], alpha, hold, lag_ratio)

    def along(th):  # clamped: u0 + th (r - u0) may round past u_max
        def sat(v):
            return ca.fmin(ca.fmax(v, -d.u_max), d.u_max)
        return sat(u1_des + th * (r1 - u1_des)), sat(u2_des + th * (r2 - u2_des))

    avail = (E_f - prm["E_min"]) / dt
    xv_dot_mid = xv_dot + 0.5 * dt * (prm["rho"] * f - Fa) / prm["Mv"]
    p0, p1 = power1(u1_des) + power2(u2_des), p1_least + p2_least
    q0, q1 = majorant1(u1_des) + majorant2(u2_des), majorant1(r1) + majorant2(r2)
    th_1, feasible_1 = _feasible_theta(p0, p1, q0, q1, avail + Fa * xv_dot_mid)
    th_0, feasible_0 = _feasible_theta(p0, p1, q0, q1, avail)
    beta = ca.if_else(feasible_1, 1.0, 0.0)
    th = ca.if_else(feasible_1, th_1, th_0)
    cmd1, cmd2 = along(th)
    move = ca.logic_or(feasible_1, feasible_0)
    u1_cmd, u2_cmd = ca.if_else(move, cmd1, 0.0), ca.if_else(move, cmd2, 0.0)
    limited = ca.logic_and(feasible_1, th_1 > 0)
    # the stage-2 pair within the bound (the usual step, th = 0): the majorants, the least settings
    # and both chords are skipped; everything they feed is a select on this one condition (one
    # ``if``/``else`` in the C; a select with a constant-zero side is not one, hence 1 + limited)
    direct = p0 <= avail + Fa * xv_dot_mid
    u1_cmd, u2_cmd = ca.if_else(direct, u1_des, u1_cmd), ca.if_else(direct, u2_des, u2_cmd)
    beta = ca.if_else(direct, 1.0, beta)
    limited = ca.if_else(direct, 1.0, 1.0 + limited) > 1.5
    feasible_0 = ca.if_else(direct, 1.0, feasible_0) != 0  # only read when beta < 1
    mean1, mean2 = (1 - alpha) * u1_cmd + alpha * uv1, (1 - alpha) * u2_cmd + alpha * uv2
    p_x = (ca.if_else(mean1 >= 0, g["1+"], g["1-"]) * mean1 + ca.if_else(mean2 >= 0, g["2+"], g["2-"]) * mean2
           - beta * Fa * xv_dot_mid)

    xv_dot_next = xv_dot + dt * (prm["rho"] * f - beta * Fa) / prm["Mv"]
    xv_moved = xv + dt * (xv_dot + xv_dot_next) / 2
    dxv = xv_moved - xv
    virtual_pending = beta * Fa * dxv
    virtual_work = prm["rho"] * f * dxv

    windup = ca.logic_or(ca.logic_or(saturated, limited), beta < 1)
    pull = dt / prm["tau_aw"]
    xv_pulled = xv_moved + pull * (x - xv_moved)
    xv_next = ca.if_else(windup, ca.fmin(ca.fmax(xv_pulled, x - prm["aw_gap"]), x + prm["aw_gap"]), xv_moved)
    candidate = xv_dot_next + pull * (xdot_f - xv_dot_next)
    candidate = ca.fmin(ca.fmax(candidate, xdot_f - prm["aw_speed"]), xdot_f + prm["aw_speed"])
    speed = ca.fabs(xv_dot_next)
    candidate = ca.fmin(ca.fmax(candidate, -speed), speed)
    xv_dot_final = ca.if_else(windup, candidate, xv_dot_next)
    dropped_by_windup = 0.5 * prm["Mv"] * (xv_dot_next ** 2 - xv_dot_final ** 2)

    good = ca.logic_and(ok, state_ok)
    u1, u2 = ca.if_else(good, u1_cmd, 0.0), ca.if_else(good, u2_cmd, 0.0)
    next_state = {
        "xv": xv_next, "xv_dot": xv_dot_final, "f": f, "f_dot": f_dot, "E_f": E_f, "W_prev": W,
        "Fa_prev": Fa, "x_prev": x, "virtual_pending": virtual_pending,
        "u_valve": u1 + (uv1 - u1) * hold, "xdot_f": xdot_f,
        "u_valve_2": u2 + (uv2 - u2) * hold, "low": low, "dwell": dwell_next,
    }
    held = dict(s)
    held["u_valve"], held["u_valve_2"] = uv1 * hold, uv2 * hold
    state_out = ca.vertcat(*[ca.if_else(state_ok, ca.if_else(ok, next_state[k], held[k]), reinit[k])
                             for k in PAIR_STATE])
    meas_ok = ok
    ok = good
    status = (ca.if_else(state_ok, 0, CORRUPTED_STATE) + ca.if_else(prm["_clamped"], PARAMETER_CLAMPED, 0)
              + ca.if_else(meas_ok, 0, BAD_MEASUREMENT) + ca.if_else(ca.logic_and(ok, saturated), SATURATED, 0)
              + ca.if_else(ca.logic_and(ok, limited), BOUND_LIMITED, 0)
              + ca.if_else(ca.logic_and(ok, ca.logic_and(beta < 1, feasible_0)), DECOUPLED, 0)
              + ca.if_else(ca.logic_and(ok, ca.logic_and(beta < 1, ca.logic_not(feasible_0))), INFEASIBLE, 0)
              + ca.if_else(ca.logic_and(ok, tank_raw > prm["E_max"]), TANK_FULL, 0))
    diag = {
        "Fad": Fad, "Fad_dot": Fad_dot, "Fa": Fa, "W_act": W, "W_e": W_e, "E_f": E_f, "p_x": p_x,
        "status": status, "beta": beta, "xv": xv_next, "xv_dot": xv_dot_final, "f": f, "f_dot": f_dot,
        "discarded": dropped_by_tank + dropped_by_windup, "virtual_work": virtual_work, "u_des": u_drive,
        "delta": delta, "xE": xE, "xE_dot": xE_dot, "xdot_f": xdot_f, "N": N, "Gam": gam_drive,
        "low": low, "P_target": P_t, "mdot_low": mdot_low, "u_low": u_low,
        "switched": ca.if_else(switched, 1.0, 0.0),
    }
    diag_out = ca.vertcat(*[diag[k] if k == "status" else ca.if_else(ok, diag[k], 0.0) for k in PAIR_DIAGNOSTICS])
    d.Ps = d.Ps_nominal
    return ca.vertcat(u1, u2), state_out, diag_out


def _init(d: Design, m_raw, prm, pair: bool):
    """hpa.py's initial state; for the pair also valve 2 closed, low chamber 2 and a dwell long
    past, so the first step's switch already follows the force."""
    state = hpa._init(d, {k: m_raw[k] for k in hpa.MEASUREMENTS}, prm)
    if not pair:
        return state
    return ca.vertcat(state, 0.0, 2.0, 1e3)


def describe(model) -> dict:
    """hpa.py's controller block (keys, co-ordinated pair, force scaling, energy terms), with the
    pair's keys and the low-chamber switch the runtime counts."""
    out = hpa.describe(model)
    out["family"] = "metering"
    if is_pair(model):
        out["controller_keys"] = out["controller_keys"] + [
            {"key": k, "unit": PAIR_UNITS[k], "doc": doc, "low": lo, "high": hi, "low_open": lo_open,
             "high_open": hi_open, "target": k} for k, (lo, hi, lo_open, hi_open, doc) in PAIR_SCENARIO_GAINS.items()]
        out["switch"] = {"diag": "switched", "state": "low"}
    return out


def functions(model) -> list:
    d = Design(model)
    pair = d.pair
    names_state = PAIR_STATE if pair else hpa.STATE
    state_info = PAIR_STATE_INFO if pair else hpa.STATE_INFO
    names_diag = PAIR_DIAGNOSTICS if pair else hpa.DIAGNOSTICS
    diag_info = PAIR_DIAGNOSTIC_INFO if pair else hpa.DIAGNOSTIC_INFO
    g = gains(model)
    unit = units(model)
    state_port = Port("state", "mixed", "controller state (see elements)", elements=names_state,
                      **dict(zip(("units", "components"), _components(model, state_info, names_state))))
    meas_port = Port("meas", "mixed", "sensed x [m], xdot [m/s], P1, P2 [Pa], Fh [N], Ps (supply) [Pa]",
                     elements=MEASUREMENTS,
                     **dict(zip(("units", "components"), _components(model, MEASUREMENT_INFO, MEASUREMENTS))))
    params_port = Port("params", "mixed", "gains and rates; units: " + ", ".join(f"{k} [{unit[k]}]" for k in g),
                       elements=tuple(g), defaults=tuple(g.values()), units=tuple(unit[k] for k in g),
                       components=tuple("controller" for _ in g))
    diag_units, diag_components = _components(model, diag_info, names_diag)
    signal_of_area = _command_function(model)

    def step(sx):
        s = _unpack(sx["state"], names_state)
        m = _unpack(sx["meas"], MEASUREMENTS)
        prm = _parameters(sx["params"], model)
        u, nxt, diag = _step_pair(d, s, m, prm) if pair else _step_five_three(d, s, m, prm)
        cmd = ca.vertcat(*[signal_of_area(u[i]) for i in range(u.numel())])
        return {"u": u, "next_state": nxt, "diag": diag, "command": cmd}

    def init(sx):
        return {"state": _init(d, _unpack(sx["meas"], MEASUREMENTS), _parameters(sx["params"], model), pair)}

    if pair:
        u_port = Port("u", "m^2", "openings of the 3/2 valves (> 0 supply -> chamber i, < 0 chamber i -> ambient)",
                      elements=("u1", "u2"))
        cmd_port = Port("command", command.signal_unit(model), "valve signals that open u (derive/command.py)",
                        elements=("u1", "u2"))
    else:
        u_port = Port("u", "m^2", "valve command (signed effective area)")
        cmd_port = Port("command", command.signal_unit(model),
                        f"valve signal that opens u ({model['command']['kind']} map, derive/command.py)")
    valves = "two 3/2 valves" if pair else "a 5/3 valve"
    return [
        FunctionSpec(
            name="controller_init", doc="initial controller state from the first measurement",
            source="[R] THEORY §6.3, §9; tests/test_metering.py",
            inputs=[meas_port, params_port], outputs=[state_port], casadi_outputs=init),
        FunctionSpec(
            name="controller_step", doc=f"one fixed-step update of the passive amplifier on {valves}, measured supply",
            source="[R] THEORY §6.1-6.3, §9; tests/test_metering.py",
            inputs=[state_port, meas_port, params_port],
            outputs=[u_port,
                     Port("next_state", "mixed", "state for the next call", elements=names_state,
                          units=state_port.units, components=state_port.components),
                     Port("diag", "mixed", "diagnostics; status bits " +
                          ", ".join(f"{v}={k}" for k, v in STATUS_BITS.items()), elements=names_diag,
                          units=diag_units, components=diag_components),
                     cmd_port],
            casadi_outputs=step),
    ]
