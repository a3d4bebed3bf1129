"""The leg's mechanism and truth plant through the project's emit path (issue 14 item 4) [THEORY §8, §11 item 9].

derive/mechanism.py, derive/phantom.py and derive/leg_plant.py ``functions`` are emitted with
derive/emit_c.py (as derive/generate.py does, but on their own, without the catalog),
compiled with the strict flags (runtime/build.py ``STRICT_FLAGS``: -std=c99 -Wall -Wextra -Werror
-pedantic) and called through ctypes. Double: equal to the sympy expressions (sympy route) or the
CasADi graph (CasADi route) to 1e-12 relative; float32: within 1e-5 of double, and no double libm call.
"""
import ctypes
import functools
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from derive import emit_c, leg_plant, mechanism, phantom, plant
from leg_rig import load_leg_rig
from runtime import build


@functools.lru_cache(maxsize=None)
def _specs():
    model = load_leg_rig()
    return model, {s.name: s for s in mechanism.functions(model) + phantom.functions(model) + leg_plant.functions(model)}


def _source(specs, flavour):
    bodies = []
    for spec in specs:
        c_name = f"leg_rig{flavour.suffix}_{spec.name}"
        comment = f"/* {c_name}: {spec.doc}. {spec.source} */"
        if spec.repeat > 1:
            e = emit_c.emit_repeated(spec.step_function(), spec.finish_function(), c_name, flavour, comment, spec.repeat)
        else:
            e = emit_c.emit_function(spec.casadi_function(), c_name, flavour, comment)
        bodies.append(e.body)
    return "#include <math.h>\n\n" + "\n".join(bodies)


@functools.lru_cache(maxsize=None)
def _library(flavour_name: str, which: tuple[str, ...]):
    model, specs = _specs()
    flavour = {"double": emit_c.DOUBLE, "float": emit_c.FLOAT32}[flavour_name]
    text = _source([specs[n] for n in which], flavour)
    tmp = Path(tempfile.mkdtemp(prefix="leg_emit_"))
    src = tmp / f"leg_rig{flavour.suffix}.c"
    src.write_text(text)
    lib = ctypes.CDLL(str(build.compile_shared([src], [], name=f"leg_rig{flavour.suffix}")))
    return lib, src


def _call(lib, c_name, real, inputs, n_out):
    ctype = ctypes.c_double if real == "double" else ctypes.c_float
    dtype = np.float64 if real == "double" else np.float32
    x = np.ascontiguousarray(np.concatenate([np.ravel(v) for v in inputs]).astype(dtype))
    out = np.zeros(n_out, dtype=dtype)
    fn = getattr(lib, c_name)
    fn.argtypes = [ctypes.POINTER(ctype), ctypes.POINTER(ctype)]
    fn.restype = ctypes.c_int
    assert fn(x.ctypes.data_as(ctypes.POINTER(ctype)), out.ctypes.data_as(ctypes.POINTER(ctype))) == 0
    return out.astype(np.float64)


MECHANISM = ("leg_mass_matrix", "leg_coriolis", "leg_gravity", "leg_foot", "master_kinematics", "master_inertia",
             "leg_forward_dynamics")
SYMPY_ROUTE = MECHANISM[:6]


def _random_mechanism_inputs(seed, n=20):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield {"q": rng.uniform(-0.7, 0.9, 3), "qd": rng.uniform(-3, 3, 3), "tau": rng.uniform(-20, 20, 3),
               "m_p": rng.uniform(0, 5), "M_p": rng.uniform(0.5, 2)}


def test_mechanism_c_equals_the_sympy_expressions():
    _, specs = _specs()
    lib, _ = _library("double", MECHANISM)
    checked = 0
    for name in SYMPY_ROUTE:
        spec = specs[name]
        syms = []
        for p in spec.inputs:
            s = spec.symbols[p.name]
            syms += list(s) if isinstance(s, sp.MatrixBase) else [s]
        exprs = sp.Matrix.vstack(*[sp.Matrix(spec.sympy_outputs[p.name]) for p in spec.outputs])
        ref = sp.lambdify(syms, exprs, "mpmath")
        n_out = sum(p.size for p in spec.outputs)
        for values in _random_mechanism_inputs(1, 8):
            inputs = [values[p.name] for p in spec.inputs]
            got = _call(lib, f"leg_rig_{name}", "double", inputs, n_out)
            want = np.array(ref(*np.concatenate([np.ravel(v) for v in inputs])), dtype=float).ravel()
            np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))
            checked += 1
    assert checked == 8 * len(SYMPY_ROUTE)


def test_forward_dynamics_c_by_cholesky_equals_a_dense_solve():
    _, specs = _specs()
    lib, _ = _library("double", MECHANISM)
    f = {n: specs[n].casadi_function() for n in MECHANISM}
    for v in _random_mechanism_inputs(2):
        got = _call(lib, "leg_rig_leg_forward_dynamics", "double", [v["q"], v["qd"], v["tau"], v["m_p"]], 3)
        M = np.array(f["leg_mass_matrix"](v["q"], v["m_p"])).reshape(3, 3, order="F")
        C = np.array(f["leg_coriolis"](v["q"], v["qd"], v["m_p"])).reshape(3, 3, order="F")
        g = np.array(f["leg_gravity"](v["q"], v["m_p"])).ravel()
        want = np.linalg.solve(M, v["tau"] - C @ v["qd"] - g)
        np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-11 * np.max(np.abs(want)))


def test_float32_mechanism_stays_near_double_and_calls_no_double_math():
    lib64, _ = _library("double", MECHANISM)
    lib32, src32 = _library("float", MECHANISM)
    _, specs = _specs()
    worst = 0.0
    for name in MECHANISM:
        spec = specs[name]
        n_out = sum(p.size for p in spec.outputs)
        for v in _random_mechanism_inputs(3, 10):
            inputs = [v[p.name] for p in spec.inputs]
            d = _call(lib64, f"leg_rig_{name}", "double", inputs, n_out)
            f = _call(lib32, f"leg_rig_f32_{name}", "float", inputs, n_out)
            worst = max(worst, np.max(np.abs(f - d)) / np.max(np.abs(d)))
    assert worst < 1e-5, worst
    obj = src32.with_suffix(".o")
    subprocess.run([build.compiler(), *build.HOST_FLAGS, "-c", str(src32), "-o", str(obj)], check=True)
    undefined = subprocess.run(["nm", "-u", str(obj)], capture_output=True, text=True, check=True).stdout.split()
    assert "sqrtf" in undefined and ({"sinf", "cosf"} <= set(undefined) or "sincosf" in undefined), undefined
    assert not {"sin", "cos", "sincos", "sqrt", "tanh", "exp", "log", "pow"} & set(undefined), undefined


def test_leg_plant_step_c_equals_casadi_rk4():
    """One 1 ms ``leg_plant_step`` (20 RK4 sub-steps looped in C) from random envelope points equals the
    same RK4 evaluated by CasADi on the rhs (plant.rk4_steps, MX)."""
    model, specs = _specs()
    lib, _ = _library("double", ("leg_plant_step", "leg_plant_init"))
    env = leg_plant.operating_envelope(model)
    rng = np.random.default_rng(5)
    names = leg_plant.state_names(model)
    pnames = [q.name for q in leg_plant.parameters(model)]
    rhs = leg_plant.rhs_function(model)
    X, U, E, P = ca.MX.sym("X", len(names)), ca.MX.sym("U", 3), ca.MX.sym("E", 6), ca.MX.sym("P", len(pnames))
    dt = P[pnames.index("dt")]
    ref = ca.Function("ref", [X, U, E, P], [plant.rk4_steps(rhs, X, U, E, P, dt / plant.N_SUBSTEPS, plant.N_SUBSTEPS),
                                            rhs(X, U, E, P)[1]])
    ref = ca.Function("ref2", [X, U, E, P], [ref(X, U, E, P)[0], rhs(ref(X, U, E, P)[0], U, E, P)[1]])
    n_out = len(names) + len(leg_plant.output_names(model))
    for _ in range(10):
        s = np.array([rng.uniform(*env["state"][n]) for n in names])
        u = rng.uniform(*env["u_cmd"], size=3)
        e = np.array([rng.uniform(*env["env"][n]) for n in leg_plant.env_names(model)])
        p = np.array([rng.uniform(*env["params"][n]) for n in pnames])
        p[pnames.index("dt")] = 1e-3
        got = _call(lib, "leg_rig_leg_plant_step", "double", [s, u, e, p], n_out)
        want = np.concatenate([np.array(v).ravel() for v in ref(s, u, e, p)])
        assert np.max(np.abs(got - want) / np.maximum(np.abs(want), 1e-3)) < 1e-9


def test_cholesky_solve_costs_no_more_than_the_symbolic_inverse():
    """THEORY §8: "consider solving M numerically with a small Cholesky". Operation counts after CSE of
    ``M^-1 b``: on a dense symmetric 3 x 3 (entries as inputs) Cholesky (3 square roots) needs fewer
    operations than the closed-form adjugate over the determinant; on top of the leg's ``M(q)``, whose
    yaw row decouples (``M_12 = M_13 = 0``), no more than it. CasADi's SX solve is counted for the record
    (docs/theory.md). All agree."""
    _, specs = _specs()
    M_f = specs["leg_mass_matrix"].casadi_function()
    q, mp, b = ca.SX.sym("q", 3), ca.SX.sym("m_p"), ca.SX.sym("b", 3)
    M = ca.reshape(M_f(q, mp), 3, 3)
    A = ca.SX.sym("A", 3, 3)
    counts, fns = {}, {}
    for name, ins, x in (("M", [q, mp, b], ca.vec(M)),
                         ("cholesky", [q, mp, b], mechanism.cholesky_solve(M, b)),
                         ("adjugate", [q, mp, b], mechanism.adjugate_solve(M, b)),
                         ("casadi", [q, mp, b], ca.solve(M, b)),
                         ("dense_cholesky", [A, b], mechanism.cholesky_solve(A, b)),
                         ("dense_adjugate", [A, b], mechanism.adjugate_solve(A, b))):
        fns[name] = ca.Function(name, ins, ca.cse([x]))
        counts[name] = emit_c.operation_count(fns[name])["total"]
    assert counts["dense_cholesky"] < counts["dense_adjugate"], counts
    assert counts["cholesky"] <= counts["adjugate"], counts
    assert counts["cholesky"] - counts["M"] < 0.5 * counts["M"], counts  # the solve is small next to M(q)
    rng = np.random.default_rng(6)
    for v in _random_mechanism_inputs(4, 10):
        x = np.array(fns["cholesky"](v["q"], v["m_p"], v["tau"])).ravel()
        for k in ("adjugate", "casadi"):
            np.testing.assert_allclose(np.array(fns[k](v["q"], v["m_p"], v["tau"])).ravel(), x, rtol=1e-11)
        G = rng.normal(size=(3, 3))
        S = G @ G.T + 0.1 * np.eye(3)
        want = np.linalg.solve(S, v["tau"])
        for k in ("dense_cholesky", "dense_adjugate"):
            np.testing.assert_allclose(np.array(fns[k](S, v["tau"])).ravel(), want, rtol=1e-10)
