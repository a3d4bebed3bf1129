"""Single-DOF human power amplifier: the passive co-ordination controller [THEORY §6; laws R].

A load ``M`` is pushed by the actuator, the person (``Fh``, measured) and the environment (``Fe``,
not measured). The controller makes the machine a passive tool that amplifies the person's power
by ``rho``, through velocity co-ordination with a virtual inertia ``Mv``::

    load:     M x'' = Fa + Fh + Fe + M g_x                 (g_x: gravity along +x, 0 when horizontal)
    virtual:  Mv xv'' = rho f - beta Fa                    (f: filtered Fh)
    shape:    xE = x - xv,  ME = M Mv/(M + Mv),  ME xE'' = Fa + c f + ME g_x,  c = ME (1/M - rho/Mv)

**Stage 1** (desired force, §6.1, with gravity [R]): ``Fad = -c f - ME g_x - KE xE' - KP xE``;
``Fad'`` is its derivative along the design model, taken by CasADi (``jtimes``) with
``xE'' = (Fa + c f)/ME + g_x`` and the force filter's ``f'``. The virtual inertia carries no
weight, so at rest ``Fa = rho Fh`` and ``(1 + rho) Fh = -M g_x``: the person holds ``1/(1 + rho)``
of the load's weight (tests/test_hpa.py::test_gravity_stage1_holds_the_load_amplified).

**Stage 2** (valve, §6.2, divided form): with ``delta = x_d - x`` from derive/equilibrium.py and
the quotients of derive/divided.py, ``N = k_d xv' + Fad' - lambda w_d`` and
``u = sat(N / Gam(sign N))``. This makes ``V = 1/2 ME xE'^2 + 1/2 KP xE^2 + W_e`` decrease as
``V' = -KE xE'^2 - lambda W_e`` on the design model without saturation (tests/test_hpa.py,
THEORY §11.6). The adiabatic design uses the equivalent model flow ``(Ts/T_i) Psi(Ps, P_i, Ts)``
on the supply paths (§6.2).

**Passivity** (§6.3, with the corrections in docs/theory.md "Notes on the spec: the flywheel
bound"): a flywheel ``E_f`` with the measured, telescoping update; a bound on the energy the valve
commits for a command (the step plus the lag's tail, against the exact mid-step virtual exchange),
first with ``beta = 1``, then ``beta = 0``, else the exhaust that returns the most energy to the
tank, if one does, or the valve closes; and anti-windup of the virtual
state (the spec's pull plus a hard limit on its lead). Energy the tank drops at ``E_max`` and
virtual kinetic energy removed by anti-windup are reported as ``discarded``; the virtual port's
supply ``rho f (xv_{k+1} - xv_k)`` as ``virtual_work``. tests/test_passivity.py proves ``g >= 0``
over randomised runs and for loops made unstable on purpose.

**Bad measurements** (NaN, Inf, pressure outside [1 kPa, 10 MPa], position more than 5 % of the
stroke outside it, |x'| > 10 m/s, |Fh| > 10 kN) close the valve and set status bit 1; the state
holds (the telescoping tank update then spans the gap). Every branch computes on substituted safe
values, so nothing in the emitted C can return NaN.

Emitted: ``controller_init(meas, params) -> state``, ``controller_step(state, meas, params) ->
(u, next_state, diag, command)`` (``command``: the valve signal of derive/command.py that opens
``u``, what a firmware writes) and ``design_flows(P1, P2, u)`` (the flow model stage 2 inverts).
"""
from __future__ import annotations

import math

import casadi as ca
import sympy as sp

from . import chamber, command, divided, equilibrium, valve
from .actuator import Cylinder
from .gas import Gas, exact
from .spec import FunctionSpec, Port
from .translate import Translator

MEASUREMENTS = ("x", "xdot", "P1", "P2", "Fh")
STATE = ("xv", "xv_dot", "f", "f_dot", "E_f", "W_prev", "Fa_prev", "x_prev", "virtual_pending",
         "u_valve", "xdot_f")
# How much more air power than its design flow the true valve may commit, per path, in the bound's
# prediction: an effective-area (discharge-coefficient) uncertainty. At 1 or more every command
# would look W-raising and the tank could never be recharged by exhausting (docs/theory.md "The
# bound's flow margin": 2.0 closed the valve for 1,153 of 8,000 steps of a -1 m/s start and g < 0).
FLOW_MARGIN = 0.25
# THEORY §6.4 defaults (found by simulating this design on the §3.3 plant); rho = 3 in the middle of 2-5
DEFAULT_GAINS = {
    "rho": 3.0, "Mv": 1.0, "KE": 30.0, "KP": 4500.0, "lam": 800.0,
    "E_min": 0.5, "E_max": 2.0, "E_f0": 1.0,
    "f_cutoff": 30.0, "v_tau": 0.001, "tau_v": 0.003, "tau_aw": 0.02, "dt": 0.001,
    "aw_gap": 0.005, "aw_speed": 0.1, "flow_margin": FLOW_MARGIN,
}
# THEORY §6.4's rig, the one the tank values above were found on: chamber volumes at the ends of
# the stroke and the supply's pressure above ambient
REFERENCE_RIG = {"bore": 0.032, "rod": 0.012, "stroke": 0.100, "dead_length_1": 0.008, "dead_length_2": 0.008,
                 "Ps": 6.0e5, "Po": 101325.0}
TANK_GAINS = ("E_min", "E_max", "E_f0")


def _air_capacity(bore, rod, stroke, dead_length_1, dead_length_2, Ps, Po) -> float:
    """``(Ps - Po) (V1,max + V2,max)``: the scale of the energy in the air of a rig, J."""
    A1, A2 = math.pi * bore ** 2 / 4, math.pi * (bore ** 2 - rod ** 2) / 4
    return (Ps - Po) * (A1 * (dead_length_1 + stroke) + A2 * (dead_length_2 + stroke))


def tank_scale(model) -> float:
    """How much larger this rig's flywheel must be than §6.4's [R; docs/theory.md "the tank's size"].

    The measured tank update charges the tank with the change of the design model's storage
    estimate, which differs from the air's true storage (heat transfer, the other process) by an
    amount that grows with the air's energy, ``(Ps - Po) V``. Scaling ``E_min``, ``E_max`` and
    ``E_f0`` by it keeps the reserve the §6.4 values give the reference rig (exactly 1 there)."""
    c = model["cylinder"]
    ours = _air_capacity(c["bore"], c["rod"], c["stroke"], c["dead_length_1"], c["dead_length_2"],
                         model["supply"]["Ps"], model["ambient"]["Po"])
    return ours / _air_capacity(**REFERENCE_RIG)


def default_gains(model) -> dict[str, float]:
    """The parameter defaults of this model: §6.4's, with the tank scaled to the rig."""
    scale = tank_scale(model)
    return {k: (v * scale if k in TANK_GAINS else v) for k, v in DEFAULT_GAINS.items()}


PARAM_UNITS = {"rho": "1", "Mv": "kg", "KE": "N s/m", "KP": "N/m", "lam": "1/s", "E_min": "J", "E_max": "J",
               "E_f0": "J", "f_cutoff": "Hz", "v_tau": "s", "tau_v": "s", "tau_aw": "s", "dt": "s",
               "aw_gap": "m", "aw_speed": "m/s", "flow_margin": "1"}
# Each parameter is clamped into this range inside the C (a NaN becomes an end), so no parameter
# vector can make the controller divide by zero or return NaN. E_min/E_max/E_f0 are wide on purpose:
# a test disables the bound with E_min = -1e9.
PARAM_RANGES = {
    "rho": (0.0, 100.0), "Mv": (1e-3, 1e3), "KE": (0.0, 1e5), "KP": (0.0, 1e7), "lam": (0.0, 1e6),
    "E_min": (-1e12, 1e12), "E_max": (-1e12, 1e12), "E_f0": (-1e12, 1e12),
    "f_cutoff": (1e-3, 1e4), "v_tau": (1e-6, 1.0), "tau_v": (1e-6, 1.0), "tau_aw": (1e-6, 100.0),
    "dt": (1e-6, 1.0), "aw_gap": (1e-6, 1.0), "aw_speed": (1e-6, 100.0), "flow_margin": (0.0, 0.9),
}
DIAGNOSTICS = ("Fad", "Fad_dot", "Fa", "W_act", "W_e", "E_f", "p_x", "status", "beta", "xv", "xv_dot",
               "f", "f_dot", "discarded", "virtual_work", "u_des", "delta", "xE", "xE_dot", "xdot_f",
               "N", "Gam")
# unit and component of each vector element, for the manifest ("port": the load's interaction port,
# "actuator": the cylinder and valve, "virtual": the virtual inertia, "tank": the flywheel)
MEASUREMENT_INFO = {"x": ("m", "port"), "xdot": ("m/s", "port"), "P1": ("Pa", "actuator"), "P2": ("Pa", "actuator"),
                    "Fh": ("N", "port")}
STATE_INFO = {"xv": ("m", "virtual"), "xv_dot": ("m/s", "virtual"), "f": ("N", "port"), "f_dot": ("N/s", "port"),
              "E_f": ("J", "tank"), "W_prev": ("J", "actuator"), "Fa_prev": ("N", "actuator"), "x_prev": ("m", "port"),
              "virtual_pending": ("J", "tank"), "u_valve": ("m^2", "actuator"), "xdot_f": ("m/s", "port")}
DIAGNOSTIC_INFO = {"Fad": ("N", "actuator"), "Fad_dot": ("N/s", "actuator"), "Fa": ("N", "actuator"),
                   "W_act": ("J", "actuator"), "W_e": ("J", "actuator"), "E_f": ("J", "tank"), "p_x": ("W", "tank"),
                   "status": ("1", "controller"), "beta": ("1", "virtual"), "xv": ("m", "virtual"),
                   "xv_dot": ("m/s", "virtual"), "f": ("N", "port"), "f_dot": ("N/s", "port"),
                   "discarded": ("J", "tank"), "virtual_work": ("J", "virtual"), "u_des": ("m^2", "actuator"),
                   "delta": ("m", "actuator"), "xE": ("m", "virtual"), "xE_dot": ("m/s", "virtual"),
                   "xdot_f": ("m/s", "port"), "N": ("N/s", "actuator"), "Gam": ("N/(s m^2)", "actuator")}
# what a scenario's [controller] may set: (low, high, low_open, high_open, doc). Stricter than the
# clamps above: these are the settings a user is offered; dt is always 1/run.control_rate.
SCENARIO_GAINS = {
    "rho": (0.0, 8.0, False, False, "power amplification ratio (the seed's rigs use 2-5; 100 broke the "
            "certificate, and 10 with a 2 kN/m person and 500 Pa pressure resolution on hpa_vertical)"),
    "Mv": (0.2, 100.0, False, False, "virtual inertia (below 0.3 kg the loop limit-cycles, THEORY §6.4; 0.1 kg "
           "gave g < 0)"),
    "KE": (0.0, 1e5, False, False, "shape-velocity gain"),
    "KP": (0.0, 3e4, False, False, "shape-position gain (the shape mode stays below the valve's bandwidth; "
           "1e5 N/m with a stiff person held the tank at its reserve and 1e7 N/m broke the certificate)"),
    "lam": (0.0, 1e6, False, False, "force-error energy decay rate lambda"),
    "E_min": (0.0, 1e4, False, False, "flywheel lower bound: the reserve that absorbs one step's prediction "
              "error, at least half the model's default"),
    "E_max": (0.0, 1e4, True, False, "flywheel upper bound"),
    "E_f0": (0.0, 1e4, False, False, "initial flywheel energy"),
    "f_cutoff": (0.0, 1e4, True, False, "force filter cut-off"),
    "v_tau": (0.0, 1.0, True, False, "velocity filter time constant"),
    "tau_v": (0.0, 0.006, True, False, "valve lag of the controller's valve model (valves slower than 6 ms are "
              "outside what these gains are validated for)"),
    "tau_aw": (0.0, 100.0, True, False, "anti-windup time constant"),
    "aw_gap": (0.0, 1.0, True, False, "anti-windup: largest lead of xv over x while the valve saturates"),
    "aw_speed": (0.0, 0.5, True, False, "anti-windup: largest lead of xv' over x' while the valve saturates, "
                 "at most 0.5 m/s (a hard limit, THEORY §6.3; 1-100 m/s lifted it, and rho = 10 against a "
                 "wall on hpa_vertical gave g = -0.29 J)"),
    "flow_margin": (0.0, 0.3, False, False, "how much more air power than its design flow the true valve may "
                    "commit, per path, in the bound's prediction; a larger margin closes the valve sooner, and closing "
                    "is not free (0.4-0.9 with a 1 m/s start on hpa_vertical gave g < 0)"),
}

# a scenario's E_min is at least this fraction of the model's default (no reserve: one step's
# prediction error takes g below 0; g = -0.02 J with E_min = 0 in the hostile campaign)
RESERVE_FLOOR = 0.5

# status bits
BAD_MEASUREMENT, SATURATED, BOUND_LIMITED, DECOUPLED, INFEASIBLE, TANK_FULL = 1, 2, 4, 8, 16, 32
CORRUPTED_STATE, PARAMETER_CLAMPED = 64, 128
STATUS_BITS = {"corrupted_state": CORRUPTED_STATE, "parameter_clamped": PARAMETER_CLAMPED,
               "bad_measurement": BAD_MEASUREMENT, "saturated": SATURATED, "bound_limited": BOUND_LIMITED,
               "decoupled": DECOUPLED, "infeasible": INFEASIBLE, "tank_full": TANK_FULL}

# Halley steps of the adiabatic root inside the controller: 3 reach 5e-16 m over the controller's
# envelope (0.8-6.5 bar, |Fad| <= 600 N, 5 % beyond either end of the stroke), 2 leave 1.3e-6 m;
# the general solver's default is sized for near-vacuum chambers.
# tests/test_equilibrium.py::test_the_controller_iteration_count_is_needed_and_enough,
# tests/test_hpa.py::test_controller_root_*.
ROOT_ITERATIONS = 3
# ... of which the second and third are taken only while the step before moved the root by more than
# this (m): a step of 1e-8 m leaves an error of order 1e-21 m, and over the same envelope the worst
# error is that of the full iteration (4.7e-16 m; 1e-6 m gives 6e-14 m, above the tolerance). On the
# shipped scenarios' closed loop x_d mostly stops after one step and xbar after two (docs/performance.md).
# tests/test_equilibrium.py::test_the_controller_root_stops_early_within_the_tolerance.
ROOT_SETTLED = 1e-8
# ... and they start from one Halley step from the balance (delta = 0) where that step is nearly
# Newton's and has |z| < this (derive/equilibrium.py::adiabatic_offset): on the closed loops the first
# step then settles both roots (2.00 steps per call for the two); the proof above holds with it.
ROOT_BALANCE_START = 0.25
GAM_FLOOR = 1e-9  # kg/(m^3 s) per m^2 of opening: far below any real Gam (~1e2), only guards 0
BIG = 1e30


_SUBSONIC_SHAPES: dict[tuple, ca.Function] = {}


def subsonic_shape(gamma, r_lam) -> ca.Function:
    """``t -> p(t)``, the design valve's subsonic polynomial (derive/valve.py::subsonic_polynomial),
    as one CasADi function the emitted C calls (``never_inline``: its coefficients are in the
    firmware once, not at each of the step's flux evaluations); inlined where the functions are
    built inside ``equilibrium.inlined_steps`` (the benchmark's CasADi comparators). One per valve
    law, so a leg's cylinders on one law call one helper."""
    inline = equilibrium.steps_inlined()
    key = (gamma, r_lam, inline)
    if key not in _SUBSONIC_SHAPES:
        t = ca.SX.sym("t")
        _, _, a = valve.subsonic_polynomial(gamma, r_lam)
        _SUBSONIC_SHAPES[key] = ca.Function("subsonic_shape", [t], [valve.split_horner(list(a), t)],
                                            {} if inline else {"never_inline": True})
    return _SUBSONIC_SHAPES[key]


class Design:
    """The controller's design model, with the model file's numbers as floats and sympy laws as SX."""

    def __init__(self, model):
        self.process = model.design_process
        gas = Gas.from_model(model)
        cyl = Cylinder.from_model(model)
        self.gas, self.cyl = gas, cyl
        f = float
        self.R, self.gamma = f(gas.R), f(gas.gamma)
        self.Po, self.To = f(gas.Po), f(gas.To)
        self.Ps, self.Ts = f(exact(model["supply"]["Ps"])), f(exact(model["supply"]["Ts"]))
        self.A1, self.A2, self.Ap = f(cyl.A1), f(cyl.A2), f(cyl.Ap)
        self.L1o, self.L2o, self.stroke = f(cyl.L1o), f(cyl.L2o), f(cyl.stroke)
        self.M = f(exact(model["load"]["mass"]))
        self.g_x = f(model["load"].get("gravity_x", 0.0))
        self.u_max = f(exact(model["valve"]["u_max"]))
        self.n = 1.0 if self.process == "isothermal" else self.gamma
        r_lam = exact(model["valve"]["laminar_ratio"])
        Pu, Pd, Tu, P, zz = sp.symbols("Pu Pd Tu P z", real=True)
        sx = {s: ca.SX.sym(str(s)) for s in (Pu, Pd, Tu, P, zz)}

        def function(name, args, expr, functions=None):
            out = Translator({a: sx[a] for a in args}, functions)(expr)
            return ca.Function(name, [sx[a] for a in args], [out])

        n_exact = sp.Integer(1) if self.process == "isothermal" else gas.gamma
        polynomial = sp.Function("subsonic_shape")
        self.flux = function("flux", (Pu, Pd, Tu), valve.mass_flux(Pu, Pd, Tu, gas, r_lam, fit_ratio=r_lam,
                                                                  polynomial=polynomial),
                             {"subsonic_shape": subsonic_shape(gas.gamma, r_lam)})
        self.temperature = function("T", (P,), chamber.temperature(P, self.process, gas) + 0 * P)
        self.K = function("K", (zz,), divided.force_quotient(zz, n_exact))
        self.g = function("g", (zz,), divided.energy_quotient(zz, n_exact))
        self.H = function("H", (zz,), divided.effort_quotient(zz, n_exact))

    def offset(self, x, P1, P2, G):
        """``delta = x_d - x`` where the actuator with its current masses gives ``Po Ap + F = G``."""
        return equilibrium.equilibrium_offset(x, P1, P2, G, self.cyl, self.process, self.gas,
                                              iterations=ROOT_ITERATIONS, settled=ROOT_SETTLED,
                                              balance_start=ROOT_BALANCE_START)

    def path_fluxes(self, P1, P2, T1, T2, opening_sign_positive):
        """``(Psi1, Psi2)`` of the paths the 5/3 valve connects, >= 0 for normal pressures.

        Supply paths use the equivalent model flow ``(Ts/T_i) Psi(Ps, P_i, Ts)`` (THEORY §6.2), which
        is the plain design flow for the isothermal model (``T_i = To = Ts``)."""
        if opening_sign_positive:
            return (self.Ts / T1) * self.flux(self.Ps, P1, self.Ts), self.flux(P2, self.Po, T2)
        return self.flux(P1, self.Po, T1), (self.Ts / T2) * self.flux(self.Ps, P2, self.Ts)


def _design_flows(d: Design, P1, P2, u):
    T1, T2 = d.temperature(P1), d.temperature(P2)
    p1, p2 = d.path_fluxes(P1, P2, T1, T2, True)
    m1, m2 = d.path_fluxes(P1, P2, T1, T2, False)
    positive = u >= 0
    psi1 = ca.if_else(positive, p1, m1)
    psi2 = ca.if_else(positive, p2, m2)
    return psi1 * u, -psi2 * u


def _stage1(d: Design, xE, xE_dot, f, f_dot, Fa, prm):
    """``Fad`` and its derivative along the design model (CasADi jtimes) [THEORY §6.1]."""
    ME = d.M * prm["Mv"] / (d.M + prm["Mv"])
    c = ME * (1.0 / d.M - prm["rho"] / prm["Mv"])
    q = ca.SX.sym("q", 3)  # (xE, xE', f)
    gains = ca.SX.sym("gains", 3)  # (c, KE, KP)
    fad = -gains[0] * q[2] - gains[1] * q[1] - gains[2] * q[0]
    qdot = ca.SX.sym("qdot", 3)
    stage1 = ca.Function("stage1", [q, qdot, gains], [fad, ca.jtimes(fad, q, qdot)])
    xE_ddot = (Fa + c * f) / ME  # the design model's shape dynamics with Fe = 0
    if d.g_x:
        xE_ddot = xE_ddot + d.g_x
    Fad, Fad_dot = stage1(ca.vertcat(xE, xE_dot, f), ca.vertcat(xE_dot, xE_ddot, f_dot),
                          ca.vertcat(c, prm["KE"], prm["KP"]))
    if d.g_x:  # the weight the shape dynamics carries (constant: Fad' unchanged); skipped when horizontal
        Fad = Fad - ME * d.g_x
    return Fad, Fad_dot


def _committed_power(cmd, u_valve, g_plus, g_minus, alpha, hold, lag_ratio):
    """Air power of one step at command ``cmd`` plus, spread over the step, the energy the lagging
    valve still delivers after it (closing exponentially from where the step leaves it).

    The mean opening over the step is ``(1 - alpha) cmd + alpha u_v`` and the opening at its end
    ``(1 - hold) cmd + hold u_v``; the tail delivers ``gamma1 u_end tau_v``. With a constant
    ``gamma1`` the total is ``gamma1 (cmd dt + u_v tau_v)``: the step's own energy and everything
    the open valve has committed. ``lag_ratio = tau_v/dt``."""
    mean = (1 - alpha) * cmd + alpha * u_valve
    end = (1 - hold) * cmd + hold * u_valve
    return (ca.if_else(mean >= 0, g_plus, g_minus) * mean
            + lag_ratio * ca.if_else(end >= 0, g_plus, g_minus) * end)


def _curvature_power(cmd, u_valve, psi_plus, psi_minus, curvature, alpha, hold, lag_ratio, dt):
    """Upper bound, per step, on the energy the committed air adds beyond its first-order value
    ``Phi_i dm_i`` [R; docs/theory.md "The bound's flow margin"].

    Chamber ``i`` receives or loses ``dm_i = psi_i (|mean| dt + |end| tau_v)`` (each opening on its
    own branch); the effort ``Phi_i`` changes by at most ``gamma R T_i/m_i`` per unit of mass
    (isothermal ``R T ln(P/Pbar)``, the adiabatic one by ``gamma``), and by at most twice that while
    an outflow takes at most half the chamber's mass, so the excess is at most
    ``curvature_i dm_i^2`` with ``curvature_i = gamma (R T_i)^2/(P_i V_i)``: convex in ``cmd``."""
    mean = (1 - alpha) * cmd + alpha * u_valve
    end = (1 - hold) * cmd + hold * u_valve
    total = 0
    for i in range(2):
        dm = (ca.if_else(mean >= 0, psi_plus[i], psi_minus[i]) * ca.fabs(mean)
              + lag_ratio * ca.if_else(end >= 0, psi_plus[i], psi_minus[i]) * ca.fabs(end)) * dt
        total = total + curvature[i] * dm * dm
    return total / dt


def _closest_feasible(target, rhs, power, kinks, u_max, breakpoints: bool = False):
    """Command in ``[-u_max, u_max]`` closest to ``target`` with ``power(cmd) <= rhs``, where ``power``
    is convex on each piece between ``kinks`` (where the mean and the end-of-step openings change sign).

    On each piece between the kinks the chord of ``power`` lies on or above it (convexity), so the
    chord's feasible set, found exactly, is a feasible subset (conservative inside a piece; the
    target as a fourth breakpoint made the adiabatic firmware 492 B too large for 16 KB).
    Returns ``(cmd, feasible)``, and with ``breakpoints`` also the commands and powers it tried."""
    def clamp(v):
        return ca.fmin(ca.fmax(v, -u_max), u_max)

    a, b = clamp(kinks[0]), clamp(kinks[1])
    points = [-u_max, ca.fmin(a, b), ca.fmax(a, b), u_max]
    values = [power(p) for p in points]
    best, best_dist = ca.SX(0.0), ca.SX(BIG)
    for lo, hi, p_lo, p_hi in zip(points[:-1], points[1:], values[:-1], values[1:]):
        width = hi - lo
        slope = ca.if_else(width > 1e-15 * u_max, (p_hi - p_lo) / ca.fmax(width, 1e-300), 0.0)
        # on [lo, hi]: chord(c) = p_lo + slope (c - lo) <= rhs
        limit = lo + (rhs - p_lo) / ca.if_else(ca.fabs(slope) > 0, slope, 1.0)
        lo2 = ca.if_else(slope < 0, ca.fmax(lo, limit), lo)
        hi2 = ca.if_else(slope > 0, ca.fmin(hi, limit), hi)
        empty = ca.logic_or(lo2 > hi2, ca.logic_and(slope == 0, p_lo > rhs))
        point = ca.fmin(ca.fmax(target, lo2), hi2)
        dist = ca.if_else(empty, BIG, ca.fabs(point - target))
        better = dist < best_dist
        best = ca.if_else(better, point, best)
        best_dist = ca.if_else(better, dist, best_dist)
    if breakpoints:
        return best, best_dist < BIG, (points, values)
    return best, best_dist < BIG


def _best_credit(points, values):
    """``(cmd, power)`` of the breakpoint with the least predicted power (the most negative: the most
    the valve returns to the tank; docs/theory.md, the flywheel bound item 5)."""
    best_cmd, best_power = points[0], values[0]
    for cmd, power in zip(points[1:], values[1:]):
        better = power < best_power
        best_cmd = ca.if_else(better, cmd, best_cmd)
        best_power = ca.if_else(better, power, best_power)
    return best_cmd, best_power


def _measurement_ok(d: Design, m):
    L = d.stroke
    checks = [
        ca.logic_and(m["x"] >= -0.05 * L, m["x"] <= 1.05 * L),
        ca.fabs(m["xdot"]) <= 10.0,
        ca.logic_and(m["P1"] >= 1e3, m["P1"] <= 1e7),
        ca.logic_and(m["P2"] >= 1e3, m["P2"] <= 1e7),
        ca.fabs(m["Fh"]) <= 1e4,
    ]
    ok = checks[0]
    for c in checks[1:]:
        ok = ca.logic_and(ok, c)
    return ok  # every comparison is false for NaN


def _safe_measurements(d: Design, m, ok):
    safe = {"x": 0.5 * d.stroke, "xdot": 0.0, "P1": 2e5, "P2": 2e5, "Fh": 0.0}
    return {k: ca.if_else(ok, m[k], safe[k]) for k in MEASUREMENTS}


def _actuator_energy(d: Design, x, P1, P2):
    """``W_act`` and the port efforts ``Phi_i`` relative to the equilibrium ``xbar`` [THEORY §4.2]."""
    y1, y2 = d.L1o + x, d.L2o - x
    iy1, iy2 = 1 / y1, 1 / y2  # once: every z_i and per-length term multiplies (the root shares them)
    a, b = P1 * d.A1, P2 * d.A2
    dbar = d.offset(x, P1, P2, d.Po * d.Ap)
    z1, z2 = dbar * iy1, -dbar * iy2
    W = dbar * (a * d.g(z1) - b * d.g(z2))
    T1, T2 = d.temperature(P1), d.temperature(P2)
    Phi1 = d.R * T1 * z1 * d.H(z1)
    Phi2 = d.R * T2 * z2 * d.H(z2)
    return W, Phi1, Phi2


REINIT_MARKER = -1.0  # J: a W_prev no valid state has (W_act >= 0): "re-initialise at the next good measurement"


def _state_ok(d: Design, s, prm):
    """Every state element finite and in the range a valid state can have (comparisons are false
    for NaN); the tank at most E_max, because the update clips it there and a larger one would let
    the bound release energy nobody put in."""
    big = 1.0 + 2.0 * d.stroke

    def within(v, lo, hi):
        return ca.logic_and(v >= lo, v <= hi)

    checks = [
        within(s["xv"], -big, big), within(s["x_prev"], -big, big),
        ca.fabs(s["xv_dot"]) <= 100.0, ca.fabs(s["xdot_f"]) <= 100.0,
        ca.fabs(s["f"]) <= 1e5, ca.fabs(s["f_dot"]) <= 1e9, ca.fabs(s["Fa_prev"]) <= 1e7,
        within(s["E_f"], -1e12, prm["E_max"] + 1e-9 * ca.fabs(prm["E_max"]) + 1e-12),
        within(s["W_prev"], 0.5 * REINIT_MARKER, 1e9), ca.fabs(s["virtual_pending"]) <= 1e6,
        ca.fabs(s["u_valve"]) <= 2.0 * d.u_max,
    ]
    ok = checks[0]
    for c in checks[1:]:
        ok = ca.logic_and(ok, c)
    return ok


def _step(d: Design, s_raw, m_raw, prm, direct_first: bool = True):
    ok = _measurement_ok(d, m_raw)
    m = _safe_measurements(d, m_raw, ok)
    x, xdot, P1, P2, Fh = (m[k] for k in MEASUREMENTS)
    dt = prm["dt"]
    a, b = P1 * d.A1, P2 * d.A2
    Fa = a - b - d.Po * d.Ap
    T1, T2 = d.temperature(P1), d.temperature(P2)
    y1, y2 = d.L1o + x, d.L2o - x
    W, Phi1, Phi2 = _actuator_energy(d, x, P1, P2)

    # a corrupted state (NaN, Inf, out of range: a memory fault, a bad write) is replaced by the
    # state controller_init would give at this measurement, the valve closes and status bit 64 is
    # set; the tank keeps a valid value, else it is emptied (a tank refilled from nothing would
    # create energy). With a bad measurement too, the state says "re-initialise" (W_prev marker).
    state_ok = _state_ok(d, s_raw, prm)
    tank_ok = ca.logic_and(s_raw["E_f"] >= -1e12, s_raw["E_f"] <= prm["E_max"])
    reinit = {"xv": x, "xv_dot": xdot, "f": Fh, "f_dot": 0.0, "E_f": ca.if_else(tank_ok, s_raw["E_f"], 0.0),
              "W_prev": ca.if_else(ok, W, REINIT_MARKER), "Fa_prev": Fa, "x_prev": x, "virtual_pending": 0.0,
              "u_valve": 0.0, "xdot_f": xdot}
    s = {k: ca.if_else(state_ok, s_raw[k], reinit[k]) for k in STATE}

    # flywheel: measured, telescoping update for the last interval (THEORY §6.3 item 1)
    tank_raw = s["E_f"] - (W - s["W_prev"]) - 0.5 * (Fa + s["Fa_prev"]) * (x - s["x_prev"]) + s["virtual_pending"]
    E_f = ca.fmin(tank_raw, prm["E_max"])
    dropped_by_tank = ca.fmax(tank_raw - prm["E_max"], 0.0)

    # filters: critically damped force filter, exact for Fh held over the step; first-order velocity
    w = 2 * math.pi * prm["f_cutoff"]
    decay = ca.exp(-w * dt)
    e0 = s["f"] - Fh
    slope = s["f_dot"] + w * e0
    f = Fh + (e0 + slope * dt) * decay
    f_dot = (s["f_dot"] - w * slope * dt) * decay
    xdot_f = s["xdot_f"] + (1 - ca.exp(-dt / prm["v_tau"])) * (xdot - s["xdot_f"])

    # stage 1
    xv, xv_dot = s["xv"], s["xv_dot"]
    xE, xE_dot = x - xv, xdot_f - xv_dot
    Fad, Fad_dot = _stage1(d, xE, xE_dot, f, f_dot, Fa, prm)

    # stage 2, divided by delta = x_d - x
    delta = d.offset(x, P1, P2, d.Po * d.Ap + Fad)
    iy1, iy2 = 1 / y1, 1 / y2
    z1, z2 = delta * iy1, -delta * iy2
    k_d = a * d.K(z1) * iy1 + b * d.K(z2) * iy2
    w_d = a * d.g(z1) - b * d.g(z2)
    W_e = delta * w_d
    H1, H2 = d.H(z1), d.H(z2)
    fp1, fp2 = d.path_fluxes(P1, P2, T1, T2, True)
    fm1, fm2 = d.path_fluxes(P1, P2, T1, T2, False)
    gam_plus = fp1 * d.R * T1 * H1 * iy1 + fp2 * d.R * T2 * H2 * iy2
    gam_minus = fm1 * d.R * T1 * H1 * iy1 + fm2 * d.R * T2 * H2 * iy2
    N = k_d * xv_dot + Fad_dot - prm["lam"] * w_d
    Gam = ca.fmax(ca.if_else(N >= 0, gam_plus, gam_minus), GAM_FLOOR)
    u_raw = N / Gam
    u_des = ca.fmin(ca.fmax(u_raw, -d.u_max), d.u_max)
    saturated = ca.fabs(u_raw) > d.u_max

    # bound on the energy the valve delivers for this command, lag tail included (THEORY §6.3
    # item 2, extended: see docs/theory.md "The flywheel bound and the valve lag")
    hold = ca.exp(-dt / prm["tau_v"])
    alpha = prm["tau_v"] / dt * (1 - hold)  # weight of the present valve opening in the step mean
    lag_ratio = prm["tau_v"] / dt
    u_valve = s["u_valve"]
    g1_plus = fp1 * Phi1 - fp2 * Phi2  # gamma1 on each branch: air power per unit opening
    g1_minus = fm1 * Phi1 - fm2 * Phi2
    # the same, robust to a true valve that commits up to (1 + flow_margin) times the design flow on
    # each path (its W-raising part grows, its W-lowering part shrinks), plus the convex excess of the
    # committed mass (docs/theory.md "The bound's flow margin")
    margin = prm["flow_margin"]
    r_plus = g1_plus + margin * (ca.fabs(fp1 * Phi1) + ca.fabs(fp2 * Phi2))
    r_minus = g1_minus - margin * (ca.fabs(fm1 * Phi1) + ca.fabs(fm2 * Phi2))
    scale = (1 + margin) ** 2 * d.gamma
    curvature = (scale * (d.R * T1) ** 2 / ca.fmax(P1 * d.A1 * y1, 1e-12),
                 scale * (d.R * T2) ** 2 / ca.fmax(P2 * d.A2 * y2, 1e-12))

    def power(cmd):
        return (_committed_power(cmd, u_valve, r_plus, r_minus, alpha, hold, lag_ratio)
                + _curvature_power(cmd, u_valve, (fp1, fp2), (fm1, fm2), curvature, alpha, hold, lag_ratio, dt))

    kinks = (-alpha * u_valve / (1 - alpha), -hold * u_valve / (1 - hold))  # mean / end opening = 0
    avail = (E_f - prm["E_min"]) / dt
    # the virtual exchange the tank will be credited with is beta Fa (xv_{k+1} - xv_k)/dt, i.e. at
    # the trapezoidal mid-step virtual velocity, not at xv'_k (they differ by dt Fa/(2 Mv), which
    # dominates the prediction error for a light virtual inertia)
    xv_dot_mid = xv_dot + 0.5 * dt * (prm["rho"] * f - Fa) / prm["Mv"]
    rhs_1 = avail + Fa * xv_dot_mid
    cmd_1, feasible_1 = _closest_feasible(u_des, rhs_1, power, kinks, d.u_max)
    cmd_0, feasible_0, tried = _closest_feasible(u_des, avail, power, kinks, d.u_max, breakpoints=True)
    beta = ca.if_else(feasible_1, 1.0, 0.0)
    # neither (tank below its reserve), virtual decoupled: the command the bound predicts to return
    # the most energy to the tank, if it returns any (an exhaust: closing is not free, a closed
    # chamber that a load compresses still drains the tank, docs/theory.md, the flywheel bound
    # item 5); else close the valve. Never a command that draws energy with the reserve gone.
    credit_cmd, credit_power = _best_credit(*tried)
    u_cmd = ca.if_else(feasible_1, cmd_1, ca.if_else(feasible_0, cmd_0, ca.if_else(credit_power < 0, credit_cmd, 0.0)))
    # the desired command itself within the bound (the usual step): the search is skipped; every
    # value it feeds is a select on this one condition, emitted as one ``if``/``else`` block
    # (``direct_first=False``: the search alone, tests/test_hpa.py's reference)
    if direct_first:
        direct = power(u_des) <= rhs_1
        u_cmd, beta = ca.if_else(direct, u_des, u_cmd), ca.if_else(direct, 1.0, beta)
        feasible_0 = ca.if_else(direct, 1.0, feasible_0) != 0  # only read when beta < 1
    limited = ca.logic_and(beta == 1, ca.fabs(u_cmd - u_des) > 1e-15 * d.u_max)  # cmd_1 when beta = 1
    mean = (1 - alpha) * u_cmd + alpha * u_valve
    p_x = ca.if_else(mean >= 0, g1_plus, g1_minus) * mean - beta * Fa * xv_dot_mid

    # virtual inertia (trapezoidal, so its kinetic energy changes by exactly (rho f - beta Fa) dxv)
    xv_dot_next = xv_dot + dt * (prm["rho"] * f - beta * Fa) / prm["Mv"]
    xv_moved = xv + dt * (xv_dot + xv_dot_next) / 2
    dxv = xv_moved - xv
    virtual_pending = beta * Fa * dxv
    virtual_work = prm["rho"] * f * dxv

    # anti-windup while the valve saturates or the bound acts (THEORY §6.3 item 3): the spec's pull
    # towards the measured motion, plus a hard limit on how far the virtual state may lead it
    # (|xv - x| <= aw_gap, |xv' - x'| <= aw_speed), because under a sustained saturating drive
    # rho f/Mv outruns any pull rate. Both only move xv (not in S) or shrink |xv'| (passive).
    windup = ca.logic_or(ca.logic_or(saturated, limited), beta < 1)
    pull = dt / prm["tau_aw"]
    xv_pulled = xv_moved + pull * (x - xv_moved)
    xv_next = ca.if_else(windup, ca.fmin(ca.fmax(xv_pulled, x - prm["aw_gap"]), x + prm["aw_gap"]), xv_moved)
    candidate = xv_dot_next + pull * (xdot_f - xv_dot_next)
    candidate = ca.fmin(ca.fmax(candidate, xdot_f - prm["aw_speed"]), xdot_f + prm["aw_speed"])
    speed = ca.fabs(xv_dot_next)
    candidate = ca.fmin(ca.fmax(candidate, -speed), speed)  # never increase |xv'|
    xv_dot_final = ca.if_else(windup, candidate, xv_dot_next)
    dropped_by_windup = 0.5 * prm["Mv"] * (xv_dot_next ** 2 - xv_dot_final ** 2)

    u = ca.if_else(ca.logic_and(ok, state_ok), u_cmd, 0.0)
    next_state = {
        "xv": xv_next, "xv_dot": xv_dot_final, "f": f, "f_dot": f_dot, "E_f": E_f, "W_prev": W,
        "Fa_prev": Fa, "x_prev": x, "virtual_pending": virtual_pending,
        "u_valve": u + (u_valve - u) * hold, "xdot_f": xdot_f,
    }
    held = dict(s)
    held["u_valve"] = u_valve * hold  # valve closing from where it is
    state_out = ca.vertcat(*[ca.if_else(state_ok, ca.if_else(ok, next_state[k], held[k]), reinit[k]) for k in STATE])
    meas_ok = ok
    ok = ca.logic_and(ok, state_ok)  # the diagnostics and status bits below are those of a normal step
    status = (ca.if_else(state_ok, 0, CORRUPTED_STATE) + ca.if_else(prm["_clamped"], PARAMETER_CLAMPED, 0)
              + ca.if_else(meas_ok, 0, BAD_MEASUREMENT) + ca.if_else(ca.logic_and(ok, saturated), SATURATED, 0)
              + ca.if_else(ca.logic_and(ok, limited), BOUND_LIMITED, 0)
              + ca.if_else(ca.logic_and(ok, ca.logic_and(beta < 1, feasible_0)), DECOUPLED, 0)
              + ca.if_else(ca.logic_and(ok, ca.logic_and(beta < 1, ca.logic_not(feasible_0))), INFEASIBLE, 0)
              + ca.if_else(ca.logic_and(ok, tank_raw > prm["E_max"]), TANK_FULL, 0))
    diag = {
        "Fad": Fad, "Fad_dot": Fad_dot, "Fa": Fa, "W_act": W, "W_e": W_e, "E_f": E_f, "p_x": p_x,
        "status": status, "beta": beta, "xv": xv_next, "xv_dot": xv_dot_final, "f": f, "f_dot": f_dot,
        "discarded": dropped_by_tank + dropped_by_windup, "virtual_work": virtual_work, "u_des": u_des,
        "delta": delta, "xE": xE, "xE_dot": xE_dot, "xdot_f": xdot_f, "N": N, "Gam": Gam,
    }
    diag_out = ca.vertcat(*[diag[k] if k == "status" else ca.if_else(ok, diag[k], 0.0) for k in DIAGNOSTICS])
    return u, state_out, diag_out


def _init(d: Design, m_raw, prm):
    ok = _measurement_ok(d, m_raw)
    m = _safe_measurements(d, m_raw, ok)
    W, _, _ = _actuator_energy(d, m["x"], m["P1"], m["P2"])
    Fa = m["P1"] * d.A1 - m["P2"] * d.A2 - d.Po * d.Ap
    init = {"xv": m["x"], "xv_dot": m["xdot"], "f": m["Fh"], "f_dot": 0.0, "E_f": prm["E_f0"], "W_prev": W,
            "Fa_prev": Fa, "x_prev": m["x"], "virtual_pending": 0.0, "u_valve": 0.0, "xdot_f": m["xdot"]}
    return ca.vertcat(*[ca.SX(init[k]) if isinstance(init[k], float) else init[k] for k in STATE])


def _command_function(model):
    """``signal(u)`` of derive/command.py as a CasADi function (the identity for an area command)."""
    if model["command"]["kind"] == "area":
        return lambda u: u
    u = sp.Symbol("u", real=True)
    u_sx = ca.SX.sym("u")
    return ca.Function("signal", [u_sx], [Translator({u: u_sx})(command.signal_of_area(u, model))])


def _unpack(vec, names):
    return {n: vec[i] for i, n in enumerate(names)}


def clamped_parameters(vec, ranges: dict[str, tuple[float, float]]) -> dict:
    """The parameter vector by name (the order of ``ranges``), each clamped into its ``(lo, hi)``
    (emitted as selects: a NaN goes to an end); ``_clamped`` is true when any was outside its range
    or NaN, which sets status bit 128 (every family's controller; tests/test_faults.py).

    The test is ``sum |clamped - raw| != 0``: a difference of two doubles is zero only when they
    are equal (gradual underflow), a sum of non-negative terms only when every term is, and a NaN
    makes it NaN (not equal to zero). It is one subtraction, ``fabs`` and addition per parameter,
    beside each clamp, where a comparison per parameter and an ``or`` chain kept every raw value
    live to the end (docs/performance.md, fifth round)."""
    out, moved = {}, ca.SX(0)
    for i, (n, (lo, hi)) in enumerate(ranges.items()):
        out[n] = ca.fmin(ca.fmax(vec[i], lo), hi)
        moved = moved + ca.fabs(out[n] - vec[i])
    out["_clamped"] = moved != 0
    return out


def _parameters(vec):
    """The parameter vector by name, each clamped into :data:`PARAM_RANGES` (:func:`clamped_parameters`)."""
    return clamped_parameters(vec, {n: PARAM_RANGES[n] for n in DEFAULT_GAINS})


def _components(model, info: dict, names) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """Units and component names of ``names``: 'port' is the load's port, 'actuator' the actuator's name."""
    rig_names = {"port": model["load"]["name"], "actuator": model.actuator if hasattr(model, "actuator")
                 else "actuator"}
    return (tuple(info[n][0] for n in names), tuple(rig_names.get(info[n][1], info[n][1]) for n in names))


def describe(model) -> dict:
    """The controller's part of the manifest's ``system`` block: its scenario keys, the co-ordinated
    pairs and force scaling the metrics report, and the terms of its energy bookkeeping
    (THEORY §6.3; runtime/simulate.py sums them by name)."""
    port = model["load"]["name"]
    reserve = default_gains(model)["E_min"]
    return {
        "family": "amplifier",
        "controller_keys": [{"key": k, "unit": PARAM_UNITS[k], "doc": doc, "low": RESERVE_FLOOR * reserve
                             if k == "E_min" else lo, "high": hi, "low_open": lo_open, "high_open": hi_open,
                             "target": k} for k, (lo, hi, lo_open, hi_open, doc) in SCENARIO_GAINS.items()],
        "control_period": "dt",
        "coordination": [{"name": port, "position": ["x", "xv"], "velocity": ["xdot", "xv_dot"]}],
        "force_scaling": [{"name": port, "actual": "Fa", "reference": "Fh_true", "gain": "rho"}],  # the true force, not the sensed
        "status_bits": STATUS_BITS,
        "energy": {
            # storage beyond the plant's: the virtual inertia and the air (controller's estimate)
            "storage": [{"kinetic": "xv_dot", "mass": "Mv"}, {"diag": "W_act", "initial": "W_prev"}],
            # tank: the flywheel plus the exchange booked at the next call
            "tank": [{"diag": "E_f", "initial": "E_f"}, {"state": "virtual_pending", "initial": "virtual_pending"}],
            "supply": [{"sum": "virtual_work"}],
            "dissipated": [{"sum": "discarded"}],
            "bounds": {"low": "E_min", "high": "E_max", "initial": "E_f0"},
        },
    }


def functions(model) -> list:
    d = Design(model)
    state_port = Port("state", "mixed", "controller state (see elements)", elements=STATE,
                      **dict(zip(("units", "components"), _components(model, STATE_INFO, STATE))))
    meas_port = Port("meas", "mixed", "sensed x [m], xdot [m/s], P1, P2 [Pa], Fh [N]", elements=MEASUREMENTS,
                     **dict(zip(("units", "components"), _components(model, MEASUREMENT_INFO, MEASUREMENTS))))
    params_port = Port("params", "mixed", "gains and rates; units: " +
                       ", ".join(f"{k} [{PARAM_UNITS[k]}]" for k in DEFAULT_GAINS),
                       elements=tuple(DEFAULT_GAINS), defaults=tuple(default_gains(model).values()),
                       units=tuple(PARAM_UNITS[k] for k in DEFAULT_GAINS),
                       components=tuple("controller" for _ in DEFAULT_GAINS))
    diag_units, diag_components = _components(model, DIAGNOSTIC_INFO, DIAGNOSTICS)
    signal_of_area = _command_function(model)

    def step(sx):
        u, nxt, diag = _step(d, _unpack(sx["state"], STATE), _unpack(sx["meas"], MEASUREMENTS),
                             _parameters(sx["params"]))
        return {"u": u, "next_state": nxt, "diag": diag, "command": signal_of_area(u)}

    def init(sx):
        return {"state": _init(d, _unpack(sx["meas"], MEASUREMENTS), _parameters(sx["params"]))}

    def flows(sx):
        m1, m2 = _design_flows(d, sx["P1"], sx["P2"], sx["u"])
        return {"mdot1": m1, "mdot2": m2}

    return [
        FunctionSpec(
            name="controller_init", doc="initial controller state from the first measurement",
            source="[R] THEORY §6.3; tests/test_hpa.py",
            inputs=[meas_port, params_port], outputs=[state_port], casadi_outputs=init),
        FunctionSpec(
            name="controller_step", doc="one fixed-step update of the passive amplifier controller",
            source="[R] THEORY §6.1-6.3; tests/test_hpa.py (Lyapunov identity), tests/test_passivity.py",
            inputs=[state_port, meas_port, params_port],
            outputs=[Port("u", "m^2", "valve command (signed effective area)"),
                     Port("next_state", "mixed", "state for the next call", elements=STATE,
                          units=state_port.units, components=state_port.components),
                     Port("diag", "mixed", "diagnostics; status bits " +
                          ", ".join(f"{v}={k}" for k, v in STATUS_BITS.items()), elements=DIAGNOSTICS,
                          units=diag_units, components=diag_components),
                     Port("command", command.signal_unit(model),
                          f"valve signal that opens u ({model['command']['kind']} map, derive/command.py)")],
            casadi_outputs=step),
        FunctionSpec(
            name="design_flows", doc="chamber inflows of the controller's design flow model (what stage 2 inverts)",
            source="[S 3.83-3.84]; adiabatic equivalent supply flow [R] THEORY §6.2",
            inputs=[Port("P1", "Pa", "chamber 1 pressure"), Port("P2", "Pa", "chamber 2 pressure"),
                    Port("u", "m^2", "signed valve opening")],
            outputs=[Port("mdot1", "kg/s", "inflow into chamber 1"), Port("mdot2", "kg/s", "inflow into chamber 2")],
            casadi_outputs=flows),
    ]
