"""The benchmark (`make bench`, `pneupass bench [--quick]`): every figure side by side, in one run.

Per generated function (``valve_flow``, ``actuator_energy``, ``force_error_energy``,
``controller_step`` of every model; in a full run also every other function of the manifests):

=================== =====================================================================
``c_ns``            the generated C called in a C loop (bench/harness.c, built as a shared
                    library and handed the runtime's own function pointers); clock_gettime
``c_instructions``  x86 instructions per call, libm included: the harness built as an
                    executable under ``valgrind --tool=callgrind --toggle-collect=<model>_*``
``runtime_ns``      ``runtime.library.CFunction.bind()`` buffers, ``BoundCall()`` in a Python
                    loop (ctypes, no conversion); time.perf_counter_ns
``casadi_vm_call_ns`` ``spec.casadi_function()`` called from Python with prebuilt DM arguments
``casadi_vm_map_ns``  per point of ``f.map(N)`` called once on N points
``lambdify_ns``     ``sympy.lambdify(..., modules="numpy", cse=True)`` called with Python floats
``numpy_vector_ns`` per point of the same lambdified function called once on N-point arrays
=================== =====================================================================

The sympy expression is the spec's own (``sympy_outputs``) or, for functions built in CasADi,
the SX function translated back (:mod:`bench.sx_to_sympy`). Every method is timed once per round,
back to back, for ``rounds`` rounds; each figure is the median over rounds, and each ratio
(``ratios``: method / C) the median of the per-round ratios, so a ratio compares two figures taken
moments apart under the same machine load. Before timing, the outputs of every method are compared
with the C at the benchmark points (``agreement``), so the figures belong to the same function.

Also: the closed-loop simulation (real-time factor, Python overhead per control step above the C
calls) once ``runtime/simulate.py`` exists, and regeneration times (``generate``: a fresh
``python -c 'generate(...)'`` process into a temporary folder, full and no-change).
Functions not yet in a manifest are reported as "not yet generated", never dropped.
"""
from __future__ import annotations

import ctypes
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

BENCH_DIR = Path(__file__).resolve().parent
PROJECT_ROOT = BENCH_DIR.parent
RESULTS_PATH = BENCH_DIR / "results.json"
HARNESS_C = BENCH_DIR / "harness.c"

# the functions the issue names: reported for every model, "not yet generated" while missing
REQUIRED = ("valve_flow", "actuator_energy", "force_error_energy", "controller_step")
METHODS = ("c", "runtime", "casadi_vm_call", "casadi_vm_map", "lambdify", "numpy_vector")
TOOLS = {
    "c_ns": "C loop in bench/harness.c (shared library, runtime's function pointer), clock_gettime(CLOCK_MONOTONIC)",
    "c_instructions": "valgrind --tool=callgrind --toggle-collect=<model>_* on bench/harness.c built as an executable; Ir per call, libm included",
    "runtime_ns": "runtime.library.CFunction.bind() -> BoundCall() in a Python for loop; time.perf_counter_ns",
    "casadi_vm_call_ns": "casadi.Function (SX VM) called from Python with prebuilt DM arguments; time.perf_counter_ns",
    "casadi_vm_map_ns": "casadi.Function.map(N) called once on N points, per point; time.perf_counter_ns",
    "lambdify_ns": "sympy.lambdify(modules='numpy', cse=True) called with Python floats; time.perf_counter_ns",
    "numpy_vector_ns": "the same lambdified function on N-point NumPy arrays, per point; time.perf_counter_ns",
    "loop": "runtime/simulate.py default scenario: wall clock (time.perf_counter) vs simulated time; C time per step from the harness figures",
    "generate": "wall clock of a fresh Python process running derive.generate.generate() into a temporary folder",
}
STEP_FUNCTIONS = ("controller_step", "plant_step")  # the C calls one control step of the loop makes


@dataclass(frozen=True)
class Settings:
    rounds: int
    block_s: float  # target duration of one timed block
    n_points: int  # distinct input points cycled through by the scalar methods
    n_vector: int  # points per call of the vectorised methods
    callgrind_calls: int
    every_function: bool  # also the manifest's functions beyond REQUIRED


FULL = Settings(rounds=9, block_s=0.04, n_points=256, n_vector=10000, callgrind_calls=2000, every_function=True)
QUICK = Settings(rounds=3, block_s=0.008, n_points=32, n_vector=1000, callgrind_calls=200, every_function=False)


# ----------------------------------------------------------------------------------------------
# one function, every method
# ----------------------------------------------------------------------------------------------
def _harness_library() -> ctypes.CDLL:
    from runtime.build import compile_shared

    lib = ctypes.CDLL(str(compile_shared([HARNESS_C], [], name="bench_harness")))
    lib.pneupass_bench_loop.restype = ctypes.c_double
    lib.pneupass_bench_loop.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p,
                                        ctypes.c_int, ctypes.c_int, ctypes.c_long]
    return lib


def _flat_symbols(spec) -> list:
    import sympy as sp

    out = []
    for p in spec.inputs:
        sym = spec.symbols[p.name]
        out.extend(list(sym) if isinstance(sym, sp.MatrixBase) else [sym])
    return out


def sympy_expressions(spec) -> tuple[list, list, str]:
    """``(input symbols, output expressions, where they come from)``, flat, in port order."""
    import sympy as sp

    if spec.sympy_outputs is not None:
        exprs = []
        for p in spec.outputs:
            e = spec.sympy_outputs[p.name]
            exprs.extend(list(e) if isinstance(e, sp.MatrixBase) else [e])
        return _flat_symbols(spec), exprs, "spec sympy_outputs"
    from .sx_to_sympy import to_sympy

    ins, outs = to_sympy(spec.casadi_function())
    return [s for group in ins for s in group], [e for group in outs for e in group], \
        "CasADi SX translated back (bench/sx_to_sympy.py)"


class FunctionBench:
    """All methods for one generated function, with their inputs prepared once."""

    def __init__(self, compiled_model, model, spec, settings: Settings, harness: ctypes.CDLL,
                 rng: np.random.Generator):
        import casadi as ca
        import sympy as sp

        from .points import sample

        self.name = spec.name
        self.settings = settings
        self.cfunction = compiled_model[spec.name]
        info = self.cfunction.info
        self.n_in, self.n_out = info["n_in"], info["n_out"]
        P, N = settings.n_points, settings.n_vector
        self.points = np.ascontiguousarray(sample(info, model, P, rng))
        self.vector_points = self.points[np.arange(N) % P]
        self.c_out = np.zeros((P, self.n_out))
        self._harness = harness
        lib = ctypes.CDLL(str(compiled_model.library_path))  # the runtime's own build (same handle)
        self._fn_ptr = ctypes.cast(getattr(lib, compiled_model.manifest["flavours"]["double"]["prefix"] + spec.name),
                                   ctypes.c_void_p).value
        # runtime: one bound call per point, its inputs written once
        self.bound = []
        for row in self.points:
            b = self.cfunction.bind()
            b.input[:] = row
            self.bound.append(b)
        # CasADi VM
        self.casadi = spec.casadi_function()
        sizes = [p.size for p in spec.inputs]
        offsets = np.cumsum([0] + sizes)
        self.vm_args = [[ca.DM(row[offsets[i]:offsets[i + 1]]) for i in range(len(sizes))] for row in self.points]
        self.vm_map = self.casadi.map(N)
        self.map_args = [ca.DM(self.vector_points[:, offsets[i]:offsets[i + 1]].T) for i in range(len(sizes))]
        # sympy lambdify
        t0 = time.perf_counter()
        symbols, exprs, self.sympy_source = sympy_expressions(spec)
        self.lambdified = sp.lambdify(symbols, exprs, modules="numpy", cse=True)
        self.lambdify_build_s = time.perf_counter() - t0
        self.scalar_rows = [tuple(float(v) for v in row) for row in self.points]
        self.columns = [np.ascontiguousarray(self.vector_points[:, k]) for k in range(self.n_in)]
        self.sympy_operations = sum(sp.count_ops(e) for e in exprs) if len(exprs) < 64 else None

    # each returns (elapsed ns, points evaluated) for `reps` repetitions
    def c(self, reps: int) -> tuple[float, int]:
        ns = self._harness.pneupass_bench_loop(self._fn_ptr, self.points.ctypes.data, self.n_in,
                                               self.c_out.ctypes.data, self.n_out, len(self.points), reps)
        return ns, reps

    def runtime(self, reps: int) -> tuple[float, int]:
        calls = [b.__call__ for b in self.bound]
        t0 = time.perf_counter_ns()
        for _ in range(reps):
            for call in calls:
                call()
        return time.perf_counter_ns() - t0, reps * len(calls)

    def casadi_vm_call(self, reps: int) -> tuple[float, int]:
        f, args = self.casadi, self.vm_args
        t0 = time.perf_counter_ns()
        for _ in range(reps):
            for a in args:
                f(*a)
        return time.perf_counter_ns() - t0, reps * len(args)

    def casadi_vm_map(self, reps: int) -> tuple[float, int]:
        F, args = self.vm_map, self.map_args
        t0 = time.perf_counter_ns()
        for _ in range(reps):
            F(*args)
        return time.perf_counter_ns() - t0, reps * self.settings.n_vector

    def lambdify(self, reps: int) -> tuple[float, int]:
        fn, rows = self.lambdified, self.scalar_rows
        t0 = time.perf_counter_ns()
        for _ in range(reps):
            for r in rows:
                fn(*r)
        return time.perf_counter_ns() - t0, reps * len(rows)

    def numpy_vector(self, reps: int) -> tuple[float, int]:
        fn, cols = self.lambdified, self.columns
        t0 = time.perf_counter_ns()
        for _ in range(reps):
            fn(*cols)
        return time.perf_counter_ns() - t0, reps * self.settings.n_vector

    # ------------------------------------------------------------------------------------------
    def outputs(self) -> dict[str, np.ndarray]:
        """Every method's outputs at the vector points, ``(N, n_out)``."""
        N = self.settings.n_vector
        out = {}
        c = np.zeros((N, self.n_out))
        self._harness.pneupass_bench_loop(self._fn_ptr, self.vector_points.ctypes.data, self.n_in,
                                          c.ctypes.data, self.n_out, N, N)
        out["c"] = c
        rt = np.zeros((len(self.points), self.n_out))
        for k, b in enumerate(self.bound):
            rt[k] = b()
        out["runtime"] = rt[np.arange(N) % len(self.points)]
        res = self.vm_map(*self.map_args)
        res = res if isinstance(res, (list, tuple)) else [res]
        out["casadi_vm_map"] = np.vstack([np.asarray(r) for r in res]).T
        vm = np.array([np.concatenate([np.asarray(r).ravel() for r in
                                       (lambda v: v if isinstance(v, (list, tuple)) else [v])(self.casadi(*a))])
                       for a in self.vm_args])
        out["casadi_vm_call"] = vm[np.arange(N) % len(self.points)]
        vec = self.lambdified(*self.columns)
        out["numpy_vector"] = np.column_stack([np.broadcast_to(np.asarray(v, dtype=float), (N,)) for v in vec])
        sc = np.array([[float(v) for v in self.lambdified(*r)] for r in self.scalar_rows])
        out["lambdify"] = sc[np.arange(N) % len(self.points)]
        return out

    def agreement(self) -> tuple[dict[str, float], int]:
        """Largest difference of each method from the C, relative to the C output's scale; non-finite C points."""
        outs = self.outputs()
        c = outs["c"]
        finite = np.all(np.isfinite(c), axis=1)
        scale = np.maximum(np.max(np.abs(c[finite]), axis=0, initial=0.0), 1e-300)
        rel = {}
        for method, values in outs.items():
            if method == "c":
                continue
            d = np.abs(values[finite] - c[finite]) / scale
            rel[method] = float(np.max(d, initial=0.0)) if np.all(np.isfinite(d)) else math.inf
        return rel, int(np.count_nonzero(~finite))


def _calibrate(method, block_s: float) -> int:
    """Repetitions for one block of about ``block_s`` seconds (also the warm-up)."""
    reps = 1
    while True:
        ns, _ = method(reps)
        if ns >= 0.2e9 * block_s or reps >= 1 << 30:
            return max(1, int(reps * block_s * 1e9 / max(ns, 1.0)))
        reps *= 4 if ns < 0.02e9 * block_s else 2


def time_methods(bench: FunctionBench, settings: Settings) -> tuple[dict[str, float], dict[str, float]]:
    """``({method: median ns per point}, {method_over_c: median per-round ratio})``."""
    methods = {m: getattr(bench, m) for m in METHODS}
    reps = {m: _calibrate(fn, settings.block_s) for m, fn in methods.items()}
    per_round = {m: [] for m in METHODS}
    for _ in range(settings.rounds):
        for m, fn in methods.items():
            ns, points = fn(reps[m])
            per_round[m].append(ns / points)
    figures = {m: statistics.median(v) for m, v in per_round.items()}
    ratios = {f"{m}_over_c": statistics.median(a / c for a, c in zip(per_round[m], per_round["c"]))
              for m in METHODS if m != "c"}
    return figures, ratios


# ----------------------------------------------------------------------------------------------
# instruction counts
# ----------------------------------------------------------------------------------------------
def _table_source(compiled_model, names: list[str]) -> str:
    prefix = compiled_model.manifest["flavours"]["double"]["prefix"]
    header = compiled_model.manifest["flavours"]["double"]["h"]
    rows = []
    for n in names:
        macro = (prefix + n).upper()
        rows.append(f'  {{"{n}", {prefix}{n}, {macro}_N_IN, {macro}_N_OUT}},')
    return (f'/* Generated by bench/run.py: the functions bench/harness.c can call. */\n#include "{header}"\n'
            "typedef int (*pneupass_function)(const double *in, double *out);\n"
            "struct pneupass_bench_entry { const char *name; pneupass_function fn; int n_in; int n_out; };\n"
            "extern const struct pneupass_bench_entry PNEUPASS_BENCH_TABLE[];\n"
            "const struct pneupass_bench_entry PNEUPASS_BENCH_TABLE[] = {\n" + "\n".join(rows)
            + "\n  {0, 0, 0, 0}};\n")


def count_instructions(compiled_model, benches: list[FunctionBench], calls: int) -> dict[str, float | None]:
    """Instructions per call of each function under callgrind (None when valgrind is missing)."""
    from runtime.build import HOST_FLAGS, compiler

    valgrind = shutil.which("valgrind")
    if valgrind is None or not benches:
        return {b.name: None for b in benches}
    folder = compiled_model.folder
    c_file = folder / compiled_model.manifest["flavours"]["double"]["c"]
    have_cg = Path("/usr/include/valgrind/callgrind.h").exists()
    with tempfile.TemporaryDirectory(prefix="pneupass-bench-") as tmp:
        tmp = Path(tmp)
        (tmp / "table.c").write_text(_table_source(compiled_model, [b.name for b in benches]))
        exe = tmp / "harness"
        flags = [f for f in HOST_FLAGS if f != "-fPIC"]
        cmd = [compiler(), *flags, "-DPNEUPASS_BENCH_MAIN", *(["-DPNEUPASS_HAVE_CALLGRIND"] if have_cg else []),
               f"-I{folder}", str(HARNESS_C), str(tmp / "table.c"), str(c_file), "-o", str(exe), "-lm",
               "-Wl,-z,now"]
        subprocess.run(cmd, check=True, capture_output=True, text=True)
        args = [str(calls)]
        for b in benches:
            path = tmp / f"{b.name}.bin"
            b.points.astype("<f8").tofile(path)
            args += [b.name, str(path)]
        prefix = compiled_model.manifest["flavours"]["double"]["prefix"]
        if have_cg:
            subprocess.run([valgrind, "--tool=callgrind", f"--toggle-collect={prefix}*",
                            f"--callgrind-out-file={tmp}/cg.out", str(exe), *args],
                           check=True, capture_output=True, text=True)
            counts = {}
            for dump in tmp.glob("cg.out.*"):
                text = dump.read_text()
                name = next((line.split("Client Request: ", 1)[1].strip() for line in text.splitlines()
                             if line.startswith("desc: Trigger: Client Request: ")), None)
                total = next(int(line.split()[1]) for line in text.splitlines() if line.startswith("totals:"))
                if name:
                    counts[name] = total / calls
            return {b.name: counts.get(b.name) for b in benches}
        # no client requests: one run per function, N calls minus 0 calls
        out = {}
        for b in benches:
            path = tmp / f"{b.name}.bin"
            totals = []
            for n in (calls, 0):
                subprocess.run([valgrind, "--tool=callgrind", f"--toggle-collect={prefix}*",
                                f"--callgrind-out-file={tmp}/one.out", str(exe), str(n), b.name, str(path)],
                               check=True, capture_output=True, text=True)
                text = (tmp / "one.out").read_text()
                totals.append(next(int(line.split()[1]) for line in text.splitlines() if line.startswith("totals:")))
            out[b.name] = (totals[0] - totals[1]) / calls
        return out


# ----------------------------------------------------------------------------------------------
# closed loop and generation
# ----------------------------------------------------------------------------------------------
def bench_loop(functions: dict, quick: bool) -> dict:
    """Real-time factor and Python overhead per control step of the default closed-loop scenario."""
    if not (PROJECT_ROOT / "runtime" / "simulate.py").exists():
        return {"overhead_us_per_step": None, "realtime_factor": None,
                "status": "not yet measurable: runtime/simulate.py does not exist"}
    return _bench_simulation(functions, quick)


def _bench_simulation(functions: dict, quick: bool) -> dict:
    return {"overhead_us_per_step": None, "realtime_factor": None,
            "status": "not yet measurable: runtime/simulate.py has no interface the benchmark knows"}


def bench_generate(quick: bool) -> dict:
    """Full and no-change regeneration of every model, each in a fresh process (imports included)."""
    code = ("import sys; from derive.generate import generate; "
            "generate(outroot=sys.argv[1], force=sys.argv[2] == 'force', log=open('/dev/null', 'w'))")
    with tempfile.TemporaryDirectory(prefix="pneupass-bench-gen-") as tmp:
        times = {}
        for what, force in (("full_s", "force"), ("nochange_s", "no")):
            t0 = time.perf_counter()
            proc = subprocess.run([sys.executable, "-c", code, tmp, force], cwd=PROJECT_ROOT,
                                  capture_output=True, text=True)
            times[what] = time.perf_counter() - t0
            if proc.returncode != 0:
                return {"full_s": None, "nochange_s": None, "status": f"generate failed: {proc.stderr[-500:]}"}
        models = sorted(p.name for p in Path(tmp).iterdir() if not p.name.startswith("."))
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import derive.generate"], cwd=PROJECT_ROOT, check=True)
    times["import_s"] = time.perf_counter() - t0
    times["models"] = models
    return times


# ----------------------------------------------------------------------------------------------
# the run
# ----------------------------------------------------------------------------------------------
def _command_line(cmd: list[str]) -> str:
    try:
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.splitlines()[0].strip()
    except (OSError, subprocess.CalledProcessError, IndexError):
        return "unavailable"


def machine_info(settings: Settings, quick: bool) -> dict:
    import casadi
    import sympy

    from runtime.build import HOST_FLAGS, compiler

    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    commit = _command_line(["git", "-C", str(PROJECT_ROOT), "rev-parse", "--short", "HEAD"])
    return {
        "cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform(),
        "python": platform.python_version(), "numpy": np.__version__, "sympy": sympy.__version__,
        "casadi": casadi.__version__, "compiler": _command_line([compiler(), "--version"]),
        "c_flags": " ".join(HOST_FLAGS), "valgrind": _command_line(["valgrind", "--version"]),
        "git_commit": commit, "load_average_start": list(os.getloadavg()),
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"), "quick": quick,
        "settings": settings.__dict__,
    }


def _model_names() -> list[str]:
    from runtime.paths import GENERATED_DIR

    return sorted(p.name for p in GENERATED_DIR.glob("*") if (p / "manifest.json").exists())


def run(quick: bool = False, models: list[str] | None = None, only: list[str] | None = None,
        out: Path | None = RESULTS_PATH, log=sys.stderr, with_loop: bool = True,
        with_generate: bool = True) -> dict:
    """Run the benchmark; write ``out`` (unless None) and return the results."""
    from derive.catalog import functions_for
    from derive.generate import is_current
    from derive.modelfile import load_model
    from runtime.library import load
    from runtime.paths import GENERATED_DIR, MODELS_DIR

    t_start = time.perf_counter()
    settings = QUICK if quick else FULL
    results: dict = {"functions": {}, "loop": {}, "generate": {}, "machine": machine_info(settings, quick),
                     "tools": TOOLS}
    harness = _harness_library()
    rng = np.random.default_rng(20140501)
    for model_name in models or _model_names():
        model = load_model(MODELS_DIR / f"{model_name}.toml")
        compiled = load(model_name)
        current = is_current(model, GENERATED_DIR / model_name)
        specs = {s.name: s for s in functions_for(model)}
        generated = list(compiled.functions)
        names = list(only) if only else list(REQUIRED) + (
            [n for n in generated if n not in REQUIRED] if settings.every_function else [])
        benches = []
        for name in names:
            key = f"{model_name}/{name}"
            if name not in compiled.functions:
                results["functions"][key] = {"status": "not yet generated"}
                print(f"bench: {key}: not yet generated", file=log)
                continue
            if name not in specs:
                results["functions"][key] = {"status": "in generated/ but no longer in derive/"}
                continue
            print(f"bench: {key} ...", file=log, flush=True)
            b = FunctionBench(compiled, model, specs[name], settings, harness, rng)
            agreement, nonfinite = b.agreement()
            figures, ratios = time_methods(b, settings)
            info = compiled.functions[name].info
            results["functions"][key] = {
                "status": "ok",
                **{f"{m}_ns": figures[m] for m in METHODS},
                "c_instructions": None,
                "ratios": ratios,
                "agreement_vs_c": agreement,
                "nonfinite_points": nonfinite,
                "operations": info.get("operations", {}).get("total"),
                "casadi_instructions": b.casadi.n_instructions(),
                "sympy_source": b.sympy_source,
                "lambdify_build_s": b.lambdify_build_s,
                "generated_is_current": current,
            }
            benches.append(b)
        counts = count_instructions(compiled, benches, settings.callgrind_calls)
        for b in benches:
            results["functions"][f"{model_name}/{b.name}"]["c_instructions"] = counts.get(b.name)
    results["loop"] = bench_loop(results["functions"], quick) if with_loop else {"status": "skipped"}
    results["generate"] = bench_generate(quick) if with_generate else {"status": "skipped"}
    results["machine"]["load_average_end"] = list(os.getloadavg())
    results["machine"]["bench_wall_s"] = time.perf_counter() - t_start
    results["targets"] = check_targets(results)
    if out is not None:
        Path(out).write_text(json.dumps(_jsonable(results), indent=2) + "\n")
    return results


def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    return value


# ----------------------------------------------------------------------------------------------
# targets and the table
# ----------------------------------------------------------------------------------------------
def _design_process(model_name: str) -> str | None:
    from runtime.paths import GENERATED_DIR

    try:
        return json.loads((GENERATED_DIR / model_name / "manifest.json").read_text())["design_process"]
    except (OSError, ValueError, KeyError):
        return None


def check_targets(results: dict) -> list[dict]:
    """Each target of the issue with the measured figure; ``met`` is None when not measurable."""
    rows = []

    def add(what, measured, limit, at_least, tool):
        met = None if measured is None else (measured >= limit if at_least else measured <= limit)
        rows.append({"target": what, "measured": measured, "limit": limit,
                     "at_least" if at_least else "at_most": limit, "met": met, "tool": tool})

    models = sorted({k.split("/")[0] for k in results["functions"]})
    for m in models:
        r = results["functions"].get(f"{m}/controller_step", {})
        ok = r.get("status") == "ok"
        add(f"{m}/controller_step: C vs CasADi VM map, x faster per point",
            r["ratios"]["casadi_vm_map_over_c"] if ok else None, 10.0, True, "ratio per round, median")
        add(f"{m}/controller_step: C vs scalar lambdify, x faster",
            r["ratios"]["lambdify_over_c"] if ok else None, 100.0, True, "ratio per round, median")
        limit = 6000.0 if _design_process(m) == "adiabatic" else 3000.0
        add(f"{m}/controller_step: x86 instructions per call", r.get("c_instructions") if ok else None,
            limit, False, "callgrind")
    loop = results.get("loop", {})
    add("runtime overhead per control step, us", loop.get("overhead_us_per_step"), 5.0, False, "perf_counter")
    add("closed-loop simulation, x real time", loop.get("realtime_factor"), 100.0, True, "perf_counter")
    gen = results.get("generate", {})
    add("full regeneration of all models, s", gen.get("full_s"), 60.0, False, "perf_counter, fresh process")
    add("no-change regeneration, s", gen.get("nochange_s"), 2.0, False, "perf_counter, fresh process")
    return rows


def _fmt(v, digits=3) -> str:
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    if v == 0:
        return "0"
    if abs(v) >= 1e5 or abs(v) < 1e-2:
        return f"{v:.{digits - 1}e}"
    return f"{v:.{digits}g}" if abs(v) < 1000 else f"{v:.0f}"


def format_table(results: dict) -> str:
    cols = [("function", 34), ("C ns", 8), ("C instr", 8), ("runtime ns", 10), ("VM call ns", 10),
            ("VM map ns/pt", 12), ("lambdify ns", 11), ("numpy ns/pt", 11), ("map/C", 7), ("lambdify/C", 10)]
    lines = ["  ".join(f"{c:>{w}}" if i else f"{c:<{w}}" for i, (c, w) in enumerate(cols))]
    for key, r in results["functions"].items():
        if r.get("status") != "ok":
            lines.append(f"{key:<34}  {r.get('status')}")
            continue
        vals = [r["c_ns"], r["c_instructions"], r["runtime_ns"], r["casadi_vm_call_ns"], r["casadi_vm_map_ns"],
                r["lambdify_ns"], r["numpy_vector_ns"], r["ratios"]["casadi_vm_map_over_c"],
                r["ratios"]["lambdify_over_c"]]
        lines.append("  ".join([f"{key:<34}"] + [f"{_fmt(v):>{w}}" for v, (_, w) in zip(vals, cols[1:])]))
    loop, gen = results.get("loop", {}), results.get("generate", {})
    lines.append("")
    lines.append(f"loop: overhead {_fmt(loop.get('overhead_us_per_step'))} us/step, "
                 f"real-time factor {_fmt(loop.get('realtime_factor'))}"
                 + (f"  ({loop['status']})" if loop.get("status") else ""))
    lines.append(f"generate: full {_fmt(gen.get('full_s'))} s, no change {_fmt(gen.get('nochange_s'))} s"
                 + (f" (python + import derive.generate alone {_fmt(gen.get('import_s'))} s)" if "import_s" in gen else "")
                 + (f"  ({gen['status']})" if gen.get("status") else ""))
    lines.append("")
    lines.append("targets:")
    for t in results.get("targets", []):
        mark = {True: "met", False: "MISSED", None: "not measurable yet"}[t["met"]]
        rel = ">=" if "at_least" in t else "<="
        lines.append(f"  {t['target']:<62} {_fmt(t['measured']):>9} {rel} {_fmt(t['limit']):<6} {mark}")
    m = results["machine"]
    lines.append("")
    lines.append(f"machine: {m['cpu']}, {m['cores']} cores, load {m['load_average_start'][0]:.2f} -> "
                 f"{m.get('load_average_end', [float('nan')])[0]:.2f}; {m['compiler']} {m['c_flags']}; "
                 f"python {m['python']}, numpy {m['numpy']}, sympy {m['sympy']}, casadi {m['casadi']}; "
                 f"{m['bench_wall_s']:.1f} s{' (quick)' if m['quick'] else ''}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog="pneupass bench", description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer rounds and points (under 60 s)")
    p.add_argument("--out", default=str(RESULTS_PATH), help="results JSON (default bench/results.json)")
    p.add_argument("--model", action="append", help="only this model (repeatable)")
    p.add_argument("--function", action="append", help="only this function (repeatable)")
    args = p.parse_args(argv)
    results = run(quick=args.quick, models=args.model, only=args.function, out=Path(args.out))
    print(format_table(results))
    print(f"\nresults: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
