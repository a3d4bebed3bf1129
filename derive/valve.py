"""Valve mass flow [THEORY §2; seed Eqs. 3.26-3.28, 3.83-3.84].

Orifice of effective area ``u`` (m^2, discharge included) from ``(Pu, Tu)`` to ``Pd``::

    mdot = u Psi(Pu, Pd, Tu),   r = Pd/Pu
    Psi  = C1 Pu / sqrt(R Tu)                                         r <= Pcr (choked)
    Psi  = C2 Pu / sqrt(R Tu) r^(1/gamma) sqrt(1 - r^((gamma-1)/gamma))   Pcr < r <= r_lam
    Psi  = Psi(r_lam) (1 - r)/(1 - r_lam)                             r > r_lam (laminar, [R])

The laminar segment [R] is matched in value at ``r_lam``; it makes ``dPsi/dPd`` finite at
``Pd = Pu``, where the isentropic law has an infinite slope. Flow reverses for ``Pd > Pu``:
``Psi(Pu, Pd) = -Psi(Pd, Pu)``, with ``Tu`` the temperature of the gas that flows. Both sides give
the same slope ``-Psi(r_lam)/((1 - r_lam) sqrt(R Tu))`` at ``Pd = Pu``, so Psi is C^1 there
(tests/test_valve.py). The subsonic branch is written with one ``log1p`` and one ``expm1``
instead of two ``pow`` calls, which is exact, cancellation-free as ``r -> 1``, and cheaper in float.
The law is written in the relative drop ``d = (Pu - Pd)/Pu`` (exact for near-equal pressures) and
every Piecewise branch takes a clamped drop, so no branch can produce NaN/Inf when not taken.

The controller's design valve (derive/hpa.py) and the truth plant's (derive/plant.py) write the
subsonic branch as ``sqrt(d) p(t)``, a polynomial fitted per model to the law at 40 digits
(:func:`subsonic_polynomial`, :func:`fitted_flow_shape`, [R] tests/test_valve.py): the same numbers
to within rounding, with no libm call (none on the controller's longest dependency chain, and the
plant's 20 RK4 sub-steps per control step were mostly these calls). ``valve_flow`` and the analysis
functions keep the closed form, the reference the fit is checked against.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p

from .gas import Gas


def critical_ratio(gamma: sp.Expr) -> sp.Expr:
    """``Pcr = (2/(gamma+1))^(gamma/(gamma-1))`` [S 3.27]."""
    return (2 / (gamma + 1)) ** (gamma / (gamma - 1))


def choked_coefficient(gamma: sp.Expr) -> sp.Expr:
    """``C1 = sqrt(gamma (2/(gamma+1))^((gamma+1)/(gamma-1)))`` [S 3.27]."""
    return sp.sqrt(gamma * (2 / (gamma + 1)) ** ((gamma + 1) / (gamma - 1)))


def subsonic_coefficient(gamma: sp.Expr) -> sp.Expr:
    """``C2 = sqrt(2 gamma/(gamma-1))`` [S 3.27]."""
    return sp.sqrt(2 * gamma / (gamma - 1))


def isentropic_shape(r: sp.Expr, gamma: sp.Expr) -> sp.Expr:
    """``C2 r^(1/gamma) sqrt(1 - r^((gamma-1)/gamma))`` for ``0 < r <= 1`` [S 3.27]."""
    return subsonic_coefficient(gamma) * r ** (1 / gamma) * sp.sqrt(1 - r ** ((gamma - 1) / gamma))


def isentropic_shape_of_drop(d: sp.Expr, gamma: sp.Expr) -> sp.Expr:
    """The subsonic shape at ``r = 1 - d``: one log1p and one expm1 instead of two pow calls.

    With ``t = r^((gamma-1)/gamma) - 1 = expm1(log1p(-d) (gamma-1)/gamma)``, ``r^(1/gamma) = r/(1+t)``
    and ``1 - r^((gamma-1)/gamma) = -t``, both without cancellation."""
    t = expm1(log1p(-d) * (gamma - 1) / gamma)
    return subsonic_coefficient(gamma) * (1 - d) / (1 + t) * sp.sqrt(-t)


def flow_shape(d: sp.Expr, gamma: sp.Expr, r_lam: sp.Expr) -> sp.Expr:
    """Dimensionless ``Psi sqrt(R Tu)/Pu`` as a function of the relative drop ``d = 1 - r = (Pu - Pd)/Pu``.

    [S 3.27; laminar R]. Written in ``d`` rather than ``r`` so that a near-equal pair of pressures
    keeps its relative accuracy (``Pu - Pd`` is exact in floating point, ``1 - Pd/Pu`` is not),
    and ``log r = log1p(-d)``. Branches: choked for ``d >= 1 - Pcr``, subsonic for
    ``d >= 1 - r_lam``, laminar (linear in ``d``) below.
    """
    pcr = critical_ratio(gamma)
    d_sub = sp.Min(sp.Max(d, 1 - r_lam), 1 - pcr)  # clamped: the branch is finite off its range
    subsonic = isentropic_shape_of_drop(d_sub, gamma)
    laminar = isentropic_shape(r_lam, gamma) * d / (1 - r_lam)
    return sp.Piecewise(
        (choked_coefficient(gamma), d >= 1 - pcr),
        (subsonic, d >= 1 - r_lam),
        (laminar, True),
    )


# The design valve's subsonic shape as a polynomial (:func:`subsonic_polynomial`): its least degree
# whose error in double arithmetic, over 4001 drops spanning the subsonic range, is at most this
# (relative; the log1p/expm1 form's own rounding is of the same order).
SUBSONIC_FIT_TOLERANCE = 5e-16
SUBSONIC_FIT_POINTS = 4001


def split_horner(coefficients, t):
    """``sum a_i t^i`` as ``E(t^2) + t O(t^2)``: two Horner chains of half the length (float or sympy)."""
    s = t * t
    even, odd = coefficients[0::2], coefficients[1::2]

    def horner(cs):
        r = cs[-1]
        for c in reversed(cs[:-1]):
            r = r * s + c
        return r

    return horner(even) + t * horner(odd)


@functools.lru_cache(maxsize=None)
def subsonic_polynomial(gamma: sp.Expr, r_lam: sp.Expr) -> tuple[float, float, tuple[float, ...]]:
    """``(centre, 1/half_width, a)``: the subsonic shape over its range ``d`` in ``[1 - r_lam, 1 - Pcr]``
    as ``sqrt(d) p(t)``, ``t = (d - centre)/half_width`` in ``[-1, 1]``, ``p(t) = sum a_i t^i`` [R].

    ``shape(d)/sqrt(d) = C2 (1-d)^(1/gamma) sqrt((1 - (1-d)^((gamma-1)/gamma))/d)`` is analytic on a
    disc around the range (its nearest singularity is ``d = 1``), so its Chebyshev interpolant
    converges geometrically: about 18 terms for air. The interpolant is computed with mpmath at 40
    digits and written in powers of ``t`` (the coefficients stay below 2 in size: no cancellation),
    and the degree is the least whose error, evaluated in double exactly as the emitted C does
    (:func:`split_horner`), is within :data:`SUBSONIC_FIT_TOLERANCE` at
    :data:`SUBSONIC_FIT_POINTS` drops spanning the range (tests/test_valve.py checks it against the
    law at 40 digits elsewhere too). It replaces one ``log1p``, one ``expm1`` and a division by
    about 40 multiplications and additions, off the libm latency."""
    import mpmath

    with mpmath.workdps(40):
        g, rl = (mpmath.mpf(sp.Rational(v).p) / sp.Rational(v).q for v in (gamma, r_lam))
        k = (g - 1) / g
        c2 = mpmath.sqrt(2 * g / (g - 1))
        pcr = (2 / (g + 1)) ** (g / (g - 1))
        lo, hi = 1 - rl, 1 - pcr
        centre, half = (lo + hi) / 2, (hi - lo) / 2

        def shape(d):
            return c2 * (1 - d) ** (1 / g) * mpmath.sqrt(1 - (1 - d) ** k)

        drops = [float(lo + (hi - lo) * i / (SUBSONIC_FIT_POINTS - 1)) for i in range(SUBSONIC_FIT_POINTS)]
        drops = [d for d in drops if d > 0]  # the shape is 0 at d = 0, as sqrt(d) p(t) is
        reference = [shape(mpmath.mpf(d)) for d in drops]
        for degree in range(8, 40):
            n = degree + 1
            angles = [mpmath.pi * (j + mpmath.mpf(1) / 2) / n for j in range(n)]
            values = [shape(centre + half * mpmath.cos(a)) / mpmath.sqrt(centre + half * mpmath.cos(a))
                      for a in angles]
            cheb = [2 * mpmath.fsum(v * mpmath.cos(m * a) for v, a in zip(values, angles)) / n for m in range(n)]
            cheb[0] /= 2
            basis = [[mpmath.mpf(1)], [mpmath.mpf(0), mpmath.mpf(1)]]  # T_m in powers of t
            while len(basis) < n:
                nxt = [mpmath.mpf(0)] + [2 * v for v in basis[-1]]
                for i, v in enumerate(basis[-2]):
                    nxt[i] -= v
                basis.append(nxt)
            power = [mpmath.mpf(0)] * n
            for m in range(n):
                for i, v in enumerate(basis[m]):
                    power[i] += cheb[m] * v
            a = tuple(float(v) for v in power)
            c, inv_h = float(centre), float(1 / half)
            worst = max(abs(math.sqrt(d) * split_horner(a, (d - c) * inv_h) - float(r)) / float(r)
                        for d, r in zip(drops, reference))
            if worst <= SUBSONIC_FIT_TOLERANCE:
                return c, inv_h, a
    raise ValueError(f"valve: no polynomial of degree < 40 meets {SUBSONIC_FIT_TOLERANCE:g} on the subsonic range "
                     f"(gamma = {gamma}, laminar_ratio = {r_lam})")


# The truth plant's laminar ratio is a runtime parameter below 1 (derive/plant.py): its valve's
# polynomial is fitted over the whole subsonic range down to d = 0.
PLANT_FIT_RATIO = sp.Integer(1)


def fitted_flow_shape(d: sp.Expr, gamma: sp.Expr, r_lam: sp.Expr, fit_ratio: sp.Expr, polynomial=None) -> sp.Expr:
    """:func:`flow_shape` with its subsonic branch as :func:`subsonic_polynomial` fitted over
    ``[1 - fit_ratio, 1 - Pcr]`` (numbers ``gamma`` and ``fit_ratio >= r_lam``). The same law to
    within rounding, without libm. The controller's design valve fits its own ``r_lam``; the truth
    plant, whose ``r_lam`` is a parameter, :data:`PLANT_FIT_RATIO`, and takes the laminar end's
    value from the polynomial too (no ``pow`` on the parameter). ``polynomial``: an undefined sympy
    function standing for ``p(t)`` (derive/hpa.py translates it to one shared C helper, so the
    firmware holds the coefficients once); None writes ``p(t)`` out."""
    pcr = critical_ratio(gamma)
    centre, inv_h, a = subsonic_polynomial(gamma, fit_ratio)

    def fitted(drop):
        t = (drop - sp.Float(centre, 53)) * sp.Float(inv_h, 53)
        p = split_horner([sp.Float(v, 53) for v in a], t) if polynomial is None else polynomial(t)
        return sp.sqrt(drop) * p

    d_sub = sp.Min(sp.Max(d, 1 - r_lam), 1 - pcr)
    subsonic = fitted(d_sub)
    at_laminar_end = isentropic_shape(r_lam, gamma) if sp.sympify(r_lam).is_number else fitted(1 - r_lam)
    laminar = at_laminar_end * d / (1 - r_lam)
    return sp.Piecewise(
        (choked_coefficient(gamma), d >= 1 - pcr),
        (subsonic, d >= 1 - r_lam),
        (laminar, True),
    )


def mass_flux(Pu: sp.Expr, Pd: sp.Expr, Tu: sp.Expr, gas: Gas, r_lam: sp.Expr, fit_ratio: sp.Expr | None = None,
              polynomial=None) -> sp.Expr:
    """Signed ``Psi(Pu, Pd, Tu)`` in kg/(m^2 s): positive from ``Pu`` to ``Pd``, reversed for ``Pd > Pu``
    (``fit_ratio``: the subsonic branch as a fitted polynomial, :func:`fitted_flow_shape`; None: the
    closed form)."""
    high = sp.Max(Pu, Pd)
    low = sp.Min(Pu, Pd)
    direction = sp.Piecewise((1, Pu >= Pd), (-1, True))
    d = (high - low) / high
    shape = (flow_shape(d, gas.gamma, r_lam) if fit_ratio is None
             else fitted_flow_shape(d, gas.gamma, r_lam, fit_ratio, polynomial))
    return direction * high / sp.sqrt(gas.R * Tu) * shape


def orifice_flow(Pu, Pd, Tu, u, gas: Gas, r_lam) -> sp.Expr:
    """``mdot = u Psi(Pu, Pd, Tu)`` [S 3.26]."""
    return u * mass_flux(Pu, Pd, Tu, gas, r_lam)


def five_three_flows(P1, P2, T1, T2, u, Ps, gas: Gas, r_lam) -> tuple[sp.Expr, sp.Expr]:
    """Chamber inflows of one 5/3 valve with signed opening ``u`` [S 3.83-3.84].

    ``u >= 0``: supply -> 1 and 2 -> ambient; ``u < 0``: 1 -> ambient and supply -> 2. The flow is
    linear in the opening, so ``mdot1 = u Psi(path 1)`` and ``mdot2 = -u Psi(path 2)`` with the
    path's end pressures selected by the sign of ``u``: one flow function per chamber. Upstream
    temperatures are the chamber temperatures, also for supply flow, as in the dissertation's
    design model [S p. 31].
    """
    Po = gas.Po
    opening = u >= 0

    def pick(if_open, if_closed):
        return sp.Piecewise((if_open, opening), (if_closed, True))

    mdot1 = u * mass_flux(pick(Ps, P1), pick(P1, Po), T1, gas, r_lam)
    mdot2 = -u * mass_flux(pick(P2, Ps), pick(Po, P2), T2, gas, r_lam)
    return mdot1, mdot2


def three_two_flow(P, T, u, Ps, gas: Gas, r_lam) -> sp.Expr:
    """Inflow into a chamber through its own 3/2 valve with signed opening ``u`` [THEORY §2, §9; S-struct ch. 8].

    ``u > 0``: supply -> chamber; ``u < 0``: chamber -> ambient; ``u = 0``: closed. Same law as the 5/3
    valve's chamber-1 path, ``mdot = u Psi(Ps, P, T)`` for ``u >= 0`` and ``u Psi(P, Po, T)`` for ``u < 0``,
    with the supply pressure ``Ps`` an argument: the controller passes the *measured* supply pressure
    ``Ps_hat`` (THEORY §9: a constant supply pressure biases any efficiency comparison). Upstream
    temperature the chamber's, as the design model of [S p. 31]. NaN-safe like :func:`mass_flux`
    (tests/test_valve.py::test_three_two_*)."""
    opening = u >= 0
    up = sp.Piecewise((Ps, opening), (P, True))
    down = sp.Piecewise((P, opening), (gas.Po, True))
    return u * mass_flux(up, down, T, gas, r_lam)


def functions(model) -> list:
    """The valve functions every model emits (with a 3/2 pair also ``valve_flow_32``)."""
    from .gas import exact
    from .spec import FunctionSpec, Port, scalar_symbols

    gas = Gas.from_model(model)
    r_lam = exact(model["valve"]["laminar_ratio"])
    Ps = exact(model["supply"]["Ps"])
    s = scalar_symbols("Pu Pd Tu u P1 P2 T1 T2")
    single = FunctionSpec(
        name="valve_flow",
        doc="mass flow through one orifice, reversing for Pd > Pu, laminar near Pd = Pu",
        source="[S 3.26-3.28]; laminar region [R] tests/test_valve.py",
        inputs=[Port("Pu", "Pa", "upstream pressure"), Port("Pd", "Pa", "downstream pressure"),
                Port("Tu", "K", "temperature of the gas that flows"),
                Port("u", "m^2", "effective orifice area")],
        outputs=[Port("mdot", "kg/s", "mass flow from Pu to Pd")],
        symbols=s,
        sympy_outputs={"mdot": orifice_flow(s["Pu"], s["Pd"], s["Tu"], s["u"], gas, r_lam)},
    )
    mdot1, mdot2 = five_three_flows(s["P1"], s["P2"], s["T1"], s["T2"], s["u"], Ps, gas, r_lam)
    pair = FunctionSpec(
        name="valve_flows",
        doc="chamber inflows of the 5/3 valve with the model's supply and ambient",
        source="[S 3.83-3.84]",
        inputs=[Port("P1", "Pa", "chamber 1 pressure"), Port("P2", "Pa", "chamber 2 pressure"),
                Port("T1", "K", "chamber 1 temperature"), Port("T2", "K", "chamber 2 temperature"),
                Port("u", "m^2", "signed opening: > 0 supply -> 1 and 2 -> ambient")],
        outputs=[Port("mdot1", "kg/s", "inflow into chamber 1"),
                 Port("mdot2", "kg/s", "inflow into chamber 2")],
        symbols=s,
        sympy_outputs={"mdot1": mdot1, "mdot2": mdot2},
    )
    if model["valve"].get("kind", "5/3") == "5/3":
        return [single, pair]
    s32 = scalar_symbols("P T u Ps")
    three_two = FunctionSpec(
        name="valve_flow_32",
        doc="inflow into a chamber through its 3/2 valve, supply pressure an input (the measured Ps_hat)",
        source="[S-struct ch. 8] THEORY §2, §9; tests/test_valve.py::test_three_two_*",
        inputs=[Port("P", "Pa", "chamber pressure"), Port("T", "K", "chamber temperature"),
                Port("u", "m^2", "signed opening: > 0 supply -> chamber, < 0 chamber -> ambient"),
                Port("Ps", "Pa", "supply pressure (measured)")],
        outputs=[Port("mdot", "kg/s", "inflow into the chamber")],
        symbols=s32,
        sympy_outputs={"mdot": three_two_flow(s32["P"], s32["T"], s32["u"], s32["Ps"], gas, r_lam)},
    )
    return [single, three_two]


# ---------------------------------------------------------------------------------------------
# The real valve as its datasheet gives it: ISO 6358-1 flow-rate characteristics [R]
#
# ISO 6358-1:2013 (flow-rate characteristics of components using compressible fluids; the 1989
# edition has m = 1/2) writes the mass flow through a component from upstream (p1, T1) to p2 as
#
#     qm = C rho0 p1 sqrt(T0/T1)                                     p2/p1 <= b   (choked)
#     qm = C rho0 p1 sqrt(T0/T1) [1 - ((p2/p1 - b)/(1 - b))^2]^m     p2/p1 >  b   (subsonic)
#
# with the sonic conductance C (m^3/(s Pa)), the critical pressure ratio b, the subsonic index m
# and the standard reference atmosphere of ISO 8778 (ANR): T0 = 293.15 K, p0 = 100 kPa,
# rho0 = 1.185 kg/m^3. Simscape's "Orifice ISO 6358" and MapleSim's "Orifice ISO 6358" implement the
# same law (m = 1/2, with a linear laminar end near p2/p1 -> 1, as here).

ISO_REFERENCE_PRESSURE = 1.0e5  # Pa: p0 of ISO 8778's standard reference atmosphere
ISO_REFERENCE_TEMPERATURE = 293.15  # K: T0
ISO_REFERENCE_DENSITY = 1.185  # kg/m^3: rho0 (moist air at 65 % relative humidity, ISO 8778)
ISO_SUBSONIC_INDEX = 0.5  # m when the datasheet gives none (ISO 6358:1989's ellipse)
# the standard nominal flow qn (VDI 3290, the "Normalnenndurchfluss" datasheets quote): the flow at
# ANR through the valve from 6 bar to 5 bar gauge, here on the 100 kPa reference atmosphere
NOMINAL_FLOW_PRESSURES = (7.0e5, 6.0e5)  # Pa absolute: (p1, p2)
ISO_LARGEST_CRITICAL_RATIO = 0.9  # b is clamped to [0, 0.9] inside the plant (finite on every input)


def iso6358_shape(d: sp.Expr, b: sp.Expr, m: sp.Expr, r_lam: sp.Expr) -> sp.Expr:
    """``qm / (C rho0 p1 sqrt(T0/T1))`` of ISO 6358-1 as a function of the relative drop ``d = 1 - p2/p1`` [R].

    With ``q = d/(1 - b)``: ``1 - ((r - b)/(1 - b))^2 = q (2 - q)`` (cancellation-free for small
    ``d``), so the subsonic branch is ``(q (2 - q))^m``, 1 at ``q = 1`` (``r = b``: continuous with
    the choked branch). Its slope in ``d`` is infinite at ``d = 0`` for ``m < 1``; below
    ``d = 1 - r_lam`` the law is linear in ``d``, matched in value at ``r_lam`` (valve.py's laminar
    end, Simscape's too). Every branch takes a clamped argument: finite for any ``d`` and for
    ``0 <= b < r_lam < 1``, ``m > 0``.
    """
    span = 1 - b
    d_sub = sp.Min(sp.Max(d, 1 - r_lam), span)  # clamped: the branch is finite off its range
    q = d_sub / span
    subsonic = (q * (2 - q)) ** m
    q_lam = (1 - r_lam) / span
    laminar = (q_lam * (2 - q_lam)) ** m * d / (1 - r_lam)
    return sp.Piecewise((1, d >= span), (subsonic, d >= 1 - r_lam), (laminar, True))


def iso6358_mass_flux(Pu, Pd, Tu, gas: Gas, b, m, r_lam) -> sp.Expr:
    """Signed flux per unit equivalent area (kg/(m^2 s)) of the ISO 6358 law [R].

    ``S iso6358_mass_flux = C rho0 Pu sqrt(T0/Tu) shape`` for the equivalent area
    ``S = C rho0 sqrt(R T0)/C1`` (:func:`equivalent_area`): ``C1 Pu/sqrt(R Tu)`` is the choked flux of
    ``mass_flux``, so an ISO valve and the isentropic orifice of area ``S`` choke alike and differ only
    in the subsonic shape. Reversed for ``Pd > Pu`` like ``mass_flux``.
    """
    high = sp.Max(Pu, Pd)
    low = sp.Min(Pu, Pd)
    direction = sp.Piecewise((1, Pu >= Pd), (-1, True))
    return (direction * choked_coefficient(gas.gamma) * high / sp.sqrt(gas.R * Tu)
            * iso6358_shape((high - low) / high, b, m, r_lam))


def iso6358_ratio_shape(r: float, b: float, m: float) -> float:
    """The standard's subsonic factor ``[1 - ((r - b)/(1 - b))^2]^m`` (1 for ``r <= b``), in floats."""
    if r <= b:
        return 1.0
    return (1.0 - ((r - b) / (1.0 - b)) ** 2) ** m


def equivalent_area(C: float, R: float, gamma: float) -> float:
    """Effective area ``S = C rho0 sqrt(R T0)/C1`` (m^2) of a sonic conductance ``C`` (m^3/(s Pa)) [R].

    From equal choked flows: ``C rho0 p1 sqrt(T0/T1) = S C1 p1/sqrt(R T1)`` for every ``p1, T1``
    (tests/test_plant_mismatch.py). For air (``R = 287.05``, ``gamma = 1.4``) ``S = 502.0 C``: 5.02 mm^2
    per dm^3/(s bar), the "S = 5 C" of pneumatic catalogues.
    """
    c1 = math.sqrt(gamma * (2.0 / (gamma + 1.0)) ** ((gamma + 1.0) / (gamma - 1.0)))
    return C * ISO_REFERENCE_DENSITY * math.sqrt(R * ISO_REFERENCE_TEMPERATURE) / c1


def conductance_of_nominal_flow(qn: float, b: float, m: float) -> float:
    """Sonic conductance ``C = qn / (p1 [1 - ((p2/p1 - b)/(1 - b))^2]^m)`` of a nominal flow ``qn`` [R].

    ``qn`` (m^3/s at ANR, i.e. ``qm/rho0``) is the flow from ``p1 = 7 bar`` to ``p2 = 6 bar`` absolute at
    ``T1 = T0`` (:data:`NOMINAL_FLOW_PRESSURES`); the standard's law at that point solved for ``C``.
    """
    p1, p2 = NOMINAL_FLOW_PRESSURES
    return qn / (p1 * iso6358_ratio_shape(p2 / p1, b, m))


@dataclass(frozen=True)
class Datasheet:
    """A valve given as its datasheet does: ISO 6358 ``C, b, m`` and the equivalent area ``S``."""

    C: float  # m^3/(s Pa)
    b: float
    m: float
    S: float  # m^2: equivalent_area(C)


def datasheet(valve: dict, R: float, gamma: float) -> Datasheet | None:
    """The datasheet valve of a model file's ``valve`` table, or None when it gives only ``u_max``.

    ``sonic_conductance`` (with ``critical_ratio``, ``subsonic_index``) or ``nominal_flow``; a missing
    ``critical_ratio`` is the isentropic nozzle's ``Pcr(gamma)`` (0.528), a missing ``subsonic_index``
    1/2."""
    if "sonic_conductance" not in valve and "nominal_flow" not in valve:
        return None
    b = float(valve.get("critical_ratio", (2.0 / (gamma + 1.0)) ** (gamma / (gamma - 1.0))))
    m = float(valve.get("subsonic_index", ISO_SUBSONIC_INDEX))
    C = (float(valve["sonic_conductance"]) if "sonic_conductance" in valve
         else conductance_of_nominal_flow(float(valve["nominal_flow"]), b, m))
    return Datasheet(C, b, m, equivalent_area(C, R, gamma))
