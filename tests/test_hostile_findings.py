"""Hostile-campaign runs that break the certificate ``g >= 0`` with settings the scenario file accepts
(docs/reliability.md, "Open: two accepted settings that break the certificate").

Found by ``campaigns/hpa_iso_hostile.toml`` (10,000 runs: indices 8113 and 6089) and
``campaigns/hpa_vertical_hostile.toml`` (index 6089) on the generated C of 2fa6d56; the generated C of
83f2870 (before issue 17's third round) gives the same violations (-0.447, -0.039 and -0.156 J). Each is written out here as a plain scenario. They are strict xfails: they
run in every ``make test``, and the day a fix makes them pass, the suite fails until they become
ordinary regression tests (as tests/test_plant_mismatch.py ``KNOWN_FAILURE`` did)."""
import pytest

from runtime.scenarios import scenario_from_dict
from runtime.simulate import simulate

FAST_STIFF_PERSON_AT_5_KHZ = {  # run 8113: needs all three of 5 kHz, 2000 N/m and 10 Hz (knock-outs)
    "model": "hpa_iso", "description": "hpa_iso_hostile run 8113",
    "run": {"duration": 2.0, "control_rate": 5000.0, "plant_substeps": 20, "seed": 1969562479},
    "human": {"stiffness": 2000.0, "damping": 21.81334053214527, "port": "load",
              "intent": {"kind": "sine", "amplitude": 0.028263285186414792, "frequency": 10.0, "offset": 0.05,
                         "phase": -360.0}},
    "controller": {"rho": 4.445353794096869, "KP": 30000.0},
    "plant": {"friction_viscous": 4.676284903356796, "friction_coulomb": 2.544245061197822,
              "heat_transfer": 14.995019256228488, "valve_lag": 0.003083597610616725,
              "mass_mismatch": -0.08871977599808278, "supply_pressure_offset": 413.5170384787598,
              "pressure_noise": 148.38439497073352, "force_noise": 0.11076112414415243, "position_quantum": 5e-06,
              "velocity_noise": 0.0017808574781658158, "stop_damping": 0.0, "valve_critical_ratio": 0.0,
              "force_quantum": 10.0},
    "initial": {"pressure_2": 600000.0},
}

LEAKING_OVERLAPPED_VALVE_AT_THE_STOP = {  # run 6089: needs the start at x = stroke, the overlap and the leak
    "model": "hpa_iso", "description": "hpa_iso_hostile run 6089",
    "run": {"duration": 2.0, "control_rate": 1000.0, "plant_substeps": 20, "seed": 1551694217},
    "human": {"stiffness": 398.0180604252075, "damping": 12.982157325141001, "port": "load",
              "intent": {"kind": "sine", "amplitude": 0.023971297020929875, "frequency": 0.9539247565747453,
                         "offset": 0.05}},
    "controller": {"rho": 2.775875232836998},
    "plant": {"friction_viscous": 2.85919809262172, "friction_coulomb": 4.786653399744255,
              "heat_transfer": 38.675045441720656, "valve_lag": 0.003913257108897065,
              "mass_mismatch": -0.09838350307470917, "supply_pressure_offset": 15076.53130089205,
              "pressure_noise": 403.23355151989546, "force_noise": 0.3336929182714643, "position_quantum": 1e-05,
              "velocity_noise": 0.00019453730616456988, "valve_overlap": 0.5, "leak_across": 0.0,
              "leak_ambient_2": 2.5e-08, "pressure_sensor_bandwidth": 0.0},
    "initial": {"position": 0.1},
}

LEAKING_OVERLAPPED_VALVE_AT_THE_TOP = {  # hpa_vertical run 6089: the same draw on the vertical rig
    **LEAKING_OVERLAPPED_VALVE_AT_THE_STOP, "model": "hpa_vertical", "description": "hpa_vertical_hostile run 6089",
    "human": {**LEAKING_OVERLAPPED_VALVE_AT_THE_STOP["human"], "stiffness": 519.4371845084397, "port": "carriage",
              "intent": {**LEAKING_OVERLAPPED_VALVE_AT_THE_STOP["human"]["intent"], "offset": 0.1}},
    "initial": {"position": 0.2},
    "plant": {**LEAKING_OVERLAPPED_VALVE_AT_THE_STOP["plant"], "leak_ambient_2": 4e-08},
}


# The same holes beyond the three campaign draws (docs/reliability.md, "Root causes"): a light virtual inertia at
# 1 kHz breaks both designs, and a lap at the realistic servo edge (15 %) is enough at the stop with a stiff person.
LIGHT_VIRTUAL_INERTIA_AT_1_KHZ = {
    **FAST_STIFF_PERSON_AT_5_KHZ, "description": "run 8113 at 1 kHz, Mv = 0.2 kg, rho = 8, 1000 N/m",
    "run": {**FAST_STIFF_PERSON_AT_5_KHZ["run"], "control_rate": 1000.0},
    "human": {**FAST_STIFF_PERSON_AT_5_KHZ["human"], "stiffness": 1000.0},
    "controller": {**FAST_STIFF_PERSON_AT_5_KHZ["controller"], "rho": 8.0, "Mv": 0.2},
}
LIGHT_VIRTUAL_INERTIA_AT_1_KHZ_ADIABATIC = {**LIGHT_VIRTUAL_INERTIA_AT_1_KHZ, "model": "hpa_adb"}
SERVO_LAP_AT_THE_STOP_WITH_A_STIFF_PERSON = {
    **LEAKING_OVERLAPPED_VALVE_AT_THE_STOP, "description": "run 6089 with a 15 % lap, 2000 N/m, 4 s",
    "run": {**LEAKING_OVERLAPPED_VALVE_AT_THE_STOP["run"], "duration": 4.0},
    "human": {**LEAKING_OVERLAPPED_VALVE_AT_THE_STOP["human"], "stiffness": 2000.0},
    "plant": {**LEAKING_OVERLAPPED_VALVE_AT_THE_STOP["plant"], "valve_overlap": 0.15},
}


@pytest.mark.xfail(strict=True, raises=AssertionError, reason="open: docs/reliability.md, accepted settings that break the certificate (root causes there)")
@pytest.mark.parametrize("case", [FAST_STIFF_PERSON_AT_5_KHZ, LEAKING_OVERLAPPED_VALVE_AT_THE_STOP,
                                  LEAKING_OVERLAPPED_VALVE_AT_THE_TOP, LIGHT_VIRTUAL_INERTIA_AT_1_KHZ,
                                  LIGHT_VIRTUAL_INERTIA_AT_1_KHZ_ADIABATIC, SERVO_LAP_AT_THE_STOP_WITH_A_STIFF_PERSON],
                         ids=["fast_stiff_person_at_5_kHz", "leaking_overlapped_valve_at_the_stop",
                              "leaking_overlapped_valve_at_the_top", "light_virtual_inertia_at_1_kHz",
                              "light_virtual_inertia_at_1_kHz_adiabatic", "servo_lap_at_the_stop_with_a_stiff_person"])
def test_accepted_hostile_setting_keeps_the_certificate(case):
    m = simulate(scenario_from_dict(case, case["description"], note=None), progress=False).metrics
    assert m["nan_count"] == 0
    assert m["passivity_certificate_min"] >= 0.0, m["passivity_certificate_min"]
