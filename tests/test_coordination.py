"""Co-ordination performance on the truth plant with sensor noise, both design models [THEORY §6, issue 4]."""
import numpy as np
import pytest

from derive import hpa
from derive.modelfile import load_model
from runtime import load
from runtime.scenarios import random_scenario
from injection import faulty_controller
from runtime.simulate import CController, simulate

RUNS = 24  # alternating free / wall
# m: about 1.5x the worst measured over this suite (0.30 / 0.40 / 0.16 mm free, 0.76 / 0.77 / 0.38 mm in
# contact for hpa_iso / hpa_adb / hpa_vertical); the DSCC 2009 experiment had 1.0 / 3.5 mm
LIMIT = {"free": 0.6e-3, "wall": 1.2e-3}
FORCE_LIMIT = 0.32  # worst measured 0.198 / 0.210 / 0.021
AIM = {"free": 0.5e-3, "wall": 2.0e-3}


@pytest.mark.slow
def test_position_co_ordination_and_amplified_force_over_randomised_runs(model_name):
    rng = np.random.default_rng(7)
    worst = {"free": 0.0, "wall": 0.0}
    worst_force = 0.0
    for k in range(RUNS):
        kind = ("free", "wall")[k % 2]
        result = simulate(random_scenario(rng, model_name, kind), progress=False)
        m, log = result.metrics, result.log
        assert m["nan_count"] == 0
        worst[kind] = max(worst[kind], m["rms_position_error"])
        if kind == "wall":
            contact = log["Fe"] < -5.0
            assert contact.mean() > 0.05  # the run really pressed on the wall
            amplified = result.gains["rho"] * log["Fh"][contact]
            rel = np.sqrt(np.mean((log["Fa"][contact] - amplified) ** 2) / np.mean(amplified ** 2))
            worst_force = max(worst_force, rel)
    print(f"{model_name}: worst RMS x - xv {worst['free'] * 1e3:.2f} mm free (aim {AIM['free'] * 1e3} mm), "
          f"{worst['wall'] * 1e3:.2f} mm contact (aim {AIM['wall'] * 1e3} mm); worst RMS (Fa - rho Fh)/rho Fh "
          f"in contact {worst_force:.3f}")
    for kind in LIMIT:
        assert worst[kind] <= LIMIT[kind], (kind, worst[kind])
    assert worst_force <= FORCE_LIMIT


# a person and motion that saturate the rig's valve most of the time (the 8 mm^2 valve of the
# vertical rig needs a faster, stiffer drive: 8 Hz at 3000 N/m saturates it 0.7 % of the time)
# a stiff person (at the accepted 2 kN/m) and high gains or amplification: the valve saturates
SATURATING_DRIVE = {"hpa_vertical": (2000.0, 8.0, {"rho": 8.0})}
SATURATING_DEFAULT = (2000.0, 10.0, {"rho": 5.0, "KP": 3e4, "KE": 200.0, "lam": 3000.0})


def test_valve_saturation_is_handled_by_anti_windup(model_name):
    """A stiff person driving a 2 cm, 8 Hz motion saturates the valve most of the time (without
    reaching the end stops); the virtual state must not run away and the loop must stay passive."""
    stiffness, frequency, gains = SATURATING_DRIVE.get(model_name, SATURATING_DEFAULT)
    sc = random_scenario(np.random.default_rng(3), model_name, "free",
                         human={"stiffness": stiffness, "damping": 40.0,
                                "intent": {"kind": "sine", "amplitude": 0.02, "frequency": frequency,
                                           "offset": sc_stroke(model_name) / 2}}, controller=gains)
    result = simulate(sc, progress=False)
    log, m = result.log, result.metrics
    saturated = (log["diag_status"].astype(int) & hpa.SATURATED) != 0
    assert saturated.mean() > 0.25, "the scenario must saturate the valve"
    assert 0.0 < log["x"].min() and log["x"].max() < sc_stroke(model_name)
    assert m["nan_count"] == 0 and m["passivity_certificate_min"] >= 0
    assert np.max(np.abs(log["x"] - log["diag_xv"])) < 0.01  # the anti-windup gap plus one step
    assert np.max(np.abs(log["diag_xv_dot"])) < 3.0  # the motion's peak speed is about 1 m/s


def sc_stroke(model_name):
    from conftest import ROOT

    return hpa.Design(load_model(ROOT / "models" / f"{model_name}.toml")).stroke


def test_bad_measurements_in_the_loop_close_the_valve_and_the_loop_recovers(model_name):
    """NaN and out-of-range sensor values for 30 ms at t = 2 s; the generated C handles them."""
    compiled = load(model_name)
    sc = random_scenario(np.random.default_rng(11), model_name, "free")
    faults = {2000 + i: ("P1", np.nan) if i % 3 == 0 else ("x", 1.0) if i % 3 == 1 else ("Fh", np.inf)
              for i in range(30)}
    inner = CController(compiled, sc.controller)

    def inject(k, meas, state):
        if k in faults:
            name, value = faults[k]
            meas[inner.meas_names.index(name)] = value

    ctrl = faulty_controller(inner, inject)
    result = simulate(sc, controller=ctrl, progress=False)
    log, m = result.log, result.metrics
    status = log["diag_status"].astype(int)
    bad = (status & hpa.BAD_MEASUREMENT) != 0
    assert list(np.flatnonzero(bad)) == sorted(faults)
    assert np.all(log["u"][bad] == 0.0)
    assert m["nan_count"] == 0 and m["passivity_certificate_min"] >= 0
    late = log["t"] > 4.0
    assert np.sqrt(np.mean((log["x"][late] - log["diag_xv"][late]) ** 2)) < 1e-3
