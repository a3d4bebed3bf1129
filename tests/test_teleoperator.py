"""The passive teleoperator (derive/teleoperator.py) on the generated C, and its models [THEORY §7, §11].

The Lyapunov identity is checked against a derivative written out here from THEORY §7's
matrices (the shape mass ``M_E``, the design model) and the port efforts of THEORY §4/§5, not
from the controller's own expressions; the design flows come from derive/hpa.py's flow model
(the one stage 2 inverts), ``W_e`` from the generated ``force_error_energy``."""
import math
import textwrap
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from derive import hpa
from derive import teleoperator as tp
from derive.modelfile import ModelError, load_model
from runtime import load
from runtime import simulate as sim
from runtime.scenarios import load_scenario
from trajectory import central_difference_error, rk4

ROOT = Path(__file__).resolve().parent.parent
PNEUMATIC_MODELS = ("tele_iso", "tele_adb")
ALL_MODELS = PNEUMATIC_MODELS + ("tele_electric", "tele_plate4")


@pytest.fixture(scope="module", params=ALL_MODELS)
def tele(request):
    model = load_model(ROOT / "models" / f"{request.param}.toml")
    return model, load(request.param, "double"), tp.sides(model), tp.layout(model)


def _vec(values, names):
    return np.array([values[n] for n in names], dtype=float)


def _port_efforts(d, x, P1, P2, delta):
    """``Phi(P_i, P_id)`` from the process curves (THEORY §4.1/§5), as tests/test_hpa.py writes them."""
    y1, y2 = d.L1o + x, d.L2o - x
    v1, v2 = 1 + delta / y1, 1 - delta / y2
    if d.process == "isothermal":
        return d.R * d.To * math.log(v1), d.R * d.To * math.log(v2)
    cp = d.gamma * d.R / (d.gamma - 1)
    T1 = d.To * (P1 / d.Po) ** ((d.gamma - 1) / d.gamma)
    T2 = d.To * (P2 / d.Po) ** ((d.gamma - 1) / d.gamma)
    return cp * T1 * (1 - v1 ** (1 - d.gamma)), cp * T2 * (1 - v2 ** (1 - d.gamma))


def _flows(d):
    P1, P2, u = ca.SX.sym("P1"), ca.SX.sym("P2"), ca.SX.sym("u")
    return ca.Function("flows", [P1, P2, u], list(hpa._design_flows(d, P1, P2, u)))


def _random_point(rng, ss, lay, gains):
    """Measurements and a state at which the filters are at rest (``f = Fh``, ``f' = 0``,
    ``xdot_f = xdot``), so the controller's velocities and force are the design model's."""
    meas, state = {}, {}
    x0 = rng.uniform(0.03, 0.07)
    v0 = rng.uniform(-0.2, 0.2)
    for s in ss:
        x = x0 + rng.uniform(-2e-3, 2e-3)
        v = v0 + rng.uniform(-0.02, 0.02)
        meas.update({f"x_{s.name}": x, f"xdot_{s.name}": v})
        if s.kind == "pneumatic":
            d = s.design  # pressures for a force of +-40 N, near what stage 1 asks (else the valve saturates)
            P2 = rng.uniform(1.5e5, 5e5)
            P1 = (rng.uniform(-40.0, 40.0) + P2 * d.A2 + d.Po * d.Ap) / d.A1
            meas.update({f"P1_{s.name}": P1, f"P2_{s.name}": P2})
            state.update({f"W_prev_{s.name}": 0.0, f"u_valve_{s.name}": 0.0})
        state.update({f"E_f_{s.name}": 1e6, f"Fa_prev_{s.name}": 0.0, f"x_prev_{s.name}": x,
                      f"virtual_pending_{s.name}": 0.0, f"xdot_f_{s.name}": v})
    meas["Fh"] = rng.uniform(-20, 20)
    state.update({"xv": x0 + rng.uniform(-2e-3, 2e-3), "xv_dot": v0 + rng.uniform(-0.05, 0.05), "f": meas["Fh"],
                  "f_dot": 0.0})
    return _vec(state, lay["state"]), _vec(meas, lay["meas"]), meas


def test_lyapunov_identity_on_the_generated_c(tele):
    """§7: without saturation and ``Fe``, ``V' = -E'^T K_D E' - lambda (rho W_e,m + sum_j W_e,j)`` on
    the design model, with ``V = 1/2 E'^T M_E E' + 1/2 E^T K_P E + rho W_e,m + sum_j W_e,j``.

    ``E''`` is the design model's (``xm'' = (Fam + f)/Mm``, ``xs_j'' = Fas_j/Ms_j``,
    ``xv'' = (rho eta f - rho Fam - sum Fas)/Mv``), ``Fad'`` stage 1 differentiated by hand,
    ``W_e'`` the force-error energy's rate with the design flows at the controller's ``u``; the
    test also checks the controller's ``Fad'`` and ``W_e`` against these."""
    model, compiled, ss, lay = tele
    gains = dict(tp.default_gains(model), rho=2.0)  # rho != 1: the master's terms are weighted
    gains.update({k: 1e7 for k in gains if k.startswith("E_max_")})
    slaves = [s for s in ss if s.role == "slave"]
    flows = {s.name: _flows(s.design) for s in ss if s.kind == "pneumatic"}
    fee = compiled["force_error_energy"]
    rho, eta, Mv = gains["rho"], gains["eta"], gains["Mv"]
    KP = np.array([gains[f"KP_{s.name}"] for s in slaves] + [gains["KP0"]])
    KD = np.array([gains[f"KD_{s.name}"] for s in slaves] + [gains["KD0"]])
    m = np.array([s.mass for s in slaves] + [Mv])
    Mm = ss[0].mass
    ML = rho * Mm + m.sum()
    ME = np.diag(m) - np.outer(m, m) / ML  # THEORY §7, M_E^-1 = 1 1^T/(rho Mm) + diag(1/m)
    assert np.allclose(ME @ (np.ones((len(m), len(m))) / (rho * Mm) + np.diag(1 / m)), np.eye(len(m)))
    rng = np.random.default_rng(3)
    checked, worst = 0, 0.0
    for _ in range(400):
        state, meas_v, meas = _random_point(rng, ss, lay, gains)
        out = compiled.controller_step(state=state, meas=meas_v, params=_vec(gains, lay["params"]))
        diag = dict(zip(lay["diag"], out["diag"]))
        if int(diag["status"]) != 0:
            continue
        u = dict(zip(lay["u"], np.atleast_1d(out["u"])))
        f = meas["Fh"]
        Fa = [diag[f"Fa_{s.name}"] for s in ss]
        xm_dd = (Fa[0] + f) / Mm
        xs_dd = [Fa[1 + j] / s.mass for j, s in enumerate(slaves)]
        xv_dd = (rho * eta * f - rho * Fa[0] - sum(Fa[1:])) / Mv
        vel = [meas[f"xdot_{s.name}"] for s in ss]
        xv, xv_dot = state[lay["state"].index("xv")], state[lay["state"].index("xv_dot")]
        E = np.array([meas[f"x_{ss[0].name}"] - meas[f"x_{s.name}"] for s in slaves] + [meas[f"x_{ss[0].name}"] - xv])
        E_d = np.array([vel[0] - v for v in vel[1:]] + [vel[0] - xv_dot])
        E_dd = np.array([xm_dd - a for a in xs_dd] + [xm_dd - xv_dd])
        tau_dot = KP * E_d + KD * E_dd
        Fad_dot = [-tau_dot.sum() / rho] + list(tau_dot[:-1])  # f' = 0 (the filter at rest)
        V_dot = E_d @ ME @ E_dd + E @ (KP * E_d)
        want = -E_d @ (KD * E_d)
        scale = abs(E_d @ ME @ E_dd) + abs(want)
        for i, s in enumerate(ss):
            if s.kind == "electric":  # its force is its command: no force error, no W_e
                assert diag[f"Fad_dot_{s.name}"] == pytest.approx(Fad_dot[i], rel=1e-9, abs=1e-6)
                assert diag[f"Fa_{s.name}"] == pytest.approx(diag[f"Fad_{s.name}"], rel=1e-12)
                continue
            d = s.design
            x, P1, P2 = meas[f"x_{s.name}"], meas[f"P1_{s.name}"], meas[f"P2_{s.name}"]
            Fad, delta = diag[f"Fad_{s.name}"], diag[f"delta_{s.name}"]
            assert diag[f"Fad_dot_{s.name}"] == pytest.approx(Fad_dot[i], rel=1e-9, abs=1e-6)
            We = fee(x=x, P1=P1, P2=P2, Fad=Fad)["We"]
            assert diag[f"W_e_{s.name}"] == pytest.approx(We, rel=1e-8, abs=1e-12)
            mdot1, mdot2 = (float(v) for v in flows[s.name](P1, P2, u[f"u_{s.name}"]))
            Phi1, Phi2 = _port_efforts(d, x, P1, P2, delta)
            We_dot = mdot1 * Phi1 + mdot2 * Phi2 - (Fa[i] - Fad) * vel[i] - Fad_dot[i] * delta
            w = rho if s.role == "master" else 1.0
            V_dot += w * We_dot
            want -= w * gains["lam"] * We
            scale += w * (abs(mdot1 * Phi1) + abs(mdot2 * Phi2) + gains["lam"] * We)
        worst = max(worst, abs(V_dot - want) / scale)
        checked += 1
    assert checked >= 100, checked
    assert worst < 1e-8, worst


def test_fad_dot_of_the_generated_c_is_the_finite_difference_along_the_design_model(tele):
    """Issue 10 item 4: the generated ``controller_step``'s ``Fad'`` (diag ``Fad_dot_<side>``) equals
    the 4th-order central difference of its ``Fad`` along a trajectory of the design model
    (``xm'' = (Fam + f)/Mm``, ``xs_j'' = Fas_j/Ms_j``, ``xv'' = (rho eta f - rho Fam - sum Fas)/Mv``,
    RK4 here), with smooth actuator forces set through the chamber pressures and a constant
    person's force; an electric master's force is its own command ``Fad`` (a closed loop). The
    filters are held at the trajectory (``xdot_f = xdot``, ``f = Fh``, ``f' = 0``) as in
    :func:`_random_point`; ``rho = 2`` so the master's terms are weighted."""
    model, compiled, ss, lay = tele
    gains = dict(tp.default_gains(model), rho=2.0)
    gains.update({k: 1e7 for k in gains if k.startswith("E_max_")})
    params = _vec(gains, lay["params"])
    slaves = [s for s in ss if s.role == "slave"]
    rho, eta, Mv, Mm = gains["rho"], gains["eta"], gains["Mv"], ss[0].mass
    n = len(ss)
    rng = np.random.default_rng(7 + n)
    amp, omega, phase = rng.uniform(5, 30, n), rng.uniform(5, 30, n), rng.uniform(0, 6, n)
    bias = rng.uniform(-20, 20, n)
    Fh = float(rng.uniform(-15, 15))

    def forces(t):  # smooth pneumatic forces, one per side (an electric master's is its command)
        return bias + amp * np.sin(omega * t + phase)

    def evaluate(t, y):
        q, q_dot = y[:n + 1], y[n + 1:]  # sides in order, then xv
        F = forces(t)
        meas, state = {"Fh": Fh}, {"xv": q[n], "xv_dot": q_dot[n], "f": Fh, "f_dot": 0.0}
        for i, s in enumerate(ss):
            meas.update({f"x_{s.name}": q[i], f"xdot_{s.name}": q_dot[i]})
            if s.kind == "pneumatic":
                d = s.design
                P2 = 3.0e5
                meas.update({f"P1_{s.name}": (F[i] + P2 * d.A2 + d.Po * d.Ap) / d.A1, f"P2_{s.name}": P2})
                state.update({f"W_prev_{s.name}": 0.0, f"u_valve_{s.name}": 0.0})
            state.update({f"E_f_{s.name}": 1e6, f"Fa_prev_{s.name}": 0.0, f"x_prev_{s.name}": q[i],
                          f"virtual_pending_{s.name}": 0.0, f"xdot_f_{s.name}": q_dot[i]})
        out = compiled.controller_step(state=_vec(state, lay["state"]), meas=_vec(meas, lay["meas"]), params=params)
        diag = dict(zip(lay["diag"], out["diag"]))
        assert int(diag["status"]) & (hpa.BAD_MEASUREMENT | hpa.CORRUPTED_STATE) == 0, diag["status"]
        Fad = np.array([diag[f"Fad_{s.name}"] for s in ss])
        Fad_dot = np.array([diag[f"Fad_dot_{s.name}"] for s in ss])
        if ss[0].kind == "electric":
            F[0] = Fad[0]
        return Fad, Fad_dot, F

    def rhs(t, y):
        F = evaluate(t, y)[2]
        acc = [(F[0] + Fh) / Mm] + [F[1 + j] / s.mass for j, s in enumerate(slaves)]
        acc.append((rho * eta * Fh - rho * F[0] - F[1:].sum()) / Mv)
        return np.concatenate([y[n + 1:], acc])

    h, steps, stride = 5e-5, 600, 2  # FD spacing H = stride h = 1e-4 s
    x0 = 0.05
    y = np.concatenate([x0 + rng.uniform(-2e-3, 2e-3, n + 1), rng.uniform(-0.05, 0.05, n + 1)])
    worst, scale, checked, Fad = central_difference_error(evaluate, rk4(rhs, y, h, steps), h, stride, 10)
    assert checked >= 50 and np.all(np.isfinite(Fad))
    assert scale > 50.0  # the trajectory moves stage 1
    assert worst < 1e-9 * scale, (worst, scale)  # measured 1e-13 to 2e-11 of the scale


@pytest.mark.parametrize("element", ["x", "xdot", "P1", "P2", "Fh"])
@pytest.mark.parametrize("value", [float("nan"), float("inf"), 1e9])
def test_bad_measurements_close_every_valve_and_hold_the_state(tele, element, value):
    model, compiled, ss, lay = tele
    gains = dict(tp.default_gains(model))
    gains.update({k: 1e7 for k in gains if k.startswith("E_max_")})
    for s in ss:
        name = "Fh" if element == "Fh" else f"{element}_{s.name}"
        if name not in lay["meas"]:
            continue
        state, meas_v, _ = _random_point(np.random.default_rng(1), ss, lay, gains)
        meas_v[lay["meas"].index(name)] = value
        out = compiled.controller_step(state=state, meas=meas_v, params=_vec(gains, lay["params"]))
        diag = dict(zip(lay["diag"], out["diag"]))
        assert np.all(np.atleast_1d(out["u"]) == 0.0), name
        assert int(diag["status"]) & hpa.BAD_MEASUREMENT
        assert np.all(np.isfinite(out["next_state"])) and np.all(np.isfinite(out["diag"]))
        held = [i for i, k in enumerate(lay["state"]) if not k.startswith("u_valve_")]
        assert np.array_equal(out["next_state"][held], state[held]), name


@pytest.mark.parametrize("element", ["xv", "f", "E_f", "W_prev", "u_valve"])
def test_corrupted_state_reinitialises_and_closes_every_valve(tele, element):
    model, compiled, ss, lay = tele
    gains = tp.default_gains(model)
    names = [n for n in lay["state"] if n == element or n.startswith(element + "_")]
    assert names
    for name in names:
        state, meas_v, _ = _random_point(np.random.default_rng(2), ss, lay, gains)
        for k in lay["state"]:
            if k.startswith("E_f_"):
                state[lay["state"].index(k)] = 1.0
        state[lay["state"].index(name)] = float("nan")
        out = compiled.controller_step(state=state, meas=meas_v, params=_vec(gains, lay["params"]))
        diag = dict(zip(lay["diag"], out["diag"]))
        assert np.all(np.atleast_1d(out["u"]) == 0.0)
        assert int(diag["status"]) & hpa.CORRUPTED_STATE
        nxt = dict(zip(lay["state"], out["next_state"]))
        assert all(np.isfinite(v) for v in nxt.values())
        init = dict(zip(lay["state"], compiled.controller_init(meas=meas_v, params=_vec(gains, lay["params"]))["state"]))
        for k in lay["state"]:  # the tank keeps a valid value (1 J), an invalid one is emptied
            want = (0.0 if k == name else 1.0) if k.startswith("E_f_") else init[k]
            assert nxt[k] == pytest.approx(want, abs=1e-12), k


def test_a_parameter_outside_its_range_is_clamped_and_flagged(tele):
    model, compiled, ss, lay = tele
    gains = dict(tp.default_gains(model))
    state, meas_v, _ = _random_point(np.random.default_rng(4), ss, lay, gains)
    ok = compiled.controller_step(state=state, meas=meas_v, params=_vec(gains, lay["params"]))
    assert not int(dict(zip(lay["diag"], ok["diag"]))["status"]) & hpa.PARAMETER_CLAMPED
    for key, bad in (("rho", 0.0), ("Mv", float("nan")), ("dt", -1.0)):
        out = compiled.controller_step(state=state, meas=meas_v, params=_vec(dict(gains, **{key: bad}), lay["params"]))
        diag = dict(zip(lay["diag"], out["diag"]))
        assert int(diag["status"]) & hpa.PARAMETER_CLAMPED, key
        assert np.all(np.isfinite(out["next_state"])) and np.all(np.isfinite(out["diag"])), key


def test_the_defaults_are_theory_s7_robust_rule(tele):
    """``KP_j`` puts the master-versus-slaves mode at 120 rad/s; ``Mv = rho + N``; ``KD_j = 0.002 KP_j``."""
    model, _, ss, _ = tele
    g = tp.default_gains(model)
    slaves = [s for s in ss if s.role == "slave"]
    total = sum(s.mass for s in slaves)
    omega2 = sum(g[f"KP_{s.name}"] for s in slaves) * (1 / (g["rho"] * ss[0].mass) + 1 / total)
    assert math.sqrt(omega2) == pytest.approx(120.0, rel=1e-12)
    assert g["Mv"] == pytest.approx(g["rho"] + len(slaves)) if ss[0].kind == "pneumatic" else True
    assert all(g[f"KD_{s.name}"] == pytest.approx(0.002 * g[f"KP_{s.name}"]) for s in slaves)


# -- the shipped scenarios: co-ordination, passivity -------------------------------------------

# issue 10's targets (robust gains): worst RMS master-slave co-ordination, m
TARGET = {"free": 0.25e-3, "contact": 1.5e-3}


@pytest.mark.parametrize("name", [f"{m}_{case}" for m in ALL_MODELS for case in ("free", "contact")])
def test_shipped_scenarios_coordinate_passively(name):
    r = sim.simulate(load_scenario(name))
    m = r.metrics
    assert m["nan_count"] == 0
    assert m["passivity_certificate_min"] >= 0.0
    assert m["rms_master_slave_error"] <= TARGET[name.rsplit("_", 1)[1]], m["rms_master_slave_error"]
    assert set(m["rms_master_slave_errors"]) == set(r.scenario.system["slaves"])
    assert m["rms_master_slave_error"] == max(m["rms_master_slave_errors"].values())
    assert m["tank_energy_min"] == min(m["tank_energy_mins"].values()) > 0
    if "contact" in name:
        assert m["max_wall_penetration"] > 0  # the slave did reach the wall


@pytest.mark.parametrize("name", ["tele_iso_resisting_person", "tele_iso_absorbing_environment"])
def test_energy_extracting_person_and_environment_keep_g_nonnegative(name):
    m = sim.simulate(load_scenario(name)).metrics
    assert m["nan_count"] == 0 and m["passivity_certificate_min"] >= 0.0
    assert m["rms_master_slave_error"] <= TARGET["contact"]


def test_weighted_bookkeeping_closes_with_power_scaling():
    """With ``rho = 2`` (and no sensor noise or heat loss) ``D_acc`` stays at integration level only
    because the master's storage, tank and supply are weighted by ``rho`` (THEORY §7); the same
    log booked unweighted does not close."""
    quiet = [f"plant.{k}=0.0" for k in ("pressure_noise", "force_noise", "position_quantum", "heat_transfer")]
    r = sim.simulate(load_scenario("tele_iso_contact", overrides=["controller.rho=2.0"] + quiet))
    m = r.metrics
    assert m["passivity_certificate_min"] >= 0 and m["nan_count"] == 0
    assert m["energy_accounting_error"] < 3e-3, m["energy_accounting_error"]
    log = r.log
    unweighted = (log["accounting_error"] - (2.0 - 1.0) * (log["E_mech_master"] + log["diag_W_act_master"]
                                                          + log["diag_E_f_master"] + log["state_virtual_pending_master"]
                                                          - log["W_h_master"] - log["W_env_master"]
                                                          - log["W_stop_master"] + log["D_fric_master"]))
    unweighted -= unweighted[0]
    assert np.max(np.abs(unweighted)) > 10 * m["energy_accounting_error"]


# -- the model file: what the family derives -----------------------------------------------------

def _variant(tmp_path, edit):
    text = (ROOT / "models" / "tele_iso.toml").read_text()
    path = tmp_path / "tele_iso.toml"
    path.write_text(edit(text))
    return path


@pytest.mark.parametrize("edit, words", [
    (lambda t: t.replace('kind = "pneumatic"\nactuator = "master"', 'kind = "none"'),
     ["master.kind = 'none'", "teleoperation family"]),
    (lambda t: t.replace('mass = 3.4          # kg: load, piston and rod\naxis = "horizontal"',
                         'mass = 3.4\naxis = "vertical"'), ["loads.load.axis = 'vertical'", "horizontal"]),
    (lambda t: t.replace('load = "load"', 'load = "handle"'), ["actuators.slave.mount.load = 'handle'",
                                                               "a load of its own"]),
    (lambda t: t + textwrap.dedent("""
        [couplings.bad]
        load = "load"
        actuator = "slave"
        stiffness = 1e4
        damping = 10.0
        """), ["couplings.bad.load = 'load'", "no actuator moves"]),
    (lambda t: t + textwrap.dedent("""
        [loads.plate]
        mass = 2.0
        [couplings.bad]
        load = "plate"
        actuator = "master"
        stiffness = 1e4
        damping = 10.0
        """), ["couplings.bad.actuator = 'master'", "one of the slaves 'slave'"]),
    (lambda t: t.replace('[master]\nkind = "pneumatic"\nactuator = "master"', '[master]\nkind = "pneumatic"\n'
                         'actuator = "master"\n[couplings.c]\nload = "load"\nactuator = "slave"\nstiffness = -1.0\n'
                         'damping = 0.0'), ["couplings.c.stiffness = -1.0", "(0, 1e+08] N/m"]),
])
def test_model_files_outside_the_family_are_rejected_by_key(tmp_path, edit, words):
    path = _variant(tmp_path, edit)
    with pytest.raises(ModelError) as info:
        load_model(path)
    message = str(info.value)
    assert str(path) in message
    for w in words:
        assert w in message, (w, message)


# -- the firmware: the four-slave controller on a Cortex-M4F ---------------------------------------

def test_plate4_controller_on_the_cortex_m4f(tmp_path):
    """Issue 10: ``controller_step`` of tele_plate4 (one master, four slaves) within 20,000
    instructions per call on QEMU's Cortex-M4F and the firmware (controller_init, controller_step,
    their static helpers and libm) within 32 KB of text, float32 errors within the firmware
    tolerance, no double-precision helpers, the stack within the family's 1.5 KB. Each actuator's
    root, stage 2 and bound are one static helper called per actuator (44 KB inline)."""
    from runtime import firmware as fw

    from conftest import IN_CI

    if fw.missing_tools():  # as tests/test_firmware.py: a failure in CI, a skip on a machine without it
        (pytest.fail if IN_CI else pytest.skip)(fw.INSTALL_HINT)
    rep = fw.firmware_report("tele_plate4", ["controller_init", "controller_step"], folder=tmp_path)
    step = rep["functions"]["controller_step"]
    budgets = rep["budgets"]
    assert budgets["controller_step_instructions"]["limit"] == 20000
    assert budgets["controller_step_instructions"]["ok"], step["instructions_max"]
    assert budgets["firmware_text_bytes"]["limit"] == 32 * 1024
    assert budgets["firmware_text_bytes"]["ok"], budgets["firmware_text_bytes"]
    assert budgets["stack_bytes"]["limit"] == 1536
    assert budgets["max_rel_error"]["ok"] and budgets["no_double_symbols"]["ok"] and budgets["stack_bytes"]["ok"]
    assert step["vectors"] >= 256  # replayed from the model's closed-loop scenarios
