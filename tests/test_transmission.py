"""Cylinder transmissions r(theta) of the crawler leg (derive/transmission.py) [THEORY §8; R]."""
import math

import numpy as np
import pytest
import sympy as sp

from derive import transmission
from leg_rig import load_leg_rig

Q = sp.Symbol("q", real=True)


def _mounts():
    return transmission.mounts_from_model(load_leg_rig())


def _numeric(mount):
    x = sp.lambdify(Q, mount.position(Q), "math")
    r = sp.lambdify(Q, mount.moment_arm(Q), "math")
    return x, r


def test_piston_is_at_mid_stroke_at_the_posture_and_at_the_stops_at_the_ends_of_the_joint_range():
    for m in _mounts():
        x, _ = _numeric(m)
        lo, hi = m.joint_range()
        assert x(0.0) == pytest.approx(0.05, abs=1e-15)
        assert x(lo) == pytest.approx(0.0, abs=1e-12) and x(hi) == pytest.approx(0.1, abs=1e-12)
        assert math.degrees(lo) == pytest.approx(-42.26, abs=0.01) and math.degrees(hi) == pytest.approx(53.13, abs=0.01)


def test_moment_arm_is_the_derivative_of_the_piston_position():
    for m in _mounts():
        x, r = _numeric(m)
        lo, hi = m.joint_range()
        h = 1e-6
        for q in np.linspace(lo, hi, 41):
            assert r(q) == pytest.approx((x(q + h) - x(q - h)) / (2 * h), rel=1e-8)
            assert 0.033 < r(q) <= 0.0701  # one sign over the travel, 33-70 mm


def test_virtual_work_torque_of_the_rod_force_about_the_joint_equals_r_times_F():
    """The force ``F`` along the cylinder, from the pivot (on the previous link, at ``base`` along the
    reference direction) to the rod eye (``arm`` at angle ``phi = q + angle_offset``), acts at the eye;
    its torque about the joint axis is ``(p_eye x F_vec)_z``. And ``F dx = tau dq`` summed along a motion."""
    F = 123.0
    for m in _mounts():
        a, b, off = float(m.arm), float(m.base), float(m.angle_offset)
        _, r = _numeric(m)
        lo, hi = m.joint_range()
        qs = np.linspace(lo, hi, 2001)
        taus = []
        for q in qs:
            pivot = np.array([b, 0.0])
            eye = a * np.array([math.cos(q + off), math.sin(q + off)])
            u = (eye - pivot) / np.linalg.norm(eye - pivot)
            tau = eye[0] * F * u[1] - eye[1] * F * u[0]
            assert tau == pytest.approx(r(q) * F, rel=1e-12)
            taus.append(tau)
        # work of the torque over the travel (Simpson) = F times the stroke
        h = qs[1] - qs[0]
        work = h / 3 * (taus[0] + taus[-1] + 4 * sum(taus[1:-1:2]) + 2 * sum(taus[2:-1:2]))
        assert work == pytest.approx(F * 0.1, rel=1e-10)


@pytest.mark.parametrize("base", [0.15, 0.20, 0.28, 0.40])
@pytest.mark.parametrize("offset", [60.0, 90.0, 120.0])
def test_a_5_cm_arm_cannot_use_a_100_mm_stroke(base, offset):
    """THEORY §8's "100 mm cylinders on a 5 cm arm": the pin-to-pin length spans at most
    ``2 min(arm, base) = 100 mm`` between the dead centres, so a stroke end is always out of reach
    (docs/theory.md "Crawler leg: the rig"); a 7 cm arm reaches both."""
    m = transmission.JointMount("t", 2, sp.Rational(5, 100), sp.Rational(repr(base)), sp.pi * sp.Rational(repr(offset)) / 180,
                                sp.Rational(1, 10))
    with pytest.raises(ValueError, match="cannot reach"):
        m.joint_range()
    ok = transmission.JointMount("t", 2, sp.Rational(7, 100), sp.Rational(28, 100), sp.pi / 2, sp.Rational(1, 10))
    assert ok.joint_range()[0] < 0 < ok.joint_range()[1]


def test_casadi_transmission_equals_the_sympy_expressions():
    mounts = _mounts()
    f = transmission.transmission_function(mounts, 3)
    rng = np.random.default_rng(4)
    for _ in range(10):
        q = rng.uniform(-0.7, 0.9, 3)
        x, r, B = (np.array(v) for v in f(q))
        for i, m in enumerate(mounts):
            xn, rn = _numeric(m)
            assert x[i, 0] == pytest.approx(xn(q[m.joint - 1]), rel=1e-14)
            assert r[i, 0] == pytest.approx(rn(q[m.joint - 1]), rel=1e-14)
            expected = np.zeros(3)
            expected[m.joint - 1] = r[i, 0]
            np.testing.assert_array_equal(B[:, i], expected)
