"""The PHANToM master: kinematics, Jacobian and apparent inertia [THEORY §8; R].

THEORY §8 gives the published model (``l1 = 0.215 m``, ``l2 = 0.170 m``; the PHANToM 1.5's, as in
Cavusoglu, Feygin & Tendick, *A critical study of the mechanical and electrical properties of the
PHANToM haptic interface*, 2002): joint 1 yaw, joints 2 and 3 the pitch angles of the upper arm
and of the forearm, both measured from the horizontal plane (the parallelogram drive makes ``q3``
absolute, not relative to ``q2``)::

    x = c1 (l1 c2 + l2 s3),   y = s1 (l1 c2 + l2 s3),   z = l1 s2 - l2 c3
    J = d(x, y, z)/dq,        det J = l1 l2 (l1 c2 + l2 s3) cos(q2 - q3)
    M_m(q) = J^T M_p J        apparent joint-space inertia of a tip mass M_p (THEORY §8: ``J^T Mp J``)

``M_p`` is the model file's ``master.mass`` (``kind = "electric"``: the apparent mass at the tip,
isotropic, ``M_p = mass I_3``). Its Coriolis matrix is the Christoffel one of ``M_m``
(derive/mechanism.py ``christoffel_coriolis``), so ``M_m' - 2 C_m`` is skew as for the leg
(THEORY §11 item 8). The master carries no gravity term: the PHANToM is counterbalanced.

- the Jacobian equals central finite differences of the forward kinematics; ``det J`` is the
  closed form above (singular on the yaw axis and where the forearm is perpendicular to the upper
  arm); ``1/2 q'^T M_m q' = 1/2 M_p |p'|^2`` along a motion (the apparent inertia *is* the tip's
  kinetic energy); ``M_m`` is positive definite over :data:`WORKSPACE`; ``M_m' - 2C_m`` is skew:
  tests/test_phantom.py.

Master to leg is joint to joint (THEORY §8: the PHANToM and the leg share the yaw-pitch-pitch
structure); that map belongs to the leg family (derive/leg.py ``MASTER_HOME``), not here.
"""
from __future__ import annotations

import functools
import math

import casadi as ca
import sympy as sp

from .gas import exact
from .mechanism import christoffel_coriolis
from .translate import Translator

L1, L2 = "0.215", "0.170"  # m, THEORY §8
# joint ranges (rad) where the tests hold the properties: yaw +-50 deg, upper arm -10..60 deg,
# forearm -30..60 deg, and |q2 - q3| <= 60 deg (the forearm stays 30 deg off perpendicular); inside,
# rho = l1 c2 + l2 s3 >= 0.10 m and |cos(q2 - q3)| >= 0.5, so |det J| >= 1.8e-3 m^3 (20,000 samples: 1.89e-3)
WORKSPACE = {"q1": (-math.radians(50), math.radians(50)), "q2": (-math.radians(10), math.radians(60)),
             "q3": (-math.radians(30), math.radians(60)), "q2_minus_q3": math.radians(60)}


def in_workspace(q) -> bool:
    (lo1, hi1), (lo2, hi2), (lo3, hi3) = WORKSPACE["q1"], WORKSPACE["q2"], WORKSPACE["q3"]
    return (lo1 <= q[0] <= hi1 and lo2 <= q[1] <= hi2 and lo3 <= q[2] <= hi3
            and abs(q[1] - q[2]) <= WORKSPACE["q2_minus_q3"])


@functools.lru_cache(maxsize=None)
def derive(l1: str = L1, l2: str = L2):
    """``(q, qd, M_p, p, J, M_m, C_m)`` in sympy; ``M_p`` a symbol (the tip's apparent mass)."""
    q = sp.symbols("qm1:4", real=True)
    qd = sp.symbols("qmd1:4", real=True)
    Mp = sp.Symbol("M_p", positive=True)
    a, b = exact(l1), exact(l2)
    c1, s1, c2, s2, c3, s3 = sp.cos(q[0]), sp.sin(q[0]), sp.cos(q[1]), sp.sin(q[1]), sp.cos(q[2]), sp.sin(q[2])
    rho = a * c2 + b * s3
    p = sp.Matrix([c1 * rho, s1 * rho, a * s2 - b * c3])
    J = p.jacobian(q)
    M = Mp * J.T * J
    C = christoffel_coriolis(M, q, qd)
    return q, qd, Mp, p, J, M, C


def casadi_functions(l1: str = L1, l2: str = L2) -> dict[str, ca.Function]:
    """``master_kinematics(q) -> (p, J)`` and ``master_inertia(q, qd, M_p) -> (M, C)``."""
    qs, qds, Mps, p, J, M, C = derive(l1, l2)
    q, qd, Mp = ca.SX.sym("q", 3), ca.SX.sym("qd", 3), ca.SX.sym("M_p")
    tr = Translator({**{s: q[i] for i, s in enumerate(qs)}, **{s: qd[i] for i, s in enumerate(qds)}, Mps: Mp})

    def mat(A):
        return ca.vertcat(*[ca.horzcat(*[tr(A[r, c]) for c in range(A.cols)]) for r in range(A.rows)])

    return {"master_kinematics": ca.Function("master_kinematics", [q], [mat(p), mat(J)], ["q"], ["p", "J"]),
            "master_inertia": ca.Function("master_inertia", [q, qd, Mp], [mat(M), mat(C)], ["q", "qd", "M_p"],
                                          ["M", "C"])}


def functions(model=None) -> list:
    """``master_kinematics`` and ``master_inertia`` as FunctionSpecs (sympy route) for the emit path; the
    link lengths are THEORY §8's (the model file has no key for them). Not in the catalog yet."""
    from .spec import FunctionSpec, Port

    qs, qds, Mps, p, J, M, C = derive()
    q, qd = sp.Matrix(qs), sp.Matrix(qds)
    src = "[R] THEORY §8; tests/test_phantom.py"
    q_port = Port("q", "rad", "PHANToM joint angles (yaw, upper-arm pitch, forearm pitch from the horizontal)", size=3)
    return [
        FunctionSpec("master_kinematics", "PHANToM tip position and Jacobian", src, [q_port],
                     [Port("p", "m", "tip position", size=3), Port("J", "m/rad", "dp/dq, column-major", size=9)],
                     sympy_outputs={"p": p, "J": sp.Matrix(J.T).reshape(9, 1)}, symbols={"q": q}),
        FunctionSpec("master_inertia", "PHANToM apparent inertia J^T Mp J and its Christoffel C", src,
                     [q_port, Port("qd", "rad/s", "joint velocities", size=3),
                      Port("M_p", "kg", "apparent tip mass (master.mass)")],
                     [Port("M", "kg m^2", "column-major", size=9), Port("C", "kg m^2/s", "column-major", size=9)],
                     sympy_outputs={"M": sp.Matrix(M.T).reshape(9, 1), "C": sp.Matrix(C.T).reshape(9, 1)},
                     symbols={"q": q, "qd": qd, "M_p": Mps}),
    ]
