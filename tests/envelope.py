"""The operating envelope: random input points for any emitted function, chosen by port unit.

Ranges follow THEORY §6.4's rig: pressures from near-vacuum to above supply, temperatures 250-400 K,
the full stroke, valve openings of both signs. A function may narrow a port with ``OVERRIDES``.
"""
from __future__ import annotations

import numpy as np

# unit -> (low, high); "stroke" and "u_max" are filled in from the model
UNIT_RANGES = {
    "Pa": (0.3e5, 7.0e5),
    "K": (250.0, 400.0),
    "m": (0.0, "stroke"),
    "m^2": ("-u_max", "u_max"),
    "m^3": (1e-6, 2e-4),
    "kg/s": (-5e-3, 5e-3),
    "m^3/s": (-1e-4, 1e-4),
    "m/s": (-0.5, 0.5),
    "N": (-300.0, 300.0),
    "N/s": (-1e4, 1e4),
}
# (function, port) -> (low, high) where a narrower or other range is meant
OVERRIDES = {
    ("valve_flow", "u"): (0.0, "u_max"),
}


def _resolve(value, model) -> float:
    if isinstance(value, str):
        sign = -1.0 if value.startswith("-") else 1.0
        key = value.lstrip("-")
        table = {"stroke": model["cylinder"]["stroke"], "u_max": model["valve"]["u_max"]}
        return sign * table[key]
    return float(value)


def port_range(function: str, port, model) -> tuple[float, float]:
    lo, hi = OVERRIDES.get((function, port.name), UNIT_RANGES.get(port.unit, (-1.0, 1.0)))
    return _resolve(lo, model), _resolve(hi, model)


def _plant_envelope(model):
    from derive.plant import operating_envelope

    return operating_envelope(model)


# function -> (model -> {port: {element: (low, high)}}): per-element ranges of mixed-unit vector ports
ELEMENT_RANGES = {"plant_step": _plant_envelope, "plant_init": _plant_envelope}


def _element_range(spec, port, model):
    provider = ELEMENT_RANGES.get(spec.name)
    ranges = provider(model).get(port.name) if provider else None
    if not ranges:
        return None
    names = port.elements or (port.name,)
    return (np.array([ranges[e][0] for e in names]), np.array([ranges[e][1] for e in names]))


def sample(spec, model, n: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """``n`` random points; vectors get independent elements in the port's range."""
    out = {}
    for p in spec.inputs:
        lo, hi = _element_range(spec, p, model) or port_range(spec.name, p, model)
        if p.size == 1:
            lo, hi = np.squeeze(lo)[()], np.squeeze(hi)[()]
        shape = (n,) if p.size == 1 else (n, p.size)
        out[p.name] = rng.uniform(lo, hi, size=shape)
    return out
