"""The latency floor of a generated function: its longest chain of dependent operations.

The throughput floor (bench/floor.py) is the function's necessary work with no dependencies. No
implementation of the same arithmetic can be faster than that, nor faster than its **critical
path**: the longest chain of operations each waiting on the one before, from an input to an
output. Both are lower bounds, and a function at twice both is limited by neither, but by how
much of the two the core overlaps (its window, its front end, the instructions that are not
arithmetic).

1. **Latencies** (:func:`measure_latencies`): each operation of :data:`CHAINS` as a dependent chain
   ``x = op(x)`` in C, compiled with the runtime's flags, timed per link (the least over rounds);
   the one extra add or subtract a chain needs to stay in range (``exp(c - x)``) is subtracted.
   Measured on the machine that runs the bench, in ns, like every other figure in it.
2. **Walk** (:func:`critical_path`): the function's CasADi SX algorithm, evaluated on every point
   at once in NumPy (the values decide which side of each select is taken) with each work value's
   ready time: inputs and constants at 0, an operation at the latest of its operands plus its
   latency. The path is a lower bound, so where the emitted C may do less it counts nothing:
   - a select ``if_else_zero(c, a)`` is ready with ``a`` when ``c`` holds and at 0 when not, and
     the add that joins two complementary selects (CasADi's form of ``if_else``) adds nothing:
     the emitted C branches, and a predicted branch puts no compare on the path;
   - compares and logic on conditions (``<``, ``<=``, ``==``, ``!=``, ``!``, ``&&``, ``||``) count 0.
   The walk's outputs must equal CasADi's own evaluation of the function on the points (to 1e-12
   relative): the values that choose the sides are the function's.
   ``latency_floor_ns`` is the mean over the points of the latest output's ready time.
"""
from __future__ import annotations

import ctypes
import tempfile
import time
from pathlib import Path

import numpy as np

# op -> (C chain step on x with constant c, c, the extra op in the step whose latency is subtracted)
CHAINS = {
    "ADD": ("x + c", 1e-300, None),
    "MUL": ("x * c", 1.0, None),
    "DIV": ("x / c", 1.0000001, None),
    "SQRT": ("sqrt(x) + c", 1e-300, "ADD"),
    "FABS": ("fabs(x) + c", 1e-300, "ADD"),
    "FMIN": ("(x < c ? x : c) + 1e-300", 1e300, "ADD"),
    "EXP": ("exp(c - x)", 0.0, "ADD"),
    "LOG": ("log(x + c)", 2.0, "ADD"),
    "LOG1P": ("log1p(x + c)", 1.0, "ADD"),
    "EXPM1": ("expm1(c - x)", 0.5, "ADD"),
    "SIN": ("sin(x + c)", 0.5, "ADD"),
    "COS": ("cos(x + c)", 0.0, "ADD"),
    "TANH": ("tanh(x + c)", 0.5, "ADD"),
}
# ops timed as another's chain: the same instruction or the same kind of one
SAME_AS = {"SUB": "ADD", "TWICE": "ADD", "SQ": "MUL", "INV": "DIV", "NEG": "FABS", "FMAX": "FMIN"}
CONDITIONS = ("LT", "LE", "EQ", "NE", "NOT", "AND", "OR")
LINKS = 200_000


def chain_source() -> str:
    lines = ["/* pn_latency.c: dependent chains, one per operation (bench/latency.py) */", "#include <math.h>"]
    for op, (step, _, _) in CHAINS.items():
        lines += [f"double pn_chain_{op.lower()}(double x, double c, long n);",
                  f"double pn_chain_{op.lower()}(double x, double c, long n)",
                  "{", "  long i;", f"  for (i = 0; i < n; ++i) x = {step};", "  return x;", "}"]
    return "\n".join(lines) + "\n"


def measure_latencies(rounds: int = 7, links: int = LINKS) -> dict[str, float]:
    """ns per dependent link of every operation the walk times (:data:`CHAINS`, :data:`SAME_AS`)."""
    from runtime.build import compile_shared

    with tempfile.TemporaryDirectory(prefix="pneupass-latency-") as folder:
        source = Path(folder) / "pn_latency.c"
        source.write_text(chain_source())
        lib = ctypes.CDLL(str(compile_shared([source], [], name="bench_latency")))
    raw = {}
    for op, (_, c, _) in CHAINS.items():
        fn = getattr(lib, f"pn_chain_{op.lower()}")
        fn.restype, fn.argtypes = ctypes.c_double, [ctypes.c_double, ctypes.c_double, ctypes.c_long]
        best = float("inf")
        for _ in range(rounds):
            t0 = time.perf_counter_ns()
            fn(0.3, c, links)
            best = min(best, (time.perf_counter_ns() - t0) / links)
        raw[op] = best
    latency = {op: max(raw[op] - (raw[extra] if extra else 0.0), 0.0) for op, (_, _, extra) in CHAINS.items()}
    latency.update({op: latency[same] for op, same in SAME_AS.items()})
    return latency


def _ops():
    import casadi as ca

    return {getattr(ca, n): n[3:] for n in dir(ca) if n.startswith("OP_")}


UNARY = {"NEG": np.negative, "FABS": np.fabs, "SQ": np.square, "TWICE": lambda a: a + a,
         "INV": lambda a: 1.0 / a, "SQRT": np.sqrt, "EXP": np.exp, "LOG": np.log, "LOG1P": np.log1p,
         "EXPM1": np.expm1, "SIN": np.sin, "COS": np.cos, "TANH": np.tanh,
         "NOT": lambda a: (a == 0).astype(float)}
BINARY = {"ADD": np.add, "SUB": np.subtract, "MUL": np.multiply, "DIV": np.divide, "FMIN": np.fmin,
          "FMAX": np.fmax, "LT": lambda a, b: (a < b).astype(float), "LE": lambda a, b: (a <= b).astype(float),
          "EQ": lambda a, b: (a == b).astype(float), "NE": lambda a, b: (a != b).astype(float),
          "AND": lambda a, b: ((a != 0) & (b != 0)).astype(float),
          "OR": lambda a, b: ((a != 0) | (b != 0)).astype(float),
          "IF_ELSE_ZERO": lambda c, a: np.where(c != 0, a, 0.0)}


def critical_path(function, points: np.ndarray, latency: dict[str, float]) -> tuple[np.ndarray, list[np.ndarray]]:
    """Per point, the ready time (ns) of ``function``'s latest output, and the walk's outputs (one
    (points, nnz) array per output) for the agreement check (module doc, step 2)."""
    names = _ops()
    points = np.atleast_2d(np.asarray(points, dtype=float))
    P = len(points)
    offsets = np.cumsum([0] + [function.nnz_in(i) for i in range(function.n_in())])
    value: dict[int, np.ndarray] = {}
    ready: dict[int, np.ndarray] = {}
    dropped: dict[int, np.ndarray] = {}  # work index -> where it is a select's untaken zero
    outputs = [np.zeros((P, function.nnz_out(i))) for i in range(function.n_out())]
    done = np.zeros(P)
    zero = np.zeros(P)
    with np.errstate(all="ignore"):
        for k in range(function.n_instructions()):
            op = names[function.instruction_id(k)]
            i, o = function.instruction_input(k), function.instruction_output(k)
            if op == "CONST":
                value[o[0]], ready[o[0]] = np.full(P, function.instruction_constant(k)), zero
                dropped.pop(o[0], None)
                continue
            if op == "INPUT":
                value[o[0]], ready[o[0]] = points[:, offsets[i[0]] + i[1]].copy(), zero
                dropped.pop(o[0], None)
                continue
            if op == "OUTPUT":
                outputs[o[0]][:, o[1]] = value[i[0]]
                done = np.maximum(done, ready[i[0]])
                continue
            if op in UNARY:
                args = [i[0]]
                result = UNARY[op](value[i[0]])
            elif op in BINARY:
                args = [i[0], i[1]]
                result = BINARY[op](value[i[0]], value[i[1]])
            else:
                raise NotImplementedError(f"the latency walk has no rule for CasADi's OP_{op}")
            if op == "IF_ELSE_ZERO":
                taken = value[i[0]] != 0
                at = np.where(taken, ready[i[1]], 0.0)
                untaken = ~taken
            elif op in CONDITIONS:
                at, untaken = zero, None
            elif op == "ADD" and (i[0] in dropped or i[1] in dropped):  # the join of an if_else
                at, untaken = np.maximum(ready[i[0]], ready[i[1]]), None
                passed = np.zeros(P, dtype=bool)
                for j in (i[0], i[1]):
                    if j in dropped:
                        passed |= dropped[j]
                at = np.where(passed, at, at + latency["ADD"])
            else:
                at = np.maximum.reduce([ready[j] for j in args]) + latency[SAME_AS.get(op, op)]
                untaken = None
            value[o[0]], ready[o[0]] = result, at
            if untaken is not None:
                dropped[o[0]] = untaken
            else:
                dropped.pop(o[0], None)
    return done, outputs


def latency_floor(function, points: np.ndarray, latency: dict[str, float]) -> dict:
    """``latency_floor_ns`` (the mean critical path over ``points``) and the walk's agreement with
    CasADi's own evaluation of ``function`` there (largest relative difference)."""
    path, outputs = critical_path(function, points, latency)
    worst = 0.0
    for p, row in enumerate(np.atleast_2d(points)):
        args, at = [], 0
        for i in range(function.n_in()):
            n = function.nnz_in(i)
            args.append(row[at:at + n])
            at += n
        expected = function(*args)
        expected = [expected] if function.n_out() == 1 else list(expected)
        for walked, reference in zip(outputs, expected):
            ref = np.asarray(reference, dtype=float).ravel(order="F")
            got = walked[p]
            both = np.isfinite(ref) & np.isfinite(got)
            if not np.array_equal(np.isfinite(ref), np.isfinite(got)):
                worst = float("inf")
            scale = np.maximum(np.abs(ref[both]), 1.0)
            if both.any():
                worst = max(worst, float(np.max(np.abs(got[both] - ref[both]) / scale)))
    return {"latency_floor_ns": float(np.mean(path)), "latency_floor_max_ns": float(np.max(path)),
            "latency_walk_agreement": worst, "latencies_ns": latency}
