"""Regeneration: byte-identical, only what changed, nothing written for a bad model."""
import json
import os
import shutil
import subprocess
import sys

import pytest

from conftest import ROOT
from derive import generate as gen
from derive.modelfile import ModelError, load_model


def test_committed_generated_files_are_byte_identical_to_a_fresh_regeneration():
    assert gen.check() == []


def test_regeneration_is_deterministic_across_processes_and_hash_seeds(tmp_path):
    code = ("import sys, hashlib; from derive.generate import render; from derive.modelfile import load_model;"
            "files = render(load_model('models/hpa_adb.toml'));"
            "print(hashlib.sha256(b''.join(k.encode() + v for k, v in sorted(files.items()))).hexdigest())")
    digests = set()
    for seed in ("0", "12345"):
        env = dict(os.environ, PYTHONHASHSEED=seed)
        out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, check=True)
        digests.add(out.stdout.strip())
    assert len(digests) == 1


def test_generate_regenerates_only_models_whose_hash_changed(tmp_path):
    models = tmp_path / "models"
    models.mkdir()
    for name in ("hpa_iso", "hpa_adb"):
        shutil.copy(ROOT / "models" / f"{name}.toml", models)
    out = tmp_path / "generated"
    paths = [str(models / "hpa_iso.toml"), str(models / "hpa_adb.toml")]
    first = gen.generate(paths, outroot=out)
    assert [a for _, a, _ in first] == ["generated", "generated"]
    before = {p.name: p.read_bytes() for p in (out / "hpa_adb").iterdir()}
    second = gen.generate(paths, outroot=out)
    assert [a for _, a, _ in second] == ["up to date", "up to date"]
    (models / "hpa_iso.toml").write_text((models / "hpa_iso.toml").read_text().replace("mass = 3.4", "mass = 4.0"))
    third = dict((m, a) for m, a, _ in gen.generate(paths, outroot=out))
    assert third == {"hpa_iso": "generated", "hpa_adb": "up to date"}
    assert {p.name: p.read_bytes() for p in (out / "hpa_adb").iterdir()} == before
    manifest = json.loads((out / "hpa_iso" / "manifest.json").read_text())
    assert manifest["model_hash"] == load_model(models / "hpa_iso.toml").hash


def test_a_hand_edited_generated_file_is_detected_and_replaced(tmp_path):
    out = tmp_path / "generated"
    path = str(ROOT / "models" / "hpa_iso.toml")
    gen.generate([path], outroot=out)
    c_file = out / "hpa_iso" / "hpa_iso.c"
    c_file.write_text(c_file.read_text() + "\n/* edited */\n")
    assert any("hpa_iso.c (differs)" in line for line in gen.check([path], outroot=out))
    assert gen.generate([path], outroot=out)[0][1] == "generated"
    assert gen.check([path], outroot=out) == []


def test_a_bad_model_writes_nothing(tmp_path):
    models = tmp_path / "models"
    models.mkdir()
    shutil.copy(ROOT / "models" / "hpa_adb.toml", models)
    (models / "hpa_iso.toml").write_text((ROOT / "models" / "hpa_iso.toml").read_text().replace("bore = 0.032", "bore = -1"))
    out = tmp_path / "generated"
    with pytest.raises(ModelError, match="cylinder.bore"):
        gen.generate([str(models / "hpa_adb.toml"), str(models / "hpa_iso.toml")], outroot=out)
    assert not out.exists()


def test_manifest_lists_functions_with_units_shapes_and_file_hashes(model_name):
    manifest = json.loads((ROOT / "generated" / model_name / "manifest.json").read_text())
    assert manifest["model_hash"] == load_model(ROOT / "models" / f"{model_name}.toml").hash
    assert {f"{model_name}.c", f"{model_name}.h", f"{model_name}_f32.c", f"{model_name}_f32.h"} <= set(manifest["files"])
    names = [f["name"] for f in manifest["functions"]]
    for required in ("valve_flow", "valve_flows", "actuator_force", "chamber_pressure_rate"):
        assert required in names
    for f in manifest["functions"]:
        for port in f["inputs"] + f["outputs"]:
            assert port["unit"] and port["shape"][1] == 1 and port["shape"][0] >= 1


def test_the_generator_hash_follows_an_edit_of_derive_within_one_process(tmp_path, monkeypatch):
    """generator_sources is parsed once per state of derive/ (a no-change ``pneupass generate``
    asks for it once per model); an edit, even one that keeps the size, must still change the hash."""
    copy = tmp_path / "derive"
    shutil.copytree(gen.DERIVE_DIR, copy, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(gen, "DERIVE_DIR", copy)
    before = gen.generator_hash()
    assert gen.generator_hash() == before
    valve = copy / "valve.py"
    text = valve.read_text()
    i = text.index("\"\"\"") + 3
    valve.write_text(text[:i] + ("X" if text[i] != "X" else "Y") + text[i + 1:])  # same size
    os.utime(valve, ns=(valve.stat().st_atime_ns, valve.stat().st_mtime_ns + 1_000_000))
    assert gen.generator_hash() != before
    assert copy / "valve.py" in gen.generator_sources()
