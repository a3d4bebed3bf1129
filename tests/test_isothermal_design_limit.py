"""Where the isothermal design's certificate ends (docs/theory.md "The isothermal design and real air").

The isothermal design books the air's storage as ``W_act(P, V)`` at ``To``. Real air compressed
faster than it cools heats up: along a closed isentropic compression the booked ``W_act`` grows by
``(gamma - 1) P ln(P/Po) (-V')`` more than the piston's work, while the air's exergy grows by exactly
the work (tests/test_energy.py::test_the_isothermal_storage_overcounts_a_fast_compression). The
tank pays the difference, whatever the valve does; a closed valve (the bound's answer when no
command is feasible) makes it worst. The hostile campaigns found it in 1-2 runs in 10,000 per
isothermal model (docs/reliability.md). This test keeps the case and the remedy: the same rig with
the adiabatic design keeps ``g >= 0``.
"""
from derive import generate as gen
from runtime.scenarios import load_scenario
from runtime.simulate import simulate
from conftest import ROOT

# hpa_vertical's free run from the top of the stroke: the person (600 N/m, no damping) pulls the
# carriage down 0.15 m, the amplifier drives it to about 2 m/s, the bound runs out and closes the
# valve, and the falling carriage compresses the closed lower chamber to about 13 bar
FALL = ["initial.position=0.2", "human.damping=0", "plant.valve_lag=0", "human.intent.offset=0.05"]


def _run(overrides, generated_dir=None):
    kwargs = {} if generated_dir is None else {"generated_dir": generated_dir}
    sc = load_scenario("hpa_vertical_free", overrides=overrides, **kwargs)
    result = simulate(sc, progress=False, **kwargs)
    assert result.metrics["nan_count"] == 0
    return result


def test_a_fast_closed_compression_drains_the_isothermal_design_s_tank():
    result = _run(FALL)
    g, tank = result.metrics["passivity_certificate_min"], result.metrics["tank_energy_min"]
    assert g < -5.0 and tank < -5.0  # the tank itself paid: measured, not a bookkeeping slip
    assert result.log["T1"].max() > 340.0  # the air heated by the compression
    assert result.log["P1"].max() > 1.0e6
    # with the same settings but a valve as slow as the controller's model, or air that cools as fast
    # as it is compressed, the certificate holds
    assert _run(FALL + ["plant.valve_lag=0.003"]).metrics["passivity_certificate_min"] >= 0.0
    assert _run(FALL + ["plant.heat_transfer=10000"]).metrics["passivity_certificate_min"] >= 0.0


def test_the_adiabatic_design_of_the_same_rig_keeps_the_certificate(tmp_path):
    text = (ROOT / "models" / "hpa_vertical.toml").read_text()
    assert 'design_process = "isothermal"' in text
    model = tmp_path / "hpa_vertical.toml"
    model.write_text(text.replace('design_process = "isothermal"', 'design_process = "adiabatic"'))
    out = tmp_path / "generated"
    gen.generate([str(model)], outroot=out, log=open("/dev/null", "w"))
    result = _run(FALL, generated_dir=out)
    assert result.metrics["passivity_certificate_min"] >= 0.0
    assert result.log["P1"].max() > 8.0e5  # still a hard compression above the supply (8.3 bar), booked as it happens
