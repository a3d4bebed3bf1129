"""The fixed-step runtime loop: the generated controller against the generated truth plant.

Nothing here is specific to one machine: the measurement, state, parameter and environment
vectors, the interaction ports, the co-ordinated pairs the metrics report and the terms of the
energy bookkeeping all come from the model's manifest (``functions`` and the ``system`` block
derive/ writes). Conventions: the controller's ``meas`` elements are plant outputs of the same
name; its output ``u`` feeds the plant's input ``u_cmd``.

One control step ``k`` (period ``dt = 1/control_rate``, zero-order hold on the valve command)::

    meas_k  = quantise(y_k[meas] + noise_k)                         sensors (noise drawn before the loop)
    u_k, controller state, diag_k = controller_step(state, meas_k, gains)
    plant state(t_k) -> plant state(t_k+1): c calls of plant_step(state, u_k, env_k, params)

``y_k`` are the truth outputs at ``t_k``; the person (intent ``x_h(t_k)`` held over the period) and
the wall act inside the plant's RK4 sub-steps. The loop runs on preallocated buffers
(:meth:`CFunction.bind`): per step it adds the pre-drawn noise, makes the two C calls and copies
state and log rows, allocating nothing. Logs: one row per control step in a NumPy structured array
(:func:`simulate` -> :class:`Result`), saved as CSV or NPZ.

Energy bookkeeping (THEORY §6.3), evaluated on the log after the run, row ``k`` being the state
after controller call ``k`` (diag ``xv``, ``xv_dot`` are already those of ``t_k+1``). The manifest's
``system.energy`` names the terms; for the amplifier::

    S_k      = E_mech + 1/2 Mv xv'^2 + W_act          (plant E_mech = 1/2 (M + dM) x'^2 - (M + dM) g_x x;
                                                       diag xv_dot, W_act)
    E_k      = E_f + virtual_pending                                  (tank plus the exchange booked next call)
    int s    = W_h + W_env + W_stop (plant accumulators at t_k) + sum_{j<=k} virtual_work_j
    margin_k = S(0) + E(0) + int s                                    (S(0), E(0) from controller_init)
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
from .scenarios import Scenario, ScenarioError

MAGIC = 6755399441055744.0  # 1.5 * 2**52: (v + MAGIC) - MAGIC is v rounded to an integer (|v| < 2**51), NaN-safe
PROGRESS_EVERY = 2.0  # s of wall time between progress lines on stderr
CHUNK = 2000  # control steps between progress checks
C_LOOP = True  # run the steps in runtime/closed_loop.c (same operations, bit-identical logs); False: in Python

METRIC_KEYS = ("rms_velocity_error", "rms_position_error", "rms_force_error", "rms_velocity_errors",
               "rms_position_errors", "rms_force_errors", "passivity_margin_min",
               "energy_accounting_error", "passivity_certificate_min", "tank_energy_min",
               "max_wall_penetration", "max_wall_penetrations", "nan_count", "steps", "wall_seconds",
               "realtime_factor")
# and with several ports (THEORY §7): rms_master_slave_error(s) (per master-slave pair), tank_energy_mins


class CController:
    """The model's generated ``controller_init`` / ``controller_step`` with a gain vector."""

    kind = "c"

    def __init__(self, compiled: CompiledModel, gains: dict[str, float]):
        self.init_fn = compiled["controller_init"]
        self.step_fn = compiled["controller_step"]
        ports = {p.name: p for p in self.step_fn.input_ports}
        outs = {p.name: p for p in self.step_fn.output_ports}
        self.meas_names = ports["meas"].elements
        self.meas_units = ports["meas"].units or ("",) * len(self.meas_names)
        self.state_names = ports["state"].elements
        self.param_names = ports["params"].elements
        self.diag_names = outs["diag"].elements
        defaults = dict(zip(self.param_names, ports["params"].defaults))
        unknown = sorted(set(gains) - set(self.param_names))
        if unknown:
            raise ScenarioError(f"controller.{unknown[0]}: not a controller_step parameter; allowed: "
                                + ", ".join(self.param_names))
        self.gains = {**defaults, **gains}
        self.params = np.array([self.gains[n] for n in self.param_names], dtype=float)
        self.out_names = []
        for p in self.step_fn.output_ports:  # one log column per output element, in buffer order
            prefix = {"next_state": "state_", "diag": "diag_"}.get(p.name, f"{p.name}_")
            self.out_names += [p.name] if p.size == 1 else [prefix + e for e in p.elements]

    def init(self, meas: np.ndarray) -> np.ndarray:
        return np.asarray(self.init_fn(meas=meas, params=self.params)["state"], dtype=float)

    @property
    def flavour(self) -> str:
        return "float32" if self.step_fn.dtype == np.float32 else "double"


class PythonController:
    """A controller written in Python (test fixtures): ``step(meas) -> (u, state, diag, *extra)``,
    ``extra`` one value per name in ``extra_names`` (logged after the diagnostics).

    Slower than the generated C (a Python call per step); for checking the loop and the plant.
    """

    kind = "python"
    meas_names = ("x", "xdot", "P1", "P2", "Fh")
    meas_units = ("m", "m/s", "Pa", "Pa", "N")

    def __init__(self, step, init=None, state_names=(), diag_names=(), gains=None, extra_names=()):
        self._step = step
        self._init = init
        self.state_names = tuple(state_names)
        self.diag_names = tuple(diag_names)
        self.gains = dict(gains or {})
        self.out_names = (["u"] + [f"state_{n}" for n in self.state_names] + [f"diag_{n}" for n in self.diag_names]
                          + list(extra_names))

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
    built = int(round(_substeps_of(init, values, names, scenario)))
    wanted = scenario.run["plant_substeps"]
    if built <= 0 or wanted % built:
        raise ScenarioError(f"{scenario.path}: run.plant_substeps = {wanted}: allowed: a multiple of {built} "
                            f"(the RK4 sub-steps built into {scenario.model}'s plant_step)")
    calls = wanted // built
    values["dt"] = 1.0 / (scenario.control_rate * calls)
    return step, init, names, values, calls


def _substeps_of(init, values, names, scenario: Scenario) -> float:
    n_env = {p.name: p for p in init.input_ports}["env"].size
    out = init(**scenario.initial(), env=np.zeros(n_env), params=[values[n] for n in names])
    return out["substeps"]


def _environment(scenario: Scenario, env_names, n: int, rate: float) -> np.ndarray:
    """``plant_step``'s env vector at every control step (the intent, released loads; else 0)."""
    columns = scenario.env_columns(np.arange(n) / rate)
    env = np.zeros((n, len(env_names)))
    for i, name in enumerate(env_names):
        if name in columns:
            env[:, i] = columns[name]
    return env


def _quantise(values: np.ndarray, quantum: np.ndarray) -> np.ndarray:
    """``round(v/q) q`` where ``q > 0``, exactly as the loop does it (round half to even)."""
    out = values.copy()
    for i in np.flatnonzero(quantum > 0):
        out[..., i] = ((values[..., i] / quantum[i] + MAGIC) - MAGIC) * quantum[i]
    return out


FLAVOURS = {"double": "double", "float32": "float"}  # simulate's names -> the library's


def _gain(gains: dict, name) -> float | None:
    """A gain by name, or the product of a list of gains (None if one is missing)."""
    names = [name] if isinstance(name, str) else name
    out = 1.0
    for n in names:
        if gains.get(n) is None:
            return None
        out *= gains[n]
    return out


def simulate(scenario: Scenario, controller=None, progress: bool | None = None, stream=sys.stderr,
             generated_dir: Path | None = None, flavour: str = "double") -> Result:
    """Run ``scenario``; ``controller`` defaults to the model's generated one with the scenario's gains.

    ``flavour = "float32"`` runs the float32 controller (the code a firmware embeds) against the
    double truth plant; its inputs are rounded to float and its outputs widened at every call."""
    if flavour not in FLAVOURS:
        raise ScenarioError(f"flavour {flavour!r}: allowed: " + ", ".join(map(repr, FLAVOURS)))
    where = {} if generated_dir is None else {"generated_dir": generated_dir}
    compiled = load(scenario.model, **where)
    if controller is None:
        controller = CController(load(scenario.model, FLAVOURS[flavour], **where), scenario.controller)
    rate = scenario.control_rate
    n = int(round(scenario.duration * rate))
    plant_step, plant_init, pnames, pvalues, calls = _plant_setup(compiled, scenario)
    plant_params = np.array([pvalues[k] for k in pnames])
    out_ports = {p.name: p for p in plant_step.output_ports}
    y_names = out_ports["y"].elements
    s_names = out_ports["next_state"].elements
    meas_idx = [y_names.index(m) for m in controller.meas_names]
    env_names = {p.name: p for p in plant_step.input_ports}["env"].elements
    env = _environment(scenario, env_names, n, rate)

    state0 = plant_init(**scenario.initial(), env=env[0], params=plant_params)["state"]
    probe = plant_params.copy()
    probe[pnames.index("dt")] = 0.0
    n_u = {p.name: p for p in plant_step.input_ports}["u_cmd"].size
    y0 = plant_step(state=state0, u_cmd=np.zeros(n_u), env=env[0], params=probe)["y"]
    _check_initial_pressures(scenario, y_names, y0)

    rng = np.random.default_rng(scenario.seed)
    sigma, quantum = scenario.noise(controller.meas_names, controller.meas_units)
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
    log = build_log(n, rate, plant_log, s_names, y_names, env, env_names, meas, controller, ctrl_log)
    add_energy_columns(log, scenario.system, controller, ctrl_state0)
    metrics = compute_metrics(log, scenario, controller, wall, n / rate, ctrl_state0)
    return Result(scenario, log, metrics, dict(getattr(controller, "gains", {})), pvalues,
                  {"calls_per_step": calls, "controller_init_state": ctrl_state0, "controller": controller})


def _check_initial_pressures(scenario: Scenario, y_names, y0) -> None:
    """The start's force balance within ambient to supply (the manifest's ``system.initial_pressures``)."""
    spec = scenario.system.get("initial_pressures")
    if not spec:
        return
    lo, hi = spec["range"]
    for name in spec["outputs"]:
        value = float(y0[list(y_names).index(name)])
        if not lo * (1 - 1e-9) <= value <= hi * (1 + 1e-9):
            raise ScenarioError(
                f"{scenario.path}: initial: the start's force balance needs {name.removesuffix('_true')} = "
                f"{value:.6g} Pa; allowed range [{lo:g}, {hi:g}] Pa (ambient to supply): the forces at the start "
                "(human.stiffness x the intent's distance + human.damping x |initial.velocity|, a wall, the "
                "load's weight) are more than chamber 1 balances with initial.pressure_2; lower them or "
                "change initial.pressure_2")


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
    n_u = pb.inputs["u_cmd"].size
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
            p_in[u_in:u_in + n_u] = c_out[u_out:u_out + n_u]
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
    n_diag = len(controller.diag_names)
    for k in range(n):
        meas = p_out[idx] + noise[k]
        for i, q in quantised:
            meas[i] = ((meas[i] / q + MAGIC) - MAGIC) * q
        u, state, diag, *extra = controller.step(meas)
        u = np.atleast_1d(u)
        n_u = len(u)
        row = ctrl_log[k]
        row[:n_u] = u
        row[n_u:n_u + n_state] = state
        row[n_u + n_state:n_u + n_state + n_diag] = diag
        row[n_u + n_state + n_diag:] = extra
        p_u[:] = u
        p_env[:] = env[k]
        for _ in range(calls):
            pb()
            p_state[:] = p_next
        plant_log[k + 1] = p_out


def build_log(n, rate, plant_log, s_names, y_names, env, env_names, meas, controller, ctrl_log) -> np.ndarray:
    """The structured log: one row per control step, truth at ``t_k``, what the controller saw and did."""
    columns: dict[str, np.ndarray] = {"t": np.arange(n) / rate}
    truth = plant_log[:n]
    for i, name in enumerate(y_names):
        columns[name] = truth[:, len(s_names) + i]
    for i, name in enumerate(s_names):
        if name not in columns:
            columns[name] = truth[:, i]
    for i, name in enumerate(env_names):
        columns[name] = env[:n, i]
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


def add_energy_columns(log: np.ndarray, system: dict, controller, ctrl_state0: np.ndarray) -> None:
    """Storage, tank, supply integral, margin, accounting error and certificate (module docstring),
    from the terms the manifest's ``system`` block names."""
    names = log.dtype.names
    energy = system.get("energy")
    if not energy or len(log) == 0 or f"diag_{energy['tank'][0]['diag']}" not in names:
        return
    gains = getattr(controller, "gains", {})
    state0 = dict(zip(controller.state_names, ctrl_state0))

    def weight(t: dict) -> float:  # a term weighted by a gain (THEORY §7: rho at the master); else 1
        return gains.get(t["weight"], math.nan) if t.get("weight") else 1.0

    def term(t: dict, initial: bool):
        if "kinetic" in t:
            v = state0.get(t["kinetic"], math.nan) if initial else log[f"diag_{t['kinetic']}"]
            return 0.5 * gains.get(t["mass"], math.nan) * v ** 2
        if initial:
            return weight(t) * state0.get(t["initial"], math.nan)
        return weight(t) * (log[f"diag_{t['diag']}"] if "diag" in t else log[f"state_{t['state']}"])

    plant_storage = sum(weight(c) * log[c["column"]] for c in _columns(system["storage"]))
    S = plant_storage + sum(term(t, False) for t in energy["storage"])
    S0 = plant_storage[0] + sum(term(t, True) for t in energy["storage"])
    E = sum(term(t, False) for t in energy["tank"])
    E0 = sum(term(t, True) for t in energy["tank"])
    supply = (sum(weight(c) * log[c["column"]] for c in _columns(system["supply"]))
              + sum(np.cumsum(log[f"diag_{t['sum']}"]) for t in energy["supply"]))
    dissipated = (sum(weight(c) * log[c["column"]] for c in _columns(system["dissipated"]))
                  + sum(np.cumsum(log[f"diag_{t['sum']}"]) for t in energy["dissipated"]))
    margin = S0 + E0 + supply
    D_acc = S + E + dissipated - margin
    log["storage"], log["tank"], log["supply_integral"] = S, E, supply
    log["passivity_margin"], log["accounting_error"], log["certificate"] = margin, D_acc, E - D_acc


def _columns(spec) -> list[dict]:
    """Plant log columns of an energy term list: a name, a list of names, or ``{"column", "weight"}``."""
    items = [spec] if isinstance(spec, str) else spec
    return [{"column": c} if isinstance(c, str) else c for c in items]


def _rms(v: np.ndarray) -> float:
    return float(np.sqrt(np.mean(v ** 2))) if len(v) else math.nan


def _controller_state_at_samples(log, controller, ctrl_state0, name):
    """A controller state element at ``t_k``: the state call k starts from (call k-1's next state;
    controller_init's at k = 0)."""
    col = f"state_{name}"
    if col not in log.dtype.names:  # a plant column (two measured ports co-ordinated), else none
        return log[name] if name in log.dtype.names else None
    state0 = dict(zip(controller.state_names, ctrl_state0))
    return np.concatenate([[state0.get(name, log[col][0])], log[col][:-1]])


def _per_component(values: dict[str, float | None]) -> tuple[float | None, dict[str, float | None]]:
    """The worst over the components (None if any is missing) and the values by component."""
    finite = [v for v in values.values() if v is not None]
    worst = max(finite) if finite and len(finite) == len(values) else None
    return worst, values


def compute_metrics(log: np.ndarray, scenario: Scenario, controller, wall: float, simulated: float,
                    ctrl_state0=None) -> dict[str, Any]:
    """The run's metrics: per co-ordinated pair and port (manifest ``system``), the worst as a scalar."""
    names = log.dtype.names
    state0 = ctrl_state0 if ctrl_state0 is not None else np.array([])
    gains = getattr(controller, "gains", {})
    system = scenario.system

    def finite_or_none(v):
        return float(v) if v is not None and np.isfinite(v) else None

    def rms_of(a, b):
        return finite_or_none(_rms(a - b)) if a is not None and b is not None else None

    position, velocity, force = {}, {}, {}
    for pair in system.get("coordination", []):
        for what, out in (("position", position), ("velocity", velocity)):
            truth, virtual = pair[what]
            out[pair["name"]] = rms_of(log[truth], _controller_state_at_samples(log, controller, state0, virtual))
    for pair in system.get("force_scaling", []):
        gain = _gain(gains, pair["gain"])
        force[pair["name"]] = rms_of(log[pair["actual"]], gain * log[pair["reference"]]) if gain is not None else None
    m: dict[str, Any] = {}
    for key, values in (("rms_velocity_error", velocity), ("rms_position_error", position),
                        ("rms_force_error", force)):
        m[key], m[key + "s"] = _per_component(values)
    master_slave = {p["name"]: rms_of(log[p["master"]], log[p["slave"]]) for p in system.get("master_slave", [])}
    if master_slave:  # THEORY §7: xm - xs_j per slave, the worst as the scalar
        m["rms_master_slave_error"], m["rms_master_slave_errors"] = _per_component(master_slave)
    tank = system.get("energy", {}).get("tank", [{}])[0].get("diag")
    tanks = [t["diag"] for t in system.get("energy", {}).get("tank", []) if "diag" in t]
    m.update({
        "passivity_margin_min": finite_or_none(np.min(log["passivity_margin"])) if len(log) else None,
        "energy_accounting_error": finite_or_none(np.max(np.abs(log["accounting_error"]))) if len(log) else None,
        "passivity_certificate_min": finite_or_none(np.min(log["certificate"])) if len(log) else None,
        "tank_energy_min": (finite_or_none(np.min(log[f"diag_{tank}"])) if tank and f"diag_{tank}" in names
                            and len(log) else None),
    })
    if len(tanks) > 1:  # one flywheel per port: the lowest of each
        m["tank_energy_mins"] = {t: finite_or_none(np.min(log[f"diag_{t}"])) if len(log) else None for t in tanks}
        m["tank_energy_min"] = min((v for v in m["tank_energy_mins"].values() if v is not None), default=None)
    penetrations = {port: float(max(0.0, np.max(log[system["ports"][port]["position"]] - w["position"])))
                    for port, w in scenario.walls.items()}
    m["max_wall_penetration"] = max(penetrations.values(), default=0.0)
    m["max_wall_penetrations"] = penetrations
    m["nan_count"] = int(sum(np.count_nonzero(~np.isfinite(log[k])) for k in names
                             if k not in ("storage", "tank", "supply_integral", "passivity_margin",
                                          "accounting_error", "certificate")))
    m["steps"] = int(len(log))
    m["wall_seconds"] = float(wall)
    m["realtime_factor"] = float(simulated / wall) if wall > 0 else None
    if "leg" in system:
        m.update(leg_metrics(log, scenario, gains))
    if "diag_status" in names:
        status = log["diag_status"].astype(np.int64)
        bits = sorted(system.get("status_bits", {}).values()) or [1 << b for b in range(16)]
        m["status_steps"] = {str(bit): int(np.count_nonzero(status & bit)) for bit in bits if np.any(status & bit)}
    m["scenario"] = scenario.path
    m["model"] = scenario.model
    m["flavour"] = getattr(controller, "flavour", "python")
    m["duration"] = float(simulated)
    return m


LEG_METRIC_KEYS = ("rms_joint_errors", "rms_joint_error", "coordination_per_contact_force", "contact_force_rms",
                   "contact_steps", "amplification_ratio", "amplification_ratio_holding", "rho",
                   "stance_travel_ratio")


def leg_metrics(log: np.ndarray, scenario: Scenario, gains: dict) -> dict[str, Any]:
    """A multi-joint leg's figures (the manifest's ``system.leg``, THEORY §8):

    - ``rms_joint_errors`` (per joint, rad): RMS of the master mapped onto the leg minus the leg;
      ``rms_joint_error`` the worst;
    - with ground contact: ``coordination_per_contact_force`` (per joint, rad/N): the RMS co-ordination
      error over the contact samples over the RMS contact force at the foot on them; and
      ``stance_travel_ratio``: the foot's horizontal travel while it touches over the master's
      commanded travel (the leg's foot at the master's joints) on the same samples;
    - with a person's torque and a payload: ``amplification_ratio``, the payload's gravity torque over
      the person's torque on the sensed joint with the largest person's torque (least squares through the
      origin over the samples where that torque is above a fifth of its largest), and
      ``amplification_ratio_holding`` on the last fifth of the run; ``rho`` the gain it is judged against."""
    leg = scenario.system["leg"]
    out: dict[str, Any] = {}
    errors = {j["name"]: float(np.sqrt(np.mean((log[j["master"]] - log[j["leg"]]) ** 2))) for j in leg["joints"]}
    out["rms_joint_errors"] = errors
    out["rms_joint_error"] = max(errors.values()) if errors else None
    contact = log[leg["contact"]] > 0.5
    out["contact_steps"] = int(np.count_nonzero(contact))
    if np.count_nonzero(contact) >= 10:
        force = np.sqrt(sum(log[c] ** 2 for c in leg["contact_force"]))
        f_rms = float(np.sqrt(np.mean(force[contact] ** 2)))
        out["contact_force_rms"] = f_rms
        out["coordination_per_contact_force"] = {
            j["name"]: (float(np.sqrt(np.mean((log[j["master"]] - log[j["leg"]])[contact] ** 2))) / f_rms
                        if f_rms > 0 else None) for j in leg["joints"]}
        idx = np.flatnonzero(contact)
        steps = idx[np.diff(idx, prepend=-2) == 1]  # samples whose predecessor also touched
        foot = np.column_stack([log[c] for c in leg["foot"][:2]])
        master = np.column_stack([log[c] for c in leg["master_foot"][:2]])
        travel = float(np.sum(np.linalg.norm(foot[steps] - foot[steps - 1], axis=1)))
        commanded = float(np.sum(np.linalg.norm(master[steps] - master[steps - 1], axis=1)))
        out["stance_travel_ratio"] = travel / commanded if commanded > 0 else None
    person = np.column_stack([log[c] for c in leg["person_torque"]])
    payload = np.column_stack([log[c] for c in leg["payload_torque"]])
    j = int(np.argmax(np.max(np.abs(person), axis=0))) if len(person) else 0
    if len(person) and np.max(np.abs(person[:, j])) > 0 and np.max(np.abs(payload[:, j])) > 0:
        p, w = person[:, j], payload[:, j]
        big = np.abs(p) >= 0.2 * np.max(np.abs(p))
        out["amplification_ratio"] = float(np.dot(w[big], p[big]) / np.dot(p[big], p[big]))
        late = np.arange(len(p)) >= int(0.8 * len(p))
        sel = late & big
        out["amplification_ratio_holding"] = (float(np.dot(w[sel], p[sel]) / np.dot(p[sel], p[sel]))
                                              if np.any(sel) else None)
        out["rho"] = gains.get("rho")
    return out


def plot_leg(result: Result, path: str | Path) -> Path:
    """The leg's figure (THEORY §8): per joint the leg, the master mapped onto it and the virtual; the
    co-ordination errors; the foot's contact force; the flywheels; the certificate; and a stick figure
    of the leg's poses over the run (side view, x-z), the master's commanded foot path dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    log, sc = result.log, result.scenario
    names = log.dtype.names
    system = sc.system
    leg = system["leg"]
    t = log["t"]
    fig, axes = plt.subplots(3, 3, figsize=(16, 10.5), squeeze=False)
    title = f"{sc.model}: {Path(sc.path).name}" + (f" - {sc.description}" if sc.description else "")
    fig.suptitle(title, fontsize=11)
    for i, j in enumerate(leg["joints"]):
        ax = axes[0, i]
        ax.plot(t, np.degrees(log[j["leg"]]), label=f"{j['leg']} (leg)", lw=1.0)
        ax.plot(t, np.degrees(log[j["master"]]), "--", label=f"{j['master']} (master)", lw=1.0)
        qv = f"diag_qv{i + 1}"
        if qv in names:
            ax.plot(t, np.degrees(log[qv]), ":", label="virtual", lw=1.0)
        ax.set_title(f"{j['name']}", fontsize=9)
        ax.set_ylabel("angle [deg]")
        ax.legend(fontsize=8)
    ax = axes[1, 0]
    for j in leg["joints"]:
        ax.plot(t, 1e3 * (log[j["master"]] - log[j["leg"]]), label=j["name"], lw=1.0)
    ax.set_ylabel("master - leg [mrad]")
    ax.set_title("co-ordination", fontsize=9)
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    for c in leg["contact_force"]:
        ax.plot(t, log[c], label=c, lw=1.0)
    for c in leg["person_torque"]:
        if np.any(log[c] != 0):
            ax.plot(t, log[c], ":", label=f"{c} [N m]", lw=1.0)
    ax.set_ylabel("foot force [N]")
    ax.set_title("contact force at the foot, person's torque", fontsize=9)
    ax.legend(fontsize=8)
    ax = axes[1, 2]
    for term in system.get("energy", {}).get("tank", []):
        if "diag" in term and f"diag_{term['diag']}" in names:
            ax.plot(t, log[f"diag_{term['diag']}"], label=term["diag"], lw=1.0)
    ax.set_ylabel("flywheel energy [J]")
    ax.set_title("flywheels", fontsize=9)
    ax.legend(fontsize=8)
    ax = axes[2, 0]
    ax.plot(t, log["certificate"], label="g = E - D_acc", lw=1.0)
    ax.plot(t, log["tank"], label="tanks E", lw=1.0)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_ylabel("energy [J]")
    ax.set_xlabel("t [s]")
    ax.set_title("passivity", fontsize=9)
    ax.legend(fontsize=8)
    ax = axes[2, 1]
    for c in ("u_u_" + a for a in (system.get("components", {}).get("actuators", {}) or {})):
        if c in names:
            ax.plot(t, 1e6 * log[c], label=c[4:], lw=1.0)
    ax.set_ylabel("valve opening [mm^2]")
    ax.set_xlabel("t [s]")
    ax.set_title("valves", fontsize=9)
    ax.legend(fontsize=8)
    ax = axes[2, 2]
    foot = [log[c] for c in leg["foot"]]
    knee = [log[c] for c in leg["knee"]]
    poses = np.linspace(0, len(t) - 1, 12).astype(int)
    cmap = plt.get_cmap("viridis")
    for n, k in enumerate(poses):
        colour = cmap(n / max(len(poses) - 1, 1))
        ax.plot([0.0, knee[0][k], foot[0][k]], [0.0, knee[2][k], foot[2][k]], "-o", color=colour, ms=2.5, lw=1.2)
    ax.plot(foot[0], foot[2], color="gray", lw=0.6, label="foot")
    ax.plot(log[leg["master_foot"][0]], log[leg["master_foot"][2]], "--", color="k", lw=0.6, label="master's foot")
    z_g = result.plant_parameters.get("z_g")
    if z_g is not None and z_g > -0.9:
        ax.axhline(z_g, color="brown", lw=1.0, label="ground")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title("poses over the run (dark: early, light: late)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
    storage, flywheel and passivity panels, in one PNG (or any format matplotlib writes); one row
    of co-ordination panels per co-ordinated pair of the manifest."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if "leg" in result.scenario.system:
        return plot_leg(result, path)
    log, sc = result.log, result.scenario
    names = log.dtype.names
    system = sc.system
    t = log["t"]
    state0 = result.extra.get("controller_init_state", np.array([]))
    controller = result.extra.get("controller")
    pairs = system.get("coordination", [])
    scalings = {f["name"]: f for f in system.get("force_scaling", [])}
    rows = len(pairs) + 2  # a row per pair (velocity, force), positions and storage, tanks and passivity
    fig, axes = plt.subplots(rows, 2, figsize=(13, 3.4 * rows), sharex=True, squeeze=False)
    title = f"{sc.model}: {Path(sc.path).name}" + (f" - {sc.description}" if sc.description else "")
    fig.suptitle(title, fontsize=11)

    def virtual(name):
        return _controller_state_at_samples(log, controller, state0, name) if controller else None

    for i, pair in enumerate(pairs):
        label = pair["name"]
        truth_v, virt_v = pair["velocity"]
        ax = axes[i, 0]
        ax.plot(t, log[truth_v], label=f"{truth_v} ({label})", lw=1.0)
        if virt_v in names:  # a second measured port (a slave)
            ax.plot(t, log[virt_v], "--", label=virt_v, lw=1.0)
        elif (v := virtual(virt_v)) is not None:
            ax.plot(t, v, "--", label=f"{virt_v} (virtual)", lw=1.0)
        ax.set_ylabel("velocity [m/s]")
        ax.set_title(f"velocity co-ordination, {label} (cf. Figs. 5.6-5.7)", fontsize=9)
        ax.legend(fontsize=8)

        ax = axes[i, 1]
        f = scalings.get(label)
        if f:
            gain = _gain(result.gains, f["gain"])
            gain = math.nan if gain is None else gain
            label = f["gain"] if isinstance(f["gain"], str) else " ".join(f["gain"])
            ax.plot(t, log[f["actual"]], label=f"{f['actual']} (actuator)", lw=1.0)
            ax.plot(t, gain * log[f["reference"]], "--", label=f"{label} {f['reference']} (= {gain:g})", lw=1.0)
            ax.set_title(f"amplified force, {label} (cf. Figs. 5.8-5.9)", fontsize=9)
        else:  # a port without a scaling law (a slave): its actuator's force, the desired one, the environment's
            env = system["ports"].get(label, {}).get("environment", {}).get("force")
            for column, style, what in ((f"Fa_{label}", "-", "actuator"), (f"diag_Fad_{label}", "--", "desired"),
                                        (env, ":", "environment")):
                if column in names:
                    ax.plot(t, log[column], style, label=f"{column} ({what})", lw=1.0)
            ax.set_title(f"forces, {label}", fontsize=9)
        ax.set_ylabel("force [N]")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)

    ax = axes[len(pairs), 0]
    drawn = set()
    for pair in pairs:
        truth_x, virt_x = pair["position"]
        if truth_x not in drawn:
            ax.plot(t, 1e3 * log[truth_x], label=truth_x, lw=1.0)
            drawn.add(truth_x)
        xv = log[virt_x] if virt_x in names else virtual(virt_x)
        if xv is not None and virt_x not in drawn:
            ax.plot(t, 1e3 * xv, "--", label=virt_x, lw=1.0)
            drawn.add(virt_x)
        human = system["ports"].get(sc.human_port, {}).get("human", {})
        if pair["name"] == sc.human_port and human.get("intent") in names:
            ax.plot(t, 1e3 * log[human["intent"]], ":", label="intent", lw=1.0)
        wall = sc.walls.get(pair["name"])
        if wall:
            ax.axhline(1e3 * wall["position"], color="k", lw=0.8, label="wall")
        ax.set_ylabel("position [mm]")
        ax.legend(fontsize=8)

    ax = axes[len(pairs), 1]
    energy = system.get("energy", {})
    if "storage" in names and all(c["column"] in names for c in _columns(system.get("storage", []))):
        for c in _columns(system["storage"]):
            ax.plot(t, log[c["column"]], label=f"{c['column']} (plant)", lw=1.0)
        for term in energy.get("storage", []):
            if "kinetic" in term and f"diag_{term['kinetic']}" in names:
                ax.plot(t, 0.5 * result.gains.get(term["mass"], math.nan) * log[f"diag_{term['kinetic']}"] ** 2,
                        label=f"1/2 {term['mass']} {term['kinetic']}^2", lw=1.0)
            elif "diag" in term and f"diag_{term['diag']}" in names:
                ax.plot(t, log[f"diag_{term['diag']}"], label=term["diag"], lw=1.0)
        ax.plot(t, log["storage"], "k", label="S", lw=1.2)
    ax.set_ylabel("storage [J]")
    ax.legend(fontsize=8)

    ax = axes[len(pairs) + 1, 0]
    for term in energy.get("tank", []):
        if "diag" in term and f"diag_{term['diag']}" in names:
            ax.plot(t, log[f"diag_{term['diag']}"], label=f"{term['diag']} (flywheel)", lw=1.0)
    for key, style in ((energy.get("bounds", {}).get("low"), ":"), (energy.get("bounds", {}).get("high"), "--")):
        if key in result.gains:
            ax.axhline(result.gains[key], color="gray", ls=style, lw=0.8, label=key)
    ax.set_ylabel("flywheel energy [J]")
    ax.set_xlabel("t [s]")
    ax.legend(fontsize=8)

    ax = axes[len(pairs) + 1, 1]
    ax.plot(t, log["passivity_margin"], label="margin S(0)+E(0)+int s", lw=1.0)
    ax.plot(t, log["certificate"], label="g = E - D_acc", lw=1.0)
    ax.plot(t, log["accounting_error"], label="D_acc", lw=1.0)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_ylabel("energy [J]")
    ax.set_xlabel("t [s]")
    ax.set_title("passivity", fontsize=9)
    ax.legend(fontsize=8)

    fig.tight_layout(rect=(0, 0, 1, 1 - 0.35 / (3.4 * rows)))  # room for the title
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
