"""Scenario files (``scenarios/*.toml``): one simulated experiment of the amplifier on the truth plant.

A scenario names a generated model and sets the run (duration, control rate, plant sub-steps), the
person, an optional wall and released load, the controller's gains and the plant's mismatch and
sensor noise. It is validated like a model file (derive/modelfile.py's :class:`Field`): an
unknown, missing, mistyped or out-of-range key raises :class:`ScenarioError` naming the file, the
key, the value and the allowed range. docs/scenarios.md documents every key (checked against
:func:`schema_markdown` by tests/test_scenarios.py).

Sub-steps: ``plant_step`` has a fixed number ``N`` of RK4 sub-steps built into its C (``plant_init``
reports it). ``run.plant_substeps`` must be a positive multiple ``c N``; the runtime then calls
``plant_step`` ``c`` times per control period with ``dt = 1/(c control_rate)``. The sub-step
length ``1/(control_rate plant_substeps)`` must lie in [1, 50] us (THEORY §3.3).

:func:`random_scenario` samples the randomised experiments of THEORY §6.4 and §11.7 for the
closed-loop suites.
"""
from __future__ import annotations

import copy
import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from derive.modelfile import Field, ModelError, check_table, load_model, read_toml

from .paths import GENERATED_DIR, MODELS_DIR, SCENARIOS_DIR


class ScenarioError(ModelError):
    """A scenario file is invalid; the message names the file, key, value and allowed range."""


SUBSTEP_RANGE = (1e-6, 5e-5)  # s, allowed plant sub-step length
INTENT_KINDS = ("sine",)


def _f(key, unit, doc, low=None, high=None, low_open=False, high_open=False):
    return Field(key, float, unit, doc, low=low, high=high, low_open=low_open, high_open=high_open)


# section -> fields; every key of a section is required unless the section is in OPTIONAL_KEYS
SCHEMA: dict[str, tuple[Field, ...]] = {
    "run": (
        _f("duration", "s", "simulated time", 0.0, 3600.0, low_open=True),
        _f("control_rate", "Hz", "controller rate (zero-order hold on the valve command)", 100.0, 20000.0),
        Field("plant_substeps", int, "1", "RK4 sub-steps per control period: a multiple of the sub-steps "
              "built into plant_step; sub-step length 1/(control_rate plant_substeps) in [1, 50] us", low=1),
        Field("seed", int, "1", "seed of the sensor noise; default 0", low=0),
    ),
    "human": (
        _f("stiffness", "N/m", "person's stiffness towards the intent: Fh = k (x_h - x) - b x'", 0.0, 1e4),
        _f("damping", "N s/m", "person's damping b (a damper-like person takes energy out)", 0.0, 1e3),
    ),
    "intent": (  # the inline table human.intent
        Field("kind", str, "", "intent trajectory x_h(t) = offset + amplitude sin(2 pi frequency t)",
              choices=INTENT_KINDS),
        _f("amplitude", "m", "amplitude of the intent", 0.0, 1.0),
        _f("frequency", "Hz", "frequency of the intent", 0.0, 50.0),
        _f("offset", "m", "centre of the intent", -1.0, 1.0),
    ),
    "wall": (
        _f("position", "m", "wall position x_w; it blocks motion towards +x beyond it", -1.0, 2.0),
        _f("stiffness", "N/m", "wall stiffness k_w: Fe = -max(0, k_w (x - x_w) + b_w x') while x > x_w",
           0.0, 1e8, low_open=True),
        _f("damping", "N s/m", "wall damping b_w", 0.0, 1e5),
    ),
    "load_release": (
        _f("force", "N", "constant external force on the load from `time` on (a load released onto the "
           "person; negative pushes towards -x)", -1e4, 1e4),
        _f("time", "s", "release time", 0.0),
    ),
    "initial": (
        _f("position", "m", "initial position (default: the intent at t = 0)", -1.0, 2.0),
        _f("velocity", "m/s", "initial velocity (default 0)", -10.0, 10.0),
        _f("pressure_2", "Pa", "initial chamber 2 pressure; chamber 1 balances the forces (default 3e5)",
           1e3, 1e7),
        _f("temperature", "K", "initial gas temperature of both chambers (default: ambient.To)", 100.0, 1000.0,
           low_open=True),
    ),
    "controller": (  # every key optional; keys are the controller_step parameter names of the model
        _f("rho", "1", "power amplification ratio", 0.0, 100.0),
        _f("Mv", "kg", "virtual inertia", 0.0, 1e3, low_open=True),
        _f("KE", "N s/m", "shape-velocity gain", 0.0, 1e5),
        _f("KP", "N/m", "shape-position gain", 0.0, 1e7),
        _f("lam", "1/s", "force-error energy decay rate lambda", 0.0, 1e6),
        _f("E_min", "J", "flywheel lower bound", 0.0, 1e4),
        _f("E_max", "J", "flywheel upper bound", 0.0, 1e4, low_open=True),
        _f("E_f0", "J", "initial flywheel energy", 0.0, 1e4),
        _f("f_cutoff", "Hz", "force filter cut-off", 0.0, 1e4, low_open=True),
        _f("v_tau", "s", "velocity filter time constant", 0.0, 1.0, low_open=True),
        _f("tau_v", "s", "valve lag of the controller's valve model", 0.0, 1.0, low_open=True),
        _f("tau_aw", "s", "anti-windup time constant", 0.0, 100.0, low_open=True),
        _f("aw_gap", "m", "anti-windup: largest lead of xv over x while the valve saturates", 0.0, 1.0, low_open=True),
        _f("aw_speed", "m/s", "anti-windup: largest lead of xv' over x' while the valve saturates", 0.0, 100.0,
           low_open=True),
    ),
    "plant": (  # every key optional; defaults are plant_step's parameter defaults (manifest)
        _f("friction_viscous", "N s/m", "viscous friction b", 0.0, 1e4),
        _f("friction_coulomb", "N", "Coulomb friction Fc (smoothed: Fc tanh(x'/v_s))", 0.0, 1e4),
        _f("friction_velocity", "m/s", "Coulomb smoothing velocity v_s", 0.0, 1.0, low_open=True),
        _f("heat_transfer", "W/(m^2 K)", "wall heat-transfer coefficient", 0.0, 1e4),
        _f("stop_stiffness", "N/m", "end-stop stiffness", 0.0, 1e9, low_open=True),
        _f("stop_damping", "N s/m", "end-stop damping", 0.0, 1e6),
        _f("valve_lag", "s", "true valve time constant (0: none)", 0.0, 1.0),
        _f("mass_mismatch", "kg", "added to the model's load.mass (the controller keeps the model's)", -1e3, 1e3),
        _f("supply_pressure_offset", "Pa", "added to the model's supply.Ps", -1e7, 1e7),
        _f("laminar_ratio", "1", "pressure ratio above which the true valve flow is linear", 0.9, 1.0,
           high_open=True),
        _f("pressure_noise", "Pa", "standard deviation of the pressure sensors' noise", 0.0, 1e6),
        _f("pressure_quantum", "Pa", "pressure sensors' resolution (0: none)", 0.0, 1e6),
        _f("force_noise", "N", "standard deviation of the force sensor's noise", 0.0, 1e4),
        _f("force_quantum", "N", "force sensor's resolution (0: none)", 0.0, 1e4),
        _f("position_noise", "m", "standard deviation of the position sensor's noise", 0.0, 1.0),
        _f("position_quantum", "m", "position sensor's resolution (0: none)", 0.0, 1.0),
        _f("velocity_noise", "m/s", "standard deviation of the velocity measurement's noise", 0.0, 10.0),
    ),
}
OPTIONAL_SECTIONS = ("wall", "load_release", "initial", "controller", "plant")
OPTIONAL_KEYS = {"run": ("seed",), "initial": ("position", "velocity", "pressure_2", "temperature"),
                 "controller": tuple(f.key for f in SCHEMA["controller"]),
                 "plant": tuple(f.key for f in SCHEMA["plant"])}
TOP_LEVEL = (Field("model", str, "", "generated model to run (models/<model>.toml, generated/<model>/)"),
             Field("description", str, "", "one line saying what the scenario shows (optional)"))

# scenario [plant] key -> plant_step parameter element
PLANT_PARAMETER = {
    "friction_viscous": "b_visc", "friction_coulomb": "F_coulomb", "friction_velocity": "v_coulomb",
    "heat_transfer": "h_wall", "stop_stiffness": "k_stop", "stop_damping": "b_stop", "valve_lag": "tau_valve",
    "mass_mismatch": "dM", "supply_pressure_offset": "dPs", "laminar_ratio": "r_lam",
}
# the measurement each noise / resolution key acts on
SENSOR_NOISE = {"x": "position_noise", "xdot": "velocity_noise", "P1": "pressure_noise", "P2": "pressure_noise",
                "Fh": "force_noise"}
SENSOR_QUANTUM = {"x": "position_quantum", "P1": "pressure_quantum", "P2": "pressure_quantum",
                  "Fh": "force_quantum"}


@dataclass
class Scenario:
    """A validated scenario. ``data`` holds the checked sections as read (missing optional keys absent)."""

    path: str
    model: str
    description: str
    data: dict[str, dict[str, Any]]
    stroke: float = 0.0
    To: float = 293.15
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
    def intent(self) -> dict[str, Any]:
        return self.data["human"]["intent"]

    @property
    def wall(self) -> dict[str, Any] | None:
        return self.data.get("wall")

    @property
    def load_release(self) -> dict[str, Any] | None:
        return self.data.get("load_release")

    @property
    def controller(self) -> dict[str, float]:
        return self.data.get("controller", {})

    @property
    def plant(self) -> dict[str, float]:
        return self.data.get("plant", {})

    def intent_position(self, t: np.ndarray | float) -> np.ndarray | float:
        i = self.intent
        return i["offset"] + i["amplitude"] * np.sin(2 * math.pi * i["frequency"] * np.asarray(t))

    def initial(self) -> dict[str, float]:
        given = self.data.get("initial", {})
        return {"position": given.get("position", float(self.intent_position(0.0))),
                "velocity": given.get("velocity", 0.0),
                "pressure_2": given.get("pressure_2", 3.0e5),
                "temperature": given.get("temperature", self.To)}

    def plant_parameters(self) -> dict[str, float]:
        """plant_step parameters this scenario sets (by element name); ``dt`` is set by the runtime."""
        out = {PLANT_PARAMETER[k]: v for k, v in self.plant.items() if k in PLANT_PARAMETER}
        out["k_h"] = self.human["stiffness"]
        out["b_h"] = self.human["damping"]
        if self.wall:
            out.update(x_wall=self.wall["position"], k_wall=self.wall["stiffness"], b_wall=self.wall["damping"])
        else:
            out.update(x_wall=1e3, k_wall=0.0, b_wall=0.0)  # no wall: far away and without force
        return out

    def noise(self, meas_names) -> tuple[np.ndarray, np.ndarray]:
        """Per-measurement noise standard deviations and resolutions (0: none)."""
        p = self.plant
        sigma = np.array([p.get(SENSOR_NOISE.get(n, ""), 0.0) for n in meas_names])
        quantum = np.array([p.get(SENSOR_QUANTUM.get(n, ""), 0.0) for n in meas_names])
        return sigma, quantum

    def as_toml(self) -> str:
        """The scenario written back as TOML (for random scenarios and the logs)."""
        lines = [f"model = {json.dumps(self.model)}"]
        if self.description:
            lines.append(f"description = {json.dumps(self.description)}")
        for section, table in self.data.items():
            lines.append(f"\n[{section}]")
            for k, v in table.items():
                if isinstance(v, dict):
                    inner = ", ".join(f"{ik} = {_toml_value(iv)}" for ik, iv in v.items())
                    lines.append(f"{k} = {{ {inner} }}")
                else:
                    lines.append(f"{k} = {_toml_value(v)}")
        return "\n".join(lines) + "\n"


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, int):
        return str(v)
    return repr(float(v))


def _check_table(table: Any, section: str, where: str, optional: tuple[str, ...] = ()) -> dict[str, Any]:
    label = "human.intent" if section == "intent" else section
    return check_table(table, SCHEMA[section], label, where, optional,
                       also_allowed=("intent",) if section == "human" else (), error=ScenarioError)


def _manifest(model: str, generated_dir: Path) -> dict:
    path = Path(generated_dir) / model / "manifest.json"
    try:
        return json.loads(path.read_text())
    except OSError:
        return {}


def scenario_from_dict(raw: dict[str, Any], where: str, models_dir: Path = MODELS_DIR,
                       generated_dir: Path = GENERATED_DIR) -> Scenario:
    """Validate parsed scenario content; raise ScenarioError naming ``where``, the key, value and range."""
    raw = copy.deepcopy(raw)
    top = {}
    for f in TOP_LEVEL:
        if f.key in raw:
            try:
                top[f.key] = f.check(raw.pop(f.key), f"{where}: {f.key}")
            except ModelError as exc:
                raise ScenarioError(str(exc)) from None
        elif f.key == "model":
            raise ScenarioError(f"{where}: model is missing ({f.doc})")
    sections = [s for s in SCHEMA if s != "intent"]
    unknown = sorted(set(raw) - set(sections))
    if unknown:
        raise ScenarioError(f"{where}: unknown section or key [{unknown[0]}]; allowed: model, description, "
                            + ", ".join(f"[{s}]" for s in sections))
    data: dict[str, dict[str, Any]] = {}
    for section in sections:
        if section not in raw:
            if section in OPTIONAL_SECTIONS:
                continue
            raise ScenarioError(f"{where}: missing section [{section}] with keys "
                                + ", ".join(f.key for f in SCHEMA[section]))
        data[section] = _check_table(raw[section], section, where, OPTIONAL_KEYS.get(section, ()))
    if "intent" not in raw["human"]:
        raise ScenarioError(f"{where}: human.intent is missing (an inline table "
                            "{kind = \"sine\", amplitude, frequency, offset})")
    data["human"]["intent"] = _check_table(raw["human"]["intent"], "intent", where)

    # the model: a model file for the rig's numbers, generated C for the functions
    model_name = top["model"]
    model_file = Path(models_dir) / f"{model_name}.toml"
    manifest = _manifest(model_name, generated_dir)
    if not model_file.exists() or not manifest:
        have = sorted(p.parent.name for p in Path(generated_dir).glob("*/manifest.json"))
        raise ScenarioError(f"{where}: model = {model_name!r}: allowed: one of {', '.join(have) or 'none'} "
                            "(a model file in models/ with generated C; run `pneupass generate`)")
    model = load_model(model_file)
    _cross_checks(data, where, model, manifest)
    return Scenario(path=where, model=model_name, description=top.get("description", ""), data=data,
                    stroke=float(model["cylinder"]["stroke"]), To=float(model["ambient"]["To"]))


def _cross_checks(d: dict, where: str, model, manifest: dict) -> None:
    def fail(key, value, rule):
        raise ScenarioError(f"{where}: {key} = {value!r}: {rule}")

    run = d["run"]
    if run["duration"] * run["control_rate"] < 1.0:
        fail("run.duration", run["duration"], f"allowed range [{1.0 / run['control_rate']:g}, 3600] s: at least "
             "one control period")
    h = 1.0 / (run["control_rate"] * run["plant_substeps"])
    if not SUBSTEP_RANGE[0] <= h <= SUBSTEP_RANGE[1]:
        lo = math.ceil(1.0 / (run["control_rate"] * SUBSTEP_RANGE[1]))
        hi = math.floor(1.0 / (run["control_rate"] * SUBSTEP_RANGE[0]))
        fail("run.plant_substeps", run["plant_substeps"],
             f"gives sub-steps of {h * 1e6:.3g} us; allowed [1, 50] us, i.e. [{lo}, {hi}] at "
             f"run.control_rate = {run['control_rate']:g} Hz")
    built = built_in_substeps(manifest)
    if built and run["plant_substeps"] % built:
        fail("run.plant_substeps", run["plant_substeps"],
             f"allowed: a multiple of {built} (the RK4 sub-steps built into {model.name}'s plant_step)")
    stroke = float(model["cylinder"]["stroke"])
    c = d.get("controller", {})
    if "E_min" in c or "E_max" in c:
        defaults = controller_defaults(manifest)
        lo, hi = c.get("E_min", defaults.get("E_min", 0.0)), c.get("E_max", defaults.get("E_max", math.inf))
        if lo >= hi:
            fail("controller.E_min", lo, f"allowed: below controller.E_max = {hi!r}")
    params = controller_defaults(manifest)
    if params:
        for key in c:
            if key not in params:
                fail(f"controller.{key}", c[key], f"not a controller_step parameter of {model.name}; allowed: "
                     + ", ".join(k for k in params if k != "dt"))
    p = d.get("plant", {})
    M = float(model["load"]["mass"])
    if p.get("mass_mismatch", 0.0) <= -M:
        fail("plant.mass_mismatch", p["mass_mismatch"], f"allowed range ({-M:g}, 1000] kg: the load mass "
             f"{M:g} kg plus the mismatch must stay positive")
    Ps, Po = float(model["supply"]["Ps"]), float(model["ambient"]["Po"])
    if Ps + p.get("supply_pressure_offset", 0.0) <= Po:
        fail("plant.supply_pressure_offset", p["supply_pressure_offset"],
             f"allowed range ({Po - Ps:g}, 1e7] Pa: the supply must stay above ambient.Po")
    init = d.get("initial", {})
    if "position" in init and not 0.0 <= init["position"] <= stroke:
        fail("initial.position", init["position"], f"allowed range [0, {stroke:g}] m (the stroke)")
    intent = d["human"]["intent"]
    if not 0.0 <= intent["offset"] <= stroke and "position" not in init:
        fail("human.intent.offset", intent["offset"], f"allowed range [0, {stroke:g}] m (the start position "
             "unless initial.position is given)")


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
    """controller_step's parameter names and defaults from the manifest (``derive.hpa`` if absent)."""
    for f in manifest.get("functions", []):
        if f["name"] == "controller_step":
            port = next(p for p in f["inputs"] if p["name"] == "params")
            if "defaults" in port:
                return dict(zip(port["elements"], port["defaults"]))
            from derive.hpa import DEFAULT_GAINS  # older manifests

            return {k: float(DEFAULT_GAINS[k]) for k in port["elements"]}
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


def load_scenario(name_or_path: str | Path, scenarios_dir: Path = SCENARIOS_DIR, models_dir: Path = MODELS_DIR,
                  generated_dir: Path = GENERATED_DIR) -> Scenario:
    """Read and validate a scenario file (a path, or a name in scenarios/)."""
    path = resolve_path(name_or_path, scenarios_dir)
    try:
        raw = read_toml(path)
    except ModelError as exc:
        raise ScenarioError(str(exc)) from None
    return scenario_from_dict(raw, str(path), models_dir, generated_dir)


def schema_markdown() -> str:
    """The scenario keys as a Markdown table (docs/scenarios.md is checked against it)."""
    rows = ["| key | unit | allowed | meaning |", "|---|---|---|---|"]
    for f in TOP_LEVEL:
        rows.append(f"| `{f.key}` | - | {f.describe_range() if f.choices else 'string'} | {f.doc} |")
    for section, fields in SCHEMA.items():
        label = "human.intent" if section == "intent" else section
        optional = OPTIONAL_KEYS.get(section, ())
        for f in fields:
            opt = " (optional)" if (f.key in optional or section in OPTIONAL_SECTIONS) else ""
            rows.append(f"| `{label}.{f.key}` | {f.unit or '-'} | {f.describe_range()} | {f.doc}{opt} |")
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
    100-500 Pa, force 0.05-0.4 N, velocity 0-2 mm/s, position resolution 0, 5 or 10 um.

    - ``free``: a person 150-500 N/m, 10-30 N s/m following a 2-3 cm, 0.3-1 Hz sine; no wall.
    - ``wall``: the same person and a wall 1e4-2e5 N/m (0-300 N s/m) that the intent pushes 5-15 mm into.
    - ``resist``: a damper-like person (40-150 N s/m, and only 20-100 N/m towards a 2-3 cm,
      0.3-1 Hz sine) resisting the motion of a machine that starts at 0.1-0.4 m/s: the person's
      port takes the kinetic energy out, and keeps damping what the spring puts in.
    - ``release``: a person (150-500 N/m, 10-30 N s/m) holding still; at 1-3 s a load (either
      direction) is released onto them, sized so that the amplified person holds it at a static
      deflection of 5-30 mm, ``F = (1 + rho) k_h d`` with the final ``rho`` (after ``overrides``):
      the load's energy flows into the person.

    ``overrides`` replace whole sections or keys: ``controller={...}`` merges into [controller],
    likewise ``plant``, ``run``, ``human``; ``wall=None`` removes the wall.
    """
    if kind not in RANDOM_KINDS:
        raise ValueError(f"unknown random scenario kind {kind!r}; kinds are: {', '.join(RANDOM_KINDS)}")
    u = rng.uniform
    stroke_mid = 0.05
    if plant_substeps is None:  # the built-in count: one plant_step call per control period
        plant_substeps = built_in_substeps(_manifest(model, GENERATED_DIR)) or 20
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
    sine = {"kind": "sine", "amplitude": u(0.02, 0.03), "frequency": u(0.3, 1.0), "offset": stroke_mid}
    if kind == "free":
        data["human"] = dict(person, intent=sine)
    elif kind == "wall":
        data["human"] = dict(person, intent=sine)
        data["wall"] = {"position": stroke_mid + sine["amplitude"] - u(0.005, 0.015),
                        "stiffness": float(np.exp(u(np.log(1e4), np.log(2e5)))), "damping": u(0.0, 300.0)}
    elif kind == "resist":
        data["human"] = {"stiffness": u(20.0, 100.0), "damping": u(40.0, 150.0), "intent": sine}
        data["initial"] = {"position": stroke_mid, "velocity": float(rng.choice([-1.0, 1.0])) * u(0.1, 0.4)}
    else:  # release
        data["human"] = dict(person, intent={"kind": "sine", "amplitude": 0.0, "frequency": 0.0,
                                             "offset": stroke_mid})
        deflection = float(rng.choice([-1.0, 1.0])) * u(0.005, 0.03)
        data["load_release"] = {"force": 0.0, "time": u(1.0, 3.0)}  # force set below, after the overrides
    for key, value in overrides.items():
        if value is None:
            data.pop(key, None)
        elif isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    if kind == "release" and data.get("load_release", {}).get("force") == 0.0:
        default_rho = controller_defaults(_manifest(model, GENERATED_DIR)).get("rho", 3.0)
        rho = data.get("controller", {}).get("rho", default_rho)
        data["load_release"]["force"] = (1.0 + rho) * data["human"]["stiffness"] * deflection
    data = _plain(data)
    scenario = scenario_from_dict(data, f"random_scenario({model!r}, {kind!r})")
    scenario.extra = {"kind": kind}
    return scenario


def _plain(value):
    """numpy scalars -> Python numbers (the validator wants int/float/str)."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value
