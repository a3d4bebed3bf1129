"""Two throughput floors of a generated function: its libm calls alone, and its libm calls with
its executed floating-point arithmetic, each replayed with no dependencies.

A generated function (the adiabatic controller step above all) spends much of its time in libm
(``exp``, ``log``, ``expm1``, ``log1p``). Any implementation that makes the same calls with glibc's
libm needs at least the time those calls take when nothing else is done and nothing waits for
anything: that is the **libm floor**.

1. **Record** (:func:`record_calls`): the model's double C is built once more with
   ``-include pn_record.h``, which wraps each libm function in a macro that appends
   ``(function, argument)`` to a buffer and returns the real result; the function is called on the
   benchmark's points and each call's sequence of libm calls is read back.
2. **Replay** (:func:`replay_source`): the most common sequence (the points whose calls follow it)
   becomes one straight-line C function ``out[i] = f_i(in[i])``: the same functions on the same
   arguments, in the same order, with no arithmetic between them and no result feeding another
   call, so out-of-order execution overlaps them as far as the core allows. ``sqrt`` is not
   recorded: it is one instruction inline (the throughput floor counts it).

The libm calls are not all of the function's necessary work. The **throughput floor** adds the
floating-point arithmetic the function executes on the same points, measured, not estimated from
the static operation counts:

3. **Census** (:func:`arithmetic_census`, :func:`census`): the model's double C is built into
   ``bench/harness.c`` as an executable with the runtime's flags (``HOST_FLAGS`` without ``-fPIC``,
   ``-z now``, as :func:`bench.controller_counts.instructions` does) and run under ``valgrind
   --tool=callgrind --dump-instr=yes --toggle-collect=<symbol>``, one call per point of the floor.
   Every executed address of the function's own code (the symbol and the static helpers it calls;
   libm, which the replay covers, and the PLT jumps to it excluded) is mapped to its mnemonic by
   ``objdump -d`` of the executable and counted by class (:data:`CLASSES`: add/sub, mul, div, sqrt,
   min/max, compares ``ucomisd``/``comisd``/``cmp*sd``, logic ``andpd``/``andnpd``/``orpd``/``xorpd``,
   blends, conversions; zeroing idioms such as ``pxor x, x`` are moves), the rest by kind
   (:data:`REST`: register moves, loads, stores, branches, integer). Per call = over all calls
   divided by the number of points.
4. **Throughput kernel** (:func:`throughput_source`, :func:`throughput_kernel`): the replay's libm
   calls on the same arguments, and between them (before the first call, between calls, after the
   last: the *gaps*) the census's count of every class, rounded, spread evenly. In each gap a class
   is a tree of at most :data:`CHAINS` independent chains, seeded from a value the gap loads from the
   input row, each op taking a literal constant, folded pairwise and stored to ``out``; nothing in
   one gap depends on another gap or on a libm result, and there are no branches. With the
   runtime's flags gcc neither vectorises nor folds them:

   - logic ops are ``fabs`` (``andpd``) of an add, mul or div result whose sign the compiler cannot
     know (``x - c``, ``x * -c``, ``x / -c``; a sign operation on a sign operation's result would be
     folded away);
   - min/max are ternaries (``minsd``/``maxsd``) against values of their own from the row (against
     constants, or two chains from one seed, gcc threads the comparison into a branch);
   - compares are ``k += !(s >= c)`` (``comisd s, [c]``; ``adc k, 0``) into one integer stored at
     the end; each ``sqrt`` (of a value of its own) brings the compare of its errno check, as the
     function's do, so the explicit compares are fewer by the number of ``sqrt``;
   - conversions are ``k += (int)x`` (``cvttsd2si``).

   The compiled kernel's ``objdump -d`` must show exactly the intended count of every class
   (:func:`kernel_census`), else :class:`KernelMismatch`; its executed counts (the same census under
   callgrind) are reported with the instructions it needs around them (moves, loads, stores).
5. **Time** (:func:`libm_floor`): the generated function on those points and both replays on
   their arguments, back to back in each round in the bench's own C loop (``bench/harness.c``,
   called through a function pointer like every C figure), the least over rounds of each. The
   rounds run in :data:`BATCHES` batches; the figures are the least over all of them, and
   ``disturbed`` is true unless at least two batches' own ratios (``throughput_batches``) are within
   :data:`DISTURBED_SPREAD` of that ratio (a load that comes and goes moves the function and the
   kernel differently; a load over one batch alone leaves the least times to the others). A load
   that lasts over every batch can leave them agreeing on a wrong ratio (a busy sibling core slows
   the high-throughput kernel about twice as much as the step), so with the bench's own C time of
   the function on all the points (``table_ns``) each round also times the step on all of them
   (``all_points_ns``, the least), and ``disturbed`` is true too when the two differ by more than
   :data:`DISTURBED_SPREAD`: the same function on the same points in the same loop, so only the
   machine can make them differ.
   ``floor_ns`` is the libm replay's time per call and ``ratio`` the function's time over it;
   ``throughput_floor_ns`` is the kernel's and ``throughput_ratio`` the function's time over it.
"""
from __future__ import annotations

import collections
import ctypes
import re
import shutil
import subprocess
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


# ----------------------------------------------------------------------------------------------
# the executed arithmetic: callgrind per instruction, objdump per mnemonic
# ----------------------------------------------------------------------------------------------
CHAINS = 8  # independent chains per class and gap in the throughput kernel
# The floor's timing rounds run in BATCHES batches (each of the bench's ``rounds``, about 0.5 s with the
# full settings); the figures are the least over all rounds, and unless two batches' own C / throughput
# floor ratios are within DISTURBED_SPREAD of that ratio the machine disturbed the measurement: `make
# bench` then reports the target as disturbed, not met or missed; so it does when the step on all
# the points, timed in these rounds too, is not within DISTURBED_SPREAD of the bench's table.
BATCHES = 3
DISTURBED_SPREAD = 1.05
# the floating-point classes counted and replayed (``blend`` is counted; baseline x86-64 has none)
CLASSES = ("add", "mul", "div", "sqrt", "minmax", "compare", "logic", "blend", "convert")
REST = ("move", "load", "store", "branch", "integer")  # the rest, by kind (reported, not replayed)
_FP_SUFFIXES = ("sd", "pd", "ss", "ps")
_FP_BASES = {"add": "add", "sub": "add", "mul": "mul", "div": "div", "sqrt": "sqrt", "min": "minmax",
             "max": "minmax", "ucomi": "compare", "comi": "compare", "and": "logic", "andn": "logic",
             "or": "logic", "xor": "logic", "blend": "blend", "blendv": "blend"}
_CMP_PREDICATES = ("eq", "lt", "le", "unord", "neq", "nlt", "nle", "ord")
_PREFIXES = ("bnd", "notrack", "rep", "repz", "repnz", "repe", "repne", "lock", "data16")


class KernelMismatch(RuntimeError):
    """The compiled throughput kernel does not execute the intended count of some class."""


def classify(mnemonic: str, operands: str) -> str:
    """The class (:data:`CLASSES`) or kind of rest (:data:`REST`) of one x86-64 instruction, Intel
    syntax as ``objdump -d -M intel`` prints it."""
    ops = [o.strip() for o in operands.split("#", 1)[0].split(",")] if operands.strip() else []
    m = mnemonic
    if m.startswith("v") and len(m) > 3 and classify(m[1:], operands) != "integer":  # AVX forms
        m = m[1:]
    zeroing = len(ops) >= 2 and len(set(ops[-2:])) == 1 and "[" not in ops[-1]
    if m[-2:] in _FP_SUFFIXES:
        base = m[:-2]
        if base.startswith("cmp") and base[3:] in _CMP_PREDICATES:
            return "compare"
        if base in _FP_BASES:
            kind = _FP_BASES[base]
            if kind == "logic" and base == "xor" and zeroing:
                return "move"  # xorpd x, x: a zeroing idiom
            return kind
    if m in ("pand", "pandn", "por", "pxor"):
        return "move" if m == "pxor" and zeroing else "logic"
    if m.startswith("pblend"):
        return "blend"
    if m.startswith("cvt"):
        return "convert"
    if m.startswith("j") or m in ("call", "ret", "iret"):
        return "branch"
    if m == "push":
        return "store"
    if m == "pop":
        return "load"
    if m in ("xor", "sub") and zeroing:
        return "move"
    if m.startswith(("mov", "unpck", "shuf", "punpck", "pshuf", "pinsr", "pextr", "lddqu")):
        if ops and "[" in ops[0]:
            return "store"
        return "load" if any("[" in o for o in ops[1:]) else "move"
    return "integer"


def disassemble(path: Path) -> dict[int, tuple[str, str, str]]:
    """``objdump -d -M intel`` of ``path``: address -> (mnemonic, operands, symbol)."""
    text = subprocess.run(["objdump", "-d", "-M", "intel", "--no-show-raw-insn", str(path)],
                          capture_output=True, text=True, check=True).stdout
    out, symbol = {}, None
    for line in text.splitlines():
        head = re.match(r"^[0-9a-f]+ <(.+)>:$", line)
        if head:
            symbol = head.group(1)
            continue
        m = re.match(r"^\s+([0-9a-f]+):\s+(\S+)\s*(.*)$", line)
        if m:
            mnemonic, operands = m.group(2), m.group(3)
            if mnemonic in _PREFIXES and operands:
                mnemonic, _, operands = operands.partition(" ")
            out[int(m.group(1), 16)] = (mnemonic, operands.strip(), symbol)
    return out


def callgrind_costs(dump: Path) -> tuple[dict[tuple[str, int], int], dict[tuple[str, int], int], int]:
    """From a ``--dump-instr=yes`` callgrind dump: self Ir per (object, instruction address), the
    number of calls made from each call site (object, address), and the ``totals:`` line. The cost
    line after a ``calls=`` line is the call's inclusive cost, not self cost: it only places the call
    site."""
    names: dict[str, str] = {}
    costs: collections.Counter = collections.Counter()
    sites: collections.Counter = collections.Counter()
    ob, last, pending, totals = None, [0, 0], None, None
    for line in dump.read_text().splitlines():
        if not line or line[0] == "#":
            continue
        if line.startswith(("ob=", "cob=")):
            m = re.match(r"c?ob=\((\d+)\)(?: (.*))?", line)
            if m.group(2):
                names[m.group(1)] = m.group(2)
            if line.startswith("ob="):
                ob = m.group(1)
            continue
        if line.startswith("calls="):
            pending = int(line.split("=", 1)[1].split()[0])
            continue
        if line.startswith("totals:"):
            totals = int(line.split()[1])
            continue
        if not (line[0].isdigit() or line[0] in "+-*"):
            continue  # fl=, fn=, events:, summary: ...
        fields = line.split()
        pos = []
        for i in range(2):
            t = fields[i]
            pos.append(last[i] if t == "*" else last[i] + int(t, 0) if t[0] in "+-" else int(t, 0))
        last = pos
        if pending is not None:
            sites[(names[ob], pos[0])] += pending
            pending = None
            continue
        costs[(names[ob], pos[0])] += int(fields[2]) if len(fields) > 2 else 0
    return dict(costs), dict(sites), totals


def census_executable(sources: list[Path], include_dirs: list[Path], symbol: str, n_in: int, n_out: int,
                      folder: Path, name: str = "f") -> Path:
    """``bench/harness.c`` and ``sources`` (the runtime's flags without ``-fPIC``, ``-z now``) built in
    ``folder`` as an executable whose table holds ``symbol`` under ``name``."""
    from runtime.build import HOST_FLAGS, compiler

    from .run import HARNESS_C

    (folder / "table.c").write_text(
        "typedef int (*pneupass_function)(const double *in, double *out);\n"
        "struct pneupass_bench_entry { const char *name; pneupass_function fn; int n_in; int n_out; };\n"
        f"int {symbol}(const double *in, double *out);\n"
        "extern const struct pneupass_bench_entry PNEUPASS_BENCH_TABLE[];\n"
        "const struct pneupass_bench_entry PNEUPASS_BENCH_TABLE[] = {"
        f'{{"{name}", {symbol}, {n_in}, {n_out}}}, {{0, 0, 0, 0}}}};\n')
    exe = folder / "harness"
    flags = [f for f in HOST_FLAGS if f != "-fPIC"]
    subprocess.run([compiler(), *flags, "-DPNEUPASS_BENCH_MAIN", "-DPNEUPASS_HAVE_CALLGRIND",
                    *[f"-I{d}" for d in include_dirs], str(HARNESS_C), str(folder / "table.c"),
                    *map(str, sources), "-o", str(exe), "-lm", "-Wl,-z,now"],
                   check=True, capture_output=True, text=True)
    return exe


def census(exe: Path, symbol: str, points: np.ndarray, folder: Path) -> dict:
    """Executed instructions of ``symbol``'s own code in ``exe`` (:func:`census_executable`), one call
    per row of ``points``, by class (module doc, step 4).

    Returns ``classes`` and ``rest`` (per call, means over the points), ``by_mnemonic`` and
    ``by_symbol`` (per call), ``body_instructions`` (per call: every instruction executed in the
    executable, which under ``--toggle-collect`` is the function and the static helpers it calls),
    ``body_total`` (the same over all calls), ``libm_instructions`` (per call, in libm.so),
    ``plt_instructions`` (per call: the PLT stubs' jumps to libm, which callgrind adds to the call
    sites' cost; the replays make them too), ``other_instructions`` (per call, any other object) and
    ``callgrind_totals`` (the dump's ``totals:`` line, all calls)."""
    points = np.ascontiguousarray(points, dtype="<f8")
    points.tofile(folder / "points.bin")
    for old in folder.glob("cg.out*"):
        old.unlink()
    subprocess.run(["valgrind", "--tool=callgrind", "--dump-instr=yes", f"--toggle-collect={symbol}",
                    f"--callgrind-out-file={folder}/cg.out", str(exe), str(len(points)), "f",
                    str(folder / "points.bin")], check=True, capture_output=True, text=True)
    costs, sites, totals = callgrind_costs(next(folder.glob("cg.out.*")))
    code = disassemble(exe)
    n = len(points)
    classes = dict.fromkeys(CLASSES, 0)
    rest = dict.fromkeys(REST, 0)
    by_mnemonic: collections.Counter = collections.Counter()
    by_symbol: collections.Counter = collections.Counter()
    libm = plt = other = body = 0
    for (obj, address), ir in costs.items():
        if obj != str(exe):
            if Path(obj).name.startswith("libm"):
                libm += ir
            else:
                other += ir
            continue
        mnemonic, operands, sym = code[address]  # a KeyError: an executed address objdump does not show
        if sym and sym.endswith("@plt"):
            plt += ir
            continue
        if (obj, address) in sites:  # callgrind adds the skipped PLT stub's jump to its call site
            plt += ir - sites[(obj, address)]
            ir = sites[(obj, address)]
        kind = classify(mnemonic, operands)
        (classes if kind in classes else rest)[kind] += ir
        by_mnemonic[mnemonic] += ir
        by_symbol[sym] += ir
        body += ir
    return {
        "classes": {k: v / n for k, v in classes.items()},
        "rest": {k: v / n for k, v in rest.items()},
        "by_mnemonic": {k: v / n for k, v in by_mnemonic.most_common()},
        "by_symbol": {k: v / n for k, v in by_symbol.most_common()},
        "body_instructions": body / n, "body_total": body, "calls": n,
        "libm_instructions": libm / n, "plt_instructions": plt / n, "other_instructions": other / n,
        "callgrind_totals": totals,
    }


def arithmetic_census(compiled_model, symbol: str, points: np.ndarray, keep: Path | None = None) -> dict:
    """:func:`census` of the model's double ``symbol`` (built from the C file that emits it, as
    :func:`bench.controller_counts.instructions` does) on ``points``. ``keep``: a folder in which the
    executable and the callgrind dump are left (for tests); else a temporary one."""
    manifest = compiled_model.manifest
    info = next(f for f in manifest["functions"]
                if (f.get("emitted_in", {}).get("double", {}).get("symbol")
                    or manifest["flavours"]["double"]["prefix"] + f["name"]) == symbol)
    source = info.get("emitted_in", {}).get("double", {}).get("file") or manifest["flavours"]["double"]["c"]
    with tempfile.TemporaryDirectory(prefix="pneupass-census-") as tmp:
        folder = Path(keep) if keep is not None else Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        exe = census_executable([compiled_model.folder / source], [compiled_model.folder], symbol,
                                info["n_in"], info["n_out"], folder)
        return census(exe, symbol, points, folder)


# ----------------------------------------------------------------------------------------------
# the throughput kernel
# ----------------------------------------------------------------------------------------------
def _spread(n: int, gaps: int, offset: int = 0) -> list[int]:
    """``n`` items over ``gaps`` gaps as evenly as possible (the remainder rotated by ``offset``)."""
    base, extra = divmod(n, gaps)
    return [base + (1 if (g + offset) % gaps < extra else 0) for g in range(gaps)]


def _chains(n: int) -> tuple[int, list[int]]:
    """A tree of ``n`` binary ops: ``k`` chains (their lengths) folded pairwise by ``k - 1`` ops."""
    if n <= 0:
        return 0, []
    k = min(CHAINS, (n + 1) // 2)
    length = n - (k - 1)
    return k, [length // k + (1 if j < length % k else 0) for j in range(k)]


def _c(x: float) -> str:
    return repr(float(x))


def _binary_tree(cls: str, n: int, carriers: int, seed: str, out: str, tag: str, operand) -> list[str]:
    """C of one class's ``n`` ops in one gap, ``carriers`` of them wrapped in ``fabs`` (logic ops),
    seeded from ``seed``, the root stored to ``out``; ``operand()`` names a fresh input value."""
    k, lengths = _chains(n)
    if k == 0:
        return []
    lines = []
    names = [f"{tag}{j}" for j in range(k)]
    budget = [carriers]

    def logic() -> bool:
        if budget[0] > 0:
            budget[0] -= 1
            return True
        return False

    def op(x: str, j: int, step: int) -> str:
        e = 1e-4 * (1 + j + CHAINS * (step % 16))  # distinct per chain, near 1, never a power of two
        c = 1.0 + e if step % 2 == 0 else 1.0 - e  # alternately above and below 1: the values stay near 1
        if cls == "add":
            d = 0.0625 + 0.01 * ((j + step) % CHAINS)  # distinct per chain at the leaves
            if logic():
                return f"fabs({x} - {_c(d + 0.5)})"
            return f"{x} + {_c(d)}" if (j + step) % 2 == 0 else f"{x} - {_c(d)}"
        if cls in ("mul", "div"):
            o = "*" if cls == "mul" else "/"
            return f"fabs({x} {o} {_c(-c)})" if logic() else f"{x} {o} {_c(c)}"
        if cls == "minmax":  # against a value of its own from the row: with a constant, gcc would
            y = operand()    # thread the comparison and fold one side (a branch instead of a minsd)
            return f"({x} < {y} ? {x} : {y})" if (j + step) % 2 == 0 else f"({x} > {y} ? {x} : {y})"
        raise ValueError(cls)

    # min/max leaves take two values of their own: two chains both from the seed would be related
    # (min(s, x) against max(s, y)), and gcc would thread the fold's comparison into branches
    first = [op(operand() if cls == "minmax" else seed, j, 0) for j in range(k)]
    lines.append("    double " + ", ".join(f"{names[j]} = {first[j]}" for j in range(k)) + ";")
    for step in range(1, max(lengths)):
        for j in range(k):
            if step < lengths[j]:
                lines.append(f"    {names[j]} = {op(names[j], j, step)};")
    live = list(names)
    while len(live) > 1:  # pairwise folds
        nxt = []
        for a, b in zip(live[::2], live[1::2]):
            if cls == "add":
                lines.append(f"    {a} = fabs({a} - {b});" if logic() else f"    {a} = {a} + {b};")
            elif cls == "mul":
                lines.append(f"    {a} = {a} * {b};")
            elif cls == "div":
                lines.append(f"    {a} = {a} / {b};")
            else:
                lines.append(f"    {a} = ({a} < {b} ? {a} : {b});")
            nxt.append(a)
        if len(live) % 2:
            nxt.append(live[-1])
        live = nxt
    lines.append(f"    {out} = {live[0]};")
    assert budget[0] == 0, (cls, n, carriers)
    return lines


def _carrier_capacity(cls: str, n: int) -> int:
    """How many of a gap's ``n`` ops of ``cls`` can carry a ``fabs`` the compiler cannot fold."""
    k, _ = _chains(n)
    if cls == "add":
        return n  # x - c and a - b: any sign
    if cls in ("mul", "div"):
        return n - max(k - 1, 0)  # x * -c, x / -c; not the folds of two fabs results
    return 0


def throughput_source(sequence: tuple[int, ...], counts: dict[str, int]
                      ) -> tuple[str, int, int, dict[str, int], np.ndarray]:
    """C of ``int pn_throughput(const double *in, double *out)``: the libm calls of ``sequence`` on
    ``in[i]`` as in :func:`replay_source`, and ``counts[c]`` ops of each class ``c`` spread over the
    gaps around them (module doc, step 4). Returns the source, the input and output widths, the
    instruction count of each class the compiled kernel must show, and the values of the inputs
    after the libm arguments (the gaps' seeds, the same in every row)."""
    n = {c: int(counts.get(c, 0)) for c in CLASSES}
    if n["blend"]:
        raise KernelMismatch(f"{n['blend']} blend instructions: no portable C makes them with the baseline flags")
    L = len(sequence)
    gaps = L + 1
    explicit_compares = max(n["compare"] - n["sqrt"], 0)  # each sqrt's errno check is a compare
    share = {c: _spread(n[c], gaps, 3 * k) for k, c in enumerate(("add", "mul", "div", "minmax", "sqrt", "convert"))}
    share["compare"] = _spread(explicit_compares, gaps, 11)
    capacity = [sum(_carrier_capacity(c, share[c][g]) for c in ("add", "mul", "div")) for g in range(gaps)]
    if n["logic"] > sum(capacity):
        raise KernelMismatch(f"{n['logic']} logic ops but only {sum(capacity)} add/mul/div ops to carry them")
    logic, left = [0] * gaps, n["logic"]
    for g, want in enumerate(_spread(n["logic"], gaps, 7)):  # even, then the remainder where there is room
        logic[g] = min(want, capacity[g])
        left -= logic[g]
    for g in range(gaps):
        extra = min(left, capacity[g] - logic[g])
        logic[g] += extra
        left -= extra
    body, n_out = [], L
    seeds: list[float] = []

    def seed() -> str:
        seeds.append(1.25 + 0.5 * ((len(seeds) * 0.6180339887498949) % 1.0))
        return f"in[{L + len(seeds) - 1}]"

    for g in range(gaps):
        block = []
        if any(share[c][g] for c in ("add", "mul", "div", "minmax", "compare")):
            block.append(f"    const double s = {seed()};")
        lg = logic[g]
        for c, tag in (("add", "a"), ("mul", "m"), ("div", "d"), ("minmax", "n")):
            carry = min(lg, _carrier_capacity(c, share[c][g]))
            lg -= carry
            if share[c][g]:
                block += _binary_tree(c, share[c][g], carry, "s", f"out[{n_out}]", tag, seed)
                n_out += 1
        for j in range(share["sqrt"][g]):  # one chain per op, each from its own seed
            block.append(f"    out[{n_out}] = sqrt({seed()});")
            n_out += 1
        for j in range(share["compare"][g]):
            block.append(f"    k += !(s >= {_c(1.0 + 0.002 * j)});")  # comisd s, [c]; adc k, 0
        for j in range(share["convert"][g]):
            block.append(f"    k += (int){seed()};")
        if block:
            body.append("  {  /* gap %d */\n%s\n  }" % (g, "\n".join(block)))
        if g < L:
            body.append(f"  out[{g}] = {RECORDED[sequence[g]]}(in[{g}]);")
    n_in = L + len(seeds)
    source = ("/* throughput kernel (bench/floor.py): libm calls and the arithmetic, no dependencies */\n"
              "#include <math.h>\n#include <string.h>\n\n"
              "int pn_throughput(const double *in, double *out);\n"
              "int pn_throughput(const double *in, double *out)\n{\n  int k = 0;\n"
              + "\n".join(body) + f"\n  memcpy(&out[{n_out}], &k, sizeof k);\n  return 0;\n}}\n")
    intended = {c: n[c] for c in CLASSES}
    intended["compare"] = explicit_compares + n["sqrt"]
    return source, max(n_in, 1), n_out + 1, intended, np.array(seeds)


def kernel_census(library: Path, symbol: str = "pn_throughput") -> dict[str, dict[str, int]]:
    """Instructions of ``symbol`` (and its ``.cold`` part) in ``library`` by class and kind of rest,
    from ``objdump -d``: the kernel is straight-line but for the errno path of each ``sqrt``."""
    classes = dict.fromkeys(CLASSES, 0)
    rest = dict.fromkeys(REST, 0)
    for mnemonic, operands, sym in disassemble(library).values():
        if sym in (symbol, f"{symbol}.cold"):
            kind = classify(mnemonic, operands)
            (classes if kind in classes else rest)[kind] += 1
    return {"classes": classes, "rest": rest}


def throughput_kernel(sequence: tuple[int, ...], counts: dict[str, int]) -> dict:
    """The kernel of ``sequence`` and ``counts`` compiled with the runtime's flags (a shared library)
    and checked against its intended counts (:class:`KernelMismatch`). Returns ``library``,
    ``source`` (the C file), ``n_in``, ``n_out``, ``seeds``, ``intended`` and ``objdump``
    (:func:`kernel_census`)."""
    from runtime.build import compile_shared

    source, n_in, n_out, intended, seeds = throughput_source(sequence, counts)
    path = Path(tempfile.mkdtemp(prefix="pneupass-floor-")) / "pn_throughput.c"
    path.write_text(source)
    lib = compile_shared([path], [], name="bench_floor_throughput")
    static = kernel_census(lib)
    wrong = {c: (static["classes"][c], intended[c]) for c in CLASSES if static["classes"][c] != intended[c]}
    if wrong:
        raise KernelMismatch(f"the compiled kernel's (objdump, intended) counts differ: {wrong} ({path})")
    return {"library": lib, "source": path, "n_in": n_in, "n_out": n_out, "seeds": seeds, "intended": intended,
            "objdump": static}


def kernel_inputs(kernel: dict, args: np.ndarray, n_libm: int) -> np.ndarray:
    """The kernel's input rows: each row's libm arguments, then the seeds."""
    rows = len(args)
    data = np.hstack([args[:, :n_libm], np.broadcast_to(kernel["seeds"], (rows, len(kernel["seeds"])))])
    return np.ascontiguousarray(data if data.shape[1] else np.zeros((rows, 1)))


def _tools() -> bool:
    return all(shutil.which(t) for t in ("valgrind", "objdump"))


def libm_floor(compiled_model, symbol: str, points: np.ndarray, n_in: int, n_out: int, harness,
               rounds: int, block_s: float, casadi_function=None, latencies: dict[str, float] | None = None,
               table_ns: float | None = None) -> dict:
    """The two floors of ``symbol`` on ``points`` (see the module doc) and the function's time beside
    them: the libm replay (``floor_ns``, ``ratio``) and the throughput kernel (``throughput_floor_ns``,
    ``throughput_ratio``; None without valgrind and objdump), timed in the same rounds. With the
    ``casadi_function`` and the measured ``latencies`` (bench/latency.py), also its latency floor on
    the same points (``latency_floor_ns``, ``latency_ratio``) and the function's time over the larger
    of the throughput and latency floors (``bound_ratio``). With ``table_ns``, the function's time on
    all ``points`` elsewhere in the same bench, the rounds time it on all of them too and a
    disagreement marks the floor ``disturbed`` (module doc, step 5)."""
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
    all_in = np.ascontiguousarray(points, dtype=float)
    out_all = np.zeros((len(all_in), n_out))
    result: dict = {}
    kernel = None
    if not _tools():
        result["throughput_status"] = "valgrind or objdump not found"
    else:
        function = arithmetic_census(compiled_model, symbol, step_in)
        try:
            kernel = throughput_kernel(sequence, {c: round(v) for c, v in function["classes"].items()})
        except KernelMismatch as exc:  # reported, not fatal to the bench (tests/test_bench.py fails on it)
            result["throughput_status"] = f"no kernel: {exc}"
            result["classes_per_call"], result["rest_per_call"] = function["classes"], function["rest"]
    if kernel is not None:
        kernel_in = kernel_inputs(kernel, args, len(sequence))
        with tempfile.TemporaryDirectory(prefix="pneupass-census-") as folder:
            exe = census_executable([kernel["source"]], [], "pn_throughput", kernel["n_in"], kernel["n_out"],
                                    Path(folder))
            executed = census(exe, "pn_throughput", kernel_in, Path(folder))
        kernel_lib = ctypes.CDLL(str(kernel["library"]))
        kernel_fn = ctypes.cast(kernel_lib.pn_throughput, ctypes.c_void_p).value
        out_kernel = np.zeros((len(rows), kernel["n_out"]))
        result.update({
            "classes_per_call": function["classes"], "rest_per_call": function["rest"],
            "by_mnemonic_per_call": function["by_mnemonic"], "by_symbol_per_call": function["by_symbol"],
            "body_instructions_per_call": function["body_instructions"],
            "libm_instructions_per_call": function["libm_instructions"],
            "plt_instructions_per_call": function["plt_instructions"],
            "kernel_classes": kernel["objdump"]["classes"],
            "kernel_executed_classes_per_call": executed["classes"],
            "kernel_executed_rest_per_call": executed["rest"],
            "kernel_body_instructions_per_call": executed["body_instructions"],
            "kernel_libm_instructions_per_call": executed["libm_instructions"],
        })

    def timed(fn, data, width, out, out_width, reps, n=None):
        return harness.pneupass_bench_loop(fn, data.ctypes.data, width, out.ctypes.data, out_width,
                                           len(rows) if n is None else n, reps) / reps

    reps = max(1, int(block_s * 1e9 / max(timed(step, step_in, n_in, out_step, n_out, 200), 1.0)))
    batches = []
    for _ in range(BATCHES):
        batch = {"step": float("inf"), "floor": float("inf"), "throughput": float("inf"),
                 **({"all_points": float("inf")} if table_ns is not None else {})}
        for _ in range(rounds):
            batch["step"] = min(batch["step"], timed(step, step_in, n_in, out_step, n_out, reps))
            if table_ns is not None:
                batch["all_points"] = min(batch["all_points"],
                                          timed(step, all_in, n_in, out_all, n_out, reps, len(all_in)))
            batch["floor"] = min(batch["floor"], timed(replay, args, n_calls_seq, out_replay, width, reps))
            if kernel is not None:
                batch["throughput"] = min(batch["throughput"], timed(kernel_fn, kernel_in, kernel["n_in"],
                                                                     out_kernel, kernel["n_out"], reps))
        batches.append(batch)
    best = {k: min(b[k] for b in batches) for k in batches[0]}  # the least over every round
    if kernel is not None:
        ratios = [b["step"] / b["throughput"] for b in batches]
        combined = best["step"] / best["throughput"]
        agreeing = sum(max(r, combined) / min(r, combined) <= DISTURBED_SPREAD for r in ratios)
        result["throughput_batches"] = [dict(b) for b in batches]
        result["throughput_ratio_spread"] = max(ratios) / min(ratios)
        result["throughput_batches_agreeing"] = agreeing
        result["disturbed"] = agreeing < 2
        if table_ns is not None:
            result["all_points_ns"], result["table_ns"] = best["all_points"], float(table_ns)
            result["table_agrees"] = (max(best["all_points"], table_ns) / min(best["all_points"], table_ns)
                                      <= DISTURBED_SPREAD)
            result["disturbed"] = result["disturbed"] or not result["table_agrees"]
    throughput = best["throughput"] if kernel is not None else None
    if kernel is not None:
        values = out_kernel[:, :-1]  # the last slot holds the compares' integer
        if not (np.all(np.isfinite(values)) and np.all((values == 0) | (np.abs(values) >= np.finfo(float).tiny))):
            result["throughput_status"] = "the kernel's values are not all finite and normal: not a floor"
            throughput = None
    by_function = collections.Counter(RECORDED[k] for k in sequence)
    if casadi_function is not None and latencies is not None:
        from .latency import latency_floor

        result.update(latency_floor(casadi_function, step_in, latencies))
        result["latency_ratio"] = best["step"] / result["latency_floor_ns"]
        if throughput:
            result["bound_ratio"] = best["step"] / max(throughput, result["latency_floor_ns"])
    return {
        "floor_ns": best["floor"], "c_ns": best["step"], "ratio": best["step"] / best["floor"],
        "libm_calls": len(sequence), "by_function": dict(sorted(by_function.items())),
        "points": len(rows), "points_total": len(calls),
        "how": "the function's libm calls (most common sequence over the points) replayed on their recorded "
               "arguments with nothing between them (bench/floor.py), against the function on the same points "
               "in the same C loop",
        "throughput_floor_ns": throughput,
        "throughput_ratio": best["step"] / throughput if throughput else None,
        **result,
        "how_throughput": "the same libm calls with the function's executed floating-point arithmetic (callgrind "
                          "--dump-instr=yes on the floor's points, each executed instruction of the function's own "
                          "code classed by its objdump mnemonic; per call, rounded) between them as independent "
                          "chains per class, nothing depending on a libm result or another gap (bench/floor.py); "
                          "the function's time over it in the same rounds",
    }
