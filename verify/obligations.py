"""THEORY §11 obligations 2-5: the storage functions, their rate laws and their quadratures; and
§4.3 by optimal control (issue 13, verify/optimal_control.py).

One place for the checks that both the tests (tests/test_energy*.py, tests/test_equilibrium.py)
and ``pneupass check`` run. Each check returns an :class:`Outcome` with its worst residual and
the tolerance it is held to. Numerical checks evaluate the **generated C** (double); the
symbolic ones prove in sympy that THEORY's printed forms, the rate laws and the forms
derive/energy.py emits agree. The references here are written from THEORY's printed formulas
(process curves, force balance, work integrals), not from derive/energy.py's rearranged forms.

    check_model("hpa_iso") -> list[Outcome]
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable

import mpmath
import numpy as np
import sympy as sp

from runtime.library import load
from runtime.paths import MODELS_DIR


@dataclass
class Outcome:
    obligation: str  # THEORY §11 item and what is checked
    model: str
    passed: bool
    worst: float  # worst residual, in `unit`
    tolerance: float
    unit: str
    detail: str = ""
    seconds: float = 0.0


# ---------------------------------------------------------------------------------------------
# the model's numbers and the printed-form references

@dataclass
class Context:
    name: str
    process: str
    R: float
    gamma: float
    Po: float
    To: float
    Ps: float
    A1: float
    A2: float
    L1o: float
    L2o: float
    stroke: float
    c: object = field(repr=False, default=None)  # the compiled generated C (double)

    @property
    def n(self) -> float:
        return 1.0 if self.process == "isothermal" else self.gamma

    @property
    def Ap(self) -> float:
        return self.A1 - self.A2

    @property
    def Cv(self) -> float:
        return self.R / (self.gamma - 1)

    @property
    def Cp(self) -> float:
        return self.gamma * self.R / (self.gamma - 1)

    def temperature(self, P):
        """On the process curve through ``(Po, To)`` [THEORY §3.1]."""
        if self.process == "isothermal":
            return np.full_like(np.asarray(P, dtype=float), self.To)
        return self.To * (np.asarray(P) / self.Po) ** ((self.gamma - 1) / self.gamma)

    def pressure_of_mass(self, m, V):
        """``P`` of mass ``m`` in volume ``V`` on the process curve [S 3.76-3.82]."""
        if self.process == "isothermal":
            return m * self.R * self.To / V
        return self.Po * (m * self.R * self.To / (self.Po * V)) ** self.gamma


@lru_cache(maxsize=None)
def context(name: str) -> Context:
    from derive.actuator import Cylinder
    from derive.modelfile import load_model

    model = load_model(MODELS_DIR / f"{name}.toml")
    cyl = Cylinder.from_model(model)
    return Context(name=name, process=model.design_process, R=model["gas"]["R"], gamma=model["gas"]["gamma"],
                   Po=model["ambient"]["Po"], To=model["ambient"]["To"], Ps=model["supply"]["Ps"],
                   A1=float(cyl.A1), A2=float(cyl.A2), L1o=float(cyl.L1o), L2o=float(cyl.L2o),
                   stroke=float(cyl.stroke), c=load(name, "double"))


def force_balance_root(ctx: Context, x, P1, P2, G, n=None, iterations: int = 64):
    """Root ``chi`` of ``P1 (V1(x)/V1(chi))^n A1 - P2 (V2(x)/V2(chi))^n A2 = G`` by bisection (vectorised).

    The printed force balance [S 3.85, 3.90-3.91]; its left side falls strictly on the open
    stroke, so halving the bracket ``(-L1o, L2o)`` 64 times reaches the double resolution.
    """
    n = ctx.n if n is None else n
    x, P1, P2, G = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, P1, P2, G)))
    lo = np.full(x.shape, -ctx.L1o)
    hi = np.full(x.shape, ctx.L2o)
    y1, y2 = ctx.L1o + x, ctx.L2o - x
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            force = P1 * ctx.A1 * (y1 / (ctx.L1o + mid)) ** n - P2 * ctx.A2 * (y2 / (ctx.L2o - mid)) ** n
        left = force > G  # force still too large: the root lies right of mid
        lo = np.where(left, mid, lo)
        hi = np.where(left, hi, mid)
    return 0.5 * (lo + hi)


def envelope_grid(ctx: Context, n_p: int = 25, n_x: int = 25, forces: int = 0, p_min: float | None = None):
    """Dense grid of ``(x, P1, P2[, Fad])``: pressures log-spaced from near vacuum to ``Ps``, the whole
    stroke with both ends, forces evenly over ``+-F_max`` (THEORY §4.2; derive/equilibrium.py's ENVELOPE)."""
    from derive.equilibrium import ENVELOPE

    p_min = ENVELOPE["P_min"] if p_min is None else p_min
    P = np.geomspace(p_min, ENVELOPE["P_max_over_Ps"] * ctx.Ps, n_p)
    X = np.linspace(0.0, ctx.stroke, n_x)
    if not forces:
        x, P1, P2 = (v.ravel() for v in np.meshgrid(X, P, P, indexing="ij"))
        return {"x": x, "P1": P1, "P2": P2}
    f_max = ENVELOPE["F_max_over_Ps_A1"] * ctx.Ps * ctx.A1
    F = np.linspace(-f_max, f_max, forces)
    x, P1, P2, Fad = (v.ravel() for v in np.meshgrid(X, P, P, F, indexing="ij"))
    return {"x": x, "P1": P1, "P2": P2, "Fad": Fad}


def _outcome(obligation, ctx, worst, tolerance, unit, detail="", extra_ok=True):
    worst = float(worst)
    passed = bool(extra_ok and math.isfinite(worst) and worst <= tolerance)
    return Outcome(obligation, ctx.name, passed, worst, tolerance, unit, detail)


# ---------------------------------------------------------------------------------------------
# obligation 2: storage functions are >= 0 and zero exactly at their reference state

def storage_nonnegative(ctx: Context) -> Outcome:
    """Every storage function on a dense envelope grid: ``>= 0`` everywhere, ``> 0`` off its reference.

    worst = the largest ``-value`` (J), 0 when none is negative; a zero value at a point off the
    reference (or a non-finite one) fails the check.
    """
    c = ctx.c
    worst, bad = 0.0, []
    near = ctx.Po * (1 + np.array([-1e-3, -1e-6, 0.0, 1e-9, 1e-6, 1e-3]))  # the reference and next to it
    P = np.sort(np.concatenate([np.geomspace(1e3, 1.2 * ctx.Ps, 61), near]))
    V = np.geomspace(1e-6, 2e-4, 9)
    PP, VV = (v.ravel() for v in np.meshgrid(P, V, indexing="ij"))
    W = c.chamber_energy.evaluate_many(P=PP, V=VV)["W"]
    T = np.sort(np.concatenate([np.linspace(200.0, 450.0, 26), ctx.To * (1 + np.array([-1e-6, 0.0, 1e-9]))]))
    PE, TE, VE = (v.ravel() for v in np.meshgrid(P, T, V, indexing="ij"))
    X = c.chamber_exergy.evaluate_many(P=PE, T=TE, V=VE)["X"]
    grid = envelope_grid(ctx, 21, 21)
    Wa = c.actuator_energy.evaluate_many(**grid)["W"]
    gridf = envelope_grid(ctx, 15, 15, forces=11)
    We = c.force_error_energy.evaluate_many(**gridf)["We"]
    Fa = gridf["P1"] * ctx.A1 - gridf["P2"] * ctx.A2 - ctx.Po * ctx.Ap
    gx = envelope_grid(ctx, 11, 11)
    T2 = np.linspace(250.0, 400.0, 5)
    xs, P1s, P2s, T1s, T2s = (v.ravel() for v in np.meshgrid(gx["x"][::121], np.geomspace(1e3, ctx.Ps, 11),
                                                            np.geomspace(1e3, ctx.Ps, 11), T2, T2, indexing="ij"))
    Xa = c.actuator_exergy.evaluate_many(x=xs, P1=P1s, T1=T1s, P2=P2s, T2=T2s)["X"]
    checks = [
        ("chamber_energy", W, np.abs(PP - ctx.Po) > 0),
        ("chamber_exergy", X, (np.abs(PE - ctx.Po) > 0) | (np.abs(TE - ctx.To) > 0)),
        ("actuator_energy", Wa, np.ones(Wa.shape, bool)),  # no grid point is in equilibrium
        ("force_error_energy", We, np.abs(Fa - gridf["Fad"]) > 1e-6),
        ("actuator_exergy", Xa, np.ones(Xa.shape, bool)),
    ]
    count = 0
    for name, values, off_reference in checks:
        count += values.size
        if not np.all(np.isfinite(values)):
            bad.append(f"{name}: non-finite")
        worst = max(worst, float(np.max(-values, initial=0.0)))
        if np.any(values[off_reference] <= 0):
            bad.append(f"{name}: zero off the reference at {int(np.sum(values[off_reference] <= 0))} points")
    return _outcome("2 storage >= 0, > 0 off the reference", ctx, worst, 0.0, "J",
                    f"{count} points; " + ("; ".join(bad) or "all positive off the reference"), not bad)


def storage_zero_at_reference(ctx: Context, rng=None) -> Outcome:
    """Each storage function at its reference state: chamber ``(Po, V)``, exergy ``(Po, To, V)``,
    ``W_act`` at the state it returns as its own equilibrium, ``W_e`` with ``Fad = Fa``, two-chamber
    exergy at its isothermal equilibrium at ``To``. worst = largest ``|value|`` (J)."""
    rng = rng or np.random.default_rng(3)
    c = ctx.c
    k = 200
    V = rng.uniform(1e-6, 2e-4, k)
    values = [c.chamber_energy.evaluate_many(P=np.full(k, ctx.Po), V=V)["W"],
              c.chamber_exergy.evaluate_many(P=np.full(k, ctx.Po), T=np.full(k, ctx.To), V=V)["X"]]
    exact_zero = all(np.all(v == 0.0) for v in values)
    x = rng.uniform(0, ctx.stroke, k)
    P1 = rng.uniform(0.3e5, ctx.Ps, k)
    P2 = rng.uniform(0.3e5, ctx.Ps, k)
    eq = c.actuator_energy.evaluate_many(x=x, P1=P1, P2=P2)
    inside = (eq["xbar"] >= 0) & (eq["xbar"] <= ctx.stroke)
    at_eq = c.actuator_energy.evaluate_many(x=eq["xbar"][inside], P1=eq["Pbar1"][inside], P2=eq["Pbar2"][inside])
    values.append(at_eq["W"])
    Fa = P1 * ctx.A1 - P2 * ctx.A2 - ctx.Po * ctx.Ap
    values.append(c.force_error_energy.evaluate_many(x=x, P1=P1, P2=P2, Fad=Fa)["We"])
    xb = c.actuator_exergy.evaluate_many(x=x, P1=P1, T1=np.full(k, ctx.To), P2=P2, T2=np.full(k, ctx.To))["xbar"]
    ok = (xb >= 0) & (xb <= ctx.stroke)
    V1, V2 = ctx.A1 * (ctx.L1o + x), ctx.A2 * (ctx.L2o - x)
    Pb1 = P1 * V1 / (ctx.A1 * (ctx.L1o + xb))
    Pb2 = P2 * V2 / (ctx.A2 * (ctx.L2o - xb))
    values.append(c.actuator_exergy.evaluate_many(x=xb[ok], P1=Pb1[ok], T1=np.full(ok.sum(), ctx.To), P2=Pb2[ok],
                                                  T2=np.full(ok.sum(), ctx.To))["X"])
    worst = max(float(np.max(np.abs(v))) for v in values)
    # W at a rounding-level offset d is ~ k_air d^2 / 2: 1e5 N/m * (1e-15 m)^2 is far below 1e-20 J
    return _outcome("2 storage = 0 at the reference", ctx, worst, 1e-20, "J",
                    "single chamber exactly 0" if exact_zero else "single chamber NOT exactly 0", exact_zero)


# ---------------------------------------------------------------------------------------------
# the equilibrium / virtual-position root (THEORY §4.2 adiabatic Newton, §5)

def equilibrium_root(ctx: Context, n_p: int = 33, n_x: int = 33, forces: int = 17) -> Outcome:
    """``xbar`` and ``x_d`` of the generated C against the bisection root of the printed force balance
    on the dense envelope grid (pressures 1 kPa..Ps, both stroke ends, forces +-1.25 Ps A1).
    worst = largest ``|x_C - x_root|`` (m); tolerance derive/equilibrium.py's ADIABATIC_TOLERANCE."""
    from derive.equilibrium import ADIABATIC_TOLERANCE

    c = ctx.c
    g = envelope_grid(ctx, n_p, n_x)
    out = c.actuator_energy.evaluate_many(**g)
    xbar = force_balance_root(ctx, g["x"], g["P1"], g["P2"], ctx.Po * ctx.Ap)
    err_bar = np.abs(out["xbar"] - xbar)
    gf = envelope_grid(ctx, n_p, n_x, forces=forces)
    outf = c.force_error_energy.evaluate_many(**gf)
    xd = force_balance_root(ctx, gf["x"], gf["P1"], gf["P2"], ctx.Po * ctx.Ap + gf["Fad"])
    err_d = np.abs(outf["xd"] - xd)
    # the force residual of the C's own pressures, relative to the forces that balance
    res = np.abs(outf["P1d"] * ctx.A1 - outf["P2d"] * ctx.A2 - ctx.Po * ctx.Ap - gf["Fad"]) / (
        outf["P1d"] * ctx.A1 + outf["P2d"] * ctx.A2 + np.abs(ctx.Po * ctx.Ap + gf["Fad"]))
    worst = max(float(np.max(err_bar)), float(np.max(err_d)))
    finite = bool(np.all(np.isfinite(out["xbar"])) and np.all(np.isfinite(outf["xd"])))
    return _outcome("4.2/5 equilibrium and virtual-position root", ctx, worst, ADIABATIC_TOLERANCE, "m",
                    f"{err_bar.size + err_d.size} points; worst relative force residual {np.max(res):.1e}", finite)


# ---------------------------------------------------------------------------------------------
# obligations 3 and 4, symbolic part (sympy)

def _printed_single_chamber(process: str):
    """THEORY §4.1's printed forms over a symbolic gas, with the state ``(m, V)``."""
    R, g, Po, To = sp.symbols("R gamma P_o T_o", positive=True)
    m, V = sp.symbols("m V", positive=True)
    Cv, Cp = R / (g - 1), g * R / (g - 1)
    if process == "isothermal":
        P = m * R * To / V
        T = To
        W_m = R * To * (sp.log(P / Po) + Po / P - 1)
        Phi_expected = R * To * sp.log(P / Po)
    else:
        P = Po * (m * R * To / (Po * V)) ** g
        T = To * (P / Po) ** ((g - 1) / g)
        rho, rho_o = P / (R * T), Po / (R * To)
        W_m = Cv * (T - To) - Po * (1 / rho_o - 1 / rho)
        Phi_expected = Cp * (T - To)
    return dict(R=R, gamma=g, Po=Po, To=To, m=m, V=V, P=P, T=T, W_m=W_m, Phi_expected=Phi_expected,
                rho=P / (R * T))


def _is_zero(expr) -> bool:
    """Sympy simplifies ``expr`` to 0 (powers and logs combined as for positive bases: every base
    here is a pressure, temperature or volume ratio)."""
    expr = sp.expand_log(sp.powsimp(sp.expand(sp.powdenest(expr, force=True)), force=True), force=True)
    return sp.simplify(expr) == 0


def _symbolic_gas(d):
    from derive.gas import Gas

    return Gas(d["R"], d["gamma"], d["Po"], d["To"])


@lru_cache(maxsize=None)
def symbolic_single_chamber(process: str) -> tuple[bool, str]:
    """Proves, for a symbolic gas: the port identity ``Phi = W_m + (P-Po)/rho = Cp (T-To)`` or
    ``R To ln(P/Po)`` [S 3.58, 3.67, 3.71-3.72]; the rate law ``d(m W_m)/dt = mdot Phi - (P-Po) V'``
    [S Thm 3.3/3.4]; and that derive/energy.py's emitted work and effort equal the printed ones."""
    from derive import energy

    d = _printed_single_chamber(process)
    m, V, P, W_m = d["m"], d["V"], d["P"], d["W_m"]
    mdot, Vdot = sp.symbols("mdot Vdot", real=True)
    failures = []
    Phi = W_m + (P - d["Po"]) / d["rho"]
    if not _is_zero(Phi - d["Phi_expected"]):
        failures.append("port identity")
    W = m * W_m
    rate = sp.diff(W, m) * mdot + sp.diff(W, V) * Vdot
    if not _is_zero(rate - (mdot * Phi - (P - d["Po"]) * Vdot)):
        failures.append("rate law")
    gas = _symbolic_gas(d)
    Psym = sp.Symbol("P", positive=True)
    emitted = _closed_branches(energy.chamber_work(Psym, V, process, gas))
    printed = _mass_of_P(process, Psym, V, d) * _printed_W_m_of_P(process, Psym, d)
    if not _is_zero(_rewrite_cfunctions(emitted) - printed):
        failures.append("emitted work != printed m W_m")
    effort = _rewrite_cfunctions(energy.chamber_effort(Psym, process, gas))
    if not _is_zero(effort - d["Phi_expected"].subs(m, _mass_of_P(process, Psym, V, d))):
        failures.append("emitted effort != printed Phi")
    return not failures, ", ".join(failures) or "port identity, rate law, emitted = printed"


def _mass_of_P(process, P, V, d):
    if process == "isothermal":
        return P * V / (d["R"] * d["To"])
    return P * V / (d["R"] * d["To"] * (P / d["Po"]) ** ((d["gamma"] - 1) / d["gamma"]))


def _printed_W_m_of_P(process, P, d):
    R, g, Po, To = d["R"], d["gamma"], d["Po"], d["To"]
    if process == "isothermal":
        return R * To * (sp.log(P / Po) + Po / P - 1)
    T = To * (P / Po) ** ((g - 1) / g)
    return R / (g - 1) * (T - To) - Po * (R * To / Po - R * T / P)


def _closed_branches(expr):
    """``expr`` with every series/closed-form switch replaced by its closed-form branch (the series
    branches are proved to be those closed forms' Taylor polynomials separately)."""
    from derive import energy

    def closed(pw):
        value, _ = pw.args[-1]
        return value

    out = expr.replace(lambda e: isinstance(e, sp.Piecewise), closed)
    # the closed branch sees max(z, -1 + 1e-12): on the physical domain z > -1 that is z
    return out.replace(lambda e: isinstance(e, sp.Max) and energy._Z_FLOOR in e.args,
                       lambda e: [a for a in e.args if a != energy._Z_FLOOR][0])


def _rewrite_cfunctions(expr):
    from sympy.codegen.cfunctions import expm1, log1p

    return expr.replace(lambda e: isinstance(e, expm1), lambda e: sp.exp(e.args[0]) - 1).replace(
        lambda e: isinstance(e, log1p), lambda e: sp.log(1 + e.args[0]))


@lru_cache(maxsize=None)
def symbolic_exergy() -> tuple[bool, str]:
    """Proves §4.3 for a symbolic gas and heat transfer ``hA``: with ``m Cv T' = R T mdot - P V' + hA (To - T)``
    [§3.2], ``dX/dt = mdot psi - (P - Po) V' - hA (T-To)^2/T``; the heat-port term is ``<= 0``; ``X`` reduces
    to the adiabatic ``W_act`` on the isentrope and to the isothermal one at ``T = To``; the emitted
    ``X`` and ``psi`` equal the printed ones."""
    from derive import energy

    R, g, Po, To = sp.symbols("R gamma P_o T_o", positive=True)
    m, T, V, hA = sp.symbols("m T V hA", positive=True)
    mdot, Vdot = sp.symbols("mdot Vdot", real=True)
    Cv, Cp = R / (g - 1), g * R / (g - 1)
    P = m * R * T / V
    X = m * (Cv * (T - To) + Po * (R * T / P - R * To / Po) - To * (Cp * sp.log(T / To) - R * sp.log(P / Po)))
    psi = Cp * (T - To) - To * (Cp * sp.log(T / To) - R * sp.log(P / Po))
    Tdot = (R * T * mdot - P * Vdot + hA * (To - T)) / (m * Cv)
    heat = -hA * (T - To) ** 2 / T
    rate = sp.diff(X, m) * mdot + sp.diff(X, T) * Tdot + sp.diff(X, V) * Vdot
    failures = []
    if not _is_zero(rate - (mdot * psi - (P - Po) * Vdot + heat)):
        failures.append("exergy rate law")
    if heat.is_nonpositive is not True:
        failures.append("heat port not provably <= 0")
    d_adb = _printed_single_chamber("adiabatic")
    d_iso = _printed_single_chamber("isothermal")
    Pp = sp.Symbol("P", positive=True)
    X_of = lambda PP, TT: (PP * V / (R * TT)) * (Cv * (TT - To) + Po * (R * TT / PP - R * To / Po)
                                                 - To * (Cp * sp.log(TT / To) - R * sp.log(PP / Po)))
    T_isen = To * (Pp / Po) ** ((g - 1) / g)
    W_adb = _mass_of_P("adiabatic", Pp, V, d_adb) * _printed_W_m_of_P("adiabatic", Pp, d_adb)
    W_iso = _mass_of_P("isothermal", Pp, V, d_iso) * _printed_W_m_of_P("isothermal", Pp, d_iso)
    if not _is_zero(X_of(Pp, T_isen) - W_adb):
        failures.append("X != adiabatic W on the isentrope")
    if not _is_zero(X_of(Pp, To) - W_iso):
        failures.append("X != isothermal W at To")
    gas = _symbolic_gas(d_adb)
    Tp = sp.Symbol("T", positive=True)
    emitted_X = _rewrite_cfunctions(_closed_branches(energy.chamber_exergy(Pp, Tp, V, gas)))
    if not _is_zero(emitted_X - X_of(Pp, Tp)):
        failures.append("emitted X != printed X")
    emitted_psi = _rewrite_cfunctions(_closed_branches(energy.flow_exergy(Pp, Tp, gas)))
    printed_psi = Cp * (Tp - To) - To * (Cp * sp.log(Tp / To) - R * sp.log(Pp / Po))
    if not _is_zero(emitted_psi - printed_psi):
        failures.append("emitted psi != printed psi")
    return not failures, ", ".join(failures) or "rate law with heat port, heat port <= 0, reductions, emitted = printed"


@lru_cache(maxsize=None)
def symbolic_two_chamber(process: str, gamma_value: float = 1.4) -> tuple[bool, str]:
    """Proves [R] for a symbolic gas: ``a y1 h_n(z1) + b y2 h_n(z2)`` equals the printed
    ``m1 W_m(P1, P1r) + m2 W_m(P2, P2r)`` [S 3.93] and the integral ``int_0^delta (Fa - F_ref)`` of
    the force along the process curves when ``delta`` balances ``F_ref`` [§4.2, §5]; the two-chamber
    efforts equal ``R To ln(P/P_r)`` and ``Cp (T - T_r)``; the work shape's series is its Taylor polynomial."""
    from derive import energy

    R, g, Po, To = sp.symbols("R gamma P_o T_o", positive=True)
    P1, P2, y1, y2, A1, A2 = sp.symbols("P1 P2 y1 y2 A1 A2", positive=True)
    delta = sp.Symbol("delta", real=True)
    n = sp.Integer(1) if process == "isothermal" else g
    gas = _symbolic_gas(dict(R=R, gamma=g, Po=Po, To=To))
    failures = []
    # per chamber, with w = 1 + z = V_ref/V > 0: P V h_n(w - 1) is the printed m W_m(P, P_ref) [S 3.93]
    w = sp.Symbol("w", positive=True)
    Pp, V = sp.symbols("P V", positive=True)
    emitted = Pp * V * _rewrite_cfunctions(energy.work_shape_closed(w - 1, n))
    Pr = Pp * w ** (-n)
    if process == "isothermal":
        printed = Pp * V * (sp.log(Pp / Pr) + Pr / Pp - 1)
    else:
        T = To * (Pp / Po) ** ((g - 1) / g)
        Tr = To * (Pr / Po) ** ((g - 1) / g)
        printed = Pp * V / (R * T) * (R / (g - 1) * (T - Tr) - Pr * (R * Tr / Pr - R * T / Pp))
    if not _is_zero(emitted - printed):
        failures.append("P V h(z) != printed m W_m(P, P_ref)")
    # the force integral int_x^{x+delta} (Fa(chi) - F_ref) dchi with F_ref = P1r A1 - P2r A2 - Po Ap (what
    # delta balances) splits into the chambers' int (P_i(chi) - P_ir) dV_i; each vanishes at delta = 0 and,
    # by the fundamental theorem of calculus, has the derivative -delta d/ddelta(P_ir A_i) (sign +
    # for chamber 2). The emitted a y1 h(z1) and b y2 h(z2) vanish at 0 and have the same derivatives.
    for label, y, sign in (("1", y1, 1), ("2", y2, -1)):
        A, P = (A1, P1) if label == "1" else (A2, P2)
        z = sign * delta / y
        term = P * A * y * _rewrite_cfunctions(energy.work_shape_closed(z, n))
        reference_force = P * A * (1 + z) ** (-n)
        residual = sp.diff(term, delta) + sign * delta * sp.diff(reference_force, delta)
        residual = residual.subs(delta, sign * y * (w - 1))  # 1 + z = w > 0
        if term.subs(delta, 0) != 0 or not _is_zero(residual):
            failures.append(f"chamber {label} work != int (P(chi) - P_ref) dV")
    # two-chamber efforts
    z = sp.Symbol("z", positive=True)
    Pz = sp.Symbol("P", positive=True)
    effort = _rewrite_cfunctions(energy.chamber_port_effort_to(Pz, z, process, gas))
    Pr = Pz * (1 + z) ** (-n)
    if process == "isothermal":
        expected = R * To * sp.log(Pz / Pr)
    else:
        expected = g * R / (g - 1) * (To * (Pz / Po) ** ((g - 1) / g) - To * (Pr / Po) ** ((g - 1) / g))
    if not _is_zero(effort - expected):
        failures.append("two-chamber effort")
    # h_n: h(0) = 0 and h'(z) = n z (1+z)^(-n-1) (the definition), for symbolic n
    zz = sp.Symbol("zz", real=True)
    closed = _rewrite_cfunctions(energy.work_shape_closed(zz, n))
    if closed.subs(zz, 0) != 0 or not _is_zero(sp.diff(closed, zz) - n * zz * (1 + zz) ** (-n - 1)):
        failures.append("closed work shape is not int_0^z n s (1+s)^(-n-1) ds")
    # the series branches are the Taylor polynomials (the model's exact exponent: sympy's series is
    # slow for a symbolic one)
    n_model = sp.Integer(1) if process == "isothermal" else sp.Rational(repr(float(gamma_value)))
    closed_model = _rewrite_cfunctions(energy.work_shape_closed(zz, n_model))
    taylor = sp.series(closed_model, zz, 0, energy.SERIES_TERMS + 2).removeO()
    if sp.expand(taylor - energy.work_shape_series(zz, n_model)) != 0:
        failures.append("work-shape series is not the Taylor polynomial")
    excess = sp.series(zz - sp.log(1 + zz), zz, 0, energy.SERIES_TERMS + 2).removeO()
    if sp.expand(excess - energy.log_excess_series(zz)) != 0:
        failures.append("log-excess series is not the Taylor polynomial")
    return not failures, ", ".join(failures) or "printed sum m_i W_m, force integral, efforts, series"


def _symbolic_outcome(label, ctx, proof: Callable[[], tuple[bool, str]]) -> Outcome:
    ok, detail = proof()
    return Outcome(label, ctx.name, ok, 0.0 if ok else float("inf"), 0.0, "sympy", detail)


def symbolic_single(ctx):
    return _symbolic_outcome("3/4 single chamber: rate law, port identity (sympy)", ctx,
                             lambda: symbolic_single_chamber(ctx.process))


def symbolic_exergy_check(ctx):
    return _symbolic_outcome("3/4 exergy: rate law, heat port <= 0, reductions (sympy)", ctx, symbolic_exergy)


def symbolic_two(ctx):
    return _symbolic_outcome("5 two chambers: W = int (Fa - F_ref), efforts (sympy)", ctx,
                             lambda: symbolic_two_chamber(ctx.process, ctx.gamma))


# ---------------------------------------------------------------------------------------------
# obligations 3 and 4 on the generated C

def _derivative(f, t, h):
    """Fourth-order central difference of ``f`` (array -> array) at times ``t``."""
    return (f(t - 2 * h) - 8 * f(t - h) + 8 * f(t + h) - f(t + 2 * h)) / (12 * h)


def single_chamber_rate_on_c(ctx: Context, rng=None) -> Outcome:
    """Along random ``(m(t), V(t))`` on the process curve: ``d/dt chamber_energy = mdot Phi - (P - Po) V'``
    with ``Phi`` from chamber_port_effort (generated C). worst = largest residual / rate scale."""
    rng = rng or np.random.default_rng(11)
    c = ctx.c
    t = np.linspace(0, 1, 400)
    worst = 0.0
    for _ in range(6):
        V0, Va, w1, ph1 = rng.uniform(3e-5, 1e-4), rng.uniform(0.1, 0.5), rng.uniform(2, 30), rng.uniform(0, 6)
        P0 = rng.uniform(0.5e5, ctx.Ps)
        m0, ma, w2, ph2 = ctx.Po * V0 / (ctx.R * ctx.To) * (P0 / ctx.Po) ** (1 / ctx.n), rng.uniform(0.1, 0.5), \
            rng.uniform(2, 30), rng.uniform(0, 6)
        V = lambda tt: V0 * (1 + Va * np.sin(w1 * tt + ph1))
        Vd = lambda tt: V0 * Va * w1 * np.cos(w1 * tt + ph1)
        m = lambda tt: m0 * (1 + ma * np.sin(w2 * tt + ph2))
        md = lambda tt: m0 * ma * w2 * np.cos(w2 * tt + ph2)
        P = lambda tt: ctx.pressure_of_mass(m(tt), V(tt))
        W = lambda tt: c.chamber_energy.evaluate_many(P=P(tt), V=V(tt))["W"]
        fd = _derivative(W, t, 1e-4)
        Phi = c.chamber_port_effort.evaluate_many(P=P(t))["Phi"]
        law = md(t) * Phi - (P(t) - ctx.Po) * Vd(t)
        scale = np.abs(md(t) * Phi) + np.abs((P(t) - ctx.Po) * Vd(t))
        worst = max(worst, float(np.max(np.abs(fd - law) / scale)))
    return _outcome("3 single-chamber rate law on the C", ctx, worst, 1e-7, "relative")


def _two_chamber_trajectory(ctx: Context, rng):
    """Smooth random ``x(t), m1(t), m2(t), Fad(t)`` that stay in the stroke and 0.3-6.5 bar."""
    xc, xa, wx, px = rng.uniform(0.03, 0.07), rng.uniform(0.005, 0.025), rng.uniform(2, 25), rng.uniform(0, 6)
    P10, P20 = rng.uniform(1.5e5, 4.5e5, 2)
    amp, wm, pm = rng.uniform(0.1, 0.4, 2), rng.uniform(2, 25, 2), rng.uniform(0, 6, 2)
    F0, Fa_, wf, pf = rng.uniform(-150, 150), rng.uniform(10, 150), rng.uniform(2, 25), rng.uniform(0, 6)
    y1c, y2c = ctx.L1o + xc, ctx.L2o - xc
    m10 = ctx.Po * ctx.A1 * y1c / (ctx.R * ctx.To) * (P10 / ctx.Po) ** (1 / ctx.n)
    m20 = ctx.Po * ctx.A2 * y2c / (ctx.R * ctx.To) * (P20 / ctx.Po) ** (1 / ctx.n)
    tr = {
        "x": lambda t: xc + xa * np.sin(wx * t + px),
        "xdot": lambda t: xa * wx * np.cos(wx * t + px),
        "m1": lambda t: m10 * (1 + amp[0] * np.sin(wm[0] * t + pm[0])),
        "m2": lambda t: m20 * (1 + amp[1] * np.sin(wm[1] * t + pm[1])),
        "mdot1": lambda t: m10 * amp[0] * wm[0] * np.cos(wm[0] * t + pm[0]),
        "mdot2": lambda t: m20 * amp[1] * wm[1] * np.cos(wm[1] * t + pm[1]),
        "Fad": lambda t: F0 + Fa_ * np.sin(wf * t + pf),
        "Fad_dot": lambda t: Fa_ * wf * np.cos(wf * t + pf),
    }
    tr["P1"] = lambda t: ctx.pressure_of_mass(tr["m1"](t), ctx.A1 * (ctx.L1o + tr["x"](t)))
    tr["P2"] = lambda t: ctx.pressure_of_mass(tr["m2"](t), ctx.A2 * (ctx.L2o - tr["x"](t)))
    return tr


def two_chamber_rates_on_c(ctx: Context, rng=None, trajectories: int = 8) -> Outcome:
    """Along random trajectories: finite differences of actuator_energy.W and force_error_energy.We
    (generated C) against energy_rates' W_dot and We_dot [§4.2, §5]. worst = residual / rate scale,
    the scale being the sum of the magnitudes of the rate law's terms."""
    rng = rng or np.random.default_rng(12)
    c = ctx.c
    t = np.linspace(0, 1, 300)
    worst = 0.0
    for _ in range(trajectories):
        tr = _two_chamber_trajectory(ctx, rng)
        state = lambda tt: {"x": tr["x"](tt), "P1": tr["P1"](tt), "P2": tr["P2"](tt)}
        W = lambda tt: c.actuator_energy.evaluate_many(**state(tt))["W"]
        We = lambda tt: c.force_error_energy.evaluate_many(**state(tt), Fad=tr["Fad"](tt))["We"]
        rates = c.energy_rates.evaluate_many(**{k: tr[k](t) for k in
                                                ("x", "xdot", "P1", "P2", "Fad", "Fad_dot", "mdot1", "mdot2")})
        st = state(t)
        Fa = st["P1"] * ctx.A1 - st["P2"] * ctx.A2 - ctx.Po * ctx.Ap
        xd = c.force_error_energy.evaluate_many(**st, Fad=tr["Fad"](t))["xd"]
        for fd, law, ref_force in ((_derivative(W, t, 1e-4), rates["W_dot"], 0.0),
                                   (_derivative(We, t, 1e-4), rates["We_dot"], tr["Fad"](t))):
            # scale: |Fa - F_ref| |x'| + |Fad'| |xd - x| + the flow terms' size (|W_dot| bounds their sum)
            scale = (np.abs(Fa - ref_force) * np.abs(tr["xdot"](t)) + np.abs(tr["Fad_dot"](t) * (xd - st["x"]))
                     + np.abs(law) + 1e-3)
            worst = max(worst, float(np.max(np.abs(fd - law) / scale)))
    return _outcome("3 two-chamber rate laws (W_act, W_e) on the C", ctx, worst, 1e-7, "relative")


def port_gains_on_c(ctx: Context, rng=None) -> Outcome:
    """``gamma1 u`` and ``gamma3 u`` (port_gains) equal the flow terms of energy_rates with the 5/3
    valve's flows (valve_flows, chamber temperatures of the design process); and ``gamma3`` has one
    sign on both valve branches for pressures in ``[Po, Ps]`` (§5). worst = relative mismatch."""
    rng = rng or np.random.default_rng(13)
    c = ctx.c
    k = 2000
    x = rng.uniform(0, ctx.stroke, k)
    P1 = rng.uniform(ctx.Po, ctx.Ps, k)
    P2 = rng.uniform(ctx.Po, ctx.Ps, k)
    Fad = rng.uniform(-300, 300, k)
    u_max = 5e-6
    u = rng.uniform(-u_max, u_max, k)
    T1, T2 = ctx.temperature(P1), ctx.temperature(P2)
    if "valve_flows" in c.functions:
        flows = c.valve_flows.evaluate_many(P1=P1, P2=P2, T1=T1, T2=T2, u=u)
    else:  # a 3/2 pair (THEORY §9): the 5/3 valve's flows are its two valves at u1 = u = -u2
        Ps = np.full(k, ctx.Ps)
        flows = {"mdot1": c.valve_flow_32.evaluate_many(P=P1, T=T1, u=u, Ps=Ps)["mdot"],
                 "mdot2": c.valve_flow_32.evaluate_many(P=P2, T=T2, u=-u, Ps=Ps)["mdot"]}
    zero = np.zeros(k)
    rates = c.energy_rates.evaluate_many(x=x, xdot=zero, P1=P1, P2=P2, Fad=Fad, Fad_dot=zero,
                                         mdot1=flows["mdot1"], mdot2=flows["mdot2"])
    gains = c.port_gains.evaluate_many(x=x, P1=P1, P2=P2, Fad=Fad, u=u)
    worst = 0.0
    for g, r in ((gains["gamma1"] * u, rates["W_dot"]), (gains["gamma3"] * u, rates["We_dot"])):
        worst = max(worst, float(np.max(np.abs(g - r) / (np.abs(r) + 1e-9))))
    plus = c.port_gains.evaluate_many(x=x, P1=P1, P2=P2, Fad=Fad, u=np.full(k, u_max))["gamma3"]
    minus = c.port_gains.evaluate_many(x=x, P1=P1, P2=P2, Fad=Fad, u=np.full(k, -u_max))["gamma3"]
    same_sign = bool(np.all(plus * minus >= 0))
    return _outcome("4.2/5 port gains gamma1, gamma3 = flow terms; gamma3 one-signed", ctx, worst, 1e-12,
                    "relative", "gamma3 has one sign on both branches" if same_sign else "gamma3 changes sign",
                    same_sign)


def identities_on_c(ctx: Context) -> Outcome:
    """On the generated C against THEORY's printed forms in 40-digit mpmath: chamber_energy = m W_m(P, Po),
    chamber_port_effort = Cp (T - To) or R To ln(P/Po), chamber_flow_exergy = psi, chamber_exergy = X;
    the exergy reductions (chamber_exergy on the process curve = chamber_energy; two chambers at To or on
    the isentrope against actuator_energy). worst = relative error (absolute below 1e-9 J/kg or J)."""
    c = ctx.c
    mp = mpmath.mp
    P = np.concatenate([np.geomspace(1e3, 1.2 * ctx.Ps, 40), ctx.Po * (1 + np.array([-1e-3, -1e-6, 1e-9, 1e-4]))])
    V = np.full(P.size, 7e-5)
    T = np.linspace(220.0, 420.0, P.size)
    T[::7] = ctx.To
    got_W = c.chamber_energy.evaluate_many(P=P, V=V)["W"]
    got_Phi = c.chamber_port_effort.evaluate_many(P=P)["Phi"]
    got_psi = c.chamber_flow_exergy.evaluate_many(P=P, T=T)["psi"]
    got_X = c.chamber_exergy.evaluate_many(P=P, T=T, V=V)["X"]
    Tproc = ctx.temperature(P)
    X_on_curve = c.chamber_exergy.evaluate_many(P=P, T=Tproc, V=V)["X"]
    worst = 0.0
    with mp.workdps(40):
        R, g, Po, To = (mp.mpf(v) for v in (ctx.R, ctx.gamma, ctx.Po, ctx.To))
        Cv, Cp = R / (g - 1), g * R / (g - 1)
        for i in range(P.size):
            p, v, tt = mp.mpf(P[i]), mp.mpf(V[i]), mp.mpf(T[i])
            if ctx.process == "isothermal":
                Tp = To
                Wm = R * To * (mp.log(p / Po) + Po / p - 1)
                Phi = R * To * mp.log(p / Po)
            else:
                Tp = To * (p / Po) ** ((g - 1) / g)
                Wm = Cv * (Tp - To) - Po * (R * To / Po - R * Tp / p)
                Phi = Cp * (Tp - To)
            W = p * v / (R * Tp) * Wm
            psi = Cp * (tt - To) - To * (Cp * mp.log(tt / To) - R * mp.log(p / Po))
            X = p * v / (R * tt) * (Cv * (tt - To) + Po * (R * tt / p - R * To / Po)
                                    - To * (Cp * mp.log(tt / To) - R * mp.log(p / Po)))
            for got, want, floor in ((got_W[i], W, 1e-18), (got_Phi[i], Phi, 1e-9), (got_psi[i], psi, 1e-9),
                                     (got_X[i], X, 1e-18), (X_on_curve[i], W, 1e-18)):
                err = abs(float(mp.mpf(got) - want)) / max(abs(float(want)), floor)
                worst = max(worst, err)
    # two chambers: exergy at the design process's temperatures against W_act
    rng = np.random.default_rng(14)
    k = 300
    x = rng.uniform(0, ctx.stroke, k)
    P1 = rng.uniform(0.3e5, ctx.Ps, k)
    P2 = rng.uniform(0.3e5, ctx.Ps, k)
    Xa = c.actuator_exergy.evaluate_many(x=x, P1=P1, T1=ctx.temperature(P1), P2=P2, T2=ctx.temperature(P2))["X"]
    Wa = c.actuator_energy.evaluate_many(x=x, P1=P1, P2=P2)["W"]
    if ctx.process == "isothermal":
        rel = np.abs(Xa - Wa) / np.maximum(Wa, 1e-12)
        worst = max(worst, float(np.max(rel)))
        detail = "two-chamber exergy at To = W_act"
        ok = True
    else:
        ok = bool(np.all(Xa >= Wa))  # the adiabatic work to equilibrium cannot exceed the maximum
        detail = "two-chamber exergy on the isentrope >= W_act" + ("" if ok else " VIOLATED")
    return _outcome("4 port identities, exergy reductions on the C", ctx, worst, 1e-12, "relative", detail, ok)


# ---------------------------------------------------------------------------------------------
# obligations 4 and 5: quadratures

def _log_ratio_quadrature(ctx: Context, x, P1, P2, F_ref, x_end, n):
    """``int_x^{x_end} (Fa(chi) - F_ref) dchi`` along the process curves, in 30-digit mpmath.

    Integrated in ``u = ln(V1(chi)/V2(chi))``, which sends both chambers' poles to infinity so the
    integrand is smooth however close ``x_end`` lies to an end of the cylinder.
    """
    mp = mpmath.mp
    with mp.workdps(30):
        A1, A2, L1o, L2o = (mp.mpf(v) for v in (ctx.A1, ctx.A2, ctx.L1o, ctx.L2o))
        x, P1, P2, F = (mp.mpf(float(v)) for v in (x, P1, P2, F_ref))
        n = mp.mpf(n)
        y1, y2 = L1o + x, L2o - x
        Po_Ap = mp.mpf(ctx.Po) * (A1 - A2)

        def chi_of(u):
            r = mp.e ** u * A2 / A1  # (L1o + chi)/(L2o - chi)
            return (r * L2o - L1o) / (1 + r)

        def integrand(u):
            chi = chi_of(u)
            v1, v2 = L1o + chi, L2o - chi
            Fa = P1 * A1 * (y1 / v1) ** n - P2 * A2 * (y2 / v2) ** n - Po_Ap
            dchi_du = v1 * v2 / (L1o + L2o)
            return (Fa - F) * dchi_du

        def u_of(chi):
            return mp.log(A1 * (L1o + chi) / (A2 * (L2o - chi)))

        x_end = mp.mpf(float(x_end))
        return float(mp.quad(integrand, [u_of(x), u_of(x_end)]))


def work_quadrature(ctx: Context, rng=None, k: int = 120) -> Outcome:
    """``W_act`` (actuator_energy) and ``W_e`` (force_error_energy) of the generated C against the
    quadrature of ``int_x^{x_ref} (Fa(chi) - F_ref) dchi`` along the process curves to the bisection
    root (§11.5). Points: random states over 1 kPa..Ps and the stroke, plus the grid's corners.
    worst = ``|W_C - W_quad| / (W_quad + 1e-13 (a + b + |G|) |x_ref - x|)``: relative, with the
    conditioning of the force balance as floor (``e = a - b - G`` is known to eps (a + b + |G|))."""
    rng = rng or np.random.default_rng(15)
    c = ctx.c
    x = np.concatenate([rng.uniform(0, ctx.stroke, k), [0, 0, ctx.stroke, ctx.stroke, 0, ctx.stroke]])
    P1 = np.concatenate([np.exp(rng.uniform(np.log(1e3), np.log(ctx.Ps), k)), [1e3, ctx.Ps, 1e3, ctx.Ps, 2e5, 2e5]])
    P2 = np.concatenate([np.exp(rng.uniform(np.log(1e3), np.log(ctx.Ps), k)), [ctx.Ps, 1e3, ctx.Ps, 1e3, 2e5, 2e5]])
    Fad = np.concatenate([rng.uniform(-300, 300, k), [0, 0, 0, 0, 100, -100]])
    out_a = c.actuator_energy.evaluate_many(x=x, P1=P1, P2=P2)
    out_e = c.force_error_energy.evaluate_many(x=x, P1=P1, P2=P2, Fad=Fad)
    worst = 0.0
    for W_c, F_ref in ((out_a["W"], np.zeros_like(x)), (out_e["We"], Fad)):
        G = ctx.Po * ctx.Ap + F_ref
        x_ref = force_balance_root(ctx, x, P1, P2, G)
        for i in range(x.size):
            Wq = _log_ratio_quadrature(ctx, x[i], P1[i], P2[i], F_ref[i], x_ref[i], ctx.n)
            floor = 1e-13 * (P1[i] * ctx.A1 + P2[i] * ctx.A2 + abs(G[i])) * abs(x_ref[i] - x[i])
            worst = max(worst, abs(W_c[i] - Wq) / (abs(Wq) + floor + 1e-300))
    detail = ""
    if ctx.process == "adiabatic":
        # [S 3.94]: W_act = sum m_i Cv (T_i - Tbar_i) - Po Ap (xbar - x), from the C's xbar and Pbar_i in
        # 40 digits; floor: the terms are O(delta), W is O(delta^2), and Pbar_i carry eps relative error
        mp = mpmath.mp
        with mp.workdps(40):
            R, g, Po, To = (mp.mpf(v) for v in (ctx.R, ctx.gamma, ctx.Po, ctx.To))
            T = lambda p: To * (mp.mpf(float(p)) / Po) ** ((g - 1) / g)
            rel394 = 0.0
            for i in range(x.size):
                m1 = mp.mpf(P1[i]) * ctx.A1 * (ctx.L1o + x[i]) / (R * T(P1[i]))
                m2 = mp.mpf(P2[i]) * ctx.A2 * (ctx.L2o - x[i]) / (R * T(P2[i]))
                W394 = (m1 * R / (g - 1) * (T(P1[i]) - T(out_a["Pbar1"][i]))
                        + m2 * R / (g - 1) * (T(P2[i]) - T(out_a["Pbar2"][i]))
                        - Po * mp.mpf(ctx.Ap) * (mp.mpf(out_a["xbar"][i]) - mp.mpf(x[i])))
                floor = 1e-13 * (P1[i] * ctx.A1 * (ctx.L1o + x[i]) + P2[i] * ctx.A2 * (ctx.L2o - x[i]))
                rel394 = max(rel394, abs(float(W394) - out_a["W"][i]) / (out_a["W"][i] + floor))
        detail = f"S 3.94 form agrees to {rel394:.1e}"
        worst = max(worst, rel394)
    return _outcome("5 W_act, W_e = int (Fa - F_ref) dchi (quadrature)", ctx, worst, 1e-10, "relative", detail)


def exergy_path_quadrature(ctx: Context, rng=None, k: int = 60) -> Outcome:
    """chamber_exergy and actuator_exergy (generated C) against the work ``int (P - Po) dV`` along an
    adiabatic leg to ``T = To`` followed by an isothermal leg at ``To`` (§4.3, Figs. 4.2-4.4), by
    30-digit quadrature. One chamber ends at ``Po``; two chambers end at the isothermal equilibrium
    volumes ``V_i(xbar)`` (bisection root), each chamber's path taken on its own. worst = relative."""
    rng = rng or np.random.default_rng(16)
    c = ctx.c
    mp = mpmath.mp
    worst = 0.0

    def chamber_path_work(p, t, v, v_end=None):
        with mp.workdps(30):
            R, g, Po, To = (mp.mpf(q) for q in (ctx.R, ctx.gamma, ctx.Po, ctx.To))
            p, t, v = mp.mpf(float(p)), mp.mpf(float(t)), mp.mpf(float(v))
            v_mid = v * (t / To) ** (1 / (g - 1))  # adiabatic leg: T V^(gamma-1) = const
            adiabatic = mp.quad(lambda q: p * (v / q) ** g - Po, [v, v_mid])
            p_mid = p * (v / v_mid) ** g
            v_end = p_mid * v_mid / Po if v_end is None else mp.mpf(float(v_end))
            isothermal = mp.quad(lambda q: p_mid * v_mid / q - Po, [v_mid, v_end])
            return adiabatic + isothermal

    P = np.exp(rng.uniform(np.log(1e3), np.log(1.2 * ctx.Ps), k))
    T = rng.uniform(220.0, 420.0, k)
    V = rng.uniform(1e-6, 2e-4, k)
    X = c.chamber_exergy.evaluate_many(P=P, T=T, V=V)["X"]
    for i in range(k):
        want = float(chamber_path_work(P[i], T[i], V[i]))
        worst = max(worst, abs(X[i] - want) / abs(want))
    x = rng.uniform(0, ctx.stroke, k)
    P1 = rng.uniform(0.3e5, ctx.Ps, k)
    P2 = rng.uniform(0.3e5, ctx.Ps, k)
    T1 = rng.uniform(250.0, 400.0, k)
    T2 = rng.uniform(250.0, 400.0, k)
    out = c.actuator_exergy.evaluate_many(x=x, P1=P1, T1=T1, P2=P2, T2=T2)
    xbar = force_balance_root(ctx, x, P1 * ctx.To / T1, P2 * ctx.To / T2, ctx.Po * ctx.Ap, n=1.0)
    for i in range(k):
        V1, V2 = ctx.A1 * (ctx.L1o + x[i]), ctx.A2 * (ctx.L2o - x[i])
        want = float(chamber_path_work(P1[i], T1[i], V1, ctx.A1 * (ctx.L1o + xbar[i]))
                     + chamber_path_work(P2[i], T2[i], V2, ctx.A2 * (ctx.L2o - xbar[i])))
        worst = max(worst, abs(out["X"][i] - want) / abs(want))
    return _outcome("4 exergy = work along adiabatic-then-isothermal path", ctx, worst, 1e-11, "relative")


# ---------------------------------------------------------------------------------------------
# §4.3 by optimal control (issue 13): the most work with h^2 >= 0 free, solved numerically

OCP_GRID = tuple((T, P) for T in (250.0, 320.0, 400.0) for P in (1.2e5, 6.0e5))  # K, Pa
OCP_VOLUME = 5e-5  # m^3
OCP_LEVELS = (8, 16, 32)
OCP_ACTUATOR = ((0.05, 6e5, 250.0, 1.2e5, 250.0), (0.03, 6e5, 400.0, 6e5, 250.0))  # inside the stroke
OCP_ACTUATOR_OUTSIDE = (0.05, 3e5, 400.0, 3e5, 250.0)  # a chamber's adiabat meets To beyond the stroke


def _ocp_models(ctx: Context):
    from . import optimal_control as oc

    amb = oc.Ambient(ctx.R, ctx.gamma, ctx.Po, ctx.To)
    geo = oc.Geometry(ctx.A1, ctx.A2, ctx.L1o, ctx.L2o, ctx.stroke)
    return oc, amb, geo


def optimal_control_chamber(ctx: Context) -> Outcome:
    """One chamber, ``h^2 >= 0`` and ``V'`` free, from ``(P, T, V)`` to ``(Po, To)`` on 8, 16, 32
    intervals (verify/optimal_control.py): the optimum against chamber_exergy of the generated C on
    a grid of T above and below To and P 1.2..6 bar. worst = the largest ``(X - W)/X`` on the finest
    level; it must also be >= 0 everywhere (never above X), fall at second order, and h^2 must be zero
    then unbounded (an adiabatic leg, then heat only at To). The full grid is tests/test_optimal_control.py."""
    oc, amb, _ = _ocp_models(ctx)
    worst, orders, bad = 0.0, [], []
    for T, P in OCP_GRID:
        paths = oc.chamber_max_work(P, T, OCP_VOLUME, amb, levels=OCP_LEVELS)
        X = float(ctx.c.chamber_exergy(P=P, T=T, V=OCP_VOLUME)["X"])
        err = np.array([(X - p.work) / X for p in paths])
        if np.any(err < -1e-12):
            bad.append(f"above X at T={T:g}")
        worst = max(worst, float(err[-1]))
        orders.append(math.log2(err[-2] / err[-1]) if err[-1] > 0 else float("nan"))
        cls = paths[-1].classes[0]
        k = next((i for i, c_ in enumerate(cls) if c_ != 0), len(cls))
        if k == 0 or len(set(cls[k:])) != 1 or 0 in cls[k:]:
            bad.append(f"not adiabatic-then-isothermal at T={T:g}, P={P:g}")
    order_ok = all(1.8 <= o <= 2.2 for o in orders)
    if not order_ok:
        bad.append("order " + ", ".join(f"{o:.2f}" for o in orders))
    detail = (f"{len(OCP_GRID)} states, N = {OCP_LEVELS[-1]}; order {min(orders):.2f}..{max(orders):.2f}; "
              + ("; ".join(bad) or "h^2 zero, then unbounded"))
    return _outcome("4.3 optimal control: one chamber = chamber_exergy", ctx, worst, 1e-3, "relative", detail,
                    not bad)


def optimal_control_actuator(ctx: Context) -> Outcome:
    """Two chambers on one piston at fixed masses, ``x'`` and both walls' ``h^2`` free, to ``T_i = To``
    and zero force: the optimum against actuator_exergy where THEORY §4.3's reversible path fits the
    stroke (worst = largest ``(X - W)/X`` on 32 intervals, the end at its xbar); the detail gives the
    shortfall of a state whose path does not fit (X is then an upper bound only, docs/theory.md)."""
    oc, amb, geo = _ocp_models(ctx)
    worst, bad = 0.0, []
    for state in OCP_ACTUATOR:
        x, P1, T1, P2, T2 = state
        paths = oc.actuator_max_work(x, P1, T1, P2, T2, amb, geo, levels=OCP_LEVELS)
        ref = ctx.c.actuator_exergy(x=x, P1=P1, T1=T1, P2=P2, T2=T2)
        err = [(float(ref["X"]) - p.work) / float(ref["X"]) for p in paths]
        if min(err) < -1e-12:
            bad.append("above X")
        if abs(paths[-1].x[-1] - float(ref["xbar"])) > 1e-9:
            bad.append("end off xbar")
        worst = max(worst, err[-1])
    x, P1, T1, P2, T2 = OCP_ACTUATOR_OUTSIDE
    outside = oc.actuator_max_work(x, P1, T1, P2, T2, amb, geo, levels=OCP_LEVELS)[-1]
    X_out = float(ctx.c.actuator_exergy(x=x, P1=P1, T1=T1, P2=P2, T2=T2)["X"])
    detail = (f"{len(OCP_ACTUATOR)} states inside the stroke, N = {OCP_LEVELS[-1]}; path outside the stroke: "
              f"optimum {(X_out - outside.work) / X_out:.1%} below X" + (("; " + "; ".join(bad)) if bad else ""))
    return _outcome("4.3 optimal control: two chambers = actuator_exergy", ctx, worst, 1e-3, "relative", detail,
                    not bad)


CHECKS: tuple[Callable[[Context], Outcome], ...] = (
    storage_nonnegative,
    storage_zero_at_reference,
    equilibrium_root,
    symbolic_single,
    symbolic_exergy_check,
    symbolic_two,
    single_chamber_rate_on_c,
    two_chamber_rates_on_c,
    port_gains_on_c,
    identities_on_c,
    work_quadrature,
    exergy_path_quadrature,
    optimal_control_chamber,
    optimal_control_actuator,
)


def check_model(name: str, checks=CHECKS) -> list[Outcome]:
    """Run every obligation check for one model (the generated C must be current)."""
    ctx = context(name)
    outcomes = []
    for check in checks:
        start = time.perf_counter()
        try:
            outcome = check(ctx)
        except Exception as exc:  # a crashing check is a failed obligation, reported with its cause
            outcome = Outcome(check.__name__, name, False, float("inf"), 0.0, "", f"{type(exc).__name__}: {exc}")
        outcome.seconds = time.perf_counter() - start
        outcomes.append(outcome)
    return outcomes
