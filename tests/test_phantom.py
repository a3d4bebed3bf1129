"""The PHANToM master (derive/phantom.py) [THEORY §8, §11 item 8; R]."""
import math

import casadi as ca
import numpy as np
import pytest

from derive import phantom

L1, L2 = 0.215, 0.170


def _fk(q):
    """THEORY §8's published forward kinematics, written out here."""
    rho = L1 * math.cos(q[1]) + L2 * math.sin(q[2])
    return np.array([math.cos(q[0]) * rho, math.sin(q[0]) * rho, L1 * math.sin(q[1]) - L2 * math.cos(q[2])])


def _workspace_points(n, seed):
    rng = np.random.default_rng(seed)
    lo = [phantom.WORKSPACE[k][0] for k in ("q1", "q2", "q3")]
    hi = [phantom.WORKSPACE[k][1] for k in ("q1", "q2", "q3")]
    pts = []
    while len(pts) < n:
        q = rng.uniform(lo, hi)
        if phantom.in_workspace(q):
            pts.append(q)
    return np.array(pts)


def test_kinematics_and_jacobian():
    kin = phantom.casadi_functions()["master_kinematics"]
    h = 1e-6
    for q in _workspace_points(30, 1):
        p, J = (np.array(v) for v in kin(q))
        np.testing.assert_allclose(p.ravel(), _fk(q), atol=1e-15)
        fd = np.column_stack([(_fk(q + h * e) - _fk(q - h * e)) / (2 * h) for e in np.eye(3)])
        np.testing.assert_allclose(J, fd, atol=1e-9)
        rho = L1 * math.cos(q[1]) + L2 * math.sin(q[2])
        assert np.linalg.det(J) == pytest.approx(L1 * L2 * rho * math.cos(q[1] - q[2]), rel=1e-12)


def test_the_workspace_stays_away_from_the_singularities():
    dets = []
    for q in _workspace_points(4000, 2):
        rho = L1 * math.cos(q[1]) + L2 * math.sin(q[2])
        dets.append(abs(L1 * L2 * rho * math.cos(q[1] - q[2])))
    assert min(dets) > 1.8e-3  # m^3: rho >= 0.1 m and |cos(q2 - q3)| >= 0.5 give 0.215 * 0.17 * 0.1 * 0.5


def test_apparent_inertia_is_the_tip_kinetic_energy_and_positive_definite():
    """``1/2 q'^T J^T Mp J q' = 1/2 Mp |p'|^2`` with ``p'`` by finite differences of the FK along the motion."""
    inertia = phantom.casadi_functions()["master_inertia"]
    rng = np.random.default_rng(3)
    Mp, h = 1.3, 1e-6
    for q in _workspace_points(30, 4):
        qd = rng.uniform(-2, 2, 3)
        M, _ = (np.array(v) for v in inertia(q, qd, Mp))
        v = (_fk(q + h * qd) - _fk(q - h * qd)) / (2 * h)
        assert 0.5 * qd @ M @ qd == pytest.approx(0.5 * Mp * v @ v, rel=1e-8)
        assert np.max(np.abs(M - M.T)) <= 1e-16
        assert np.linalg.eigvalsh(M).min() > 0


def test_master_mass_matrix_rate_minus_twice_coriolis_is_skew():
    inertia = phantom.casadi_functions()["master_inertia"]
    q, qd, Mp = ca.SX.sym("q", 3), ca.SX.sym("qd", 3), ca.SX.sym("Mp")
    M, C = inertia(q, qd, Mp)
    Mdot = ca.reshape(ca.jtimes(ca.vec(M), q, qd), 3, 3)
    f = ca.Function("f", [q, qd, Mp], [Mdot - 2 * C, Mdot])
    rng = np.random.default_rng(5)
    for qi in _workspace_points(30, 6):
        N, Md = (np.array(v) for v in f(qi, rng.uniform(-2, 2, 3), 1.0))
        assert np.max(np.abs(N + N.T)) <= 1e-13 * np.max(np.abs(Md))
