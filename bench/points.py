"""Input points for benchmarking any generated function, chosen from its manifest ports.

A port with ``defaults`` (a parameter vector: gains, limits) always takes its defaults. Other ports
draw uniformly from the rig's normal operating range for their unit (THEORY §6.4: chambers between
1.2 and 5.5 bar, positions inside the stroke, valve openings of both signs), so timings reflect the
branches a running controller takes; they are not the envelope tests' extremes. Elements named like
a known quantity (``P1``, ``x``, ``u`` ...) use that quantity's range whatever the port's unit.
"""
from __future__ import annotations

import numpy as np

# unit -> (low, high); strings are filled in from the model
UNIT_RANGES = {
    "Pa": (1.2e5, 5.5e5),
    "K": (280.0, 330.0),
    "m": ("0.05 stroke", "0.95 stroke"),
    "m^2": ("-0.5 u_max", "0.5 u_max"),
    "m^3": (1e-5, 8e-5),
    "kg": (2e-5, 4e-4),  # air in one chamber, P V/(R T)
    "kg/s": (-2e-3, 2e-3),
    "m^3/s": (-5e-5, 5e-5),
    "m/s": (-0.2, 0.2),
    "m/s^2": (-5.0, 5.0),
    "N": (-150.0, 150.0),
    "N/s": (-2000.0, 2000.0),
    "J": (0.5, 2.0),
    "W": (-20.0, 20.0),
    "s": (0.0, 1.0),
}
# element name without its trailing digits -> unit, for vector ports whose elements differ in unit
ELEMENT_UNITS = {
    "P": "Pa", "T": "K", "x": "m", "xv": "m", "xE": "m", "v": "m/s", "xdot": "m/s", "xvdot": "m/s",
    "u": "m^2", "m": "kg", "mdot": "kg/s", "F": "N", "Fh": "N", "Fa": "N", "Fad": "N", "f": "N",
    "fdot": "N/s", "E": "J", "Ef": "J", "E_f": "J", "W": "J",
}
# (function, port or element) -> (low, high), where a function means a narrower range
OVERRIDES = {
    ("valve_flow", "u"): ("0 u_max", "0.5 u_max"),
}


def _resolve(value, model) -> float:
    if isinstance(value, str):
        factor, key = value.split()
        table = {"stroke": model["cylinder"]["stroke"], "u_max": model["valve"]["u_max"]}
        return float(factor) * table[key]
    return float(value)


def _range(function: str, name: str, unit: str, model) -> tuple[float, float]:
    lo, hi = OVERRIDES.get((function, name), UNIT_RANGES.get(unit, (-1.0, 1.0)))
    return _resolve(lo, model), _resolve(hi, model)


def sample(function: dict, model, n: int, rng: np.random.Generator) -> np.ndarray:
    """``(n, n_in)`` points for the manifest entry ``function`` (its flat input vector per row)."""
    out = np.empty((n, function["n_in"]))
    for port in function["inputs"]:
        size, offset = port["shape"][0], port["offset"]
        if port.get("defaults"):
            out[:, offset:offset + size] = np.asarray(port["defaults"], dtype=float)
            continue
        elements = port.get("elements") or ()
        names = elements or ([port["name"]] * size)
        for k, name in enumerate(names):
            unit = ELEMENT_UNITS.get(name.rstrip("0123456789"), port["unit"]) if elements else port["unit"]
            lo, hi = _range(function["name"], name, unit, model)
            out[:, offset + k] = rng.uniform(lo, hi, size=n)
    return out
