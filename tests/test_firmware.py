"""The generated float32 C on a Cortex-M4F (QEMU mps2-an386): budgets, agreement, and the harness itself.

Needs arm-none-eabi-gcc, newlib and qemu-system-arm. Without them these tests skip with the
install command; in CI (PNEUPASS_CI=1, set by .ci/run) a missing toolchain is a failure.
Budgets (issue 5): no double helper or non-``f`` math symbol in the generated object; at most
16 KB of text per model object and 1 KB of stack per function; max_rel_error <= 1e-4 on every
output over the envelope (measure: runtime/firmware.py); controller_step at most 5,000 (iso) /
10,000 (adiabatic) instructions per call.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import IN_CI, MODEL_NAMES, ROOT
from runtime import firmware as fw

pytestmark = pytest.mark.firmware


def _require_toolchain():
    missing = fw.missing_tools()
    if missing:
        message = f"{', '.join(missing)} not found; {fw.INSTALL_HINT}"
        if IN_CI:
            pytest.fail(f"PNEUPASS_CI=1 and the firmware toolchain is missing: {message}")
        pytest.skip(message)


@pytest.fixture(scope="module", params=MODEL_NAMES)
def report(request, tmp_path_factory):
    _require_toolchain()
    return fw.firmware_report(request.param, folder=tmp_path_factory.mktemp(f"fw_{request.param}"))


def _manifest(model):
    return json.loads((ROOT / "generated" / model / "manifest.json").read_text())


# ---- budgets ---------------------------------------------------------------------------------

def test_every_float32_function_runs(report):
    """Every function of the float flavour is replayed on the target; none is skipped (the
    controller from the closed loop, the rest over the envelope); simulation-only ones are absent."""
    manifest = _manifest(report["model"])
    embedded = [f["name"] for f in fw.embedded_functions(manifest)]
    assert report["skipped"] == {}
    assert sorted(report["functions"]) == sorted(embedded)
    host_only = [f["name"] for f in manifest["functions"] if f["name"] not in embedded]
    assert "plant_step" in host_only  # the truth plant is double, <model>_sim.c, never firmware


def test_no_double_precision_in_the_generated_object(report):
    assert report["undefined_symbols"], "the object needs libm; an empty list means nm was not read"
    assert fw.double_precision_symbols(report["undefined_symbols"]) == []
    for sym in report["undefined_symbols"]:
        assert not sym.startswith("__aeabi_d"), sym


def test_error_budget_on_every_output(report):
    for name, f in report["functions"].items():
        for output, err in f["errors"].items():
            assert err is not None and err <= fw.BUDGETS["max_rel_error"], (name, output, err)


def test_size_and_stack_budgets(report):
    obj = report["object"]
    parts = fw.firmware_text(report)
    assert sum(parts.values()) <= fw.BUDGETS["firmware_text_bytes"], parts
    assert parts["libm"] > 0, "the object calls libm: its code must be counted"  # as report["undefined_symbols"] shows
    assert sum(obj["text_bytes_all_functions"].values()) + sum(obj["helper_text_bytes"].values()) <= obj["text_bytes"]
    for name, helpers in obj["helpers"].items():
        assert all(obj["helper_text_bytes"][h] > 0 for h in helpers), name
    for name, f in report["functions"].items():
        assert 0 < f["text_bytes"], name
        assert f["stack_bytes"] <= fw.BUDGETS["stack_bytes"], name
        assert f["stack_bytes_measured"] <= fw.BUDGETS["stack_bytes"], name
    for name, n in report["object"]["stack_bytes_all_functions"].items():
        assert n <= fw.BUDGETS["stack_bytes"], name


def test_controller_instruction_budget(report):
    """controller_step, once the model has it, must run (not be skipped) and meet its budget."""
    design = _manifest(report["model"])["design_process"]
    in_manifest = any(f["name"] == fw.CONTROLLER for f in _manifest(report["model"])["functions"])
    assert ("controller_step_instructions" in report["budgets"]) == in_manifest
    if in_manifest:
        assert fw.CONTROLLER in report["functions"], report["skipped"].get(fw.CONTROLLER)
        limit = fw.BUDGETS["controller_step_instructions"][design]
        assert report["functions"][fw.CONTROLLER]["instructions_max"] <= limit


def test_every_budget_is_reported_and_met(report):
    assert {"max_rel_error", "firmware_text_bytes", "stack_bytes", "no_double_symbols"} <= set(report["budgets"])
    assert fw.budgets_met(report), {k: b for k, b in report["budgets"].items() if not b["ok"]}


# ---- the measurements are what they claim ----------------------------------------------------

def test_instruction_count_of_straight_line_code_is_exact(report):
    """actuator_force has no branch and no call: the harness must count exactly its disassembly."""
    elf = Path(report["build_folder"]) / "harness.elf"
    c_name = f"{report['model']}_f32_actuator_force"
    expected = fw.function_instructions(elf, c_name)
    measured = report["functions"]["actuator_force"]
    assert measured["instructions_per_call"] == expected  # one long measurement: exact
    assert abs(measured["instructions_max"] - expected) <= 2  # per vector: +-1 tick of the call and of the no-op


def test_calibration_is_one_tick_per_40_instructions(report):
    # mps2-an386 clocks SysTick at 25 MHz; -icount shift=0 makes one instruction 1 ns
    assert report["target"]["instructions_per_systick_tick"] == 40.0


def test_target_and_host_error_measures_agree(report):
    """The harness's own float check and the host's double one see the same worst error."""
    for name, f in report["functions"].items():
        assert f["target_max_rel_error"] == pytest.approx(f["max_rel_error"], rel=0.05, abs=2e-7), name


def test_float_results_are_not_the_double_results(report):
    """The errors are those of float32 arithmetic: nonzero, and of float32's order."""
    worst = max(f["max_rel_error"] for f in report["functions"].values())
    assert 1e-8 < worst < 1e-4


def test_a_wrong_result_is_caught(tmp_path):
    """Corrupt one golden value: the harness and the host must both report the error and the exit code."""
    _require_toolchain()
    b = fw.build("hpa_iso", ["actuator_force"], tmp_path, n_vectors=16)
    case = b.cases[0]
    case.expected = case.expected.copy()
    case.expected[5, 0] += 1e-3 * max(abs(case.expected[5, 0]), case.floor[5, 0])  # ten times the budget
    (tmp_path / "golden.c").write_text(fw.golden_source("hpa_iso", "hpa_iso_f32.h", [case]))
    subprocess.run(["arm-none-eabi-gcc", *fw.TARGET_FLAGS, "-std=c99", "-O2", f"-I{fw.FIRMWARE_DIR}",
                    f"-I{ROOT / 'generated' / 'hpa_iso'}", "-c", str(tmp_path / "golden.c"), "-o",
                    str(tmp_path / "golden.o")], check=True)
    objs = [str(tmp_path / n) for n in ("hpa_iso_f32.o", "startup.o", "harness.o", "golden.o")]
    subprocess.run(["arm-none-eabi-gcc", *fw.TARGET_FLAGS, "-nostartfiles", "-T", str(fw.LINKER_SCRIPT),
                    "-Wl,--gc-sections", *objs, "-lm", "-lc", "-lgcc", "-o", str(b.elf)], check=True)
    code, text = fw.run_qemu(b.elf, timeout=60)
    run = fw.parse_harness(text)
    assert code == 1 and run.failures == 1
    assert run.cases["actuator_force"].target_error > 1e-4
    errors = fw.relative_errors(case, np.array(run.cases["actuator_force"].outputs))
    assert errors[0] > 1e-4


def test_stack_measure_sees_a_deep_frame(tmp_path):
    """A function with a 600-byte local array must be measured at >= 600 bytes by the painter."""
    _require_toolchain()
    src = tmp_path / "deep.c"
    src.write_text(
        "#include \"harness.h\"\n"
        "static int deep(const float *in, float *out) {\n"
        "  volatile float buf[150]; unsigned i;\n"
        "  for (i = 0; i < 150u; ++i) buf[i] = in[0] * (float)i;\n"
        "  out[0] = buf[149]; return 0; }\n"
        "static const float in_[1] = {1.0f}; static const float ref[1] = {149.0f};\n"
        "static const float floor_[1] = {1.0f}; static float out_[1];\n"
        "const struct pneupass_case pneupass_cases[] = {{\"deep\", deep, 1u, 1u, 1u, in_, ref, floor_, out_}};\n"
        "const unsigned pneupass_n_cases = 1u;\n")
    flags = [*fw.TARGET_FLAGS, "-std=c99", "-O2", f"-I{fw.FIRMWARE_DIR}"]
    objs = []
    for s in [fw.FIRMWARE_DIR / "startup.c", fw.FIRMWARE_DIR / "harness.c", src]:
        o = tmp_path / (s.stem + ".o")
        subprocess.run(["arm-none-eabi-gcc", *flags, "-c", str(s), "-o", str(o)], check=True)
        objs.append(str(o))
    elf = tmp_path / "deep.elf"
    subprocess.run(["arm-none-eabi-gcc", *fw.TARGET_FLAGS, "-nostartfiles", "-T", str(fw.LINKER_SCRIPT),
                    *objs, "-lm", "-lc", "-lgcc", "-o", str(elf)], check=True)
    code, text = fw.run_qemu(elf, timeout=60)
    run = fw.parse_harness(text)
    assert code == 0
    assert 600 <= run.cases["deep"].stack_bytes <= 700


def test_qemu_hang_is_killed(tmp_path):
    """A firmware that never exits ends in FirmwareError after the timeout, not in a stuck test."""
    _require_toolchain()
    src = tmp_path / "hang.c"
    src.write_text("int main(void) { for (;;) { } }\n")
    elf = tmp_path / "hang.elf"
    subprocess.run(["arm-none-eabi-gcc", *fw.TARGET_FLAGS, "-std=c99", "-O2", "-nostartfiles", "-T",
                    str(fw.LINKER_SCRIPT), f"-I{fw.FIRMWARE_DIR}", str(fw.FIRMWARE_DIR / "startup.c"),
                    str(src), "-o", str(elf)], check=True)
    with pytest.raises(fw.FirmwareError, match="did not finish"):
        fw.run_qemu(elf, timeout=3)


# ---- golden vectors --------------------------------------------------------------------------

def test_golden_inputs_cover_the_envelope_and_its_hard_places():
    manifest = _manifest("hpa_iso")
    rig = fw.Rig.from_manifest(manifest)
    valve = next(f for f in manifest["functions"] if f["name"] == "valve_flow")
    x = fw.golden_inputs(valve, rig, 512)
    Pu, Pd, Tu, u = x.T
    assert np.all((Pu >= 1.02e5) & (Pu <= 6e5) & (Pd >= 1.02e5) & (Pd <= 6e5))
    assert np.all((Tu >= 250) & (Tu <= 400) & (np.abs(u) <= rig.u_max))
    assert np.array_equal(x, x.astype(np.float32).astype(np.float64)), "inputs must be float32 values"
    gap = np.abs(Pd / Pu - 1)
    assert np.sum(gap == 0) >= 10, "equal pressures"
    assert np.sum((gap > 0) & (gap < 1e-5)) >= 20, "nearly equal pressures"
    assert np.sum((gap > 0) & (gap < 1 - 0.995)) >= 100, "the laminar region"
    assert np.sum(Pd / Pu < 0.5282818) >= 50 and np.sum(Pu / Pd < 0.5282818) >= 50, "choked both ways"
    assert np.sum(u == 0) >= 10, "closed valve"


def test_vector_inputs_are_skipped_with_a_reason():
    fn = {"name": "f", "inputs": [{"name": "state", "shape": [7, 1], "unit": "mixed"}]}
    with pytest.raises(ValueError, match="trajectory"):
        fw.golden_inputs(fn, fw.Rig.from_manifest(_manifest("hpa_iso")))


def test_unknown_units_are_named():
    fn = {"name": "f", "inputs": [{"name": "q", "shape": [1, 1], "unit": "furlong"}]}
    with pytest.raises(ValueError, match="furlong"):
        fw.golden_inputs(fn, fw.Rig.from_manifest(_manifest("hpa_iso")))


# ---- CLI -------------------------------------------------------------------------------------

def test_cli_prints_one_json_object(tmp_path):
    _require_toolchain()
    proc = subprocess.run([sys.executable, "-m", "runtime.cli", "firmware", "hpa_iso", "valve_flow",
                           "--vectors", "64", "--out", str(tmp_path)], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    report = json.loads(proc.stdout)
    assert report["model"] == "hpa_iso" and list(report["functions"]) == ["valve_flow"]
    f = report["functions"]["valve_flow"]
    assert {"max_rel_error", "instructions_per_call", "text_bytes", "stack_bytes"} <= set(f)
    assert isinstance(report["undefined_symbols"], list)


def test_cli_unknown_function_is_a_usage_error():
    proc = subprocess.run([sys.executable, "-m", "runtime.cli", "firmware", "hpa_iso", "no_such"],
                          capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2
    assert "valve_flow" in proc.stderr  # lists the valid names


def test_timer_interrupt_example_runs_the_controller_at_1khz(tmp_path):
    """firmware/example_isr.c (the pattern docs/embedding.md describes): SysTick at 1 kHz runs
    controller_step in the interrupt handler; 200 steps, every command finite, each handler far
    inside its period, and no errno data linked."""
    _require_toolchain()
    gen = ROOT / "generated" / "hpa_iso"
    flags = [*fw.TARGET_FLAGS, fw.OPTIMISATION, *fw.OBJECT_FLAGS]
    objs = []
    for src, extra in ((gen / "hpa_iso_f32.c", ["-include", str(fw.MATH_HEADER)]),
                       (fw.FIRMWARE_DIR / "example_isr.c", []), (fw.FIRMWARE_DIR / "startup.c", [])):
        o = tmp_path / (src.stem + ".o")
        subprocess.run(["arm-none-eabi-gcc", *flags, *extra, f"-I{fw.FIRMWARE_DIR}", f"-I{gen}", "-c", str(src),
                        "-o", str(o)], check=True, cwd=tmp_path)
        objs.append(str(o))
    elf = tmp_path / "example.elf"
    subprocess.run(["arm-none-eabi-gcc", *fw.TARGET_FLAGS, "-nostartfiles", "-T", str(fw.LINKER_SCRIPT),
                    "-Wl,--gc-sections", *objs, "-lm", "-lc", "-lgcc", "-o", str(elf)], check=True)
    code, text = fw.run_qemu(elf, timeout=60)
    fields = dict(item.split("=") for item in text.split("example", 1)[1].split())
    assert code == 0, text
    assert int(fields["steps"]) == 200 and int(fields["not_finite"]) == 0
    assert 0 < int(fields["slowest_ticks"]) < int(fields["period_ticks"]) // 10
    assert "impure_data" not in [line.split()[-1] for line in
                                 subprocess.run(["arm-none-eabi-nm", str(elf)], capture_output=True,
                                                text=True).stdout.splitlines()]


def test_math_header_changes_no_result(tmp_path):
    """firmware/pneupass_math.h swaps libm wrappers for their kernels: every output bit must stay."""
    _require_toolchain()
    outputs = {}
    for header in (True, False):
        b = fw.build("hpa_adb", ["valve_flow", "chamber_energy", "controller_step"], tmp_path / str(header),
                     n_vectors=64, math_header=header)
        code, text = fw.run_qemu(b.elf, timeout=60)
        run = fw.parse_harness(text)
        assert code == 0
        outputs[header] = {n: np.array(c.outputs, dtype=np.float32) for n, c in run.cases.items()}
        symbols = fw.undefined_symbols(b.object_file)
        assert ("expf" in symbols) != header and ("__ieee754_expf" in symbols) == header
    for name in outputs[True]:
        assert np.array_equal(outputs[True][name].view(np.uint32), outputs[False][name].view(np.uint32)), name
