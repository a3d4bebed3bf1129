"""The ``pneupass`` command.

    pneupass generate [MODEL ...] [--force]     regenerate models whose hash changed
    pneupass check-generated [MODEL ...]        fail, naming files, if generated/ is stale
    pneupass list [MODEL]                       models and their functions with signatures
    pneupass eval MODEL FUNCTION name=value ... evaluate the generated C; one JSON object on stdout
    pneupass check [MODEL ...]                  THEORY §11 obligations 2-5 and §4.3 by optimal control; table, exit 1 on failure
    pneupass firmware MODEL [FUNCTION ...]      run the float32 C on QEMU's Cortex-M4F; one JSON report
    pneupass bench [--quick]                    benchmark table; writes bench/results.json (bench/run.py)
    pneupass simulate SCENARIO [--set KEY=VALUE ...] [--plot F] [--csv F] [--npz F]   closed loop on the truth plant
    pneupass upgrade FILE ...                   rewrite 0.1 single-rig model files in the system form
    pneupass demo [--all] [--out DIR]           the hard-surface scenario: figures, metrics, log under out/
    pneupass campaign SPEC.toml [--scheduler ADDRESS] [--runs N] [--out DIR]   randomised study on Dask
    pneupass experiment operation-time MODEL_5_3 MODEL_3_2 [--task press|lift|reverse]   THEORY §9; one JSON object

Usage errors exit with code 2 and a one-line message that lists the valid names.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

EXIT_USAGE = 2


def _fail(message: str, code: int = EXIT_USAGE) -> int:
    print(f"pneupass: error: {message}", file=sys.stderr)
    return code


def _cmd_generate(args) -> int:
    from derive.generate import generate
    from derive.modelfile import ModelError

    try:
        generate(args.models or None, force=args.force, jobs=args.jobs)
    except ModelError as exc:
        return _fail(str(exc))
    return 0


def _cmd_check_generated(args) -> int:
    from derive.generate import check
    from derive.modelfile import ModelError

    try:
        differ = check(args.models or None)
    except ModelError as exc:
        return _fail(str(exc))
    if differ:
        print("pneupass: generated/ does not match a fresh regeneration (run `make generate`):", file=sys.stderr)
        for line in differ:
            print(f"  {line}", file=sys.stderr)
        return 1
    print("pneupass: generated/ is up to date and byte-identical", file=sys.stderr)
    return 0


def _available_models() -> list[str]:
    from .paths import GENERATED_DIR

    return sorted(p.name for p in GENERATED_DIR.glob("*") if (p / "manifest.json").exists())


def _cmd_list(args) -> int:
    from .library import StaleModelError, UsageError, check_current, load
    from .paths import GENERATED_DIR

    names = [args.model] if args.model else _available_models()
    try:
        for name in names:
            m = load(name, check=False)
            try:
                check_current(m.manifest, GENERATED_DIR)
                stale = ""
            except StaleModelError:
                stale = "; STALE: its model file changed, run `make generate`"
            print(f"{name}  (model {m.manifest['model_hash'][:16]}, {m.manifest.get('family', 'amplifier')} family, "
                  f"{m.manifest['design_process']} design{stale})")
            for f in m.functions.values():
                print(f"  {f.signature():60s} {f.doc}")
    except UsageError as exc:
        return _fail(str(exc))
    return 0


def _parse_value(text: str):
    try:
        if text.startswith("["):
            return [float(v) for v in json.loads(text)]
        return float(text)
    except (ValueError, TypeError):
        raise ValueError(f"'{text}' is not a number or a JSON list of numbers") from None


def _jsonable(value):
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    return [_jsonable(float(v)) for v in value]


def _cmd_eval(args) -> int:
    from .library import UsageError, load

    try:
        model = load(args.model)
        fn = model[args.function]
        values = {}
        for item in args.assignments:
            if "=" not in item:
                raise UsageError(f"argument '{item}' is not name=value; arguments are: {', '.join(fn.input_names)}")
            key, _, text = item.partition("=")
            try:
                values[key] = _parse_value(text)
            except ValueError as exc:
                raise UsageError(f"{args.function}: argument '{key}': {exc}") from None
        out = fn(**values)
    except UsageError as exc:
        return _fail(str(exc))
    print(json.dumps({k: _jsonable(v) for k, v in out.items()}))
    return 0


def _cmd_simulate(args) -> int:
    """Run one scenario (runtime/simulate.py); print its metrics as one JSON object."""
    from .library import UsageError
    from .scenarios import ScenarioError, load_scenario
    from .simulate import plot, save_csv, save_npz, simulate

    try:
        scenario = load_scenario(args.scenario, overrides=args.set)
        result = simulate(scenario, progress=None if args.progress is None else args.progress, flavour=args.flavour)
    except (ScenarioError, UsageError) as exc:
        return _fail(str(exc))
    written = {}
    if args.plot:
        written["plot"] = str(plot(result, args.plot))
    if args.csv:
        written["csv"] = str(save_csv(result.log, args.csv))
    if args.npz:
        written["npz"] = str(save_npz(result, args.npz))
    for kind, path in written.items():
        print(f"pneupass: simulate: {kind} written to {path}", file=sys.stderr)
    print(json.dumps(result.metrics))
    return 0


DEMO_SCENARIO = "hpa_iso_wall"


def _cmd_demo(args) -> int:
    """The amplifier on the truth plant against a hard surface: figures, metrics and log under out/."""
    from .paths import PROJECT_ROOT, SCENARIOS_DIR
    from .library import UsageError
    from .scenarios import ScenarioError, load_scenario
    from .simulate import plot, save_npz, simulate

    out = Path(args.out) if args.out else PROJECT_ROOT / "out"
    names = sorted(p.stem for p in SCENARIOS_DIR.glob("*.toml")) if args.all else [DEMO_SCENARIO]
    keys = ("rms_position_error", "rms_velocity_error", "rms_force_error", "passivity_certificate_min",
            "energy_accounting_error", "max_wall_penetration", "realtime_factor")
    for name in names:
        try:
            result = simulate(load_scenario(name), progress=False)
        except (ScenarioError, UsageError) as exc:
            return _fail(str(exc))
        out.mkdir(parents=True, exist_ok=True)
        figure = plot(result, out / f"{name}.png")
        metrics = out / f"{name}.json"
        metrics.write_text(json.dumps(result.metrics, indent=2) + "\n")
        log = save_npz(result, out / f"{name}.npz")
        m = result.metrics
        print(f"{name}: {result.scenario.description}")
        print("  " + ", ".join(f"{k} = {m[k]:.4g}" if isinstance(m[k], float) else f"{k} = {m[k]}" for k in keys))
        print(f"  figure:  {figure}\n  metrics: {metrics}\n  log:     {log}")
    return 0


def _cmd_firmware(args) -> int:
    """Cross-compile, run on QEMU's Cortex-M4F board, print the JSON report (runtime/firmware.py)."""
    from .firmware import FirmwareError, FirmwareUsageError, budgets_met, firmware_report

    try:
        report = firmware_report(args.model, args.functions or None, args.out, args.vectors,
                                 math_header=not args.plain_newlib, optimisation=f"-O{args.opt}")
    except FirmwareUsageError as exc:
        return _fail(str(exc))
    except FirmwareError as exc:
        return _fail(str(exc), 1)
    print(json.dumps(report, indent=2))
    if not budgets_met(report):
        missed = [k for k, b in report["budgets"].items() if not b["ok"]]
        print(f"pneupass: firmware budgets missed: {', '.join(missed)}", file=sys.stderr)
        return 1
    return 0


def _cmd_bench(args) -> int:
    """C loop, runtime, CasADi VM, lambdify side by side; loop and regeneration times (bench/run.py)."""
    from .paths import PACKAGE_ROOT

    if str(PACKAGE_ROOT) not in sys.path:  # bench/ sits next to the installed packages
        sys.path.insert(0, str(PACKAGE_ROOT))
    from bench.run import main as bench_main

    argv = (["--quick"] if args.quick else []) + (["--out", args.out] if args.out else [])
    for m in args.model or []:
        argv += ["--model", m]
    for f in args.function or []:
        argv += ["--function", f]
    return bench_main(argv)


# families whose proofs are their own tests, not verify/check.py's single-rig obligations
CHECK_NOT_COVERED = {"teleoperation": "tests/test_teleoperation.py, tests/test_teleoperator.py",
                     "leg": "tests/test_leg.py, tests/test_crawler_plant.py"}


def _cmd_check(args) -> int:
    from verify.check import run

    from .scenarios import read_manifest

    available = _available_models()
    unknown = [m for m in args.models if m not in available]
    if unknown:
        return _fail(f"unknown model '{unknown[0]}'; generated models are: {', '.join(available)}")
    family = {m: read_manifest(m).get("system", {}).get("family") for m in available}
    covered = [m for m in available if family[m] not in CHECK_NOT_COVERED]
    for m in args.models:
        if m not in covered:
            return _fail(f"model '{m}' is of the {family[m]} family: `pneupass check` proves the single-rig "
                         f"obligations (THEORY §11 2-5, §4.3) of {', '.join(covered)}; the {family[m]} family's "
                         f"proofs are {CHECK_NOT_COVERED[family[m]]} (make test)")
    return run(args.models or covered)


def _cmd_upgrade(args) -> int:
    """Rewrite model files from the 0.1 single-rig form in the system form (the old file kept as FILE.bak).

    The new text is checked to load as the same system before the old file is replaced."""
    from derive.modelfile import ModelError, is_legacy, to_toml, upgrade, validate
    from fileschema import read_toml

    for name in args.files:
        path = Path(name)
        try:
            raw = read_toml(path, error=ModelError)
            if not is_legacy(raw):
                print(f"pneupass: {path}: already in the system form", file=sys.stderr)
                continue
            new = upgrade(raw)
            validate(new, str(path), path.stem)  # a bad 0.1 file is named before anything is written
            text = "# Upgraded from the 0.1 single-rig form by `pneupass upgrade` (docs/models.md).\n" + to_toml(new)
            import tomllib

            if tomllib.loads(text) != new:
                raise ModelError(f"{path}: the upgraded text does not read back as the same content; not written")
        except ModelError as exc:
            return _fail(str(exc))
        backup = path.with_name(path.name + ".bak")
        path.replace(backup)
        path.write_text(text)
        print(f"pneupass: {path}: upgraded to the system form (the old file is {backup})", file=sys.stderr)
    return 0


def _cmd_fmu(args) -> int:
    """Write an FMI 2.0 co-simulation FMU of a model's controller or closed loop (runtime/fmu.py, docs/fmi.md)."""
    from .fmu import FmuError, export_fmu

    starts = {}
    for item in args.set:
        key, sep, text = item.partition("=")
        try:
            starts[key] = float(text)
        except ValueError:
            return _fail(f"--set {item}: expected NAME=NUMBER (a parameter or input of the FMU)")
        if not sep:
            return _fail(f"--set {item}: expected NAME=NUMBER (a parameter or input of the FMU)")
    try:
        info = export_fmu(args.model, args.kind, args.output, control_rate=args.control_rate, start_values=starts)
    except FmuError as exc:
        return _fail(str(exc))
    print(json.dumps(info.summary()))
    return 0


def _cmd_campaign(args) -> int:
    """A randomised closed-loop study on Dask (runtime/campaign.py, docs/campaigns.md); the summary
    JSON is the last stdout line."""
    from .campaign import CampaignError, load_campaign, run_campaign

    try:
        campaign = load_campaign(args.spec, model=args.model, flavour=args.flavour)
        summary = run_campaign(campaign, args.out, scheduler=args.scheduler, runs=args.runs, workers=args.workers,
                               chunk=args.chunk, batch=args.batch, fresh=args.fresh, make_figures=args.figures,
                               progress=args.progress)
    except CampaignError as exc:
        return _fail(str(exc))
    print(f"pneupass: campaign: table {summary['table']}, summary {Path(summary['table']).parent / 'summary.json'}",
          file=sys.stderr)
    print(json.dumps(summary))
    return 0


def _cmd_experiment(args) -> int:
    """THEORY §9's operation-time experiment (runtime/experiment.py); one JSON object on stdout."""
    from .experiment import ExperimentError, operation_time
    from .library import UsageError
    from .scenarios import ScenarioError

    tasks = args.task or ["press", "lift", "reverse"]
    try:
        out = operation_time(args.model_53, args.model_32, tasks, max_time=args.max_time, volume=args.volume,
                             charge=args.charge, figure=args.figure)
    except (ExperimentError, ScenarioError, UsageError) as exc:
        return _fail(str(exc))
    if "figure" in out:
        print(f"pneupass: experiment: figure written to {out['figure']}", file=sys.stderr)
    print(json.dumps(out))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="pneupass", description="Passive pneumatic controllers: derive, generate C, run.")
    sub = p.add_subparsers(dest="command", required=True)
    g = sub.add_parser("generate", help="regenerate the C of models whose hash changed")
    g.add_argument("models", nargs="*", help="model names or paths (default: every models/*.toml)")
    g.add_argument("--force", action="store_true", help="regenerate even when up to date")
    g.add_argument("--jobs", type=int, help="processes rendering models side by side (default: one per core)")
    g.set_defaults(run=_cmd_generate)
    c = sub.add_parser("check-generated", help="fail if generated/ differs from a fresh regeneration")
    c.add_argument("models", nargs="*")
    c.set_defaults(run=_cmd_check_generated)
    ls = sub.add_parser("list", help="list models and their functions")
    ls.add_argument("model", nargs="?")
    ls.set_defaults(run=_cmd_list)
    e = sub.add_parser("eval", help="evaluate one generated C function; prints one JSON object")
    e.add_argument("model")
    e.add_argument("function")
    e.add_argument("assignments", nargs="*", metavar="name=value")
    e.set_defaults(run=_cmd_eval)
    ck = sub.add_parser("check", help="prove THEORY §11 obligations 2-5 and §4.3 by optimal control on the generated C; table, exit 1 on failure")
    ck.add_argument("models", nargs="*", help="model names (default: every generated model)")
    ck.set_defaults(run=_cmd_check)
    sim = sub.add_parser("simulate", help="run a scenario on the truth plant; prints its metrics as one JSON object")
    sim.add_argument("scenario", help="a scenario file, or the name of one in scenarios/")
    sim.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scenario key (dotted, e.g. human.stiffness=800; repeatable), "
                          "validated like the file")
    sim.add_argument("--flavour", choices=("double", "float32"), default="double",
                     help="controller build: double, or float32 (the firmware's code) against the double plant")
    sim.add_argument("--plot", metavar="FILE", help="write the figures (PNG) to FILE")
    sim.add_argument("--csv", metavar="FILE", help="write the log (one row per control step) as CSV")
    sim.add_argument("--npz", metavar="FILE", help="write the log, metrics and scenario as NPZ")
    sim.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                     help="progress on stderr (default: for runs longer than 20000 steps)")
    sim.set_defaults(run=_cmd_simulate)
    up = sub.add_parser("upgrade", help="rewrite 0.1 single-rig model files in the system form (keeps FILE.bak)")
    up.add_argument("files", nargs="+", metavar="FILE")
    up.set_defaults(run=_cmd_upgrade)
    d = sub.add_parser("demo", help="run the hard-surface scenario; write figures, metrics and log under out/")
    d.add_argument("--all", action="store_true", help="every scenario in scenarios/, not only " + DEMO_SCENARIO)
    d.add_argument("--out", metavar="DIR", help="output folder (default: out/ in the checkout)")
    d.set_defaults(run=_cmd_demo)
    fw = sub.add_parser("firmware", help="run the float32 C on an emulated Cortex-M4F; prints a JSON report")
    fw.add_argument("model")
    fw.add_argument("functions", nargs="*", metavar="function", help="manifest functions (default: all)")
    fw.add_argument("--vectors", type=int, default=512, help="golden vectors per function")
    fw.add_argument("--out", help="build folder (default build/firmware/MODEL)")
    fw.add_argument("--plain-newlib", action="store_true", help="without firmware/pneupass_math.h")
    fw.add_argument("--opt", default="s", choices=("s", "2", "3"), help="gcc -O level (default s)")
    fw.set_defaults(run=_cmd_firmware)
    b = sub.add_parser("bench", help="benchmark the generated C against the runtime, CasADi and lambdify")
    b.add_argument("--quick", action="store_true", help="fewer rounds and points; about 7 min for the 13 models here")
    b.add_argument("--out", help="results JSON (default bench/results.json)")
    b.add_argument("--model", action="append", help="only this model (repeatable)")
    b.add_argument("--function", action="append", help="only this function (repeatable)")
    b.set_defaults(run=_cmd_bench)
    fm = sub.add_parser("fmu", help="write an FMI 2.0 co-simulation FMU of the controller or the closed loop")
    fm.add_argument("model")
    fm.add_argument("--kind", default="controller", choices=("controller", "closed-loop"),
                    help="controller (default): controller_step alone; closed-loop: on the truth plant")
    fm.add_argument("-o", "--output", metavar="FILE", help="the .fmu to write (default out/MODEL_KIND.fmu)")
    fm.add_argument("--control-rate", type=float, metavar="HZ",
                    help="one doStep = 1/HZ (default: the model's control period)")
    fm.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="start value of an FMU parameter or input, e.g. params.rho=2 (repeatable)")
    fm.set_defaults(run=_cmd_fmu)
    cp = sub.add_parser("campaign", help="a randomised closed-loop study on Dask: Parquet table, summary, figures")
    cp.add_argument("spec", metavar="SPEC.toml", help="a campaign spec (campaigns/*.toml, docs/campaigns.md)")
    cp.add_argument("--scheduler", metavar="ADDRESS",
                    help="a running Dask scheduler (tcp://HOST:PORT); 'none': in this process "
                         "(default: a LocalCluster of --workers processes)")
    cp.add_argument("--runs", type=int, metavar="N", help="number of runs (default: the spec's runs)")
    cp.add_argument("--out", metavar="DIR", help="output folder (default out/campaigns/SPEC)")
    cp.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes, 1 thread each (default 2)")
    cp.add_argument("--model", help="run the spec on this model instead of the spec's (same family)")
    cp.add_argument("--flavour", choices=("double", "float32"),
                    help="controller build instead of the spec's: float32 is the firmware's code (its table "
                         "goes to out/campaigns/SPEC_float32)")
    cp.add_argument("--chunk", type=int, metavar="K", help="runs per Dask task (default: automatic)")
    cp.add_argument("--batch", type=int, default=100, metavar="K", help="rows per Parquet part (default 100)")
    cp.add_argument("--fresh", action="store_true", help="discard the runs already in DIR instead of resuming")
    cp.add_argument("--figures", action=argparse.BooleanOptionalAction, default=True,
                    help="histograms and the worst runs replotted (default: on)")
    cp.add_argument("--progress", action=argparse.BooleanOptionalAction, default=True,
                    help="progress bar on stderr (default: on)")
    cp.set_defaults(run=_cmd_campaign)
    ex = sub.add_parser("experiment", help="THEORY §9's operation-time experiment: 5/3 valve against a 3/2 pair "
                        "from the same reservoir; prints one JSON object")
    ex.add_argument("experiment", choices=("operation-time",))
    ex.add_argument("model_53", metavar="MODEL_5_3", help="a model with a 5/3 valve and a supply reservoir")
    ex.add_argument("model_32", metavar="MODEL_3_2", help="a model with a 3/2 valve pair and a supply reservoir")
    ex.add_argument("--task", action="append", choices=("press", "lift", "reverse"),
                    help="task (repeatable; default: all three)")
    ex.add_argument("--max-time", type=float, default=600.0, help="longest simulated time per run, s (default 600)")
    ex.add_argument("--volume", type=float, help="reservoir volume, m^3 (default: the model's)")
    ex.add_argument("--charge", type=float, help="reservoir charge pressure, Pa absolute (default: the model's)")
    ex.add_argument("--figure", metavar="FILE", default="out/operation_time.png",
                    help="reservoir pressure and tracking error against time (default out/operation_time.png)")
    ex.set_defaults(run=_cmd_experiment)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
