"""A design-model trajectory and a derivative checked against its central difference (test helper).

Shared by the stage-1 derivative checks (tests/test_teleoperation.py on the CasADi function,
tests/test_teleoperator.py on the generated C): integrate ``y' = rhs(t, y)`` with RK4, then compare
a function's own derivative with the 4th-order central difference of its values along the samples.
"""
from __future__ import annotations

import numpy as np


def rk4(rhs, y0, h: float, steps: int) -> list[np.ndarray]:
    """``steps`` classical RK4 steps of length ``h`` from ``y0`` at ``t = 0``: the ``steps + 1`` states."""
    y, ys = y0, [y0]
    for k in range(steps):
        t = k * h
        k1 = rhs(t, y)
        k2 = rhs(t + h / 2, y + h / 2 * k1)
        k3 = rhs(t + h / 2, y + h / 2 * k2)
        k4 = rhs(t + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        ys.append(y)
    return ys


def central_difference_error(evaluate, ys, h: float, stride: int, every: int):
    """``(worst, scale, checked, values)``: with ``evaluate(t, y) -> (value, derivative, ...)`` at the
    states ``ys`` (spacing ``h``), the largest ``|derivative - (v[k-2s] - 8 v[k-s] + 8 v[k+s] - v[k+2s])/(12 s h)|``
    over every ``every``-th sample, the largest ``|derivative|`` there, the samples checked and all values."""
    values = np.array([evaluate(k * h, y)[0] for k, y in enumerate(ys)])
    H = stride * h
    worst, scale, checked = 0.0, 0.0, 0
    for k in range(2 * stride, len(ys) - 1 - 2 * stride + 1, every):
        fd = (values[k - 2 * stride] - 8 * values[k - stride] + 8 * values[k + stride]
              - values[k + 2 * stride]) / (12 * H)
        ours = evaluate(k * h, ys[k])[1]
        worst = max(worst, float(np.max(np.abs(ours - fd))))
        scale = max(scale, float(np.max(np.abs(ours))))
        checked += 1
    return worst, scale, checked, values
