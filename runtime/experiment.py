"""The operation-time experiment of THEORY §9: how long one charge of a reservoir lasts.

``pneupass experiment operation-time MODEL_5_3 MODEL_3_2 [--task press|lift|reverse ...]`` runs the
same amplification task with the 5/3 valve model and with the valve-pair model, each from its own
copy of the same reservoir (1 L charged to 8 bar by default; ``--volume``, ``--charge``), on the
truth plant with sensor noise and a 3 ms valve lag, until the task fails [S abstract: "70%
improvement in operation time"]:

- the task runs in cycles of ``1/frequency`` (1 Hz, 2.5 cm, 3.4 kg, ``rho = 3``);
- per cycle ``c`` the RMS of ``x - xv`` and of ``Fa - Fad``; the *reference* is their RMS over
  cycles 2-4; the task **fails** in the first cycle ``c >= 5`` where either is above 3x its
  reference; the **operation time** is the end of the last good cycle, ``(c - 1)/frequency``;
- per cycle the air taken from the reservoir (``m_r`` at its start minus at its end) and the
  exergy (``X_r``, THEORY §9); reported as the mean over the good cycles;
- the passivity certificate ``g`` (runtime/simulate.py) over the whole run, and for a valve pair
  the low-chamber switches per cycle.

Tasks (all on the model's horizontal rig; person 300 N/m, 20 N s/m unless said):

- ``press``: pressing one way on a wall: the intent 50 mm +- 25 mm, its upper 10 mm behind a wall
  (2e5 N/m, 100 N s/m at 65 mm): free motion, then pressing towards +x, once per cycle;
- ``lift``: lifting: the load's weight ``M g`` acts as a constant force towards -x (the scenario's
  ``release`` at t = 0; the controller's design model does not know it, as on a rig mounted
  vertically after the controller was generated for a horizontal one) and the person moves it
  through 25 mm around 50 mm (the intent ``M g/((1 + rho) k_h)`` above, ``k_h = 600`` N/m so that the
  intent stays on the stroke), holding ``1/(1 + rho)`` of the weight;
- ``reverse``: a viscous load (150 N s/m) moved back and forth through 25 mm around 50 mm by a
  800 N/m person: the force reverses twice per cycle.

The loop is runtime/simulate.py's (the generated controller and plant through
runtime/closed_loop.c), run in chunks so that memory does not grow with the run's length; every
chunk's noise is drawn from one generator seeded by the task.
"""
from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .library import load
from .scenarios import scenario_from_dict
from .simulate import CController, _plant_setup, _quantise

TASKS = ("press", "lift", "reverse")
FREQUENCY = 1.0  # Hz
AMPLITUDE = 0.025  # m
RHO = 3.0
# the lifting person: holding 1/(1 + rho) of a 3.4 kg load's weight, a 300 N/m hand sits 28 mm above
# the load, so the intent's top (78 + 25 mm) leaves a 100 mm stroke, which scenarios reject
LIFT_STIFFNESS = 600.0  # N/m
GRAVITY = 9.80665
FAIL_FACTOR = 3.0
REFERENCE_CYCLES = (2, 4)  # 1-based, inclusive
CHUNK_CYCLES = 5
PLANT = {"friction_coulomb": 4.0, "friction_viscous": 2.0, "valve_lag": 0.003, "heat_transfer": 20.0,
         "pressure_noise": 300.0, "force_noise": 0.2, "position_quantum": 1.0e-5}


class ExperimentError(ValueError):
    pass


def task_scenario(model: str, task: str, max_time: float, volume: float | None, charge: float | None,
                  seed: int = 1):
    """The scenario of one task on one model (validated like a scenario file)."""
    from .scenarios import read_manifest

    system = read_manifest(model)["system"]
    if "reservoir" not in system:
        raise ExperimentError(f"model {model!r} has no supply reservoir (supply.kind = 'reservoir' in "
                              f"models/{model}.toml); the experiment compares operation times on one")
    port = system["human_port"]
    plant = dict(PLANT)
    if volume is not None:
        plant["reservoir_volume"] = volume
    if charge is not None:
        plant["reservoir_pressure"] = charge
    raw: dict[str, Any] = {
        "model": model, "description": f"operation-time experiment, task {task}",
        "run": {"duration": max_time, "control_rate": 1000.0, "plant_substeps": 20, "seed": seed},
        "human": {"stiffness": 300.0, "damping": 20.0,
                  "intent": {"kind": "sine", "amplitude": AMPLITUDE, "frequency": FREQUENCY, "offset": 0.05}},
        "controller": {"rho": RHO}, "plant": plant,
    }
    if task == "press":
        raw["environment"] = {port: {"wall": {"position": 0.065, "stiffness": 2.0e5, "damping": 100.0}}}
    elif task == "lift":
        mass = system["components"]["loads"][port]["mass"]
        weight = mass * GRAVITY
        raw["environment"] = {port: {"release": {"force": -weight, "time": 0.0}}}
        raw["human"]["stiffness"] = LIFT_STIFFNESS
        raw["human"]["intent"]["offset"] = 0.05 + weight / ((1 + RHO) * LIFT_STIFFNESS)  # the load moves around 50 mm
        raw["initial"] = {"position": 0.05}
    elif task == "reverse":
        raw["human"]["stiffness"] = 800.0
        raw["plant"]["friction_viscous"] = 150.0
    else:
        raise ExperimentError(f"task {task!r}: allowed: " + ", ".join(TASKS))
    return scenario_from_dict(raw, f"experiment {task} on {model}")


@dataclass
class Run:
    model: str
    task: str
    cycles: list[dict] = field(default_factory=list)  # per cycle: rms_x, rms_F, air, exergy, switches
    trace_t: list[float] = field(default_factory=list)  # every 10 ms
    trace_P_r: list[float] = field(default_factory=list)
    trace_err: list[float] = field(default_factory=list)
    certificate_min: float = math.inf
    nan_count: int = 0
    failed_cycle: int | None = None
    wall: float = 0.0

    def summary(self) -> dict[str, Any]:
        good = self.cycles[: (self.failed_cycle - 1) if self.failed_cycle else len(self.cycles)]
        op = (len(good) / FREQUENCY) if self.failed_cycle else None
        ref = _reference(self.cycles)
        out = {
            "operation_time": op,
            "failed": self.failed_cycle is not None,
            "simulated": len(self.cycles) / FREQUENCY,
            "failed_cycle": self.failed_cycle,
            "reference_rms_position_error": ref[0], "reference_rms_force_error": ref[1],
            "air_per_cycle": float(np.mean([c["air"] for c in good])) if good else None,
            "exergy_per_cycle": float(np.mean([c["exergy"] for c in good])) if good else None,
            "passivity_certificate_min": self.certificate_min if math.isfinite(self.certificate_min) else None,
            "nan_count": self.nan_count,
            "wall_seconds": self.wall,
        }
        sw = [c["switches"] for c in good if c["switches"] is not None]
        if sw:
            out["switches_per_cycle"] = {"mean": float(np.mean(sw)), "max": int(max(sw))}
        return out


def _reference(cycles):
    lo, hi = REFERENCE_CYCLES
    ref = cycles[lo - 1:hi]
    if len(ref) < hi - lo + 1:
        return None, None
    return (float(np.sqrt(np.mean([c["rms_x"] ** 2 for c in ref]))),
            float(np.sqrt(np.mean([c["rms_F"] ** 2 for c in ref]))))


def first_failure(cycles) -> int | None:
    """The first cycle (1-based) after the reference cycles whose RMS ``x - xv`` or ``Fa - Fad`` is above
    :data:`FAIL_FACTOR` times its RMS over :data:`REFERENCE_CYCLES`; None while there is none."""
    ref = _reference(cycles)
    if ref[0] is None:
        return None
    for i, c in enumerate(cycles[REFERENCE_CYCLES[1]:], start=REFERENCE_CYCLES[1] + 1):
        if c["rms_x"] > FAIL_FACTOR * ref[0] or c["rms_F"] > FAIL_FACTOR * ref[1]:
            return i
    return None


def run_task(model: str, task: str, max_time: float = 600.0, volume: float | None = None,
             charge: float | None = None, progress="stderr") -> Run:
    """One model on one task until it fails or ``max_time`` is reached; progress lines go to
    ``progress`` (a stream, "stderr", or None) after the first chunk, every 2 s and at the end."""
    if progress == "stderr":
        progress = sys.stderr
    from .closed_loop import ClosedLoop

    scenario = task_scenario(model, task, max_time, volume, charge)
    compiled = load(model)
    controller = CController(load(model, "double"), scenario.controller)
    rate = scenario.control_rate
    per_cycle = int(round(rate / FREQUENCY))
    n_total = int(round(max_time * rate))
    plant_step, plant_init, pnames, pvalues, calls = _plant_setup(compiled, scenario)
    plant_params = np.array([pvalues[k] for k in pnames])
    out_ports = {p.name: p for p in plant_step.output_ports}
    y_names, s_names = out_ports["y"].elements, out_ports["next_state"].elements
    meas_idx = [y_names.index(m) for m in controller.meas_names]
    env_names = {p.name: p for p in plant_step.input_ports}["env"].elements
    n_u = {p.name: p for p in plant_step.input_ports}["u_cmd"].size
    system = scenario.system
    rng = np.random.default_rng(scenario.seed)
    sigma, quantum = scenario.noise(controller.meas_names, controller.meas_units)
    quantised = [(int(i), float(quantum[i])) for i in np.flatnonzero(quantum > 0)]

    def env_at(k0, k1):
        cols = scenario.env_columns(np.arange(k0, k1) / rate)
        env = np.zeros((k1 - k0, len(env_names)))
        for i, name in enumerate(env_names):
            if name in cols:
                env[:, i] = cols[name]
        return env

    env0 = env_at(0, 1)[0]
    state0 = plant_init(**scenario.initial(), env=env0, params=plant_params)["state"]
    probe = plant_params.copy()
    probe[pnames.index("dt")] = 0.0
    y0 = plant_step(state=state0, u_cmd=np.zeros(n_u), env=env0, params=probe)["y"]
    first_noise = rng.standard_normal(len(meas_idx)) * sigma
    ctrl_state0 = controller.init(_quantise(y0[meas_idx] + first_noise, quantum))

    pb = plant_step.bind()
    pb.inputs["state"][:] = state0
    pb.inputs["params"][:] = plant_params
    pb.output[:len(s_names)] = state0
    pb.output[len(s_names):] = y0
    cb = controller.step_fn.bind()
    cb.inputs["state"][:] = ctrl_state0
    cb.inputs["params"][:] = controller.params

    col_y = {n: len(s_names) + i for i, n in enumerate(y_names)}
    col_s = {n: i for i, n in enumerate(s_names)}
    col_c = {n: i for i, n in enumerate(controller.out_names)}
    gains = controller.gains
    energy = system["energy"]
    st0 = dict(zip(controller.state_names, ctrl_state0))

    def plant_col(log, name):
        return log[:, col_y[name]] if name in col_y else log[:, col_s[name]]

    # running sums of the energy bookkeeping (runtime/simulate.py add_energy_columns, chunked)
    def storage_terms(clog, plog_now, initial=False):
        total = 0.0 if initial else plant_col(plog_now, system["storage"])
        for t in energy["storage"]:
            if "kinetic" in t:
                v = st0[t["kinetic"]] if initial else clog[:, col_c[f"diag_{t['kinetic']}"]]
                total = total + 0.5 * gains[t["mass"]] * v ** 2
            else:
                total = total + (st0[t["initial"]] if initial else clog[:, col_c[f"diag_{t['diag']}"]])
        return total

    def tank_terms(clog, initial=False):
        total = 0.0
        for t in energy["tank"]:
            if initial:
                total = total + st0[t["initial"]]
            else:
                total = total + clog[:, col_c[f"diag_{t['diag']}"] if "diag" in t else col_c[f"state_{t['state']}"]]
        return total

    S0 = float(y0[y_names.index(system["storage"])]) + storage_terms(None, None, True)
    E0 = tank_terms(None, True)
    sums = {"supply": 0.0, "dissipated": 0.0}
    run = Run(model, task)
    reservoir = system["reservoir"]
    switch = system.get("switch")
    m_prev = float(y0[y_names.index(reservoir["mass"])])
    X_prev = float(y0[y_names.index(reservoir["exergy"])])
    xv_prev = st0["xv"]
    t_start = time.perf_counter()
    last_report = t_start
    chunk = CHUNK_CYCLES * per_cycle
    k0 = 0
    while k0 < n_total:
        k1 = min(k0 + chunk, n_total)
        n = k1 - k0
        noise = rng.standard_normal((n, len(meas_idx))) * sigma
        if k0 == 0:
            noise[0] = first_noise
        env = env_at(k0, k1)
        ctrl_log = np.empty((n, len(controller.out_names)))
        plant_log = np.empty((n + 1, plant_step.n_out))
        plant_log[0] = pb.output
        ClosedLoop(cb, pb, meas_idx, quantised, calls, noise, env, ctrl_log, plant_log).run(0, n)
        truth = plant_log[:n]  # state and outputs at t_k
        run.nan_count += int(np.count_nonzero(~np.isfinite(ctrl_log)) + np.count_nonzero(~np.isfinite(plant_log)))
        # certificate g_k = margin_k - S_k - dissipated_k (runtime/simulate.py)
        S = storage_terms(ctrl_log, truth)
        E = tank_terms(ctrl_log)
        supply = (sum(plant_col(truth, k) for k in system["supply"])
                  + sums["supply"] + np.cumsum(sum(ctrl_log[:, col_c[f"diag_{t['sum']}"]] for t in energy["supply"])))
        dissipated = (sum(plant_col(truth, k) for k in system["dissipated"])
                      + sums["dissipated"]
                      + np.cumsum(sum(ctrl_log[:, col_c[f"diag_{t['sum']}"]] for t in energy["dissipated"])))
        sums["supply"] = float(supply[-1] - sum(plant_col(truth, k)[-1] for k in system["supply"]))
        sums["dissipated"] = float(dissipated[-1] - sum(plant_col(truth, k)[-1] for k in system["dissipated"]))
        g = (S0 + E0 + supply) - S - dissipated
        run.certificate_min = min(run.certificate_min, float(np.min(g)))
        # per cycle
        xv = np.concatenate([[xv_prev], ctrl_log[:-1, col_c["state_xv"]]])  # xv at t_k
        xv_prev = float(ctrl_log[-1, col_c["state_xv"]])
        ex = plant_col(truth, "x") - xv
        eF = plant_col(truth, "Fa") - ctrl_log[:, col_c["diag_Fad"]]
        m_r, X_r = plant_col(plant_log, reservoir["mass"]), plant_col(plant_log, reservoir["exergy"])
        for c0 in range(0, n, per_cycle):
            c1 = c0 + per_cycle
            run.cycles.append({
                "rms_x": float(np.sqrt(np.mean(ex[c0:c1] ** 2))), "rms_F": float(np.sqrt(np.mean(eF[c0:c1] ** 2))),
                "air": m_prev - float(m_r[c1]), "exergy": X_prev - float(X_r[c1]),
                "switches": (int(np.sum(ctrl_log[c0:c1, col_c[f"diag_{switch['diag']}"]])) if switch else None),
            })
            m_prev, X_prev = float(m_r[c1]), float(X_r[c1])
        step = max(1, int(round(0.01 * rate)))
        run.trace_t.extend((np.arange(k0, k1, step) / rate).tolist())
        run.trace_P_r.extend(plant_col(truth, reservoir["pressure"])[::step].tolist())
        run.trace_err.extend(ex[::step].tolist())
        k0 = k1
        run.failed_cycle = first_failure(run.cycles)
        now = time.perf_counter()
        if progress is not None and (now - last_report >= 2.0 or run.failed_cycle or k0 == chunk or k1 >= n_total):
            last_report = now
            P_r = plant_col(truth, reservoir["pressure"])[-1]
            print(f"pneupass: experiment: {task} on {model}: {k1 / rate:5.0f} s simulated, reservoir "
                  f"{P_r / 1e5:5.2f} bar, cycle RMS x - xv {run.cycles[-1]['rms_x'] * 1e3:6.3f} mm, "
                  f"Fa - Fad {run.cycles[-1]['rms_F']:6.2f} N" + (f"; failed in cycle {run.failed_cycle}"
                                                                 if run.failed_cycle else ""),
                  file=progress, flush=True)
        if run.failed_cycle:
            break
    run.wall = time.perf_counter() - t_start
    return run


def operation_time(model_53: str, model_32: str, tasks=TASKS, max_time: float = 600.0,
                   volume: float | None = None, charge: float | None = None, figure: str | None = None,
                   progress="stderr") -> dict[str, Any]:
    """The experiment's JSON object: ``{"tasks": {task: {"ratio": ..., ...}}, ...}``."""
    out: dict[str, Any] = {"models": {"5/3": model_53, "3/2 pair": model_32},
                           "frequency": FREQUENCY, "amplitude": AMPLITUDE, "rho": RHO,
                           "failure": f"cycle RMS of x - xv or Fa - Fad above {FAIL_FACTOR:g}x its RMS over "
                                      f"cycles {REFERENCE_CYCLES[0]}-{REFERENCE_CYCLES[1]}",
                           "tasks": {}}
    runs = {}
    for task in tasks:
        a = run_task(model_53, task, max_time, volume, charge, progress)
        b = run_task(model_32, task, max_time, volume, charge, progress)
        runs[task] = (a, b)
        sa, sb = a.summary(), b.summary()
        ratio = (sb["operation_time"] / sa["operation_time"]
                 if sa["operation_time"] and sb["operation_time"] else None)
        air_ratio = (sa["air_per_cycle"] / sb["air_per_cycle"]
                     if sa["air_per_cycle"] and sb["air_per_cycle"] else None)
        out["tasks"][task] = {
            "ratio": ratio,
            "ratio_at_least": (None if ratio is not None or not sa["operation_time"]
                               else sb["simulated"] / sa["operation_time"]),
            "air_ratio": air_ratio,
            "operation_time": {model_53: sa["operation_time"], model_32: sb["operation_time"]},
            "air_per_cycle": {model_53: sa["air_per_cycle"], model_32: sb["air_per_cycle"]},
            "exergy_per_cycle": {model_53: sa["exergy_per_cycle"], model_32: sb["exergy_per_cycle"]},
            "passivity_certificate_min": {model_53: sa["passivity_certificate_min"],
                                          model_32: sb["passivity_certificate_min"]},
            "runs": {model_53: sa, model_32: sb},
        }
    if figure:
        out["figure"] = plot(runs, figure)
    return out


def plot(runs: dict, path: str) -> str:
    """Reservoir pressure and tracking error against time, both valves, one row per task."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pathlib import Path

    fig, axes = plt.subplots(len(runs), 2, figsize=(12, 3.2 * len(runs)), squeeze=False)
    for i, (task, pair) in enumerate(runs.items()):
        for r in pair:
            label = r.model + (f" ({r.summary()['operation_time']:g} s)" if r.summary()["operation_time"] else "")
            axes[i, 0].plot(r.trace_t, np.array(r.trace_P_r) / 1e5, label=label, lw=1.0)
            axes[i, 1].plot(r.trace_t, 1e3 * np.array(r.trace_err), label=r.model, lw=0.6)
            if r.failed_cycle:
                for ax in axes[i]:
                    ax.axvline((r.failed_cycle - 1) / FREQUENCY, color=ax.lines[-1].get_color(), ls=":", lw=1.0)
        axes[i, 0].set_ylabel("reservoir pressure [bar]")
        axes[i, 0].set_title(f"{task}: reservoir pressure (dotted: operation time)", fontsize=9)
        axes[i, 1].set_ylabel("x - xv [mm]")
        axes[i, 1].set_title(f"{task}: position co-ordination error", fontsize=9)
        for ax in axes[i]:
            ax.legend(fontsize=8)
            ax.set_xlabel("t [s]")
    fig.tight_layout()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, dpi=110)
    plt.close(fig)
    return str(p)
