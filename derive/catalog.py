"""Which functions a model emits, following its description (derive/modelfile.py).

- **Per actuator kind**: ``valve``, ``command``, ``actuator``, ``chamber`` and ``energy`` emit the
  functions of one actuator (its cylinder, valve and command map), once per *kind*: actuators
  with the same cylinder, valve and command share them. With one kind the names are plain
  (``valve_flow``); with several, each kind's functions end in the name of its first actuator
  (``valve_flow_master``).
- **Per system**: the controller family (``hpa`` for the amplifier, ``teleoperator`` for
  teleoperation) and the truth plant (``plant``; ``coupled_plant`` for several actuators), and
  their ``describe`` blocks that the manifest's ``system`` section carries. A module with
  ``TAKES_SYSTEM = True`` reads the whole model, the others one actuator's ``model.rig()``.
"""
from __future__ import annotations

import json

from . import (actuator, chamber, command, coupled_plant, crawler_plant, energy, hpa, leg, metering, plant,
               reservoir_plant, teleoperator, valve)

ACTUATOR_MODULES = (valve, command, actuator, chamber, energy)
FAMILY_MODULES = {"amplifier": (hpa, plant), "teleoperation": (teleoperator, coupled_plant),
                  "metering": (metering, reservoir_plant), "leg": (leg, crawler_plant)}
PHYSICS_MODULES = ACTUATOR_MODULES + (hpa, plant, teleoperator, coupled_plant, metering,
                                      reservoir_plant, leg, crawler_plant)  # every module the catalog emits from


def actuator_kinds(model) -> dict[str, list[str]]:
    """First actuator of each kind -> the actuators of that kind (same cylinder, valve, command)."""
    kinds: dict[str, list[str]] = {}
    keys: dict[str, str] = {}
    for name, a in model.actuators.items():
        key = json.dumps({k: a[k] for k in ("cylinder", "valve", "command")}, sort_keys=True)
        first = keys.setdefault(key, name)
        kinds.setdefault(first, []).append(name)
    return kinds


def actuator_functions(model) -> list:
    """The per-actuator-kind functions (plain names with one kind, suffixed with several)."""
    specs = []
    kinds = actuator_kinds(model)
    for kind in kinds:
        rig = model.rig(kind)
        for module in ACTUATOR_MODULES:
            for spec in module.functions(rig):
                if len(kinds) > 1:
                    spec.name = f"{spec.name}_{kind}"
                specs.append(spec)
    return specs


def functions_for(model) -> list:
    specs = actuator_functions(model)
    for module in FAMILY_MODULES[model.family]:
        specs.extend(module.functions(_view(module, model)))
    names = [s.name for s in specs]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ValueError(f"function names emitted twice: {sorted(dup)}")
    return specs


def system_description(model) -> dict:
    """The manifest's ``system`` block: the components with their numbers, the actuator kinds, and
    what the runtime needs to run, log and judge a scenario (each family module's ``describe``)."""
    out = {"family": model.family, "design_process": model.design_process,
           "components": {"actuators": model.actuators, "loads": model.loads, "supply": model["supply"],
                          "master": model["master"], "gas": model["gas"], "ambient": model["ambient"]},
           "actuator_kinds": actuator_kinds(model)}
    for section in ("mechanism", "couplings"):
        if section in model.data:
            out["components"][section] = model[section]
    for module in FAMILY_MODULES[model.family]:
        out.update(module.describe(_view(module, model)))
    return out


def _view(module, model):
    """What a family module reads: the whole system (``TAKES_SYSTEM``) or its one actuator's rig."""
    return model if getattr(module, "TAKES_SYSTEM", False) else model.rig()
