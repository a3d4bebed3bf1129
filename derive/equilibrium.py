"""Where the actuator, with its current masses, gives a prescribed force [THEORY §4.2, §5, §6.2; R].

Each chamber keeps its mass and moves along its process curve ``P V^n = const`` (``n = 1``
isothermal, ``n = gamma`` adiabatic). Moving the piston from ``x`` to ``x + delta`` gives
``P_i(x + delta) = P_i (1 + z_i)^-n`` with::

    y1 = L1o + x,  y2 = L2o - x,  z1 = delta/y1,  z2 = -delta/y2,  a = P1 A1,  b = P2 A2

and the offset ``delta`` solves the force balance [S 3.85, 3.90-3.91; §5]::

    a (1 + z1)^-n - b (1 + z2)^-n = G          G = Po Ap (equilibrium xbar) or Po Ap + Fad (x_d)

The left side falls strictly from +inf to -inf on ``delta in (-y1, y2)``, so the root is unique.

- isothermal [R]: multiplying out gives ``G delta^2 - B delta + e y1 y2 = 0``,
  ``B = G (y2 - y1) + a y1 + b y2``, ``e = a - b - G = Fa - Fad``. The root in the stroke is
  ``delta = 2 e y1 y2 / (B + sqrt(B^2 - 4 G e y1 y2))`` [THEORY §6.2]: finite for ``G = 0``
  (through rod, ``Fad = -Po Ap``) and free of cancellation for ``B >= 0``. ``B < 0`` happens in the
  envelope (a chamber near vacuum against a large ``G``); there ``B + sqrt(.)`` cancels, and the same
  sum is written ``-4 G c/(sqrt(.) - B)`` (both branches finite everywhere, see
  :func:`isothermal_offset`). Proved by tests/test_equilibrium.py::test_isothermal_root_*.
- adiabatic [R]: no closed form. Halley's method (cubic; each step one log and one exp per chamber,
  like Newton's, or near the balance the binomial series of ``(1+z)^gamma`` and no libm) on the
  singularity-free form ``r(delta) = a (1+z2)^gamma - (b + G (1+z2)^gamma)(1+z1)^gamma`` (``r`` has
  the sign of the force balance on the open stroke, so a sign test keeps a bracket), started from
  ``delta_iso/gamma`` (or, in the controller, from one Halley step from the balance where that step
  is nearly Newton's), bracketed in ``[-y1, y2]``, bisecting whenever the Halley point leaves the
  bracket, with a fixed number of iterations so it emits as straight-line C.
  tests/test_equilibrium.py proves the tolerance :data:`ADIABATIC_TOLERANCE` over the envelope
  :data:`ENVELOPE` on the generated C, and the controller's over its own envelope.

Other modules import :func:`equilibrium_offset` (CasADi) and :func:`isothermal_offset` (sympy).
"""
from __future__ import annotations

import contextlib
from fractions import Fraction

import casadi as ca
import sympy as sp

from .actuator import Cylinder
from .chamber import polytropic_index
from .gas import Gas
from .polynomial import estrin

# Halley iterations of the adiabatic root. With fewer, the worst case of the envelope below
# (a chamber near vacuum asked for a force it can only give almost fully compressed) is not yet
# converged; tests/test_equilibrium.py::test_the_iteration_count_is_needed_and_enough shows both.
ADIABATIC_ITERATIONS = 5
# Proved bound on |delta - delta_exact| (m) over ENVELOPE, on the generated double C.
ADIABATIC_TOLERANCE = 1e-14
# The envelope the root is proved on: chamber pressures (Pa) from near vacuum to the supply
# pressure (a multiple of Ps, so it follows the model), every stroke position including both
# ends, and desired forces up to the force of chamber 1 at 1.25 Ps.
ENVELOPE = {"P_min": 1.0e3, "P_max_over_Ps": 1.0, "F_max_over_Ps_A1": 1.25}

# Smallest volume ratio 1 + z the iteration evaluates: keeps log() and the quotient in the slope
# finite at the bracket ends (representable in float32 too). Roots in the envelope have
# 1 + z > 1e-4, far above it.
_MIN_VOLUME_RATIO = 1e-30
# The slope r' is negative near the root; where it is not, the Halley point is useless and the
# step bisects. Clamping r' below -_FLAT_SLOPE keeps r/r' finite (also in float32).
_FLAT_SLOPE = 1e-30
# |z_i| below this in both chambers: (1 + z)^gamma by its binomial series of POWER_SERIES_TERMS
# terms; the first omitted term is a hundredth of an ulp there (C(1.4, 10) R^10 = 1.6e-18)
POWER_SERIES_RADIUS = 1 / 32
POWER_SERIES_TERMS = 10


def offset_coordinates(x, cyl: Cylinder):
    """``(y1, y2) = (L1o + x, L2o - x)``: chamber lengths, the bracket of ``delta`` is ``(-y1, y2)``."""
    return cyl.L1o + x, cyl.L2o - x


def isothermal_offset(a, b, G, y1, y2):
    """Isothermal root ``delta`` of ``a/(1+z1) - b/(1+z2) = G`` (sympy; finite on every branch) [R].

    ``c = e y1 y2``, ``D = B^2 - 4 G c``. For ``B >= 0``: ``delta = 2c/(B + sqrt D)``. For ``B < 0``
    the denominator is written ``-4 G c/(sqrt D + |B|)`` (the same number, without cancellation); on
    the physical domain ``B + sqrt D > 0`` (shown in docs/theory.md), and ``sqrt D + |B| > 0`` where
    ``B >= 0`` leaves that branch untaken, so neither branch divides by zero.
    """
    e = a - b - G
    B = G * (y2 - y1) + a * y1 + b * y2
    c = e * y1 * y2
    root = sp.sqrt(sp.Max(B**2 - 4 * G * c, 0))
    denominator = sp.Piecewise((B + root, B >= 0), (-4 * G * c / (root + sp.Abs(B)), True))
    return 2 * c / denominator


def _iso_offset_casadi(a, b, G, y1, y2):
    """:func:`isothermal_offset` built directly in CasADi (same operations)."""
    e = a - b - G
    B = G * (y2 - y1) + a * y1 + b * y2
    c = e * y1 * y2
    root = ca.sqrt(ca.fmax(B * B - 4 * G * c, 0))
    denominator = ca.if_else(B >= 0, B + root, -4 * G * c / (root + ca.fabs(B)))
    return 2 * c / denominator


def binomial_coefficients(gamma: float, terms: int = POWER_SERIES_TERMS) -> list[float]:
    """``C(gamma, k) = prod_{j<k} (gamma - j)/(j + 1)``, ``k < terms``, computed exactly from the
    rational nearest ``gamma`` and rounded once: ``(1 + z)^gamma = sum_k C(gamma, k) z^k``."""
    g = Fraction(gamma).limit_denominator(10**6)
    if float(g) != float(gamma):
        g = Fraction(gamma)
    out, c = [], Fraction(1)
    for k in range(terms):
        out.append(float(c))
        c = c * (g - k) / (k + 1)
    return out


def _halley_correction(r, dr, ddr):
    """``(q/(1 - t), |t| < 1/2)`` with ``q = r/slope``, ``t = min(q r''/(2 slope), 1/2)``,
    ``slope = min(r', -_FLAT_SLOPE)``: Halley's correction ``r slope/max(slope^2 - r r''/2, slope^2/2)``
    as one division, and whether it is nearly Newton's."""
    slope = ca.fmin(dr, -_FLAT_SLOPE)
    correction = r * slope / ca.fmax(slope * slope - 0.5 * r * ddr, 0.5 * slope * slope)
    return correction, ca.fabs(r * ddr) < slope * slope


def _halley_from_balance(a, b, G, iy1, iy2, gamma: float):
    """``(delta, trusted)``: one Halley step of :func:`halley_step`'s residual from ``delta = 0``,
    where ``w1 = w2 = 1`` leave ``r``, ``r'`` and ``r''`` a few products (CasADi folds the zero; no
    series, no libm, no sqrt) [R]. Halley's step is off by O(delta^3) like a Padé root of the
    balance, but where the curvature term ``t = r r''/(2 r'^2)`` reaches 1/2 the ``1 - t`` form
    shrinks the step (far below the root, and a step from there barely moves: the early stop would
    end the iteration at once), so the start is ``trusted`` only where ``|t| < 1/2``.
    tests/test_equilibrium.py::test_the_controller_root_trusts_the_balance_start_only_where_it_is_nearly_newtons."""
    correction, trusted = _halley_correction(*adiabatic_residual(ca.SX(0.0), a, b, G, iy1, iy2, gamma))
    return -correction, trusted


def adiabatic_residual(delta, a, b, G, iy1, iy2, gamma):
    """``(r, dr/ddelta, d2r/ddelta2)`` of ``r = a w2 - (b + G w2) w1``, ``w_i = (1 + z_i)^gamma`` (CasADi) [R].

    ``iy_i = 1/y_i`` (computed once per root), ``z1 = delta iy1``, ``z2 = -delta iy2``. Where both
    ``|z_i| < POWER_SERIES_RADIUS`` (near the balance, every closed-loop step of the shipped
    scenarios) ``w_i`` is its binomial series in Estrin's order (no libm: a branch the emitted C
    takes instead of the ``log`` and ``exp``), elsewhere ``exp(gamma log v_i)``, ``v_i = 1 + z_i``
    clamped above 0. With ``q1 = iy1/v1``, ``q2 = -iy2/v2``: ``w1' = gamma w1 q1``,
    ``w2' = gamma w2 q2``, and ``w_i'' = (gamma - 1) w_i' q_i``."""
    z1, z2 = delta * iy1, -delta * iy2
    v1 = ca.fmax(1 + z1, _MIN_VOLUME_RATIO)
    v2 = ca.fmax(1 + z2, _MIN_VOLUME_RATIO)
    near = ca.logic_and(ca.fabs(z1) < POWER_SERIES_RADIUS, ca.fabs(z2) < POWER_SERIES_RADIUS)
    c = binomial_coefficients(gamma)
    w1 = ca.if_else(near, estrin(c, z1), ca.exp(gamma * ca.log(v1)))
    w2 = ca.if_else(near, estrin(c, z2), ca.exp(gamma * ca.log(v2)))
    q1, q2 = iy1 / v1, -iy2 / v2
    dw1, dw2 = gamma * w1 * q1, gamma * w2 * q2  # d w_i / d delta
    ddw1, ddw2 = (gamma - 1) * dw1 * q1, (gamma - 1) * dw2 * q2
    s = b + G * w2
    r = a * w2 - s * w1
    dr = (a - G * w1) * dw2 - s * dw1
    ddr = a * ddw2 - b * ddw1 - G * (ddw1 * w2 + 2 * dw1 * dw2 + w1 * ddw2)
    return r, dr, ddr


_STEPS: dict[tuple[float, bool], ca.Function] = {}
_INLINE = [False]


@contextlib.contextmanager
def inlined_steps():
    """Within this block :func:`halley_step` is an ordinary (inlined) CasADi function: roots built
    here are the same iteration written as plain SX, what a CasADi user would have (the
    benchmark's CasADi comparators, bench/run.py)."""
    _INLINE.append(True)
    try:
        yield
    finally:
        _INLINE.pop()


def steps_inlined() -> bool:
    """Whether the functions built now inline their shared steps (inside :func:`inlined_steps`);
    other modules' never-inlined helpers (derive/teleoperator.py) follow it too."""
    return _INLINE[-1]


def halley_step(gamma: float) -> ca.Function:
    """One bracketed, safeguarded Halley step ``[delta, lo, hi, a, b, G, y1, y2] -> [delta, lo, hi]``.

    ``r > 0`` means ``delta`` lies left of the root, so it replaces the lower end of the bracket,
    otherwise the upper; the Halley point ``delta - q/(1 - t)``, ``q = r/r'``, ``t = q r''/(2 r')``
    (cubic convergence, the same log and exp per chamber as a Newton step) is taken if it lies in
    the (closed) bracket, else the bracket's midpoint. ``t <= 1/2`` keeps the step within twice
    Newton's, with its sign (Halley's method in the ``1 - t`` form, e.g. Traub, *Iterative Methods
    for the Solution of Equations*, 1964).

    A CasADi function that is never inlined: every step of every root calls it, so the emitted C
    has one static function for the step instead of a copy per step (derive/emit_c.py; the
    adiabatic controller's firmware text, docs/embedding.md). Cached per ``gamma``."""
    gamma, inline = float(gamma), _INLINE[-1]
    if (gamma, inline) not in _STEPS:
        v = ca.SX.sym("v", 8)
        delta, lo, hi, a, b, G, iy1, iy2 = (v[i] for i in range(8))
        r, dr, ddr = adiabatic_residual(delta, a, b, G, iy1, iy2, gamma)
        left = r > 0
        lo = ca.if_else(left, delta, lo)
        hi = ca.if_else(left, hi, delta)
        halley = delta - _halley_correction(r, dr, ddr)[0]
        inside = ca.logic_and(halley >= lo, halley <= hi)
        delta = ca.if_else(inside, halley, 0.5 * (lo + hi))
        _STEPS[gamma, inline] = ca.Function("adiabatic_root_step", [v], [ca.vertcat(delta, lo, hi)],
                                            {} if inline else {"never_inline": True})
    return _STEPS[gamma, inline]


def adiabatic_offset(a, b, G, y1, y2, gamma, iterations: int = ADIABATIC_ITERATIONS,
                     settled: float | None = None, balance_start: float | None = None):
    """Adiabatic root ``delta``: ``iterations`` :func:`halley_step` calls from ``delta_iso/gamma`` in
    the bracket ``[-y1, y2]`` (CasADi SX) [R].

    With ``settled`` (m), a step after the first is taken only while the one before it moved
    ``delta`` by more than ``settled`` (``if_else``: the emitted C skips the step's ``log`` and
    ``exp`` calls, derive/emit_c.py::lazy_regions); a skipped step leaves ``delta`` and the bracket
    as they are, so every later one is skipped too. Halley converges cubically, so a step of at
    most ``settled`` leaves an error of order ``settled^3``/m^2; the tolerance with the early stop
    is proved like the full iteration's (tests/test_equilibrium.py).

    With ``balance_start``, the iteration starts from :func:`_halley_from_balance` where that start
    is trusted and has ``|z1|, |z2| < balance_start`` (near the balance it is off by O(z^3) instead
    of O(z^2), so the early stop comes a step sooner), else from ``delta_iso/gamma``."""
    step = halley_step(gamma)
    iy1, iy2 = 1 / y1, 1 / y2
    start = _iso_offset_casadi(a, b, G, y1, y2) / float(gamma)
    if balance_start is not None:
        near, trusted = _halley_from_balance(a, b, G, iy1, iy2, float(gamma))
        use = ca.logic_and(trusted, ca.logic_and(ca.fabs(near) < balance_start * y1,
                                                 ca.fabs(near) < balance_start * y2))
        start = ca.if_else(use, near, start)
    out = step(ca.vertcat(start, -y1, y2, a, b, G, iy1, iy2))
    if settled is None:
        for _ in range(iterations - 1):
            out = step(ca.vertcat(out[0], out[1], out[2], a, b, G, iy1, iy2))
        return out[0]

    def rest(previous, delta, lo, hi, remaining):
        """``delta`` after a step from ``previous``, then the ``remaining`` steps while each moves
        it by more than ``settled`` (nested: a later step is inside the branch of the one before)."""
        if remaining == 0:
            return delta
        nxt = step(ca.vertcat(delta, lo, hi, a, b, G, iy1, iy2))
        return ca.if_else(ca.fabs(delta - previous) > settled,
                          rest(delta, nxt[0], nxt[1], nxt[2], remaining - 1), delta)

    return rest(start, out[0], out[1], out[2], iterations - 1)


def equilibrium_offset(x, P1, P2, G, cyl: Cylinder, process: str, gas: Gas,
                       iterations: int = ADIABATIC_ITERATIONS, settled: float | None = None,
                       balance_start: float | None = None):
    """``delta = x_ref - x`` where ``P1(x_ref) A1 - P2(x_ref) A2 = G`` along the process curves (CasADi).

    Arguments: ``x, P1, P2, G`` CasADi SX (m, Pa, Pa, N); ``cyl`` a :class:`Cylinder`, ``gas`` a
    :class:`Gas` (numbers, e.g. ``Cylinder.from_model(model)``), ``process`` ``"isothermal"`` or
    ``"adiabatic"``. ``G = Po Ap`` gives the equilibrium ``xbar = x + delta`` [S 3.85, 3.90];
    ``G = Po Ap + Fad`` the virtual position ``x_d = x + delta`` of §5 / §6.2. Returns SX ``delta``
    (m), strictly inside ``(-y1, y2)`` with ``y1 = L1o + x``, ``y2 = L2o - x``. The isothermal root is
    closed form; the adiabatic one takes ``iterations`` Halley steps (the default is proved to
    :data:`ADIABATIC_TOLERANCE` m over :data:`ENVELOPE`), stopping early once a step moves it by
    at most ``settled`` m when that is given, from the balance's Halley step within ``balance_start``
    (:func:`adiabatic_offset`). Pressures after the move:
    ``P_i (1 + z_i)^-n`` (:func:`reference_pressures`).
    """
    A1, A2 = float(cyl.A1), float(cyl.A2)
    y1 = float(cyl.L1o) + x
    y2 = float(cyl.L2o) - x
    a, b = P1 * A1, P2 * A2
    if process == "isothermal":
        return _iso_offset_casadi(a, b, G, y1, y2)
    if process == "adiabatic":
        return adiabatic_offset(a, b, G, y1, y2, float(gas.gamma), iterations, settled, balance_start)
    polytropic_index(process, gas)  # raises with the allowed names
    raise AssertionError


def reference_pressures(x, P1, P2, delta, cyl: Cylinder, process: str, gas: Gas):
    """``(P1 (1+z1)^-n, P2 (1+z2)^-n)``: each chamber's pressure at ``x + delta`` (CasADi or sympy)."""
    n = polytropic_index(process, gas)
    is_casadi = any(isinstance(v, (ca.SX, ca.MX, ca.DM)) for v in (x, P1, P2, delta))
    y1, y2 = offset_coordinates(x, cyl)
    if is_casadi:
        y1, y2 = float(cyl.L1o) + x, float(cyl.L2o) - x
        n = float(n)
        v1, v2 = 1 + delta / y1, 1 - delta / y2
        if n == 1.0:
            return P1 / v1, P2 / v2
        return P1 * ca.exp(-n * ca.log(v1)), P2 * ca.exp(-n * ca.log(v2))
    v1, v2 = 1 + delta / y1, 1 - delta / y2
    return P1 * v1**(-n), P2 * v2**(-n)
