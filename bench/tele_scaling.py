"""Cost of the teleoperator as the number of slaves grows (issue 10 item 6; THEORY §7 "cost").

For ``N = 1..8`` slaves a model ``tele_n<N>`` (a pneumatic master, 1 kg, and ``N`` pneumatic
slaves of 3.4 kg, each on a 32/12 mm cylinder with a 5 mm^2 5/3 valve, isothermal design; the
rig of models/tele_iso.toml with more slaves) is written and generated into a temporary folder,
never into models/ or generated/. Per ``N``:

- ``operations``: the arithmetic operations of ``controller_step`` (derive/emit_c.py's count, as
  the generated file's banner lists them);
- ``x86_instructions``: instructions per call under callgrind (bench/run.py ``count_instructions``,
  host double build, libm included), on the inputs ``controller_step`` saw in an 8 s free-motion
  run on the truth plant (person 300 N/m, 25 mm 0.5 Hz sine, sensor noise, 3 ms valve lag);
- ``m4f_instructions``, ``m4f_text_bytes``: the float32 build on QEMU's Cortex-M4F
  (runtime/firmware.py, the same closed-loop inputs), mean instructions per call and the text the
  firmware links for ``controller_step``: the function, the static helpers it calls (one per
  actuator design, derive/teleoperator.py) and libm; ``m4f_step_text_bytes`` is the function alone.

Linearity: each figure is fitted by a line through ``N = 1..4`` (least squares) and the
prediction at ``N = 8`` compared with the measurement (issue 10: within 10 %).

    python -m bench.tele_scaling [--no-firmware] [--no-callgrind] [--max-n 8] [--plot FILE]

writes bench/tele_scaling.json (and the plot, default bench/tele_scaling.png).
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np

BENCH_DIR = Path(__file__).resolve().parent
PROJECT_ROOT = BENCH_DIR.parent
RESULTS_PATH = BENCH_DIR / "tele_scaling.json"
PLOT_PATH = BENCH_DIR / "tele_scaling.png"
FIGURES = ("operations", "x86_instructions", "m4f_instructions", "m4f_text_bytes")

_CYLINDER = """
[actuators.{name}.cylinder]
bore = 0.032
rod = 0.012
stroke = 0.100
dead_length_1 = 0.008
dead_length_2 = 0.008

[actuators.{name}.valve]
kind = "5/3"
u_max = 5.0e-6
laminar_ratio = 0.995
lag = 0.003

[actuators.{name}.mount]
kind = "linear"
load = "{load}"

[loads.{load}]
mass = {mass}
axis = "horizontal"
"""


def model_text(n: int) -> str:
    """The model file of ``tele_n<n>``: tele_iso's rig with ``n`` slaves."""
    head = f"""[model]
name = "tele_n{n}"
description = "teleoperation cost study: pneumatic master and {n} pneumatic slaves"
family = "teleoperation"
design_process = "isothermal"

[gas]
R = 287.05
gamma = 1.4

[ambient]
Po = 101325.0
To = 293.15

[supply]
kind = "constant"
Ps = 6.0e5
Ts = 293.15

[master]
kind = "pneumatic"
actuator = "master"
"""
    body = _CYLINDER.format(name="master", load="handle", mass=1.0)
    body += "".join(_CYLINDER.format(name=f"slave_{j}", load=f"load_{j}", mass=3.4) for j in range(1, n + 1))
    return head + body


FREE_RUN = {
    "description": "cost study: free motion",
    "run": {"duration": 8.0, "control_rate": 1000.0, "plant_substeps": 20, "seed": 1},
    "human": {"stiffness": 300.0, "damping": 20.0,
              "intent": {"kind": "sine", "amplitude": 0.025, "frequency": 0.5, "offset": 0.05}},
    "plant": {"friction_coulomb": 4.0, "friction_viscous": 2.0, "valve_lag": 0.003, "heat_transfer": 20.0,
              "pressure_noise": 300.0, "force_noise": 0.2, "position_quantum": 1e-5},
}


def linearity(ns, values) -> dict:
    """Line through ``N = 1..4`` (least squares), its prediction at the largest ``N`` and the deviation."""
    ns, values = np.asarray(ns, float), np.asarray(values, float)
    fit = ns <= 4
    slope, intercept = np.polyfit(ns[fit], values[fit], 1)
    last = int(ns.argmax())
    predicted = intercept + slope * ns[last]
    return {"intercept": float(intercept), "slope": float(slope), "n": int(ns[last]),
            "predicted": float(predicted), "measured": float(values[last]),
            "deviation": float(values[last] / predicted - 1.0)}


def measure(max_n: int = 8, firmware: bool = True, callgrind: bool = True, log=sys.stderr) -> dict:
    from derive.generate import generate
    from runtime import load
    from runtime.scenarios import scenario_from_dict
    from runtime.simulate import simulate

    from .run import c_symbol, count_instructions

    rows = []
    with tempfile.TemporaryDirectory(prefix="pneupass-tele-scaling-") as tmp:
        tmp = Path(tmp)
        (tmp / "models").mkdir()
        gen = tmp / "generated"
        paths = []
        for n in range(1, max_n + 1):
            path = tmp / "models" / f"tele_n{n}.toml"
            path.write_text(model_text(n))
            paths.append(path)
        generate([str(p) for p in paths], outroot=gen, log=log)
        for n in range(1, max_n + 1):
            name = f"tele_n{n}"
            compiled = load(name, "double", gen)
            info = next(f for f in compiled.manifest["functions"] if f["name"] == "controller_step")
            row = {"N": n, "operations": int(info["operations"]["total"])}
            sc = scenario_from_dict({"model": name, **FREE_RUN}, f"{name} free run", generated_dir=gen)
            result = simulate(sc, progress=False, generated_dir=gen)
            m = result.metrics
            row.update(rms_master_slave_error=m["rms_master_slave_error"],
                       passivity_certificate_min=m["passivity_certificate_min"], nan_count=m["nan_count"])
            if callgrind:
                ctrl = result.extra["controller"]
                lg = result.log
                after = np.column_stack([lg[f"state_{k}"] for k in ctrl.state_names])
                state = np.vstack([result.extra["controller_init_state"], after[:-1]])
                meas = np.column_stack([lg[f"meas_{k}"] for k in ctrl.meas_names])
                take = np.linspace(0, len(lg) - 1, 256).round().astype(int)
                points = np.ascontiguousarray(np.column_stack(
                    [state[take], meas[take], np.tile(ctrl.params, (take.size, 1))]))
                bench = SimpleNamespace(name="controller_step", symbol=c_symbol(compiled, info), points=points,
                                        n_in=info["n_in"], n_out=info["n_out"])
                row["x86_instructions"] = count_instructions(compiled, [bench], 2000)["controller_step"]
            if firmware:
                from runtime.firmware import firmware_report, missing_tools

                if missing_tools():
                    row["m4f_instructions"] = row["m4f_text_bytes"] = None
                else:
                    rep = firmware_report(name, ["controller_step"], folder=tmp / "fw" / name, generated_dir=gen,
                                          scenarios=[sc])
                    f = rep["functions"]["controller_step"]
                    row.update(m4f_instructions=f["instructions_per_call"],
                               m4f_text_bytes=rep["budgets"]["firmware_text_bytes"]["value"],
                               m4f_step_text_bytes=f["text_bytes"], m4f_max_rel_error=f["max_rel_error"])
            print(f"tele_scaling: N = {n}: " + ", ".join(f"{k} {row[k]}" for k in FIGURES if k in row),
                  file=log, flush=True)
            rows.append(row)
    out = {"models": "tele_n<N>: pneumatic master 1 kg, N slaves 3.4 kg, 32/12 mm cylinders, isothermal design",
           "rows": rows, "linearity": {}}
    for k in FIGURES:
        values = [r.get(k) for r in rows]
        if all(v is not None for v in values) and len(values) >= 5:
            out["linearity"][k] = linearity([r["N"] for r in rows], values)
    return out


def plot(results: dict, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = results["rows"]
    ns = [r["N"] for r in rows]
    shown = [k for k in FIGURES if all(r.get(k) is not None for r in rows)]
    fig, axes = plt.subplots(1, len(shown), figsize=(4 * len(shown), 3.4), squeeze=False)
    for ax, k in zip(axes[0], shown):
        ax.plot(ns, [r[k] for r in rows], "o-", label="measured")
        lin = results["linearity"].get(k)
        if lin:
            grid = np.array([1, max(ns)])
            ax.plot(grid, lin["intercept"] + lin["slope"] * grid, "--",
                    label=f"line through N=1..4 ({100 * lin['deviation']:+.1f} % at N={lin['n']})")
        ax.set_xlabel("slaves N")
        ax.set_title(k, fontsize=9)
        ax.legend(fontsize=7)
    fig.suptitle("teleoperator controller_step cost vs N (bench/tele_scaling.py)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m bench.tele_scaling", description=__doc__.split("\n")[0])
    p.add_argument("--max-n", type=int, default=8)
    p.add_argument("--no-firmware", action="store_true", help="skip the Cortex-M4F figures")
    p.add_argument("--no-callgrind", action="store_true", help="skip the x86 instruction counts")
    p.add_argument("--out", type=Path, default=RESULTS_PATH)
    p.add_argument("--plot", type=Path, default=PLOT_PATH)
    a = p.parse_args(argv)
    results = measure(a.max_n, not a.no_firmware, not a.no_callgrind)
    a.out.write_text(json.dumps(results, indent=2) + "\n")
    plot(results, a.plot)
    print(json.dumps(results["linearity"], indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
