"""The divided forms of force error, error energy and port effort [THEORY §6.2; R].

With ``delta = x_d - x`` the offset to the virtual position where the actuator (its masses moved
along the process curves) gives the desired force, and ``z1 = delta/y1``, ``z2 = -delta/y2``
(``y1 = L1o + x``, ``y2 = L2o - x``), the quantities that vanish at ``Fa = Fad`` divide by
``delta`` into finite functions of ``z`` (``n`` = 1 isothermal, ``gamma`` adiabatic)::

    (Fa - Fad)/delta = a K(z1)/y1 + b K(z2)/y2,              K(z) = (1 - (1+z)^-n)/z
    W_e/delta        = a g(z1) - b g(z2)                       (a = P1 A1, b = P2 A2)
        g_iso(z) = (ln(1+z) - z/(1+z))/z
        g_adb(z) = ((1 - (1+z)^(1-gamma))/(gamma-1) - z (1+z)^-gamma)/z
    Phi_i/(R T_i z_i) = H(z_i),  H_iso(z) = ln(1+z)/z,  H_adb(z) = gamma (1 - (1+z)^(1-gamma))/((gamma-1) z)

Each is evaluated through ``log1p``/``expm1`` (no cancellation in ``1 - (1+z)^-n``; the
isothermal ``K_iso(z) = 1/(1+z)`` cancels nowhere and is evaluated as that) and, for
``|z| < Z_SERIES``, through its Taylor polynomial derived here by sympy to ``SERIES_ORDER`` terms
(evaluated in Estrin's order, derive/polynomial.py),
so there is no 0/0 anywhere and the float32 build keeps its accuracy near ``Fa = Fad``
(``g`` still cancels like ``eps/|z|`` outside the series range). Proven in tests/test_divided.py:
the closed forms equal the definitions, the series match the functions at the switch point,
and ``delta * (...)`` reproduces ``Fa - Fad``, ``W_e`` and ``Phi``.
"""
from __future__ import annotations

import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p

from .polynomial import estrin

Z_SERIES = sp.Rational(1, 100)  # |z| below this: Taylor polynomial
SERIES_ORDER = 10  # terms z^0 .. z^9: relative truncation ~ |z|^9 = 1e-18 at the switch
Z_FLOOR = sp.Rational(-999999, 1000000)  # z > -1 always (delta is bracketed); clamp for safety

z = sp.Symbol("z", real=True)


def _power_minus_one(exponent, zz):
    """``(1+z)^exponent - 1`` without cancellation."""
    return expm1(exponent * log1p(zz))


def force_quotient_exact(zz, n):
    """``K(z) = (1 - (1+z)^-n)/z``; for ``n == 1`` exactly ``1/(1+z)``, which does not cancel."""
    if n == 1:
        return 1 / (1 + zz)
    return -_power_minus_one(-n, zz) / zz


def energy_quotient_exact(zz, n):
    """``g(z)``: isothermal for ``n == 1``, adiabatic otherwise."""
    if n == 1:
        return (log1p(zz) - zz / (1 + zz)) / zz
    return (-_power_minus_one(1 - n, zz) / (n - 1) - zz * sp.exp(-n * log1p(zz))) / zz


def effort_quotient_exact(zz, n):
    """``H(z)``: ``ln(1+z)/z`` (isothermal) or ``gamma (1 - (1+z)^(1-gamma))/((gamma-1) z)``."""
    if n == 1:
        return log1p(zz) / zz
    return -n * _power_minus_one(1 - n, zz) / ((n - 1) * zz)


def definitions(n):
    """The same three quotients written directly from their definitions (the proof's reference)."""
    K = (1 - (1 + z) ** (-n)) / z
    if n == 1:
        g = (sp.log(1 + z) - z / (1 + z)) / z
        H = sp.log(1 + z) / z
    else:
        g = ((1 - (1 + z) ** (1 - n)) / (n - 1) - z * (1 + z) ** (-n)) / z
        H = n * (1 - (1 + z) ** (1 - n)) / ((n - 1) * z)
    return {"K": K, "g": g, "H": H}


def series_polynomial(expr, order: int = SERIES_ORDER) -> sp.Expr:
    """Taylor polynomial of ``expr(z)`` at 0 with ``order`` terms, in Estrin's order
    (derive/polynomial.py: ``ceil(log2 order)`` levels where Horner's rule is one chain of
    ``order - 1`` multiply-adds)."""
    poly = sp.series(expr, z, 0, order).removeO()
    return estrin(sp.Poly(poly, z).all_coeffs()[::-1], z)


def _piecewise(exact, zz, n, name):
    poly = series_polynomial(definitions(n)[name]).subs(z, zz)
    small = sp.Abs(zz) < Z_SERIES
    # the exact branch sees a z pushed out of the series range, so it is finite when not taken
    z_far = sp.Piecewise((Z_SERIES, small), (sp.Max(zz, Z_FLOOR), True))
    return sp.Piecewise((poly, small), (exact(z_far, n), True))


def force_quotient(zz, n):
    """``K(z)``, safe for every ``z > -1`` (series near 0). The isothermal ``K = 1/(1+z)`` needs no
    series and no libm: one add and one division (tests/test_divided.py)."""
    if n == 1:
        return force_quotient_exact(sp.Max(zz, Z_FLOOR), n)
    return _piecewise(force_quotient_exact, zz, n, "K")


def energy_quotient(zz, n):
    """``g(z)``, safe for every ``z > -1`` (series near 0)."""
    return _piecewise(energy_quotient_exact, zz, n, "g")


def effort_quotient(zz, n):
    """``H(z)``, safe for every ``z > -1`` (series near 0)."""
    return _piecewise(effort_quotient_exact, zz, n, "H")
