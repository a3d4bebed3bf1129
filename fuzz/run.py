"""Fuzz every model's generated controller_step; run the closed loop under ASan + UBSan and valgrind.

    .venv/bin/python fuzz/run.py                         # make fuzz: 1e6 calls per model and flavour
    .venv/bin/python fuzz/run.py --calls 100000 --loop-duration 1   # what tests/test_fuzz.py runs

1. **Fuzz** (fuzz/fuzz_controller.c): for each model and flavour (double, float32) a harness
   compiled with ``-fsanitize=address,undefined -fno-sanitize-recover=all`` calls controller_step
   ``--calls`` times from valid closed-loop points (recorded here from runtime.simulate runs of the
   model's random scenarios) with NaN, +-Inf, denormals, huge, out-of-range and bit-flipped values in
   the measurements, parameters and state; it counts non-finite outputs, open valves on bad
   measurements or corrupted states, missed status bits and latched states (all must be 0).
2. **Closed loop** (fuzz/closed_loop_driver.c): the generated controller_step and plant_step in
   runtime/closed_loop.c's loop, fed exactly what runtime.simulate feeds it for the model's wall
   scenario, built once with ASan + UBSan and once plain for ``valgrind --tool=memcheck``; 0 reports,
   and the logs equal the runtime's bit for bit.

Prints one JSON report (the last stdout line); exit 1 if anything failed. The layout of each
model's vectors comes from its manifest; nothing here is specific to one machine except
FAMILY_LIMITS, the magnitudes beyond every accepted measurement, state and parameter value of a
controller family (from its derive module's ranges).
"""
from __future__ import annotations

import argparse
import hashlib
import inspect
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from runtime import closed_loop as _closed_loop  # noqa: E402
from runtime.paths import GENERATED_DIR, SCENARIOS_DIR  # noqa: E402
from runtime.scenarios import RANDOM_KINDS, load_scenario, random_scenario, read_manifest  # noqa: E402
from runtime.simulate import simulate  # noqa: E402

HERE = Path(__file__).resolve().parent
BUILD = ROOT / "build" / "fuzz"
SANITIZE = ("-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer")
CFLAGS = ("-std=c99", "-Wall", "-Wextra", "-g", "-O1", "-ffp-contract=off")
SEGMENT = 8  # consecutive control steps per recorded segment (one fuzz sequence)
# beyond these magnitudes a value is outside every accepted measurement / state / parameter of the
# family (derive/hpa.py: measurements within 1e7, state within 1e12, parameters within 1e12)
FAMILY_LIMITS = {"amplifier": {"meas": 1e8, "state": 1e13, "param": 1e13},
                 # derive/metering.py: hpa.py's ranges, the supply pressure within 1e7 Pa, its own gains within 1e7
                 "metering": {"meas": 1e8, "state": 1e13, "param": 1e13}}
FLAVOURS = {"double": ("double", "", "DBL"), "float32": ("float", "_f32", "FLT")}
SAN_ENV = {"ASAN_OPTIONS": "detect_leaks=1:halt_on_error=1:abort_on_error=0",
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}


def models() -> list[str]:
    return sorted(p.parent.name for p in GENERATED_DIR.glob("*/manifest.json"))


def _function(manifest: dict, name: str) -> dict:
    return next(f for f in manifest["functions"] if f["name"] == name)


def _ports(ports: list[dict]) -> dict[str, dict]:
    return {p["name"]: p for p in ports}


def controller_layout(manifest: dict) -> dict:
    f = _function(manifest, "controller_step")
    ins, outs = _ports(f["inputs"]), _ports(f["outputs"])
    status = outs["diag"]["elements"].index("status")
    return {"n_in": f["n_in"], "n_out": f["n_out"],
            "state": ins["state"]["offset"], "n_state": ins["state"]["shape"][0],
            "meas": ins["meas"]["offset"], "n_meas": ins["meas"]["shape"][0],
            "params": ins["params"]["offset"], "n_params": ins["params"]["shape"][0],
            "u": outs["u"]["offset"], "n_u": outs["u"]["shape"][0], "next": outs["next_state"]["offset"],
            "status": outs["diag"]["offset"] + status}


def _compile(sources, includes, output: Path, sanitize: bool) -> Path:
    """gcc, unless ``output`` was built by the same command from the same sources and headers."""
    cmd = ["gcc", *CFLAGS, *(SANITIZE if sanitize else ()), *[f"-I{d}" for d in includes], *map(str, sources),
           "-o", str(output), "-lm"]
    h = hashlib.sha256(" ".join(cmd).encode())
    for f in [*sources, *(h_ for d in includes for h_ in sorted(Path(d).glob("*.h")))]:
        h.update(Path(f).read_bytes())
    stamp = output.with_suffix(".sha256")
    if output.exists() and stamp.exists() and stamp.read_text() == h.hexdigest():
        return output
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"compiling {output.name} failed:\n{' '.join(cmd)}\n{proc.stderr}")
    stamp.write_text(h.hexdigest())
    return output


# ---------------------------------------------------------------------------------------------
# fuzz

def record_points(model: str, segments_per_run: int = 24, duration: float = 2.0, seed: int = 16) -> np.ndarray:
    """Valid controller_step inputs (state, meas, params) from closed-loop runs of the model's random
    scenarios, in segments of SEGMENT consecutive steps in which no status bit of a bad input is set."""
    rng = np.random.default_rng(seed)
    manifest = read_manifest(model)
    lay = controller_layout(manifest)
    bits = manifest["system"].get("status_bits", {})
    bad = bits.get("bad_measurement", 1) | bits.get("corrupted_state", 64) | bits.get("parameter_clamped", 0)
    rows = []
    for kind in RANDOM_KINDS:
        for _ in range(2):
            result = simulate(random_scenario(rng, model, kind, duration=duration), progress=False)
            log, controller = result.log, result.extra["controller"]
            state0 = result.extra["controller_init_state"]
            n = len(log)
            for start in rng.integers(1, n - SEGMENT, size=segments_per_run):
                seg = range(start, start + SEGMENT)
                if any(int(log["diag_status"][k]) & bad for k in seg):
                    continue
                for k in seg:
                    row = np.zeros(lay["n_in"])
                    prev = [log[f"state_{s}"][k - 1] for s in controller.state_names] if k else state0
                    row[lay["state"]:lay["state"] + lay["n_state"]] = prev
                    row[lay["meas"]:lay["meas"] + lay["n_meas"]] = [log[f"meas_{m}"][k] for m in controller.meas_names]
                    row[lay["params"]:lay["params"] + lay["n_params"]] = controller.params
                    rows.append(row)
    return np.array(rows)


def fuzz_config(model: str, flavour: str, folder: Path) -> Path:
    manifest = read_manifest(model)
    lay = controller_layout(manifest)
    real, suffix, prefix = FLAVOURS[flavour]
    symbol = _function(manifest, "controller_step")["emitted_in"]["double" if real == "double" else "float"]["symbol"]
    bits = manifest["system"].get("status_bits", {})
    limits = FAMILY_LIMITS.get(manifest["system"].get("family", manifest.get("family")), {})
    inf = "HUGE_VAL"
    lines = [
        f'#include "{model}{suffix}.h"',
        f"typedef {real} real;",
        f"#define REAL_MAX {prefix}_MAX",
        f"#define REAL_MIN {prefix}_MIN",
        "#define REAL_TRUE_MIN 1.40129846e-45f" if prefix == "FLT" else "#define REAL_TRUE_MIN 4.9406564584124654e-324",
        f'#define FZ_NAME "{model} {flavour}"',
        f'#define FZ_MODEL "{model}"',
        f'#define FZ_FLAVOUR "{flavour}"',
        f"#define FZ_STEP {symbol}",
        f"#define FZ_N_IN {lay['n_in']}",
        f"#define FZ_N_OUT {lay['n_out']}",
        f"#define FZ_STATE {lay['state']}",
        f"#define FZ_N_STATE {lay['n_state']}",
        f"#define FZ_MEAS {lay['meas']}",
        f"#define FZ_N_MEAS {lay['n_meas']}",
        f"#define FZ_PARAMS {lay['params']}",
        f"#define FZ_N_PARAMS {lay['n_params']}",
        f"#define FZ_OUT_U {lay['u']}",
        f"#define FZ_N_U {lay['n_u']}",  # one element per valve (a 3/2 pair has two)
        f"#define FZ_OUT_NEXT {lay['next']}",
        f"#define FZ_OUT_STATUS {lay['status']}",
        f"#define FZ_BIT_BAD_MEAS {bits.get('bad_measurement', 1)}",
        # the state-corruption contract (issue 15): bit 64 unless the manifest names another
        f"#define FZ_BIT_CORRUPT {bits.get('corrupted_state', 64)}",
        f"#define FZ_BIT_CLAMPED {bits.get('parameter_clamped', 0)}",
        f"#define FZ_MEAS_BAD_ABOVE {limits.get('meas', inf)!r}",
        f"#define FZ_STATE_BAD_ABOVE {limits.get('state', inf)!r}",
        f"#define FZ_PARAM_BAD_ABOVE {limits.get('param', inf)!r}",
    ]
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "config.h"
    path.write_text("/* written by fuzz/run.py from the manifest */\n" + "\n".join(lines) + "\n")
    return path


def fuzz(model: str, flavour: str, calls: int, seed: int = 1, points: np.ndarray | None = None,
         wrap: str | None = None, folder: Path | None = None) -> dict:
    """Build and run the fuzz harness for one model and flavour; its JSON counts plus ``ok``.

    ``wrap``: C source of a function ``int fuzz_wrapped(const real *in, real *out)`` to fuzz
    instead of controller_step (it may call FZ_STEP): the tests' broken controllers."""
    folder = folder or BUILD / f"{model}_{flavour}"
    fuzz_config(model, flavour, folder)
    suffix = FLAVOURS[flavour][1]
    sources = [HERE / "fuzz_controller.c", GENERATED_DIR / model / f"{model}{suffix}.c"]
    if wrap is not None:
        config = folder / "config.h"
        config.write_text(config.read_text() + "int fuzz_wrapped(const real *in, real *out);\n"
                          "#define FZ_STEP_WRAPPED fuzz_wrapped\n")
        (folder / "wrapped.c").write_text('#include "config.h"\n' + wrap)
        sources.append(folder / "wrapped.c")
    exe = _compile(sources, [folder, GENERATED_DIR / model], folder / "fuzz_controller", sanitize=True)
    pts = record_points(model) if points is None else points
    path = folder / "points.txt"
    with open(path, "w") as fh:
        fh.write(f"{len(pts)} {pts.shape[1]} {SEGMENT}\n")
        np.savetxt(fh, pts, fmt="%.17g")
    t0 = time.perf_counter()
    proc = subprocess.run([str(exe), str(path), str(calls), str(seed)], capture_output=True, text=True,
                          env={**os.environ, **SAN_ENV})
    out = _last_json(proc.stdout) or {"model": model, "flavour": flavour}
    out.update(seconds=round(time.perf_counter() - t0, 2), exit=proc.returncode,
               sanitizer_reports=_sanitizer_reports(proc.stderr), points=len(pts))
    out["ok"] = proc.returncode == 0 and out.get("calls") == calls and out["sanitizer_reports"] == 0
    if not out["ok"]:
        out["stderr"] = proc.stderr[-4000:]
    return out


def _last_json(text: str) -> dict | None:
    for line in reversed(text.strip().splitlines()):
        try:
            return json.loads(line)
        except ValueError:
            continue
    return None


def _sanitizer_reports(stderr: str) -> int:
    return len(re.findall(r"ERROR: AddressSanitizer|ERROR: LeakSanitizer|runtime error:", stderr))


# ---------------------------------------------------------------------------------------------
# the closed loop outside Python

def loop_scenario(model: str, duration: float):
    """The model's wall scenario (else its first shipped one), ``duration`` seconds long."""
    names = sorted(p.stem for p in SCENARIOS_DIR.glob(f"{model}_*.toml"))
    name = f"{model}_wall" if f"{model}_wall" in names else names[0]
    return load_scenario(name, overrides=[f"run.duration={duration!r}"])


def record_loop(scenario, flavour: str = "double") -> dict:
    """What runtime.simulate hands runtime/closed_loop.c for ``scenario`` (buffers before the first
    step), and the logs the runtime got back."""
    captured: dict = {}
    original = _closed_loop.ClosedLoop

    class Recorder(original):
        def __init__(self, controller, plant, meas_idx, quantised, calls, noise, env, ctrl_log, plant_log):
            super().__init__(controller, plant, meas_idx, quantised, calls, noise, env, ctrl_log, plant_log)
            k = self._keep
            captured.update(
                layout=k["layout"].copy(), meas_from=k["meas_from"].copy(), quantised=k["quantised"].copy(),
                quantum=k["quantum"].copy(), n_quantised=len(quantised), noise=np.ascontiguousarray(noise[:self.steps]),
                env=np.ascontiguousarray(env[:self.steps]), c_in=np.asarray(controller.input, dtype=np.float64).copy(),
                c_n_out=controller.function.n_out, p_in=plant.input.copy(), p_out=plant.output.copy(), n=self.steps,
                c_float=int(controller.input.dtype == np.float32), ctrl_log=ctrl_log, plant_log=plant_log)

    kwargs = {"flavour": flavour} if flavour != "double" else {}
    _closed_loop.ClosedLoop = Recorder
    try:
        simulate(scenario, progress=False, **kwargs)
    finally:
        _closed_loop.ClosedLoop = original
    if not captured:
        raise RuntimeError("runtime.simulate did not use runtime/closed_loop.c (simulate.C_LOOP is off?)")
    return captured


def write_loop_input(c: dict, path: Path) -> None:
    n_meas = len(c["meas_from"])
    head = [c["n"], len(c["layout"]), len(c["c_in"]), c["c_n_out"], len(c["p_in"]), len(c["p_out"]), n_meas,
            c["env"].shape[1], c["n_quantised"], c["c_float"]]
    with open(path, "wb") as fh:
        fh.write(struct.pack(f"{len(head)}l", *head))
        fh.write(np.asarray(c["layout"], dtype=np.int64).tobytes())
        fh.write(np.asarray(c["meas_from"], dtype=np.int64).tobytes())
        fh.write(np.asarray(c["quantised"], dtype=np.int64).tobytes())
        fh.write(np.asarray(c["quantum"], dtype=np.float64).tobytes())
        for key in ("noise", "env", "c_in", "p_in", "p_out"):
            fh.write(np.ascontiguousarray(c[key], dtype=np.float64).tobytes())


def build_driver(model: str, sanitize: bool) -> Path:
    manifest = read_manifest(model)
    step = _function(manifest, "controller_step")["emitted_in"]
    plant = _function(manifest, "plant_step")["emitted_in"]["double"]["symbol"]
    folder = BUILD / f"{model}_loop_{'asan' if sanitize else 'plain'}"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "config.h").write_text(
        "/* written by fuzz/run.py from the manifest */\n"
        f'#include "{model}.h"\n#include "{model}_f32.h"\n#include "{model}_sim.h"\n'
        f"#define CONTROLLER_STEP {step['double']['symbol']}\n"
        f"#define CONTROLLER_STEP_F32 {step['float']['symbol']}\n#define PLANT_STEP {plant}\n")
    gen = GENERATED_DIR / model
    sources = [HERE / "closed_loop_driver.c", ROOT / "runtime" / "closed_loop.c", gen / f"{model}.c",
               gen / f"{model}_f32.c", gen / f"{model}_sim.c"]
    return _compile(sources, [folder, gen], folder / "closed_loop_driver", sanitize)


def closed_loop(model: str, tool: str, duration: float = 2.0, flavour: str = "double", short_input: int = 0) -> dict:
    """Run the loop of ``model``'s wall scenario under ``tool`` ('asan' or 'valgrind'); reports and
    whether the logs equal the runtime's. ``short_input = k`` allocates the controller's input buffer
    k elements short (the tests' check that an overrun is reported)."""
    captured = record_loop(loop_scenario(model, duration), flavour)
    if short_input:
        captured["c_in"] = captured["c_in"][:-short_input]
    exe = build_driver(model, sanitize=tool == "asan")
    folder = exe.parent
    src, dst = folder / f"input_{flavour}.bin", folder / f"output_{flavour}.bin"
    write_loop_input(captured, src)
    cmd = [str(exe), str(src), str(dst)]
    env = dict(os.environ)
    if tool == "valgrind":
        if shutil.which("valgrind") is None:
            return {"model": model, "tool": tool, "flavour": flavour, "ok": False, "error": "valgrind not installed"}
        cmd = ["valgrind", "--tool=memcheck", "--error-exitcode=99", "--leak-check=full",
               "--errors-for-leak-kinds=definite,indirect", "--track-origins=yes", *cmd]
    else:
        env.update(SAN_ENV)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    seconds = time.perf_counter() - t0
    if tool == "valgrind":
        found = re.search(r"ERROR SUMMARY: (\d+) errors", proc.stderr)
        reports = int(found.group(1)) if found else -1
    else:
        reports = _sanitizer_reports(proc.stderr)
    out = {"model": model, "tool": tool, "flavour": flavour, "steps": captured["n"], "exit": proc.returncode,
           "reports": reports, "seconds": round(seconds, 2)}
    if proc.returncode == 0 and dst.exists():
        data = np.fromfile(dst, dtype=np.float64)
        n_c = captured["ctrl_log"].size
        ctrl, plant = data[:n_c].reshape(captured["ctrl_log"].shape), data[n_c:].reshape(captured["plant_log"].shape)
        same = (np.array_equal(ctrl, captured["ctrl_log"], equal_nan=True)
                and np.array_equal(plant, captured["plant_log"], equal_nan=True))
        out["logs_equal_runtime"] = bool(same)
        if not same:
            out["max_difference"] = float(max(np.nanmax(np.abs(ctrl - captured["ctrl_log"])),
                                              np.nanmax(np.abs(plant - captured["plant_log"]))))
    else:
        out["logs_equal_runtime"] = False
    out["ok"] = proc.returncode == 0 and reports == 0 and out["logs_equal_runtime"]
    if not out["ok"]:
        out["stderr"] = proc.stderr[-4000:]
    return out


def float_loop_supported() -> bool:
    return "flavour" in inspect.signature(simulate).parameters and _closed_loop._library(
    ).pneupass_closed_loop_layout_size() >= 17


# ---------------------------------------------------------------------------------------------

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=1_000_000, help="controller_step calls per model and flavour")
    ap.add_argument("--models", nargs="*", help="default: every generated model")
    ap.add_argument("--flavours", nargs="*", default=list(FLAVOURS), choices=list(FLAVOURS))
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--loop-duration", type=float, default=8.0, help="s of the closed-loop runs (default 8)")
    ap.add_argument("--no-fuzz", action="store_true")
    ap.add_argument("--no-asan", action="store_true")
    ap.add_argument("--no-valgrind", action="store_true")
    args = ap.parse_args(argv)
    report: dict = {"fuzz": [], "closed_loop": []}
    for model in args.models or models():
        if not args.no_fuzz:
            points = record_points(model)
            for flavour in args.flavours:
                r = fuzz(model, flavour, args.calls, args.seed, points)
                report["fuzz"].append(r)
                print(f"fuzz {model} {flavour}: {r.get('calls')} calls, {r.get('nonfinite_outputs')} non-finite, "
                      f"{r.get('open_valve_on_bad_measurement')} open on bad measurement, "
                      f"{r.get('missed_corrupted_state')} missed corrupted state, "
                      f"{r.get('open_valve_on_corrupted_state')} open on corrupted state, {r.get('latched')} latched, "
                      f"{r['sanitizer_reports']} sanitizer reports: {'ok' if r['ok'] else 'FAILED'} ({r['seconds']} s)",
                      file=sys.stderr)
        flavours = [f for f in args.flavours if f == "double" or float_loop_supported()]
        for tool in (("asan",) if not args.no_asan else ()) + (("valgrind",) if not args.no_valgrind else ()):
            for flavour in flavours:
                r = closed_loop(model, tool, args.loop_duration, flavour)
                report["closed_loop"].append(r)
                print(f"closed loop {model} {flavour} under {tool}: {r.get('steps')} steps, {r['reports']} reports, "
                      f"logs equal the runtime's: {r['logs_equal_runtime']}: {'ok' if r['ok'] else 'FAILED'} "
                      f"({r['seconds']} s)", file=sys.stderr)
    report["ok"] = all(r["ok"] for r in report["fuzz"] + report["closed_loop"])
    print(json.dumps(report))
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
