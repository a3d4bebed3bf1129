"""Randomised closed-loop suites of the teleoperators on the truth plant [THEORY §7, §11.7; issue 10].

Per model 24 runs of 8 s (8 free, 8 in hard contact, 8 with an energy-extracting person), each
randomised as runtime.scenarios.random_scenario does it (THEORY §6.4: person stiffness and
intent, friction, valve lag 2-5 ms, load mass and supply mismatch, heat transfer, sensor noise),
with THEORY §7's robust default gains, ``rho = 1``. The contact runs put a wall of 1e5-2e5 N/m at
the slave's (or the carried plate's) port 1-6 mm above the centre of the motion (where the runs
start), so the intent pushes 14-29 mm into it; the master must travel (10 mm free, 3 mm in
contact, 0.5 mm against the damper-like person who stops it), so no run passes by standing still. In every run ``g >= 0``, no NaN, and the bookkeeping closes; the
worst RMS master-slave co-ordination meets issue 10's targets (0.25 mm free, 1.5 mm contact).
"""
import numpy as np
import pytest

from runtime.scenarios import random_scenario
from runtime.simulate import simulate

MODELS = ("tele_iso", "tele_adb", "tele_electric", "tele_plate4")
RUNS = 24
KINDS = ("free", "wall", "resist")
TARGET = {"free": 0.25e-3, "wall": 1.5e-3, "resist": 1.5e-3}  # m, worst RMS master-slave co-ordination
MIN_TRAVEL = {"free": 0.01, "wall": 0.003, "resist": 0.0005}  # m of the master in a run
ACCOUNTING_LIMIT = 0.02  # J over 8 s: the amplifier suite's scale (tests/test_passivity.py)


# the person's force amplification: THEORY §7 leaves it to the user; the plate's five cylinders
# have 10-30 N of Coulomb friction together, which a person's 3-15 N amplified 4 times (eta = 3)
# does not always break, so its suite carries the plate with eta = 8
ETA = {"tele_plate4": 8.0}


def _run(rng, model, kind, flavour="double"):
    wall = None
    if kind == "wall":
        wall = {"position": 0.05 + rng.uniform(0.001, 0.006), "stiffness": rng.uniform(1e5, 2e5),
                "damping": rng.uniform(0.0, 300.0)}
    extra = {"wall": wall} if wall else {}
    gains = {"rho": 1.0, **({"eta": ETA[model]} if model in ETA else {})}
    sc = random_scenario(rng, model, kind, controller=gains, **extra)
    r = simulate(sc, progress=False, flavour=flavour)
    return sc, r.metrics, float(np.ptp(r.log[r.scenario.system["coordination"][0]["position"][0]]))


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
def test_randomised_suite_is_passive_and_coordinated(model):
    rng = np.random.default_rng(sum(map(ord, model)))
    worst = {k: 0.0 for k in KINDS}
    g_min, contacts = np.inf, 0
    for k in range(RUNS):
        kind = KINDS[k % len(KINDS)]
        sc, m, travel = _run(rng, model, kind)
        where = (k, kind, sc.as_toml())
        assert travel > MIN_TRAVEL[kind], (travel, where)  # the master did move
        assert m["nan_count"] == 0, where
        assert m["passivity_certificate_min"] >= 0.0, (m, where)
        assert m["energy_accounting_error"] <= ACCOUNTING_LIMIT, (m["energy_accounting_error"], where)
        worst[kind] = max(worst[kind], m["rms_master_slave_error"])
        g_min = min(g_min, m["passivity_certificate_min"])
        contacts += kind == "wall" and m["max_wall_penetration"] > 0
    print(f"{model}: {RUNS} runs, worst RMS master-slave free {worst['free'] * 1e3:.3f} mm, contact "
          f"{worst['wall'] * 1e3:.3f} mm, resisting person {worst['resist'] * 1e3:.3f} mm, g >= {g_min:.3f} J")
    assert contacts == RUNS // len(KINDS)  # every contact run met its wall
    for kind, limit in TARGET.items():
        assert worst[kind] <= limit, (kind, worst)


@pytest.mark.slow
def test_float32_controller_in_a_randomised_suite():
    """The firmware's code (float32 C) on the double plant, 6 runs per kind on tele_iso: g >= 0."""
    rng = np.random.default_rng(99)
    for k in range(6):
        kind = KINDS[k % len(KINDS)]
        sc, m, _ = _run(rng, "tele_iso", kind, flavour="float32")
        assert m["flavour"] == "float32" and m["nan_count"] == 0, (k, kind)
        assert m["passivity_certificate_min"] >= 0.0, (m, sc.as_toml())
        assert m["rms_master_slave_error"] <= TARGET[kind], (kind, m["rms_master_slave_error"])


@pytest.mark.slow
@pytest.mark.parametrize("model", MODELS)
def test_valve_mismatch_in_the_plant_keeps_the_certificate(model):
    """Issue 15 for this family: the suite's runs with every true valve drawn over a servo valve's
    tolerances (tests/test_plant_mismatch.py ``random_mismatch``: area, asymmetry, nonlinearity, lap,
    the ISO 6358 law, leaks, sensor dynamics), 12 per model: g >= 0, no NaN (48 per model measured
    worst g 0.63-1.64 J, docs/reliability.md)."""
    from test_plant_mismatch import random_mismatch

    rng = np.random.default_rng(sum(map(ord, model)) + 77)
    u_max = 5.0e-6  # every tele model's valves
    for k in range(12):
        kind = KINDS[k % len(KINDS)]
        mismatch = random_mismatch(rng, u_max)
        wall = None
        if kind == "wall":
            wall = {"position": 0.05 + rng.uniform(0.001, 0.006), "stiffness": rng.uniform(1e5, 2e5),
                    "damping": rng.uniform(0.0, 300.0)}
        gains = {"rho": 1.0, **({"eta": ETA[model]} if model in ETA else {})}
        sc = random_scenario(rng, model, kind, controller=gains, plant=mismatch, **({"wall": wall} if wall else {}))
        m = simulate(sc, progress=False).metrics
        assert m["nan_count"] == 0, (k, kind, mismatch)
        assert m["passivity_certificate_min"] >= 0.0, (k, kind, m["passivity_certificate_min"], sc.as_toml())
