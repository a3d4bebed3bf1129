"""The pneupass command: eval prints exactly one JSON object; usage errors exit 2 listing valid names."""
import json
import subprocess

import pytest

from conftest import ROOT

PNEUPASS = str(ROOT / ".venv" / "bin" / "pneupass")


def run(*args):
    return subprocess.run([PNEUPASS, *args], capture_output=True, text=True, cwd=ROOT)


def test_eval_prints_one_json_object_with_the_flow():
    proc = run("eval", "hpa_iso", "valve_flow", "Pu=6e5", "Pd=1e5", "Tu=293.15", "u=1e-6")
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1
    value = json.loads(lines[0])
    assert list(value) == ["mdot"] and value["mdot"] == pytest.approx(0.001416275704849, rel=1e-12)


@pytest.mark.parametrize("args, listed", [
    (("eval", "hpa_nope", "valve_flow"), ("hpa_adb, ", "hpa_iso, ")),
    (("eval", "hpa_iso", "valve_flo"), "valve_flow, valve_flows"),
    (("eval", "hpa_iso", "valve_flow", "Pu=6e5", "Pd=1e5", "Tu=293.15", "v=1e-6"), "Pu, Pd, Tu, u"),
    (("eval", "hpa_iso", "valve_flow", "Pu=6e5"), "Pu, Pd, Tu, u"),
    (("eval", "hpa_iso", "valve_flow", "Pu=six", "Pd=1e5", "Tu=293.15", "u=1e-6"), "not a number"),
])
def test_usage_errors_exit_2_with_one_line_listing_valid_names(args, listed):
    proc = run(*args)
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    listed = (listed,) if isinstance(listed, str) else listed
    assert len(lines) == 1 and all(w in lines[0] for w in listed), proc.stderr


def test_list_shows_signatures():
    proc = run("list", "hpa_adb")
    assert proc.returncode == 0
    assert "valve_flow(Pu, Pd, Tu, u) -> (mdot)" in proc.stdout


def test_check_generated_passes_on_the_committed_tree():
    proc = run("check-generated")
    assert proc.returncode == 0, proc.stderr
