"""Which functions a model emits: each physics module contributes its own ``functions(model)``."""
from __future__ import annotations

from . import actuator, chamber, energy, hpa, plant, valve

PHYSICS_MODULES = (valve, actuator, chamber, energy, hpa, plant)


def functions_for(model) -> list:
    specs = []
    for module in PHYSICS_MODULES:
        specs.extend(module.functions(model))
    names = [s.name for s in specs]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ValueError(f"function names emitted twice: {sorted(dup)}")
    return specs
