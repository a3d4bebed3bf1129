"""Corrupted controller state, clamped parameters and unsafe compiler flags (issue 15, item 2).

A NaN, +-Inf or out-of-range value in any element of the controller's state closes the valve,
sets status bit 64 and re-initialises the state from the measurement (the tank keeps a valid
value, else it is emptied); no NaN latches, in either flavour. A parameter outside its range is
clamped and sets bit 128. -ffast-math and -ffinite-math-only would remove these guards, so the
generated C refuses to compile under them.
"""
import subprocess

import numpy as np
import pytest

from conftest import ROOT
from derive import hpa
from derive.hpa import DEFAULT_GAINS, DIAGNOSTICS, MEASUREMENTS, STATE
from runtime.build import STRICT_FLAGS, compiler

PARAMS = np.array(list(DEFAULT_GAINS.values()))
CORRUPT = (float("nan"), float("inf"), float("-inf"), 1e30, -1e30)


def _valid_point(c):
    meas = np.array([0.05, 0.02, 3.1e5, 2.9e5, 12.0])
    state = np.asarray(c.controller_init(meas=meas, params=PARAMS)["state"], dtype=float)
    return state, meas


def _step(c, state, meas, params=PARAMS):
    out = c.controller_step(state=state, meas=meas, params=params)
    return out["u"], np.asarray(out["next_state"], dtype=float), dict(zip(DIAGNOSTICS, out["diag"]))


@pytest.mark.parametrize("flavour", ["double", "float"])
def test_every_corrupted_state_element_closes_the_valve_and_reinitialises(model_name, flavour):
    from runtime import load

    c = load(model_name, flavour)
    state, meas = _valid_point(c)
    for k, name in enumerate(STATE):
        for bad in CORRUPT:
            if name == "E_f" and bad == -1e30:
                bad = -1e13
            s = state.copy()
            s[k] = bad
            u, nxt, diag = _step(c, s, meas)
            assert u == 0.0, (name, bad)
            assert int(diag["status"]) & hpa.CORRUPTED_STATE, (name, bad)
            assert np.all(np.isfinite(nxt)) and all(np.isfinite(v) for v in diag.values()), (name, bad)
            # the next call with a good measurement is a normal one: nothing latched
            u2, nxt2, diag2 = _step(c, nxt, meas)
            assert not int(diag2["status"]) & hpa.CORRUPTED_STATE, (name, bad)
            assert np.isfinite(u2) and np.all(np.isfinite(nxt2)), (name, bad)
            # a corrupted tank is emptied, never refilled: no energy from a fault
            assert nxt[STATE.index("E_f")] <= state[STATE.index("E_f")] + 1e-6


def test_a_tank_above_its_bound_is_corruption_not_energy(model_name):
    from runtime import load

    c = load(model_name)
    state, meas = _valid_point(c)
    state[STATE.index("E_f")] = 2.0 * DEFAULT_GAINS["E_max"]
    u, nxt, diag = _step(c, state, meas)
    assert u == 0.0 and int(diag["status"]) & hpa.CORRUPTED_STATE
    assert nxt[STATE.index("E_f")] == 0.0


def test_corrupted_state_with_a_bad_measurement_waits_for_a_good_one(model_name):
    from runtime import load

    c = load(model_name)
    state, meas = _valid_point(c)
    state[STATE.index("xv")] = float("nan")
    bad = meas.copy()
    bad[MEASUREMENTS.index("P1")] = float("nan")
    u, nxt, diag = _step(c, state, bad)
    assert u == 0.0 and int(diag["status"]) & hpa.CORRUPTED_STATE and int(diag["status"]) & hpa.BAD_MEASUREMENT
    assert nxt[STATE.index("W_prev")] == hpa.REINIT_MARKER and np.all(np.isfinite(nxt))
    u, nxt, diag = _step(c, nxt, meas)  # re-initialised from the first good measurement
    assert u == 0.0 and int(diag["status"]) & hpa.CORRUPTED_STATE and not int(diag["status"]) & hpa.BAD_MEASUREMENT
    u, nxt, diag = _step(c, nxt, meas)
    assert int(diag["status"]) & (hpa.CORRUPTED_STATE | hpa.BAD_MEASUREMENT) == 0


def test_a_parameter_out_of_range_is_clamped_and_reported(model_name):
    from runtime import load

    c = load(model_name)
    state, meas = _valid_point(c)
    assert not int(_step(c, state, meas)[2]["status"]) & hpa.PARAMETER_CLAMPED
    for value in (float("nan"), -1.0, 1e30):
        p = PARAMS.copy()
        p[list(DEFAULT_GAINS).index("Mv")] = value
        u, nxt, diag = _step(c, state, meas, p)
        assert int(diag["status"]) & hpa.PARAMETER_CLAMPED, value
        assert np.isfinite(u) and np.all(np.isfinite(nxt))


def test_every_parameter_one_ulp_outside_its_range_is_reported_and_its_ends_are_not(model_name):
    """derive/hpa.py ``clamped_parameters``: the status test ``sum |clamped - raw| != 0`` sees a move
    of one ulp at either end of every parameter's range (below zero, the smallest subnormal), and
    a parameter exactly at an end is not reported."""
    from runtime import load

    c = load(model_name)
    state, meas = _valid_point(c)
    for k, name in enumerate(DEFAULT_GAINS):
        lo, hi = hpa.PARAM_RANGES[name]
        for value, reported in ((lo, False), (hi, False), (np.nextafter(lo, -np.inf), True),
                                (np.nextafter(hi, np.inf), True)):
            p = PARAMS.copy()
            p[k] = value
            status = int(_step(c, state, meas, p)[2]["status"])
            assert bool(status & hpa.PARAMETER_CLAMPED) == reported, (name, value)


def test_a_corrupted_state_in_the_loop_does_not_latch_and_stays_passive(model_name):
    """One NaN written into each state element in turn, 200 steps apart, in a closed loop on the
    truth plant: the valve closes on those steps only, the run has no NaN and g >= 0."""
    from runtime import load
    from runtime.scenarios import load_scenario
    from injection import faulty_controller
    from runtime.simulate import CController, simulate

    sc = load_scenario(f"{model_name}_free", overrides=["run.duration=4.0"])
    inner = CController(load(model_name), sc.controller)
    faults = {1000 + 200 * i: i for i in range(len(STATE))}

    def inject(k, meas, state):
        if k in faults:
            state[faults[k]] = np.nan

    ctrl = faulty_controller(inner, inject)
    r = simulate(sc, controller=ctrl, progress=False)
    status = r.log["diag_status"].astype(int)
    corrupted = np.flatnonzero(status & hpa.CORRUPTED_STATE)
    assert list(corrupted) == sorted(faults)
    assert np.all(r.log["u"][corrupted] == 0.0)
    assert r.metrics["nan_count"] == 0 and r.metrics["passivity_certificate_min"] >= 0.0, r.metrics


@pytest.mark.parametrize("flag", ["-ffast-math", "-ffinite-math-only"])
def test_generated_c_refuses_fast_math(flag, tmp_path):
    for src in (ROOT / "generated" / "hpa_iso").glob("*.c"):
        proc = subprocess.run([compiler(), *STRICT_FLAGS, "-O2", flag, "-c", str(src), "-I", str(src.parent),
                               "-o", str(tmp_path / "x.o")], capture_output=True, text=True)
        assert proc.returncode != 0 and "remove this code's NaN and Inf guards" in proc.stderr, src.name
