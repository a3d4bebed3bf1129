"""Scenario files (runtime/scenarios.py): validation like model files, docs, randomised scenarios."""
import copy

import numpy as np
import pytest

from conftest import ROOT
from runtime.scenarios import (RANDOM_KINDS, ScenarioError, load_scenario, random_scenario, scenario_from_dict,
                               schema_markdown)

SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))

BASE = {
    "model": "hpa_iso",
    "run": {"duration": 1.0, "control_rate": 1000.0, "plant_substeps": 20},
    "human": {"stiffness": 300.0, "damping": 20.0,
              "intent": {"kind": "sine", "amplitude": 0.02, "frequency": 0.5, "offset": 0.05}},
}


def _with(path, value):
    """BASE with ``path`` ('section.key' or 'section.key.inner') set; value None deletes it."""
    data = copy.deepcopy(BASE)
    *parents, last = path.split(".")
    table = data
    for p in parents:
        table = table.setdefault(p, {})
    if value is None:
        del table[last]
    else:
        table[last] = value
    return data


def test_every_model_has_a_free_and_a_wall_scenario():
    names = {p.stem for p in SCENARIOS}
    for model in ("hpa_iso", "hpa_adb"):
        assert {f"{model}_free", f"{model}_wall"} <= names


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_validate(path):
    sc = load_scenario(path)
    assert (ROOT / "generated" / sc.model / "manifest.json").exists() and sc.description
    assert load_scenario(path.stem).data == sc.data  # a name in scenarios/ works too
    if "wall" in path.stem:
        assert sc.wall and sc.wall["position"] < sc.intent["offset"] + sc.intent["amplitude"]
    else:
        assert sc.wall is None


def test_docs_table_is_the_schema():
    assert schema_markdown() in (ROOT / "docs" / "scenarios.md").read_text()


@pytest.mark.parametrize("path, value, expected", [
    ("run.duration", -1.0, ["run.duration = -1.0", "(0, 3600] s"]),
    ("run.control_rate", "fast", ["run.control_rate", "expected a number", "[500, 5000] Hz"]),
    ("run.plant_substeps", 20.0, ["run.plant_substeps", "expected an integer"]),
    ("run.plant_substeps", 30, ["run.plant_substeps = 30", "multiple of 20"]),
    ("run.plant_substeps", 10, ["run.plant_substeps = 10", "100 us", "[20, 1000]"]),
    ("run.duration", None, ["run.duration is missing", "(0, 3600] s"]),
    ("run.duration", 1e-4, ["run.duration = 0.0001", "[0.001, 3600] s", "one control period"]),
    ("run.speed", 3.0, ["unknown key run.speed", "control_rate, duration, plant_substeps, seed"]),
    ("human.stiffness", -5.0, ["human.stiffness = -5.0", "[0, 2000] N/m"]),
    ("human.intent.kind", "square", ["human.intent.kind = 'square'", "one of 'sine'"]),
    ("human.intent.amplitude", None, ["human.intent.amplitude is missing"]),
    ("human.intent", None, ["human.intent is missing"]),
    ("environment.load.wall.position", 0.06, ["environment.load.wall.stiffness is missing"]),
    ("environment.carriage.wall.position", 0.06, ["environment.carriage", "allowed ports: load"]),
    ("environment.load.spring", {"stiffness": 1.0}, ["unknown key environment.load.spring", "wall, release"]),
    ("human.port", "elsewhere", ["human.port = 'elsewhere'", "one of 'load'"]),
    ("controller.KP", -1.0, ["controller.KP = -1.0", "[0, 30000] N/m"]),
    ("controller.gain", 1.0, ["unknown key controller.gain", "KP"]),
    ("controller.E_min", 3.0, ["controller.E_min = 3.0", "below controller.E_max = 2.0"]),
    ("plant.valve_lag", 2.0, ["plant.valve_lag = 2.0", "[0, 0.006] s"]),
    ("plant.mass_mismatch", -3.4, ["plant.mass_mismatch = -3.4", "[-1.7, 3.4] kg"]),
    ("plant.supply_pressure_offset", -5e5, ["plant.supply_pressure_offset = -500000.0", "[-60000, 60000] Pa"]),
    ("plant.friction", 1.0, ["unknown key plant.friction", "friction_coulomb"]),
    ("initial.position", 0.2, ["initial.position = 0.2", "[0, 0.1] m"]),
    ("sensors", {"noise": 1.0}, ["unknown section or key [sensors]", "[plant]"]),
    ("model", "hpa_nope", ["model = 'hpa_nope'", "hpa_adb, ", "hpa_iso, "]),
])
def test_a_bad_scenario_names_file_key_value_and_range(tmp_path, path, value, expected):
    data = _with(path, value)
    if path == "environment.load.wall.position":
        data["environment"]["load"]["wall"] = {"position": 0.06, "damping": 10.0}
    f = tmp_path / "bad.toml"
    f.write_text(_toml(data))
    with pytest.raises(ScenarioError) as err:
        load_scenario(f)
    message = str(err.value)
    assert str(f) in message
    for part in expected:
        assert part in message, (part, message)


def test_invalid_toml_and_missing_file_are_scenario_errors(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text("model = \n")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(f)
    with pytest.raises(ScenarioError, match="no such scenario file.*hpa_iso_wall"):
        load_scenario("hpa_nowhere")


def _toml(data):
    lines = []
    for k, v in data.items():
        if not isinstance(v, dict):
            lines.append(f"{k} = {_value(v)}")
    for k, v in data.items():
        if isinstance(v, dict):
            lines.append(f"[{k}]")
            for kk, vv in v.items():
                if isinstance(vv, dict) and k == "environment":
                    for part, table in vv.items():
                        lines.append(f"[environment.{kk}.{part}]")
                        lines.extend(f"{a} = {_value(b)}" for a, b in table.items())
                elif isinstance(vv, dict):
                    lines.append(f"{kk} = {{ " + ", ".join(f"{a} = {_value(b)}" for a, b in vv.items()) + " }")
                else:
                    lines.append(f"{kk} = {_value(vv)}")
    return "\n".join(lines) + "\n"


def _value(v):
    if isinstance(v, str):
        return f'"{v}"'
    return repr(v)


@pytest.mark.parametrize("kind", RANDOM_KINDS)
def test_random_scenarios_sample_the_stated_ranges(kind):
    rng = np.random.default_rng(11)
    for _ in range(60):
        sc = random_scenario(rng, "hpa_iso", kind)
        h, p, c = sc.human, sc.plant, sc.controller
        assert 2.0 <= c["rho"] <= 5.0
        assert 2.0 <= p["friction_coulomb"] <= 6.0 and 0.002 <= p["valve_lag"] <= 0.005
        assert 100.0 <= p["pressure_noise"] <= 500.0 and 0.05 <= p["force_noise"] <= 0.4
        assert p["position_quantum"] in (0.0, 5e-6, 1e-5)
        assert -0.3 <= p["mass_mismatch"] <= 0.5 and abs(p["supply_pressure_offset"]) <= 2e4
        if kind in ("free", "wall", "release"):
            assert 150.0 <= h["stiffness"] <= 500.0 and 10.0 <= h["damping"] <= 30.0
        if kind in ("free", "wall"):
            assert 0.02 <= sc.intent["amplitude"] <= 0.03 and 0.3 <= sc.intent["frequency"] <= 1.0
        if kind == "wall":
            w = sc.wall
            assert 1e4 <= w["stiffness"] <= 2e5
            reach = sc.intent["offset"] + sc.intent["amplitude"]
            assert 0.005 <= reach - w["position"] <= 0.015  # the intent pushes into the wall
        else:
            assert sc.wall is None
        if kind == "resist":  # a damper-like person against a moving machine: its port takes energy out
            assert 40.0 <= h["damping"] <= 150.0 and 20.0 <= h["stiffness"] <= 100.0
            assert 0.1 <= abs(sc.initial()["xdot"]) <= 0.4 and sc.release is None
        if kind == "release":  # a load the amplified person holds 5-30 mm from where they stand
            deflection = sc.release["force"] / ((1 + c["rho"]) * h["stiffness"])
            assert 0.005 <= abs(deflection) <= 0.03 and 1.0 <= sc.release["time"] <= 3.0
            assert sc.intent["amplitude"] == 0.0


def test_random_scenarios_are_reproducible_overridable_and_round_trip(tmp_path):
    a = random_scenario(np.random.default_rng(5), "hpa_adb", "wall", duration=2.0)
    b = random_scenario(np.random.default_rng(5), "hpa_adb", "wall", duration=2.0)
    assert a.data == b.data and a.run["duration"] == 2.0
    c = random_scenario(np.random.default_rng(5), "hpa_adb", "wall", controller={"KP": 100.0}, wall=None)
    assert c.controller["KP"] == 100.0 and c.controller["rho"] == a.controller["rho"] and c.wall is None
    # the released load is sized with the rho the run will use
    r2 = random_scenario(np.random.default_rng(8), "hpa_iso", "release", controller={"rho": 2.0})
    r5 = random_scenario(np.random.default_rng(8), "hpa_iso", "release", controller={"rho": 5.0})
    assert r5.release["force"] == pytest.approx(2.0 * r2.release["force"])
    f = tmp_path / "random.toml"
    f.write_text(a.as_toml())
    assert load_scenario(f).data == a.data
    with pytest.raises(ValueError, match="free, wall, resist, release"):
        random_scenario(np.random.default_rng(0), "hpa_iso", "unstable")
    with pytest.raises(ScenarioError, match="controller.Mv = -1.0"):
        random_scenario(np.random.default_rng(0), "hpa_iso", "free", controller={"Mv": -1.0})


def test_scenario_defaults_and_plant_parameters():
    sc = scenario_from_dict(_with("environment", {"load": {"wall": {"position": 0.06, "stiffness": 1e5,
                                                                     "damping": 50.0}}}), "here")
    init = sc.initial()  # plant_init's inputs
    assert init == {"x": pytest.approx(0.05), "xdot": 0.0, "P2": 3e5, "T": 293.15}
    p = sc.plant_parameters()
    assert p == {"k_h": 300.0, "b_h": 20.0, "x_wall": 0.06, "k_wall": 1e5, "b_wall": 50.0}
    free = scenario_from_dict(BASE, "here").plant_parameters()
    assert free == {"k_h": 300.0, "b_h": 20.0}  # no wall: plant_step's default k_wall = 0 applies
    sigma, q = scenario_from_dict(_with("plant", {"pressure_noise": 300.0, "position_quantum": 1e-5}),
                                  "here").noise(("x", "xdot", "P1", "P2", "Fh"), ("m", "m/s", "Pa", "Pa", "N"))
    assert list(sigma) == [0.0, 0.0, 300.0, 300.0, 0.0] and list(q) == [1e-5, 0.0, 0.0, 0.0, 0.0]


def test_overrides_set_any_key_with_the_files_checks(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(_toml(BASE))
    sc = load_scenario(f, overrides=["human.stiffness=800", "run.seed=3", "controller.KP=5e3",
                                     "environment.load.wall={ position = 0.06, stiffness = 1e5, damping = 0.0 }"])
    assert sc.human["stiffness"] == 800.0 and sc.seed == 3 and sc.controller["KP"] == 5e3
    assert sc.wall == {"position": 0.06, "stiffness": 1e5, "damping": 0.0}
    for item, words in (("human.stiffness=-1", ["human.stiffness = -1.0", "[0, 2000] N/m"]),
                        ("human.stifness=800", ["unknown key human.stifness", "stiffness"]),
                        ("controller.KP=fast", ["controller.KP", "expected a number", "'fast'"]),
                        ("run.seed", ["--set 'run.seed'", "KEY=VALUE"])):
        with pytest.raises(ScenarioError) as err:
            load_scenario(f, overrides=[item])
        assert str(f) in str(err.value) and "\n" not in str(err.value)
        for w in words:
            assert w in str(err.value), (w, str(err.value))


def test_a_01_scenario_is_converted_with_a_note(tmp_path, capsys):
    import io

    old = dict(BASE, wall={"position": 0.06, "stiffness": 1e5, "damping": 5.0},
               load_release={"force": 10.0, "time": 1.0})
    f = tmp_path / "old.toml"
    f.write_text(_toml(old))
    note = io.StringIO()
    sc = load_scenario(f, note=note)
    assert sc.wall == old["wall"] and sc.release == old["load_release"]
    assert "0.1 form" in note.getvalue() and "[environment.load]" in note.getvalue()
    assert note.getvalue().count("\n") == 1
