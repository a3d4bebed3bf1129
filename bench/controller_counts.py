"""``controller_step`` on the closed-loop inputs of the shipped scenarios: x86 instructions and CasADi's C.

    .venv/bin/python -m bench.controller_counts hpa_adb hpa_iso hpa_vertical [--generated DIR] [--no-ratio]

For each model: the inputs every control step of the model's shipped scenarios gave its
``controller_step`` (the previous state, the measurement, the scenario's gains; rebuilt from the
logs of ``runtime.simulate``), and the 256 operating points ``bench.run --function controller_step``
draws (same seed). Per call, under ``valgrind --tool=callgrind --toggle-collect=<symbol>`` on
``bench/harness.c`` built as an executable (libm included, ``-z now``), one call per input; and, on
the closed-loop inputs, the least time per call over 25 interleaved rounds of the generated C and
of CasADi's own C of the same Function (the bench's comparator, ``bench.run.casadi_c_library``)
in the same C loop. ``--generated`` measures another generated folder's C (the ratio needs the
checkout's own). docs/performance.md, "The controller steps against CasADi and the libm floor".
"""
from __future__ import annotations

import argparse
import ctypes
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from .run import _comparator_spec, _harness_library, c_symbol, casadi_c_library

SEED = 20140501  # bench.run's


def closed_loop_inputs(model_name: str, generated_dir: Path | None = None) -> np.ndarray:
    """``(steps, n_in)``: the controller's inputs at every step of the model's shipped scenarios."""
    from runtime.paths import SCENARIOS_DIR
    from runtime.scenarios import load_scenario
    from runtime.simulate import simulate

    rows = []
    for path in sorted(SCENARIOS_DIR.glob(f"{model_name}_*.toml")):
        scenario = load_scenario(path)
        if scenario.model != model_name:
            continue
        r = simulate(scenario, progress=False, generated_dir=generated_dir)
        c, log = r.extra["controller"], r.log
        state = np.stack([log["state_" + n] for n in c.state_names], 1)
        previous = np.vstack([r.extra["controller_init_state"][None, :], state[:-1]])
        meas = np.stack([log["meas_" + n] for n in c.meas_names], 1)
        rows.append(np.hstack([previous, meas, np.broadcast_to(c.params, (len(log), len(c.params)))]))
    return np.ascontiguousarray(np.vstack(rows))


def bench_points(model_name: str, generated_dir: Path | None = None) -> np.ndarray:
    from derive.modelfile import load_model
    from runtime.library import load
    from runtime.paths import GENERATED_DIR, MODELS_DIR

    from .points import operating_points

    compiled = load(model_name, generated_dir=generated_dir or GENERATED_DIR)
    info = compiled.functions["controller_step"].info
    model = load_model(MODELS_DIR / f"{model_name}.toml")
    return np.ascontiguousarray(operating_points(compiled, info, model, 256, np.random.default_rng(SEED)))


def instructions(model_name: str, inputs: dict[str, np.ndarray], generated_dir: Path) -> dict[str, float]:
    """Callgrind instructions per call of the double ``controller_step`` on each input set."""
    from .floor import census_executable

    folder = generated_dir / model_name
    manifest = json.loads((folder / "manifest.json").read_text())
    info = next(f for f in manifest["functions"] if f["name"] == "controller_step")
    symbol = manifest["flavours"]["double"]["prefix"] + "controller_step"
    out = {}
    with tempfile.TemporaryDirectory(prefix="pneupass-counts-") as tmp:
        tmp = Path(tmp)
        exe = census_executable([folder / manifest["flavours"]["double"]["c"]], [folder], symbol, info["n_in"],
                                info["n_out"], tmp, name="controller_step")
        for kind, points in inputs.items():
            path = tmp / f"{kind}.bin"
            points.astype("<f8").tofile(path)
            subprocess.run(["valgrind", "--tool=callgrind", f"--toggle-collect={symbol}",
                            f"--callgrind-out-file={tmp}/{kind}.out", str(exe), str(len(points)), "controller_step",
                            str(path)], check=True, capture_output=True, text=True)
            dump = next(tmp.glob(f"{kind}.out.*"))
            total = next(int(line.split()[1]) for line in dump.read_text().splitlines() if line.startswith("totals:"))
            out[kind] = total / len(points)
    return out


def casadi_ratio(model_name: str, points: np.ndarray, rounds: int = 25) -> dict[str, float]:
    """Least ns per call of the generated C and of CasADi's C on ``points``, interleaved rounds."""
    from derive.catalog import functions_for
    from derive.modelfile import load_model
    from runtime.library import load
    from runtime.paths import MODELS_DIR

    harness = _harness_library()
    model = load_model(MODELS_DIR / f"{model_name}.toml")
    compiled = load(model_name)
    spec = _comparator_spec(model, {s.name: s for s in functions_for(model)}, "controller_step")
    info = compiled.functions["controller_step"].info
    lib = ctypes.CDLL(str(compiled.library_path))
    ours = ctypes.cast(getattr(lib, c_symbol(compiled, info)), ctypes.c_void_p).value
    _, theirs = casadi_c_library(spec.casadi_function(), [p.size for p in spec.inputs], [p.size for p in spec.outputs])
    n_in, n_out, n = info["n_in"], info["n_out"], len(points)
    outs = [np.zeros((n, n_out)) for _ in range(2)]
    best = [np.inf, np.inf]
    for _ in range(rounds):
        for i, fn in enumerate((ours, theirs)):
            ns = harness.pneupass_bench_loop(fn, points.ctypes.data, n_in, outs[i].ctypes.data, n_out, n, n) / n
            best[i] = min(best[i], ns)
    diff = float(np.max(np.abs(outs[0] - outs[1]) / np.maximum(np.abs(outs[0]), 1e-300)))
    return {"c_ns": best[0], "casadi_c_ns": best[1], "casadi_c_over_c": best[1] / best[0], "max_rel_difference": diff}


def main(argv: list[str] | None = None) -> int:
    from runtime.paths import GENERATED_DIR

    p = argparse.ArgumentParser(prog="python -m bench.controller_counts", description=__doc__.splitlines()[0])
    p.add_argument("models", nargs="+")
    p.add_argument("--generated", help="generated folder to measure (default the checkout's generated/)")
    p.add_argument("--no-ratio", action="store_true", help="instructions only")
    args = p.parse_args(argv)
    if shutil.which("valgrind") is None:
        print("valgrind not found", file=sys.stderr)
        return 2
    generated = Path(args.generated) if args.generated else GENERATED_DIR
    for m in args.models:
        loop = closed_loop_inputs(m, generated)
        counts = instructions(m, {"closed_loop": loop, "bench_points": bench_points(m, generated)}, generated)
        line = (f"{m}: x86 instructions per call {counts['closed_loop']:.0f} on {len(loop)} closed-loop inputs, "
                f"{counts['bench_points']:.0f} on the bench's 256 operating points")
        if not args.no_ratio and not args.generated:
            r = casadi_ratio(m, loop)
            line += (f"; closed loop: C {r['c_ns']:.0f} ns, CasADi's C {r['casadi_c_ns']:.0f} ns, "
                     f"CasADi's C / C {r['casadi_c_over_c']:.2f} (outputs differ by {r['max_rel_difference']:.1e})")
        print(line, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
