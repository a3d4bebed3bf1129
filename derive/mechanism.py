"""Serial linkage dynamics from a Denavit-Hartenberg table: ``M(q)``, ``C(q, q')``, ``g(q)`` [THEORY §8; R].

The crawler leg's model [THEORY §8 "Model"]::

    M(q) q'' + C(q, q') q' + g(q) = tau_a + tau_h + J_f^T F_e

derived symbolically (sympy) from the model file's ``[[mechanism.links]]`` (standard DH: link
``i`` carries frame ``i`` at its distal end; joint ``i`` turns about ``z_{i-1}``) and translated
to CasADi (:func:`casadi_functions`). Everything here is a reconstruction [R]: the seed's link
tables (D.1, D.2, 7.1-7.4) and its chapter 7 equations are lost; the formulas are the textbook
ones (Spong, Hutchinson & Vidyasagar, *Robot Modeling and Control*, 2006, §3.2 and §7.4).

**Route: our own Lagrangian in Jacobian form, not sympy.physics.mechanics.** The controller needs
``M`` and the Christoffel ``C`` *separately* (``M_E = (M^-1 + Mv^-1)^-1`` and ``1/2 M_E' E'`` in
THEORY §8's stage 1, and the skew property ``M' - 2C`` that its Lyapunov argument uses);
``LagrangesMethod`` and ``KanesMethod`` return ``M`` and the lumped forcing ``-(C q' + g)`` only,
and the Coriolis matrix is not unique (only ``C q'`` is): the Christoffel choice below is the one
for which ``M' - 2C`` is skew. The tests take the *independent* route
(tests/test_mechanism.py::test_christoffel_equals_euler_lagrange_from_the_frames): ``L = T - V``
with ``T`` from the frames' time derivatives (sympy.physics.mechanics dynamicsymbols, angular
velocity from ``R' R^T``), no Jacobians and no Christoffel symbols, then Lagrange's equations;
``LagrangesMethod`` itself forms them too but needs 50 s on this ``T``.

With ``T_0i = A_1 ... A_i``, ``A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)``,
``theta_i = q_i + theta_offset_i``, ``p_ci`` the centre of mass of link ``i`` in the base frame,
``R_i`` the rotation of frame ``i`` and ``I_i`` its inertia about the centre of mass in frame ``i``::

    Jv_i = d p_ci / dq,     Jw_i = [z_0 .. z_{i-1}, 0 .. 0]                    (revolute joints)
    M    = sum_i m_i Jv_i^T Jv_i + Jw_i^T R_i I_i R_i^T Jw_i  +  m_p J_f^T J_f
    c_ijk = 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k),   C_kj = sum_i c_ijk q_i'   (Christoffel)
    V    = g0 (sum_i m_i z_ci + m_p z_f),   g = dV/dq,   T = 1/2 q'^T M q'

- ``m_p`` is a point payload at the foot (the origin of the last frame, ``p_f``, ``J_f = dp_f/dq``);
  it is an input of every function (0-5 kg in THEORY §8's suite) so one derivation serves every payload.
- Gravity ``g0 = 9.80665 m/s^2`` acts along ``-z_0`` of the base frame (the body's frame, ``z_0`` up).
- ``M`` is made exactly symmetric and its entries ``trigsimp(expand(.))``-ed before ``C`` is built (exact;
  after CSE ``M`` 347 -> 69 operations, ``C`` 1011 -> 104 on the leg rig; 15-20 s once per process).
- Products of inertia: the model file's ``[Ixx, Iyy, Izz, Ixy, Ixz, Iyz]`` are the *tensor's* entries
  (``I = [[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]]``, as URDF), docs/theory.md.

Proofs (tests/test_mechanism.py): ``M`` symmetric positive definite on a 7^3 grid of the joint
travel with 0 and 5 kg (smallest eigenvalue / largest >= 0.02); ``M' - 2C`` skew at random states
(and another factor of the same ``C q'`` is not); ``M`` and ``C q' + g`` equal the Euler-Lagrange
route's to 1e-11; the energy of the unforced linkage is conserved by the truth plant's RK4
(derive/plant.py ``rk4_steps``) to fourth order (drift ratio 15.1 and 15.5 per halving of h from
1 ms); ``g`` is the gradient of ``V`` (finite differences); foot and ``g`` at ``q = 0`` match a
planar hand calculation.

The ``leg`` family's controller (derive/leg.py) and truth plant (derive/leg_plant.py,
derive/crawler_plant.py) use these laws inside their own functions; the functions below are emitted
on their own by tests/test_leg_emit.py.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import sympy as sp

from .gas import exact
from .translate import Translator

STANDARD_GRAVITY = "9.80665"  # m/s^2, as derive/modelfile.py's; exact decimal


def radians(degrees: float) -> sp.Expr:
    """Degrees from a model file as an exact multiple of pi (90 -> pi/2, so cos is exactly 0)."""
    return sp.pi * exact(degrees) / 180


@dataclass(frozen=True)
class Link:
    """One row of ``[[mechanism.links]]`` in exact sympy numbers (angles in radians)."""

    a: sp.Expr
    alpha: sp.Expr
    d: sp.Expr
    theta_offset: sp.Expr
    mass: sp.Expr
    com: tuple[sp.Expr, sp.Expr, sp.Expr]
    inertia: tuple[sp.Expr, ...]  # Ixx, Iyy, Izz, Ixy, Ixz, Iyz

    @property
    def inertia_matrix(self) -> sp.Matrix:
        Ixx, Iyy, Izz, Ixy, Ixz, Iyz = self.inertia
        return sp.Matrix([[Ixx, Ixy, Ixz], [Ixy, Iyy, Iyz], [Ixz, Iyz, Izz]])

    @classmethod
    def from_row(cls, row: dict) -> "Link":
        return cls(exact(row["a"]), radians(row["alpha"]), exact(row["d"]), radians(row.get("theta_offset", 0.0)),
                   exact(row["mass"]), tuple(exact(c) for c in row["com"]), tuple(exact(i) for i in row["inertia"]))


def links_from_model(mechanism: dict) -> tuple[Link, ...]:
    """The model file's ``[mechanism]`` (kind ``serial``) as :class:`Link` rows."""
    if mechanism.get("kind") != "serial":
        raise ValueError(f"mechanism.kind = {mechanism.get('kind')!r}: only 'serial' linkages are derived")
    return tuple(Link.from_row(r) for r in mechanism["links"])


def dh_transform(theta, d, a, alpha) -> sp.Matrix:
    """``A = Rz(theta) Tz(d) Tx(a) Rx(alpha)``, the standard Denavit-Hartenberg link transform."""
    ct, st, ca_, sa = sp.cos(theta), sp.sin(theta), sp.cos(alpha), sp.sin(alpha)
    return sp.Matrix([[ct, -st * ca_, st * sa, a * ct],
                      [st, ct * ca_, -ct * sa, a * st],
                      [0, sa, ca_, d],
                      [0, 0, 0, 1]])


def christoffel_coriolis(M: sp.Matrix, q, qd) -> sp.Matrix:
    """``C_kj = sum_i 1/2 (dM_kj/dq_i + dM_ki/dq_j - dM_ij/dq_k) q_i'`` (Christoffel symbols of the first
    kind) [R; Spong et al. Eq. 7.63]; with it ``M' - 2C`` is skew (tests/test_mechanism.py)."""
    n = len(q)
    dM = [M.diff(qi) for qi in q]  # dM[i][k, j] = dM_kj/dq_i
    C = sp.zeros(n, n)
    for k in range(n):
        for j in range(n):
            C[k, j] = sum(sp.Rational(1, 2) * (dM[i][k, j] + dM[j][k, i] - dM[k][i, j]) * qd[i] for i in range(n))
    return C


@dataclass
class Dynamics:
    """The symbolic model of one linkage (sympy); :func:`casadi_functions` translates it."""

    q: tuple[sp.Symbol, ...]
    qd: tuple[sp.Symbol, ...]
    payload: sp.Symbol  # point mass at the foot, kg
    links: tuple[Link, ...]
    gravity: sp.Expr
    frames: list[sp.Matrix]  # T_0i, i = 1..n
    com: list[sp.Matrix]  # p_ci in the base frame
    foot: sp.Matrix  # p_f: the origin of the last frame
    foot_jacobian: sp.Matrix
    M: sp.Matrix
    C: sp.Matrix
    g: sp.Matrix
    kinetic: sp.Expr
    potential: sp.Expr

    @property
    def n(self) -> int:
        return len(self.q)


@functools.lru_cache(maxsize=None)
def derive(links: tuple[Link, ...], gravity: str = STANDARD_GRAVITY) -> Dynamics:
    """``M, C, g`` and the energies of the serial linkage ``links`` with a point payload at the foot."""
    n = len(links)
    q = sp.symbols(f"q1:{n + 1}", real=True)
    qd = sp.symbols(f"qd1:{n + 1}", real=True)
    m_p = sp.Symbol("m_p", nonnegative=True)
    g0 = sp.Rational(gravity)
    T = sp.eye(4)
    frames, coms, z_axes = [], [], [sp.Matrix([0, 0, 1])]
    M = sp.zeros(n, n)
    V = sp.Integer(0)
    for i, link in enumerate(links):
        T = T * dh_transform(q[i] + link.theta_offset, link.d, link.a, link.alpha)
        frames.append(T)
        R, o = T[:3, :3], T[:3, 3]
        p_c = o + R * sp.Matrix(link.com)
        coms.append(p_c)
        Jv = p_c.jacobian(q)
        Jw = sp.zeros(3, n)
        for j in range(i + 1):
            Jw[:, j] = z_axes[j]
        M += link.mass * Jv.T * Jv + Jw.T * (R * link.inertia_matrix * R.T) * Jw
        V += link.mass * g0 * p_c[2]
        z_axes.append(R[:, 2])
    foot = frames[-1][:3, 3]
    Jf = foot.jacobian(q)
    M += m_p * Jf.T * Jf
    # exact symmetry (the products above sum M_kj and M_jk in different orders, which CSE cannot merge),
    # and each entry of the upper triangle expanded and trigsimp-ed: an exact rewriting that cuts M from
    # 347 to 69 operations and the Christoffel C built from it from 1011 to 104 (docs/theory.md)
    for k in range(n):
        for j in range(k, n):
            M[k, j] = sp.trigsimp(sp.expand(M[k, j]))
            M[j, k] = M[k, j]
    V += m_p * g0 * foot[2]
    C = christoffel_coriolis(M, q, qd)
    grav = sp.Matrix([V.diff(qi) for qi in q])
    qdv = sp.Matrix(qd)
    kinetic = (qdv.T * M * qdv)[0, 0] / 2
    return Dynamics(q, qd, m_p, links, g0, frames, coms, foot, Jf, M, C, grav, kinetic, V)


def mass_matrix_rate(dyn: Dynamics) -> sp.Matrix:
    """``M' = sum_i dM/dq_i q_i'``."""
    return sum((dyn.M.diff(qi) * vi for qi, vi in zip(dyn.q, dyn.qd)), sp.zeros(dyn.n, dyn.n))


def casadi_functions(dyn: Dynamics, prefix: str = "leg") -> dict[str, ca.Function]:
    """The linkage in CasADi, one Translator so shared sub-expressions are translated once:

    - ``<prefix>_mass_matrix(q, m_p) -> M``, ``<prefix>_coriolis(q, qd, m_p) -> C``,
      ``<prefix>_gravity(q, m_p) -> g`` (joint torques, N m),
    - ``<prefix>_foot(q) -> (p, J)`` (foot position in the base frame, m, and its Jacobian),
    - ``<prefix>_energy(q, qd, m_p) -> (T, V)`` (kinetic, and gravity's potential with ``V = 0`` at ``z = 0``),
    - ``<prefix>_dynamics(q, qd, tau, m_p) -> qdd = M^-1 (tau - C q' - g)`` (CasADi's linear solve).
    """
    n = dyn.n
    q, qd = ca.SX.sym("q", n), ca.SX.sym("qd", n)
    m_p, tau = ca.SX.sym("m_p"), ca.SX.sym("tau", n)
    tr = Translator({**{s: q[i] for i, s in enumerate(dyn.q)}, **{s: qd[i] for i, s in enumerate(dyn.qd)},
                     dyn.payload: m_p})

    def mat(A: sp.Matrix) -> ca.SX:
        return ca.vertcat(*[ca.horzcat(*[tr(A[r, c]) for c in range(A.cols)]) for r in range(A.rows)])

    M, C, g = mat(dyn.M), mat(dyn.C), mat(dyn.g)
    p, J = mat(dyn.foot), mat(dyn.foot_jacobian)
    T, V = tr(dyn.kinetic), tr(dyn.potential)
    qdd = ca.solve(M, tau - ca.mtimes(C, qd) - g)
    return {
        f"{prefix}_mass_matrix": ca.Function(f"{prefix}_mass_matrix", [q, m_p], [M], ["q", "m_p"], ["M"]),
        f"{prefix}_coriolis": ca.Function(f"{prefix}_coriolis", [q, qd, m_p], [C], ["q", "qd", "m_p"], ["C"]),
        f"{prefix}_gravity": ca.Function(f"{prefix}_gravity", [q, m_p], [g], ["q", "m_p"], ["g"]),
        f"{prefix}_foot": ca.Function(f"{prefix}_foot", [q], [p, J], ["q"], ["p", "J"]),
        f"{prefix}_energy": ca.Function(f"{prefix}_energy", [q, qd, m_p], [T, V], ["q", "qd", "m_p"], ["T", "V"]),
        f"{prefix}_dynamics": ca.Function(f"{prefix}_dynamics", [q, qd, tau, m_p], [qdd],
                                          ["q", "qd", "tau", "m_p"], ["qdd"]),
    }


def cholesky_solve(M, b):
    """``M^-1 b`` for a symmetric positive definite ``n x n`` CasADi matrix by ``M = L L^T`` (straight-line,
    ``n`` square roots), then forward and back substitution [R; Golub & Van Loan §4.2]::

        L_jj = sqrt(M_jj - sum_k<j L_jk^2),   L_ij = (M_ij - sum_k<j L_ik L_jk)/L_jj   (i > j)
        L y = b,   L^T x = y

    Only the lower triangle of ``M`` is read. Emitted as C it is the "small Cholesky solve" THEORY §8
    suggests instead of symbolic 3 x 3 inverses; tests/test_leg_emit.py compares both (values and
    operation counts)."""
    n = M.shape[0]
    L = [[None] * n for _ in range(n)]
    for j in range(n):
        L[j][j] = ca.sqrt(M[j, j] - sum((L[j][k] * L[j][k] for k in range(j)), ca.SX(0)))
        for i in range(j + 1, n):
            L[i][j] = (M[i, j] - sum((L[i][k] * L[j][k] for k in range(j)), ca.SX(0))) / L[j][j]
    y = [None] * n
    for i in range(n):
        y[i] = (b[i] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0))) / L[i][i]
    x = [None] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))) / L[i][i]
    return ca.vertcat(*x)


def adjugate_solve(M, b):
    """``M^-1 b = adj(M) b / det(M)`` with sympy's closed-form adjugate of a symmetric ``n x n`` matrix
    applied to the entries of ``M`` (the "symbolic inverse"; for comparison with :func:`cholesky_solve`)."""
    n = M.shape[0]
    A = sp.Matrix(n, n, lambda i, j: sp.Symbol(f"m{min(i, j)}_{max(i, j)}"))
    adj, det = A.adjugate(), A.det()
    tr = Translator({sp.Symbol(f"m{i}_{j}"): M[i, j] for i in range(n) for j in range(i, n)})
    d = tr(det)
    return ca.vertcat(*[sum((tr(adj[i, k]) * b[k] for k in range(n)), ca.SX(0)) / d for i in range(n)])


def functions(model, prefix: str = "leg") -> list:
    """The linkage's functions as FunctionSpecs for the emit path (derive/emit_c.py); ``M, C, g`` and the
    foot from their sympy expressions (the C is compared with them), the forward dynamics by
    :func:`cholesky_solve`. The catalog does not emit them as functions of their own."""
    from .spec import FunctionSpec, Port

    dyn = derive(links_from_model(model["mechanism"]))
    n = dyn.n
    q, qd, mp = sp.Matrix(dyn.q), sp.Matrix(dyn.qd), dyn.payload
    src = "[R] THEORY §8; tests/test_mechanism.py"
    q_port = Port("q", "rad", "joint angles (DH theta minus theta_offset)", size=n)
    qd_port = Port("qd", "rad/s", "joint velocities", size=n)
    mp_port = Port("m_p", "kg", "point payload at the foot")
    lin = casadi_functions(dyn, prefix)

    def dynamics(sx):
        M = lin[f"{prefix}_mass_matrix"](sx["q"], sx["m_p"])
        rhs = sx["tau"] - ca.mtimes(lin[f"{prefix}_coriolis"](sx["q"], sx["qd"], sx["m_p"]), sx["qd"]) \
            - lin[f"{prefix}_gravity"](sx["q"], sx["m_p"])
        return {"qdd": cholesky_solve(M, rhs)}

    return [
        FunctionSpec(f"{prefix}_mass_matrix", "joint-space mass matrix M(q) with the foot payload", src,
                     [q_port, mp_port], [Port("M", "kg m^2", "M, column-major", size=n * n)],
                     sympy_outputs={"M": sp.Matrix(dyn.M.T).reshape(n * n, 1)},
                     symbols={"q": q, "m_p": mp}),
        FunctionSpec(f"{prefix}_coriolis", "Christoffel Coriolis matrix C(q, q')", src,
                     [q_port, qd_port, mp_port], [Port("C", "kg m^2/s", "C, column-major", size=n * n)],
                     sympy_outputs={"C": sp.Matrix(dyn.C.T).reshape(n * n, 1)}, symbols={"q": q, "qd": qd, "m_p": mp}),
        FunctionSpec(f"{prefix}_gravity", "gravity torques g(q) = dV/dq", src, [q_port, mp_port],
                     [Port("g", "N m", "gravity torque per joint", size=n)],
                     sympy_outputs={"g": dyn.g}, symbols={"q": q, "m_p": mp}),
        FunctionSpec(f"{prefix}_foot", "foot position and its Jacobian", src, [q_port],
                     [Port("p", "m", "foot position in the base frame", size=3),
                      Port("J", "m/rad", "dp/dq, column-major", size=3 * n)],
                     sympy_outputs={"p": dyn.foot, "J": sp.Matrix(dyn.foot_jacobian.T).reshape(3 * n, 1)},
                     symbols={"q": q}),
        FunctionSpec(f"{prefix}_forward_dynamics", "q'' = M^-1 (tau - C q' - g) by a Cholesky solve", src,
                     [q_port, qd_port, Port("tau", "N m", "joint torques", size=n), mp_port],
                     [Port("qdd", "rad/s^2", "joint accelerations", size=n)], casadi_outputs=dynamics),
    ]
