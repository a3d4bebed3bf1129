"""Campaigns (runtime/campaign.py, `pneupass campaign`): small real runs on Dask.

- a 12-run campaign of 0.5 s scenarios on a LocalCluster (2 worker processes): a row per run, both
  workers used, figures, the summary JSON as the last stdout line and in summary.json, counts that
  agree with the table; the same table as in one process (determinism, ignoring wall times); a
  rerun skips every finished run;
- the same against a `dask scheduler` and two `dask worker` processes started here on 127.0.0.1;
- kill and resume: a campaign killed (SIGKILL) after its first Parquet parts resumes without redoing
  them, and its final table equals an uninterrupted run's;
- a bad spec gives exit 2 and one message naming the file, the key, the value and the range;
- the shipped specs load (the family spec on every model), the hostile ones cover every scenario
  key of their model at both edges of its accepted range, and a few runs of each go through;
- the summary's counts on synthetic rows; no sympy, casadi or derive/ on the campaign's path.
"""
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from conftest import MODEL_NAMES, ROOT
from runtime.campaign import VOLATILE, load_campaign, read_table, scenario_fields, summarise
from runtime.cli import main

SMALL = """
model = "hpa_iso"
description = "small test campaign"
seed = 7
runs = {runs}
kind = {{ choice = ["free", "wall", "resist", "release"] }}
[run]
duration = {duration}
[controller]
rho = {{ uniform = [1.0, 6.0] }}
E_max = {{ choice = [1.5, 2.5], p = 0.5 }}
[plant]
valve_lag = {{ log_uniform = [1e-3, 5e-3] }}
[environment.load.wall]
stiffness = {{ choice = [1e3, 1e6], kinds = ["wall"] }}
"""
DASK = Path(sys.executable).parent / "dask"


def _spec(tmp_path, runs=12, duration=0.5, name="small.toml"):
    path = tmp_path / name
    path.write_text(SMALL.format(runs=runs, duration=duration))
    return path


def _campaign(capsys, *argv):
    assert main(["campaign", *map(str, argv)]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    return json.loads(out[-1])


def _stable(path):
    """The table without the columns that depend on where and when a run ran."""
    return pq.read_table(path).drop_columns(list(VOLATILE))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The small campaign in one process: the table every executor must reproduce."""
    tmp = tmp_path_factory.mktemp("reference")
    spec = _spec(tmp)
    assert main(["campaign", str(spec), "--scheduler", "none", "--out", str(tmp / "out"), "--no-figures",
                 "--no-progress"]) == 0
    return spec, tmp / "out" / "runs.parquet"


def test_local_cluster_campaign(reference, tmp_path, capsys):
    spec, ref = reference
    out = tmp_path / "out"
    summary = _campaign(capsys, spec, "--out", out, "--batch", 3)
    assert json.loads((out / "summary.json").read_text()) == summary
    assert summary["runs"] == 12 and summary["model"] == "hpa_iso"
    assert summary["throughput"]["executor"].startswith("LocalCluster") and summary["throughput"]["workers"] == 2
    assert summary["throughput"]["runs_done"] == 12 and summary["throughput"]["runs_per_s"] > 0
    table = pq.read_table(out / "runs.parquet")
    rows = table.to_pylist()
    assert [r["index"] for r in rows] == list(range(12))
    assert not list((out / "parts").glob("*"))  # merged into runs.parquet
    assert len({r["worker"] for r in rows}) == 2 and all(r["worker"].startswith("tcp://127.0.0.1:") for r in rows)
    # determinism: the LocalCluster's table is the single process's
    assert _stable(out / "runs.parquet").equals(_stable(ref))
    # the summary agrees with the table
    g = [r["passivity_certificate_min"] for r in rows if r["rejected"] is None]
    assert summary["violations"] == sum(v < 0 for v in g if v is not None)
    assert summary["worst_g"]["passivity_certificate_min"] == min(v for v in g if v is not None)
    assert summary["rejected"] == sum(r["rejected"] is not None for r in rows)
    assert summary["nan_runs"] == sum((r["nan_count"] or 0) > 0 for r in rows)
    assert {v["index"] for v in summary["violation_runs"]} == {r["index"] for r in rows
                                                              if (r["passivity_certificate_min"] or 0) < 0}
    for r in rows:  # sampled values as drawn; the wall's only in wall runs
        assert 1.0 <= r["sample.controller.rho"] <= 6.0 and 1e-3 <= r["sample.plant.valve_lag"] <= 5e-3
        assert (r["sample.environment.load.wall.stiffness"] is not None) == (r["kind"] == "wall")
        assert r["steps"] == 500 and r["rms_velocity_error"] is not None
    figures = [Path(f) for f in summary["figures"]]
    assert figures[0].name == "histograms.png" and len(figures) >= 2
    assert all(f.exists() and f.stat().st_size > 10_000 for f in figures)
    # a rerun skips every finished run and leaves the table as it was
    again = _campaign(capsys, spec, "--out", out, "--no-figures")
    assert again["throughput"]["runs_done"] == 0 and again["throughput"]["resumed_skipped"] == 12
    assert pq.read_table(out / "runs.parquet").equals(table)


def _start(argv, log):
    return subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def _stop(procs):
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)
    for p in procs:
        try:
            p.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()


def test_campaign_against_a_dask_scheduler(reference, tmp_path, capsys):
    spec, ref = reference
    info = tmp_path / "scheduler.json"
    procs = []
    with open(tmp_path / "dask.log", "w") as log:
        try:
            procs.append(_start([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                 "--scheduler-file", str(info)], log))
            deadline = time.monotonic() + 60
            while not info.exists() and time.monotonic() < deadline:
                time.sleep(0.1)
            address = json.loads(info.read_text())["address"]
            assert address.startswith("tcp://127.0.0.1:")
            for k in range(2):
                procs.append(_start([str(DASK), "worker", address, "--nthreads", "1", "--nworkers", "1",
                                     "--no-dashboard", "--host", "127.0.0.1", "--name", f"w{k}"], log))
            from distributed import Client

            with Client(address, timeout="30s") as client:
                client.wait_for_workers(2, timeout=60)
                workers = set(client.nthreads())
            summary = _campaign(capsys, spec, "--scheduler", address, "--out", tmp_path / "out", "--no-figures")
        finally:
            _stop(procs)
    assert summary["runs"] == 12 and summary["throughput"]["executor"] == f"scheduler {address}"
    assert summary["throughput"]["workers"] == 2
    rows = pq.read_table(tmp_path / "out" / "runs.parquet").to_pylist()
    assert {r["worker"] for r in rows} == workers  # both workers ran some
    assert _stable(tmp_path / "out" / "runs.parquet").equals(_stable(ref))
    assert all(p.poll() is not None for p in procs)


def test_kill_and_resume(tmp_path, capsys):
    spec = _spec(tmp_path, runs=24, duration=8.0)
    out = tmp_path / "out"
    cmd = [str(Path(sys.executable).parent / "pneupass"), "campaign", str(spec), "--scheduler", "none", "--batch",
           "2", "--out", str(out), "--no-figures", "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not list((out / "parts").glob("*.parquet")) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.01)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the campaign finished before it could be killed"
    assert not (out / "runs.parquet").exists()
    first = read_table(out).to_pylist()
    done = {r["index"]: r["invocation"] for r in first}
    assert 0 < len(done) < 24 and len({*done.values()}) == 1
    summary = _campaign(capsys, spec, "--scheduler", "none", "--out", out, "--no-figures", "--no-progress")
    assert summary["runs"] == 24
    assert summary["throughput"]["resumed_skipped"] == len(done)
    assert summary["throughput"]["runs_done"] == 24 - len(done)
    rows = pq.read_table(out / "runs.parquet").to_pylist()
    assert [r["index"] for r in rows] == list(range(24))
    for r in rows:  # finished runs kept from the first invocation, the rest from the second
        assert (r["invocation"] == done[r["index"]]) if r["index"] in done else (r["invocation"] not in done.values())
    # the resumed table is the uninterrupted one
    whole = tmp_path / "whole"
    _campaign(capsys, spec, "--scheduler", "none", "--out", whole, "--no-figures", "--no-progress")
    assert _stable(out / "runs.parquet").equals(_stable(whole / "runs.parquet"))


@pytest.mark.parametrize("body, expect", [
    ("[controller]\nrhoo = 1.0", "unknown key controller.rhoo; allowed keys in [controller]: E_f0, E_max"),
    ("[controller]\nrho = { uniform = [0.0, 200.0] }", "controller.rho.uniform[1] = 200.0: allowed range [0, 8]"),
    ("[controller]\nrho = { uniform = [1.0, 2.0], choice = [1.0] }",
     "controller.rho = {'uniform': [1.0, 2.0], 'choice': [1.0]}: allowed: a table with exactly one of"),
    ("[controller]\nKE = { log_uniform = [0.0, 10.0] }", "controller.KE.log_uniform[0] = 0.0: allowed range (0, inf)"),
    ("[controller]\nrho = { choice = [1.0, 2.0], p = 1.5 }", "controller.rho.p = 1.5: allowed range [0, 1]"),
    ("[controller]\nrho = { choice = [1.0, 2.0], weights = [1.0] }", "controller.rho.weights = [1.0]: allowed: a list"),
    ("[run]\nplant_substeps = { uniform = [20.0, 40.0] }", "run.plant_substeps.uniform = [20.0, 40.0]: allowed: a choice"),
    ("[plant]\nvalve_lag = -1.0", "plant.valve_lag = -1.0: allowed range [0, "),
    ("[environment.nowhere.wall]\nstiffness = 1e5", "unknown key environment.nowhere.wall.stiffness; allowed sections"),
    ("[human]\nstiffness = { choice = [100.0], kinds = [\"jump\"] }", "human.stiffness.kinds = ['jump']: allowed: a list"),
])
def test_a_bad_spec_gives_one_message(tmp_path, capsys, body, expect):
    path = tmp_path / "bad.toml"
    path.write_text(f'model = "hpa_iso"\nseed = 1\nruns = 3\n{body}\n')
    assert main(["campaign", str(path), "--scheduler", "none", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"pneupass: error: {path}: "), err
    assert expect in err[0], err[0]


@pytest.mark.parametrize("head, expect", [
    ('model = "hpa_iso"\nseed = 1\nruns = 0', "runs = 0: allowed range [1, inf)"),
    ('model = "hpa_iso"\nruns = 3', "seed is missing"),
    ('model = "hpa_nothing"\nseed = 1\nruns = 3', "model = 'hpa_nothing': allowed: one of hpa_adb, "),
    ('model = "hpa_iso"\nseed = 1\nruns = 3\nkind = "jump"', "kind = 'jump': allowed: one of 'free'"),
    ('model = "hpa_iso"\nseed = 1\nruns = 3\nrunz = 3', "unknown key runz; allowed: model, description"),
])
def test_a_bad_top_level_key_gives_one_message(tmp_path, capsys, head, expect):
    path = tmp_path / "bad.toml"
    path.write_text(head + "\n")
    assert main(["campaign", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expect in err[0], err


def test_a_folder_of_another_campaign_is_refused(reference, tmp_path, capsys):
    spec, _ = reference
    out = tmp_path / "out"
    _campaign(capsys, spec, "--scheduler", "none", "--out", out, "--runs", 2, "--no-figures", "--no-progress")
    other = tmp_path / "other.toml"
    other.write_text(spec.read_text().replace("seed = 7", "seed = 8"))
    assert main(["campaign", str(other), "--scheduler", "none", "--out", str(out)]) == 2
    assert "holds runs of another campaign" in capsys.readouterr().err


def _hostile_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("make_hostile", ROOT / "campaigns" / "make_hostile.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("model", MODEL_NAMES)
def test_shipped_specs(model, tmp_path, capsys):
    family = load_campaign(ROOT / "campaigns" / "amplifier.toml", model=model)
    assert family.model == model and family.runs == 10000
    hostile = load_campaign(ROOT / "campaigns" / f"{model}_hostile.toml")
    mh = _hostile_module()
    sampled = {d.key: d for d in hostile.distributions}
    for key, f in scenario_fields(model).items():
        if key in mh.NOT_SAMPLED:
            continue
        assert key in sampled, f"{key} is not sampled: rerun campaigns/make_hostile.py {model}"
        assert sampled[key].values == mh.edges(key, f), f"{key}: not at its edges; rerun make_hostile.py {model}"
    assert hostile.runs == 10000
    assert load_campaign(ROOT / "campaigns" / "amplifier_mismatch.toml", model=model).model == model
    for spec in (ROOT / "campaigns" / "amplifier.toml", ROOT / "campaigns" / "amplifier_mismatch.toml",
                 ROOT / "campaigns" / f"{model}_hostile.toml"):
        s = _campaign(capsys, spec, "--model", model, "--runs", 3, "--scheduler", "none", "--out",
                      tmp_path / spec.stem, "--no-figures", "--no-progress")
        assert s["runs"] == 3 and s["errors"] == 0, s


def test_summary_counts():
    base = {"kind": "free", "seed": 1, "rejected": None, "error": None, "nan_count": 0, "rms_velocity_error": 0.01,
            "rms_position_error": 1e-3, "rms_force_error": 1.0, "energy_accounting_error": 1e-3,
            "tank_energy_min": 0.5, "max_wall_penetration": 0.0}
    rows = [dict(base, index=i, passivity_certificate_min=g) for i, g in enumerate([0.5, -0.2, 0.1, -1.5])]
    rows.append(dict(base, index=4, passivity_certificate_min=None, nan_count=7))
    rows.append(dict(base, index=5, rejected="x run 5: controller.E_min = 3.0: allowed: below controller.E_max"))
    rows.append(dict(base, index=6, rejected="x run 6: controller.E_min = 4.0: allowed: below controller.E_max"))
    rows.append(dict(base, index=7, error="RuntimeError: boom"))
    s = summarise(rows)
    assert (s["runs"], s["simulated"], s["rejected"], s["errors"], s["nan_runs"], s["violations"]) == (8, 5, 2, 1, 1, 2)
    assert [v["index"] for v in s["violation_runs"]] == [3, 1]  # worst first
    assert s["worst_g"] == {"index": 3, "seed": 1, "kind": "free", "passivity_certificate_min": -1.5}
    assert s["no_certificate_indices"] == [4] and s["nan_run_indices"] == [4]
    assert s["rejected_by_key"] == {"controller.E_min": 2}
    assert s["percentiles"]["passivity_certificate_min"]["p0"] == -1.5
    assert s["percentiles"]["passivity_certificate_min"]["p100"] == 0.5


from test_layers import BLOCKER  # noqa: E402  (one import blocker for every runtime-layer test)


def test_campaign_runs_without_sympy_casadi_or_derive(tmp_path):
    spec = _spec(tmp_path, runs=2)
    code = BLOCKER + textwrap.dedent(f"""
        from runtime.cli import main
        assert main(["campaign", {str(spec)!r}, "--scheduler", "none", "--out", {str(tmp_path / 'out')!r},
                     "--no-progress"]) == 0
        loaded = sorted(m for m in sys.modules if m.split(".")[0] in FORBIDDEN)
        assert not loaded, loaded
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout.strip().splitlines()[-1])["runs"] == 2


def test_a_float32_campaign_runs_the_firmware_controller(reference, tmp_path, capsys):
    spec, ref = reference
    f32 = tmp_path / "f32.toml"
    f32.write_text('flavour = "float32"\n' + spec.read_text())
    s = _campaign(capsys, f32, "--scheduler", "none", "--runs", 2, "--out", tmp_path / "out", "--no-figures",
                  "--no-progress")
    assert s["flavour"] == "float32" and s["runs"] == 2 and s["errors"] == 0
    single, double = pq.read_table(tmp_path / "out" / "runs.parquet").to_pylist(), pq.read_table(ref).to_pylist()[:2]
    for a, b in zip(single, double):  # the same scenarios, another controller build
        assert a["sample.controller.rho"] == b["sample.controller.rho"] and a["seed"] == b["seed"]
        assert a["rms_force_error"] != b["rms_force_error"]


def test_the_flavour_switch_runs_the_firmware_controller_in_its_own_table(reference, tmp_path, capsys):
    """``--flavour float32`` on a double spec: the float32 build, a spec hash of its own (a double
    table in the same folder is refused, not resumed)."""
    spec, ref = reference
    out = tmp_path / "out"
    s = _campaign(capsys, spec, "--scheduler", "none", "--runs", 2, "--out", out, "--no-figures", "--no-progress",
                  "--flavour", "float32")
    assert s["flavour"] == "float32" and s["runs"] == 2 and s["errors"] == 0
    from runtime.campaign import load_campaign

    assert load_campaign(spec).spec_hash != load_campaign(spec, flavour="float32").spec_hash
    assert load_campaign(spec, flavour="double").spec_hash == load_campaign(spec).spec_hash
