"""Cylinder on a joint: pin-to-pin length, piston position and moment arm ``r(theta)`` [THEORY §8; R].

A cylinder mounted with ``kind = "joint"`` (the model file's ``[actuators.<name>.mount]``) has its
pivot on the previous link at distance ``base`` from the joint axis and its rod eye on the driven
link at distance ``arm``; at the joint coordinate ``q`` (the DH row's ``theta`` minus its
``theta_offset``) the angle between them is ``phi = q + angle_offset``. By the law of cosines::

    l(q) = sqrt(arm^2 + base^2 - 2 arm base cos(phi))                pin-to-pin length
    x(q) = l(q) - l(0) + stroke/2                                   piston position, x in [0, stroke]
    r(q) = dx/dq = arm base sin(phi) / l(q)                          moment arm (THEORY §8: r_i = dx_i/dtheta_i)
    tau  = r(q) F                                                   joint torque of a piston force F (+x)

The zero of ``x`` is not a key of the schema (docs/models.md has ``joint, arm, base,
angle_offset`` only): we put the piston at **mid-stroke at q = 0**, the leg's nominal posture,
and state it in docs/theory.md. ``x`` grows as the cylinder extends (chamber 1 grows), so a
positive ``F = Fa`` pushes ``q`` up where ``sin(phi) > 0``.

- ``r = dx/dq`` by central finite differences, and the **virtual-work identity**: the torque of the
  force vector ``F (p_eye - p_pivot)/l`` acting at the rod eye about the joint axis,
  ``(p_eye x F_vec)_z``, equals ``r F``, and ``F dx = tau dq`` along a motion:
  tests/test_transmission.py.
- :meth:`JointMount.joint_range` is the joint travel between the end stops (``x = 0``, ``x = stroke``);
  a mount whose stroke end lies beyond the dead centre (``phi = 0`` or ``pi``, where ``r = 0``) is
  rejected, because the transmission would fold over inside the stroke.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import sympy as sp

from .gas import exact
from .mechanism import radians


@dataclass(frozen=True)
class JointMount:
    """A cylinder on joint ``joint`` (1-based row of the DH table), in exact sympy numbers."""

    actuator: str
    joint: int
    arm: sp.Expr
    base: sp.Expr
    angle_offset: sp.Expr  # rad
    stroke: sp.Expr

    @classmethod
    def from_model(cls, model, actuator: str) -> "JointMount":
        a = model.actuators[actuator]
        m = a["mount"]
        if m["kind"] != "joint":
            raise ValueError(f"actuators.{actuator}.mount.kind = {m['kind']!r}: not on a joint")
        return cls(actuator, int(m["joint"]), exact(m["arm"]), exact(m["base"]), radians(m["angle_offset"]),
                   exact(a["cylinder"]["stroke"]))

    def length(self, q):
        """``l(q)``, pin to pin (m); ``q`` a sympy expression."""
        return sp.sqrt(self.arm ** 2 + self.base ** 2 - 2 * self.arm * self.base * sp.cos(q + self.angle_offset))

    def position(self, q):
        """``x(q) = l(q) - l(0) + stroke/2`` (m)."""
        return self.length(q) - self.length(sp.Integer(0)) + self.stroke / 2

    def moment_arm(self, q):
        """``r(q) = dx/dq = arm base sin(q + angle_offset)/l(q)`` (m)."""
        return self.arm * self.base * sp.sin(q + self.angle_offset) / self.length(q)

    def joint_range(self) -> tuple[float, float]:
        """``(q at x = 0, q at x = stroke)`` sorted, in rad; ValueError if a stroke end is out of reach."""
        a, b, L = float(self.arm), float(self.base), float(self.stroke)
        off = float(self.angle_offset)
        side = math.sin(off)
        if abs(side) < 1e-9:
            raise ValueError(f"actuators.{self.actuator}.mount: angle_offset puts the mount at its dead centre at q = 0")
        l0 = math.sqrt(a * a + b * b - 2 * a * b * math.cos(off))
        ends = []
        for ell in (l0 - L / 2, l0 + L / 2):
            c = (a * a + b * b - ell * ell) / (2 * a * b)
            if not -1.0 < c < 1.0:
                raise ValueError(f"actuators.{self.actuator}.mount: the cylinder cannot reach a pin-to-pin length "
                                 f"of {ell:.4g} m (x at a stroke end): arm {a:g} m, base {b:g} m allow "
                                 f"({abs(a - b):.4g}, {a + b:.4g}) m only")
            phi = math.copysign(math.acos(c), side)
            # keep phi on the branch of angle_offset (mod 2 pi)
            phi += 2 * math.pi * round((off - phi) / (2 * math.pi))
            ends.append(phi - off)
        return (min(ends), max(ends))


def mounts_from_model(model) -> tuple[JointMount, ...]:
    """Every actuator with a joint mount, in the order of the model file."""
    return tuple(JointMount.from_model(model, n) for n, a in model.actuators.items() if a["mount"]["kind"] == "joint")


def transmission_function(mounts: tuple[JointMount, ...], n_joints: int) -> ca.Function:
    """``transmission(q[n]) -> (x[k], r[k], B[n x k])``: piston positions, moment arms and the map
    ``tau = B F`` from piston forces to joint torques (``B_ji = r_i`` where cylinder ``i`` drives joint ``j``)."""
    q = ca.SX.sym("q", n_joints)
    qs = sp.symbols(f"q1:{n_joints + 1}", real=True)
    from .translate import Translator

    tr = Translator({s: q[i] for i, s in enumerate(qs)})
    xs = [tr(m.position(qs[m.joint - 1])) for m in mounts]
    rs = [tr(m.moment_arm(qs[m.joint - 1])) for m in mounts]
    B = ca.SX.zeros(n_joints, len(mounts))
    for i, m in enumerate(mounts):
        B[m.joint - 1, i] = rs[i]
    return ca.Function("transmission", [q], [ca.vertcat(*xs), ca.vertcat(*rs), B], ["q"], ["x", "r", "B"])
