"""The libm throughput floor of a generated function: its libm calls alone, replayed independently.

A generated function (the adiabatic controller step above all) spends much of its time in libm
(``exp``, ``log``, ``expm1``, ``log1p``). Any implementation that makes the same calls with glibc's
libm needs at least the time those calls take when nothing else is done and nothing waits for
anything: that is the floor measured here.

1. **Record** (:func:`record_calls`): the model's double C is built once more with
   ``-include pn_record.h``, which wraps each libm function in a macro that appends
   ``(function, argument)`` to a buffer and returns the real result; the function is called on the
   benchmark's points and each call's sequence of libm calls is read back.
2. **Replay** (:func:`replay_source`): the most common sequence (the points whose calls follow it)
   becomes one straight-line C function ``out[i] = f_i(in[i])``: the same functions on the same
   arguments, in the same order, with no arithmetic between them and no result feeding another
   call, so out-of-order execution overlaps them as far as the core allows.
3. **Time** (:func:`libm_floor`): the generated function on those points and both replays on
   their arguments, back to back in the bench's own C loop (``bench/harness.c``, called through a
   function pointer like every C figure), the least over rounds of each. ``floor_ns`` is the
   replay's time per call; ``ratio`` the function's time over it. ``sqrt`` is not counted: it is
   one instruction inline.
"""
from __future__ import annotations

import collections
import ctypes
import tempfile
from pathlib import Path

import numpy as np

RECORDED = ("exp", "log", "expm1", "log1p", "pow", "sin", "cos", "tan", "tanh", "atan2")
ONE_ARGUMENT = ("exp", "log", "expm1", "log1p", "sin", "cos", "tan", "tanh")
BUFFER = 1 << 14

RECORD_HEADER = """/* pn_record.h: libm calls recorded as (function, argument) (bench/floor.py) */
#include <math.h>
__attribute__((weak)) int pn_rec_n;
__attribute__((weak)) int pn_rec_fn[%(n)d];
__attribute__((weak)) double pn_rec_arg[%(n)d];
static inline double pn_rec(int id, double x, double y)
{
  if (pn_rec_n < %(n)d) {
    pn_rec_fn[pn_rec_n] = id;
    pn_rec_arg[pn_rec_n] = x;
  }
  ++pn_rec_n;
  return y;
}
%(macros)s
"""


def _record_library(folder: Path, sources: list[Path]) -> ctypes.CDLL:
    from runtime.build import compile_shared

    macros = "\n".join(f"#define {name}(x) pn_rec({k}, (x), {name}(x))" for k, name in enumerate(RECORDED)
                       if name in ONE_ARGUMENT)
    inc = Path(tempfile.mkdtemp(prefix="pneupass-floor-"))
    header = inc / "pn_record.h"
    header.write_text(RECORD_HEADER % {"n": BUFFER, "macros": macros})
    lib = compile_shared(sources, [folder, inc], ("-include", str(header)), name="bench_floor_record")
    return ctypes.CDLL(str(lib))


def record_calls(compiled_model, symbol: str, points: np.ndarray, n_out: int) -> list[tuple[tuple[int, ...], np.ndarray]]:
    """Per point ``(function ids, arguments)`` of the libm calls ``symbol`` makes there."""
    manifest = compiled_model.manifest
    folder = compiled_model.folder
    sources = [folder / f for f in manifest.get("sources", {}).get("double", [manifest["flavours"]["double"]["c"]])]
    lib = _record_library(folder, sources)
    fn = getattr(lib, symbol)
    n = ctypes.c_int.in_dll(lib, "pn_rec_n")
    ids = (ctypes.c_int * BUFFER).in_dll(lib, "pn_rec_fn")
    args = (ctypes.c_double * BUFFER).in_dll(lib, "pn_rec_arg")
    out = np.zeros(n_out)
    calls = []
    for row in np.ascontiguousarray(points, dtype=float):
        n.value = 0
        fn(row.ctypes.data_as(ctypes.c_void_p), out.ctypes.data_as(ctypes.c_void_p))
        if n.value > BUFFER:
            raise RuntimeError(f"{symbol}: more than {BUFFER} libm calls in one call")
        calls.append((tuple(ids[:n.value]), np.array(args[:n.value])))
    return calls


def replay_source(sequence: tuple[int, ...]) -> tuple[str, int]:
    """C of ``int pn_replay(const double *in, double *out)``: ``out[i] = f_i(in[i])`` for the
    sequence; returns the source and the number of outputs."""
    lines = [f"  out[{i}] = {RECORDED[k]}(in[{i}]);" for i, k in enumerate(sequence)]
    return ("#include <math.h>\n\nint pn_replay(const double *in, double *out);\n"
            "int pn_replay(const double *in, double *out)\n{\n" + "\n".join(lines) + "\n  return 0;\n}\n"),\
        max(len(sequence), 1)


def libm_floor(compiled_model, symbol: str, points: np.ndarray, n_in: int, n_out: int, harness,
               rounds: int, block_s: float) -> dict:
    """The floor of ``symbol`` on ``points`` (see the module doc) and the function's time beside it."""
    from runtime.build import compile_shared

    calls = record_calls(compiled_model, symbol, points, n_out)
    counts = collections.Counter(seq for seq, _ in calls)
    sequence, n_points = counts.most_common(1)[0]
    rows = [i for i, (seq, _) in enumerate(calls) if seq == sequence]
    args = np.ascontiguousarray(np.stack([calls[i][1] for i in rows])) if sequence else np.zeros((len(rows), 1))
    step_in = np.ascontiguousarray(points[rows], dtype=float)
    tmp = Path(tempfile.mkdtemp(prefix="pneupass-floor-"))
    source, width = replay_source(sequence)
    (tmp / "pn_replay.c").write_text(source)
    replay_lib = ctypes.CDLL(str(compile_shared([tmp / "pn_replay.c"], [], name="bench_floor_replay")))
    replay = ctypes.cast(replay_lib.pn_replay, ctypes.c_void_p).value
    out_replay = np.zeros((len(rows), width))
    step_lib = ctypes.CDLL(str(compiled_model.library_path))
    step = ctypes.cast(getattr(step_lib, symbol), ctypes.c_void_p).value
    n_calls_seq = max(len(sequence), 1)
    out_step = np.zeros((len(rows), n_out))

    def timed(fn, data, width, out, out_width, reps):
        return harness.pneupass_bench_loop(fn, data.ctypes.data, width, out.ctypes.data, out_width,
                                           len(rows), reps) / reps

    reps = max(1, int(block_s * 1e9 / max(timed(step, step_in, n_in, out_step, n_out, 200), 1.0)))
    best = {"step": float("inf"), "floor": float("inf")}
    for _ in range(rounds):
        best["step"] = min(best["step"], timed(step, step_in, n_in, out_step, n_out, reps))
        best["floor"] = min(best["floor"], timed(replay, args, n_calls_seq, out_replay, width, reps))
    by_function = collections.Counter(RECORDED[k] for k in sequence)
    return {
        "floor_ns": best["floor"], "c_ns": best["step"], "ratio": best["step"] / best["floor"],
        "libm_calls": len(sequence), "by_function": dict(sorted(by_function.items())),
        "points": len(rows), "points_total": len(calls),
        "how": "the function's libm calls (most common sequence over the points) replayed on their recorded "
               "arguments with nothing between them (bench/floor.py), against the function on the same points "
               "in the same C loop",
    }
