"""The benchmark (`make bench`, `pneupass bench [--quick]`): every figure side by side, in one run.

Per generated function (``valve_flow``, ``actuator_energy``, ``force_error_energy``,
``controller_step`` of every model; in a full run also every other function of the manifests):

=================== =====================================================================
``c_ns``            the generated C called in a C loop (bench/harness.c, built as a shared
                    library and handed the runtime's own function pointers); clock_gettime
``c_instructions``  x86 instructions per call, libm included: the harness built as an
                    executable under ``valgrind --tool=callgrind --toggle-collect=<symbol>``
``runtime_ns``      ``runtime.library.CFunction.bind()`` buffers, ``BoundCall()`` in a Python
                    loop (ctypes, no conversion); time.perf_counter_ns
``casadi_vm_call_ns`` ``spec.casadi_function()`` called from Python with prebuilt DM arguments
``casadi_vm_map_ns``  per point of ``f.map(N)`` called once on N points
``lambdify_ns``     ``sympy.lambdify(..., modules="numpy", cse=True)`` called with Python floats
``numpy_vector_ns`` per point of the same lambdified function called once on N-point arrays
=================== =====================================================================

The sympy expression is the spec's own (``sympy_outputs``) or, for functions built in CasADi,
the SX function translated back (:mod:`bench.sx_to_sympy`). Every method is timed once per round,
back to back, for ``rounds`` short rounds; each figure is the least over the rounds (the machine
is shared, and a round that lost the CPU is only ever slower), and each ratio (``ratios``:
method / C) divides two such figures of the same rounds. Before timing, the outputs of every method are compared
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
from itertools import cycle, islice
from pathlib import Path

import numpy as np

from .floor import DISTURBED_SPREAD

BENCH_DIR = Path(__file__).resolve().parent
PROJECT_ROOT = BENCH_DIR.parent
RESULTS_PATH = BENCH_DIR / "results.json"
HARNESS_C = BENCH_DIR / "harness.c"

# the functions the issue names: reported for every model, "not yet generated" while missing
REQUIRED = ("valve_flow", "actuator_energy", "force_error_energy", "controller_step")
LOOP_FUNCTIONS = ("plant_step",)  # also timed in --quick: the loop overhead subtracts its C time
METHODS = ("c", "casadi_c", "runtime", "casadi_vm_call", "casadi_vm_map", "lambdify", "numpy_vector")
TOOLS = {
    "c_ns": "C loop in bench/harness.c (shared library, runtime's function pointer), clock_gettime(CLOCK_MONOTONIC)",
    "c_instructions": "valgrind --tool=callgrind --toggle-collect=<each function symbol> on bench/harness.c built as an executable; Ir per call, libm included",
    "runtime_ns": "runtime.library.CFunction.bind() -> BoundCall() in a Python for loop; time.perf_counter_ns",
    "casadi_c_ns": "the same casadi.Function emitted by casadi.CodeGenerator, compiled with the runtime's flags "
                   "(runtime/build.py HOST_FLAGS) behind a flat (in, out) shim, timed in the same C loop as `c`",
    "casadi_vm_call_ns": "casadi.Function (SX VM) called from Python with prebuilt DM arguments; time.perf_counter_ns",
    "casadi_vm_map_ns": "casadi.Function.map(N) called once on N points, per point; time.perf_counter_ns",
    "lambdify_ns": "sympy.lambdify(modules='numpy', cse=True) called with Python floats; time.perf_counter_ns",
    "numpy_vector_ns": "the same lambdified function on N-point NumPy arrays, per point; time.perf_counter_ns",
    "libm_floor": "bench/floor.py: the function's libm calls (recorded per point; the most common sequence) replayed "
                  "as straight-line independent calls on their arguments, in the same C loop as `c`",
    "throughput_floor": "bench/floor.py: the same libm calls with the function's executed floating-point arithmetic "
                        "(valgrind --tool=callgrind --dump-instr=yes, each executed address classed by its "
                        "objdump -d mnemonic) replayed between them as independent chains, in the same C loop",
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
    loop_runs: int  # simulate() calls per scenario and loop kind; the fastest counts (the machine is shared)
    python_loop: bool  # also time simulate's Python loop (runtime.simulate.C_LOOP = False) for comparison


FULL = Settings(rounds=15, block_s=0.01, n_points=256, n_vector=10000, callgrind_calls=2000, every_function=True,
                loop_runs=7, python_loop=True)
QUICK = Settings(rounds=5, block_s=0.003, n_points=32, n_vector=500, callgrind_calls=100, every_function=False,
                 loop_runs=3, python_loop=False)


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


def vector_points(n_vector: int, n_instructions: int) -> int:
    """Points per vectorised call: ``n_vector``, fewer for functions of more than 2000 SX instructions."""
    return int(max(256, min(n_vector, n_vector * 2000 // max(n_instructions, 1))))


def lambdify_spec(spec):
    """``sympy.lambdify`` (NumPy, cse) of the spec's own sympy expressions: flat inputs -> list of flat outputs."""
    import sympy as sp

    exprs = []
    for p in spec.outputs:
        e = spec.sympy_outputs[p.name]
        exprs.extend(list(e) if isinstance(e, sp.MatrixBase) else [e])
    return sp.lambdify(_flat_symbols(spec), exprs, modules="numpy", cse=True)


def lambdify_translated(spec):
    """The same for the CasADi SX function translated back to sympy (bench/sx_to_sympy.py)."""
    from . import sx_to_sympy

    return sx_to_sympy.lambdify(sx_to_sympy.to_sympy(spec.casadi_function()))


def _stack(values, n: int) -> np.ndarray:
    return np.column_stack([np.broadcast_to(np.asarray(v, dtype=float), (n,)) for v in values])


def _relative_difference(values: np.ndarray, reference: np.ndarray) -> float:
    finite = np.all(np.isfinite(reference), axis=1)
    scale = np.maximum(np.max(np.abs(reference[finite]), axis=0, initial=0.0), 1e-300)
    d = np.abs(values[finite] - reference[finite]) / scale
    return float(np.max(d, initial=0.0)) if np.all(np.isfinite(d)) else math.inf


class FunctionBench:
    """All methods for one generated function, with their inputs prepared once."""

    def __init__(self, compiled_model, model, spec, settings: Settings, harness: ctypes.CDLL,
                 rng: np.random.Generator, methods: tuple[str, ...] = METHODS, points: np.ndarray | None = None):
        import casadi as ca

        from .points import operating_points

        self.name = spec.name
        self.settings = settings
        self.methods = methods
        self.cfunction = compiled_model[spec.name]
        info = self.cfunction.info
        self.n_in, self.n_out = info["n_in"], info["n_out"]
        # vectorised calls of large functions (the plant's 20 unrolled sub-steps) on fewer points
        P, N = settings.n_points, vector_points(settings.n_vector, spec.casadi_function().n_instructions())
        self.n_vector = N
        drawn = operating_points(compiled_model, info, model, P, rng)  # drawn always: the rng stays in step
        self.points = np.ascontiguousarray(drawn if points is None else points)
        P = len(self.points)
        self.vector_points = self.points[np.arange(N) % P]
        self.c_out = np.zeros((P, self.n_out))
        self._harness = harness
        lib = ctypes.CDLL(str(compiled_model.library_path))  # the runtime's own build (same handle)
        self.symbol = c_symbol(compiled_model, info)
        self._fn_ptr = ctypes.cast(getattr(lib, self.symbol), ctypes.c_void_p).value
        # runtime: one bound call per point, its inputs written once
        self.bound = []
        for row in self.points:
            b = self.cfunction.bind()
            b.input[:] = row
            self.bound.append(b)
        self.casadi = spec.casadi_function()
        self.c_vector_out = np.zeros((N, self.n_out))
        harness.pneupass_bench_loop(self._fn_ptr, self.vector_points.ctypes.data, self.n_in,
                                    self.c_vector_out.ctypes.data, self.n_out, N, N)
        self.sympy_source = None
        self.lambdify_build_s = None
        if "casadi_c" in methods:
            self._casadi_lib, self._casadi_ptr = casadi_c_library(
                spec.casadi_function(), [p.size for p in spec.inputs], [p.size for p in spec.outputs])
        if set(methods) <= {"c", "casadi_c", "runtime"}:
            return
        # CasADi VM
        sizes = [p.size for p in spec.inputs]
        offsets = np.cumsum([0] + sizes)
        self.vm_args = [[ca.DM(row[offsets[i]:offsets[i + 1]]) for i in range(len(sizes))] for row in self.points]
        self.vm_map = self.casadi.map(N)
        self.map_args = [ca.DM(self.vector_points[:, offsets[i]:offsets[i + 1]].T) for i in range(len(sizes))]
        # sympy lambdify: the spec's expression when NumPy can evaluate it, else the SX translated back
        self.scalar_rows = [tuple(float(v) for v in row) for row in self.points]
        self.columns = [np.ascontiguousarray(self.vector_points[:, k]) for k in range(self.n_in)]
        t0 = time.perf_counter()
        self.sympy_source = "CasADi SX translated back (bench/sx_to_sympy.py)"
        if spec.sympy_outputs is not None:
            self.lambdified = lambdify_spec(spec)
            problem = self._lambdify_problem()
            if problem is None:
                self.sympy_source = "spec sympy_outputs"
            else:
                self.sympy_source += f"; the spec's sympy expression is not usable with NumPy: {problem}"
        if self.sympy_source != "spec sympy_outputs":
            self.lambdified = lambdify_translated(spec)
        self.lambdify_build_s = time.perf_counter() - t0

    def _lambdify_problem(self) -> str | None:
        """Why the lambdified function cannot stand for the C (None if it can)."""
        try:
            vector = _stack(self.lambdified(*self.columns), self.n_vector)
            scalar = np.array([[float(v) for v in self.lambdified(*r)] for r in self.scalar_rows[:4]])
        except Exception as exc:  # noqa: BLE001 - any failure of generated code is the finding
            return f"{type(exc).__name__}: {str(exc)[:200]}"
        difference = max(_relative_difference(vector, self.c_vector_out),
                         _relative_difference(scalar, self.c_vector_out[:len(scalar)]))
        return None if difference <= 1e-9 else f"differs from the C by {difference:.1e} (relative)"

    # each returns (elapsed ns, points evaluated) for `reps` repetitions
    def c(self, reps: int) -> tuple[float, int]:
        ns = self._harness.pneupass_bench_loop(self._fn_ptr, self.points.ctypes.data, self.n_in,
                                               self.c_out.ctypes.data, self.n_out, len(self.points), reps)
        return ns, reps

    def casadi_c(self, reps: int) -> tuple[float, int]:
        ns = self._harness.pneupass_bench_loop(self._casadi_ptr, self.points.ctypes.data, self.n_in,
                                               self.c_out.ctypes.data, self.n_out, len(self.points), reps)
        return ns, reps

    # the scalar methods make `reps` calls, cycling over the points
    def runtime(self, reps: int) -> tuple[float, int]:
        calls = islice(cycle([b.__call__ for b in self.bound]), reps)
        t0 = time.perf_counter_ns()
        for call in calls:
            call()
        return time.perf_counter_ns() - t0, reps

    def casadi_vm_call(self, reps: int) -> tuple[float, int]:
        f, args = self.casadi, islice(cycle(self.vm_args), reps)
        t0 = time.perf_counter_ns()
        for a in args:
            f(*a)
        return time.perf_counter_ns() - t0, reps

    def casadi_vm_map(self, reps: int) -> tuple[float, int]:
        F, args = self.vm_map, self.map_args
        t0 = time.perf_counter_ns()
        for _ in range(reps):
            F(*args)
        return time.perf_counter_ns() - t0, reps * self.n_vector

    def lambdify(self, reps: int) -> tuple[float, int]:
        fn, rows = self.lambdified, islice(cycle(self.scalar_rows), reps)
        t0 = time.perf_counter_ns()
        for r in rows:
            fn(*r)
        return time.perf_counter_ns() - t0, reps

    def numpy_vector(self, reps: int) -> tuple[float, int]:
        fn, cols = self.lambdified, self.columns
        t0 = time.perf_counter_ns()
        for _ in range(reps):
            fn(*cols)
        return time.perf_counter_ns() - t0, reps * self.n_vector

    # ------------------------------------------------------------------------------------------
    def outputs(self) -> dict[str, np.ndarray]:
        """Every method's outputs at the vector points, ``(N, n_out)`` (scalar lambdify: the first 32)."""
        N = self.n_vector
        out = {"c": self.c_vector_out}
        rt = np.zeros((len(self.points), self.n_out))
        for k, b in enumerate(self.bound):
            rt[k] = b()
        out["runtime"] = rt[np.arange(N) % len(self.points)]
        if "casadi_c" in self.methods:
            cc = np.zeros((N, self.n_out))
            self._harness.pneupass_bench_loop(self._casadi_ptr, self.vector_points.ctypes.data, self.n_in,
                                              cc.ctypes.data, self.n_out, N, N)
            out["casadi_c"] = cc
        if "casadi_vm_map" not in self.methods:
            return out
        res = self.vm_map(*self.map_args)
        res = res if isinstance(res, (list, tuple)) else [res]
        out["casadi_vm_map"] = np.vstack([np.asarray(r) for r in res]).T
        vm = np.array([np.concatenate([np.asarray(r).ravel() for r in
                                       (lambda v: v if isinstance(v, (list, tuple)) else [v])(self.casadi(*a))])
                       for a in self.vm_args])
        out["casadi_vm_call"] = vm[np.arange(N) % len(self.points)]
        out["numpy_vector"] = _stack(self.lambdified(*self.columns), N)
        # scalar lambdify of a large function takes tens of ms a call: compare the first 32 points
        out["lambdify"] = np.array([[float(v) for v in self.lambdified(*r)] for r in self.scalar_rows[:32]])
        return out

    def agreement(self) -> tuple[dict[str, float], int]:
        """Largest difference of each method from the C, relative to the C output's scale; non-finite C points."""
        outs = self.outputs()
        c = outs.pop("c")
        rel = {method: _relative_difference(values, c[:len(values)]) for method, values in outs.items()}
        return rel, int(np.count_nonzero(~np.all(np.isfinite(c), axis=1)))


def _calibrate(method, block_s: float) -> int:
    """Repetitions for one block of about ``block_s`` seconds (also the warm-up)."""
    reps = 1
    while True:
        ns, _ = method(reps)
        if ns >= 0.2e9 * block_s or reps >= 1 << 30:
            return max(1, int(reps * block_s * 1e9 / max(ns, 1.0)))
        reps *= 4 if ns < 0.02e9 * block_s else 2


def time_methods(bench: FunctionBench, settings: Settings) -> tuple[dict[str, float], dict[str, float]]:
    """``({method: least ns per point over the rounds}, {method_over_c: ratio}, {method: median/least})``.

    Every round times every method once, back to back, so both sides of a ratio come from the same
    stretch of the run; ``spread`` (median over least) shows how much the machine's load disturbed it.
    """
    methods = {m: getattr(bench, m) for m in bench.methods}
    reps = {m: _calibrate(fn, settings.block_s) for m, fn in methods.items()}
    per_round = {m: [] for m in methods}
    for _ in range(settings.rounds):
        for m, fn in methods.items():
            ns, points = fn(reps[m])
            per_round[m].append(ns / points)
    # the machine is shared: a block that lost the CPU is slower, never faster, so the least is the figure
    figures = {m: min(v) for m, v in per_round.items()}
    ratios = {f"{m}_over_c": figures[m] / figures["c"] for m in methods if m != "c"}
    spread = {m: statistics.median(v) / min(v) for m, v in per_round.items()}
    return figures, ratios, spread


# ----------------------------------------------------------------------------------------------
# instruction counts
# ----------------------------------------------------------------------------------------------
def casadi_c_library(function, n_in_sizes, n_out_sizes) -> tuple[ctypes.CDLL, int]:
    """CasADi's own C of ``function`` (``casadi.CodeGenerator``) and a flat ``int f(const double *in,
    double *out)`` shim over it, compiled with the runtime's flags; ``(library, shim address)``.

    The shim points CasADi's argument and result arrays into the flat buffers and hands it static
    work arrays of the sizes the Function reports, so both C versions are called the same way."""
    import casadi as ca

    from runtime.build import compile_shared

    f = function
    name = f"casadi_{f.name()}"  # the files' and library's name; the C function keeps the Function's
    folder = Path(tempfile.mkdtemp(prefix="pneupass_casadi_c_"))
    cg = ca.CodeGenerator(f"{name}_gen.c", {"with_header": True, "casadi_int": "long long int"})
    cg.add(f)
    cg.generate(str(folder) + "/")
    offsets_in = np.cumsum([0] + list(n_in_sizes))
    offsets_out = np.cumsum([0] + list(n_out_sizes))
    args = ", ".join(f"in + {o}" for o in offsets_in[:-1]) + ", 0" * (f.sz_arg() - len(n_in_sizes))
    ress = ", ".join(f"out + {o}" for o in offsets_out[:-1]) + ", 0" * (f.sz_res() - len(n_out_sizes))
    shim = (f'#include "{name}_gen.h"\n'
            f"static casadi_real work[{max(f.sz_w(), 1)}];\nstatic casadi_int iwork[{max(f.sz_iw(), 1)}];\n"
            "int pneupass_casadi_flat(const double *in, double *out);\n"
            "int pneupass_casadi_flat(const double *in, double *out)\n{\n"
            f"  const casadi_real *arg[{f.sz_arg()}] = {{{args}}};\n"
            f"  casadi_real *res[{f.sz_res()}] = {{{ress}}};\n"
            f"  return {f.name()}(arg, res, iwork, work, 0);\n}}\n")
    (folder / "shim.c").write_text(shim)
    # CasADi's own file is built without -Werror/-pedantic (its output is not ours to hold to them);
    # the optimisation and floating-point flags are the runtime's
    lib_path = compile_shared([folder / f"{name}_gen.c", folder / "shim.c"], [folder],
                              extra_flags=("-Wno-error", "-Wno-pedantic", "-Wno-unused-parameter",
                                           "-Wno-unused-variable", "-Wno-unused-function"), name=name)
    shutil.rmtree(folder, ignore_errors=True)
    lib = ctypes.CDLL(str(lib_path))
    return lib, ctypes.cast(lib.pneupass_casadi_flat, ctypes.c_void_p).value


def c_symbol(compiled_model, info: dict) -> str:
    """The C name of a manifest function's double flavour."""
    emitted = info.get("emitted_in", {}).get("double")
    return emitted["symbol"] if emitted else compiled_model.manifest["flavours"]["double"]["prefix"] + info["name"]


def _table_source(benches: list[FunctionBench]) -> str:
    protos = "\n".join(f"int {b.symbol}(const double *in, double *out);" for b in benches)
    rows = "\n".join(f'  {{"{b.name}", {b.symbol}, {b.n_in}, {b.n_out}}},' for b in benches)
    return ("/* Generated by bench/run.py: the functions bench/harness.c can call. */\n"
            "typedef int (*pneupass_function)(const double *in, double *out);\n"
            "struct pneupass_bench_entry { const char *name; pneupass_function fn; int n_in; int n_out; };\n"
            f"{protos}\n"
            "extern const struct pneupass_bench_entry PNEUPASS_BENCH_TABLE[];\n"
            f"const struct pneupass_bench_entry PNEUPASS_BENCH_TABLE[] = {{\n{rows}\n  {{0, 0, 0, 0}}}};\n")


def _totals(path: Path) -> int:
    return next(int(line.split()[1]) for line in path.read_text().splitlines() if line.startswith("totals:"))


def count_instructions(compiled_model, benches: list[FunctionBench], calls: int) -> dict[str, float | None]:
    """Instructions per call of each function under callgrind (None when valgrind is missing).

    Collection is on only inside the generated functions (``--toggle-collect`` on each exact symbol,
    so static helpers they call stay inside), libm calls included; dynamic symbols are bound at
    load (``-z now``) so no lazy binding is counted.
    """
    from runtime.build import HOST_FLAGS, compiler

    valgrind = shutil.which("valgrind")
    if valgrind is None or not benches:
        return {b.name: None for b in benches}
    folder = compiled_model.folder
    manifest = compiled_model.manifest
    sources = [folder / f for f in manifest.get("sources", {}).get("double", [manifest["flavours"]["double"]["c"]])]
    have_cg = Path("/usr/include/valgrind/callgrind.h").exists()
    toggles = [f"--toggle-collect={b.symbol}" for b in benches]
    with tempfile.TemporaryDirectory(prefix="pneupass-bench-") as tmp:
        tmp = Path(tmp)
        (tmp / "table.c").write_text(_table_source(benches))
        exe = tmp / "harness"
        flags = [f for f in HOST_FLAGS if f != "-fPIC"]
        cmd = [compiler(), *flags, "-DPNEUPASS_BENCH_MAIN", *(["-DPNEUPASS_HAVE_CALLGRIND"] if have_cg else []),
               f"-I{folder}", str(HARNESS_C), str(tmp / "table.c"), *map(str, sources), "-o", str(exe), "-lm",
               "-Wl,-z,now"]
        subprocess.run(cmd, check=True, capture_output=True, text=True)
        args = [str(calls)]
        for b in benches:
            path = tmp / f"{b.name}.bin"
            b.points.astype("<f8").tofile(path)
            args += [b.name, str(path)]
        if have_cg:  # one run, one dump per function (client requests in the harness)
            subprocess.run([valgrind, "--tool=callgrind", *toggles, f"--callgrind-out-file={tmp}/cg.out", str(exe),
                            *args], check=True, capture_output=True, text=True)
            counts = {}
            for dump in tmp.glob("cg.out.*"):
                trigger = [line.split("Client Request: ", 1)[1].strip() for line in dump.read_text().splitlines()
                           if line.startswith("desc: Trigger: Client Request: ")]
                if trigger:
                    counts[trigger[0]] = _totals(dump) / calls
            return {b.name: counts.get(b.name) for b in benches}
        out = {}  # no client requests: one run per function, N calls minus 0 calls
        for b in benches:
            totals = []
            for n in (calls, 0):
                subprocess.run([valgrind, "--tool=callgrind", *toggles, f"--callgrind-out-file={tmp}/one.out",
                                str(exe), str(n), b.name, str(tmp / f"{b.name}.bin")],
                               check=True, capture_output=True, text=True)
                totals.append(_totals(tmp / "one.out"))
            out[b.name] = (totals[0] - totals[1]) / calls
        return out


# ----------------------------------------------------------------------------------------------
# closed loop and generation
# ----------------------------------------------------------------------------------------------
DEFAULT_SCENARIOS = ("hpa_iso_free", "hpa_adb_free")  # the free-motion scenario of each model; first = default


def bench_loop(functions: dict, generated_dir: Path, models: list[str], settings: Settings, log=sys.stderr) -> dict:
    """Real-time factor and Python overhead per control step of the default closed-loop scenarios.

    ``realtime_factor``: simulated time over the wall time of the whole ``simulate()`` call (model
    already loaded; set-up, loop, log and metrics included); ``loop_realtime_factor`` the same over
    the hot loop alone (simulate's own ``wall_seconds``). ``overhead_us_per_step``: the loop's wall
    time per control step minus the C time of the calls it makes, ``controller_step`` once and
    ``plant_step`` ``calls_per_step`` times, each at its ``c_ns`` from the harness in this run. The
    harness calls one function over and over (warm caches), the loop alternates them with Python,
    so cache misses of the loop count as overhead here.
    """
    if not (PROJECT_ROOT / "runtime" / "simulate.py").exists():
        return {"overhead_us_per_step": None, "realtime_factor": None,
                "status": "not yet measurable: runtime/simulate.py does not exist"}
    try:
        from runtime.scenarios import load_scenario
        from runtime.simulate import simulate
    except ImportError as exc:
        return {"overhead_us_per_step": None, "realtime_factor": None,
                "status": f"not yet measurable: runtime/simulate.py does not import: {exc}"}
    from runtime.library import load

    scenarios = {}
    for name in DEFAULT_SCENARIOS:
        model_name = name.split("_free")[0]
        if model_name not in models:
            continue
        ctrl = functions.get(f"{model_name}/controller_step", {})
        plant = functions.get(f"{model_name}/plant_step", {})
        if not (generated_dir / model_name / "manifest.json").exists():
            continue
        try:
            scenario = load_scenario(name, generated_dir=generated_dir)
            load(model_name, generated_dir=generated_dir)  # compiled before the clock starts
            simulate(scenario, progress=False, generated_dir=generated_dir)  # warm-up
            best = _fastest_simulation(simulate, scenario, generated_dir, settings.loop_runs)
            python_loop = (_fastest_simulation(simulate, scenario, generated_dir, settings.loop_runs, c_loop=False)
                           if settings.python_loop else None)
        except Exception as exc:  # noqa: BLE001 - the loop is someone else's moving target: report, go on
            scenarios[name] = {"status": f"simulate failed: {type(exc).__name__}: {str(exc)[:300]}"}
            print(f"bench: loop {name}: {scenarios[name]['status']}", file=log)
            continue
        total, result = best
        metrics = result.metrics
        steps = metrics["steps"]
        calls = result.extra.get("calls_per_step", 1)
        row = {
            "scenario": name, "steps": steps, "simulated_s": metrics["duration"], "simulate_wall_s": total,
            "loop_wall_s": metrics["wall_seconds"], "realtime_factor": metrics["duration"] / total,
            "loop_realtime_factor": metrics["realtime_factor"], "plant_calls_per_step": calls,
            "wall_us_per_step": 1e6 * metrics["wall_seconds"] / steps, "nan_count": metrics.get("nan_count"),
        }
        if python_loop is not None:
            row["python_loop_wall_us_per_step"] = 1e6 * python_loop[1].metrics["wall_seconds"] / steps
            row["python_loop_realtime_factor"] = metrics["duration"] / python_loop[0]
        if ctrl.get("status") == "ok" and plant.get("status") == "ok":
            c_us = (ctrl["c_ns"] + calls * plant["c_ns"]) / 1000.0
            row["c_us_per_step"] = c_us
            row["overhead_us_per_step"] = row["wall_us_per_step"] - c_us
            if python_loop is not None:
                row["python_loop_overhead_us_per_step"] = row["python_loop_wall_us_per_step"] - c_us
        else:
            row["overhead_us_per_step"] = None
            row["status"] = "controller_step or plant_step not benchmarked: no C time to subtract"
        scenarios[name] = row
        print(f"bench: loop {name}: {row['realtime_factor']:.0f}x real time, "
              f"{row['wall_us_per_step']:.1f} us/step", file=log)
    measured = [scenarios[n] for n in DEFAULT_SCENARIOS if "realtime_factor" in scenarios.get(n, {})]
    if not measured:
        return {"overhead_us_per_step": None, "realtime_factor": None, "scenarios": scenarios,
                "status": "not yet measurable: no default scenario ran"}
    default = measured[0]
    return {"overhead_us_per_step": default["overhead_us_per_step"], "realtime_factor": default["realtime_factor"],
            "default_scenario": default["scenario"], "scenarios": scenarios}


def _fastest_simulation(simulate, scenario, generated_dir: Path, runs: int, c_loop: bool | None = None):
    """``(seconds, result)`` of the fastest of ``runs`` ``simulate()`` calls; ``c_loop=False``
    runs the steps in Python (``runtime.simulate.C_LOOP``); None if simulate has no such switch."""
    import runtime.simulate as sim

    if c_loop is not None and not hasattr(sim, "C_LOOP"):
        return None
    saved = getattr(sim, "C_LOOP", None)
    try:
        if c_loop is not None:
            sim.C_LOOP = c_loop
        best = None
        for _ in range(runs):
            t0 = time.perf_counter()
            result = simulate(scenario, progress=False, generated_dir=generated_dir)
            total = time.perf_counter() - t0
            if best is None or total < best[0]:
                best = (total, result)
        return best
    finally:
        if saved is not None:
            sim.C_LOOP = saved


def bench_generate(models: list[str] | None = None) -> dict:
    """Full and no-change regeneration of every model (or of ``models``), each in a fresh process
    (imports included), into a temporary folder."""
    code = ("import sys; from derive.generate import generate; "
            "generate(sys.argv[3:] or None, outroot=sys.argv[1], force=sys.argv[2] == 'force', "
            "log=open('/dev/null', 'w'))")
    with tempfile.TemporaryDirectory(prefix="pneupass-bench-gen-") as tmp:
        times = {}
        for what, force in (("full_s", "force"), ("nochange_s", "no")):
            t0 = time.perf_counter()
            proc = subprocess.run([sys.executable, "-c", code, tmp, force, *(models or [])], cwd=PROJECT_ROOT,
                                  capture_output=True, text=True)
            times[what] = time.perf_counter() - t0
            if proc.returncode != 0:
                return {"full_s": None, "nochange_s": None, "status": f"generate failed: {proc.stderr[-500:]}"}
        times["models"] = sorted(p.name for p in Path(tmp).iterdir() if not p.name.startswith("."))
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import derive.generate"], cwd=PROJECT_ROOT, check=True)
    times["import_s"] = time.perf_counter() - t0
    times["all_models"] = models is None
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


def _model_names(generated_dir: Path) -> list[str]:
    return sorted(p.name for p in Path(generated_dir).glob("*") if (p / "manifest.json").exists())


_INLINED: dict[str, dict] = {}


FLOOR_FUNCTIONS = ("controller_step", )  # functions whose floors (libm, throughput) are measured


def _comparator_spec(model, specs: dict, name: str):
    """The spec the CasADi and sympy comparators are built from: ``specs[name]``, or where its SX
    function calls a ``never_inline`` function (the shared Halley step of derive/equilibrium.py,
    which the generated C calls as one static function) the same function built with that step
    inlined, as a CasADi user writing the iteration would have it; the values are the same."""
    import casadi as ca

    from derive.catalog import functions_for
    from derive.equilibrium import inlined_steps

    f = specs[name].casadi_function()
    if not any(f.instruction_id(k) == ca.OP_CALL for k in range(f.n_instructions())):
        return specs[name]
    if model.name not in _INLINED:
        with inlined_steps():
            _INLINED[model.name] = {s.name: s for s in functions_for(model)}
            for s in _INLINED[model.name].values():
                s.casadi_function()  # built (and cached) while the step is inlined
    return _INLINED[model.name][name]


CONTROLLER = "controller_step"


def closed_loop_points(model_name: str, generated_dir: Path, n: int) -> tuple[np.ndarray | None, str]:
    """``n`` inputs of ``controller_step`` evenly spaced over every control step of the model's shipped
    scenarios (bench/controller_counts.py ``closed_loop_inputs``: the state, measurement and gains the
    controller saw), and what they are; ``(None, why)`` when the model has no scenario."""
    from .controller_counts import closed_loop_inputs

    try:
        rows = closed_loop_inputs(model_name, generated_dir)
    except ValueError:  # no scenario of this model: np.vstack of nothing
        return None, "operating points (bench/points.py): the model has no shipped scenario"
    pick = np.unique(np.linspace(0, len(rows) - 1, n).round().astype(int))
    return (np.ascontiguousarray(rows[pick]),
            f"closed loop: {len(pick)} of the {len(rows)} control steps of the shipped scenarios, evenly spaced")


def m4f_figures(model_name: str, generated_dir: Path) -> dict:
    """``controller_step`` on QEMU's Cortex-M4F (``pneupass firmware``'s measurement: float32, -Os,
    the closed-loop golden vectors): instructions per call, mean and slowest, and the firmware's text
    with its libm; ``{"status": why}`` without the ARM toolchain."""
    from runtime import firmware

    missing = firmware.missing_tools()
    if missing:
        return {"status": "not measured: " + ", ".join(missing) + " missing"}
    with tempfile.TemporaryDirectory(prefix="pneupass-bench-m4f-") as tmp:
        report = firmware.firmware_report(model_name, [CONTROLLER], folder=Path(tmp), generated_dir=generated_dir)
    fn = report["functions"][CONTROLLER]
    text = firmware.firmware_text(report)
    return {"status": "ok", "instructions_mean": fn["instructions_per_call"], "instructions_max": fn["instructions_max"],
            "firmware_text_bytes": sum(text.values()), "firmware_text_parts": text}


def run(quick: bool = False, models: list[str] | None = None, only: list[str] | None = None,
        out: Path | None = RESULTS_PATH, log=sys.stderr, with_loop: bool = True,
        with_generate: bool = True, generated_dir: Path | None = None) -> dict:
    """Run the benchmark; write ``out`` (unless None) and return the results.

    ``generated_dir`` (default the checkout's generated/) lets a work-in-progress generation be measured.
    """
    from derive.catalog import functions_for
    from derive.generate import is_current
    from derive.modelfile import load_model
    from runtime.library import load
    from runtime.paths import GENERATED_DIR, MODELS_DIR

    generated_dir = Path(generated_dir or GENERATED_DIR)

    t_start = time.perf_counter()
    settings = QUICK if quick else FULL
    results: dict = {"functions": {}, "loop": {}, "generate": {}, "machine": machine_info(settings, quick),
                     "tools": TOOLS}
    harness = _harness_library()
    rng = np.random.default_rng(20140501)
    results["machine"]["generated_dir"] = str(generated_dir)
    phases: dict[str, float] = {}
    latencies = None  # bench/latency.py, measured once per run at the first floor
    for model_name in models or _model_names(generated_dir):
        model = load_model(MODELS_DIR / f"{model_name}.toml")
        compiled = load(model_name, generated_dir=generated_dir)
        current = is_current(model, generated_dir / model_name)
        results["machine"].setdefault("design_process", {})[model_name] = compiled.manifest["design_process"]
        results["machine"].setdefault("family", {})[model_name] = model.family
        t0 = time.perf_counter()
        specs = {s.name: s for s in functions_for(model)}
        phases[f"{model_name}_derive_s"] = time.perf_counter() - t0
        generated = list(compiled.functions)
        names = list(only) if only else list(REQUIRED) + [
            n for n in generated if n not in REQUIRED and (settings.every_function or n in LOOP_FUNCTIONS)]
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
            light = quick and name not in REQUIRED and not only  # loop functions: C time only in --quick
            methods = ("c", "runtime") if light else METHODS
            t0 = time.perf_counter()
            points, points_source = None, "operating points (bench/points.py)"
            if name == CONTROLLER:
                points, points_source = closed_loop_points(model_name, generated_dir, settings.n_points)
            b = FunctionBench(compiled, model, _comparator_spec(model, specs, name), settings, harness, rng, methods,
                              points)
            agreement, nonfinite = b.agreement()
            t1 = time.perf_counter()
            figures, ratios, spread = time_methods(b, settings)
            phases[f"{key}_setup_s"], phases[f"{key}_timing_s"] = t1 - t0, time.perf_counter() - t1
            info = compiled.functions[name].info
            results["functions"][key] = {
                "status": "ok",
                **{f"{m}_ns": figures.get(m) for m in METHODS},
                "c_instructions": None,
                "ratios": ratios,
                "spread_median_over_min": spread,
                "agreement_vs_c": agreement,
                "nonfinite_points": nonfinite,
                "operations": info.get("operations", {}).get("total"),
                "casadi_instructions": b.casadi.n_instructions(),
                "sympy_source": b.sympy_source,
                "lambdify_build_s": b.lambdify_build_s,
                "generated_is_current": current,
                "points": points_source,
                **({"not_measured": "CasADi VM and lambdify skipped in --quick (loop function)"} if light else {}),
            }
            benches.append(b)
        t0 = time.perf_counter()
        counts = count_instructions(compiled, benches, settings.callgrind_calls)
        phases[f"{model_name}_callgrind_s"] = time.perf_counter() - t0
        for b in benches:
            results["functions"][f"{model_name}/{b.name}"]["c_instructions"] = counts.get(b.name)
            if b.name in FLOOR_FUNCTIONS:  # the libm and throughput floors (bench/floor.py)
                from .floor import libm_floor
                from .latency import measure_latencies

                t0 = time.perf_counter()
                if latencies is None:
                    latencies = measure_latencies()
                results["functions"][f"{model_name}/{b.name}"]["libm_floor"] = libm_floor(
                    compiled, b.symbol, b.points, b.n_in, b.n_out, harness, settings.rounds, settings.block_s,
                    b.casadi, latencies, table_ns=results["functions"][f"{model_name}/{b.name}"]["c_ns"])
                phases[f"{model_name}/{b.name}_floor_s"] = time.perf_counter() - t0
        if any(b.name == CONTROLLER for b in benches):
            t0 = time.perf_counter()
            results["functions"][f"{model_name}/{CONTROLLER}"]["cortex_m4f"] = m4f_figures(model_name, generated_dir)
            phases[f"{model_name}_m4f_s"] = time.perf_counter() - t0
    model_names = models or _model_names(generated_dir)
    phases["functions_s"] = time.perf_counter() - t_start
    t0 = time.perf_counter()
    results["loop"] = (bench_loop(results["functions"], generated_dir, model_names, settings, log) if with_loop
                       else {"status": "skipped"})
    phases["loop_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    results["generate"] = bench_generate(None if models is None else list(models)) if with_generate else {
        "status": "skipped"}
    phases["generate_s"] = time.perf_counter() - t0
    results["machine"]["phases"] = phases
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
def check_targets(results: dict) -> list[dict]:
    """Each target of the issue with the measured figure; ``met`` is None when not measurable or when
    the measurement was disturbed (``disturbed``: the floor's batches disagree, bench/floor.py)."""
    rows = []

    def add(what, measured, limit, at_least, tool, disturbed=False):
        met = None if measured is None or disturbed else (measured >= limit if at_least else measured <= limit)
        rows.append({"target": what, "measured": measured, "limit": limit,
                     "at_least" if at_least else "at_most": limit, "met": met, "tool": tool,
                     **({"disturbed": True} if disturbed else {})})

    models = sorted({k.split("/")[0] for k in results["functions"]})
    for m in models:
        r = results["functions"].get(f"{m}/controller_step", {})
        ok = r.get("status") == "ok"
        add(f"{m}/controller_step: C vs CasADi's own generated C, x faster",
            r["ratios"].get("casadi_c_over_c") if ok else None, 2.0, True, "ratio of least times over the same rounds")
        add(f"{m}/controller_step: C vs CasADi VM map, x faster per point",
            r["ratios"]["casadi_vm_map_over_c"] if ok else None, 10.0, True, "ratio of least times over the same rounds")
        add(f"{m}/controller_step: C vs scalar lambdify, x faster",
            r["ratios"]["lambdify_over_c"] if ok else None, 100.0, True, "ratio of least times over the same rounds")
        # issue 17's instruction targets are the single-DOF amplifier's (hpa_adb 3000, hpa_iso 1800)
        if results["machine"].get("family", {}).get(m, "amplifier") == "amplifier":
            limit = 3000.0 if results["machine"].get("design_process", {}).get(m) == "adiabatic" else 1800.0
            add(f"{m}/controller_step: x86 instructions per call", r.get("c_instructions") if ok else None,
                limit, False, "callgrind")
        floor = r.get("libm_floor") if ok else None
        add(f"{m}/controller_step: C over its throughput floor (libm calls and executed arithmetic, no dependencies)",
            floor.get("throughput_ratio") if floor else None, 1.5, False,
            "bench/floor.py: callgrind + objdump census of the executed arithmetic, replayed with the libm calls; "
            "least times over the same rounds", disturbed=bool(floor and floor.get("disturbed")))
    loop = results.get("loop", {})
    add("runtime overhead per control step, us", loop.get("overhead_us_per_step"), 5.0, False, "perf_counter")
    add("closed-loop simulation, x real time", loop.get("realtime_factor"), 100.0, True, "perf_counter")
    gen = results.get("generate", {})
    add("full regeneration of all models, s", gen.get("full_s") if gen.get("all_models") else None, 60.0, False,
        "perf_counter, fresh process")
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


def _floor_rows(results: dict) -> list[tuple[str, dict]]:
    """(function key, its ``libm_floor`` entry) of every function whose floors were measured."""
    return [(key, r["libm_floor"]) for key, r in results["functions"].items()
            if r.get("status") == "ok" and r.get("libm_floor")]


def format_table(results: dict) -> str:
    cols = [("function", 34), ("C ns", 8), ("C instr", 8), ("CasADi C ns", 11), ("runtime ns", 10),
            ("VM call ns", 10), ("VM map ns/pt", 12), ("lambdify ns", 11), ("numpy ns/pt", 11),
            ("CasADi C/C", 10), ("map/C", 7), ("lambdify/C", 10)]
    lines = ["  ".join(f"{c:>{w}}" if i else f"{c:<{w}}" for i, (c, w) in enumerate(cols))]
    for key, r in results["functions"].items():
        if r.get("status") != "ok":
            lines.append(f"{key:<34}  {r.get('status')}")
            continue
        vals = [r["c_ns"], r["c_instructions"], r.get("casadi_c_ns"), r["runtime_ns"], r["casadi_vm_call_ns"],
                r["casadi_vm_map_ns"], r["lambdify_ns"], r["numpy_vector_ns"], r["ratios"].get("casadi_c_over_c"),
                r["ratios"].get("casadi_vm_map_over_c"), r["ratios"].get("lambdify_over_c")]
        lines.append("  ".join([f"{key:<34}"] + [f"{_fmt(v):>{w}}" for v, (_, w) in zip(vals, cols[1:])]))
    floors = _floor_rows(results)
    if floors:
        lines.append("")
        lines.append("floors (bench/floor.py; the function and both floors on the points of the most common libm "
                     "sequence, same rounds):")
        for key, f in floors:
            lines.append(f"  {key}: C {_fmt(f['c_ns'])} ns on {f['points']}/{f['points_total']} points; libm floor "
                         f"{_fmt(f['floor_ns'])} ns ({f['libm_calls']} calls), C / libm floor {_fmt(f['ratio'])} "
                         f"(reported); throughput floor {_fmt(f.get('throughput_floor_ns'))} ns, "
                         f"C / throughput floor {_fmt(f.get('throughput_ratio'))} (target <= 1.5)"
                         + (f" ({f['throughput_status']})" if f.get("throughput_status") else "")
                         + (f"; its {len(f['throughput_batches'])} batches' ratios spread "
                            f"{f['throughput_ratio_spread']:.2f}x, {f['throughput_batches_agreeing']} of them "
                            f"within {round((DISTURBED_SPREAD - 1) * 100)} % of the ratio"
                            + (f"; the step on all {f['points_total']} points {_fmt(f['all_points_ns'])} ns here, "
                               f"{_fmt(f['table_ns'])} ns in the table" if f.get("all_points_ns") is not None else "")
                            + (": DISTURBED" if f.get("disturbed") else "")
                            if f.get("throughput_batches") else ""))
            if f.get("latency_floor_ns") is not None:
                lines.append(f"    latency floor (bench/latency.py, critical path) {_fmt(f['latency_floor_ns'])} ns, "
                             f"C / latency floor {_fmt(f['latency_ratio'])}; C / the larger floor "
                             f"{_fmt(f.get('bound_ratio'))} (reported)")
            if f.get("classes_per_call"):
                lines.append("    executed per call: " + ", ".join(
                    f"{c} {_fmt(v)}" for c, v in f["classes_per_call"].items() if v) + "; rest " + ", ".join(
                    f"{c} {_fmt(v)}" for c, v in f["rest_per_call"].items()))
    loop, gen = results.get("loop", {}), results.get("generate", {})
    lines.append("")
    lines.append(f"loop ({loop.get('default_scenario', 'default scenario')}): overhead "
                 f"{_fmt(loop.get('overhead_us_per_step'))} us/step above the C calls, "
                 f"real-time factor {_fmt(loop.get('realtime_factor'))}"
                 + (f"  ({loop['status']})" if loop.get("status") else ""))
    for name, row in loop.get("scenarios", {}).items():
        if "wall_us_per_step" not in row:
            lines.append(f"  {name}: {row.get('status')}")
            continue
        lines.append(f"  {name}: {_fmt(row['wall_us_per_step'])} us/step (C calls {_fmt(row.get('c_us_per_step'))}), "
                     f"{_fmt(row['realtime_factor'])}x real time (loop alone {_fmt(row['loop_realtime_factor'])}x)"
                     + (f"; steps in Python: {_fmt(row['python_loop_wall_us_per_step'])} us/step, "
                        f"{_fmt(row['python_loop_realtime_factor'])}x" if "python_loop_wall_us_per_step" in row else ""))
    lines.append(f"generate: full {_fmt(gen.get('full_s'))} s, no change {_fmt(gen.get('nochange_s'))} s"
                 + (f" (python + import derive.generate alone {_fmt(gen.get('import_s'))} s)" if "import_s" in gen else "")
                 + (f"  ({gen['status']})" if gen.get("status") else ""))
    lines.append("")
    if controller_rows(results):
        lines += [format_controllers(results), ""]
    lines.append("targets:")
    for t in results.get("targets", []):
        mark = ("disturbed: the floor's rounds disagree (batches, or the step's time with the table's), "
                "run again on an idle machine" if t.get("disturbed")
                else {True: "met", False: "MISSED", None: "not measurable yet"}[t["met"]])
        rel = ">=" if "at_least" in t else "<="
        lines.append(f"  {t['target']:<62} {_fmt(t['measured']):>9} {rel} {_fmt(t['limit']):<6} {mark}")
    if any(t["met"] is False for t in results.get("targets", [])):
        lines.append("  a missed target's measured cause and what would fix it: docs/performance.md, issue 17's "
                     "third round and its latency floor (the controller steps are about 2x both their "
                     "throughput floor and their critical path: neither bounds them; they run at about 3.5 "
                     "instructions per cycle, and only fewer instructions close the gap)")
    m = results["machine"]
    lines.append("")
    lines.append(f"machine: {m['cpu']}, {m['cores']} cores, load {m['load_average_start'][0]:.2f} -> "
                 f"{m.get('load_average_end', [float('nan')])[0]:.2f}; {m['compiler']} {m['c_flags']}; "
                 f"python {m['python']}, numpy {m['numpy']}, sympy {m['sympy']}, casadi {m['casadi']}; "
                 f"{m['bench_wall_s']:.1f} s{' (quick)' if m['quick'] else ''}")
    return "\n".join(lines)


def controller_rows(results: dict) -> list[dict]:
    """One row per model's ``controller_step`` (issue 17's table): the C loop, CasADi's C, the CasADi
    VM called and mapped, lambdify, x86 and Cortex-M4F instructions."""
    rows = []
    for key, r in results["functions"].items():
        if not key.endswith("/" + CONTROLLER) or r.get("status") != "ok":
            continue
        m4f = r.get("cortex_m4f") or {}
        rows.append({"model": key.split("/")[0], "points": r.get("points"), "c_ns": r["c_ns"],
                     "casadi_c_ns": r.get("casadi_c_ns"), "casadi_c_over_c": r["ratios"].get("casadi_c_over_c"),
                     "vm_call_ns": r.get("casadi_vm_call_ns"), "vm_map_ns": r.get("casadi_vm_map_ns"),
                     "vm_map_over_c": r["ratios"].get("casadi_vm_map_over_c"), "lambdify_ns": r.get("lambdify_ns"),
                     "x86_instructions": r.get("c_instructions"), "m4f_mean": m4f.get("instructions_mean"),
                     "m4f_max": m4f.get("instructions_max"), "m4f_text_bytes": m4f.get("firmware_text_bytes"),
                     "m4f_status": m4f.get("status")})
    return rows


CONTROLLER_COLUMNS = (("model", "model"), ("C ns", "c_ns"), ("CasADi's C ns", "casadi_c_ns"),
                      ("CasADi's C / C", "casadi_c_over_c"), ("VM call ns", "vm_call_ns"),
                      ("VM map ns/point", "vm_map_ns"), ("VM map / C", "vm_map_over_c"),
                      ("lambdify ns", "lambdify_ns"), ("x86 instructions", "x86_instructions"),
                      ("M4F mean", "m4f_mean"), ("M4F max", "m4f_max"), ("M4F text B", "m4f_text_bytes"))


def format_controllers(results: dict, markdown: bool = False) -> str:
    rows = controller_rows(results)
    if not rows:
        return ""
    cells = [[r[k] if k == "model" else _fmt(r[k]) for _, k in CONTROLLER_COLUMNS] for r in rows]
    sources = sorted({r["points"] for r in rows if r["points"]})
    notes = [f"points: {s}" for s in sources] + [f"{r['model']} Cortex-M4F: {r['m4f_status']}" for r in rows
                                                 if r["m4f_status"] not in (None, "ok")]
    if markdown:
        head = "| " + " | ".join(c for c, _ in CONTROLLER_COLUMNS) + " |"
        rule = "|---|" + "---:|" * (len(CONTROLLER_COLUMNS) - 1)
        return "\n".join([head, rule] + ["| " + " | ".join(map(str, c)) + " |" for c in cells] + [""] +
                          [f"- {n}" for n in notes])
    widths = [max(len(c), *(len(str(row[i])) for row in cells)) for i, (c, _) in enumerate(CONTROLLER_COLUMNS)]
    lines = ["controller steps (issue 17):",
             "  ".join(f"{c:<{w}}" if i == 0 else f"{c:>{w}}" for i, ((c, _), w) in enumerate(zip(CONTROLLER_COLUMNS, widths)))]
    lines += ["  ".join(f"{v:<{w}}" if i == 0 else f"{v:>{w}}" for i, (v, w) in enumerate(zip(map(str, c), widths)))
              for c in cells]
    return "\n".join(lines + [f"  {n}" for n in notes])


def format_markdown(results: dict) -> str:
    """The results as the Markdown tables of docs/performance.md."""
    head = ("| function | C ns | C instructions | CasADi's C ns | runtime ns | VM call ns | VM map ns/point "
            "| lambdify ns | NumPy ns/point | CasADi's C / C | VM map / C | lambdify / C |\n"
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    rows = [head]
    for key, r in results["functions"].items():
        if r.get("status") != "ok":
            rows.append(f"| {key} | {r.get('status')} | | | | | | | | | | |")
            continue
        vals = [r["c_ns"], r["c_instructions"], r.get("casadi_c_ns"), r["runtime_ns"], r["casadi_vm_call_ns"],
                r["casadi_vm_map_ns"], r["lambdify_ns"], r["numpy_vector_ns"], r["ratios"].get("casadi_c_over_c"),
                r["ratios"].get("casadi_vm_map_over_c"), r["ratios"].get("lambdify_over_c")]
        rows.append(f"| {key} | " + " | ".join(_fmt(v) for v in vals) + " |")
    floors = _floor_rows(results)
    if floors:
        rows += ["", "| floors | points | C ns | libm calls | libm floor ns | C / libm floor | throughput floor ns "
                 "| C / throughput floor | latency floor ns | C / larger floor | add/sub | mul | div | sqrt | min/max "
                 "| compare | logic | convert | rest (move, load, store, branch, integer) |",
                 "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
        for key, f in floors:
            c = f.get("classes_per_call") or {}
            rest = f.get("rest_per_call") or {}
            rows.append(f"| {key} | {f['points']}/{f['points_total']} | " + " | ".join(_fmt(v) for v in (
                f["c_ns"], f["libm_calls"], f["floor_ns"], f["ratio"], f.get("throughput_floor_ns"),
                f.get("throughput_ratio"), f.get("latency_floor_ns"), f.get("bound_ratio"), *(c.get(k) for k in ("add", "mul", "div", "sqrt", "minmax", "compare",
                                                               "logic", "convert")))) + " | "
                        + (", ".join(_fmt(rest.get(k)) for k in ("move", "load", "store", "branch", "integer"))
                           if rest else "-") + " |")
    loop = results.get("loop", {})
    rows += ["", "| closed loop | us per step | C calls us | overhead us | x real time (simulate) | x real time "
             "(loop) | steps in Python: us per step | x real time |", "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for name, row in loop.get("scenarios", {}).items():
        if "wall_us_per_step" not in row:
            rows.append(f"| {name} | {row.get('status')} | | | | | | |")
            continue
        rows.append(f"| {name} | " + " | ".join(_fmt(row.get(k)) for k in (
            "wall_us_per_step", "c_us_per_step", "overhead_us_per_step", "realtime_factor", "loop_realtime_factor",
            "python_loop_wall_us_per_step", "python_loop_realtime_factor")) + " |")
    gen = results.get("generate", {})
    rows += ["", "| generation | s |", "|---|---:|", f"| full, all models | {_fmt(gen.get('full_s'))} |",
             f"| no change | {_fmt(gen.get('nochange_s'))} |",
             f"| Python start + `import derive.generate` alone | {_fmt(gen.get('import_s'))} |"]
    if controller_rows(results):
        rows += ["", format_controllers(results, markdown=True)]
    rows += ["", "| target | measured | limit | |", "|---|---:|---:|---|"]
    for t in results.get("targets", []):
        mark = ("disturbed" if t.get("disturbed")
                else {True: "met", False: "**missed**", None: "not measurable"}[t["met"]])
        rel = ">=" if "at_least" in t else "<="
        rows.append(f"| {t['target']} | {_fmt(t['measured'])} | {rel} {_fmt(t['limit'])} | {mark} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    import argparse

    p = argparse.ArgumentParser(prog="pneupass bench", description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="fewer rounds and points (about 7 min for the 13 models here)")
    p.add_argument("--out", default=str(RESULTS_PATH), help="results JSON (default bench/results.json)")
    p.add_argument("--model", action="append", help="only this model (repeatable)")
    p.add_argument("--function", action="append", help="only this function (repeatable)")
    p.add_argument("--generated", help="generated folder to measure (default the checkout's generated/)")
    p.add_argument("--markdown-from", metavar="RESULTS", help="print a results file as Markdown tables; run nothing")
    args = p.parse_args(argv)
    if args.markdown_from:
        print(format_markdown(json.loads(Path(args.markdown_from).read_text())))
        return 0
    results = run(quick=args.quick, models=args.model, only=args.function, out=Path(args.out),
                  generated_dir=Path(args.generated) if args.generated else None)
    print(format_table(results))
    print(f"\nresults: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
