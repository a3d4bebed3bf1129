"""The fixed-step runtime loop: the generated controller against the generated truth plant.

One control step ``k`` (period ``dt = 1/control_rate``, zero-order hold on the valve command)::

    meas_k  = quantise(y_k[x, xdot, P1, P2, Fh] + noise_k)          sensors (noise drawn before the loop)
    u_k, controller state, diag_k = controller_step(state, meas_k, gains)
    plant state(t_k) -> plant state(t_k+1): c calls of plant_step(state, u_k, env_k, params)

``y_k`` are the truth outputs at ``t_k``; the person (intent ``x_h(t_k)`` held over the period) and
the wall act inside the plant's RK4 sub-steps. The loop runs on preallocated buffers
(:meth:`CFunction.bind`): per step it adds the pre-drawn noise, makes the two C calls and copies
state and log rows, allocating nothing. Logs: one row per control step in a NumPy structured array
(:func:`simulate` -> :class:`Result`), saved as CSV or NPZ.

Energy bookkeeping (THEORY §6.3), evaluated on the log after the run, row ``k`` being the state
after controller call ``k`` (diag ``xv``, ``xv_dot`` are already those of ``t_k+1``)::

    S_k      = 1/2 (M + dM) x'_k^2 + 1/2 Mv xv'^2 + W_act             (truth x'; diag xv_dot, W_act)
    E_k      = E_f + virtual_pending                                  (tank plus the exchange booked next call)
    int s    = W_h + W_env + W_stop (plant accumulators at t_k) + sum_{j<=k} virtual_work_j
    margin_k = S(0) + E_f(0) + int s                                  (S(0), E_f(0) from controller_init)
    D_acc_k  = S_k + E_k + D_fric + sum_{j<=k} discarded_j - margin_k
    g_k      = E_k - D_acc_k  (= margin - S - D_fric - discarded),   certificate g = min_k g_k

``virtual_pending`` (the controller state ``beta Fa (xv_k+1 - xv_k)``) puts the tank at the same
instant as the virtual inertia's kinetic energy; without it ``D_acc`` would carry one step's
virtual exchange (tests/test_simulate.py::test_energy_bookkeeping_closes_on_the_closed_loop).
"""
from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .library import CompiledModel, load
from .scenarios import Scenario, ScenarioError, controller_defaults

MAGIC = 6755399441055744.0  # 1.5 * 2**52: (v + MAGIC) - MAGIC is v rounded to an integer (|v| < 2**51), NaN-safe
PROGRESS_EVERY = 2.0  # s of wall time between progress lines on stderr
CHUNK = 2000  # control steps between progress checks
C_LOOP = True  # run the steps in runtime/closed_loop.c (same operations, bit-identical logs); False: in Python

METRIC_KEYS = ("rms_velocity_error", "rms_position_error", "rms_force_error", "passivity_margin_min",
               "energy_accounting_error", "passivity_certificate_min", "tank_energy_min",
               "max_wall_penetration", "nan_count", "steps", "wall_seconds", "realtime_factor")


class CController:
    """The model's generated ``controller_init`` / ``controller_step`` with a gain vector."""

    kind = "c"

    def __init__(self, compiled: CompiledModel, gains: dict[str, float]):
        self.init_fn = compiled["controller_init"]
        self.step_fn = compiled["controller_step"]
        ports = {p.name: p for p in self.step_fn.input_ports}
        outs = {p.name: p for p in self.step_fn.output_ports}
        self.meas_names = ports["meas"].elements
        self.state_names = ports["state"].elements
        self.param_names = ports["params"].elements
        self.diag_names = outs["diag"].elements
        defaults = dict(zip(self.param_names, ports["params"].defaults)) or controller_defaults(compiled.manifest)
        unknown = sorted(set(gains) - set(self.param_names))
        if unknown:
            raise ScenarioError(f"controller.{unknown[0]}: not a controller_step parameter; allowed: "
                                + ", ".join(self.param_names))
        self.gains = {**defaults, **gains}
        self.params = np.array([self.gains[n] for n in self.param_names], dtype=float)
        self.out_names = ["u"] + [f"state_{n}" for n in self.state_names] + [f"diag_{n}" for n in self.diag_names]

    def init(self, meas: np.ndarray) -> np.ndarray:
        return np.asarray(self.init_fn(meas=meas, params=self.params)["state"], dtype=float)


class PythonController:
    """A controller written in Python (test fixtures): ``step(meas) -> (u, state, diag)``.

    Slower than the generated C (a Python call per step); for checking the loop and the plant.
    """

    kind = "python"
    meas_names = ("x", "xdot", "P1", "P2", "Fh")

    def __init__(self, step, init=None, state_names=(), diag_names=(), gains=None):
        self._step = step
        self._init = init
        self.state_names = tuple(state_names)
        self.diag_names = tuple(diag_names)
        self.gains = dict(gains or {})
        self.out_names = ["u"] + [f"state_{n}" for n in self.state_names] + [f"diag_{n}" for n in self.diag_names]

    def init(self, meas):
        return np.asarray(self._init(meas) if self._init else np.zeros(len(self.state_names)), dtype=float)

    def step(self, meas):
        return self._step(meas)


@dataclass
class Result:
    scenario: Scenario
    log: np.ndarray
    metrics: dict[str, Any]
    gains: dict[str, float]
    plant_parameters: dict[str, float]
    extra: dict[str, Any] = field(default_factory=dict)


def _plant_setup(compiled: CompiledModel, scenario: Scenario):
    step, init = compiled["plant_step"], compiled["plant_init"]
    ports = {p.name: p for p in step.input_ports}
    names = ports["params"].elements
    values = dict(zip(names, ports["params"].defaults))
    values.update(scenario.plant_parameters())
    built = int(round(_substeps_of(init, values, names)))
    wanted = scenario.run["plant_substeps"]
    if built <= 0 or wanted % built:
        raise ScenarioError(f"{scenario.path}: run.plant_substeps = {wanted}: allowed: a multiple of {built} "
                            f"(the RK4 sub-steps built into {scenario.model}'s plant_step)")
    calls = wanted // built
    values["dt"] = 1.0 / (scenario.control_rate * calls)
    return step, init, names, values, calls


def _substeps_of(init, values, names) -> float:
    out = init(x=0.05, xdot=0.0, P2=3e5, T=293.15, env=[0.0, 0.0], params=[values[n] for n in names])
    return out["substeps"]


def _intent_and_load(scenario: Scenario, n: int, rate: float) -> np.ndarray:
    t = np.arange(n) / rate
    env = np.zeros((n, 2))
    env[:, 0] = scenario.intent_position(t)
    release = scenario.load_release
    if release:
        env[:, 1] = np.where(t >= release["time"] - 1e-12, release["force"], 0.0)
    return env


def _quantise(values: np.ndarray, quantum: np.ndarray) -> np.ndarray:
    """``round(v/q) q`` where ``q > 0``, exactly as the loop does it (round half to even)."""
    out = values.copy()
    for i in np.flatnonzero(quantum > 0):
        out[..., i] = ((values[..., i] / quantum[i] + MAGIC) - MAGIC) * quantum[i]
    return out


def simulate(scenario: Scenario, controller=None, progress: bool | None = None, stream=sys.stderr,
             generated_dir: Path | None = None) -> Result:
    """Run ``scenario``; ``controller`` defaults to the model's generated one with the scenario's gains."""
    compiled = load(scenario.model) if generated_dir is None else load(scenario.model, generated_dir=generated_dir)
    if controller is None:
        controller = CController(compiled, scenario.controller)
    rate = scenario.control_rate
    n = int(round(scenario.duration * rate))
    plant_step, plant_init, pnames, pvalues, calls = _plant_setup(compiled, scenario)
    plant_params = np.array([pvalues[k] for k in pnames])
    out_ports = {p.name: p for p in plant_step.output_ports}
    y_names = out_ports["y"].elements
    s_names = out_ports["next_state"].elements
    meas_idx = [y_names.index(m) for m in controller.meas_names]
    env = _intent_and_load(scenario, n, rate)

    init = scenario.initial()
    state0 = plant_init(x=init["position"], xdot=init["velocity"], P2=init["pressure_2"], T=init["temperature"],
                        env=env[0], params=plant_params)["state"]
    probe = plant_params.copy()
    probe[pnames.index("dt")] = 0.0
    y0 = plant_step(state=state0, u_cmd=0.0, env=env[0], params=probe)["y"]

    rng = np.random.default_rng(scenario.seed)
    sigma, quantum = scenario.noise(controller.meas_names)
    noise = rng.standard_normal((max(n, 1), len(meas_idx))) * sigma
    quantised = [(int(i), float(quantum[i])) for i in np.flatnonzero(quantum > 0)]
    meas0 = _quantise(y0[meas_idx] + noise[0], quantum)
    ctrl_state0 = controller.init(meas0)

    plant_log = np.empty((n + 1, plant_step.n_out))
    ctrl_log = np.empty((n, len(controller.out_names)))
    pb = plant_step.bind()
    pb.inputs["state"][:] = state0
    pb.inputs["params"][:] = plant_params
    pb.output[:len(s_names)] = state0
    pb.output[len(s_names):] = y0
    plant_log[0] = pb.output
    verbose = progress if progress is not None else scenario.duration * rate > 20000
    t_start = time.perf_counter()
    if controller.kind == "c":
        _loop_c(controller, ctrl_state0, pb, meas_idx, noise, quantised, env, calls, plant_log, ctrl_log, n,
                verbose, stream, rate, t_start)
    else:
        _loop_python(controller, ctrl_state0, pb, meas_idx, noise, quantised, env, calls, plant_log, ctrl_log, n)
    wall = time.perf_counter() - t_start
    if verbose:
        print(f"pneupass: simulate: done, {n / rate:g} s in {wall:.2f} s ({n / rate / max(wall, 1e-12):.0f}x real "
              "time)", file=stream, flush=True)

    meas = _quantise(plant_log[:n, len(s_names):][:, meas_idx] + noise[:n], quantum)
    log = build_log(n, rate, plant_log, s_names, y_names, env, meas, controller, ctrl_log)
    M = float(_model_mass(scenario)) + pvalues.get("dM", 0.0)
    add_energy_columns(log, M, controller, ctrl_state0)
    metrics = compute_metrics(log, scenario, controller, wall, n / rate, ctrl_state0)
    return Result(scenario, log, metrics, dict(getattr(controller, "gains", {})), pvalues,
                  {"calls_per_step": calls, "controller_init_state": ctrl_state0, "controller": controller})


def _model_mass(scenario: Scenario) -> float:
    from derive.modelfile import load_model

    from .paths import MODELS_DIR

    return load_model(MODELS_DIR / f"{scenario.model}.toml")["load"]["mass"]


def _loop_c(controller, state0, pb, meas_idx, noise, quantised, env, calls, plant_log, ctrl_log, n, verbose,
            stream, rate, t_start):
    """The hot loop: two C calls per step, copies into preallocated buffers, nothing allocated."""
    cb = controller.step_fn.bind()
    cb.inputs["state"][:] = state0
    cb.inputs["params"][:] = controller.params
    c_state, c_meas = cb.inputs["state"], cb.inputs["meas"]
    c_out, c_next = cb.output, cb.outputs["next_state"]
    c_call, c_in_ptr, c_out_ptr = cb._call, cb._in_ptr, cb._out_ptr
    p_in, p_out = pb.input, pb.output
    p_state, p_env = pb.inputs["state"], pb.inputs["env"]
    p_next = pb.outputs["next_state"]
    p_call, p_in_ptr, p_out_ptr = pb._call, pb._in_ptr, pb._out_ptr
    u_in = pb.function.input_ports[[p.name for p in pb.function.input_ports].index("u_cmd")].offset
    u_out = controller.step_fn.output_ports[[p.name for p in controller.step_fn.output_ports].index("u")].offset
    y_off = pb.function.output_ports[[p.name for p in pb.function.output_ports].index("y")].offset
    lo, hi = min(meas_idx) + y_off, max(meas_idx) + y_off + 1
    if list(meas_idx) == list(range(min(meas_idx), max(meas_idx) + 1)):
        y_meas = p_out[lo:hi]
    else:  # not contiguous: a gather per step (slower; no such model today)
        y_meas = None
        gather = np.array(meas_idx) + y_off
    extra_calls = range(calls - 1)
    add = np.add
    last_report = t_start
    c_loop = None
    if C_LOOP:
        from .closed_loop import ClosedLoop

        c_loop = ClosedLoop(cb, pb, meas_idx, quantised, calls, noise, env, ctrl_log, plant_log)
    for k0 in range(0, n, CHUNK):
        k1 = min(k0 + CHUNK, n)
        if c_loop is not None:
            c_loop.run(k0, k1)
        # iterating rows (not indexing them) is the cheapest way to get each step's views
        for noise_k, env_k, ctrl_row, plant_row in zip(noise[k0:k1], env[k0:k1], ctrl_log[k0:k1],
                                                       plant_log[k0 + 1:k1 + 1]) if c_loop is None else ():
            if y_meas is not None:
                add(y_meas, noise_k, out=c_meas)
            else:
                add(p_out[gather], noise_k, out=c_meas)
            for i, q in quantised:
                c_meas[i] = ((c_meas[i] / q + MAGIC) - MAGIC) * q
            c_call(c_in_ptr, c_out_ptr)
            p_in[u_in] = c_out[u_out]
            c_state[:] = c_next
            p_env[:] = env_k
            ctrl_row[:] = c_out
            p_call(p_in_ptr, p_out_ptr)
            for _ in extra_calls:
                p_state[:] = p_next
                p_call(p_in_ptr, p_out_ptr)
            p_state[:] = p_next
            plant_row[:] = p_out
        if verbose:
            now = time.perf_counter()
            if now - last_report >= PROGRESS_EVERY:
                last_report = now
                print(f"pneupass: simulate: {100 * k1 / n:3.0f}% ({k1 / rate:g} of {n / rate:g} s simulated, "
                      f"{k1 / rate / (now - t_start):.0f}x real time)", file=stream, flush=True)


def _loop_python(controller, state0, pb, meas_idx, noise, quantised, env, calls, plant_log, ctrl_log, n):
    p_out = pb.output
    p_state, p_env, p_u = pb.inputs["state"], pb.inputs["env"], pb.inputs["u_cmd"]
    p_next = pb.outputs["next_state"]
    y_off = pb.function.output_ports[[p.name for p in pb.function.output_ports].index("y")].offset
    idx = np.array(meas_idx) + y_off
    n_state = len(controller.state_names)
    for k in range(n):
        meas = p_out[idx] + noise[k]
        for i, q in quantised:
            meas[i] = ((meas[i] / q + MAGIC) - MAGIC) * q
        u, state, diag = controller.step(meas)
        row = ctrl_log[k]
        row[0] = u
        row[1:1 + n_state] = state
        row[1 + n_state:] = diag
        p_u[0] = u
        p_env[:] = env[k]
        for _ in range(calls):
            pb()
            p_state[:] = p_next
        plant_log[k + 1] = p_out


def build_log(n, rate, plant_log, s_names, y_names, env, meas, controller, ctrl_log) -> np.ndarray:
    """The structured log: one row per control step, truth at ``t_k``, what the controller saw and did."""
    columns: dict[str, np.ndarray] = {"t": np.arange(n) / rate}
    truth = plant_log[:n]
    for i, name in enumerate(y_names):
        columns[name] = truth[:, len(s_names) + i]
    for i, name in enumerate(s_names):
        if name not in columns:
            columns[name] = truth[:, i]
    columns["x_h"], columns["F_ext"] = env[:n, 0], env[:n, 1]
    for i, name in enumerate(controller.meas_names):
        columns[f"meas_{name}"] = meas[:, i]
    for i, name in enumerate(controller.out_names):
        columns[name] = ctrl_log[:, i]
    derived = ("storage", "tank", "supply_integral", "passivity_margin", "accounting_error", "certificate")
    dtype = [(k, "f8") for k in columns] + [(k, "f8") for k in derived]
    log = np.zeros(n, dtype=dtype)
    for k, v in columns.items():
        log[k] = v
    for k in derived:
        log[k] = np.nan
    return log


def add_energy_columns(log: np.ndarray, M: float, controller, ctrl_state0: np.ndarray) -> None:
    """Storage, tank, supply integral, margin, accounting error and certificate (module docstring)."""
    names = log.dtype.names
    needed = ("diag_W_act", "diag_E_f", "diag_xv_dot", "diag_virtual_work", "diag_discarded")
    if not all(k in names for k in needed) or len(log) == 0:
        return
    gains = getattr(controller, "gains", {})
    Mv = gains.get("Mv", math.nan)
    state0 = dict(zip(controller.state_names, ctrl_state0))
    S = 0.5 * M * log["xdot"] ** 2 + 0.5 * Mv * log["diag_xv_dot"] ** 2 + log["diag_W_act"]
    pending = log["state_virtual_pending"] if "state_virtual_pending" in names else 0.0
    E = log["diag_E_f"] + pending
    supply = log["W_h"] + log["W_env"] + log["W_stop"] + np.cumsum(log["diag_virtual_work"])
    xv_dot0 = state0.get("xv_dot", log["diag_xv_dot"][0])
    W0 = state0.get("W_prev", log["diag_W_act"][0])
    S0 = 0.5 * M * log["xdot"][0] ** 2 + 0.5 * Mv * xv_dot0 ** 2 + W0
    E0 = state0.get("E_f", gains.get("E_f0", log["diag_E_f"][0]))
    margin = S0 + E0 + supply
    D_acc = S + E + log["D_fric"] + np.cumsum(log["diag_discarded"]) - margin
    log["storage"], log["tank"], log["supply_integral"] = S, E, supply
    log["passivity_margin"], log["accounting_error"], log["certificate"] = margin, D_acc, E - D_acc


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(v ** 2))) if len(v) else math.nan


def _virtual_at_samples(log, controller, ctrl_state0, name):
    """``xv`` or ``xv_dot`` at ``t_k``: the diag of call k-1 (row k is already at t_k+1); init at k = 0."""
    col = f"diag_{name}"
    if col not in log.dtype.names:
        return None
    state0 = dict(zip(controller.state_names, ctrl_state0))
    first = state0.get(name, log[col][0])
    return np.concatenate([[first], log[col][:-1]])


def compute_metrics(log: np.ndarray, scenario: Scenario, controller, wall: float, simulated: float,
                    ctrl_state0=None) -> dict[str, Any]:
    names = log.dtype.names
    state0 = ctrl_state0 if ctrl_state0 is not None else np.array([])
    gains = getattr(controller, "gains", {})

    def finite_or_none(v):
        return float(v) if v is not None and np.isfinite(v) else None

    xv = _virtual_at_samples(log, controller, state0, "xv")
    xv_dot = _virtual_at_samples(log, controller, state0, "xv_dot")
    rho = gains.get("rho")
    m: dict[str, Any] = {
        "rms_velocity_error": finite_or_none(_rms(log["xdot"] - xv_dot)) if xv_dot is not None else None,
        "rms_position_error": finite_or_none(_rms(log["x"] - xv)) if xv is not None else None,
        "rms_force_error": finite_or_none(_rms(log["Fa"] - rho * log["Fh"])) if rho is not None else None,
        "passivity_margin_min": finite_or_none(np.min(log["passivity_margin"])) if len(log) else None,
        "energy_accounting_error": finite_or_none(np.max(np.abs(log["accounting_error"]))) if len(log) else None,
        "passivity_certificate_min": finite_or_none(np.min(log["certificate"])) if len(log) else None,
        "tank_energy_min": finite_or_none(np.min(log["diag_E_f"])) if "diag_E_f" in names and len(log) else None,
    }
    wall_cfg = scenario.wall
    m["max_wall_penetration"] = (float(max(0.0, np.max(log["x"] - wall_cfg["position"]))) if wall_cfg else 0.0)
    m["nan_count"] = int(sum(np.count_nonzero(~np.isfinite(log[k])) for k in names
                             if k not in ("storage", "tank", "supply_integral", "passivity_margin",
                                          "accounting_error", "certificate")))
    m["steps"] = int(len(log))
    m["wall_seconds"] = float(wall)
    m["realtime_factor"] = float(simulated / wall) if wall > 0 else None
    if "diag_status" in names:
        status = log["diag_status"].astype(np.int64)
        m["status_steps"] = {str(bit): int(np.count_nonzero(status & bit)) for bit in (1, 2, 4, 8, 16, 32)
                             if np.any(status & bit)}
    m["scenario"] = scenario.path
    m["model"] = scenario.model
    m["duration"] = float(simulated)
    return m


# ---------------------------------------------------------------------------------------------
# files

def save_csv(log: np.ndarray, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = np.column_stack([log[k] for k in log.dtype.names]) if len(log) else np.zeros((0, len(log.dtype.names)))
    np.savetxt(path, data, delimiter=",", header=",".join(log.dtype.names), comments="", fmt="%.17g")
    return path


def save_npz(result: Result, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, log=result.log, metrics=json.dumps(result.metrics),
                        scenario=result.scenario.as_toml(), gains=json.dumps(result.gains),
                        plant_parameters=json.dumps(result.plant_parameters))
    return path


def load_log(path: str | Path) -> np.ndarray:
    """A log saved by :func:`save_csv` or :func:`save_npz`, as the structured array."""
    path = Path(path)
    if path.suffix == ".npz":
        with np.load(path, allow_pickle=False) as z:
            return z["log"]
    with open(path) as fh:
        names = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    log = np.zeros(data.shape[0], dtype=[(k, "f8") for k in names])
    for i, k in enumerate(names):
        log[k] = data[:, i]
    return log


def plot(result: Result, path: str | Path) -> Path:
    """Figures like the dissertation's 5.6-5.9 (velocity and force co-ordination) plus position,
    storage, flywheel and passivity panels, in one PNG (or any format matplotlib writes)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log, sc = result.log, result.scenario
    names = log.dtype.names
    t = log["t"]
    rho = result.gains.get("rho", math.nan)
    state0 = result.extra.get("controller_init_state", np.array([]))
    controller = result.extra.get("controller")
    fig, axes = plt.subplots(3, 2, figsize=(13, 10), sharex=True)
    title = f"{sc.model}: {Path(sc.path).name}" + (f" - {sc.description}" if sc.description else "")
    fig.suptitle(title, fontsize=11)

    ax = axes[0, 0]
    ax.plot(t, log["xdot"], label="x' (load)", lw=1.0)
    xv_dot = _virtual_at_samples(log, controller, state0, "xv_dot") if controller else None
    if xv_dot is not None:
        ax.plot(t, xv_dot, "--", label="xv' (virtual)", lw=1.0)
    ax.set_ylabel("velocity [m/s]")
    ax.set_title("velocity co-ordination (cf. Figs. 5.6-5.7)", fontsize=9)
    ax.legend(fontsize=8)

    ax = axes[0, 1]
    ax.plot(t, log["Fa"], label="Fa (actuator)", lw=1.0)
    ax.plot(t, rho * log["Fh"], "--", label=f"rho Fh (rho = {rho:g})", lw=1.0)
    ax.set_ylabel("force [N]")
    ax.set_title("amplified force (cf. Figs. 5.8-5.9)", fontsize=9)
    ax.legend(fontsize=8)

    ax = axes[1, 0]
    ax.plot(t, 1e3 * log["x"], label="x", lw=1.0)
    xv = _virtual_at_samples(log, controller, state0, "xv") if controller else None
    if xv is not None:
        ax.plot(t, 1e3 * xv, "--", label="xv", lw=1.0)
    ax.plot(t, 1e3 * log["x_h"], ":", label="intent x_h", lw=1.0)
    if sc.wall:
        ax.axhline(1e3 * sc.wall["position"], color="k", lw=0.8, label="wall")
    ax.set_ylabel("position [mm]")
    ax.legend(fontsize=8)

    ax = axes[1, 1]
    if "diag_W_act" in names:
        M = float(result.plant_parameters.get("dM", 0.0)) + _model_mass(sc)
        ax.plot(t, 0.5 * M * log["xdot"] ** 2, label="1/2 M x'^2", lw=1.0)
        ax.plot(t, 0.5 * result.gains.get("Mv", math.nan) * log["diag_xv_dot"] ** 2, label="1/2 Mv xv'^2", lw=1.0)
        ax.plot(t, log["diag_W_act"], label="W_act", lw=1.0)
        ax.plot(t, log["storage"], "k", label="S", lw=1.2)
    ax.set_ylabel("storage [J]")
    ax.legend(fontsize=8)

    ax = axes[2, 0]
    if "diag_E_f" in names:
        ax.plot(t, log["diag_E_f"], label="E_f (flywheel)", lw=1.0)
        for key, style in (("E_min", ":"), ("E_max", "--")):
            if key in result.gains:
                ax.axhline(result.gains[key], color="gray", ls=style, lw=0.8, label=key)
    ax.set_ylabel("flywheel energy [J]")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8)

    ax = axes[2, 1]
    ax.plot(t, log["passivity_margin"], label="margin S(0)+E_f(0)+int s", lw=1.0)
    ax.plot(t, log["certificate"], label="g = E_f - D_acc", lw=1.0)
    ax.plot(t, log["accounting_error"], label="D_acc", lw=1.0)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_ylabel("energy [J]")
    ax.set_xlabel("t [s]")
    ax.set_title("passivity", fontsize=9)
    ax.legend(fontsize=8)

    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
