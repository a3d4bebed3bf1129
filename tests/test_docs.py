"""Docs that are generated from the code must match it."""
from conftest import ROOT
from derive.modelfile import schema_markdown


def test_models_doc_has_the_current_schema_table():
    assert schema_markdown() in (ROOT / "docs" / "models.md").read_text()


def test_readme_example_output_matches_the_generated_c():
    from runtime import load

    text = (ROOT / "README.md").read_text()
    mdot = load("hpa_iso").valve_flow(Pu=6e5, Pd=1e5, Tu=293.15, u=1e-6)["mdot"]
    assert f'{{"mdot": {mdot!r}}}' in text
