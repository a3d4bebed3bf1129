"""Cross-compile a model's float32 C for a Cortex-M4F, run it on QEMU, and report what it costs.

    report = firmware_report("hpa_iso")            # what `pneupass firmware hpa_iso` prints

Steps (each a function below):

1. **Golden vectors** (:func:`golden_inputs`, :func:`golden_case`): inputs over the operating
   envelope :data:`ENVELOPE`, or for the controller (vector ports) the inputs it saw in the
   model's closed-loop scenarios (:func:`closed_loop_log`), rounded to float32, evaluated by the
   *host double build* (``runtime.load(model, "double")``) and written as a C array file in the
   build folder.
2. **Build** (:func:`build`): the generated ``<model>_f32.c`` is compiled on its own with the
   Cortex-M4F flags :data:`TARGET_FLAGS` + :data:`OBJECT_FLAGS` (``-fstack-usage`` gives each
   function's frame, ``arm-none-eabi-size -A`` its text, ``arm-none-eabi-nm -u`` the symbols it
   needs), then linked with ``firmware/`` (startup, harness, linker script) and newlib's libm.
3. **Run** (:func:`run_qemu`): QEMU ``mps2-an386`` with ``-icount shift=0`` (one instruction per
   virtual nanosecond), semihosting for output and exit, always under a timeout.
4. **Report** (:func:`parse_harness`, :func:`firmware_report`): per function the largest error
   against the host double build, instructions per call, text and stack bytes; the object's
   undefined symbols; and the budgets of :data:`BUDGETS`, each with its limit and verdict.

Error measure (per output ``j`` of a function, per golden vector ``k``)::

    err_kj = |y_kj - ref_kj| / max(|ref_kj|, m_kj),      m_kj = res_kj / eps,   eps = 2^-23
    res_kj = sum_i max(|f_j(x_k + step_i) - ref_kj|, |f_j(x_k - step_i) - ref_kj|)

``ref`` is the host double build *at the float32-rounded inputs*, so the measure sees the float32
arithmetic, not the rounding of the inputs. ``res_kj`` is the output's resolution under float32
inputs: how far the exact (double) output moves when each input steps to its neighbouring float32
value (``step_i``, the float32 spacing at input ``i``), summed over the inputs. Divided by the
float32 spacing at 1 it is ``m_kj ~ sum_i |x_i df_j/dx_i|``: the magnitude of the terms the output is
made of. Where the output is well conditioned ``m`` is ``|ref|`` times its condition number
(of order 1) and ``err`` is about the plain relative error. Where it passes through zero or is a small difference of large terms (a force at balanced
pressures, a valve command near zero, a root's offset near its reference) no float32 evaluation
can be relatively accurate, and the error is relative to ``m`` instead (componentwise relative
error against the condition magnitude). Each function's report also gives
``resolution_steps = max |y - ref| / res``: the float32 error in units of the input resolution.
"""
from __future__ import annotations

import json
import math
import re
import shutil
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .build import STRICT_FLAGS
from .paths import GENERATED_DIR, PACKAGE_ROOT, PROJECT_ROOT

FIRMWARE_DIR = PACKAGE_ROOT / "firmware"
BUILD_ROOT = PROJECT_ROOT / "build" / "firmware"

TOOLS = ("arm-none-eabi-gcc", "arm-none-eabi-size", "arm-none-eabi-nm", "arm-none-eabi-objdump",
         "qemu-system-arm")
INSTALL_HINT = ("install the Cortex-M toolchain and emulator: "
                "apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm")

TARGET_FLAGS = ("-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16")
# -fno-math-errno: sqrtf/fabsf become single FPU instructions with no errno side effect.
# -Wdouble-promotion (an error with -Werror): any float promoted to double fails the build.
# -ffunction-sections: one section per function, so `size -A` gives each one's text.
OBJECT_FLAGS = STRICT_FLAGS + ("-fno-math-errno", "-Wdouble-promotion", "-ffunction-sections",
                               "-fdata-sections", "-fstack-usage")
# -Os, as firmware is usually built: the adiabatic controller's code is 16.3 KB at -O2 (at the
# 16 KB budget) and 13.7 KB at -Os, for 11 % more instructions (docs/embedding.md has both).
OPTIMISATION = "-Os"
MATH_HEADER = FIRMWARE_DIR / "pneupass_math.h"
HARNESS_SOURCES = ("startup.c", "harness.c")
LINKER_SCRIPT = FIRMWARE_DIR / "link.ld"
QEMU_MACHINE = "mps2-an386"
QEMU_TIMEOUT_S = 120.0

N_VECTORS = 512  # golden vectors per function
SEED = 20240605
TOLERANCE = 1e-4
FLOAT32_EPS = 2.0 ** -23  # spacing of float32 numbers at 1

BUDGETS = {
    "max_rel_error": TOLERANCE,  # every output of every function
    # text a controller firmware links: the generated functions of FIRMWARE_LINK_SET (or the whole
    # object for a model without a controller), the static helpers they call, and the libm code
    # the link takes (:func:`firmware_text`); the whole object is reported beside it
    "firmware_text_bytes": 16 * 1024,
    "stack_bytes": 1024,  # every function, -fstack-usage and measured on the target
    # instructions per call of the amplifier controller, by design process
    "controller_step_instructions": {"isothermal": 5000, "adiabatic": 10000},
}
# a family's own budgets replace those above (issue 10: the teleoperator of tele_plate4, one master
# and four slaves, within 20,000 instructions and 32 KB of text on a Cortex-M4F). Its stack: every
# actuator's values stay live across the other actuators' calls of the shared static helpers
# (derive/teleoperator.py), which spill them; tele_plate4 measures 1,036 B
FAMILY_BUDGETS = {
    "teleoperation": {"firmware_text_bytes": 32 * 1024, "stack_bytes": 1536,
                      "controller_step_instructions": {"isothermal": 20000, "adiabatic": 20000}},
    # issue 14: 18 % of a 1 kHz period at 168 MHz, 48 KB; three ports' values live across the helpers' calls
    "leg": {"firmware_text_bytes": 48 * 1024, "stack_bytes": 2048,
            "controller_step_instructions": {"isothermal": 30000, "adiabatic": 30000}},
}
CONTROLLER = "controller_step"
# What a controller firmware calls from the generated object: with --gc-sections (and the
# -ffunction-sections the object is built with) the other functions are not linked.
FIRMWARE_LINK_SET = ("controller_init", CONTROLLER)


class FirmwareError(RuntimeError):
    """Building or running the firmware failed; the message says which step and why."""


class FirmwareUsageError(FirmwareError):
    """An unknown model or function; the message lists the valid names."""


class ToolchainMissing(FirmwareError):
    """arm-none-eabi-gcc or qemu-system-arm is not installed."""


def missing_tools() -> list[str]:
    return [t for t in TOOLS if shutil.which(t) is None]


def require_toolchain() -> None:
    missing = missing_tools()
    if missing:
        raise ToolchainMissing(f"{', '.join(missing)} not found; {INSTALL_HINT}")


# ---- operating envelope -------------------------------------------------------------------

@dataclass(frozen=True)
class Rig:
    """The model-file numbers the envelope needs (read from ``models/<model>.toml``)."""

    stroke: float
    u_max: float
    Ps: float
    R: float
    gamma: float
    A1: float
    A2: float
    V_min: float
    V_max: float
    signal_range: tuple[float, float] = (0.0, 0.0)  # the valve command's signal (its map's breakpoints)

    @classmethod
    def from_manifest(cls, manifest: dict) -> "Rig":
        components = manifest["system"]["components"]  # the model's numbers, as derive/ wrote them
        kind = next(iter(manifest["system"]["actuator_kinds"]))  # the first actuator kind's envelope
        actuator = components["actuators"][kind]
        data = {"cylinder": actuator["cylinder"], "valve": actuator["valve"], "supply": components["supply"],
                "gas": components["gas"]}
        c = data["cylinder"]
        A1 = math.pi * c["bore"] ** 2 / 4
        A2 = math.pi * (c["bore"] ** 2 - c["rod"] ** 2) / 4
        stroke = c["stroke"]
        ends = (A1 * c["dead_length_1"], A1 * (c["dead_length_1"] + stroke),
                A2 * c["dead_length_2"], A2 * (c["dead_length_2"] + stroke))
        u_max = data["valve"]["u_max"]
        command = actuator.get("command", {"kind": "area"})
        signal = (min(command["signal"]), max(command["signal"])) if command["kind"] == "table" else (-u_max, u_max)
        return cls(stroke=stroke, u_max=u_max, Ps=data["supply"]["Ps"],
                   R=data["gas"]["R"], gamma=data["gas"]["gamma"], A1=A1, A2=A2,
                   V_min=min(ends), V_max=max(ends), signal_range=signal)


P_RANGE = (1.02e5, 6.0e5)  # Pa, absolute
T_RANGE = (250.0, 400.0)  # K
F_RANGE = (-300.0, 300.0)  # N
V_DOT_MAX = 1.0  # m/s, piston speed bound for velocities and volume rates
F_DOT_MAX = 1.0e4  # N/s, force rates: +-300 N at about 5 Hz


def _choked_flux_max(rig: Rig) -> float:
    """Largest |Psi| over the envelope (choked at the highest pressure, coldest gas), kg/(m^2 s)."""
    g = rig.gamma
    c1 = math.sqrt(g * (2 / (g + 1)) ** ((g + 1) / (g - 1)))
    return c1 * P_RANGE[1] / math.sqrt(rig.R * T_RANGE[0])


def envelope_range(name: str, unit: str, rig: Rig) -> tuple[float, float] | None:
    """``(low, high)`` of a scalar input over the operating envelope, chosen by its unit.

    Pa: 1.02-6 bar; K: 250-400 K; m: the stroke [0, L]; m^2: valve opening [-u_max, u_max];
    N: +-300 N; N/s: +-1e4 N/s; m/s: +-1 m/s; m^3: the chamber volumes over the stroke; m^3/s: +-A1 * 1 m/s;
    kg/s: +-u_max * Psi_max; kg: the chamber masses over pressure, volume and temperature.
    A valve command ``signal`` (any unit): the range of the model's command map.
    ``None`` for a unit without a rule (such a function is skipped with a note).
    """
    if name == "signal":
        return rig.signal_range
    if unit == "Pa":
        return P_RANGE
    if unit == "K":
        return T_RANGE
    if unit == "m":
        return (0.0, rig.stroke)
    if unit == "m^2":
        return (-rig.u_max, rig.u_max)
    if unit == "N":
        return F_RANGE
    if unit == "N/s":
        return (-F_DOT_MAX, F_DOT_MAX)
    if unit == "m/s":
        return (-V_DOT_MAX, V_DOT_MAX)
    if unit == "m^3":
        return (rig.V_min, rig.V_max)
    if unit == "m^3/s":
        return (-rig.A1 * V_DOT_MAX, rig.A1 * V_DOT_MAX)
    if unit == "kg/s":
        q = rig.u_max * _choked_flux_max(rig)
        return (-q, q)
    if unit == "kg":
        return (P_RANGE[0] * rig.V_min / (rig.R * T_RANGE[1]), P_RANGE[1] * rig.V_max / (rig.R * T_RANGE[0]))
    return None


ENVELOPE = {
    "Pa": "1.02e5-6e5", "K": "250-400", "m": "[0, stroke]", "m^2": "[-u_max, u_max]", "N": "+-300",
    "N/s": "+-1e4",
    "m/s": "+-1", "m^3": "chamber volumes over the stroke", "m^3/s": "+-A1 * 1 m/s",
    "kg/s": "+-u_max * Psi_max", "kg": "chamber masses over P, V, T", "signal": "the command map's breakpoints",
}


def closed_loop_log(model: str, generated_dir: Path = GENERATED_DIR, scenarios=None) -> dict[str, np.ndarray] | None:
    """Every input the controller saw in closed loop on the truth plant, one row per control step.

    Runs each of the model's scenarios (``scenarios/*.toml`` naming ``model``: free motion and hard
    contact) with :func:`runtime.simulate.simulate` (host double build, sensor noise and all) and
    returns ``{"state", "meas", "params"}``: the controller state before each ``controller_step``
    call, the measurement and the gains of that call, the scenarios one after the other. ``None``
    when the model has no controller or no scenario. ``scenarios``: validated scenarios to run
    instead (a model outside models/, e.g. bench/tele_scaling.py's).
    """
    from .paths import SCENARIOS_DIR
    from .scenarios import load_scenario
    from .simulate import simulate

    if CONTROLLER not in {f["name"] for f in _manifest(model, generated_dir)["functions"]}:
        return None
    if scenarios is None:
        scenarios = [sc for sc in (load_scenario(p) for p in sorted(Path(SCENARIOS_DIR).glob("*.toml")))
                     if sc.model == model]
    if not scenarios:
        return None
    parts: dict[str, list[np.ndarray]] = {"state": [], "meas": [], "params": []}
    for sc in scenarios:
        result = simulate(sc, progress=False, generated_dir=Path(generated_dir))
        log, ctrl = result.log, result.extra["controller"]
        after = np.column_stack([log[f"state_{n}"] for n in ctrl.state_names])
        parts["state"].append(np.vstack([result.extra["controller_init_state"], after[:-1]]))
        parts["meas"].append(np.column_stack([log[f"meas_{n}"] for n in ctrl.meas_names]))
        parts["params"].append(np.tile(ctrl.params, (len(log), 1)))
    return {k: np.vstack(v) for k, v in parts.items()}


def trajectory_inputs(function: dict, log: dict[str, np.ndarray] | None, n: int = N_VECTORS) -> np.ndarray:
    """``n`` rows of a closed-loop log, evenly spaced, as the inputs of ``function`` (float32 values).

    Each input port is taken from the log column of the same name, or from the port's defaults.
    Raises :class:`ValueError` naming a port that neither provides.
    """
    rows = None if log is None else next(iter(log.values())).shape[0]
    take = None if rows is None else np.linspace(0, rows - 1, min(n, rows)).round().astype(int)
    columns = []
    for p in function["inputs"]:
        size = p["shape"][0]
        if log is not None and p["name"] in log and log[p["name"]].shape[1] == size:
            columns.append(log[p["name"]][take])
        elif "defaults" in p and take is not None:
            columns.append(np.tile(np.asarray(p["defaults"], dtype=float), (take.size, 1)))
        else:
            why = "no closed-loop log for this model" if log is None else "the closed-loop log has no such column"
            raise ValueError(f"input '{p['name']}' is a vector of {size} ({p['unit']}): its golden values "
                             f"come from a closed-loop trajectory, and {why}")
    return np.hstack(columns).astype(np.float32).astype(np.float64)


def golden_inputs(function: dict, rig: Rig, n: int = N_VECTORS, seed: int = SEED,
                  log: dict[str, np.ndarray] | None = None) -> np.ndarray:
    """``n`` input vectors (float32-representable doubles, shape ``(n, n_in)``) over the envelope.

    A function with a vector input (a controller) is replayed from the closed-loop ``log``
    (:func:`trajectory_inputs`). For scalar inputs:

    Half are uniform in the box of :func:`envelope_range`; the rest are the places where outputs
    are ill-conditioned or change branch: every corner of the box (as many as fit), signed inputs
    at exactly 0, and all pressures equal to the first one up to a relative gap of 0 or
    +-10^-7..10^-2 (equal-pressure flow, the laminar valve region, balanced forces).
    Raises :class:`ValueError` naming an input that is a vector or has no envelope rule.
    """
    ports = function["inputs"]
    if any(p["shape"][0] != 1 for p in ports):
        return trajectory_inputs(function, log, n)
    ranges = []
    for p in ports:
        r = envelope_range(p["name"], p["unit"], rig)
        if r is None:
            raise ValueError(f"input '{p['name']}' has unit '{p['unit']}', for which the envelope has no range")
        ranges.append(r)
    lo = np.array([r[0] for r in ranges])
    hi = np.array([r[1] for r in ranges])
    rng = np.random.default_rng(seed)
    m = len(ports)
    x = lo + (hi - lo) * rng.random((n, m))
    k = n // 2
    corners = min(2 ** m, n // 8)
    for i in range(corners):
        bits = [(i >> b) & 1 for b in range(m)]
        x[k + i] = np.where(bits, hi, lo)
    k += corners
    signed = [j for j in range(m) if lo[j] < 0 < hi[j]]
    zeros = n // 8 if signed else 0
    for i in range(zeros):
        x[k + i, signed[i % len(signed)]] = 0.0
    k += zeros
    pressures = [j for j in range(m) if ports[j]["unit"] == "Pa"]
    if len(pressures) >= 2:
        gaps = 10.0 ** rng.uniform(-7, -2, n - k) * rng.choice([-1.0, 1.0], n - k)
        gaps[::8] = 0.0
        for i, gap in zip(range(k, n), gaps):
            base = min(x[i, pressures[0]], P_RANGE[1] / (1 + abs(gap)))
            base = max(base, P_RANGE[0] / (1 - min(abs(gap), 0.5)))
            x[i, pressures[0]] = base
            for j in pressures[1:]:
                x[i, j] = base * (1 + gap * rng.choice([-1.0, 1.0]))
    return np.asarray(x, dtype=np.float32).astype(np.float64)


@dataclass
class GoldenCase:
    name: str
    c_name: str
    n_in: int
    n_out: int
    output_names: list[str]
    inputs: np.ndarray  # (n, n_in) float32-representable
    expected: np.ndarray  # (n, n_out) double, from the host double build
    resolution: np.ndarray  # (n, n_out) res_kj of the module doc

    @property
    def floor(self) -> np.ndarray:
        """``m = res / eps`` (module doc): the magnitude the error is relative to where ``|ref|`` is smaller."""
        return self.resolution / FLOAT32_EPS


def float32_resolution(call, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``res`` of the module doc at one input vector ``x`` with output ``y = call(x)``."""
    x32 = x.astype(np.float32)
    res = np.zeros_like(y)
    for i in range(x.size):
        up = np.nextafter(x32[i], np.float32(np.inf))
        down = np.nextafter(x32[i], np.float32(-np.inf))
        moved = []
        for neighbour in (up, down):
            xx = x.copy()
            xx[i] = float(neighbour)
            moved.append(np.abs(call(xx) - y))
        res += np.maximum(*moved)
    return res


def golden_case(model: str, function: dict, rig: Rig, symbol: str, n: int = N_VECTORS,
                generated_dir: Path = GENERATED_DIR, log: dict[str, np.ndarray] | None = None) -> GoldenCase:
    """Golden inputs for one manifest function, the host double build's outputs and their resolution."""
    from .library import load

    x = golden_inputs(function, rig, n, log=log)
    b = load(model, "double", generated_dir)[function["name"]].bind()

    def call(v):
        b.input[:] = v
        return b().copy()

    y = np.array([call(v) for v in x])
    if not np.all(np.isfinite(y)):
        bad = int(np.argwhere(~np.isfinite(y))[0][0])
        raise FirmwareError(f"{model}.{function['name']}: host double result not finite at {x[bad].tolist()}")
    res = np.array([float32_resolution(call, v, r) for v, r in zip(x, y)])
    res[~np.isfinite(res)] = np.finfo(np.float32).max  # a neighbour off the function's domain
    names = []
    for p in function["outputs"]:
        names.extend([p["name"]] if p["shape"][0] == 1 else
                     [f"{p['name']}[{e}]" for e in (p.get("elements") or range(p["shape"][0]))])
    return GoldenCase(function["name"], symbol, function["n_in"], function["n_out"], names, x, y, res)


def _c_float(v: float) -> str:
    """Exact C99 hex literal of a float32 value."""
    f = float(np.float32(v))
    if not math.isfinite(f):
        raise FirmwareError(f"non-finite golden value {v}")
    return f.hex() + "f"


def _c_array(kind: str, name: str, values: np.ndarray) -> str:
    flat = np.asarray(values, dtype=np.float64).reshape(-1)
    rows = [", ".join(_c_float(v) for v in flat[i:i + 6]) for i in range(0, flat.size, 6)]
    return f"{kind} {name}[{flat.size}] = {{\n  " + ",\n  ".join(rows) + "\n};\n"


def golden_source(model: str, header: str, cases: list[GoldenCase]) -> str:
    """The C file of golden vectors and the case table the harness runs."""
    parts = [f"/* Golden vectors for model '{model}': inputs over the operating envelope and the host\n"
             f" * double build's outputs at them. Written by runtime/firmware.py; not committed. */\n",
             '#include "harness.h"\n', f'#include "{header}"\n\n']
    table = []
    for c in cases:
        parts.append(_c_array("static const float", f"{c.name}_inputs", c.inputs))
        parts.append(_c_array("static const float", f"{c.name}_expected", c.expected))
        parts.append(_c_array("static const float", f"{c.name}_floor", np.minimum(c.floor, np.finfo(np.float32).max)))
        parts.append(f"static float {c.name}_outputs[{c.expected.size}];\n\n")
        table.append(f'  {{"{c.name}", {c.c_name}, {c.n_in}u, {c.n_out}u, {c.inputs.shape[0]}u, '
                     f"{c.name}_inputs, {c.name}_expected, {c.name}_floor, {c.name}_outputs}}")
    parts.append("const struct pneupass_case pneupass_cases[] = {\n" + ",\n".join(table) + "\n};\n")
    parts.append(f"const unsigned pneupass_n_cases = {len(cases)}u;\n")
    return "".join(parts)


# ---- build --------------------------------------------------------------------------------

@dataclass
class Build:
    folder: Path
    object_file: Path
    elf: Path
    c_names: dict[str, str]  # function -> C symbol
    skipped: dict[str, str] = field(default_factory=dict)  # function -> why it has no golden vectors
    cases: list[GoldenCase] = field(default_factory=list)


def _run(cmd: list[str], what: str, cwd: Path | None = None) -> str:
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    if proc.returncode != 0:
        raise FirmwareError(f"{what} failed:\n{' '.join(cmd)}\n{proc.stdout}{proc.stderr}")
    return proc.stdout


def _manifest(model: str, generated_dir: Path = GENERATED_DIR) -> dict:
    path = Path(generated_dir) / model / "manifest.json"
    if not path.exists():
        have = sorted(p.parent.name for p in Path(generated_dir).glob("*/manifest.json"))
        raise FirmwareUsageError(f"unknown model '{model}'; generated models are: {', '.join(have) or 'none'}")
    return json.loads(path.read_text())


def embedded_functions(manifest: dict) -> list[dict]:
    """The manifest functions emitted in the float flavour (simulation-only ones, like the truth
    plant, are double-only and never part of a firmware)."""
    return [f for f in manifest["functions"] if "float" in f.get("emitted_in", {"float": None})]


def float_symbol(manifest: dict, function: dict) -> str:
    where = function.get("emitted_in", {}).get("float")
    return where["symbol"] if where else manifest["flavours"]["float"]["prefix"] + function["name"]


def select_functions(manifest: dict, names: list[str] | None) -> list[dict]:
    """The manifest entries of ``names`` (every embedded function when empty), in manifest order."""
    by_name = {f["name"]: f for f in embedded_functions(manifest)}
    if not names:
        return list(by_name.values())
    everything = {f["name"] for f in manifest["functions"]}
    for n in names:
        if n in everything and n not in by_name:
            raise FirmwareUsageError(f"{manifest['model']}.{n} is simulation-only (no float32 build); "
                                     f"firmware functions are: {', '.join(by_name)}")
        if n not in by_name:
            raise FirmwareUsageError(f"model '{manifest['model']}' has no function '{n}'; functions are: "
                                     + ", ".join(by_name))
    return [by_name[n] for n in by_name if n in names]


def build(model: str, functions: list[str] | None = None, folder: Path | None = None,
          n_vectors: int = N_VECTORS, math_header: bool = True, generated_dir: Path = GENERATED_DIR,
          optimisation: str = OPTIMISATION, scenarios=None) -> Build:
    """Golden file, generated object and harness ELF for ``model`` in ``folder``.

    ``math_header`` force-includes ``firmware/pneupass_math.h`` into the generated object (the
    default and the recommended firmware build); ``False`` builds against plain newlib.
    """
    manifest = _manifest(model, generated_dir)
    chosen = select_functions(manifest, functions)  # usage errors first, toolchain or not
    require_toolchain()
    files = manifest["flavours"]["float"]
    src_dir = Path(generated_dir).resolve() / model
    folder = Path(folder) if folder else BUILD_ROOT / model
    folder.mkdir(parents=True, exist_ok=True)
    rig = Rig.from_manifest(manifest)

    out = Build(folder, folder / (Path(files["c"]).stem + ".o"), folder / "harness.elf",
                {f["name"]: float_symbol(manifest, f) for f in embedded_functions(manifest)})
    needs_log = any(p["shape"][0] != 1 for f in chosen for p in f["inputs"])
    log = closed_loop_log(model, generated_dir, scenarios) if needs_log else None
    for f in chosen:
        try:
            out.cases.append(golden_case(model, f, rig, out.c_names[f["name"]], n_vectors, generated_dir, log))
        except ValueError as exc:
            out.skipped[f["name"]] = str(exc)
    (folder / "golden.c").write_text(golden_source(model, files["h"], out.cases))

    gcc = "arm-none-eabi-gcc"
    include = ["-include", str(MATH_HEADER)] if math_header else []
    _run([gcc, *TARGET_FLAGS, optimisation, *OBJECT_FLAGS, *include, f"-I{src_dir}", "-c", str(src_dir / files["c"]),
          "-o", str(out.object_file)], f"cross-compiling {files['c']}", cwd=folder)
    objects = [out.object_file]
    harness_flags = [*TARGET_FLAGS, *STRICT_FLAGS, "-O2", "-Wdouble-promotion", f"-I{FIRMWARE_DIR}",
                     f"-I{src_dir}"] + ([] if math_header else ["-DPNEUPASS_NEWLIB_ERRNO"])
    for name, src in [(Path(s).stem, FIRMWARE_DIR / s) for s in HARNESS_SOURCES] + [("golden", folder / "golden.c")]:
        obj = folder / f"{name}.o"
        _run([gcc, *harness_flags, "-c", str(src), "-o", str(obj)], f"compiling {src.name}", cwd=folder)
        objects.append(obj)
    _run([gcc, *TARGET_FLAGS, "-nostartfiles", "-T", str(LINKER_SCRIPT), "-Wl,--gc-sections",
          f"-Wl,-Map={folder / 'harness.map'}", *map(str, objects), "-Wl,--start-group", "-lm", "-lc",
          "-lgcc", "-Wl,--end-group", "-o", str(out.elf)], "linking the harness", cwd=folder)
    return out


# ---- sizes, stack, symbols ----------------------------------------------------------------

def section_sizes(obj: Path) -> dict[str, int]:
    """``{section: bytes}`` from ``arm-none-eabi-size -A``."""
    sizes = {}
    for line in _run(["arm-none-eabi-size", "-A", str(obj)], "arm-none-eabi-size").splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].startswith(".") and parts[1].isdigit():
            sizes[parts[0]] = int(parts[1])
    return sizes


def object_totals(obj: Path) -> dict[str, int]:
    """text, data and bss bytes of an object (``arm-none-eabi-size``, Berkeley format)."""
    lines = _run(["arm-none-eabi-size", str(obj)], "arm-none-eabi-size").splitlines()
    text, data, bss = (int(v) for v in lines[1].split()[:3])
    return {"text_bytes": text, "data_bytes": data, "bss_bytes": bss}


def function_text_bytes(sizes: dict[str, int], c_name: str) -> int:
    """Code and read-only data of one function (its own sections under -ffunction-sections), with
    the clones GCC makes of it (``.text.<name>.isra.0``, ``.constprop.0``, ``.part.0``)."""
    return sum(v for k, v in sizes.items()
               if k in (f".text.{c_name}", f".rodata.{c_name}") or k.startswith((f".rodata.{c_name}.",
                                                                                  f".text.{c_name}.")))


def stack_usage(su_file: Path) -> dict[str, tuple[int, str]]:
    """``{function: (bytes, qualifier)}`` from a ``-fstack-usage`` file."""
    out = {}
    for line in su_file.read_text().splitlines():
        where, size, qualifier = line.rsplit("\t", 2)
        out[where.rsplit(":", 1)[1]] = (int(size), qualifier)
    return out


def function_instructions(elf: Path, symbol: str) -> int:
    """Number of instructions (literal-pool words excluded) in the disassembly of a function of ``elf``."""
    text = _run(["arm-none-eabi-objdump", "-d", "--no-show-raw-insn", str(elf)], "arm-none-eabi-objdump")
    m = re.search(rf"<{symbol}>:\n((?:\s+[0-9a-f]+:\t.*\n)+)", text)
    if m is None:
        raise FirmwareError(f"{symbol} not found in the disassembly of {elf.name}")
    lines = m.group(1).strip().splitlines()
    return sum(1 for line in lines if not line.split("\t")[1].startswith("."))  # not literal-pool data


_MAP_SECTION = re.compile(r"^ \.(?:text|rodata)\S*\s+0x[0-9a-f]+\s+0x([0-9a-f]+)\s+\S*/(lib\w+\.a)\((\S+)\)$",
                          re.MULTILINE)


def library_code(map_file: Path) -> dict[str, dict]:
    """Code and constants the link took from each library: ``{"libm.a": {"bytes": n, "members": [...]}}``."""
    out: dict[str, dict] = {}
    for size, lib, member in _MAP_SECTION.findall(map_file.read_text()):
        entry = out.setdefault(lib, {"bytes": 0, "members": []})
        entry["bytes"] += int(size, 16)
        if member not in entry["members"]:
            entry["members"].append(member)
    return out


def undefined_symbols(obj: Path) -> list[str]:
    return sorted(_run(["arm-none-eabi-nm", "-u", str(obj)], "arm-none-eabi-nm").split()[1::2])


def elf_symbols(elf: Path) -> list[str]:
    return [line.split()[-1] for line in _run(["arm-none-eabi-nm", str(elf)], "arm-none-eabi-nm").splitlines()]


def double_precision_symbols(symbols: list[str]) -> list[str]:
    """Symbols that mean double-precision work: soft-float double helpers and libm's double functions."""
    math_names = {"exp", "log", "expm1", "log1p", "pow", "sqrt", "sin", "cos", "tan", "tanh", "atan2",
                  "fabs", "fmin", "fmax", "copysign", "floor", "ceil", "fmod", "asin", "acos", "atan",
                  "sinh", "cosh", "cbrt", "hypot", "round", "trunc", "exp2", "log2", "log10"}
    return [s for s in symbols if s.startswith("__aeabi_d") or s in math_names]


# ---- run and parse -------------------------------------------------------------------------

def qemu_command(elf: Path) -> list[str]:
    return ["qemu-system-arm", "-M", QEMU_MACHINE, "-nographic", "-monitor", "none", "-serial", "none",
            "-semihosting-config", "enable=on,target=native", "-icount", "shift=0", "-kernel", str(elf)]


def run_qemu(elf: Path, timeout: float = QEMU_TIMEOUT_S) -> tuple[int, str]:
    """Exit code and console output of the harness; a hang is killed after ``timeout`` seconds."""
    try:
        proc = subprocess.run(qemu_command(elf), capture_output=True, text=True, timeout=timeout,
                              stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired as exc:
        raise FirmwareError(f"QEMU did not finish within {timeout:g} s: {' '.join(qemu_command(elf))}") from exc
    return proc.returncode, proc.stdout + proc.stderr


_FIELD = re.compile(r"(\w+)=(\S+)")


def _bits_to_float(text: str) -> float:
    return float(np.array([int(text, 16)], dtype=np.uint32).view(np.float32)[0])


@dataclass
class HarnessCase:
    vectors: int = 0
    repeats: int = 0
    outputs: list[list[float]] = field(default_factory=list)
    ticks: int = 0  # R calls on every vector, one measurement
    noop_ticks: int = 0  # the same loop calling the no-op function
    calls: int = 0
    ticks_max: int = 0  # the slowest vector's R calls
    noop_ticks_max: int = 0  # R calls of the no-op
    stack_bytes: int = 0
    target_error: float = math.nan


@dataclass
class HarnessRun:
    instructions_per_tick: float
    cases: dict[str, HarnessCase]
    failures: int


def parse_harness(text: str) -> HarnessRun:
    """The harness's console records (see firmware/harness.c) as numbers."""
    lines = text.splitlines()
    if not lines or lines[0].strip() != "pneupass-harness 1":
        raise FirmwareError("harness output does not start with 'pneupass-harness 1':\n" + text[:2000])
    cases: dict[str, HarnessCase] = {}
    current = None
    ipt = math.nan
    failures = None
    for line in lines[1:]:
        head, _, rest = line.partition(" ")
        fields = dict(_FIELD.findall(rest))
        if head == "calibration":
            loops, t1, t2 = int(fields["loops"]), int(fields["ticks_single"]), int(fields["ticks_double"])
            ipt = 2 * loops / (t2 - t1)  # the longer loop runs `loops` more two-instruction iterations
        elif head == "case":
            current = cases[rest.split()[0]] = HarnessCase(int(fields["vectors"]), int(fields["repeats"]))
        elif head == "y":
            words = rest.split()
            current.outputs.append([_bits_to_float(w) for w in words[1:]])
        elif head == "time":
            c = cases[rest.split()[0]]
            c.ticks, c.noop_ticks, c.calls = int(fields["ticks"]), int(fields["noop_ticks"]), int(fields["calls"])
            c.ticks_max, c.noop_ticks_max = int(fields["ticks_max"]), int(fields["noop_ticks_max"])
        elif head == "stack":
            cases[rest.split()[0]].stack_bytes = int(fields["bytes"])
        elif head == "error":
            cases[rest.split()[0]].target_error = _bits_to_float(fields["max"])
        elif head == "done":
            failures = int(fields["failures"])
        elif head == "fault":
            raise FirmwareError(f"the harness faulted: {line}")
    if failures is None:
        raise FirmwareError("harness output ended without 'done':\n" + text[-2000:])
    return HarnessRun(ipt, cases, failures)


def error_matrix(case: GoldenCase, outputs: np.ndarray) -> np.ndarray:
    """``err_kj`` of the module doc (0 where output and reference agree exactly, NaN for a NaN output)."""
    diff = np.abs(outputs - case.expected)
    floor = np.maximum(np.abs(case.expected), case.floor)
    with np.errstate(divide="ignore", invalid="ignore"):
        err = np.where(diff == 0, 0.0, diff / floor)
    return np.where(np.isnan(outputs), np.nan, err)


def relative_errors(case: GoldenCase, outputs: np.ndarray) -> np.ndarray:
    """``max_k err_kj`` per output ``j`` (NaN if any output is NaN)."""
    err = error_matrix(case, outputs)
    return np.where(np.isnan(err).any(axis=0), np.nan, np.nanmax(err, axis=0))


def resolution_steps(case: GoldenCase, outputs: np.ndarray) -> float:
    """``max |y - ref| / res`` over the vectors where they differ: the error in input-resolution units."""
    diff = np.abs(outputs - case.expected)
    with np.errstate(divide="ignore", invalid="ignore"):
        steps = np.where(diff == 0, 0.0, diff / case.resolution)
    return float(np.max(steps)) if steps.size else 0.0


# ---- report -------------------------------------------------------------------------------

def firmware_report(model: str, functions: list[str] | None = None, folder: Path | None = None,
                    n_vectors: int = N_VECTORS, math_header: bool = True,
                    timeout: float = QEMU_TIMEOUT_S, generated_dir: Path = GENERATED_DIR,
                    optimisation: str = OPTIMISATION, scenarios=None) -> dict:
    """Build, run and measure; the JSON object ``pneupass firmware`` prints (``scenarios``: see
    :func:`closed_loop_log`)."""
    b = build(model, functions, folder, n_vectors, math_header, generated_dir, optimisation, scenarios)
    code, text = run_qemu(b.elf, timeout)
    run = parse_harness(text)
    if code != run.failures:
        raise FirmwareError(f"QEMU exit code {code} but the harness reported {run.failures} failures")
    if not (abs(run.instructions_per_tick - round(run.instructions_per_tick)) < 1e-3 * run.instructions_per_tick):
        raise FirmwareError(f"SysTick calibration gave {run.instructions_per_tick:.4f} instructions per tick, "
                            "not an integer: is QEMU running with -icount shift=0?")
    ipt = float(round(run.instructions_per_tick))
    noop_instructions = function_instructions(b.elf, "noop_function")
    sizes = section_sizes(b.object_file)
    su = stack_usage(b.object_file.with_suffix(".su"))
    undefined = undefined_symbols(b.object_file)
    manifest = _manifest(model, generated_dir)

    report_functions = {}
    for case in b.cases:
        h = run.cases.get(case.name)
        if h is None or len(h.outputs) != case.inputs.shape[0]:
            raise FirmwareError(f"{model}.{case.name}: harness output incomplete")
        y = np.array(h.outputs, dtype=np.float64)
        errors = relative_errors(case, y)
        # instructions inside the function: the loop's extra ticks over the no-op loop, plus the
        # no-op's own instructions (its call and return are in both)
        mean = (h.ticks - h.noop_ticks) * ipt / h.calls + noop_instructions
        slowest = (h.ticks_max - h.noop_ticks_max) * ipt / h.repeats + noop_instructions
        report_functions[case.name] = {
            "max_rel_error": _finite_or_none(float(np.max(errors))),
            "instructions_per_call": round(mean, 1),
            "instructions_max": round(slowest),
            "text_bytes": function_text_bytes(sizes, case.c_name),
            "stack_bytes": su[case.c_name][0],
            "stack_bytes_measured": h.stack_bytes,
            "vectors": h.vectors,
            "errors": {n: _finite_or_none(float(e)) for n, e in zip(case.output_names, errors)},
            "resolution_steps": _finite_or_none(resolution_steps(case, y)),
            "target_max_rel_error": _finite_or_none(h.target_error),
        }
    totals = object_totals(b.object_file)
    report = {
        "model": model,
        "functions": report_functions,
        "undefined_symbols": undefined,
        "skipped": b.skipped,
        "build_folder": str(b.folder),
        "object": {"file": b.object_file.name, **totals,
                   "text_bytes_all_functions": {f: function_text_bytes(sizes, c) for f, c in b.c_names.items()},
                   "helpers": {f["name"]: f["emitted_in"]["float"].get("helpers", [])
                               for f in embedded_functions(manifest)},
                   "helper_text_bytes": {h: function_text_bytes(sizes, h) for f in embedded_functions(manifest)
                                         for h in f["emitted_in"]["float"].get("helpers", [])},
                   "stack_bytes_all_functions": {f: su[c][0] for f, c in b.c_names.items() if c in su},
                   "firmware_link_set": [f for f in FIRMWARE_LINK_SET if f in b.c_names]
                   if CONTROLLER in b.c_names else []},
        "linked_libraries": library_code(b.folder / "harness.map"),
        "linked_double_helpers": sorted(s for s in elf_symbols(b.elf) if s.startswith("__aeabi_d")),
        "target": {"cpu": "cortex-m4f", "flags": [*TARGET_FLAGS, optimisation, *OBJECT_FLAGS],
                   "math_header": math_header, "qemu": f"{QEMU_MACHINE} -icount shift=0",
                   "instructions_per_systick_tick": ipt},
        "envelope": {**ENVELOPE, "controller": "closed loops of the model's scenarios (runtime.simulate)"},
        "error_measure": "max |y - ref| / max(|ref|, res / 2^-23); ref = host double build at the float32 "
                         "inputs, res = its change when each input steps to a neighbouring float32 value",
    }
    report["budgets"] = check_budgets(report, manifest["design_process"], manifest.get("family", "amplifier"))
    return report


def _finite_or_none(v: float):
    return v if math.isfinite(v) else None


def check_budgets(report: dict, design_process: str, family: str = "amplifier") -> dict:
    """Each budget of :data:`BUDGETS` (or the family's :data:`FAMILY_BUDGETS`) with its limit, the
    measured value and ``ok``."""
    BUDGETS = {**globals()["BUDGETS"], **FAMILY_BUDGETS.get(family, {})}  # noqa: N806
    out = {}
    fns = report["functions"]
    errs = [f["max_rel_error"] for f in fns.values()]
    worst = None if any(e is None for e in errs) else max(errs, default=0.0)
    out["max_rel_error"] = {"limit": BUDGETS["max_rel_error"], "value": worst,
                            "ok": worst is not None and worst <= BUDGETS["max_rel_error"]}
    text = firmware_text(report)
    out["firmware_text_bytes"] = {"limit": BUDGETS["firmware_text_bytes"], "value": sum(text.values()),
                                  "functions": report["object"]["firmware_link_set"] or "all", "parts": text,
                                  "ok": sum(text.values()) <= BUDGETS["firmware_text_bytes"]}
    stack = max([f["stack_bytes"] for f in fns.values()] + [f["stack_bytes_measured"] for f in fns.values()]
                + list(report["object"]["stack_bytes_all_functions"].values()), default=0)
    out["stack_bytes"] = {"limit": BUDGETS["stack_bytes"], "value": stack, "ok": stack <= BUDGETS["stack_bytes"]}
    doubles = double_precision_symbols(report["undefined_symbols"])
    out["no_double_symbols"] = {"limit": [], "value": doubles, "ok": not doubles}
    if CONTROLLER in fns:
        limit = BUDGETS["controller_step_instructions"][design_process]
        n = fns[CONTROLLER]["instructions_max"]
        out["controller_step_instructions"] = {"limit": limit, "value": n, "ok": n <= limit}
    return out


def firmware_text(report: dict) -> dict[str, int]:
    """Bytes of text a controller firmware links, by part: ``functions`` (FIRMWARE_LINK_SET's own
    sections, or the whole object without a controller), ``helpers`` (the static functions they
    call, e.g. the shared Halley step of the adiabatic roots) and ``libm`` (the libm members the
    harness link took, every one that some function of the object needs: at least what the
    controller needs, exactly that when, as for the amplifiers, the controller calls every libm
    function the object uses)."""
    obj = report["object"]
    linked = obj["firmware_link_set"]
    if linked:
        functions = sum(obj["text_bytes_all_functions"][f] for f in linked)
        helpers = {h for f in linked for h in obj.get("helpers", {}).get(f, [])}
        helper_bytes = sum(obj.get("helper_text_bytes", {}).get(h, 0) for h in helpers)
    else:
        functions, helper_bytes = obj["text_bytes"], 0  # the object's text includes its helpers
    libm = report.get("linked_libraries", {}).get("libm.a", {}).get("bytes", 0)
    return {"functions": functions, "helpers": helper_bytes, "libm": libm}


def budgets_met(report: dict) -> bool:
    return all(b["ok"] for b in report["budgets"].values())
