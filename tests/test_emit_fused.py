"""The float flavour's fused emission (derive/emit_c.py::emit_function_fused) gives the same numbers.

The float flavour is emitted in single assignment with CasADi's ``(c ? a : 0) + (!c ? b : 0)`` as
``c ? a : b``; the plain emitter writes the expansion as it is. Both are compiled on the host and
must agree exactly (a zero may differ in sign only) on random points of every embedded function.
"""
from __future__ import annotations

import ctypes

import casadi as ca
import numpy as np
import pytest

from derive.emit_c import FLOAT32, Flavour, emit_function, emit_function_fused
from envelope import sample
from runtime.build import compile_shared

PLAIN_FLOAT = Flavour("_f32", "float")  # the float flavour without fusion


def _compile(tmp_path, name: str, bodies: list[str]) -> ctypes.CDLL:
    src = tmp_path / f"{name}.c"
    src.write_text("#include <math.h>\n\n" + "\n".join(bodies))
    return ctypes.CDLL(str(compile_shared([src], [tmp_path], ("-Wdouble-promotion", "-Wfloat-conversion"),
                                          name=f"fused_{name}")))


def test_if_else_becomes_one_select(tmp_path):
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function("f", [x, y], [ca.if_else(x < y, x * y, x - y)])
    body = emit_function_fused(f, "f", FLOAT32, "/* f */").body
    assert " ? " in body and "!" not in body and "0.0e+00f" not in body, body
    plain = emit_function(f, "f", PLAIN_FLOAT, "/* f */").body
    assert plain.count(" ? ") == 2 and "!" in plain  # what fusion removes
    lib = _compile(tmp_path, "tiny", [body.replace("int f(", "int fused(", 1), plain.replace("int f(", "int plain(", 1)])
    for xv, yv in [(1.0, 2.0), (2.0, 1.0), (3.0, 3.0), (-0.0, 0.0)]:
        outs = []
        for fn in (lib.fused, lib.plain):
            inp, out = (ctypes.c_float * 2)(xv, yv), (ctypes.c_float * 1)()
            fn(inp, out)
            outs.append(out[0])
        assert outs[0] == outs[1] == (xv * yv if xv < yv else xv - yv)


def test_fused_emission_gives_the_same_numbers(model, specs, tmp_path):
    rng = np.random.default_rng(7)
    embedded = [s for s in specs.values() if not s.host_only]
    bodies, names = [], []
    for spec in embedded:
        f = spec.casadi_function()
        bodies.append(emit_function(f, f"plain_{spec.name}", PLAIN_FLOAT, "/* plain */").source)
        bodies.append(emit_function(f, f"fused_{spec.name}", FLOAT32, "/* fused */").source)
        names.append(spec.name)
    lib = _compile(tmp_path, model.name, bodies)
    compared = 0
    for spec in embedded:
        n_in = sum(p.size for p in spec.inputs)
        n_out = sum(p.size for p in spec.outputs)
        points = sample(spec, model, 400, rng)
        plain, fused = getattr(lib, f"plain_{spec.name}"), getattr(lib, f"fused_{spec.name}")
        for k in range(400):
            x = np.concatenate([np.atleast_1d(points[p.name][k]) for p in spec.inputs]).astype(np.float32)
            if k % 10 == 0:
                x[rng.integers(n_in)] = 0.0  # zeros: where selects and signed zeros matter
            ys = []
            for fn in (plain, fused):
                out = np.zeros(n_out, dtype=np.float32)
                fn(x.ctypes.data_as(ctypes.c_void_p), out.ctypes.data_as(ctypes.c_void_p))
                ys.append(out)
            same = (ys[0] == ys[1]) | (np.isnan(ys[0]) & np.isnan(ys[1]))
            assert same.all(), (spec.name, k, x, ys)
            compared += n_out
    assert compared > 1000


def test_fusion_shrinks_the_controller(specs):
    if "controller_step" not in specs:
        pytest.skip("no controller_step in this model")
    f = specs["controller_step"].casadi_function()
    plain = emit_function(f, "c", PLAIN_FLOAT, "").body
    fused = emit_function(f, "c", FLOAT32, "").body
    # most selects against zero were halves of an if_else; the rest are if_else(c, a, 0)
    assert fused.count(": 0.0e+00f)") < plain.count(": 0.0e+00f)") / 2
    assert fused.count("(!w") < plain.count("(!w") / 2  # the negated conditions go with them


def _call(lib, name, values, n_out, kind=ctypes.c_double):
    inp, out = (kind * len(values))(*values), (kind * n_out)()
    getattr(lib, name)(inp, out)
    return list(out)


def test_a_heavy_select_side_is_computed_only_when_taken(tmp_path):
    """derive/emit_c.py::lazy_regions: the side that needs libm calls goes inside an ``if``; a light
    side stays a select; the numbers are those of the plain emission on both branches."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    heavy = ca.exp(y * ca.log(x)) + ca.exp(x * ca.log(y)) + ca.log1p(x * y)
    f = ca.Function("f", [ca.vertcat(x, y)], [ca.vertcat(ca.if_else(x < y, heavy, x - y), ca.if_else(x < y, x * y, x + y))])
    from derive.emit_c import DOUBLE

    fused = emit_function(f, "lazy", DOUBLE, "/* f */").body
    plain = emit_function(f, "plain", Flavour("", "double"), "/* f */").body
    branch = fused[fused.index("if ("):]
    assert branch.index("exp(") < branch.index("} else {"), fused  # the libm calls only when x < y
    assert fused.count("if (") == 1, fused  # x*y vs x+y stays a select
    lib = _compile(tmp_path, "lazy", [fused, plain])
    for point in [(0.5, 2.0), (2.0, 0.5), (1.5, 1.5)]:
        got, want = _call(lib, "lazy", point, 2), _call(lib, "plain", point, 2)
        assert got == want == [float(v) for v in np.array(f(point)).ravel()], (point, got, want)


def test_a_never_inline_function_is_one_static_helper(tmp_path):
    """A CasADi call of a ``never_inline`` function becomes calls of one static C function, in both
    emitters, with the numbers of the inlined SX."""
    v = ca.SX.sym("v", 2)
    g = ca.Function("g", [v], [ca.vertcat(ca.exp(v[0]) * v[1], v[0] - v[1])], {"never_inline": True})
    x = ca.SX.sym("x", 3)
    a = g(ca.vertcat(x[0], x[1]))
    b = g(ca.vertcat(a[0], x[2]))
    f = ca.Function("f", [x], [ca.vertcat(b[0] + a[1], b[1])])
    from derive.emit_c import DOUBLE

    sources = []
    for flavour, name in ((DOUBLE, "fused"), (Flavour("", "double"), "plain")):
        e = emit_function(f, name, flavour, "/* f */")
        assert list(e.helpers) == [f"{name}_g"] and e.body.count(f"{name}_g(") == 2, e.source
        assert e.operations["transcendental"] == 2  # the callee's operations, once per call
        sources.append(e.source)
    lib = _compile(tmp_path, "helper", sources)
    point = (0.3, -1.2, 2.5)
    want = [float(v) for v in np.array(f(point)).ravel()]
    assert _call(lib, "fused", point, 2) == _call(lib, "plain", point, 2) == want


def test_the_two_roots_of_the_adiabatic_step_are_interleaved():
    """derive/emit_c.py::interleaved_calls on the committed C: the controller step's first Halley
    steps of its two roots are emitted together (each takes its root's start, not a call's result),
    so their dependent chains overlap; the later steps (derive/hpa.py ROOT_SETTLED) follow each
    root's first, each inside an ``if`` (taken only while the root still moves) and continuing the
    call before it."""
    import re

    from conftest import ROOT

    text = (ROOT / "generated" / "hpa_adb" / "hpa_adb.c").read_text()
    body = text[text.index("int hpa_adb_controller_step("):]
    body = body[:body.index("\n}\n")]
    calls = [m.start() for m in re.finditer(r"hpa_adb_adiabatic_root_step\(call0_in", body)]
    assert len(calls) == 6, len(calls)
    first_in = [re.findall(r"call0_in\[0\] = (w\d+);", body[:c])[-1] for c in calls]
    first_out = [re.search(r"(w\d+) = call0_out\[0\];", body[c:]).group(1) for c in calls]
    indent = [c - body.rindex("\n", 0, c) - 1 for c in calls]
    assert not set(first_in[:2]) & set(first_out), (first_in, first_out)  # the two first steps
    assert indent[0] == indent[1] < min(indent[2:]), indent  # the later ones inside ifs
    assert (first_in[2], first_in[3]) == (first_out[0], first_out[2]), (first_in, first_out)  # one root
    assert (first_in[4], first_in[5]) == (first_out[1], first_out[4]), (first_in, first_out)  # the other