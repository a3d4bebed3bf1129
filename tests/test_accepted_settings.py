"""Passive wherever an input is accepted (issue 15, item 3): each setting that broke the
certificate is now either kept at ``g >= 0`` or rejected by validation with a message.

| case (issue 15)                                      | what happens now                                   |
|------------------------------------------------------|----------------------------------------------------|
| adiabatic, 5 ms valve lag, +40 kPa, 1900 N/m, 3.3 Hz | kept: g >= 0, both flavours                         |
| the same with a 6.7 ms lag (g = -0.27 J even with a  | rejected: plant.valve_lag <= 6 ms and <= 5/3 of     |
|   matched 6.7 ms model)                              |   controller.tau_v; controller.tau_v <= 6 ms         |
| initial velocity 2 m/s                               | rejected: initial.velocity in [-1, 1] m/s           |
| control_rate = 100                                   | rejected: run.control_rate in [500, 5000] Hz       |
| a 1e4 N load release                                 | rejected: beyond half the actuator's weaker push    |
| E_f0 = 0, E_f0 < E_min                               | rejected: controller.E_f0 in [E_min, E_max]         |
| the edges of those ranges                            | kept: g >= 0                                        |
| a start chamber 1 cannot balance (was -7.7 J)        | rejected when the run starts, with the pressure     |
|                                                      |   it would need                                     |
| a fast compression of a closed chamber, isothermal   | kept: the bound exhausts instead of closing         |
|   design (was -10.3 J)                               |   (tests/test_isothermal_design_limit.py)           |
"""
import pytest

from runtime.scenarios import ScenarioError, load_scenario, read_manifest
from runtime.simulate import simulate

STIFF_FAST = ["human.stiffness=1900",
              'human.intent={ kind = "sine", amplitude = 0.038, frequency = 3.3, offset = 0.05 }',
              "plant.supply_pressure_offset=4e4"]


def _assert_rejected(overrides, words):
    """hpa_iso_free with ``overrides`` is rejected in one line naming the file and every word."""
    with pytest.raises(ScenarioError) as err:
        load_scenario("hpa_iso_free", overrides=overrides)
    message = str(err.value)
    assert "hpa_iso_free.toml" in message and "\n" not in message
    for w in words:
        assert w in message, (w, message)


def _g(name, overrides, flavour="double"):
    m = simulate(load_scenario(name, overrides=overrides), progress=False, flavour=flavour).metrics
    assert m["nan_count"] == 0
    return m["passivity_certificate_min"]


@pytest.mark.parametrize("flavour", ["double", "float32"])
def test_the_stiff_fast_person_with_a_slow_valve_stays_passive(flavour):
    assert _g("hpa_adb_free", STIFF_FAST + ["plant.valve_lag=0.005"], flavour) >= 0.0
    # a valve slower than 5/3 of the controller's model is rejected; with the model at 6 ms it is kept
    with pytest.raises(ScenarioError, match=r"plant.valve_lag = 0.0055: allowed range \[0, 0.005\] s"):
        load_scenario("hpa_adb_free", overrides=STIFF_FAST + ["plant.valve_lag=0.0055"])
    assert _g("hpa_adb_free", STIFF_FAST + ["plant.valve_lag=0.006", "controller.tau_v=0.006"], flavour) >= 0.0
    # a 6.7 ms valve breaks the loop even with a matched model (g = -0.27 J): rejected outright
    for extra in (["plant.valve_lag=0.0067"], ["controller.tau_v=0.0067"]):
        with pytest.raises(ScenarioError, match=r"= 0.0067: allowed range"):
            load_scenario("hpa_adb_free", overrides=STIFF_FAST + extra)


@pytest.mark.parametrize("overrides, words", [
    (["initial.velocity=2.0"], ["initial.velocity = 2.0", "[-1, 1] m/s"]),
    (["run.control_rate=100", "run.plant_substeps=200"], ["run.control_rate = 100.0", "[500, 5000] Hz"]),
    (["environment.load.release={ force = 1e4, time = 2.0 }"], ["environment.load.release.force = 10000.0",
                                                                  "half of what the actuator can push"]),
    (["controller.E_f0=0.0"], ["controller.E_f0 = 0.0", "[0.5, 2.0] J"]),
    (["controller.E_f0=0.3"], ["controller.E_f0 = 0.3", "from controller.E_min to controller.E_max"]),
    (["controller.E_min=1.5"], ["controller.E_f0 = 1.0", "[1.5, 2.0] J"]),
])
def test_settings_the_controller_cannot_make_safe_are_rejected(overrides, words):
    _assert_rejected(overrides, words)


def _default(model, gain):
    from runtime.scenarios import controller_defaults

    return controller_defaults(read_manifest(model))[gain]


def _velocity_edge(model):
    """The largest accepted start speed: 1 m/s, or where the load's kinetic energy reaches the reserve."""
    system = read_manifest(model)["system"]
    mass = system["components"]["loads"][system["ports"][system["human_port"]]["component"]]["mass"]
    return min(1.0, (2.0 * _default(model, "E_min") / mass) ** 0.5 * (1 - 1e-9))


@pytest.mark.parametrize("model", ["hpa_iso", "hpa_adb", "hpa_vertical"])
def test_the_edges_of_the_accepted_ranges_stay_passive(model):
    port = read_manifest(model)["system"]["human_port"]
    limit = read_manifest(model)["system"]["ports"][port]["environment"]["release_force_limit"]
    v_edge = _velocity_edge(model)
    for overrides in ([f"initial.velocity={v_edge}"], [f"initial.velocity={-v_edge}"],
                      ["run.control_rate=500", "run.plant_substeps=40"],
                      [f"environment.{port}.release={{ force = {limit}, time = 2.0 }}"],
                      [f"environment.{port}.release={{ force = {-limit}, time = 2.0 }}"],
                      [f"controller.E_f0={read_manifest(model)['functions'] and _default(model, 'E_min')}"]):
        assert _g(f"{model}_wall", overrides) >= 0.0, overrides


@pytest.mark.parametrize("overrides, words", [
    # the hostile campaign's worst edges (docs/campaigns.md) are outside the accepted ranges now
    (["plant.pressure_noise=1e6"], ["plant.pressure_noise = 1000000.0", "[0, 2000] Pa"]),
    (["plant.force_noise=1e4"], ["plant.force_noise = 10000.0", "[0, 10] N"]),
    (["plant.friction_coulomb=1e4"], ["plant.friction_coulomb = 10000.0", "[0, 86.1649] N"]),
    (["plant.supply_pressure_offset=1e7"], ["plant.supply_pressure_offset = 10000000.0", "[-60000, 60000] Pa"]),
    (["plant.mass_mismatch=-1.8"], ["plant.mass_mismatch = -1.8", "[-1.7, 3.4] kg"]),
    (["human.stiffness=1e4"], ["human.stiffness = 10000.0", "[0, 2000] N/m"]),
    (["controller.KP=1e7"], ["controller.KP = 10000000.0", "[0, 30000] N/m"]),
    (["controller.flow_margin=1.0"], ["controller.flow_margin = 1.0", "[0, 0.3]"]),
    (["initial.velocity=-0.5", "human.damping=1000.0"], ["human.damping = 1000.0", "at the start"]),
    (["initial.velocity=-1.0"], ["initial.velocity = -1.0", "kinetic energy at the start", "controller.E_min"]),
    (["plant.stop_stiffness=1000.0"], ["plant.stop_stiffness = 1000.0", "[100000, 1e+09] N/m"]),
    (["plant.stop_damping=1e6"], ["plant.stop_damping = 1000000.0", "[0, 10000] N s/m"]),
    (['environment.load.wall={ position = -1.0, stiffness = 1e6, damping = 0.0 }'],
     ["environment.load.wall.position = -1.0", "ahead of the start", "may not start inside the wall"]),
])
def test_the_hostile_campaigns_worst_edges_are_rejected(overrides, words):
    _assert_rejected(overrides, words)


def test_a_start_chamber_1_cannot_balance_is_rejected_when_the_run_starts():
    """The hostile campaign's largest class on hpa_iso (8 of its 10 violations, g down to -7.7 J): a
    person pushing 225 N at the start (human.damping = 1000 N s/m at -0.22 m/s) needs chamber 1
    below vacuum; plant_init floored it at 1 kPa, where its measurement flickered across the
    controller's validity limit. The start's balance must lie between ambient and supply."""
    overrides = ["human.damping=1000", "initial.velocity=-0.2247", "initial.position=0.05",
                 'human.intent={ kind = "sine", amplitude = 0.027, frequency = 0.98, offset = 0.05 }']
    with pytest.raises(ScenarioError) as err:
        simulate(load_scenario("hpa_iso_free", overrides=overrides), progress=False)
    message = str(err.value)
    assert "hpa_iso_free.toml: initial:" in message and "\n" not in message
    assert "needs P1 = " in message and "allowed range [101325, 600000] Pa" in message
    assert "initial.pressure_2" in message
    # a start the balance can hold is kept, and stays passive
    assert _g("hpa_iso_free", ["human.damping=100", "initial.velocity=-0.2247", "initial.position=0.05"]) >= 0.0
