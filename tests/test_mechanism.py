"""The crawler leg's linkage (derive/mechanism.py) [THEORY §8, §11 item 8; R].

The rig is tests/data/leg_rig.toml (tests/leg_rig.py). The independent route for ``M`` and
``C q' + g`` is Lagrange's equations of ``L = T - V`` with ``T`` built here from the frames' time
derivatives (sympy.physics.mechanics dynamicsymbols; no Jacobians, no Christoffel symbols).
"""
import functools
import math

import casadi as ca
import numpy as np
import pytest
import sympy as sp
from sympy.physics import mechanics as me

from derive import mechanism, modelfile, plant, transmission
from leg_rig import RIG_PATH, load_leg_rig

G0 = 9.80665


@functools.lru_cache(maxsize=None)
def _dyn():
    return mechanism.derive(mechanism.links_from_model(load_leg_rig()["mechanism"]))


@functools.lru_cache(maxsize=None)
def _fns():
    return mechanism.casadi_functions(_dyn())


def _ranges():
    """Joint travel between the cylinders' end stops, per joint (rad)."""
    ranges = {}
    for m in transmission.mounts_from_model(load_leg_rig()):
        ranges[m.joint] = m.joint_range()
    return [ranges[j] for j in (1, 2, 3)]


def _random_states(n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = np.array(_ranges()).T
    q = rng.uniform(lo, hi, size=(n, 3))
    qd = rng.uniform(-3.0, 3.0, size=(n, 3))
    m_p = rng.uniform(0.0, 5.0, size=n)
    return q, qd, m_p


def test_the_leg_rig_loads_and_the_leg_family_names_what_it_cannot_drive():
    model = modelfile.load_model(RIG_PATH, note=None)
    assert model.family == "leg" and len(model["mechanism"]["links"]) == 3
    raw = modelfile.read_toml(RIG_PATH, error=modelfile.ModelError)
    # a mount on a fourth joint is named by the components' own check
    bad = modelfile.read_toml(RIG_PATH, error=modelfile.ModelError)
    bad["actuators"]["knee"]["mount"]["joint"] = 4
    with pytest.raises(modelfile.ModelError, match="mount.joint"):
        modelfile.validate(bad, str(RIG_PATH), RIG_PATH.stem)
    # two cylinders on one joint, a pneumatic master: the leg family's rules (derive/modelfile.py _check_leg)
    bad = modelfile.read_toml(RIG_PATH, error=modelfile.ModelError)
    bad["actuators"]["knee"]["mount"]["joint"] = 2
    with pytest.raises(modelfile.ModelError, match="one cylinder on each of joints"):
        modelfile.validate(bad, str(RIG_PATH), RIG_PATH.stem)
    del raw


def test_foot_and_gravity_at_the_posture_match_a_planar_hand_calculation():
    """At q = 0 the leg lies in the x-z plane: thigh 20 deg up, shank 70 deg down (theta_offsets)."""
    c20, s20, c70, s70 = math.cos(math.radians(20)), math.sin(math.radians(20)), math.cos(math.radians(70)), \
        math.sin(math.radians(70))
    p, J = _fns()["leg_foot"](np.zeros(3))
    np.testing.assert_allclose(np.array(p).ravel(), [0.05 + 0.2 * c20 + 0.2 * c70, 0.0, 0.05 + 0.2 * s20 - 0.2 * s70],
                               atol=1e-15)
    m_p = 5.0
    g = np.array(_fns()["leg_gravity"](np.zeros(3), m_p)).ravel()
    # joint 2 lifts everything beyond it; lever arms are horizontal distances from its axis (x = 0.05)
    tau2 = G0 * (0.8 * 0.1 * c20 + 0.5 * (0.2 * c20 + 0.1 * c70) + m_p * (0.2 * c20 + 0.2 * c70))
    tau3 = G0 * (0.5 * 0.1 * c70 + m_p * 0.2 * c70)
    np.testing.assert_allclose(g, [0.0, tau2, tau3], rtol=1e-14, atol=1e-14)


def test_gravity_is_the_gradient_of_the_potential():
    q, _, m_p = _random_states(20, seed=1)
    energy, grav = _fns()["leg_energy"], _fns()["leg_gravity"]
    h = 1e-6
    for qi, mi in zip(q, m_p):
        fd = [(float(energy(qi + h * e, 0 * qi, mi)[1]) - float(energy(qi - h * e, 0 * qi, mi)[1])) / (2 * h)
              for e in np.eye(3)]
        np.testing.assert_allclose(np.array(grav(qi, mi)).ravel(), fd, rtol=1e-8, atol=1e-8)


def test_mass_matrix_is_symmetric_positive_definite_over_the_workspace():
    Mf = _fns()["leg_mass_matrix"]
    axes = [np.linspace(lo, hi, 7) for lo, hi in _ranges()]
    worst = math.inf
    for q1 in axes[0]:
        for q2 in axes[1]:
            for q3 in axes[2]:
                for m_p in (0.0, 5.0):
                    M = np.array(Mf([q1, q2, q3], m_p))
                    assert np.max(np.abs(M - M.T)) <= 1e-15 * np.max(np.abs(M))
                    eig = np.linalg.eigvalsh(M)
                    worst = min(worst, eig.min() / eig.max())
    # positive with margin: the conditioning stays far from singular over the whole joint travel
    assert worst > 1e-3, worst


def test_mass_matrix_rate_minus_twice_christoffel_coriolis_is_skew():
    """``M' - 2C`` skew (THEORY §8, §11 item 8). ``M'`` here is CasADi's directional derivative of ``M``
    along ``q'``, not the sympy derivative the Christoffel symbols were built from. Another factor of
    the same Coriolis vector, ``C_alt = M' - 1/2 (d(M q')/dq)^T`` (``C_alt q' = C q'``), is not skew, so
    the check tells the Christoffel factor from the others."""
    q, qd, mp = ca.SX.sym("q", 3), ca.SX.sym("qd", 3), ca.SX.sym("m_p")
    M = _fns()["leg_mass_matrix"](q, mp)
    C = _fns()["leg_coriolis"](q, qd, mp)
    Mdot = ca.reshape(ca.jtimes(ca.vec(M), q, qd), 3, 3)
    C_alt = Mdot - 0.5 * ca.jacobian(ca.mtimes(M, qd), q).T
    f = ca.Function("f", [q, qd, mp], [Mdot - 2 * C, Mdot, Mdot - 2 * C_alt, ca.mtimes(C - C_alt, qd)])
    worst_alt = 0.0
    for qi, vi, mi in zip(*_random_states(50, seed=2)):
        N, Md, N_alt, dCq = (np.array(a) for a in f(qi, vi, mi))
        scale = np.max(np.abs(Md))
        assert np.max(np.abs(N + N.T)) <= 1e-13 * scale
        assert np.max(np.abs(dCq)) <= 1e-13 * scale * np.max(np.abs(vi))
        worst_alt = max(worst_alt, np.max(np.abs(N_alt + N_alt.T)) / scale)
    assert worst_alt > 0.1


@functools.lru_cache(maxsize=None)
def _euler_lagrange():
    """``M`` and the forcing ``-(C q' + g)`` from Lagrange's equations of ``L = T - V``, with ``T`` built
    from the frames' rates along ``q(t)`` (sympy.physics.mechanics dynamicsymbols):
    ``v_ci = d p_ci/dt``, ``[w_i]x = R_i' R_i^T``, ``T = sum 1/2 m v^2 + 1/2 w^T R I R^T w``; then
    ``d/dt dL/dq' - dL/dq = 0`` gives ``M = d^2 L/dq'^2`` and the forcing
    ``dL/dq - (d^2 L/dq' dq) q'``. (``LagrangesMethod`` forms the same equations but takes 50 s on
    this ``T``: it differentiates with respect to functions of time; here q, q' are plain symbols.)"""
    dyn = _dyn()
    t = me.dynamicsymbols._t
    qt = me.dynamicsymbols("q1:4")
    to_t = dict(zip(dyn.q, qt))
    T, V = sp.Integer(0), sp.Integer(0)
    for link, frame, p_c in zip(dyn.links, dyn.frames, dyn.com):
        R = frame[:3, :3].subs(to_t)
        p = p_c.subs(to_t)
        v = p.diff(t)
        W = R.diff(t) * R.T
        w = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])
        T += link.mass * (v.T * v)[0, 0] / 2 + (w.T * R * link.inertia_matrix * R.T * w)[0, 0] / 2
        V += link.mass * dyn.gravity * p[2]
    foot = dyn.foot.subs(to_t)
    vf = foot.diff(t)
    T += dyn.payload * (vf.T * vf)[0, 0] / 2
    V += dyn.payload * dyn.gravity * foot[2]
    back = {a.diff(t): b for a, b in zip(qt, dyn.qd)}
    L = me.msubs(T - V, back).subs(dict(zip(qt, dyn.q)))
    dL_dqd = [L.diff(v) for v in dyn.qd]
    M = sp.Matrix(3, 3, lambda i, j: dL_dqd[i].diff(dyn.qd[j]))
    F = sp.Matrix([L.diff(dyn.q[i]) - sum(dL_dqd[i].diff(dyn.q[j]) * dyn.qd[j] for j in range(3))
                   for i in range(3)])
    args = (*dyn.q, *dyn.qd, dyn.payload)
    return sp.lambdify(args, M, "numpy", cse=True), sp.lambdify(args, F, "numpy", cse=True)


def test_christoffel_equals_euler_lagrange_from_the_frames():
    M_lm, F_lm = _euler_lagrange()
    fn = _fns()
    for qi, vi, mi in zip(*_random_states(25, seed=3)):
        M = np.array(fn["leg_mass_matrix"](qi, mi))
        np.testing.assert_allclose(M_lm(*qi, *vi, mi), M, rtol=1e-12, atol=1e-14)
        Cq_g = np.array(fn["leg_coriolis"](qi, vi, mi)) @ vi + np.array(fn["leg_gravity"](qi, mi)).ravel()
        np.testing.assert_allclose(-np.array(F_lm(*qi, *vi, mi), dtype=float).ravel(), Cq_g,
                                   rtol=1e-11, atol=1e-11 * np.max(np.abs(Cq_g)))


def _energy_drift(h: float, duration: float, state0, m_p: float) -> float:
    """Largest |E(t) - E(0)| of the unforced linkage under the truth plant's RK4 (plant.rk4_steps)."""
    fn = _fns()
    X, u, env, par = ca.SX.sym("X", 6), ca.SX.sym("u"), ca.SX.sym("env"), ca.SX.sym("p")
    qdd = fn["leg_dynamics"](X[:3], X[3:], ca.DM.zeros(3), par)
    # two outputs (state_rate, y) as plant.rhs_function's: rk4_steps takes output [0]
    rhs = ca.Function("rhs", [X, u, env, par], [ca.vertcat(X[3:], qdd), ca.SX(0)])
    step = ca.Function("step", [X, par], [plant.rk4_steps(rhs, X, 0, 0, par, h, 1)])
    n = int(round(duration / h))
    traj = np.array(step.mapaccum(n)(state0, m_p))
    states = np.hstack([np.reshape(state0, (6, 1)), traj])
    T, V = fn["leg_energy"].map(n + 1)(states[:3], states[3:], m_p)
    E = np.array(T + V).ravel()
    return float(np.max(np.abs(E - E[0]))), float(np.max(np.array(T)))


def test_energy_of_the_unforced_linkage_is_conserved_to_fourth_order():
    """Swinging freely under gravity for 1 s from a fast start with 2 kg at the foot: the drift of
    ``T + V`` falls by about 2^4 = 16 when the RK4 step is halved."""
    state0 = np.array([0.3, 0.2, -0.4, 2.0, -3.0, 4.0])
    d1, kinetic = _energy_drift(1e-3, 1.0, state0, 2.0)
    d2, _ = _energy_drift(5e-4, 1.0, state0, 2.0)
    d3, _ = _energy_drift(2.5e-4, 1.0, state0, 2.0)
    assert kinetic > 1.0  # it moves: over a joule of kinetic energy
    assert d1 < 2e-6 * kinetic  # at the plant's sub-step scale
    for coarse, fine in ((d1, d2), (d2, d3)):
        assert 12.0 < coarse / fine < 20.0, (d1, d2, d3)
