"""Independent metering over randomised runs on the truth plant with the reservoir [THEORY §9, §6.4, §11.7].

The randomised suite of THEORY §6.4 (runtime/scenarios.py ``random_scenario``: people 150-500 N/m,
walls 1e4-2e5 N/m, rho 2-5, friction, mass and supply mismatch, 2-5 ms valve lag, sensor noise),
with the damper-like person and the released load of tests/test_passivity.py, on the valve-pair
models and on the 5/3 models from the same reservoir: ``g >= 0`` and no NaN in every run, the
position co-ordination within the issue's aims (free <= 0.5 mm, contact <= 2.0 mm RMS) and as good
as with the 5/3 valve, and the low-chamber switch not chattering.
"""
import numpy as np
import pytest

from runtime.scenarios import random_scenario
from runtime.simulate import simulate

RUNS = 24
KINDS = ("free", "wall", "resist", "release")
AIM = {"free": 0.5e-3, "wall": 2.0e-3}
# switches of the low chamber per second of run: at most two per half period of the fastest (1 Hz)
# motion would be 4/s; chatter (a switch every few ms) is hundreds
SWITCH_RATE_LIMIT = 4.0


def _gains(rng):
    return {"KP": rng.uniform(3000.0, 6000.0), "KE": rng.uniform(20.0, 40.0), "lam": rng.uniform(500.0, 1000.0),
            "Mv": rng.uniform(0.8, 1.5), "rho": rng.uniform(2.0, 5.0)}


def _suite(model):
    rng = np.random.default_rng(sum(map(ord, model[-3:])))  # the same runs for hpa_im_X and hpa_rs_X
    out = []
    for k in range(RUNS):
        kind = KINDS[k % len(KINDS)]
        r = simulate(random_scenario(rng, model, kind, controller=_gains(rng)), progress=False)
        sw = r.log["diag_switched"] if "diag_switched" in r.log.dtype.names else None
        out.append({"kind": kind, "m": r.metrics,
                    "switch_rate": None if sw is None else float(sw.sum() / r.metrics["duration"]),
                    "max_switches_per_s": None if sw is None else
                    int(max(sw[i:i + 1000].sum() for i in range(0, len(sw), 1000)))})
    return out


@pytest.mark.slow
@pytest.mark.parametrize("design", ["iso", "adb"])
def test_pair_is_passive_co_ordinated_and_as_good_as_the_5_3_valve(design):
    pair, five = _suite(f"hpa_im_{design}"), _suite(f"hpa_rs_{design}")
    worst = {m: {"free": 0.0, "wall": 0.0, "g": np.inf} for m in ("pair", "5/3")}
    for label, runs in (("pair", pair), ("5/3", five)):
        for k, run in enumerate(runs):
            m = run["m"]
            assert m["nan_count"] == 0, (label, k, run["kind"])
            assert m["passivity_certificate_min"] >= 0.0, (label, k, run["kind"], m["passivity_certificate_min"])
            worst[label]["g"] = min(worst[label]["g"], m["passivity_certificate_min"])
            if run["kind"] in AIM:
                worst[label][run["kind"]] = max(worst[label][run["kind"]], m["rms_position_error"])
    rates = [r["switch_rate"] for r in pair]
    peak = max(r["max_switches_per_s"] for r in pair)
    print(f"hpa_im_{design} vs hpa_rs_{design}, {RUNS} runs each: worst RMS x - xv free "
          f"{worst['pair']['free'] * 1e3:.3f} / {worst['5/3']['free'] * 1e3:.3f} mm, contact "
          f"{worst['pair']['wall'] * 1e3:.3f} / {worst['5/3']['wall'] * 1e3:.3f} mm, g min "
          f"{worst['pair']['g']:.3f} / {worst['5/3']['g']:.3f} J; low-chamber switches per second: mean "
          f"{np.mean(rates):.2f}, max {max(rates):.2f}, most in one second {peak}")
    for kind, aim in AIM.items():
        assert worst["pair"][kind] <= aim, (kind, worst["pair"][kind])
        # as good as the 5/3 valve on the same runs, up to 25 % (noise realisations differ per run)
        assert worst["pair"][kind] <= 1.25 * worst["5/3"][kind] + 0.05e-3, (kind, worst)
    assert max(rates) <= SWITCH_RATE_LIMIT and peak <= 2 * SWITCH_RATE_LIMIT, (rates, peak)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["hpa_im_iso", "hpa_im_adb"])
def test_valve_mismatch_in_the_plant_keeps_the_certificate(model):
    """Issue 15 for this family: randomised runs with both true 3/2 valves drawn over a servo valve's
    tolerances (tests/test_plant_mismatch.py ``random_mismatch``), 12 per model: g >= 0, no NaN
    (24 per model measured worst g 0.53 / 0.61 J)."""
    from pathlib import Path

    from derive.modelfile import load_model
    from test_plant_mismatch import random_mismatch

    m = load_model(Path(__file__).resolve().parent.parent / "models" / f"{model}.toml")
    u_max = m.rig(list(m.actuators)[0])["valve"]["u_max"]
    rng = np.random.default_rng(sum(map(ord, model)) + 99)
    for k in range(12):
        kind = KINDS[k % len(KINDS)]
        mismatch = random_mismatch(rng, u_max)
        r = simulate(random_scenario(rng, model, kind, plant=mismatch), progress=False).metrics
        assert r["nan_count"] == 0, (k, kind, mismatch)
        assert r["passivity_certificate_min"] >= 0.0, (k, kind, r["passivity_certificate_min"], mismatch)
