"""Multilateral teleoperation, one master and N slaves: decomposition, stage 1, defaults [THEORY §7; laws R].

A person handles a master (pneumatic, or electric: a force command) and ``N >= 0`` pneumatic slaves
move loads [S-struct ch. 6, Figs. 6.1-6.4]. Power scaling ``rho`` weights the master, ``eta``
amplifies the person's (filtered) force ``f`` at the virtual port. Everything here is a
reconstruction [R]; the tests named with each item prove it (tests/test_teleoperation.py).

**Design model and its decomposition** (§7, :func:`decomposition`, sympy for a given N)::

    q = (xm, xs_1..xs_N, xv),   D = diag(rho Mm, Ms_1..Ms_N, Mv),   a = (Fam, Fas_1..Fas_N)
    D q'' = B a + F_h + F_e,    B a = (rho Fam, Fas_1..Fas_N, -rho Fam - sum_j Fas_j)
    F_h = (rho Fh, 0..0, rho eta f),   F_e = (0, Fe_1..Fe_N, 0)           (gates beta = 1)
    locked:  ML = rho Mm + sum_j Ms_j + Mv,   ML vL' = rho Fh + rho eta f + sum_j Fe_j,   vL = 1^T D q'/ML
    shape:   E = T q = (E_1..E_N, E_0),  E_j = xm - xs_j,  E_0 = xm - xv
             M_E^-1 = T D^-1 T^T = 1 1^T/(rho Mm) + diag(1/Ms_j, 1/Mv)
             M_E    = diag(m) - m m^T/ML,   m = (Ms_1..Ms_N, Mv)               (Sherman-Morrison)
             E'' = A a + T D^-1 (F_h + F_e),   A = T D^-1 B

- ``1^T B = 0`` (the actuators' forces cancel in the locked motion):
  tests/test_teleoperation.py::test_actuator_forces_cancel_in_the_locked_motion.
- ``T D^-1 T^T`` is §7's ``M_E^-1``, the closed-form ``M_E`` is its inverse, the locked equation
  follows: ::test_shape_mass_and_locked_motion.
- Cross-term identity ``E'^T M_E A e = rho e_m (xm' - xv') + sum_j e_j (xs_j' - xv')`` for every
  ``q'`` and force error ``e = a - a_d`` (``A`` is not defined in §7; it is ``T D^-1 B``, the map
  from actuator forces to shape accelerations), and for any force vector ``F``,
  ``E'^T M_E T D^-1 F = (q' - 1 vL)^T F`` (the ``F_e`` term of §7's ``V'``):
  ::test_cross_term_identity. It is why stage 2 runs §6.2's divided form per pneumatic actuator
  with the shared ``xv'``.

**Stage 1** (:func:`explicit_stage1`, written once for sympy and CasADi; :func:`stage1` and
:func:`stage1_function` in CasADi for a given N). With ``V = 1/2 E'^T M_E E' + 1/2 E^T K_P E + ...``,
``K_P = diag(KP_1..KP_N, KP0)``, ``K_D = diag(KD_1..KD_N, KD0)``, the requirement
``V' = -E'^T K_D E' (+ force-error terms)`` for every ``E'`` is the shape law
``M_E E'' = -(K_P E + K_D E')`` at ``a = a_d``: ``N + 1`` linear equations for the ``N + 1``
forces. Their solution is explicit and O(N) (§7)::

    aL = rho (1 + eta) f / ML,   tau_j = KP_j E_j + KD_j E_j',   tau_0 = KP0 E_0 + KD0 E_0'
    Fas_j,d = Ms_j aL + tau_j,   Fam,d = Mm aL - f - (sum_j tau_j + tau_0)/rho

(the person's force on the master is taken as ``f``, as §6.1 does). Closed loop: ``xs_j'' = aL + tau_j/Ms_j``,
``xm'' = aL - (sum tau + tau_0)/(rho Mm)``, ``xv'' = aL + tau_0/Mv``.

- equals the square solve of the shape equations (sympy, N = 1..4):
  ::test_explicit_stage1_equals_the_solve_of_the_shape_equations;
- ``N = 0`` is the amplifier's stage 1 (derive/hpa.py ``_stage1``, §6.1) with §6's amplification
  ``rho_6 = eta``, ``Mv_6 = Mv/rho``, ``KP = KP0/rho``, ``KE = KD0/rho`` (identical for ``rho = 1``):
  ::test_no_slaves_is_the_amplifier_stage1.

**Its derivative along the design model** (:func:`stage1`): ``Fad' = dFad/dz . z'``,
``z = (E, E', f)``, ``z' = (E', E'', f')``, by CasADi ``jtimes`` (as derive/hpa.py ``_stage1``), with
``E''`` from the design model with the measured actuator forces, ``Fh = f``, ``Fe = 0`` and
``beta = 1`` (:func:`design_accelerations`)::

    xm'' = (Fam + f)/Mm,  xs_j'' = Fas_j/Ms_j,  xv'' = (rho eta f - rho Fam - sum_j Fas_j)/Mv

An electric master has no force error: its force is its command, so the model takes
``Fam = Fam,d`` (the measured ``Fa`` input's master element is not used). ``f'`` comes from the
force filter. Proof: equals a finite difference of ``Fad`` along a design-model trajectory
integrated here independently (both masters, N = 0..4):
::test_stage1_derivative_equals_a_finite_difference_along_the_design_model.

**Cost**: the CasADi stage 1 with its derivative costs ``c0 + c1 N`` operations
(:func:`operation_count`; exactly linear, see docs/theory.md "Teleoperation: stage 1"):
::test_stage1_operation_count_grows_linearly.

**Defaults** (§7, :func:`default_gains`): the master-versus-slaves mode
``omega_ms^2 = sum_j KP_j (1/(rho Mm) + 1/sum Ms)`` at 120 rad/s (robust) or 180 rad/s
(performance): ``KP_j = omega_ms^2 mu Ms_j/sum Ms``, ``mu = (1/(rho Mm) + 1/sum Ms)^-1``,
``KD_j = 0.002 KP_j``; ``KP0 = 4500 N/m``, ``KD0 = 30 N s/m``, ``lambda = 800 1/s``;
``Mv = cv (rho + N)`` (``cv`` = 1 robust, 0.5 performance; electric master ``max(1, cv N)``).
``omega_ms^2`` is an exact eigenvalue of ``M_E^-1 diag(KP_j, 0)`` (the slaves moving together
against the master): ::test_defaults_put_the_master_slaves_mode_at_omega_ms.

The controller built on this stage 1 (stage 2 per actuator, a flywheel per port, the bound,
anti-windup, the status word) is derive/teleoperator.py; its truth plant derive/coupled_plant.py.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import sympy as sp

MASTERS = ("pneumatic", "electric")
# THEORY §7 design rules: (omega_ms [rad/s], cv [kg])
MODES = {"robust": (120.0, 1.0), "performance": (180.0, 0.5)}
KD_RATIO = 0.002  # s: KD_j = KD_RATIO KP_j
KP0, KD0, LAMBDA = 4500.0, 30.0, 800.0  # N/m, N s/m, 1/s
# §7's rig (master 1 kg, slave 3.4 kg): the masses the operation counts are taken with
REFERENCE_MASSES = (1.0, 3.4)


# --------------------------------------------------------------------------------------------
# The laws, written once: every function below takes numbers, sympy or CasADi expressions.

def gain_names(N: int) -> tuple[str, ...]:
    """Order of the stage-1 gain vector for ``N`` slaves."""
    return ("rho", "eta", "Mv", *(f"KP_{j}" for j in range(1, N + 1)), *(f"KD_{j}" for j in range(1, N + 1)),
            "KP0", "KD0")


def unpack_gains(vec, N: int) -> dict:
    """The gain vector (:func:`gain_names` order) as ``rho, eta, Mv, KP[N], KD[N], KP0, KD0``."""
    v = [vec[i] for i in range(len(gain_names(N)))]
    return {"rho": v[0], "eta": v[1], "Mv": v[2], "KP": v[3:3 + N], "KD": v[3 + N:3 + 2 * N],
            "KP0": v[3 + 2 * N], "KD0": v[4 + 2 * N]}


def locked_mass(Mm, Ms, rho, Mv):
    """``ML = rho Mm + sum_j Ms_j + Mv``."""
    return rho * Mm + sum(Ms) + Mv


def explicit_stage1(E, E_dot, f, Mm, Ms, g) -> list:
    """THEORY §7's explicit stage 1: ``[Fam,d, Fas_1,d .. Fas_N,d]`` [R].

    ``E = (E_1..E_N, E_0)`` and ``E_dot`` likewise; ``g`` a dict of :func:`unpack_gains`. O(N):
    one sum of the slaves' ``tau_j``, no solve."""
    N = len(Ms)
    aL = g["rho"] * (1 + g["eta"]) * f / locked_mass(Mm, Ms, g["rho"], g["Mv"])
    tau = [g["KP"][j] * E[j] + g["KD"][j] * E_dot[j] for j in range(N)]
    tau0 = g["KP0"] * E[N] + g["KD0"] * E_dot[N]
    return [Mm * aL - f - (sum(tau) + tau0) / g["rho"], *(Ms[j] * aL + tau[j] for j in range(N))]


def design_accelerations(Fa, f, Mm, Ms, g):
    """``(xm'', [xs_j''], xv'')`` of the design model ``D q'' = B a + F_h`` with ``Fh = f``,
    ``Fe = 0``, ``beta = 1``; ``Fa = (Fam, Fas_1..Fas_N)``."""
    N = len(Ms)
    Fam, Fas = Fa[0], [Fa[1 + j] for j in range(N)]
    xm = (Fam + f) / Mm
    xs = [Fas[j] / Ms[j] for j in range(N)]
    xv = (g["rho"] * g["eta"] * f - g["rho"] * Fam - sum(Fas)) / g["Mv"]
    return xm, xs, xv


def shape_accelerations(Fa, f, Mm, Ms, g) -> list:
    """``E'' = (xm'' - xs_j'', xm'' - xv'')`` on the design model."""
    xm, xs, xv = design_accelerations(Fa, f, Mm, Ms, g)
    return [xm - a for a in xs] + [xm - xv]


# --------------------------------------------------------------------------------------------
# sympy: the decomposition of §7 for a given N (the proofs' objects)

@dataclass
class Decomposition:
    """§7's design model for ``N`` slaves in sympy: symbols and matrices (``E`` ordered ``E_1..E_N, E_0``)."""

    N: int
    rho: sp.Symbol
    eta: sp.Symbol
    Mm: sp.Symbol
    Ms: tuple
    Mv: sp.Symbol
    f: sp.Symbol
    Fh: sp.Symbol
    Fe: tuple
    a: sp.Matrix          # (Fam, Fas_1..Fas_N)
    q: sp.Matrix          # (xm, xs_1..xs_N, xv)
    q_dot: sp.Matrix
    D: sp.Matrix
    B: sp.Matrix          # (N+2) x (N+1)
    F_h: sp.Matrix
    F_e: sp.Matrix
    T: sp.Matrix          # E = T q, (N+1) x (N+2)
    ME_inv: sp.Matrix     # §7's printed form
    ME: sp.Matrix         # its closed-form inverse
    ML: sp.Expr
    A: sp.Matrix          # T D^-1 B: actuator forces -> shape accelerations

    @property
    def ones(self) -> sp.Matrix:
        return sp.ones(self.N + 2, 1)

    def locked_velocity(self, q_dot=None) -> sp.Expr:
        q_dot = self.q_dot if q_dot is None else q_dot
        return (self.ones.T * self.D * q_dot)[0] / self.ML


def decomposition(N: int) -> Decomposition:
    """Build §7's ``q, D, B, F_h, F_e``, the shape map ``T``, ``M_E^-1`` (as printed), ``M_E``,
    ``ML`` and ``A = T D^-1 B`` for ``N >= 0`` slaves, all symbolic."""
    pos = {"positive": True}
    rho, eta, Mm, Mv = sp.symbols("rho eta M_m M_v", **pos)
    Ms = tuple(sp.symbols(f"M_s1:{N + 1}", **pos)) if N else ()
    f, Fh = sp.symbols("f F_h", real=True)
    Fe = tuple(sp.symbols(f"F_e1:{N + 1}", real=True)) if N else ()
    a = sp.Matrix([sp.Symbol("F_am", real=True), *(sp.Symbol(f"F_as{j}", real=True) for j in range(1, N + 1))])
    q = sp.Matrix([sp.Symbol("x_m", real=True), *(sp.Symbol(f"x_s{j}", real=True) for j in range(1, N + 1)),
                   sp.Symbol("x_v", real=True)])
    q_dot = sp.Matrix([sp.Symbol(f"{s.name}_dot", real=True) for s in q])
    D = sp.diag(rho * Mm, *Ms, Mv)
    B = sp.zeros(N + 2, N + 1)
    B[0, 0] = rho
    B[N + 1, 0] = -rho
    for j in range(1, N + 1):
        B[j, j] = 1
        B[N + 1, j] = -1
    F_h = sp.Matrix([rho * Fh, *([0] * N), rho * eta * f])
    F_e = sp.Matrix([0, *Fe, 0])
    T = sp.zeros(N + 1, N + 2)
    for j in range(N):
        T[j, 0], T[j, 1 + j] = 1, -1
    T[N, 0], T[N, N + 1] = 1, -1
    m = sp.Matrix([*Ms, Mv])
    ME_inv = sp.ones(N + 1, N + 1) / (rho * Mm) + sp.diag(*[1 / s for s in m])
    ML = locked_mass(Mm, Ms, rho, Mv)
    ME = sp.diag(*m) - m * m.T / ML
    A = T * D.inv() * B
    return Decomposition(N=N, rho=rho, eta=eta, Mm=Mm, Ms=Ms, Mv=Mv, f=f, Fh=Fh, Fe=Fe, a=a, q=q, q_dot=q_dot,
                         D=D, B=B, F_h=F_h, F_e=F_e, T=T, ME_inv=ME_inv, ME=ME, ML=ML, A=A)


# --------------------------------------------------------------------------------------------
# CasADi: stage 1 and its derivative for a given N

@functools.lru_cache(maxsize=None)
def _stage1_core(N: int, master: str) -> ca.Function:
    """``(z, f_dot, Fa, gains, masses) -> (Fad, Fad')``, ``z = (E, E', f)``, ``Fad'`` by ``jtimes``
    with ``z' = (E', E''(model), f')``."""
    if master not in MASTERS:
        raise ValueError(f"master must be one of {MASTERS}, not {master!r}")
    z = ca.SX.sym("z", 2 * N + 3)
    f_dot = ca.SX.sym("f_dot")
    Fa = ca.SX.sym("Fa", N + 1)
    gains = ca.SX.sym("gains", len(gain_names(N)))
    masses = ca.SX.sym("masses", N + 1)
    g = unpack_gains(gains, N)
    Mm, Ms = masses[0], [masses[1 + j] for j in range(N)]
    E, E_dot, f = [z[i] for i in range(N + 1)], [z[N + 1 + i] for i in range(N + 1)], z[2 * N + 2]
    fad = explicit_stage1(E, E_dot, f, Mm, Ms, g)
    force = [fad[0] if master == "electric" else Fa[0], *(Fa[1 + j] for j in range(N))]
    E_ddot = shape_accelerations(force, f, Mm, Ms, g)
    fad = ca.vertcat(*fad)
    z_dot = ca.vertcat(*E_dot, *E_ddot, f_dot)
    return ca.Function(f"tele_stage1_core_{N}_{master}", [z, f_dot, Fa, gains, masses],
                       [fad, ca.jtimes(fad, z, z_dot)])


def stage1(E, E_dot, f, f_dot, Fa, Mm, Ms, gains, master: str = "pneumatic"):
    """``(Fad, Fad')``, each ``N + 1`` long (``Fam, Fas_1..Fas_N``), for ``N = len(Ms)`` slaves [R, §7].

    ``E, E_dot``: ``(E_1..E_N, E_0)``; ``Fa``: the measured ``(Fam, Fas_1..Fas_N)`` (an electric
    master's element is unused); ``Mm, Ms``: numbers (baked) or CasADi expressions; ``gains``: the
    vector of :func:`gain_names`. Arguments may be SX expressions (the controller) or numbers."""
    N = len(Ms)
    core = _stage1_core(N, master)
    z = ca.vertcat(*[E[i] for i in range(N + 1)], *[E_dot[i] for i in range(N + 1)], f)
    return core(z, f_dot, ca.vertcat(*[Fa[i] for i in range(N + 1)]), gains, ca.vertcat(Mm, *Ms))


def stage1_function(N: int, master: str = "pneumatic", Mm=None, Ms=None) -> ca.Function:
    """A CasADi function ``(E, E_dot, f, f_dot, Fa, gains[, masses]) -> (Fad, Fad_dot)``.

    With ``Mm`` and ``Ms`` given (numbers) the masses are baked in, as a model's controller would
    have them; otherwise ``masses = (Mm, Ms_1..Ms_N)`` is an input."""
    E, E_dot = ca.SX.sym("E", N + 1), ca.SX.sym("E_dot", N + 1)
    f, f_dot = ca.SX.sym("f"), ca.SX.sym("f_dot")
    Fa = ca.SX.sym("Fa", N + 1)
    gains = ca.SX.sym("gains", len(gain_names(N)))
    inputs, names = [E, E_dot, f, f_dot, Fa, gains], ["E", "E_dot", "f", "f_dot", "Fa", "gains"]
    if Mm is None:
        masses = ca.SX.sym("masses", N + 1)
        Mm, Ms = masses[0], [masses[1 + j] for j in range(N)]
        inputs.append(masses)
        names.append("masses")
    elif len(Ms) != N:
        raise ValueError(f"{len(Ms)} slave masses for N = {N}")
    Fad, Fad_dot = stage1(E, E_dot, f, f_dot, Fa, Mm, list(Ms), gains, master)
    return ca.Function(f"tele_stage1_{N}_{master}", inputs, [Fad, Fad_dot], names, ["Fad", "Fad_dot"])


def operation_count(N: int, master: str = "pneumatic", baked: bool = True) -> int:
    """Arithmetic operations (derive/emit_c.py's count) of the CasADi stage 1 with its derivative;
    masses baked at §7's rig (:data:`REFERENCE_MASSES`) or, ``baked=False``, as inputs."""
    from .emit_c import operation_count as count

    Mm, Ms = REFERENCE_MASSES
    fn = stage1_function(N, master, Mm, [Ms] * N) if baked else stage1_function(N, master)
    return count(fn)["total"]


# --------------------------------------------------------------------------------------------
# defaults

def default_gains(Mm: float, Ms, rho: float, eta: float, mode: str = "robust",
                  master: str = "pneumatic") -> dict:
    """THEORY §7's defaults for a master of mass ``Mm`` and slaves ``Ms`` (``N = len(Ms)``).

    ``rho`` and ``eta`` are the user's choices (§7 gives no default); ``mode`` is ``robust``
    (``omega_ms`` = 120 rad/s, valve lag up to 8 ms, ``cv`` = 1 kg) or ``performance`` (180 rad/s,
    lag up to 5 ms, ``cv`` = 0.5 kg). Returns ``rho, eta, Mv, KP[N], KD[N], KP0, KD0, lam,
    omega_ms, cv``; :func:`gain_vector` orders it for :func:`stage1`."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {tuple(MODES)}, not {mode!r}")
    if master not in MASTERS:
        raise ValueError(f"master must be one of {MASTERS}, not {master!r}")
    omega, cv = MODES[mode]
    Ms = [float(m) for m in Ms]
    N, total = len(Ms), sum(Ms)
    if N:
        mu = 1.0 / (1.0 / (rho * Mm) + 1.0 / total)
        KP = [omega ** 2 * mu * m / total for m in Ms]
    else:
        KP = []
    Mv = cv * (rho + N) if master == "pneumatic" else max(1.0, cv * N)
    return {"rho": float(rho), "eta": float(eta), "Mv": Mv, "KP": KP, "KD": [KD_RATIO * k for k in KP],
            "KP0": KP0, "KD0": KD0, "lam": LAMBDA, "omega_ms": omega, "cv": cv}


def gain_vector(g: dict) -> list[float]:
    """A gains dict (:func:`default_gains`, :func:`unpack_gains`) in :func:`gain_names` order."""
    return [g["rho"], g["eta"], g["Mv"], *g["KP"], *g["KD"], g["KP0"], g["KD0"]]
