"""Input points for benchmarking any generated function, chosen from its manifest ports.

A port with ``defaults`` (a parameter vector: gains, limits) always takes its defaults. Other ports
draw uniformly from the rig's normal operating range for their unit (THEORY §6.4: chambers between
1.2 and 5.5 bar, positions inside the stroke, valve openings of both signs), so timings reflect the
branches a running controller takes; they are not the envelope tests' extremes. Elements named like
a known quantity (``P1``, ``x``, ``u`` ...) use that quantity's range whatever the port's unit.

A ``state`` input is made consistent with the other inputs when the model has an initialiser
(``controller_init`` for ``controller_step``, ``plant_init`` for ``plant_step``: a function with a
``state`` output of the same size): the state is the initialiser's output at the sampled inputs,
advanced ``SETTLE_STEPS`` calls of the function itself (its ``next_state`` fed back), as a running
controller or plant would hold it.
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
    # controller state (derive/hpa.py) and plant state/environment (derive/plant.py)
    "xv_dot": "m/s", "f_dot": "N/s", "W_prev": "J", "Fa_prev": "N", "x_prev": "m", "virtual_pending": "J",
    "u_valve": "m^2", "xdot_f": "m/s", "W_h": "J", "W_env": "J", "W_stop": "J", "D_fric": "J",
    "Q_wall": "J", "H_in": "J", "x_h": "m", "F_ext": "N",
}
SETTLE_STEPS = 3  # steps a state is advanced from its initialiser before it is used as a point
# (function, port or element) -> (low, high), where a function means a narrower range
OVERRIDES = {
    ("valve_flow", "u"): ("0 u_max", "0.5 u_max"),
}


def _rig(model):
    """The rig whose stroke and valve size the ranges use: the model itself, or a system model's
    first actuator (the teleoperators' actuators share one cylinder and valve)."""
    try:
        model["cylinder"]
        return model
    except KeyError:
        return model.rig(list(model.actuators)[0])


def _resolve(value, model) -> float:
    if isinstance(value, str):
        factor, key = value.split()
        rig = _rig(model)
        table = {"stroke": rig["cylinder"]["stroke"], "u_max": rig["valve"]["u_max"]}
        return float(factor) * table[key]
    return float(value)


def element_unit(name: str, default: str) -> str:
    """The unit of an element by its name: ``P1`` -> Pa, also with a side suffix (``P1_slave_1``,
    ``x_master``, ``E_f_slave_2``: a system model's per-actuator elements)."""
    parts = name.split("_")
    for n in range(len(parts), 0, -1):
        stem = "_".join(parts[:n])
        for candidate in (stem, stem.rstrip("0123456789")):
            if candidate in ELEMENT_UNITS:
                return ELEMENT_UNITS[candidate]
    return default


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
            unit = element_unit(name, port["unit"]) if elements else port["unit"]
            lo, hi = _range(function["name"], name, unit, model)
            out[:, offset + k] = rng.uniform(lo, hi, size=n)
    return out


def _initialiser(functions: dict, info: dict):
    """The manifest function whose only output is ``info``'s ``state`` input (``X_init`` for ``X_step``)."""
    state = next((p for p in info["inputs"] if p["name"] == "state"), None)
    if state is None:
        return None
    stem = info["name"].rsplit("_", 1)[0]
    for other in sorted(functions.values(), key=lambda f: f.name != f"{stem}_init"):
        outs = [p for p in other.info["outputs"] if p["name"] == "state"]
        if other.name != info["name"] and outs and outs[0]["shape"] == state["shape"]:
            return other
    return None


def operating_points(compiled_model, info: dict, model, n: int, rng: np.random.Generator) -> np.ndarray:
    """``sample`` with a consistent ``state`` where the model has an initialiser (see the module doc).

    The initialiser's inputs that the function also takes get the function's sampled values; the
    others (e.g. ``plant_init``'s initial pressure) are sampled for it the same way.
    """
    points = sample(info, model, n, rng)
    init = _initialiser(compiled_model.functions, info)
    if init is None:
        return points
    ports = {p["name"]: p for p in info["inputs"]}
    state = ports["state"]
    init_points = sample(init.info, model, n, rng)
    out_state = next(p for p in init.info["outputs"] if p["name"] == "state")
    fn = compiled_model[info["name"]]
    feedback = next((p for p in info["outputs"] if p["name"] == "next_state"), None)
    b_init, b_step = init.bind(), fn.bind()
    s0, s1 = state["offset"], state["offset"] + state["shape"][0]
    for row, init_row in zip(points, init_points):
        b_init.input[:] = init_row
        for p in init.info["inputs"]:
            q = ports.get(p["name"])
            if q is not None and q["shape"] == p["shape"]:
                b_init.input[p["offset"]:p["offset"] + p["shape"][0]] = row[q["offset"]:q["offset"] + q["shape"][0]]
        out = b_init()
        row[s0:s1] = out[out_state["offset"]:out_state["offset"] + out_state["shape"][0]]
        if feedback is None:
            continue
        for _ in range(SETTLE_STEPS):
            b_step.input[:] = row
            out = b_step()
            row[s0:s1] = out[feedback["offset"]:feedback["offset"] + feedback["shape"][0]]
    return points
