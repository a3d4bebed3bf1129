"""The runtime loop (runtime/simulate.py): zero-order hold, sub-steps, sensors, logs, files, figures, metrics."""
import copy
import io
import json
import math
import subprocess

import numpy as np
import pytest

from conftest import ROOT
from derive.modelfile import load_model
from runtime import load
from runtime import simulate as sim
from runtime.scenarios import load_scenario, scenario_from_dict

PNEUPASS = str(ROOT / ".venv" / "bin" / "pneupass")
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))


def _scenario(model="hpa_iso", duration=0.3, **sections):
    data = {
        "model": model,
        "run": {"duration": duration, "control_rate": 1000.0, "plant_substeps": 20, "seed": 3},
        "human": {"stiffness": 300.0, "damping": 20.0,
                  "intent": {"kind": "sine", "amplitude": 0.02, "frequency": 2.0, "offset": 0.05}},
        "plant": {"pressure_noise": 300.0, "force_noise": 0.2, "position_quantum": 1e-5, "velocity_noise": 1e-3},
    }
    for k, v in sections.items():
        data[k] = {**data.get(k, {}), **v} if isinstance(v, dict) else v
    return scenario_from_dict(data, "test scenario")


class OpenLoop(sim.PythonController):
    """Test fixture, not a controller: a fixed valve command u(k), recording what it was shown."""

    def __init__(self, u_max, steps):
        self.seen = []
        self.k = 0
        self.u = u_max * 0.3 * np.sin(np.arange(steps) * 2 * math.pi / 150.0)
        super().__init__(self._command, diag_names=("k",))

    def _command(self, meas):
        self.seen.append(np.array(meas))
        u = self.u[self.k]
        self.k += 1
        return u, (), (self.k - 1,)


def _manual_run(scenario, u_seq, calls=1):
    """The same experiment by hand: plant_init, then plant_step with the held command and intent."""
    m = load(scenario.model)
    ports = {p.name: p for p in m.plant_step.input_ports}
    names = ports["params"].elements
    values = dict(zip(names, ports["params"].defaults))
    values.update(scenario.plant_parameters())
    values["dt"] = 1.0 / (scenario.control_rate * calls)
    params = np.array([values[n] for n in names])
    t = np.arange(len(u_seq)) / scenario.control_rate
    x_h = scenario.intent_position(t)
    state = m.plant_init(**scenario.initial(), env=[x_h[0], 0.0], params=params)["state"]
    states = [state]
    for k, u in enumerate(u_seq):
        for _ in range(calls):
            state = m.plant_step(state=state, u_cmd=u, env=[x_h[k], 0.0], params=params)["next_state"]
        states.append(state)
    return np.array(states)


def test_loop_holds_the_command_and_feeds_the_plant_state_back(model_name):
    sc = _scenario(model_name)
    u_max = load_model(ROOT / "models" / f"{model_name}.toml")["valve"]["u_max"]
    fixture = OpenLoop(u_max, 300)
    result = sim.simulate(sc, controller=fixture)
    log = result.log
    assert len(log) == 300 and np.all(log["diag_k"] == np.arange(300))
    manual = _manual_run(sc, fixture.u)
    elements = [p.elements for p in load(model_name).plant_step.input_ports if p.name == "state"][0]
    for i, name in enumerate(elements):
        assert np.array_equal(log[name], manual[:300, i]), name  # bit for bit: same calls, same order
    assert np.array_equal(log["u"], fixture.u)
    # the fixture saw exactly the logged measurements: truth + pre-drawn noise, position quantised
    seen = np.array(fixture.seen)
    logged = np.column_stack([log[f"meas_{n}"] for n in ("x", "xdot", "P1", "P2", "Fh")])
    assert np.array_equal(seen, logged)
    assert np.allclose(np.round(log["meas_x"] / 1e-5) * 1e-5, log["meas_x"], rtol=0, atol=1e-15)
    assert 100 < np.std(log["meas_P1"] - log["P1"]) < 600
    assert np.max(np.abs(log["meas_x"] - log["x"])) <= 0.5e-5 + 1e-12
    assert np.ptp(log["x"]) > 1e-3 and result.metrics["nan_count"] == 0


def test_fast_c_loop_equals_the_plain_python_loop(model_name):
    """The hot path (bound buffers, raw calls, row copies) against the generated controller called
    through its ordinary Python interface in the generic loop: identical logs."""
    # a wall 5 mm inside the reach and ahead of the start; the vertical load hangs 8 cm below the
    # intent of a 300 N/m person, so its intent is raised by that much
    lifted = {"human": {"intent": {"kind": "sine", "amplitude": 0.02, "frequency": 2.0, "offset": 0.13}},
              "initial": {"position": 0.05}} if model_name == "hpa_vertical" else {}
    reach = np.max(sim.simulate(_scenario(model_name, duration=0.5, **lifted)).log["x"])
    sc = _scenario(model_name, duration=0.5, wall={"position": reach - 0.005, "stiffness": 1e5, "damping": 50.0},
                   **lifted)
    fast = sim.simulate(sc)
    m = load(model_name)
    c = sim.CController(m, sc.controller)
    state = {}

    def step(meas):
        out = c.step_fn(state=state["s"], meas=meas, params=c.params)
        state["s"] = out["next_state"]
        return out["u"], out["next_state"], out["diag"], out["command"]

    def init(meas):
        state["s"] = c.init(meas)
        return state["s"]

    slow = sim.PythonController(step, init, c.state_names, c.diag_names, c.gains, extra_names=("command",))
    reference = sim.simulate(sc, controller=slow)
    assert fast.log.dtype == reference.log.dtype
    for name in fast.log.dtype.names:
        assert np.array_equal(fast.log[name], reference.log[name], equal_nan=True), name
    assert fast.metrics["max_wall_penetration"] > 0  # it did touch the wall


def test_plant_substeps_as_a_multiple_calls_plant_step_several_times():
    sc = _scenario("hpa_iso", duration=0.2)
    data = copy.deepcopy(sc.data)
    data["run"]["plant_substeps"] = 40
    sc2 = scenario_from_dict({"model": "hpa_iso", **data}, "twice")
    fixture_u = OpenLoop(5e-6, 200).u
    r1 = sim.simulate(sc, controller=OpenLoop(5e-6, 200))
    r2 = sim.simulate(sc2, controller=OpenLoop(5e-6, 200))
    assert r1.extra["calls_per_step"] == 1 and r2.extra["calls_per_step"] == 2
    manual = _manual_run(sc2, fixture_u, calls=2)
    assert np.array_equal(r2.log["x"], manual[:200, 0])
    # 50 us vs 25 us sub-steps: the same trajectory to RK4's error
    assert np.max(np.abs(r1.log["x"] - r2.log["x"])) < 1e-7
    assert np.max(np.abs(r1.log["P1"] - r2.log["P1"])) < 1.0


def test_env_holds_the_intent_and_releases_the_load_on_time():
    sc = _scenario("hpa_iso", duration=0.2, load_release={"force": -25.0, "time": 0.1})
    r = sim.simulate(sc, controller=OpenLoop(5e-6, 200))
    assert np.array_equal(r.log["x_h"], sc.intent_position(r.log["t"]))
    assert np.all(r.log["F_ext"][r.log["t"] < 0.1 - 1e-9] == 0.0)
    assert np.all(r.log["F_ext"][r.log["t"] >= 0.1 - 1e-9] == -25.0)
    assert np.all(r.log["Fe"][r.log["t"] >= 0.101] == -25.0)  # no wall: the environment is the load


def test_csv_and_npz_round_trip(tmp_path):
    r = sim.simulate(_scenario("hpa_adb", duration=0.2))
    csv = sim.save_csv(r.log, tmp_path / "log.csv")
    npz = sim.save_npz(r, tmp_path / "log.npz")
    for path in (csv, npz):
        back = sim.load_log(path)
        assert back.dtype.names == r.log.dtype.names
        for name in r.log.dtype.names:
            assert np.array_equal(back[name], r.log[name], equal_nan=True), (path.suffix, name)
    with np.load(npz) as z:
        assert json.loads(str(z["metrics"])) == json.loads(json.dumps(r.metrics))
        assert 'model = "hpa_adb"' in str(z["scenario"])
    header = csv.read_text().splitlines()[0].split(",")
    for column in ("t", "x", "xdot", "P1", "P2", "T1", "T2", "Fh", "Fe", "Fa", "meas_x", "u", "diag_E_f",
                   "diag_W_act", "W_h", "D_fric", "certificate"):
        assert column in header


def test_figures_are_written(tmp_path):
    r = sim.simulate(_scenario("hpa_iso", duration=0.5, wall={"position": 0.062, "stiffness": 2e5, "damping": 0.0}))
    path = sim.plot(r, tmp_path / "fig.png")
    assert path.exists() and path.stat().st_size > 40_000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_shipped_scenarios_give_finite_metrics_with_every_key(path):
    r = sim.simulate(load_scenario(path))
    m = r.metrics
    if "leg" in r.scenario.system:  # joint ports: the leg's own figures (tests/test_leg.py judges them)
        for key in ("rms_joint_errors", "rms_joint_error", "passivity_certificate_min", "energy_accounting_error",
                    "tank_energy_min", "nan_count"):
            values = m[key].values() if isinstance(m[key], dict) else [m[key]]
            assert all(v is not None and math.isfinite(v) for v in values), (key, m[key])
        assert m["rms_joint_error"] == max(m["rms_joint_errors"].values())
        assert m["nan_count"] == 0 and m["steps"] == round(r.scenario.duration * r.scenario.control_rate)
        assert m["passivity_margin_min"] > 0 and m["tank_energy_min"] > 0
        assert ("stance_travel_ratio" in m) == (m["contact_steps"] >= 10)
        return
    for key in sim.METRIC_KEYS:
        assert key in m, key
        values = m[key].values() if isinstance(m[key], dict) else [m[key]]
        assert all(v is not None and math.isfinite(v) for v in values), (key, m[key])
    for key in ("rms_position_error", "rms_velocity_error", "rms_force_error"):  # the worst is a component's
        assert m[key] == max(m[key + "s"].values()) and m[key + "s"]
    walled = bool(r.scenario.walls)  # hpa_*_wall, tele_*_contact
    if walled:
        assert m["max_wall_penetration"] == max(m["max_wall_penetrations"].values())
    assert m["nan_count"] == 0 and m["steps"] == 8000
    assert m["passivity_margin_min"] > 0 and m["tank_energy_min"] > 0
    assert (m["max_wall_penetration"] > 0) == walled


def test_energy_bookkeeping_closes_on_the_closed_loop(model_name):
    """D_acc stays at the level of sensor noise and the plant's heat loss (mJ), and it needs the
    tank's pending virtual exchange: without it the error is one step's ``beta Fa dxv``."""
    sc = _scenario(model_name, duration=2.0, wall={"position": 0.062, "stiffness": 1e5, "damping": 50.0},
                   plant={"pressure_noise": 0.0, "force_noise": 0.0, "position_quantum": 0.0, "velocity_noise": 0.0,
                          "heat_transfer": 0.0})
    r = sim.simulate(sc)
    log = r.log
    assert r.metrics["energy_accounting_error"] < 2e-3, r.metrics["energy_accounting_error"]
    without_pending = log["accounting_error"] - log["state_virtual_pending"]
    assert np.max(np.abs(without_pending)) > 3 * r.metrics["energy_accounting_error"]
    assert r.metrics["passivity_certificate_min"] == pytest.approx(np.min(log["tank"] - log["accounting_error"]))
    # the certificate does not depend on the tank's bookkeeping: margin - S - dissipated - discarded
    g = log["passivity_margin"] - log["storage"] - log["D_fric"] - np.cumsum(log["diag_discarded"])
    assert np.allclose(g, log["certificate"], atol=1e-12)


def test_progress_goes_to_stderr_for_long_runs(monkeypatch):
    monkeypatch.setattr(sim, "PROGRESS_EVERY", 0.0)
    monkeypatch.setattr(sim, "CHUNK", 100)
    stream = io.StringIO()
    sim.simulate(_scenario("hpa_iso", duration=0.3), progress=True, stream=stream)
    lines = stream.getvalue().splitlines()
    assert len(lines) >= 3 and "33%" in lines[0] and "done" in lines[-1]
    quiet = io.StringIO()
    sim.simulate(_scenario("hpa_iso", duration=0.3), stream=quiet)  # short: no progress by default
    assert quiet.getvalue() == ""


def test_cli_simulate_prints_one_json_object_and_writes_files(tmp_path):
    plot, csv = tmp_path / "wall.png", tmp_path / "wall.csv"
    proc = subprocess.run([PNEUPASS, "simulate", "hpa_iso_wall", "--plot", str(plot), "--csv", str(csv)],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1
    metrics = json.loads(lines[0])
    assert set(sim.METRIC_KEYS) <= set(metrics)
    assert plot.stat().st_size > 40_000 and csv.stat().st_size > 100_000
    bad = tmp_path / "bad.toml"
    bad.write_text((ROOT / "scenarios" / "hpa_iso_wall.toml").read_text().replace("stiffness = 2.0e5",
                                                                                   "stiffness = -1.0"))
    proc = subprocess.run([PNEUPASS, "simulate", str(bad)], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2 and proc.stdout == ""
    assert f"{bad}: environment.load.wall.stiffness = -1.0: allowed range (0, 1e+08] N/m" in proc.stderr
    proc = subprocess.run([PNEUPASS, "simulate", "hpa_iso_wall", "--set", "environment.load.wall.stiffness=-1"],
                          capture_output=True, text=True, cwd=ROOT)  # --set: the same check and message
    assert proc.returncode == 2 and proc.stdout == ""
    assert "hpa_iso_wall.toml: environment.load.wall.stiffness = -1.0: allowed range (0, 1e+08] N/m" in proc.stderr
    proc = subprocess.run([PNEUPASS, "simulate", "hpa_iso_free", "--set", "human.stiffness=800", "--set", "run.seed=3",
                           "--set", "run.duration=0.5"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["steps"] == 500
