"""A fast, hard compression of a closed chamber (docs/theory.md "The isothermal design and real air",
and the flywheel bound item 5).

The isothermal design books the air's storage as ``W_act(P, V)`` at ``To``. Real air compressed
faster than it cools heats up: along a closed isentropic compression the booked ``W_act`` grows by
``(gamma - 1) P ln(P/Po) (-V')`` more than the piston's work, while the air's exergy grows by exactly
the work (tests/test_energy.py::test_the_isothermal_storage_overcounts_a_fast_compression). The
tank pays the difference. When the bound found no feasible command it used to close the valve, and
a load that then compressed the closed chamber drove the certificate to -10.3 J in the case below
(-2.8 and -8.0 J in the hostile campaigns). The bound now takes the command that returns the most
energy to the tank when there is one (an exhaust of the compressed chamber), and closes only
otherwise.
"""
from derive import generate as gen
from runtime.scenarios import load_scenario
from runtime.simulate import simulate
from conftest import ROOT

# hpa_vertical's free run from the top of the stroke: the person (600 N/m, no damping) pulls the
# carriage down 0.15 m and the amplifier drives it to about 2 m/s; at the bottom the tank's reserve
# is gone while the carriage compresses the lower chamber
FALL = ["initial.position=0.2", "human.damping=0", "plant.valve_lag=0", "human.intent.offset=0.05"]


def _run(overrides, generated_dir=None):
    kwargs = {} if generated_dir is None else {"generated_dir": generated_dir}
    sc = load_scenario("hpa_vertical_free", overrides=overrides, **kwargs)
    result = simulate(sc, progress=False, **kwargs)
    assert result.metrics["nan_count"] == 0
    return result


def test_the_isothermal_design_exhausts_instead_of_closing_when_the_reserve_is_gone():
    result = _run(FALL)
    log = result.log
    assert result.metrics["passivity_certificate_min"] >= 0.0  # was -10.3 J with the valve closed
    assert log["xdot"].min() < -1.8 and log["T1"].max() > 330.0  # the same fast, heating compression
    infeasible = (log["diag_status"].astype(int) & 16) != 0
    assert infeasible.any() and (log["u"][infeasible] != 0.0).all()  # an exhaust, not a closed valve
    # the same run with a valve as slow as the controller's model, or with air that cools as fast
    # as it is compressed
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
    assert result.log["P1"].max() > 7.0e5  # a hard compression above the supply
