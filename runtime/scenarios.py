"""Scenario files (``scenarios/*.toml``): one simulated experiment of a generated system on its truth plant.

A scenario names a generated model and gives the run (duration, control rate, plant sub-steps,
seed), the person at one interaction port (impedance and intent), the environment per port (a
wall, a released load), the initial state, the controller's gains, and the plant's mismatch and
sensor noise. Everything model-specific comes from the model's manifest (its ``system`` block,
written by derive/): which ports exist, the ``[controller]``, ``[plant]`` and ``[initial]`` keys with
their ranges (computed from the model's numbers) and the parameters they set. So a new machine
needs no change here, and this module imports neither sympy, casadi nor derive/.

Every key is validated like a model file (fileschema): an unknown, missing, mistyped or
out-of-range key raises :class:`ScenarioError` naming the file, the key, the value and the allowed
range. ``overrides`` (``pneupass simulate --set human.stiffness=800``) are applied to the parsed
file before validation, so they get the same checks and messages. docs/scenarios.md documents
every key (checked against :func:`schema_markdown` by tests/test_scenarios.py).

Files in the 0.1 form (``[wall]`` and ``[load_release]`` at the top) are converted to
``[environment.<port>]`` ``wall`` and ``release`` with a one-line note.

Sub-steps: ``plant_step`` has a fixed number ``N`` of RK4 sub-steps built into its C (the manifest
says it). ``run.plant_substeps`` must be a positive multiple ``c N``; the runtime then calls
``plant_step`` ``c`` times per control period with ``dt = 1/(c control_rate)``. The sub-step
length ``1/(control_rate plant_substeps)`` must lie in [1, 50] us (THEORY §3.3).

:func:`random_scenario` samples the randomised experiments of THEORY §6.4 and §11.7.
"""
from __future__ import annotations

import copy
import json
import math
import re
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fileschema import Field, FileError, check_table, read_toml

from .paths import GENERATED_DIR, SCENARIOS_DIR


class ScenarioError(FileError):
    """A scenario file is invalid; the message names the file, key, value and allowed range."""


SUBSTEP_RANGE = (1e-6, 5e-5)  # s, allowed plant sub-step length
INTENT_KINDS = ("sine",)


def _f(key, unit, doc, low=None, high=None, low_open=False, high_open=False):
    return Field(key, float, unit, doc, low=low, high=high, low_open=low_open, high_open=high_open)


# the sections every system has; [controller], [plant] and [initial] add the model's keys
SCHEMA: dict[str, tuple[Field, ...]] = {
    "run": (
        _f("duration", "s", "simulated time", 0.0, 3600.0, low_open=True),
        _f("control_rate", "Hz", "controller rate (zero-order hold on the valve command); below 500 Hz the "
           "bound's one-step prediction fails (g = -0.25 J at 200 Hz on hpa_iso_wall); at 10-20 kHz a 2 kN/m person "
           "or a 1 m/s start gave g < 0 (hostile campaign)", 500.0, 5000.0),
        Field("plant_substeps", int, "1", "RK4 sub-steps per control period: a multiple of the sub-steps "
              "built into plant_step; sub-step length 1/(control_rate plant_substeps) in [1, 50] us", low=1),
        Field("seed", int, "1", "seed of the sensor noise; default 0", low=0),
    ),
    "human": (
        Field("port", str, "", "interaction port the person acts at (default: the model's human port)"),
        _f("stiffness", "N/m", "person's stiffness towards the intent: Fh = k (x_h - x) - b x' (a braced arm "
           "reaches about 2 kN/m; 3-5 kN/m with rho = 3 limit-cycled and drained the tank)", 0.0, 2e3),
        _f("damping", "N s/m", "person's damping b (a damper-like person takes energy out)", 0.0, 1e3),
    ),
    "intent": (  # the inline table human.intent
        Field("kind", str, "", "intent trajectory x_h(t) = offset + amplitude sin(2 pi frequency t)",
              choices=INTENT_KINDS),
        _f("amplitude", "m", "amplitude of the intent", 0.0, 1.0),
        _f("frequency", "Hz", "frequency of the intent (a person's voluntary motion stays below about 5 Hz)", 0.0, 10.0),
        _f("offset", "m", "centre of the intent (inside the port's range unless initial.position is given)",
           -1.0, 1.0),
        _f("phase", "deg", "phase of the sine: x_h(t) = offset + amplitude sin(2 pi frequency t + phase); default 0",
           -360.0, 360.0),
    ),
    "wall": (  # environment.<port>.wall
        _f("position", "m", "wall position x_w; it blocks motion towards +x beyond it (inside the port's range, "
           "ahead of the start)", -1.0, 2.0),
        _f("stiffness", "N/m", "wall stiffness k_w: Fe = -max(0, k_w (x - x_w) + b_w x') while x > x_w",
           0.0, 1e8, low_open=True),
        _f("damping", "N s/m", "wall damping b_w", 0.0, 1e5),
    ),
    "release": (  # environment.<port>.release
        _f("force", "N", "constant external force on the port from `time` on (a load released onto the "
           "person; negative pushes towards -x)", -1e4, 1e4),
        _f("time", "s", "release time", 0.0),
    ),
    "sensors": (  # keys of [plant], acting on each measurement by its unit
        # bounded where a sensor is still a sensor: the tank books the measured air energy, so a
        # pressure noise of 1e6 Pa (hostile campaign) is booked as energy nobody put in
        _f("pressure_noise", "Pa", "standard deviation of the pressure sensors' noise (a 10 bar transducer's "
           "is 0.1-1 kPa)", 0.0, 2e3),
        _f("pressure_quantum", "Pa", "pressure sensors' resolution (0: none; a 12-bit converter on 10 bar: 244 Pa)",
           0.0, 500.0),
        _f("force_noise", "N", "standard deviation of the force sensors' noise", 0.0, 10.0),
        _f("force_quantum", "N", "force sensors' resolution (0: none)", 0.0, 10.0),
        _f("position_noise", "m", "standard deviation of the position sensors' noise", 0.0, 5e-4),
        _f("position_quantum", "m", "position sensors' resolution (0: none; an encoder's is 1-10 um)", 0.0, 1e-4),
        _f("velocity_noise", "m/s", "standard deviation of the velocity measurements' noise", 0.0, 0.05),
        _f("angle_noise", "rad", "standard deviation of the joint angle sensors' noise (a joint's encoder)", 0.0, 5e-3),
        _f("angle_quantum", "rad", "joint angle sensors' resolution (0: none; a 10,000-line encoder's is 1.57e-4)",
           0.0, 1e-3),
        _f("angular_velocity_noise", "rad/s", "standard deviation of the joint velocity measurements' noise", 0.0, 0.5),
        _f("torque_noise", "N m", "standard deviation of the joint torque sensors' noise", 0.0, 5.0),
        _f("torque_quantum", "N m", "joint torque sensors' resolution (0: none)", 0.0, 1.0),
    ),
}
ENVIRONMENT_PARTS = ("wall", "release")
# a measurement's unit -> the sensor keys that act on it
SENSOR_OF_UNIT = {"Pa": "pressure", "N": "force", "m": "position", "m/s": "velocity", "rad": "angle",
                  "rad/s": "angular_velocity", "N m": "torque"}
TOP_LEVEL = (Field("model", str, "", "generated model to run (models/<model>.toml, generated/<model>/)"),
             Field("description", str, "", "one line saying what the scenario shows (optional)"))
SECTIONS = ("run", "human", "humans", "environment", "initial", "controller", "plant")
LEGACY_SECTIONS = {"wall": "wall", "load_release": "release"}


def manifest_fields(specs: list[dict]) -> tuple[Field, ...]:
    """Fields from the manifest's key specs (``{"key", "unit", "doc", "low", "high", ...}``)."""
    return tuple(Field(s["key"], float, s["unit"], s["doc"], low=s["low"], high=s["high"],
                       low_open=s["low_open"], high_open=s["high_open"]) for s in specs)


@dataclass
class Scenario:
    """A validated scenario. ``data`` holds the checked sections as read (missing optional keys absent)."""

    path: str
    model: str
    description: str
    data: dict[str, Any]
    system: dict[str, Any] = field(default_factory=dict, repr=False)  # the manifest's system block
    extra: dict[str, Any] = field(default_factory=dict)  # for random scenarios: what was sampled

    @property
    def run(self) -> dict[str, Any]:
        return self.data["run"]

    @property
    def duration(self) -> float:
        return self.run["duration"]

    @property
    def control_rate(self) -> float:
        return self.run["control_rate"]

    @property
    def seed(self) -> int:
        return self.run.get("seed", 0)

    @property
    def human(self) -> dict[str, Any]:
        return self.data["human"]

    @property
    def human_port(self) -> str:
        return self.data["human"]["port"]

    @property
    def intent(self) -> dict[str, Any]:
        return self.data["human"]["intent"]

    @property
    def persons(self) -> dict[str, dict[str, Any]]:
        """Port -> its person: ``[human]`` at its port, then each ``[humans.<port>]``."""
        return {self.human_port: self.human, **self.data.get("humans", {})}

    @property
    def environment(self) -> dict[str, dict[str, Any]]:
        return self.data.get("environment", {})

    @property
    def wall(self) -> dict[str, Any] | None:
        """The wall at the person's port (None without one)."""
        return self.environment.get(self.human_port, {}).get("wall")

    @property
    def release(self) -> dict[str, Any] | None:
        """The load released at the person's port (None without one)."""
        return self.environment.get(self.human_port, {}).get("release")

    @property
    def walls(self) -> dict[str, dict[str, Any]]:
        """Port -> its wall, for the ports that have one."""
        return {p: e["wall"] for p, e in self.environment.items() if "wall" in e}

    @property
    def controller(self) -> dict[str, float]:
        return self.data.get("controller", {})

    @property
    def plant(self) -> dict[str, float]:
        return self.data.get("plant", {})

    def intent_position(self, t: np.ndarray | float, intent: dict[str, Any] | None = None) -> np.ndarray | float:
        i = self.intent if intent is None else intent
        phase = math.radians(i.get("phase", 0.0))
        return i["offset"] + i["amplitude"] * np.sin(2 * math.pi * i["frequency"] * np.asarray(t) + phase)

    def initial(self) -> dict[str, float]:
        """``plant_init`` inputs by name: the given ``[initial]`` keys, else the manifest's defaults."""
        given = self.data.get("initial", {})
        out = {}
        for spec in self.system["initial_keys"]:
            value = given.get(spec["key"], spec.get("default"))
            out[spec["target"]] = float(self.intent_position(0.0)) if value == "intent" else value
        return out

    def plant_parameters(self) -> dict[str, float]:
        """plant_step parameters this scenario sets (by element name); ``dt`` is set by the runtime."""
        targets = {s["key"]: s["target"] for s in self.system["plant_keys"]}
        out = {targets[k]: v for k, v in self.plant.items() if k in targets}
        for port, person in self.persons.items():
            human = self.system["ports"][port]["human"]
            out[human["stiffness"]] = person["stiffness"]
            out[human["damping"]] = person["damping"]
        for port, env in self.environment.items():
            wall = env.get("wall")
            if wall:
                names = self.system["ports"][port]["environment"]["wall"]
                out.update({names[k]: wall[k] for k in ("position", "stiffness", "damping")})
        return out

    def env_columns(self, t: np.ndarray) -> dict[str, np.ndarray]:
        """``plant_step`` env elements over the control steps: the intent, released loads."""
        out = {self.system["ports"][port]["human"]["intent"]: np.asarray(self.intent_position(t, person["intent"]),
                                                                           dtype=float)
               for port, person in self.persons.items()}
        for port, env in self.environment.items():
            release = env.get("release")
            if release:
                name = self.system["ports"][port]["environment"]["release"]
                out[name] = np.where(t >= release["time"] - 1e-12, release["force"], 0.0)
        return out

    def noise(self, meas_names, meas_units) -> tuple[np.ndarray, np.ndarray]:
        """Per-measurement noise standard deviations and resolutions (0: none), by the measurement's unit."""
        p = self.plant
        kinds = [SENSOR_OF_UNIT.get(u, "") for u in meas_units]
        sigma = np.array([p.get(f"{k}_noise", 0.0) for k in kinds])
        quantum = np.array([p.get(f"{k}_quantum", 0.0) for k in kinds])
        return sigma, quantum

    def as_toml(self) -> str:
        """The scenario written back as TOML (for random scenarios and the logs)."""
        lines = [f"model = {json.dumps(self.model)}"]
        if self.description:
            lines.append(f"description = {json.dumps(self.description)}")

        def table(prefix, t):
            scalars = {k: v for k, v in t.items() if not isinstance(v, dict) or k in ("intent", "wall", "release")}
            lines.append(f"\n[{prefix}]")
            for k, v in scalars.items():
                if isinstance(v, dict):
                    inner = ", ".join(f"{ik} = {_toml_value(iv)}" for ik, iv in v.items())
                    lines.append(f"{k} = {{ {inner} }}")
                else:
                    lines.append(f"{k} = {_toml_value(v)}")

        for section, t in self.data.items():
            if section == "environment":
                for port, env in t.items():
                    table(f"environment.{port}", env)
            elif section == "humans":
                for port, person in t.items():
                    table(f"humans.{port}", {k: v for k, v in person.items() if k != "port"})
            else:
                table(section, t)
        return "\n".join(lines) + "\n"


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, int):
        return str(v)
    return repr(float(v))


def read_manifest(model: str, generated_dir: Path = GENERATED_DIR) -> dict:
    path = Path(generated_dir) / model / "manifest.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}


def upgrade(raw: dict[str, Any], port: str) -> dict[str, Any]:
    """A 0.1 scenario (``[wall]``, ``[load_release]`` at the top) with those moved to
    ``[environment.<port>]`` as ``wall`` and ``release``; other content is returned unchanged."""
    if not any(k in raw for k in LEGACY_SECTIONS):
        return raw
    raw = copy.deepcopy(raw)
    env = raw.setdefault("environment", {})
    target = env.setdefault(port, {}) if isinstance(env, dict) else {}
    for old, new in LEGACY_SECTIONS.items():
        if old in raw:
            target[new] = raw.pop(old)
    return raw


def apply_overrides(raw: dict[str, Any], overrides: list[str] | tuple[str, ...], where: str) -> dict[str, Any]:
    """``["human.stiffness=800", "run.seed=3"]`` set into parsed content; a value is read as a TOML
    value (``800``, ``"sine"``, ``{ position = 0.06, ... }``), else as a string."""
    raw = copy.deepcopy(raw)
    for item in overrides:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*", key):
            raise ScenarioError(f"{where}: --set {item!r}: expected KEY=VALUE with a dotted key, e.g. "
                                "human.stiffness=800")
        try:
            value = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            value = text.strip()
        node = raw
        parts = key.split(".")
        for p in parts[:-1]:
            nxt = node.setdefault(p, {})
            if not isinstance(nxt, dict):
                raise ScenarioError(f"{where}: --set {key}: {p} is a value, not a table")
            node = nxt
        node[parts[-1]] = value
    return raw


def scenario_from_dict(raw: dict[str, Any], where: str, generated_dir: Path = GENERATED_DIR,
                       overrides: tuple[str, ...] | list[str] = (), note=sys.stderr) -> Scenario:
    """Validate parsed scenario content; raise ScenarioError naming ``where``, the key, value and range."""
    if not isinstance(raw, dict):
        raise ScenarioError(f"{where}: expected a table of sections, got {raw!r}")
    raw = apply_overrides(raw, overrides, where)
    top = {}
    for f in TOP_LEVEL:
        if f.key in raw:
            try:
                top[f.key] = f.check(raw[f.key], f"{where}: {f.key}")
            except FileError as exc:
                raise ScenarioError(str(exc)) from None
        elif f.key == "model":
            raise ScenarioError(f"{where}: model is missing ({f.doc})")
    model_name = top["model"]
    manifest = read_manifest(model_name, generated_dir)
    system = manifest.get("system")
    if not system:
        have = sorted(p.parent.name for p in Path(generated_dir).glob("*/manifest.json"))
        raise ScenarioError(f"{where}: model = {model_name!r}: allowed: one of {', '.join(have) or 'none'} "
                            "(generated models; run `make generate`)")
    if any(k in raw for k in LEGACY_SECTIONS) and note is not None:
        print(f"pneupass: note: {where} is in the 0.1 form; [wall] and [load_release] are read as "
              f"[environment.{system['human_port']}] wall and release (docs/scenarios.md)", file=note)
    raw = upgrade(raw, system["human_port"])
    unknown = sorted(set(raw) - set(SECTIONS) - {f.key for f in TOP_LEVEL})
    if unknown:
        raise ScenarioError(f"{where}: unknown section or key [{unknown[0]}]; allowed: model, description, "
                            + ", ".join(f"[{s}]" for s in SECTIONS))
    data: dict[str, Any] = {}
    for section in ("run", "human"):
        if section not in raw:
            raise ScenarioError(f"{where}: missing section [{section}] with keys "
                                + ", ".join(f.key for f in SCHEMA[section]))
    data["run"] = check_table(raw["run"], SCHEMA["run"], "run", where, ("seed",), error=ScenarioError)
    data["human"] = check_table(raw["human"], SCHEMA["human"], "human", where, ("port",), also_allowed=("intent",),
                                error=ScenarioError)
    ports = system["ports"]
    data["human"].setdefault("port", system["human_port"])
    if data["human"]["port"] not in ports or "human" not in ports[data["human"]["port"]]:
        _fail(where, "human.port", data["human"]["port"], "allowed: one of "
              + ", ".join(repr(p) for p, d in ports.items() if "human" in d))
    if "intent" not in raw["human"]:
        raise ScenarioError(f"{where}: human.intent is missing (an inline table "
                            "{kind = \"sine\", amplitude, frequency, offset})")
    data["human"]["intent"] = check_table(raw["human"]["intent"], SCHEMA["intent"], "human.intent", where,
                                          ("phase",), error=ScenarioError)
    if "humans" in raw:
        if not isinstance(raw["humans"], dict):
            _fail(where, "humans", raw["humans"], "allowed: tables [humans.<port>] with stiffness, damping, intent")
        data["humans"] = {}
        for port, table in raw["humans"].items():
            if port not in ports or "human" not in ports[port] or port == data["human"]["port"]:
                _fail(where, f"humans.{port}", table, "allowed: a port a person can act at, other than human.port: "
                      + ", ".join(repr(p) for p, d in ports.items() if "human" in d and p != data["human"]["port"]))
            person = check_table(table, SCHEMA["human"], f"humans.{port}", where, ("port",),
                                 also_allowed=("intent",), error=ScenarioError)
            if "port" in person:
                _fail(where, f"humans.{port}.port", person["port"], "allowed: nothing (the table's name is the port)")
            if "intent" not in table:
                raise ScenarioError(f"{where}: humans.{port}.intent is missing (an inline table "
                                    "{kind = \"sine\", amplitude, frequency, offset})")
            person["intent"] = check_table(table["intent"], SCHEMA["intent"], f"humans.{port}.intent", where,
                                           ("phase",), error=ScenarioError)
            person["port"] = port
            data["humans"][port] = person
    if "environment" in raw:
        env = raw["environment"]
        if not isinstance(env, dict):
            _fail(where, "environment", env, "allowed: tables [environment.<port>], ports: " + ", ".join(ports))
        data["environment"] = {}
        for port, table in env.items():
            if port not in ports:
                _fail(where, f"environment.{port}", table, "allowed ports: " + ", ".join(ports))
            if not isinstance(table, dict):
                _fail(where, f"environment.{port}", table, "allowed: a table with " + ", ".join(ENVIRONMENT_PARTS))
            extra = sorted(set(table) - set(ENVIRONMENT_PARTS))
            if extra:
                raise ScenarioError(f"{where}: unknown key environment.{port}.{extra[0]}; allowed: "
                                    + ", ".join(ENVIRONMENT_PARTS))
            for part in ENVIRONMENT_PARTS:
                if part in table and ports[port]["environment"].get(part, True) is None:
                    _fail(where, f"environment.{port}.{part}", table[part], f"allowed: no {part} at this port (a joint; "
                          "the leg's environment is the ground and the payload, [plant] keys)")
            data["environment"][port] = {
                part: check_table(table[part], SCHEMA[part], f"environment.{port}.{part}", where, error=ScenarioError)
                for part in ENVIRONMENT_PARTS if part in table}
    keyed = {"initial": manifest_fields(system["initial_keys"]),
             "controller": manifest_fields(system["controller_keys"]),
             "plant": manifest_fields(system["plant_keys"]) + SCHEMA["sensors"]}
    for section, fields in keyed.items():
        if section in raw:
            data[section] = check_table(raw[section], fields, section, where, tuple(f.key for f in fields),
                                        error=ScenarioError)
    _cross_checks(data, where, manifest)
    return Scenario(path=where, model=model_name, description=top.get("description", ""), data=data,
                    system=system)


def _fail(where, key, value, rule):
    raise ScenarioError(f"{where}: {key} = {value!r}: {rule}")


def _cross_checks(d: dict, where: str, manifest: dict) -> None:
    run = d["run"]
    if run["duration"] * run["control_rate"] < 1.0:
        _fail(where, "run.duration", run["duration"], f"allowed range [{1.0 / run['control_rate']:g}, 3600] s: at "
              "least one control period")
    h = 1.0 / (run["control_rate"] * run["plant_substeps"])
    if not SUBSTEP_RANGE[0] <= h <= SUBSTEP_RANGE[1]:
        lo = math.ceil(1.0 / (run["control_rate"] * SUBSTEP_RANGE[1]))
        hi = math.floor(1.0 / (run["control_rate"] * SUBSTEP_RANGE[0]))
        _fail(where, "run.plant_substeps", run["plant_substeps"],
              f"gives sub-steps of {h * 1e6:.3g} us; allowed [1, 50] us, i.e. [{lo}, {hi}] at "
              f"run.control_rate = {run['control_rate']:g} Hz")
    built = built_in_substeps(manifest)
    if built and run["plant_substeps"] % built:
        _fail(where, "run.plant_substeps", run["plant_substeps"],
              f"allowed: a multiple of {built} (the RK4 sub-steps built into {manifest['model']}'s plant_step)")
    bounds = manifest["system"].get("energy", {}).get("bounds")
    c = d.get("controller", {})
    if bounds and any(bounds[k] in c for k in bounds):
        defaults = controller_defaults(manifest)
        lo = c.get(bounds["low"], defaults.get(bounds["low"], 0.0))
        hi = c.get(bounds["high"], defaults.get(bounds["high"], math.inf))
        if lo >= hi:
            _fail(where, f"controller.{bounds['low']}", lo, f"allowed: below controller.{bounds['high']} = {hi!r}")
        start = bounds.get("initial")
        if start:  # a tank that starts outside its bounds leaves the valve closed, or releases energy
            e0 = c.get(start, defaults.get(start, lo))
            if not lo <= e0 <= hi:
                _fail(where, f"controller.{start}", e0, f"allowed range [{lo!r}, {hi!r}] J: from "
                      f"controller.{bounds['low']} to controller.{bounds['high']}")
    defaults = controller_defaults(manifest)
    for spec in manifest["system"]["plant_keys"]:  # a plant setting bounded by a controller setting
        bound = spec.get("at_most")
        value = d.get("plant", {}).get(spec["key"])
        if bound and value is not None:
            gain = c.get(bound["controller"], defaults.get(bound["controller"]))
            if gain is not None and value > bound["factor"] * gain * (1 + 1e-12):
                _fail(where, f"plant.{spec['key']}", value, f"allowed range [{spec['low']:g}, "
                      f"{bound['factor'] * gain:.4g}] {spec['unit']}: at most {bound['factor']:.4g} x "
                      f"controller.{bound['controller']} = {gain:g}")
    for port, env in d.get("environment", {}).items():
        limit = manifest["system"]["ports"][port]["environment"].get("release_force_limit")
        force = env.get("release", {}).get("force")
        if limit is not None and force is not None and abs(force) > limit:
            _fail(where, f"environment.{port}.release.force", force, f"allowed range [{-limit:.4g}, {limit:.4g}] N: "
                  "half of what the actuator can push on its weaker side")
    for port, env in d.get("environment", {}).items():
        wall = env.get("wall")
        if wall is None:
            continue
        lo, hi = manifest["system"]["ports"][port]["range"]
        start = d.get("initial", {}).get("position", d["human"]["intent"]["offset"] if port == d["human"]["port"]
                                         else lo)
        if not (lo <= wall["position"] <= hi and wall["position"] >= start):
            _fail(where, f"environment.{port}.wall.position", wall["position"],
                  f"allowed range [{max(lo, start):g}, {hi:g}] m: inside the port's range [{lo:g}, {hi:g}] m and "
                  f"ahead of the start at {start:g} m (a run may not start inside the wall)")
    port = manifest["system"]["ports"][d["human"]["port"]]
    load = manifest["system"].get("components", {}).get("loads", {}).get(port.get("component"))
    v0 = d.get("initial", {}).get("velocity")
    if bounds and load and v0:  # the load's kinetic energy at the start within the tank's reserve
        reserve = c.get(bounds["low"], defaults.get(bounds["low"], math.inf))
        mass = load["mass"] + d.get("plant", {}).get("mass_mismatch", 0.0)
        if 0.5 * mass * v0 ** 2 > reserve * (1 + 1e-12):
            limit = math.sqrt(2.0 * reserve / mass)
            _fail(where, "initial.velocity", v0, f"allowed range [{-limit:.4g}, {limit:.4g}] m/s here: the load's "
                  f"kinetic energy at the start, 1/2 ({mass:g} kg) v^2 = {0.5 * mass * v0 ** 2:.4g} J, may not exceed "
                  f"the tank's reserve controller.{bounds['low']} = {reserve:.4g} J")
    push = port.get("push_limit")
    if push is not None:  # the person may not push harder than the actuator can
        lo, hi = port["range"]
        intent = d["human"]["intent"]
        reach = max(abs(intent["offset"] + intent["amplitude"] - lo), abs(intent["offset"] - intent["amplitude"] - hi))
        spring = d["human"]["stiffness"] * reach
        if spring > push * (1 + 1e-12):
            _fail(where, "human.stiffness", d["human"]["stiffness"],
                  f"allowed range [0, {push / reach:.4g}] N/m with this intent: the person would push with up to "
                  f"{spring:.4g} N (stiffness x {reach:.4g} m, the farthest the intent gets from a point of the "
                  f"range [{lo:g}, {hi:g}] m), more than the {push:.4g} N the actuator pushes on its weaker side")
        speed = abs(d.get("initial", {}).get("velocity", 0.0))
        if spring + d["human"]["damping"] * speed > push * (1 + 1e-12):
            _fail(where, "human.damping", d["human"]["damping"],
                  f"allowed range [0, {(push - spring) / speed:.4g}] N s/m with initial.velocity = "
                  f"{speed:g} m/s: the person would push with up to {spring + d['human']['damping'] * speed:.4g} N "
                  f"at the start, more than the {push:.4g} N the actuator pushes on its weaker side")
    persons = {"human": d["human"], **{f"humans.{p}": h for p, h in d.get("humans", {}).items()}}
    for label, person in persons.items():
        port = manifest["system"]["ports"][person["port"]]
        unit = port.get("unit", "m")
        lo, hi = port["range"]
        offset = person["intent"]["offset"]
        if not lo <= offset <= hi:
            _fail(where, f"{label}.intent.offset", offset, f"allowed range [{lo:g}, {hi:g}] {unit}: the port's range "
                  "(the start position unless initial.position is given)")
        amplitude = person["intent"]["amplitude"]
        if offset - amplitude < lo - 1e-12 or offset + amplitude > hi + 1e-12:
            _fail(where, f"{label}.intent.amplitude", amplitude, f"allowed range [0, "
                  f"{min(offset - lo, hi - offset):.4g}] {unit} with offset {offset:g} {unit}: the intent stays inside "
                  f"the port's range [{lo:g}, {hi:g}] {unit} (an intent beyond it slams the end stops, faster than the "
                  "1 kHz samples resolve)")


def built_in_substeps(manifest: dict) -> int:
    """The RK4 sub-steps built into plant_step, from plant_init's ``substeps`` port (0 if unknown)."""
    for f in manifest.get("functions", []):
        if f["name"] == "plant_init":
            for p in f["outputs"]:
                found = re.search(r"N = (\d+)", p.get("doc", "")) if p["name"] == "substeps" else None
                if found:
                    return int(found.group(1))
    return 0


def controller_defaults(manifest: dict) -> dict[str, float]:
    """controller_step's parameter names and defaults from the manifest."""
    for f in manifest.get("functions", []):
        if f["name"] == "controller_step":
            port = next(p for p in f["inputs"] if p["name"] == "params")
            return dict(zip(port["elements"], port.get("defaults", [math.nan] * len(port["elements"]))))
    return {}


def resolve_path(name_or_path: str | Path, scenarios_dir: Path = SCENARIOS_DIR) -> Path:
    """A scenario path, or the name of one in scenarios/ (with or without .toml)."""
    p = Path(name_or_path)
    if p.exists():
        return p
    candidate = Path(scenarios_dir) / (p.name if p.suffix == ".toml" else f"{p.name}.toml")
    if candidate.exists():
        return candidate
    have = sorted(q.stem for q in Path(scenarios_dir).glob("*.toml"))
    raise ScenarioError(f"{name_or_path}: no such scenario file; scenarios in {scenarios_dir}: "
                        + (", ".join(have) or "none"))


def load_scenario(name_or_path: str | Path, scenarios_dir: Path = SCENARIOS_DIR, generated_dir: Path = GENERATED_DIR,
                  overrides: tuple[str, ...] | list[str] = (), note=sys.stderr) -> Scenario:
    """Read and validate a scenario file (a path, or a name in scenarios/), with ``--set`` overrides."""
    path = resolve_path(name_or_path, scenarios_dir)
    raw = read_toml(path, error=ScenarioError)
    return scenario_from_dict(raw, str(path), generated_dir, overrides, note)


def schema_markdown(manifest: dict | None = None) -> str:
    """The scenario keys as a Markdown table (docs/scenarios.md is checked against it, with the
    model-specific keys of ``manifest``, by default hpa_iso's)."""
    manifest = manifest or read_manifest("hpa_iso")
    system = manifest["system"]
    rows = ["| key | unit | allowed | meaning |", "|---|---|---|---|"]

    def add(label, fields, optional=True):
        for f in fields:
            opt = " (optional)" if optional else ""
            rows.append(f"| `{label}.{f.key}` | {f.unit or '-'} | {f.describe_range()} | {f.doc}{opt} |")

    for f in TOP_LEVEL:
        rows.append(f"| `{f.key}` | - | string | {f.doc} |")
    add("run", SCHEMA["run"][:3], optional=False)
    add("run", SCHEMA["run"][3:])
    add("human", SCHEMA["human"][:1])
    add("human", SCHEMA["human"][1:], optional=False)
    add("human.intent", SCHEMA["intent"][:4], optional=False)
    add("human.intent", SCHEMA["intent"][4:])
    rows.append("| `humans.<port>` | - | table | another person, at another port (a joint of a multi-joint "
                "machine): `stiffness`, `damping` and `intent` as in `[human]`; units per the port (rad, N m/rad at "
                "a joint) (optional) |")
    add("environment.<port>.wall", SCHEMA["wall"])
    add("environment.<port>.release", SCHEMA["release"])
    add("initial", manifest_fields(system["initial_keys"]))
    add("controller", manifest_fields(system["controller_keys"]))
    add("plant", manifest_fields(system["plant_keys"]) + SCHEMA["sensors"])
    return "\n".join(rows) + "\n"


# ---------------------------------------------------------------------------------------------
# randomised scenarios for the closed-loop suites (THEORY §6.4, §11.7)

RANDOM_KINDS = ("free", "wall", "resist", "release")


def random_scenario(rng: np.random.Generator, model: str, kind: str, duration: float = 8.0,
                    control_rate: float = 1000.0, plant_substeps: int | None = None, **overrides) -> Scenario:
    """A randomised experiment of ``kind`` on ``model``, validated like a file.

    Common to all kinds (THEORY §6.4): rho 2-5; plant Coulomb friction 2-6 N, viscous 0-5 N s/m,
    valve lag 2-5 ms (the controller keeps its model's lag: a mismatch), load-mass mismatch
    -0.3..+0.5 kg, supply offset +-20 kPa, heat transfer 10-40 W/(m^2 K); sensor noise: pressure
    100-500 Pa, force 0.05-0.4 N, velocity 0-2 mm/s, position resolution 0, 5 or 10 um. The
    motion is centred in the human port's range. On a vertical axis the person's stiffness is at
    least what holds the amplified weight with a sag of a quarter of the range, the start is where
    they hold it, ``(1 + rho) k_h (x_h - x) = M g``, and a wall sits below the load's reach.

    - ``free``: a person 150-500 N/m, 10-30 N s/m following a 2-3 cm, 0.3-1 Hz sine; no wall.
    - ``wall``: the same person and a wall 1e4-2e5 N/m (0-300 N s/m) that the intent pushes 5-15 mm into.
    - ``resist``: a damper-like person (40-150 N s/m, and only 20-100 N/m towards a 2-3 cm,
      0.3-1 Hz sine) resisting the motion of a machine that starts at 0.1-0.4 m/s.
    - ``release``: a person (150-500 N/m, 10-30 N s/m) holding still; at 1-3 s a load (either
      direction) is released onto them, sized so that the amplified person holds it at a static
      deflection of 5-30 mm, ``F = (1 + rho) k_h d`` with the final ``rho`` (after ``overrides``).

    ``overrides`` replace whole sections or keys: ``controller={...}`` merges into [controller],
    likewise ``plant``, ``run``, ``human``; ``wall={...}`` / ``wall=None`` set or remove the wall of
    the contact port. The wall (and a released load) act at the manifest's ``contact_ports`` (one
    drawn at random when there are several: a teleoperator's slaves, or the load they carry), else
    at the human port.
    """
    if kind not in RANDOM_KINDS:
        raise ValueError(f"unknown random scenario kind {kind!r}; kinds are: {', '.join(RANDOM_KINDS)}")
    manifest = read_manifest(model)
    system = manifest["system"]
    port = system["human_port"]
    lo, hi = system["ports"][port]["range"]
    mid = 0.5 * (lo + hi)
    u = rng.uniform
    if plant_substeps is None:  # the built-in count: one plant_step call per control period
        plant_substeps = built_in_substeps(manifest) or 20
    data: dict[str, Any] = {
        "model": model,
        "description": f"random {kind} scenario",
        "run": {"duration": float(duration), "control_rate": float(control_rate),
                "plant_substeps": int(plant_substeps), "seed": int(rng.integers(0, 2**31 - 1))},
        "controller": {"rho": u(2.0, 5.0)},
        "plant": {"friction_coulomb": u(2.0, 6.0), "friction_viscous": u(0.0, 5.0),
                  "valve_lag": u(0.002, 0.005), "mass_mismatch": u(-0.3, 0.5),
                  "supply_pressure_offset": u(-2e4, 2e4), "heat_transfer": u(10.0, 40.0),
                  "pressure_noise": u(100.0, 500.0), "force_noise": u(0.05, 0.4),
                  "velocity_noise": u(0.0, 2e-3), "position_quantum": float(rng.choice([0.0, 5e-6, 1e-5]))},
    }
    person = {"stiffness": u(150.0, 500.0), "damping": u(10.0, 30.0)}
    sine = {"kind": "sine", "amplitude": u(0.02, 0.03), "frequency": u(0.3, 1.0), "offset": mid}
    env: dict[str, Any] = {}
    if kind == "free":
        data["human"] = dict(person, intent=sine)
    elif kind == "wall":
        data["human"] = dict(person, intent=sine)
        depth = u(0.005, 0.015)  # how far the intent pushes into the wall; placed below, after the sag
        env["wall"] = {"position": depth, "stiffness": float(np.exp(u(np.log(1e4), np.log(2e5)))),
                       "damping": u(0.0, 300.0)}
    elif kind == "resist":
        data["human"] = {"stiffness": u(20.0, 100.0), "damping": u(40.0, 150.0), "intent": sine}
        data["initial"] = {"position": mid, "velocity": float(rng.choice([-1.0, 1.0])) * u(0.1, 0.4)}
    else:  # release
        data["human"] = dict(person, intent={"kind": "sine", "amplitude": 0.0, "frequency": 0.0, "offset": mid})
        deflection = float(rng.choice([-1.0, 1.0])) * u(0.005, 0.03)
        env["release"] = {"force": 0.0, "time": u(1.0, 3.0)}  # force set below, after the overrides
    for key, value in overrides.items():
        if key == "wall":
            if value is None:
                env.pop("wall", None)
            else:
                env["wall"] = value
        elif value is None:
            data.pop(key, None)
        elif isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    rho = data.get("controller", {}).get("rho", controller_defaults(manifest).get("rho", 3.0))
    weight = _weight(system, port)
    if weight and "stiffness" not in overrides.get("human", {}):
        # a person who can hold the amplified weight with a sag of at most a quarter of the range
        floor = weight / ((1.0 + rho) * 0.25 * (hi - lo))
        data["human"]["stiffness"] = max(data["human"]["stiffness"], floor)
    if kind == "release" and env.get("release", {}).get("force") == 0.0:
        env["release"]["force"] = (1.0 + rho) * data["human"]["stiffness"] * deflection
    sag = weight / ((1.0 + rho) * max(data["human"]["stiffness"], 1e-9)) if weight else 0.0
    if weight and "position" not in data.get("initial", {}):
        data.setdefault("initial", {})["position"] = float(min(max(mid - sag, lo), hi))
    if kind == "wall" and "wall" in env and "wall" not in overrides:  # the load's reach, less the depth
        env["wall"]["position"] = data["human"]["intent"]["offset"] - sag + sine["amplitude"] - depth
    if env:
        contact = system.get("contact_ports", [port])
        at = contact[0] if len(contact) == 1 else str(rng.choice(contact))
        data["environment"] = {at: env}
    scenario = scenario_from_dict(_plain(data), f"random_scenario({model!r}, {kind!r})")
    scenario.extra = {"kind": kind}
    return scenario


def _weight(system: dict, port: str) -> float:
    """The weight along -x of the load at ``port`` (0 on a horizontal axis)."""
    load = system["components"]["loads"].get(system["ports"][port]["component"], {})
    return load["mass"] * load["gravity"] if load.get("axis") == "vertical" else 0.0


def _plain(value):
    """numpy scalars -> Python numbers (the validator wants int/float/str)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value
