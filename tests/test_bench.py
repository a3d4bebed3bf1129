"""The benchmark machinery (bench/): the SX -> sympy reverse translator and one quick end-to-end run.

No timing thresholds here: the targets are checked and reported by `make bench` itself.
"""
from __future__ import annotations

import json
import math
import shutil

import casadi as ca
import mpmath
import numpy as np
import pytest

from bench import run as bench_run
from bench.points import sample
from bench.sx_to_sympy import ReverseTranslationError, lambdify, to_casadi, to_sympy
from conftest import IN_CI, ROOT
from reference import Reference

ROUND_TRIP_FUNCTIONS = ("valve_flow", "valve_flows", "actuator_force", "chamber_pressure_rate")


def _round_trip(f: ca.Function) -> ca.Function:
    """SX -> sympy (bench/sx_to_sympy.py) -> SX again (derive/translate.py, written independently)."""
    sx_in = [ca.SX.sym(f.name_in(i), f.nnz_in(i)) for i in range(f.n_in())]
    return ca.Function("back", sx_in, to_casadi(to_sympy(f), sx_in))


def _evaluate(f: ca.Function, columns: list[np.ndarray]) -> np.ndarray:
    res = f.map(columns[0].shape[1])(*columns)
    res = res if isinstance(res, (list, tuple)) else [res]
    return np.vstack([np.asarray(r) for r in res])


def _columns(f: ca.Function, points: np.ndarray) -> list[np.ndarray]:
    out, o = [], 0
    for i in range(f.n_in()):
        n = f.nnz_in(i)
        out.append(points[:, o:o + n].T.copy())
        o += n
    return out


@pytest.mark.parametrize("name", ROUND_TRIP_FUNCTIONS)
def test_round_trip_is_bit_exact_on_emitted_functions(name, specs, compiled, model):
    """[R] bench/sx_to_sympy.py: translating an emitted function to sympy and back computes the same bits."""
    f = specs[name].casadi_function()
    points = sample(compiled[name].info, model, 2000, np.random.default_rng(1))
    cols = _columns(f, points)
    original = _evaluate(f, cols)
    back = _evaluate(_round_trip(f), cols)
    assert np.all(np.isfinite(original))
    assert np.array_equal(original, back)


@pytest.mark.parametrize("name", ("valve_flow", "chamber_pressure_rate"))
def test_translated_expression_matches_spec_sympy(name, specs, compiled, model):
    """The translated-back expression, evaluated in 40-digit mpmath, equals the spec's own sympy expression."""
    spec = specs[name]
    modules = [{"expm1": mpmath.expm1, "log1p": mpmath.log1p, "Max": max, "Min": min}, "mpmath"]
    translated = lambdify(to_sympy(spec.casadi_function()), modules=modules)
    ref = Reference(spec)
    points = sample(compiled[name].info, model, 200, np.random.default_rng(2))
    for row in points:
        values = {p.name: row[k] for k, p in enumerate(spec.inputs)}
        expected = [ref(**values)[p.name] for p in spec.outputs]
        got = [float(v) for v in translated(*[mpmath.mpf(float(v)) for v in row])]
        assert np.allclose(got, expected, rtol=1e-13, atol=0.0), (row, got, expected)


def test_round_trip_of_every_supported_operation():
    """Comparisons, logic, if_else, min/max, sign, abs and the transcendental ops each survive the round trip."""
    x = ca.SX.sym("x", 3)
    a, b, c = x[0], x[1], x[2]
    outs = [
        ca.if_else(ca.logic_and(a < b, ca.logic_not(b <= c)), a * b - c, ca.sqrt(ca.fabs(c)) / b),
        ca.if_else(ca.logic_or(a == b, a != c), ca.fmin(a, c), ca.fmax(b, c)),
        ca.exp(a / 7) + ca.log(ca.fabs(b) + 1) + ca.expm1(c / 5) - ca.log1p(ca.fabs(a)),
        ca.sin(a) * ca.cos(b) + ca.tan(c / 10) + ca.tanh(a) + ca.atan2(b, c),
        ca.sign(a - b) + a ** 2 + 2 * b + 1 / c + (a < c) * b,
        ca.power(ca.fabs(a) + 1, b / 3),
    ]
    f = ca.Function("every_op", [x], [ca.vertcat(*outs)])
    points = np.random.default_rng(3).uniform(-3, 3, size=(5000, 3))
    points[::7, 1] = points[::7, 0]  # exercise a == b
    cols = [points.T.copy()]
    assert np.array_equal(_evaluate(f, cols), _evaluate(_round_trip(f), cols))


def test_unsupported_operation_is_refused():
    x = ca.SX.sym("x")
    with pytest.raises(ReverseTranslationError, match="operation"):
        to_sympy(ca.Function("uses_erf", [x], [ca.erf(x)]))


def test_comparison_used_as_number_becomes_indicator():
    x = ca.SX.sym("x", 2)
    fn = lambdify(to_sympy(ca.Function("ind", [x], [(x[0] < x[1]) * 3.0])))
    assert fn(1.0, 2.0) == [3.0] and fn(2.0, 1.0) == [0.0]


def test_quick_benchmark_end_to_end(tmp_path):
    """One function of one model through every method; JSON structure; every figure positive and finite."""
    out = tmp_path / "results.json"
    results = bench_run.run(quick=True, models=["hpa_iso"], only=["valve_flow", "no_such_function"], out=out)
    data = json.loads(out.read_text())
    assert set(data) >= {"functions", "loop", "generate", "machine", "targets"}
    row = data["functions"]["hpa_iso/valve_flow"]
    keys = ("c_ns", "c_instructions", "casadi_c_ns", "runtime_ns", "casadi_vm_call_ns", "casadi_vm_map_ns",
            "lambdify_ns", "numpy_vector_ns")
    for k in keys:
        assert isinstance(row[k], float) and math.isfinite(row[k]) and row[k] > 0, (k, row[k])
    assert all(math.isfinite(v) and v > 0 for v in row["ratios"].values())
    # the runtime calls the very machine code the harness times; the VM and NumPy compute the same function
    assert row["agreement_vs_c"]["runtime"] == 0.0
    assert row["agreement_vs_c"]["casadi_vm_map"] < 1e-12
    assert row["agreement_vs_c"]["casadi_c"] < 1e-12  # CasADi's own C of the same Function
    assert row["agreement_vs_c"]["numpy_vector"] < 1e-12
    assert row["nonfinite_points"] == 0
    assert data["functions"]["hpa_iso/no_such_function"]["status"] == "not yet generated"
    for k in ("full_s", "nochange_s"):
        assert math.isfinite(data["generate"][k]) and data["generate"][k] > 0
    assert {"overhead_us_per_step", "realtime_factor"} <= set(data["loop"])
    assert data["machine"]["cores"] >= 1 and data["machine"]["quick"] is True
    assert "hpa_iso/valve_flow" in bench_run.format_table(results)


def test_controller_step_is_benched_on_its_closed_loop_with_its_cortex_m4f_figures(tmp_path):
    """controller_step's points are rows of the shipped scenarios' closed loops (evenly spaced), its row
    carries the M4F measurement of ``pneupass firmware``, and the controller table shows both."""
    from bench.controller_counts import closed_loop_inputs
    from runtime import firmware as fw
    from runtime.paths import GENERATED_DIR

    rows = closed_loop_inputs("hpa_iso", GENERATED_DIR)
    points, source = bench_run.closed_loop_points("hpa_iso", GENERATED_DIR, 32)
    assert points.shape == (32, rows.shape[1]) and source.startswith(f"closed loop: 32 of the {len(rows)} ")
    assert np.array_equal(points[0], rows[0]) and np.array_equal(points[-1], rows[-1])
    assert all((rows == p).all(axis=1).any() for p in points)  # every point is a step the controller saw
    results = bench_run.run(quick=True, models=["hpa_iso"], only=["controller_step"], out=tmp_path / "r.json",
                            with_loop=False, with_generate=False)
    row = results["functions"]["hpa_iso/controller_step"]
    assert row["points"] == source
    floor = row["libm_floor"]  # its latency floor is walked on the floor's own points
    assert floor["latency_walk_agreement"] < 1e-9 and floor["latency_floor_ns"] > 0
    assert floor["latency_ratio"] == pytest.approx(floor["c_ns"] / floor["latency_floor_ns"])
    if floor.get("throughput_floor_ns"):
        assert floor["bound_ratio"] == pytest.approx(
            floor["c_ns"] / max(floor["throughput_floor_ns"], floor["latency_floor_ns"]))
    m4f = row["cortex_m4f"]
    if fw.missing_tools():
        assert m4f["status"].startswith("not measured") and not IN_CI, m4f
    else:
        assert m4f["status"] == "ok"
        assert 0 < m4f["instructions_mean"] <= m4f["instructions_max"]
        assert m4f["firmware_text_bytes"] == sum(m4f["firmware_text_parts"].values()) > 0
    (table_row, ) = bench_run.controller_rows(results)
    assert table_row["model"] == "hpa_iso" and table_row["x86_instructions"] == row["c_instructions"]
    table = bench_run.format_controllers(results, markdown=True)
    assert table.count("\n| hpa_iso |") == 1 and source in table


@pytest.mark.parametrize("scenario_name", ("hpa_iso_free", "hpa_adb_wall", "random adb resist, 2 plant calls"))
def test_c_loop_matches_python_loop(scenario_name, monkeypatch):
    """runtime/closed_loop.c runs simulate's steps with the same operations: the logs are identical bit for bit."""
    from runtime import simulate as sim
    from runtime.scenarios import load_scenario, random_scenario

    if scenario_name.startswith("random"):  # several plant calls per control step, every noise and quantum
        scenario = random_scenario(np.random.default_rng(7), "hpa_adb", "resist", duration=1.0, plant_substeps=40)
    else:
        scenario = load_scenario(scenario_name)
    logs = {}
    for c_loop in (False, True):
        monkeypatch.setattr(sim, "C_LOOP", c_loop)
        result = sim.simulate(scenario, progress=False)
        logs[c_loop] = result.log
    assert result.extra["calls_per_step"] == (2 if scenario_name.startswith("random") else 1)
    python, c = logs[False], logs[True]
    assert python.dtype == c.dtype and len(python) == int(round(scenario.duration * scenario.control_rate))
    for name in python.dtype.names:
        assert np.array_equal(python[name], c[name], equal_nan=True), name
    assert np.all(np.isfinite(c["x"]))


# ----------------------------------------------------------------------------------------------
# the floors (bench/floor.py): the census of the executed arithmetic, the kernel, the two floors
# ----------------------------------------------------------------------------------------------
needs_callgrind = pytest.mark.skipif(
    not (shutil.which("valgrind") and shutil.which("objdump") and shutil.which("callgrind_annotate"))
    and not IN_CI, reason="valgrind or binutils not installed (CI installs them)")


@pytest.fixture(scope="module")
def adiabatic_step():
    """hpa_adb's double controller_step, its symbol and 8 of the bench's operating points."""
    from bench.points import operating_points
    from derive.modelfile import load_model
    from runtime import load

    compiled = load("hpa_adb")
    info = compiled.functions["controller_step"].info
    points = operating_points(compiled, info, load_model(ROOT / "models" / "hpa_adb.toml"), 8,
                              np.random.default_rng(20140501))
    return compiled, bench_run.c_symbol(compiled, info), np.ascontiguousarray(points), info


def test_classify_reads_objdump_mnemonics():
    """The classes of a few instructions as `objdump -d -M intel` prints them (zeroing idioms are moves)."""
    from bench.floor import classify

    cases = {("addsd", "xmm0,QWORD PTR [rip+0x10]"): "add", ("subpd", "xmm1,xmm2"): "add",
             ("mulsd", "xmm3,xmm4"): "mul", ("divsd", "xmm2,xmm3"): "div", ("sqrtsd", "xmm0,xmm0"): "sqrt",
             ("minsd", "xmm1,xmm7"): "minmax", ("maxsd", "xmm2,QWORD PTR [rbp+0x8]"): "minmax",
             ("ucomisd", "xmm0,xmm1"): "compare", ("comisd", "xmm6,xmm0"): "compare",
             ("cmpltsd", "xmm2,xmm3"): "compare", ("cmpnlesd", "xmm0,xmm5"): "compare",
             ("andpd", "xmm0,xmm2"): "logic", ("andnpd", "xmm14,xmm10"): "logic", ("orpd", "xmm4,xmm13"): "logic",
             ("xorpd", "xmm8,XMMWORD PTR [rip+0xf5bb]        # 154f0 <x>"): "logic",
             ("xorpd", "xmm1,xmm1"): "move", ("pxor", "xmm0,xmm0"): "move", ("blendvpd", "xmm1,xmm2"): "blend",
             ("cvtsi2sd", "xmm0,eax"): "convert", ("cvttsd2si", "eax,xmm3"): "convert",
             ("vaddsd", "xmm0,xmm1,xmm2"): "add", ("vxorpd", "xmm0,xmm0,xmm0"): "move",
             ("movapd", "xmm9,xmm1"): "move", ("movsd", "xmm1,QWORD PTR [r12+0x10]"): "load",
             ("movsd", "QWORD PTR [rbx],xmm0"): "store", ("movups", "XMMWORD PTR [rbx+0x28],xmm0"): "store",
             ("unpcklpd", "xmm0,xmm15"): "move", ("push", "r12"): "store", ("pop", "rbx"): "load",
             ("call", "1050 <exp@plt>"): "branch", ("jbe", "4f70 <f+0x3e20>"): "branch", ("ret", ""): "branch",
             ("seta", "al"): "integer", ("adc", "eax,0x0"): "integer", ("xor", "eax,eax"): "move",
             ("lea", "rax,[rdi+0x8]"): "integer", ("cmovne", "eax,edx"): "integer"}
    assert {k: classify(*k) for k in cases} == cases


@needs_callgrind
def test_census_accounts_for_every_executed_instruction(adiabatic_step, tmp_path):
    """[R] The class counts and the rest sum to the body's callgrind self cost (callgrind_annotate's
    figure, read independently), the body, libm and PLT jumps to callgrind's total, and the PLT jumps
    are one per recorded libm call."""
    import re
    import subprocess

    from bench.floor import CLASSES, arithmetic_census, record_calls

    compiled, symbol, points, info = adiabatic_step
    c = arithmetic_census(compiled, symbol, points, keep=tmp_path)
    n = len(points)
    assert c["calls"] == n and c["other_instructions"] == 0
    counted = sum(c["classes"].values()) + sum(c["rest"].values())
    assert counted == pytest.approx(c["body_instructions"], rel=1e-12)
    assert (c["body_instructions"] + c["libm_instructions"] + c["plt_instructions"]) * n == c["callgrind_totals"]
    # callgrind_annotate's self cost of the step and its helpers (the PLT jumps are added to their call sites)
    text = subprocess.run(["callgrind_annotate", "--inclusive=no", "--threshold=100",
                           str(next(tmp_path.glob("cg.out.*")))], capture_output=True, text=True, check=True).stdout
    names = (symbol, *info["emitted_in"]["double"]["helpers"])
    own = sum(int(m.group(1).replace(",", "")) for m in re.finditer(r"^\s*([\d,]+) \([^)]*\)\s+\S*?:(\S+) \[(.+)\]$",
                                                                      text, re.M)
              if m.group(3) == str(tmp_path / "harness") and m.group(2).split(".")[0] in names)
    assert own > 0
    assert counted + c["plt_instructions"] == pytest.approx(own / n, rel=1e-9, abs=1e-9)
    calls = record_calls(compiled, symbol, points, info["n_out"])
    assert c["plt_instructions"] == pytest.approx(np.mean([len(seq) for seq, _ in calls]))
    # the adiabatic step's body does every kind of arithmetic but blends and conversions
    assert all(c["classes"][k] > 0 for k in CLASSES if k not in ("blend", "convert")), c["classes"]
    assert c["classes"]["blend"] == 0


@needs_callgrind
def test_throughput_kernel_has_each_class_count():
    """[R] The kernel's objdump (a count of its own, by mnemonic) and its execution under callgrind
    show the requested count of every class, beside the libm calls, and its values stay finite and
    normal."""
    import ctypes
    import re
    import subprocess
    import tempfile
    from pathlib import Path

    from bench.floor import census, census_executable, kernel_inputs, throughput_kernel

    sequence = (0, 1, 0, 2, 3, 0, 1)  # exp log exp expm1 log1p exp log
    counts = {"add": 97, "mul": 131, "div": 29, "sqrt": 5, "minmax": 24, "compare": 71, "logic": 88, "convert": 3}
    k = throughput_kernel(sequence, counts)
    assert k["objdump"]["classes"] == {**dict.fromkeys(("blend",), 0), **counts}
    text = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(k["library"])], capture_output=True, text=True,
                          check=True).stdout
    body = text.split("<pn_throughput>:", 1)[1].split("\n\n", 1)[0]
    mnemonics = re.findall(r"^\s+[0-9a-f]+:\s+(\S+)", body, re.M)
    count = {m: mnemonics.count(m) for m in set(mnemonics)}

    def n(*names):
        return sum(count.get(m, 0) for m in names)

    assert n("addsd", "subsd") == 97 and n("mulsd") == 131 and n("divsd") == 29 and n("sqrtsd") == 5
    assert n("minsd", "maxsd") == 24 and n("ucomisd", "comisd") == 71 and n("andpd") == 88
    assert n("cvttsd2si") == 3 and n("addpd", "mulpd", "divpd", "subpd") == 0  # nothing vectorised
    assert n("call") - 5 == len(sequence)  # the libm calls, and the errno path of each sqrt
    rows = np.full((3, len(sequence)), 0.75)
    data = kernel_inputs(k, rows, len(sequence))
    with tempfile.TemporaryDirectory() as tmp:
        exe = census_executable([k["source"]], [], "pn_throughput", k["n_in"], k["n_out"], Path(tmp))
        executed = census(exe, "pn_throughput", data, Path(tmp))
    assert executed["classes"] == {"blend": 0, **{c: float(v) for c, v in counts.items()}}
    assert executed["rest"]["branch"] == len(sequence) + 5 + 1  # the calls, the sqrt checks' jumps, ret
    assert executed["plt_instructions"] == len(sequence)
    out = np.zeros((3, k["n_out"]))
    lib = ctypes.CDLL(str(k["library"]))
    for i in range(3):
        lib.pn_throughput(data[i].ctypes.data_as(ctypes.c_void_p), out[i].ctypes.data_as(ctypes.c_void_p))
    values = out[:, :-1]
    assert np.all(np.isfinite(values)) and np.all((values == 0) | (np.abs(values) >= np.finfo(float).tiny))
    assert np.allclose(out[:, 0], math.exp(0.75)) and np.allclose(out[:, 1], math.log(0.75))


@needs_callgrind
def test_throughput_floor_is_above_the_libm_floor(adiabatic_step):
    """[R] On the same points and rounds the throughput floor (libm calls and the executed arithmetic)
    takes at least the libm replay's time; the kernel does the function's counted arithmetic."""
    from bench.floor import libm_floor

    compiled, symbol, points, info = adiabatic_step
    # a table time no machine gives: the step on all the points in these rounds cannot agree with it
    r = libm_floor(compiled, symbol, points, info["n_in"], info["n_out"], bench_run._harness_library(), 5, 0.002,
                   table_ns=1e-3)
    assert r["libm_calls"] > 0 and r["points"] >= 1
    assert r["throughput_floor_ns"] >= r["floor_ns"] > 0
    assert "latency_floor_ns" not in r  # only with the CasADi function and the latencies
    assert r["throughput_ratio"] == pytest.approx(r["c_ns"] / r["throughput_floor_ns"])
    assert r["ratio"] >= r["throughput_ratio"]
    assert r["kernel_classes"] == {c: round(v) for c, v in r["classes_per_call"].items()}
    assert r["kernel_executed_classes_per_call"] == {c: float(v) for c, v in r["kernel_classes"].items()}
    # the same libm calls on the same arguments: the same libm instructions
    assert r["kernel_libm_instructions_per_call"] == pytest.approx(r["libm_instructions_per_call"], rel=1e-12)
    # the figures are the least over every batch's rounds; the spread is over the batches' own ratios
    from bench.floor import BATCHES, DISTURBED_SPREAD

    batches = r["throughput_batches"]
    assert len(batches) == BATCHES and r["c_ns"] == min(b["step"] for b in batches)
    assert r["throughput_floor_ns"] == min(b["throughput"] for b in batches)
    assert r["floor_ns"] == min(b["floor"] for b in batches)
    ratios = [b["step"] / b["throughput"] for b in batches]
    assert r["throughput_ratio_spread"] == pytest.approx(max(ratios) / min(ratios))
    combined = r["throughput_ratio"]
    agreeing = sum(max(q, combined) / min(q, combined) <= DISTURBED_SPREAD for q in ratios)
    assert r["throughput_batches_agreeing"] == agreeing
    # the step on all the points, timed in the same rounds, against the bench's table
    assert r["table_ns"] == 1e-3 and r["all_points_ns"] == min(b["all_points"] for b in batches) > 1.0
    assert r["table_agrees"] is False and r["disturbed"] is True


def _controller_results(model, process, floor, instructions, ns, ratios):
    """A bench results dict with one amplifier's ``controller_step`` row (for the target checks)."""
    row = {"status": "ok", "ratios": ratios, "libm_floor": floor, "c_instructions": instructions,
           **{f"{m}_ns": ns for m in bench_run.METHODS}}
    return {"functions": {f"{model}/controller_step": row},
            "machine": {"family": {model: "amplifier"}, "design_process": {model: process},
                        "cpu": "x", "cores": 2, "load_average_start": [0.5], "load_average_end": [0.5],
                        "compiler": "gcc", "c_flags": "-O2", "python": "3", "numpy": "2", "sympy": "1",
                        "casadi": "3", "bench_wall_s": 1.0, "quick": True}}


def test_floor_target_uses_the_throughput_ratio():
    """The issue-17 floor target is C over the throughput floor; the libm-only ratio is shown beside it."""
    floor = {"floor_ns": 150.0, "c_ns": 525.0, "ratio": 3.5, "libm_calls": 39, "points": 8, "points_total": 32,
             "throughput_floor_ns": 250.0, "throughput_ratio": 2.1, "classes_per_call": {"add": 210.0, "mul": 306.0},
             "rest_per_call": {"move": 380.0, "load": 540.0, "store": 318.0, "branch": 213.0, "integer": 174.0}}
    results = _controller_results("hpa_adb", "adiabatic", floor, 4600.0, 500.0,
                                  {"casadi_c_over_c": 2.5, "casadi_vm_map_over_c": 15.0, "lambdify_over_c": 3000.0})
    rows = {t["target"]: t for t in bench_run.check_targets(results)}
    row = rows["hpa_adb/controller_step: C over its throughput floor (libm calls and executed arithmetic, "
               "no dependencies)"]
    assert row["measured"] == 2.1 and row["limit"] == 1.5 and row["met"] is False
    assert not any("libm throughput floor" in t for t in rows)
    markdown = bench_run.format_markdown({**results, "targets": list(rows.values())})
    assert "| C / libm floor | throughput floor ns | C / throughput floor | latency floor ns | C / larger floor |" \
        in markdown
    assert "| hpa_adb/controller_step | 8/32 | 525 | 39 | 150 | 3.5 | 250 | 2.1 | - | - | 210 | 306 |" in markdown
    table = bench_run.format_table({**results, "targets": list(rows.values())})
    assert "C / libm floor 3.5 (reported); throughput floor 250 ns, C / throughput floor 2.1 (target <= 1.5)" in table
    assert "latency floor (bench/latency.py" not in table  # not measured in this result
    floor.update(latency_floor_ns=240.0, latency_ratio=2.19, bound_ratio=2.1)
    table = bench_run.format_table({**results, "targets": list(rows.values())})
    assert "latency floor (bench/latency.py, critical path) 240 ns, C / latency floor 2.19; C / the larger floor " \
        "2.1 (reported)" in table
    assert "| 250 | 2.1 | 240 | 2.1 | 210 | 306 |" in bench_run.format_markdown({**results, "targets": list(rows.values())})


def test_a_disturbed_floor_is_neither_met_nor_missed():
    """A floor whose batches disagree (bench/floor.py ``disturbed``) is reported as disturbed: a ratio
    that a passing load pushed under 1.5 must not read as met."""
    batches = [{"step": 136.0, "floor": 14.0, "throughput": 89.5}, {"step": 228.0, "floor": 16.0, "throughput": 175.0},
               {"step": 140.0, "floor": 14.1, "throughput": 91.0}]
    floor = {"floor_ns": 14.0, "c_ns": 136.0, "ratio": 9.7, "libm_calls": 3, "points": 225, "points_total": 256,
             "throughput_floor_ns": 89.5, "throughput_ratio": 1.45, "throughput_batches": batches,
             "throughput_ratio_spread": 1.52 / 1.30, "throughput_batches_agreeing": 1, "disturbed": True}
    results = _controller_results("hpa_iso", "isothermal", floor, 1483.0, 136.0,
                                  {"casadi_c_over_c": 3.9, "casadi_vm_map_over_c": 36.0, "lambdify_over_c": 3000.0})
    rows = {t["target"]: t for t in bench_run.check_targets(results)}
    target = rows["hpa_iso/controller_step: C over its throughput floor (libm calls and executed arithmetic, "
                  "no dependencies)"]
    assert target["met"] is None and target["disturbed"] and target["measured"] == 1.45
    assert rows["hpa_iso/controller_step: x86 instructions per call"]["met"] is True  # the others stand
    table = bench_run.format_table({**results, "targets": list(rows.values())})
    assert "its 3 batches' ratios spread 1.17x, 1 of them within 5 % of the ratio: DISTURBED" in table
    assert "disturbed: the floor's rounds disagree (batches, or the step's time with the table's), run again on an " \
        "idle machine" in table
    markdown = bench_run.format_markdown({**results, "targets": list(rows.values())})
    assert "| 1.45 | <= 1.5 | disturbed |" in markdown
    floor["disturbed"] = False
    rows = {t["target"]: t for t in bench_run.check_targets(results)}
    assert rows[target["target"]]["met"] is True and "disturbed" not in rows[target["target"]]
    # batches that agree, but on a load that lasted over all of them: the step on all the points
    # in the floor's rounds disagrees with the bench's table (bench/floor.py ``table_ns``)
    floor.update(throughput_batches_agreeing=3, throughput_ratio_spread=1.02, all_points_ns=220.0, table_ns=136.0,
                 table_agrees=False, disturbed=True)
    rows = {t["target"]: t for t in bench_run.check_targets(results)}
    assert rows[target["target"]]["met"] is None
    table = bench_run.format_table({**results, "targets": list(rows.values())})
    assert "3 of them within 5 % of the ratio; the step on all 256 points 220 ns here, 136 ns in the table: " \
        "DISTURBED" in table


def test_latency_walk_follows_the_taken_side_and_adds_each_latency():
    """[R] bench/latency.py's critical path on a function small enough to do by hand: an output is
    ready at the latest operand plus its operation's latency, a select waits only for its taken side
    (the join of CasADi's two complementary selects adds nothing), and conditions count nothing."""
    import casadi as ca

    from bench.latency import critical_path

    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("f", [x, y], [ca.exp(x) + y * y, ca.if_else(x > 0, ca.sqrt(y), y / x), ca.fabs(x) * 2.0])
    latency = {"ADD": 1.0, "SUB": 1.0, "TWICE": 1.0, "MUL": 2.0, "SQ": 2.0, "DIV": 3.0, "INV": 3.0, "SQRT": 5.0,
               "EXP": 10.0, "FABS": 0.5, "NEG": 0.5}
    points = np.array([[0.5, 4.0], [-2.0, 4.0]])
    ready, outputs = critical_path(f, points, latency)
    assert outputs[0][:, 0] == pytest.approx(np.exp(points[:, 0]) + points[:, 1] ** 2)
    assert outputs[1][:, 0] == pytest.approx([2.0, -2.0])
    assert outputs[2][:, 0] == pytest.approx([1.0, 4.0])
    # out0: exp (10) then the add (1); out1: sqrt (5) on the first point, y / x (3) on the second;
    # out2: fabs (0.5) then x * 2 (CasADi's twice or mul)
    assert ready.tolist() == [11.0, 11.0]
    late, _ = critical_path(f, points, {**latency, "EXP": 0.0})
    assert late.tolist() == [5.0, 3.0]


@needs_callgrind
def test_latency_floor_walks_the_controller_step_on_closed_loop_points():
    """The latency walk of hpa_adb's controller_step gives CasADi's own outputs on closed-loop inputs
    (so it takes the sides the function takes), and its floor lies between the longest libm chain
    and the sum of every operation's latency."""
    import casadi as ca

    from bench.latency import latency_floor, measure_latencies
    from derive.catalog import functions_for
    from derive.modelfile import load_model

    model = load_model(ROOT / "models" / "hpa_adb.toml")
    specs = {s.name: s for s in functions_for(model)}
    function = bench_run._comparator_spec(model, specs, "controller_step").casadi_function()
    points, _ = bench_run.closed_loop_points("hpa_adb", ROOT / "generated", 32)
    latency = measure_latencies(rounds=3, links=20_000)
    assert all(v >= 0 for v in latency.values()) and latency["EXP"] > latency["ADD"] > 0
    r = latency_floor(function, points, latency)
    assert r["latency_walk_agreement"] < 1e-9
    names = {getattr(ca, n): n[3:] for n in dir(ca) if n.startswith("OP_")}
    total = sum(latency.get(names[function.instruction_id(k)], 0.0) for k in range(function.n_instructions()))
    assert latency["EXPM1"] < r["latency_floor_ns"] <= r["latency_floor_max_ns"] < total
