"""Model files: typed, validated, one clear message per error; the hash is the canonical content."""
import re
import shutil

import pytest

from conftest import ROOT
from derive.modelfile import ModelError, load_model

SOURCE = ROOT / "models" / "hpa_iso.toml"


def _variant(tmp_path, edit, name="hpa_iso"):
    text = SOURCE.read_text()
    new = edit(text)
    assert new != text, "the edit must change the file"
    path = tmp_path / f"{name}.toml"
    path.write_text(new)
    return path


def _sub(pattern, repl):
    return lambda text: re.sub(pattern, repl, text, count=1, flags=re.M)


@pytest.mark.parametrize("edit, words", [
    (_sub(r"^bore = .*$", ""), ["actuators.drive.cylinder.bore", "missing", "(0, 1] m"]),
    (_sub(r"^rod = 0.012", "rod = 0.012\nrod_length = 0.3"),
     ["unknown key actuators.drive.cylinder.rod_length", "allowed keys"]),
    (_sub(r"^\[loads.load\]", "[load]"), ["unknown section [load]"]),
    (_sub(r"^stroke = .*$", 'stroke = "100 mm"'), ["actuators.drive.cylinder.stroke", "expected a number", "'100 mm'"]),
    (_sub(r"^stroke = .*$", "stroke = -0.1"), ["actuators.drive.cylinder.stroke = -0.1", "(0, 10] m"]),
    (_sub(r"^bore = .*$", "bore = 1e200"), ["actuators.drive.cylinder.bore = 1e+200", "(0, 1] m"]),
    (_sub(r"^bore = .*$", "bore = 1e400"), ["actuators.drive.cylinder.bore = inf", "finite"]),
    (_sub(r"^Ps = .*$", "Ps = 1e308"), ["supply.Ps = 1e+308", "(0, 1e+08] Pa"]),
    (_sub(r"^u_max = .*$", "u_max = 0.0"), ["actuators.drive.valve.u_max = 0.0", "(0, 0.01] m^2"]),
    (_sub(r"^gamma = .*$", "gamma = 1.0"), ["gas.gamma = 1.0", "(1, 1.67]"]),
    (_sub(r"^Ps = .*$", "Ps = 1.0e5"), ["supply.Ps = 100000.0", "above ambient.Po"]),
    (_sub(r"^rod = .*$", "rod = 0.04"), ["actuators.drive.cylinder.rod = 0.04", "below actuators.drive.cylinder.bore"]),
    (_sub(r'^design_process = .*$', 'design_process = "polytropic"'), ["model.design_process", "'isothermal', 'adiabatic'"]),
    (_sub(r"^mass = .*$", "mass = true"), ["loads.load.mass", "expected a number", "True"]),
    (_sub(r"^mass = .*$", "mass = 3.4.5"), ["not valid TOML"]),
    (_sub(r'^name = "hpa_iso"', 'name = "other"'), ["model.name = 'other'", "must equal the file name 'hpa_iso'"]),
    (_sub(r'^load = "load"', 'load = "cart"'), ["actuators.drive.mount.load = 'cart'", "one of 'load'"]),
    (_sub(r'^axis = .*$', 'axis = "diagonal"'), ["loads.load.axis = 'diagonal'", "'horizontal', 'vertical'"]),
    (_sub(r'^kind = "5/3"', 'kind = "3/2 pair"'), ["actuators.drive.valve.kind = '3/2 pair'", "metering family"]),
    (_sub(r'^family = .*$', 'family = "walker"'), ["model.family = 'walker'", "allowed", "'leg'"]),
    (_sub(r'^family = .*$', 'family = "leg"'), ["mechanism = None", "kind = 'serial'"]),
    (_sub(r'^family = .*$', 'family = "teleoperation"'), ["master.kind = 'none'", "teleoperation family"]),
    (_sub(r'^kind = "none".*$', 'kind = "electric"'), ["master.mass is missing", "kind = 'electric'"]),
    (_sub(r'^kind = "area".*$', 'kind = "table"\nunit = "V"\nsignal = [0.0, 5.0, 10.0]\narea = [-5e-6, 1e-6, 5e-6]'),
     ["actuators.drive.command.area", "0 at one breakpoint"]),
    (_sub(r'^kind = "area".*$', 'kind = "table"\nunit = "V"\nsignal = [0.0, 5.0, 4.0]\narea = [-5e-6, 0.0, 5e-6]'),
     ["actuators.drive.command.signal", "strictly increasing"]),
    (_sub(r'^kind = "area".*$', 'kind = "table"\nunit = "V"\nsignal = [0.0, 5.0, 10.0]\narea = [-4e-6, 0.0, 5e-6]'),
     ["actuators.drive.command.area", "from -u_max to +u_max"]),
    (_sub(r'^kind = "area".*$', 'kind = "table"'), ["actuators.drive.command.unit is missing", "kind = 'table'"]),
])
def test_bad_model_file_names_file_key_value_and_range(tmp_path, edit, words):
    path = _variant(tmp_path, edit)
    with pytest.raises(ModelError) as info:
        load_model(path)
    message = str(info.value)
    assert "\n" not in message
    assert str(path) in message
    for w in words:
        assert w in message, (w, message)


def test_hash_ignores_comments_whitespace_and_order_but_not_values(tmp_path):
    base = load_model(SOURCE)
    cosmetic = _variant(tmp_path, lambda t: "# a comment\n\n" + t.replace("gamma = 1.4", "gamma   =   1.4  # again"))
    assert load_model(cosmetic).hash == base.hash
    changed = tmp_path / "other" / "hpa_iso.toml"
    changed.parent.mkdir()
    changed.write_text(SOURCE.read_text().replace("mass = 3.4", "mass = 3.5"))
    assert load_model(changed).hash != base.hash


def test_integer_where_a_float_is_expected_is_accepted(tmp_path):
    path = _variant(tmp_path, _sub(r"^To = 293.15", "To = 293"))
    assert load_model(path)["ambient"]["To"] == 293.0 and isinstance(load_model(path)["ambient"]["To"], float)


def test_shipped_models_are_valid():
    for path in sorted((ROOT / "models").glob("*.toml")):
        m = load_model(path)
        assert m.name == path.stem and len(m.hash) == 64


def test_missing_file_is_a_model_error(tmp_path):
    with pytest.raises(ModelError, match="no such file"):
        load_model(tmp_path / "nope.toml")


def test_copy_of_a_model_under_a_new_name_needs_its_name_changed(tmp_path):
    path = tmp_path / "my_rig.toml"
    shutil.copy(SOURCE, path)
    with pytest.raises(ModelError, match="must equal the file name 'my_rig'"):
        load_model(path)


@pytest.mark.parametrize("content, words", [
    (b"\x89PNG\r\n\x1a\n\x00\x00binary", ["not a text file"]),
    ("bore = 0.03\n".encode("utf-16"), ["not a text file"]),
])
def test_binary_and_non_utf8_files_are_named(tmp_path, content, words):
    path = tmp_path / "hpa_iso.toml"
    path.write_bytes(content)
    with pytest.raises(ModelError) as info:
        load_model(path)
    assert str(path) in str(info.value) and all(w in str(info.value) for w in words)


def test_a_directory_is_named(tmp_path):
    path = tmp_path / "hpa_iso.toml"
    path.mkdir()
    with pytest.raises(ModelError, match="is a directory"):
        load_model(path)


def test_a_01_model_file_is_converted_with_a_one_line_note(tmp_path):
    import io
    import subprocess

    old = tmp_path / "hpa_iso.toml"
    old.write_text(LEGACY_HPA_ISO)
    note = io.StringIO()
    m = load_model(old, note=note)
    assert m.legacy and note.getvalue().count("\n") == 1 and "pneupass upgrade" in note.getvalue()
    new = load_model(SOURCE, note=None)
    assert m.data == new.data  # the same system as the shipped file
    # pneupass upgrade rewrites it in the system form, keeps the old file, and it then loads as the same system
    proc = subprocess.run([str(ROOT / ".venv" / "bin" / "pneupass"), "upgrade", str(old)], capture_output=True,
                          text=True)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "hpa_iso.toml.bak").read_text() == LEGACY_HPA_ISO
    note = io.StringIO()
    again = load_model(old, note=note)
    assert not again.legacy and note.getvalue() == "" and again.data == new.data


def test_rig_view_gives_the_single_actuator_sections():
    m = load_model(ROOT / "models" / "hpa_vertical.toml")
    rig = m.rig()
    assert rig.actuator == "lift" and rig["cylinder"]["bore"] == 0.04 and m["cylinder"] is rig["cylinder"]
    assert rig["load"] == {"mass": 10.0, "gravity_x": -9.80665, "name": "carriage"}
    assert load_model(SOURCE)["load"]["gravity_x"] == 0.0


# models/hpa_iso.toml as it was in the 0.1 single-rig form
LEGACY_HPA_ISO = """[model]
name = "hpa_iso"
description = "single-DOF human power amplifier, 3.4 kg load, isothermal design model"
design_process = "isothermal"

[gas]
R = 287.05
gamma = 1.4

[ambient]
Po = 101325.0
To = 293.15

[supply]
Ps = 6.0e5
Ts = 293.15

[cylinder]
bore = 0.032
rod = 0.012
stroke = 0.100
dead_length_1 = 0.008
dead_length_2 = 0.008

[valve]
u_max = 5.0e-6
laminar_ratio = 0.995
lag = 0.003

[load]
mass = 3.4
"""
