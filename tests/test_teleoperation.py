"""Multilateral teleoperation, stage 1 and its decomposition (derive/teleoperation.py) [THEORY §7, §11.8].

The sympy proofs run for N = 1..4 slaves; the CasADi ones for N = 0..4 (and 1..8 for the cost).
The design model the numerical proofs integrate is written here from THEORY §7's matrices, not
taken from the module."""
from types import SimpleNamespace

import numpy as np
import pytest
import sympy as sp

from derive import hpa
from derive import teleoperation as tele
from trajectory import central_difference_error, rk4

SLAVES = (1, 2, 3, 4)


def _gain_symbols(N):
    KP = sp.symbols(f"K_P1:{N + 1}", positive=True)
    KD = sp.symbols(f"K_D1:{N + 1}", positive=True)
    KP0, KD0 = sp.symbols("K_P0 K_D0", positive=True)
    return KP, KD, KP0, KD0


def _shape_symbols(N):
    E = sp.Matrix([*sp.symbols(f"E_1:{N + 1}", real=True), sp.Symbol("E_0", real=True)])
    E_dot = sp.Matrix([*sp.symbols(f"Edot_1:{N + 1}", real=True), sp.Symbol("Edot_0", real=True)])
    return E, E_dot


def _is_zero(expr) -> bool:
    """Exact for rational functions: the numerator of the combined fraction expands to 0."""
    return sp.expand(sp.numer(sp.together(expr))) == 0


@pytest.mark.parametrize("N", SLAVES)
def test_actuator_forces_cancel_in_the_locked_motion(N):
    """``1^T B = 0``, and ``B a + F_h`` is §7's design model row by row (master, slaves, virtual)."""
    d = tele.decomposition(N)
    assert (d.ones.T * d.B).is_zero_matrix
    rhs = d.B * d.a + d.F_h + d.F_e
    Fam, Fas = d.a[0], d.a[1:]
    assert sp.simplify(rhs[0] - d.rho * (Fam + d.Fh)) == 0  # rho Mm xm'' = rho (Fam + Fh)
    for j in range(N):
        assert sp.simplify(rhs[1 + j] - (Fas[j] + d.Fe[j])) == 0
    assert sp.simplify(rhs[N + 1] - (d.rho * d.eta * d.f - d.rho * Fam - sum(Fas))) == 0


@pytest.mark.parametrize("N", SLAVES)
def test_shape_mass_and_locked_motion(N):
    """``T D^-1 T^T`` is §7's ``M_E^-1``; the closed-form ``M_E`` is its inverse; the locked motion
    is ``ML vL' = rho Fh + rho eta f + sum Fe_j``; the module's shape accelerations (what ``Fad'``
    uses) are ``T D^-1 (B a + F_h)`` with ``Fh = f``, ``Fe = 0``."""
    d = tele.decomposition(N)
    Dinv = d.D.inv()
    assert all(_is_zero(x) for x in d.T * Dinv * d.T.T - d.ME_inv)
    assert all(_is_zero(x) for x in d.ME * d.ME_inv - sp.eye(N + 1))
    assert _is_zero((d.ones.T * d.D * sp.ones(N + 2, 1))[0] - d.ML)
    locked = (d.ones.T * (d.B * d.a + d.F_h + d.F_e))[0]
    assert sp.simplify(locked - (d.rho * d.Fh + d.rho * d.eta * d.f + sum(d.Fe))) == 0
    model = (d.T * Dinv * (d.B * d.a + d.F_h)).subs(d.Fh, d.f)
    g = {"rho": d.rho, "eta": d.eta, "Mv": d.Mv}
    ours = tele.shape_accelerations(list(d.a), d.f, d.Mm, d.Ms, g)
    assert all(_is_zero(model[i] - ours[i]) for i in range(N + 1))


@pytest.mark.parametrize("N", SLAVES)
def test_explicit_stage1_equals_the_solve_of_the_shape_equations(N):
    """THEORY §11.8: the explicit O(N) stage 1 is the solution of the square shape equations.

    ``V = 1/2 E'^T M_E E' + 1/2 E^T K_P E`` has ``V' = E'^T (M_E E'' + K_P E)``; stage 1 asks for
    ``V' = -E'^T K_D E'`` through the shape law ``M_E E'' = -(K_P E + K_D E')``. With the design
    model ``E'' = T D^-1 (B a + F_h)`` (``Fh = f``, ``Fe = 0``) these are ``N + 1`` linear equations
    in ``a``; their solve (``A`` square, non-singular) equals §7's explicit law, and the explicit
    law gives ``V' = -E'^T K_D E'`` identically."""
    d = tele.decomposition(N)
    KP, KD, KP0, KD0 = _gain_symbols(N)
    E, E_dot = _shape_symbols(N)
    K_P, K_D = sp.diag(*KP, KP0), sp.diag(*KD, KD0)
    tau = K_P * E + K_D * E_dot
    Dinv = d.D.inv()
    # M_E (A a + T D^-1 F_h) = -tau, multiplied by M_E^-1 (no symbolic inverse needed)
    rhs = -d.ME_inv * tau - (d.T * Dinv * d.F_h).subs(d.Fh, d.f)
    assert sp.simplify(d.A.det()) != 0
    solved = d.A.LUsolve(rhs)
    g = {"rho": d.rho, "eta": d.eta, "Mv": d.Mv, "KP": KP, "KD": KD, "KP0": KP0, "KD0": KD0}
    explicit = tele.explicit_stage1(list(E), list(E_dot), d.f, d.Mm, d.Ms, g)
    for i in range(N + 1):
        assert _is_zero(solved[i] - explicit[i]), (N, i)
    # and the Lyapunov requirement itself, with the explicit law
    E_ddot = d.A * sp.Matrix(explicit) + (d.T * Dinv * d.F_h).subs(d.Fh, d.f)
    V_dot = (E_dot.T * d.ME * E_ddot)[0] + (E_dot.T * K_P * E)[0]
    assert _is_zero(V_dot + (E_dot.T * K_D * E_dot)[0])


@pytest.mark.parametrize("N", SLAVES)
def test_cross_term_identity(N):
    """``E'^T M_E A e = rho e_m (xm' - xv') + sum_j e_j (xs_j' - xv')`` for every ``q'`` and
    ``e``, and ``E'^T M_E T D^-1 F = (q' - 1 vL)^T F`` for any force vector ``F`` (§7's ``F_e``
    term of ``V'``)."""
    d = tele.decomposition(N)
    e = sp.Matrix(sp.symbols(f"e_0:{N + 1}", real=True))  # (e_m, e_1..e_N)
    E_dot = d.T * d.q_dot
    xm, xs, xv = d.q_dot[0], d.q_dot[1:N + 1], d.q_dot[N + 1]
    lhs = (E_dot.T * d.ME * d.A * e)[0]
    rhs = d.rho * e[0] * (xm - xv) + sum(e[1 + j] * (xs[j] - xv) for j in range(N))
    assert _is_zero(lhs - rhs)
    F = sp.Matrix(sp.symbols(f"F_0:{N + 2}", real=True))
    vL = d.locked_velocity()
    lhs_F = (E_dot.T * d.ME * d.T * d.D.inv() * F)[0]
    assert _is_zero(lhs_F - ((d.q_dot - d.ones * vL).T * F)[0])


def _hpa_stage1(M, rho_6, Mv_6, KE, KP, xE, xE_dot, f, f_dot, Fa, d=None):
    d = d if d is not None else SimpleNamespace(M=M, g_x=0.0)
    Fad, Fad_dot = hpa._stage1(d, xE, xE_dot, f, f_dot, Fa, {"rho": rho_6, "Mv": Mv_6, "KE": KE, "KP": KP})
    return float(Fad), float(Fad_dot)


def test_no_slaves_is_the_amplifier_stage1():
    """``N = 0`` is derive/hpa.py's stage 1 (§6.1), ``Fad`` and ``Fad'``, at random points, with
    §6's amplification ``rho_6 = eta``, ``Mv_6 = Mv/rho``, ``KP = KP0/rho``, ``KE = KD0/rho``; at
    ``rho = 1`` §7's defaults are §6.4's (``Mv = 1 kg``, ``KP = 4500``, ``KE = 30``)."""
    from conftest import ROOT
    from derive.modelfile import load_model

    design = hpa.Design(load_model(ROOT / "models" / "hpa_iso.toml").rig())
    fn = tele.stage1_function(0)
    rng = np.random.default_rng(10)
    worst = 0.0
    for k in range(300):
        M = design.M if k < 50 else rng.uniform(0.2, 20.0)
        rho = 1.0 if k % 3 == 0 else rng.uniform(0.2, 5.0)
        eta, Mv = rng.uniform(0.0, 6.0), rng.uniform(0.1, 10.0)
        KP0, KD0 = rng.uniform(100, 2e4), rng.uniform(1, 200)
        E, E_dot = rng.uniform(-5e-3, 5e-3), rng.uniform(-0.1, 0.1)
        f, f_dot, Fa = rng.uniform(-100, 100), rng.uniform(-2e3, 2e3), rng.uniform(-300, 300)
        out = fn(E=E, E_dot=E_dot, f=f, f_dot=f_dot, Fa=Fa, gains=[rho, eta, Mv, KP0, KD0], masses=M)
        ref = _hpa_stage1(M, eta, Mv / rho, KD0 / rho, KP0 / rho, E, E_dot, f, f_dot, Fa,
                          design if k < 50 else None)
        for ours, theirs in zip((float(out["Fad"]), float(out["Fad_dot"])), ref):
            worst = max(worst, abs(ours - theirs) / (1.0 + abs(theirs)))
    assert worst < 1e-12, worst
    g = tele.default_gains(design.M, [], rho=1.0, eta=hpa.DEFAULT_GAINS["rho"])
    assert (g["Mv"], g["KP0"], g["KD0"], g["lam"]) == (hpa.DEFAULT_GAINS["Mv"], hpa.DEFAULT_GAINS["KP"],
                                                       hpa.DEFAULT_GAINS["KE"], hpa.DEFAULT_GAINS["lam"])


def _spec_model(Mm, Ms, g):
    """THEORY §7's design model as matrices: ``q'' = D^-1 (B a + F_h)``, ``Fh = f``, ``Fe = 0``."""
    N = len(Ms)
    D = np.diag([g["rho"] * Mm, *Ms, g["Mv"]])
    B = np.zeros((N + 2, N + 1))
    B[0, 0], B[N + 1, 0] = g["rho"], -g["rho"]
    for j in range(1, N + 1):
        B[j, j], B[N + 1, j] = 1.0, -1.0
    T = np.zeros((N + 1, N + 2))
    T[:, 0] = 1.0
    for j in range(N):
        T[j, 1 + j] = -1.0
    T[N, N + 1] = -1.0

    def accel(a, f):
        F_h = np.zeros(N + 2)
        F_h[0], F_h[N + 1] = g["rho"] * f, g["rho"] * g["eta"] * f
        return np.linalg.solve(D, B @ a + F_h)

    return T, accel


@pytest.mark.parametrize("master", tele.MASTERS)
@pytest.mark.parametrize("N", (0, 1, 2, 3, 4))
def test_stage1_derivative_equals_a_finite_difference_along_the_design_model(N, master):
    """The CasADi ``Fad'`` equals the 4th-order central difference of the CasADi ``Fad`` along a
    trajectory of the design model (RK4, written here from §7's matrices): slave forces and the
    person's force are smooth signals of time; a pneumatic master's force too, an electric
    master's is its command ``Fam,d`` (a closed loop). The master element of ``Fa`` is NaN for the
    electric master: it must not be used."""
    rng = np.random.default_rng(100 + 10 * N + (master == "electric"))
    Mm, Ms = rng.uniform(0.5, 2.0), list(rng.uniform(1.0, 6.0, N))
    g = tele.default_gains(Mm, Ms, rho=rng.uniform(0.5, 3.0), eta=rng.uniform(0.5, 4.0), master=master)
    gains = tele.gain_vector(g)
    fn = tele.stage1_function(N, master, Mm, Ms)
    T, accel = _spec_model(Mm, Ms, g)
    amp, omega, phase = rng.uniform(5, 40, N + 2), rng.uniform(5, 40, N + 2), rng.uniform(0, 6, N + 2)
    bias = rng.uniform(-20, 20, N + 2)

    def signals(t):  # (a, f, f') with a = (Fam, Fas_1..Fas_N); the last signal is f
        s = bias + amp * np.sin(omega * t + phase)
        return s[:N + 1], s[N + 1], amp[N + 1] * omega[N + 1] * np.cos(omega[N + 1] * t + phase[N + 1])

    def evaluate(t, y):
        q, q_dot = y[:N + 2], y[N + 2:]
        a, f, f_dot = signals(t)
        a_in = a.copy()
        if master == "electric":
            a_in[0] = np.nan
        Fad, Fad_dot = (np.array(v).ravel() for v in fn.call([T @ q, T @ q_dot, f, f_dot, a_in, gains]))
        if master == "electric":
            a[0] = Fad[0]
        return Fad, Fad_dot, a, f

    def rhs(t, y):
        if master == "electric":  # the master's force is its command: a closed loop
            _, _, a, f = evaluate(t, y)
        else:
            a, f, _ = signals(t)
        return np.concatenate([y[N + 2:], accel(a, f)])

    h, steps, stride = 5e-5, 800, 2  # FD spacing H = stride h = 1e-4 s
    y = np.concatenate([rng.uniform(-3e-3, 3e-3, N + 2), rng.uniform(-0.05, 0.05, N + 2)])
    worst, scale, _, Fad = central_difference_error(evaluate, rk4(rhs, y, h, steps), h, stride, 20)
    assert np.all(np.isfinite(Fad))
    assert scale > 100.0  # the trajectory moves stage 1
    assert worst < 1e-7 * scale, (worst, scale)


@pytest.mark.parametrize("N", (0, 1, 3))
def test_electric_master_takes_its_command_as_its_force(N):
    """Electric master: ``Fad`` as the pneumatic master's, ``Fad'`` as the pneumatic master's whose
    measured force equals the command."""
    rng = np.random.default_rng(7 + N)
    Mm, Ms = 1.3, list(rng.uniform(1.0, 5.0, N))
    gains = tele.gain_vector(tele.default_gains(Mm, Ms, rho=2.0, eta=1.5, master="electric"))
    point = {"E": rng.uniform(-3e-3, 3e-3, N + 1), "E_dot": rng.uniform(-0.1, 0.1, N + 1), "f": 12.0,
             "f_dot": -300.0, "gains": gains}
    Fa = rng.uniform(-100, 100, N + 1)
    electric = tele.stage1_function(N, "electric", Mm, Ms)(Fa=Fa, **point)
    Fa[0] = float(electric["Fad"][0])
    pneumatic = tele.stage1_function(N, "pneumatic", Mm, Ms)(Fa=Fa, **point)
    np.testing.assert_allclose(np.array(electric["Fad"]), np.array(pneumatic["Fad"]), rtol=1e-14, atol=0)
    np.testing.assert_allclose(np.array(electric["Fad_dot"]), np.array(pneumatic["Fad_dot"]), rtol=1e-13, atol=1e-9)


def test_stage1_operation_count_grows_linearly():
    """The CasADi stage 1 with its derivative (masses of §7's rig baked in, as a model's controller
    has them) costs a linear function of N: the line through N = 1..4 predicts N = 8 within 10 %."""
    Ns = list(range(1, 9))
    for master in tele.MASTERS:
        for baked in (True, False):
            counts = [tele.operation_count(N, master, baked) for N in Ns]
            slope, intercept = np.polyfit(Ns[:4], counts[:4], 1)
            predicted = slope * 8 + intercept
            error = abs(counts[-1] - predicted) / counts[-1]
            print(f"stage 1 + Fad', {master} master, masses {'baked' if baked else 'inputs'}: "
                  + ", ".join(f"N={n}: {c}" for n, c in zip(Ns, counts))
                  + f"; line {intercept:.1f} + {slope:.2f} N, N = 8 off by {100 * error:.2f} %")
            assert error <= 0.10, (master, baked, counts)
            assert counts[-1] > counts[0]


@pytest.mark.parametrize("N", SLAVES)
def test_defaults_put_the_master_slaves_mode_at_omega_ms(N):
    """§7's defaults: ``omega_ms^2 = sum KP_j (1/(rho Mm) + 1/sum Ms)`` holds, and it is an exact
    eigenvalue of the shape stiffness ``M_E^-1 diag(KP_1..KP_N, 0)`` (the slaves moving together
    against the master); ``KD_j = 0.002 KP_j``, ``Mv = cv (rho + N)`` (electric ``max(1, cv N)``)."""
    rng = np.random.default_rng(N)
    for mode, (omega, cv) in tele.MODES.items():
        Mm, Ms, rho = rng.uniform(0.5, 2.0), list(rng.uniform(1.0, 6.0, N)), rng.uniform(0.5, 4.0)
        g = tele.default_gains(Mm, Ms, rho=rho, eta=2.0, mode=mode)
        assert sum(g["KP"]) * (1 / (rho * Mm) + 1 / sum(Ms)) == pytest.approx(omega ** 2, rel=1e-13)
        assert g["KD"] == pytest.approx([0.002 * k for k in g["KP"]], rel=1e-15)
        assert (g["KP0"], g["KD0"], g["lam"]) == (4500.0, 30.0, 800.0)
        assert g["Mv"] == pytest.approx(cv * (rho + N))
        assert tele.default_gains(Mm, Ms, rho, 2.0, mode, "electric")["Mv"] == pytest.approx(max(1.0, cv * N))
        ME_inv = np.ones((N + 1, N + 1)) / (rho * Mm) + np.diag([*(1 / m for m in Ms), 1 / g["Mv"]])
        eig = np.linalg.eigvals(ME_inv @ np.diag([*g["KP"], 0.0]))
        assert np.min(np.abs(eig - omega ** 2)) < 1e-9 * omega ** 2, eig


def test_the_virtual_spring_raises_the_master_slaves_mode():
    """A note on §7's rule (docs/theory.md): ``omega_ms`` is the master-versus-slaves mode without
    the virtual spring. With ``KP0 = 4500 N/m`` on the virtual mass the highest shape mode of
    ``M_E^-1 K_P`` is 136-138 rad/s (robust) and 191-193 rad/s (performance) on §7's rig (1 kg
    master, 3.4 kg slaves, ``rho = 1``) for N = 1..8; the slaves' relative modes sit at
    ``omega_ms sqrt(mu/sum Ms)`` with damping ratio ``0.001 s x`` that frequency."""
    for mode, (omega, _), band in (("robust", tele.MODES["robust"], (136.0, 138.0)),
                                  ("performance", tele.MODES["performance"], (191.0, 193.0))):
        for N in range(1, 9):
            Mm, Ms = 1.0, [3.4] * N
            g = tele.default_gains(Mm, Ms, rho=1.0, eta=2.0, mode=mode)
            ME_inv = np.ones((N + 1, N + 1)) / Mm + np.diag([*(1 / m for m in Ms), 1 / g["Mv"]])
            modes = np.sort(np.sqrt(np.abs(np.linalg.eigvals(ME_inv @ np.diag([*g["KP"], g["KP0"]])))))
            print(f"{mode} N={N}: shape modes {np.round(modes, 1)} rad/s")
            assert band[0] < modes[-1] < band[1]
            mu = 1 / (1 / Mm + 1 / sum(Ms))
            relative = omega * np.sqrt(mu / sum(Ms))
            assert np.sqrt(g["KP"][0] / Ms[0]) == pytest.approx(relative, rel=1e-12)
            if N >= 2:
                assert np.min(np.abs(modes - relative)) < 1e-6 * relative


def test_stage1_rejects_a_wrong_number_of_masses_and_unknown_masters():
    with pytest.raises(ValueError):
        tele.stage1_function(2, "pneumatic", 1.0, [3.4])
    with pytest.raises(ValueError):
        tele.stage1_function(1, "hydraulic")
    with pytest.raises(ValueError):
        tele.default_gains(1.0, [3.4], 1.0, 1.0, mode="fast")
