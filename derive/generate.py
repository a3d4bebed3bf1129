"""Generate ``generated/<model>/`` from ``models/<model>.toml``.

Per model: ``<model>.c/.h`` (double), ``<model>_f32.c/.h`` (float32) and ``manifest.json``.
Output is a pure function of the model's canonical content and of the generator's sources
(``derive/*.py``), so regeneration is byte-identical. Like acados, the hashes in the manifest
decide whether a model must be regenerated. Files are written to a temporary folder and moved
into place only when all of them are complete.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import sympy as sp

from . import __version__
from .catalog import functions_for, system_description
from .emit_c import BANNER_RULE, FLAVOURS, Flavour, emit_function, emit_repeated, operation_count
from .modelfile import Model, load_model

DERIVE_DIR = Path(__file__).resolve().parent
PROJECT_ROOT = DERIVE_DIR.parent
MODELS_DIR = PROJECT_ROOT / "models"
GENERATED_DIR = PROJECT_ROOT / "generated"


_SOURCES_CACHE: dict[tuple, list[Path]] = {}


def generator_sources() -> list[Path]:
    """The ``derive/*.py`` files generation depends on: this module, the catalog and, transitively,
    every ``derive`` module they import (found from the import statements, so the set does not
    depend on what else a process happened to import). Parsed once per state of derive/ (names,
    sizes, modification times): a no-change ``pneupass generate`` asks for it once per model."""
    import ast

    key = tuple((p.name, p.stat().st_size, p.stat().st_mtime_ns) for p in sorted(DERIVE_DIR.glob("*.py")))
    if key in _SOURCES_CACHE:
        return list(_SOURCES_CACHE[key])
    todo, seen = ["generate", "catalog", "__init__"], set()
    while todo:
        name = todo.pop()
        path = DERIVE_DIR / f"{name}.py"
        if name in seen or not path.exists():
            continue
        seen.add(name)
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                todo.extend([node.module] if node.module else [a.name for a in node.names])
    _SOURCES_CACHE.clear()
    _SOURCES_CACHE[key] = out = sorted(DERIVE_DIR / f"{n}.py" for n in seen)
    return list(out)


def generator_hash() -> str:
    """SHA-256 over :func:`generator_sources` and the versions of the libraries the generator runs on."""
    h = hashlib.sha256()
    h.update(f"pneupass {__version__} sympy {sp.__version__} casadi {ca.__version__}\n".encode())
    for path in generator_sources():
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def model_paths(names: list[str] | None = None) -> list[Path]:
    """Model files by name (``hpa_iso``) or path; all of ``models/`` when ``names`` is empty."""
    if not names:
        return sorted(MODELS_DIR.glob("*.toml"))
    out = []
    for n in names:
        p = Path(n)
        if p.suffix != ".toml":
            p = MODELS_DIR / f"{n}.toml"
        out.append(p)
    return out


def _banner(model: Model, flavour: Flavour, ghash: str, counts: list[tuple[str, int]], what: str) -> str:
    listing = "\n".join(f" *   {name:<28s} {n:6d}" for name, n in counts)
    return (
        f"{BANNER_RULE}\n"
        f"/* GENERATED FILE - DO NOT EDIT. {what} of model '{model.name}' ({flavour.real}).\n"
        f" * Made by pneupass {__version__} (sympy {sp.__version__}, casadi {ca.__version__}) from\n"
        f" * models/{model.path.name}; edit that file or derive/ and run `make generate`.\n"
        f" * model hash:     {model.hash}\n"
        f" * generator hash: {ghash}\n"
        f" * Arithmetic operations per function:\n{listing}\n"
        f" */\n{BANNER_RULE}\n"
    )


# Every NaN/Inf guard of the controllers (bad measurements, corrupted state) is a comparison that
# -ffast-math or -ffinite-math-only lets the compiler assume true: refuse to build under them.
FINITE_MATH_GUARD = (
    "#if defined(__FAST_MATH__) || (defined(__FINITE_MATH_ONLY__) && __FINITE_MATH_ONLY__)\n"
    "#error \"pneupass: -ffast-math and -ffinite-math-only remove this code's NaN and Inf guards; "
    "build it without them (docs/embedding.md)\"\n"
    "#endif\n"
)


def _port_comment(ports) -> str:
    return ", ".join(f"{p.name}[{p.size}] ({p.unit})" if p.size > 1 else f"{p.name} ({p.unit})" for p in ports)


def _header_lines(spec, c_name: str, real: str, comment: str, n_work: int) -> str:
    macro = c_name.upper()
    n_in = sum(p.size for p in spec.inputs)
    n_out = sum(p.size for p in spec.outputs)
    lines = [comment,
             f"#define {macro}_N_IN {n_in}",
             f"#define {macro}_N_OUT {n_out}",
             f"#define {macro}_N_WORK {n_work}  /* scalar temporaries on the stack */"]
    for kind, ports in (("IN", spec.inputs), ("OUT", spec.outputs)):
        off = 0
        for p in ports:
            lines.append(f"#define {macro}_{kind}_{p.name.upper()} {off}")
            for k, element in enumerate(p.elements):
                lines.append(f"#define {macro}_{kind}_{p.name.upper()}_{element.upper()} {off + k}")
            off += p.size
    lines.append(f"int {c_name}(const {real} *in, {real} *out);")
    return "\n".join(lines)


def _ports_json(ports) -> list[dict]:
    out, offset = [], 0
    for p in ports:
        out.append(p.as_json(offset))
        offset += p.size
    return out


def translation_units(model: Model, specs) -> list[tuple[str, Flavour, list]]:
    """``(file base, flavour, specs)``: embedded functions in both flavours, host-only ones in
    ``<model>_sim`` (double), so a firmware build never carries a plant model."""
    embedded = [s for s in specs if not s.host_only]
    host = [s for s in specs if s.host_only]
    units = [(f"{model.name}{fl.suffix}", fl, embedded) for fl in FLAVOURS]
    if host:
        units.append((f"{model.name}_sim", FLAVOURS[0], host))
    return units


def render(model: Model) -> dict[str, bytes]:
    """All files of ``generated/<model>/`` as bytes, keyed by file name."""
    ghash = generator_hash()
    specs = functions_for(model)
    built = {spec.name: (spec.step_function() if spec.repeat > 1 else spec.casadi_function()) for spec in specs}
    finishes = {spec.name: spec.finish_function() for spec in specs if spec.repeat > 1}
    files: dict[str, bytes] = {}
    entries: dict[str, dict] = {}
    sources: dict[str, list[str]] = {}
    for base, flavour, unit_specs in translation_units(model, specs):
        guard = f"PNEUPASS_{base.upper()}_H"
        bodies, counts, header_parts = [], [], []
        helpers: dict[str, str] = {}  # static functions the unit's functions call, placed first
        for spec in unit_specs:
            f = built[spec.name]
            c_name = f"{base}_{spec.name}"
            ops = operation_count(f)
            if spec.repeat > 1:
                tail = operation_count(finishes[spec.name])
                ops = {k: v * spec.repeat + tail[k] for k, v in ops.items()}
            ops_comment = ", ".join(f"{k} {v}" for k, v in ops.items() if v and k != "total")
            repeat_note = (f" ({spec.repeat} steps of {operation_count(f)['total']} in a loop)"
                           if spec.repeat > 1 else "")
            comment = (f"/* {c_name}: {spec.doc}. {spec.source}\n"
                       f" *   in:  {_port_comment(spec.inputs)}\n"
                       f" *   out: {_port_comment(spec.outputs)}\n"
                       f" *   operations: {ops['total']}{repeat_note} ({ops_comment}) */")
            if spec.repeat > 1:
                emitted = emit_repeated(f, finishes[spec.name], c_name, flavour, comment, spec.repeat)
            else:
                emitted = emit_function(f, c_name, flavour, comment, prefix=f"{base}_")
            for name, text in emitted.helpers.items():
                if helpers.setdefault(name, text) != text:
                    raise RuntimeError(f"{base}: two different bodies for the helper {name}")
            bodies.append(emitted.body)
            counts.append((spec.name, ops["total"]))
            header_parts.append(_header_lines(spec, c_name, flavour.real, comment, emitted.n_work))
            entry = entries.setdefault(spec.name, {
                "name": spec.name, "doc": spec.doc, "source": spec.source,
                "inputs": _ports_json(spec.inputs), "outputs": _ports_json(spec.outputs),
                "n_in": sum(p.size for p in spec.inputs), "n_out": sum(p.size for p in spec.outputs),
                "n_work": emitted.n_work, "operations": ops, "repeat": spec.repeat, "emitted_in": {},
            })
            entry["emitted_in"][flavour.real] = {"file": f"{base}.c", "symbol": c_name,
                                                 **({"helpers": sorted(emitted.helpers)} if emitted.helpers else {})}
            unit_files = sources.setdefault(flavour.real, [])
            if f"{base}.c" not in unit_files:
                unit_files.append(f"{base}.c")
        what = "simulation-only C" if base.endswith("_sim") else "C"
        c_text = (_banner(model, flavour, ghash, counts, f"{what} source") + FINITE_MATH_GUARD
                  + f'#include <math.h>\n#include "{base}.h"\n\n' + "\n".join(list(helpers.values()) + bodies))
        h_text = (_banner(model, flavour, ghash, counts, f"{what} header")
                  + f"#ifndef {guard}\n#define {guard}\n\n#ifdef __cplusplus\nextern \"C\" {{\n#endif\n\n"
                  + f'#define {base.upper()}_MODEL_HASH "{model.hash}"\n\n'
                  + "\n\n".join(header_parts)
                  + f"\n\n#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {guard} */\n")
        files[f"{base}.c"] = c_text.encode()
        files[f"{base}.h"] = h_text.encode()
    manifest = {
        "model": model.name,
        "model_file": f"models/{model.path.name}",
        "model_hash": model.hash,
        "generator_hash": ghash,
        "generator": f"pneupass {__version__}",
        "sympy": sp.__version__,
        "casadi": ca.__version__,
        "design_process": model.design_process,
        "family": model.family,
        # the embedded translation units (what a firmware compiles), by flavour
        "flavours": {fl.real: {"c": f"{model.name}{fl.suffix}.c", "h": f"{model.name}{fl.suffix}.h",
                               "prefix": f"{model.name}{fl.suffix}_"} for fl in FLAVOURS},
        # every source the host runtime compiles, by flavour (adds <model>_sim.c to double)
        "sources": sources,
        "files": {name: hashlib.sha256(data).hexdigest() for name, data in sorted(files.items())},
        "functions": list(entries.values()),
        # components and what the runtime needs to run a scenario on this system (derive/catalog.py)
        "system": system_description(model),
    }
    files["manifest.json"] = (json.dumps(manifest, indent=2, sort_keys=False) + "\n").encode()
    return files


def is_current(model: Model, outdir: Path) -> bool:
    """True when ``outdir`` holds files generated from this model content by this generator."""
    try:
        manifest = json.loads((outdir / "manifest.json").read_text())
    except (OSError, ValueError):
        return False
    if manifest.get("model_hash") != model.hash or manifest.get("generator_hash") != generator_hash():
        return False
    for name, digest in manifest.get("files", {}).items():
        try:
            if hashlib.sha256((outdir / name).read_bytes()).hexdigest() != digest:
                return False
        except OSError:
            return False
    return True


def write_atomically(files: dict[str, bytes], outdir: Path) -> None:
    """Replace ``outdir`` by exactly ``files``; an interrupted run leaves the old folder intact."""
    outdir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{outdir.name}.", dir=outdir.parent))
    try:
        for name, data in files.items():
            (tmp / name).write_bytes(data)
        old = outdir.with_name(f".{outdir.name}.old")
        if old.exists():
            shutil.rmtree(old)
        if outdir.exists():
            os.replace(outdir, old)
        os.replace(tmp, outdir)
        if old.exists():
            shutil.rmtree(old)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)


def _render_one(path: Path) -> tuple[str, dict[str, bytes], float]:
    t0 = time.perf_counter()
    model = load_model(path)
    return model.name, render(model), time.perf_counter() - t0


def _render_cost(model: Model) -> int:
    """Rough rendering time rank, the slowest first so the pool's last model is a short one (a leg's
    sympy Lagrangian takes ~25 s, a teleoperator ~10 s, an amplifier ~8 s)."""
    return {"leg": 0, "teleoperation": 1}.get(model.family, 2)


def generate(names: list[str] | None = None, outroot: Path = GENERATED_DIR, force: bool = False,
             log=sys.stderr, jobs: int | None = None) -> list[tuple[str, str, float]]:
    """Regenerate the named models (all by default) whose hash changed; return (model, action, seconds).

    Every model file is validated before anything is written. Stale models are rendered in ``jobs``
    processes (default: one per core), each written (atomically) as soon as it is done.
    """
    models = [(p, load_model(p)) for p in model_paths(names)]
    done, stale = [], []
    for path, model in models:
        t0 = time.perf_counter()
        if not force and is_current(model, Path(outroot) / model.name):
            done.append((model.name, "up to date", time.perf_counter() - t0))
            print(f"pneupass: {model.name}: up to date (model {model.short_hash()})", file=log)
        else:
            stale.append((path, model))
    stale.sort(key=lambda pm: _render_cost(pm[1]))
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(stale) or 1))

    def written(name: str, files: dict[str, bytes], seconds: float) -> None:
        outdir = Path(outroot) / name
        write_atomically(files, outdir)
        done.append((name, "generated", seconds))
        print(f"pneupass: {name}: generated in {seconds:.1f} s -> {outdir}", file=log, flush=True)

    if jobs == 1:
        for path, model in stale:
            print(f"pneupass: {model.name}: generating ...", file=log, flush=True)
            written(*_render_one(path))
        return done
    from concurrent.futures import ProcessPoolExecutor, as_completed

    print(f"pneupass: generating {', '.join(m.name for _, m in stale)} in {jobs} processes ...", file=log, flush=True)
    with ProcessPoolExecutor(jobs) as pool:
        futures = [pool.submit(_render_one, path) for path, _ in stale]
        try:
            for future in as_completed(futures):
                written(*future.result())
        except BaseException:  # a failed render (or Ctrl-C): the models not yet started are not rendered
            for f in futures:
                f.cancel()
            raise
    return done


def _check_one(path: Path, outroot: Path) -> tuple[str, list[str]]:
    """One model regenerated in memory: its name and the committed files that differ."""
    model = load_model(path)
    fresh = render(model)
    committed = Path(outroot) / model.name
    have = {p.name for p in committed.glob("*")} if committed.exists() else set()
    differ = []
    for name in sorted(set(fresh) | have):
        target = committed / name
        if name not in fresh:
            differ.append(f"{target} (not produced by the generator)")
        elif not target.exists():
            differ.append(f"{target} (missing)")
        elif target.read_bytes() != fresh[name]:
            differ.append(f"{target} (differs)")
    return model.name, differ


def check(names: list[str] | None = None, outroot: Path = GENERATED_DIR, log=sys.stderr,
          jobs: int | None = None) -> list[str]:
    """Regenerate in memory; return the committed files that differ (empty if none).

    Models are rendered in ``jobs`` processes (default: one per core), as each is independent;
    every model file is validated first, so a bad one fails before any rendering."""
    paths = model_paths(names)
    costs = {p: _render_cost(load_model(p)) for p in paths}
    paths.sort(key=costs.get)  # the slowest first (the results are printed in this order)
    jobs = max(1, min(jobs or os.cpu_count() or 1, len(paths)))
    if jobs == 1:
        results = [_check_one(p, outroot) for p in paths]
    else:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(jobs) as pool:
            results = list(pool.map(_check_one, paths, [outroot] * len(paths)))
    differ = []
    for name, files in results:
        differ += files
        print(f"pneupass: checked {name}", file=log)
    return differ
