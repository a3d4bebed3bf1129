"""The crawler leg's controller family (derive/leg.py) [THEORY §8; R], proved on its design model and in
closed loop with the generated C against the truth plant (derive/crawler_plant.py, tests/leg_loop.py).

- stage 1 gives the chained closed loop of the module docstring on the design model;
- ``tau_a,d'`` equals a finite difference of ``tau_a,d`` along a design-model trajectory;
- closed loop through the runtime (the shipped scenarios/leg_*.toml, runtime/simulate.py), THEORY §8's
  conditions (sensor noise, encoder quantisation, friction 4 N, 3 ms valve lag): each scenario's figure
  of issue 14, the energy books closing and ``g >= 0``; free motion over valve lags of 2 and 5 ms; and
  the randomised suite, 24 runs per model, ``g >= 0`` with no NaN.
"""
from __future__ import annotations

import functools
import math
import tomllib
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from conftest import ROOT
from derive import crawler_plant, leg, modelfile
from derive.generate import MODELS_DIR
from runtime.scenarios import load_scenario, scenario_from_dict
from runtime.simulate import simulate

MODELS = ("leg_iso", "leg_adb")


@functools.lru_cache(maxsize=None)
def _model(name="leg_iso"):
    return modelfile.load_model(MODELS_DIR / f"{name}.toml", note=None)


def _gains(model, **over):
    g = leg.default_gains(model)
    g.update(over)
    return g


def test_stage1_gives_the_chained_closed_loop():
    """On the design model (measured cylinder torques = the desired, the master's command applied, no
    operator) ``q_m'' = aL - (rho_m M_m)^-1 tau_1``, ``q'' = aL + M^-1 (tau_1 - tau_0 + tau_ff)``,
    ``q_v'' = aL + Mv^-1 tau_0``: the locked system moves with ``aL`` and the couplings pull; the friction
    feedforward ``tau_ff`` acts on the leg only (its friction is not in the design model)."""
    model = _model()
    fn = leg.stage1_function(model)
    lin = leg._linkage(model)
    rng = np.random.default_rng(3)
    g = _gains(model, rho=2.0, rho_m=1.5)
    G = np.array([g[k] for k in leg.STAGE1_GAINS])
    for _ in range(20):
        q, qd = rng.uniform(-0.4, 0.4, 3), rng.uniform(-1, 1, 3)
        qm, qmd = q + rng.uniform(-0.05, 0.05, 3), rng.uniform(-1, 1, 3)
        qv, qvd = q + rng.uniform(-0.05, 0.05, 3), rng.uniform(-1, 1, 3)
        f = rng.uniform(-3, 3, 3)
        r = rng.uniform(0.04, 0.07, 3)
        z = np.concatenate([q, qd, qm, qmd, qv, qvd, f])
        tau_a, _, tau_m, tau_1, tau_0, qmdd, g_v, tau_ff = (np.array(v).ravel() for v in fn(z, np.zeros(3), np.zeros(3), r, G))
        M = np.array(lin["leg_mass_matrix"](q, 0.0))
        h = np.array(lin["leg_coriolis"](q, qd, 0.0)) @ qd + np.array(lin["leg_gravity"](q, 0.0)).ravel()
        Mm = np.array(ca.evalf(crawler_plant.master_inertia(ca.DM(qm + leg.MASTER_HOME), ca.DM(qmd),
                                                            float(model["master"]["mass"]))[0]))
        Mv = np.array([g[f"Mv{j}"] for j in (1, 2, 3)])
        qdd = np.linalg.solve(M, tau_a + f - h)
        qmdd_model = np.linalg.solve(Mm, tau_m)
        qvdd = (g["rho"] * f + g_v - g["rho_m"] * tau_m - (tau_a - tau_ff)) / Mv  # the virtual does not feel tau_ff
        ML = g["rho_m"] * Mm + M + np.diag(Mv)
        aL = np.linalg.solve(ML, (1 + g["rho"]) * f - h + g_v)
        np.testing.assert_allclose(qmdd, qmdd_model, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(qmdd_model, aL - np.linalg.solve(g["rho_m"] * Mm, tau_1), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(qdd, aL + np.linalg.solve(M, tau_1 - tau_0 + tau_ff), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(qvdd, aL + tau_0 / Mv, rtol=1e-9, atol=1e-8)


def test_stage1_derivative_equals_a_finite_difference_along_the_design_model():
    """``tau_a,d'`` (CasADi ``jtimes``) against the 4th-order central difference of ``tau_a,d`` along an
    RK4 trajectory of the design model with the cylinder torques held and ``f`` ramping."""
    model = _model()
    fn = leg.stage1_function(model)
    g = _gains(model, rho=1.0)
    G = np.array([g[k] for k in leg.STAGE1_GAINS])
    lin = leg._linkage(model)
    Mp = float(model["master"]["mass"])
    Mv = np.array([g[f"Mv{j}"] for j in (1, 2, 3)])
    Fa, r, fd = np.array([30.0, 120.0, 20.0]), np.array([0.06, 0.065, 0.05]), np.array([0.5, -1.0, 2.0])

    def rate(z):
        q, qd, qm, qmd, qv, qvd, f = (z[3 * i:3 * i + 3] for i in range(7))
        _, _, tau_m, _, _, _, g_v, tau_ff = (np.array(v).ravel() for v in fn(z, fd, Fa, r, G))
        M = np.array(lin["leg_mass_matrix"](q, 0.0))
        h = np.array(lin["leg_coriolis"](q, qd, 0.0)) @ qd + np.array(lin["leg_gravity"](q, 0.0)).ravel()
        Mm = np.array(ca.evalf(crawler_plant.master_inertia(ca.DM(qm + leg.MASTER_HOME), ca.DM(qmd), Mp)[0]))
        return np.concatenate([qd, np.linalg.solve(M, r * Fa + f - h), qmd, np.linalg.solve(Mm, tau_m), qvd,
                               (g["rho"] * f + g_v - g["rho_m"] * tau_m - (r * Fa - tau_ff)) / Mv, fd])

    z = np.concatenate([[0.1, -0.2, 0.3], [0.5, -0.3, 0.2], [0.11, -0.18, 0.32], [0.4, -0.2, 0.1],
                        [0.09, -0.21, 0.29], [0.45, -0.25, 0.15], [0.5, 1.0, -0.5]])
    h = 1e-4
    traj = [z]
    for _ in range(4):
        k1 = rate(z)
        k2 = rate(z + h / 2 * k1)
        k3 = rate(z + h / 2 * k2)
        k4 = rate(z + h * k3)
        z = z + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        traj.append(z)
    tau = [np.array(fn(zz, fd, Fa, r, G)[0]).ravel() for zz in traj]
    fd4 = (tau[0] - 8 * tau[1] + 8 * tau[3] - tau[4]) / (12 * h)
    exact = np.array(fn(traj[2], fd, Fa, r, G)[1]).ravel()
    scale = np.max(np.abs(exact)) + 1.0
    assert np.max(np.abs(fd4 - exact)) <= 1e-5 * scale, (fd4, exact)


def _run(name_or_raw, overrides=()):
    if isinstance(name_or_raw, dict):
        sc = scenario_from_dict(name_or_raw, "<leg suite>", overrides=overrides)
    else:
        sc = load_scenario(name_or_raw)
        if overrides:
            sc = scenario_from_dict(tomllib.loads(Path(sc.path).read_text()), sc.path, overrides=overrides)
    return simulate(sc, progress=False)


# issue 14's figures per shipped scenario (both design models); lags 2-5 ms below
SHIPPED = {
    "free": {"rms_joint_errors": (1.0e-3, 1.0e-3, 4.0e-3)},
    "free_push": {"rms_joint_errors": (1.0e-3, 1.0e-3, 4.0e-3)},
    "free_resisting": {},
    "contact": {"coordination_per_contact_force": (None, 0.6e-3, 3.0e-3)},
    "contact_absorbing": {"coordination_per_contact_force": (None, 1.0e-3, 3.0e-3)},  # soft ground: not "hard"
    "lift": {},
    "step": {},
}


@pytest.mark.parametrize("case", SHIPPED)
@pytest.mark.parametrize("name", MODELS)
def test_shipped_scenarios_meet_their_figures(name, case):
    """Every shipped leg scenario: ``g >= 0``, no NaN, the books close, and its figure (issue 14):
    free motion <= 1 / 1 / 4 mrad; contact <= 0.6 mrad/N on joint 2, <= 3 mrad/N on joint 3; a lift of
    5 kg at 1 + rho within 3 % while lifting and holding; a stepping cycle with 5 N of drag >= 85 %."""
    m = _run(f"{name}_{case}").metrics
    assert m["nan_count"] == 0
    assert m["passivity_certificate_min"] >= 0.0
    assert m["energy_accounting_error"] <= 0.05
    for key, limits in SHIPPED[case].items():
        values = list(m[key].values())
        for j, (v, lim) in enumerate(zip(values, limits)):
            if lim is not None:
                assert v <= lim, (key, j + 1, v, lim)
    if case == "lift":
        target = 1 + m["rho"]
        assert abs(m["amplification_ratio"] - target) <= 0.03 * target, m["amplification_ratio"]
        assert abs(m["amplification_ratio_holding"] - target) <= 0.03 * target, m["amplification_ratio_holding"]
    if case == "step":
        assert m["stance_travel_ratio"] >= 0.85, m["stance_travel_ratio"]
        assert m["contact_steps"] >= 1000


CORNERS = [(f, lag) for f in (2.0, 6.0) for lag in (0.002, 0.005)]  # issue 14: friction 2-6 N, lag 2-5 ms


@pytest.mark.parametrize("friction, lag", CORNERS)
@pytest.mark.parametrize("name", MODELS)
def test_free_motion_meets_its_figure_at_the_corners(name, friction, lag):
    """Free motion at the corners of issue 14's conditions (the controller assumes a 3 ms lag):
    within 1 / 1 / 4 mrad, and passive."""
    m = _run(f"{name}_free", (f"plant.valve_lag={lag}", f"plant.friction_coulomb={friction}")).metrics
    e = list(m["rms_joint_errors"].values())
    assert e[0] <= 1.0e-3 and e[1] <= 1.0e-3 and e[2] <= 4.0e-3, e
    assert m["passivity_certificate_min"] >= 0.0 and m["nan_count"] == 0


@pytest.mark.parametrize("friction, lag", CORNERS)
@pytest.mark.parametrize("case", ("contact", "lift", "step"))
def test_contact_lift_and_step_meet_their_figures_at_the_corners(case, friction, lag):
    """Hard contact (<= 0.6 / 3 mrad/N on joints 2 / 3), the 5 kg lift (1 + rho within 3 %, lifting and
    holding) and the stepping cycle (stance travel >= 85 %) at the corners, on leg_adb (leg_iso is within
    0.01 of it on every figure; docs/theory.md)."""
    m = _run(f"leg_adb_{case}", (f"plant.valve_lag={lag}", f"plant.friction_coulomb={friction}")).metrics
    assert m["passivity_certificate_min"] >= 0.0 and m["nan_count"] == 0
    if case == "contact":
        per_n = list(m["coordination_per_contact_force"].values())
        assert per_n[1] <= 0.6e-3 and per_n[2] <= 3.0e-3, per_n
    if case == "lift":
        target = 1 + m["rho"]
        for key in ("amplification_ratio", "amplification_ratio_holding"):
            assert abs(m[key] - target) <= 0.03 * target, (key, m[key])
    if case == "step":
        assert m["stance_travel_ratio"] >= 0.85, m["stance_travel_ratio"]


def random_leg_scenario(rng, model: str) -> dict:
    """THEORY §8's randomised suite, one draw: an operator's intents on one to three master joints, or a
    person on site (rho 0-3, the master following), ground contact or none, payload 0-5 kg, valve lag
    2-5 ms, friction 2-6 N, sensor noise."""
    u = rng.uniform
    kind = rng.choice(["operator", "operator_contact", "on_site", "resisting"])
    raw = {"model": model, "description": f"random leg scenario ({kind})",
           "run": {"duration": 4.0, "control_rate": 1000.0, "plant_substeps": 20, "seed": int(rng.integers(1 << 30))},
           "plant": {"friction_coulomb": u(2, 6), "valve_lag": u(0.002, 0.005), "pressure_noise": u(100, 500),
                     "torque_noise": u(0.05, 0.4), "angle_quantum": float(rng.choice([0.0, 1.5708e-4, 3.1416e-4])),
                     "payload": u(0, 5)},
           "controller": {}}

    def sine(amp, freq, phase=0.0):
        return {"kind": "sine", "amplitude": amp, "frequency": freq, "offset": 0.0, "phase": phase}

    freq = u(0.2, 0.8)
    if kind in ("operator", "operator_contact", "resisting"):
        raw["human"] = {"port": "master2", "stiffness": u(6, 20), "damping": u(0.3, 1.2), "intent": sine(u(0.03, 0.15),
                                                                                                           freq, 90.0)}
        raw["humans"] = {p: {"stiffness": u(6, 20), "damping": u(0.3, 1.2), "intent": sine(u(0.0, 0.12), freq,
                                                                                            u(-180, 180))}
                         for p in ("master1", "master3") if rng.random() < 0.6}
        raw["controller"]["rho_m"] = float(rng.choice([1.0, 2.0, 3.0]))
        if kind == "operator_contact":
            raw["plant"].update(ground_height=u(-0.1, -0.075), ground_stiffness=u(2e4, 2e5),
                                ground_damping=u(0, 600), ground_friction=u(0, 1.0), drag=u(0, 5))
        if kind == "resisting":
            raw["humans"]["joint2"] = {"stiffness": 0.0, "damping": u(1, 5), "intent": sine(0.0, 0.0)}
    else:
        raw["human"] = {"port": "joint2", "stiffness": u(20, 60), "damping": u(0.3, 1.5),
                        "intent": sine(u(0.03, 0.15), u(0.1, 0.5), -90.0)}
        raw["controller"].update(rho=float(rng.choice([0.0, 1.0, 2.0, 3.0])), master_locked=0.0,
                                 **LIFT_DAMPING)
    return raw


LIFT_DAMPING = {k: v for k, v in tomllib.loads((ROOT / "scenarios" / "leg_iso_lift.toml").read_text())["controller"].items()
                if k.startswith("KD")}  # on-site amplification's damping, as the shipped lift
SUITE_RUNS = 24  # per model (issue 14: >= 24); each is 4 s of simulated time, about 0.5 s here


@pytest.mark.parametrize("name", MODELS)
def test_the_randomised_suite_keeps_the_certificate(name):
    """THEORY §8 / issue 14 item 5: every run of the randomised suite has ``g >= 0`` and no NaN."""
    rng = np.random.default_rng(1400 if name == "leg_iso" else 1401)
    worst = math.inf
    for k in range(SUITE_RUNS):
        raw = random_leg_scenario(rng, name)
        m = _run(raw).metrics
        assert m["nan_count"] == 0, (k, raw)
        assert m["passivity_certificate_min"] >= 0.0, (k, raw, m["passivity_certificate_min"])
        worst = min(worst, m["passivity_certificate_min"])
    assert worst >= 0.0


@pytest.mark.parametrize("name", MODELS)
def test_leg_controller_on_the_cortex_m4f(name, tmp_path):
    """Issue 14: ``controller_step`` within 30,000 instructions per call on QEMU's Cortex-M4F (18 % of a
    1 kHz period at 168 MHz) and the firmware (controller_init, controller_step, their static helpers
    and libm) within 48 KB of text, float32 errors within the firmware tolerance on inputs replayed from
    the shipped scenarios, no double-precision helpers, the stack within the family's 2 KB."""
    from conftest import IN_CI
    from runtime import firmware as fw

    if fw.missing_tools():  # as tests/test_firmware.py: a failure in CI, a skip on a machine without it
        (pytest.fail if IN_CI else pytest.skip)(fw.INSTALL_HINT)
    rep = fw.firmware_report(name, ["controller_init", "controller_step"], folder=tmp_path)
    step = rep["functions"]["controller_step"]
    budgets = rep["budgets"]
    assert budgets["controller_step_instructions"]["limit"] == 30000
    assert budgets["controller_step_instructions"]["ok"], step["instructions_max"]
    assert budgets["firmware_text_bytes"]["limit"] == 48 * 1024
    assert budgets["firmware_text_bytes"]["ok"], budgets["firmware_text_bytes"]
    assert budgets["stack_bytes"]["limit"] == 2048 and budgets["stack_bytes"]["ok"], budgets["stack_bytes"]
    assert budgets["max_rel_error"]["ok"], budgets["max_rel_error"]
    assert budgets["no_double_symbols"]["ok"]
    assert step["vectors"] >= 256
