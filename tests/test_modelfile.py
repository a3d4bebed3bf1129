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
    (_sub(r"^bore = .*$", ""), ["cylinder.bore", "missing", "(0, inf) m"]),
    (_sub(r"^rod = 0.012", "rod = 0.012\nrod_length = 0.3"), ["unknown key cylinder.rod_length", "allowed keys"]),
    (_sub(r"^\[load\]", "[loads]"), ["unknown section [loads]"]),
    (_sub(r"^stroke = .*$", 'stroke = "100 mm"'), ["cylinder.stroke", "expected a number", "'100 mm'"]),
    (_sub(r"^stroke = .*$", "stroke = -0.1"), ["cylinder.stroke = -0.1", "(0, inf) m"]),
    (_sub(r"^u_max = .*$", "u_max = 0.0"), ["valve.u_max = 0.0", "(0, inf) m^2"]),
    (_sub(r"^gamma = .*$", "gamma = 1.0"), ["gas.gamma = 1.0", "(1, 1.67]"]),
    (_sub(r"^Ps = .*$", "Ps = 1.0e5"), ["supply.Ps = 100000.0", "above ambient.Po"]),
    (_sub(r"^rod = .*$", "rod = 0.04"), ["cylinder.rod = 0.04", "below cylinder.bore"]),
    (_sub(r'^design_process = .*$', 'design_process = "polytropic"'), ["model.design_process", "'isothermal', 'adiabatic'"]),
    (_sub(r"^mass = .*$", "mass = true"), ["load.mass", "expected a number", "True"]),
    (_sub(r"^mass = .*$", "mass = 3.4.5"), ["not valid TOML"]),
    (_sub(r'^name = "hpa_iso"', 'name = "other"'), ["model.name = 'other'", "must equal the file name 'hpa_iso'"]),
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
    cosmetic = _variant(tmp_path, lambda t: "# a comment\n\n" + t.replace("gamma = 1.4", "gamma   =   1.40"))
    assert load_model(cosmetic).hash == base.hash
    changed = tmp_path / "other" / "hpa_iso.toml"
    changed.parent.mkdir()
    changed.write_text(SOURCE.read_text().replace("mass = 3.4", "mass = 3.5"))
    assert load_model(changed).hash != base.hash


def test_integer_where_a_float_is_expected_is_accepted(tmp_path):
    path = _variant(tmp_path, _sub(r"^To = 293.15", "To = 293"))
    assert load_model(path)["ambient"]["To"] == 293.0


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
