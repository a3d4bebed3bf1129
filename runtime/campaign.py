"""Campaigns: randomised closed-loop studies of a generated system, on Dask (``pneupass campaign``).

A campaign spec (``campaigns/*.toml``, docs/campaigns.md) names a model, a seed, a number of runs
and, for any dotted scenario key, a fixed value or a distribution::

    model = "hpa_iso"
    seed = 16
    runs = 10000
    kind = { choice = ["free", "wall", "resist", "release"] }    # runtime.scenarios.random_scenario kinds
    [run]
    duration = 4.0                                               # fixed: the same in every run
    [controller]
    rho = { uniform = [1.0, 8.0] }
    Mv = { log_uniform = [0.1, 10.0], p = 0.5 }                  # set in half the runs, else as sampled by kind
    [environment.load.wall]
    stiffness = { choice = [1e3, 1e8], kinds = ["wall"] }        # only in runs of these kinds

Run ``i`` is a pure function of ``(seed, i)``: its generator ``numpy.random.default_rng([seed, i])``
draws the kind and then every distribution in file order (each draws whether or not it applies,
so one key's ``p`` does not shift the others); ``random_scenario(default_rng([seed, i, 1]), model,
kind)`` (or the ``base`` scenario file) gives the scenario, and the fixed and sampled keys are
applied to it as ``--set`` overrides, validated like a file. A run the validation rejects is a
row with its message in ``rejected``; an accepted one is simulated (runtime.simulate) and its row
has every scalar metric.

Runs go to a ``dask.distributed`` LocalCluster (2 single-threaded worker processes by default), to
an existing scheduler (``--scheduler tcp://HOST:PORT``) or run in this process (``--scheduler
none``). Rows are written as they come back, in Parquet parts under ``OUT/parts/`` (each written
to a temporary name and renamed, so a killed campaign leaves only whole parts); a rerun of the
same command skips the indices already in the table and, when every run is in, merges the parts
into ``OUT/runs.parquet`` sorted by index. Then ``OUT/summary.json`` (also the command's last
stdout line) and figures in ``OUT/figures/``: histograms of the certificate and the RMS errors,
and the worst runs re-simulated and plotted with :func:`runtime.simulate.plot`.

Like the rest of the runtime this module imports neither sympy, casadi nor derive/.
"""
from __future__ import annotations

import copy
import json
import math
import os
import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fileschema import Field, FileError, canonical_hash, read_toml

from .paths import GENERATED_DIR, PROJECT_ROOT
from .scenarios import (RANDOM_KINDS, SCHEMA, ScenarioError, apply_overrides, manifest_fields, random_scenario,
                        read_manifest, resolve_path, scenario_from_dict)


class CampaignError(FileError):
    """A campaign spec is invalid (the message names the file, the key, the value and the allowed
    range), or a campaign folder belongs to another campaign."""


DISTRIBUTIONS = ("uniform", "log_uniform", "choice")
DIST_OPTIONS = ("weights", "p", "kinds")
SCENARIO_SECTIONS = ("run", "human", "environment", "initial", "controller", "plant")
TOP_FIELDS = (
    Field("model", str, "", "generated model the runs use (default: the base scenario's)"),
    Field("description", str, "", "one line saying what the campaign studies"),
    Field("seed", int, "1", "campaign seed: run i is a function of (seed, i)", low=0),
    Field("runs", int, "1", "number of runs (pneupass campaign --runs overrides it)", low=1),
    Field("base", str, "", "a scenario file (path or name in scenarios/) every run starts from, instead of "
          "random_scenario"),
    Field("flavour", str, "", "controller build: double, or float32 (the firmware's code; runtime.simulate's "
          "flavour)", choices=("double", "float32")),
)
PERCENTILES = (0, 1, 5, 50, 95, 99, 100)
RMS = ("rms_velocity_error", "rms_position_error", "rms_force_error")
# columns that depend on where and when a run ran, not on (seed, i)
VOLATILE = ("wall_seconds", "realtime_factor", "wall_time", "worker", "invocation")


# ---------------------------------------------------------------------------------------------
# the spec

@dataclass
class Distribution:
    """One sampled key: ``uniform = [a, b]``, ``log_uniform = [a, b]`` (a > 0) or ``choice = [...]``
    (optional ``weights``); applied with probability ``p`` and only in runs of ``kinds``."""

    key: str
    kind: str
    values: list
    weights: list[float] | None = None
    p: float = 1.0
    kinds: tuple[str, ...] = ()

    def draw(self, rng: np.random.Generator) -> Any:
        """The value (always drawn, for a stable stream), or None when ``p`` says not to apply it."""
        apply = rng.random() < self.p
        if self.kind == "uniform":
            value = float(rng.uniform(self.values[0], self.values[1]))
        elif self.kind == "log_uniform":
            value = float(math.exp(rng.uniform(math.log(self.values[0]), math.log(self.values[1]))))
        else:
            value = self.values[int(rng.choice(len(self.values), p=self.weights))]
        return value if apply or self.p >= 1.0 else None


@dataclass
class Campaign:
    """A validated campaign spec."""

    path: str
    model: str
    description: str
    seed: int
    runs: int
    kind: Distribution | str | None  # a random_scenario kind, a choice of kinds, or None with a base
    base: str | None
    fixed: dict[str, Any]  # dotted scenario key -> value, applied to every run
    distributions: list[Distribution]
    spec_hash: str  # of the spec content without `runs` (a resumed campaign must have the same)
    fields: dict[str, Field] = field(default_factory=dict, repr=False)
    flavour: str = "double"

    def simulate_options(self) -> dict[str, Any]:
        """runtime.simulate keywords (flavour only when not the default)."""
        return {} if self.flavour == "double" else {"flavour": self.flavour}

    @property
    def name(self) -> str:
        return Path(self.path).stem

    def sampled_keys(self) -> list[str]:
        return [d.key for d in self.distributions]


def scenario_fields(model: str, generated_dir: Path = GENERATED_DIR) -> dict[str, Field]:
    """Every dotted scenario key of ``model`` with its Field (runtime.scenarios.SCHEMA and the
    manifest's ``controller_keys``, ``plant_keys``, ``initial_keys`` and ports)."""
    system = read_manifest(model, generated_dir).get("system", {})
    out: dict[str, Field] = {}

    def add(prefix, fields):
        for f in fields:
            out[f"{prefix}.{f.key}"] = f

    add("run", SCHEMA["run"])
    add("human", SCHEMA["human"])
    add("human.intent", SCHEMA["intent"])
    for port in system.get("ports", {}):
        add(f"environment.{port}.wall", SCHEMA["wall"])
        add(f"environment.{port}.release", SCHEMA["release"])
    add("initial", manifest_fields(system.get("initial_keys", [])))
    add("controller", manifest_fields(system.get("controller_keys", [])))
    add("plant", manifest_fields(system.get("plant_keys", [])) + SCHEMA["sensors"])
    return out


def _fail(where: str, key: str, value, rule: str):
    raise CampaignError(f"{where}: {key} = {value!r}: {rule}")


def _flatten(table: dict, prefix: str, out: dict) -> None:
    for k, v in table.items():
        key = f"{prefix}.{k}"
        if isinstance(v, dict) and not any(d in v for d in DISTRIBUTIONS):
            _flatten(v, key, out)
        else:
            out[key] = v


def _unknown_key(where: str, key: str, fields: dict[str, Field]) -> None:
    section = key.rsplit(".", 1)[0]
    siblings = sorted(k.rsplit(".", 1)[1] for k in fields if k.rsplit(".", 1)[0] == section)
    if siblings:
        raise CampaignError(f"{where}: unknown key {key}; allowed keys in [{section}]: " + ", ".join(siblings))
    sections = sorted({k.rsplit(".", 1)[0] for k in fields})
    raise CampaignError(f"{where}: unknown key {key}; allowed sections: " + ", ".join(f"[{s}]" for s in sections))


def _distribution(where: str, key: str, spec: dict, f: Field | None, kinds_allowed: tuple[str, ...]) -> Distribution:
    given = [d for d in DISTRIBUTIONS if d in spec]
    extra = sorted(set(spec) - set(DISTRIBUTIONS) - set(DIST_OPTIONS))
    if extra:
        raise CampaignError(f"{where}: unknown key {key}.{extra[0]}; a distribution has one of "
                            + ", ".join(DISTRIBUTIONS) + " and optionally " + ", ".join(DIST_OPTIONS))
    if len(given) != 1:
        _fail(where, key, spec, "allowed: a table with exactly one of " + ", ".join(DISTRIBUTIONS))
    kind = given[0]
    values = spec[kind]
    if kind in ("uniform", "log_uniform"):
        if f is not None and f.kind is not float:
            _fail(where, f"{key}.{kind}", values, f"allowed: a choice (the key takes {f.describe_range()}, "
                  "not a continuous value)")
        if not isinstance(values, list) or len(values) != 2:
            _fail(where, f"{key}.{kind}", values, "allowed: [low, high], two numbers")
        checker = f or Field(key, float, "", "")
        lo, hi = (checker.check(v, f"{where}: {key}.{kind}[{i}]") for i, v in enumerate(values))
        if lo > hi:
            _fail(where, f"{key}.{kind}", values, "allowed: [low, high] with low <= high")
        if kind == "log_uniform" and lo <= 0:
            _fail(where, f"{key}.{kind}[0]", values[0], "allowed range (0, inf): log_uniform needs low > 0")
        values = [lo, hi]
    else:
        if not isinstance(values, list) or not values:
            _fail(where, f"{key}.choice", values, "allowed: a non-empty list of values")
        checked = []
        for i, v in enumerate(values):
            if f is not None:
                checked.append(f.check(v, f"{where}: {key}.choice[{i}]"))
            elif isinstance(v, str) and (not kinds_allowed or v in kinds_allowed):
                checked.append(v)
            else:
                _fail(where, f"{key}.choice[{i}]", v, "allowed: one of " + ", ".join(repr(k) for k in kinds_allowed))
        values = checked
    weights = spec.get("weights")
    if weights is not None:
        if kind != "choice":
            _fail(where, f"{key}.weights", weights, "allowed only with choice")
        wf = Field("weights", float, "1", "", low=0.0)
        if not isinstance(weights, list) or len(weights) != len(values):
            _fail(where, f"{key}.weights", weights, f"allowed: a list of {len(values)} numbers >= 0 (one per choice)")
        weights = [wf.check(w, f"{where}: {key}.weights[{i}]") for i, w in enumerate(weights)]
        total = sum(weights)
        if total <= 0:
            _fail(where, f"{key}.weights", spec["weights"], "allowed: numbers >= 0 with a positive sum")
        weights = [w / total for w in weights]
    p = Field("p", float, "1", "", low=0.0, high=1.0).check(spec["p"], f"{where}: {key}.p") if "p" in spec else 1.0
    kinds = spec.get("kinds", [])
    if kinds:
        if not kinds_allowed:
            _fail(where, f"{key}.kinds", kinds, "allowed only for random_scenario runs (without base)")
        if not isinstance(kinds, list) or any(k not in kinds_allowed for k in kinds):
            _fail(where, f"{key}.kinds", kinds, "allowed: a list of " + ", ".join(repr(k) for k in kinds_allowed))
    return Distribution(key, kind, values, weights, p, tuple(kinds))


def load_campaign(path: str | Path, model: str | None = None, generated_dir: Path = GENERATED_DIR,
                  flavour: str | None = None) -> Campaign:
    """Read and validate a campaign spec; ``model`` replaces the spec's (a family spec on another
    model of the family), ``flavour`` its controller build (part of the spec's hash, so a table of
    the other build is never resumed). Raises :class:`CampaignError` with one message."""
    where = str(path)
    raw = read_toml(path, error=CampaignError)
    if flavour is not None and isinstance(raw, dict) and flavour != raw.get("flavour", "double"):
        raw = {**raw, "flavour": flavour}
    return campaign_from_dict(raw, where, model, generated_dir)


def campaign_from_dict(raw: dict, where: str, model: str | None = None,
                       generated_dir: Path = GENERATED_DIR) -> Campaign:
    """Validate parsed spec content (see :func:`load_campaign`)."""
    try:
        return _campaign_from_dict(raw, where, model, generated_dir)
    except CampaignError:
        raise
    except FileError as exc:  # a Field's check: the same message, as a CampaignError
        raise CampaignError(str(exc)) from None


def _campaign_from_dict(raw: dict, where: str, model: str | None, generated_dir: Path) -> Campaign:
    if not isinstance(raw, dict):
        raise CampaignError(f"{where}: expected a table of keys and sections")
    allowed = [f.key for f in TOP_FIELDS] + ["kind"]
    unknown = sorted(set(raw) - set(allowed) - set(SCENARIO_SECTIONS))
    if unknown:
        raise CampaignError(f"{where}: unknown key {unknown[0]}; allowed: " + ", ".join(allowed) + ", "
                            + ", ".join(f"[{s}]" for s in SCENARIO_SECTIONS))
    top = {}
    for f in TOP_FIELDS:
        if f.key in raw:
            top[f.key] = f.check(raw[f.key], f"{where}: {f.key}")
        elif f.key in ("seed", "runs"):
            raise CampaignError(f"{where}: {f.key} is missing ({f.doc}; allowed {f.describe_range()})")
    base = top.get("base")
    if base is not None:
        try:
            base_path = resolve_path(base)
            base_raw = read_toml(base_path, error=CampaignError)
        except ScenarioError as exc:
            raise CampaignError(f"{where}: base = {base!r}: {exc}") from None
        base_model = base_raw.get("model")
        if model is None and "model" in top and top["model"] != base_model:
            _fail(where, "model", top["model"], f"allowed: the base scenario's model {base_model!r} (or leave it out)")
        base = str(base_path)
    name = model or top.get("model") or (base_raw.get("model") if base else None)
    if not name:
        raise CampaignError(f"{where}: model is missing (generated model the runs use)")
    manifest = read_manifest(name, generated_dir)
    if not manifest.get("system"):
        have = sorted(p.parent.name for p in Path(generated_dir).glob("*/manifest.json"))
        _fail(where, "model", name, "allowed: one of " + ", ".join(have) + " (generated models)")
    if base and name != base_raw.get("model"):
        _fail(where, "model", name, f"allowed: the base scenario's model {base_raw.get('model')!r}")
    kinds_allowed = () if base else RANDOM_KINDS
    kind: Distribution | str | None = None
    if "kind" in raw:
        if base:
            _fail(where, "kind", raw["kind"], "allowed only without base (the runs start from the base scenario)")
        k = raw["kind"]
        if isinstance(k, dict):
            kind = _distribution(where, "kind", k, None, RANDOM_KINDS)
            if kind.kind != "choice" or kind.kinds or kind.p != 1.0:
                _fail(where, "kind", k, "allowed: a kind or { choice = [kinds], weights = [...] }")
        elif isinstance(k, str) and k in RANDOM_KINDS:
            kind = k
        else:
            _fail(where, "kind", k, "allowed: one of " + ", ".join(repr(r) for r in RANDOM_KINDS)
                  + " or { choice = [...] }")
    elif not base:
        kind = Distribution("kind", "choice", list(RANDOM_KINDS))
    fields = scenario_fields(name, generated_dir)
    flat: dict[str, Any] = {}
    for section in (s for s in raw if s in SCENARIO_SECTIONS):  # in file order
        if not isinstance(raw[section], dict):
            _fail(where, section, raw[section], "allowed: a table of scenario keys")
        _flatten(raw[section], section, flat)
    fixed, dists = {}, []
    for key, value in flat.items():
        f = fields.get(key)
        if f is None:
            _unknown_key(where, key, fields)
        if isinstance(value, dict):
            dists.append(_distribution(where, key, value, f, kinds_allowed))
        else:
            fixed[key] = f.check(value, f"{where}: {key}")
    content = {k: v for k, v in raw.items() if k != "runs"}
    if model:
        content["model"] = model
    return Campaign(path=where, model=name, description=top.get("description", ""), seed=top["seed"],
                    runs=top["runs"], kind=kind, base=base, fixed=fixed, distributions=dists,
                    spec_hash=canonical_hash(content), fields=fields, flavour=top.get("flavour", "double"))


# ---------------------------------------------------------------------------------------------
# one run

def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return repr(float(value))


def sample(campaign: Campaign, index: int) -> tuple[str | None, dict[str, Any]]:
    """The kind and the sampled values (None: not applied) of run ``index``."""
    rng = np.random.default_rng([campaign.seed, index])
    if isinstance(campaign.kind, Distribution):
        kind = campaign.kind.draw(rng)
    else:
        kind = campaign.kind
    values = {}
    for d in campaign.distributions:
        v = d.draw(rng)
        values[d.key] = v if (not d.kinds or kind in d.kinds) else None
    return kind, values


def build_scenario(campaign: Campaign, index: int):
    """``(scenario, kind, sampled)`` of run ``index``; raises ScenarioError if validation rejects it
    (with ``.kind``, ``.sampled`` and ``.seed`` set on the exception)."""
    kind, values = sample(campaign, index)
    overrides = [f"{k}={_toml(v)}" for k, v in campaign.fixed.items()]
    overrides += [f"{k}={_toml(v)}" for k, v in values.items() if v is not None]
    where = f"{campaign.name} run {index}"
    seed = None
    try:
        if campaign.base:
            raw = read_toml(campaign.base, error=ScenarioError)
        else:
            sc0 = random_scenario(np.random.default_rng([campaign.seed, index, 1]), campaign.model, kind)
            raw = {"model": sc0.model, "description": f"{campaign.name} run {index}: random {kind} scenario",
                   **copy.deepcopy(sc0.data)}
        raw = apply_overrides(raw, overrides, where)
        run = raw.get("run")
        seed = run.get("seed", 0) if isinstance(run, dict) else None
        scenario = scenario_from_dict(raw, where, note=None)
    except ScenarioError as exc:
        exc.kind, exc.sampled, exc.seed = kind, values, seed if isinstance(seed, int) else None
        raise
    return scenario, kind, values


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return f"local-{os.getpid()}"


def run_one(campaign: Campaign, index: int, invocation: str = "") -> dict[str, Any]:
    """One run as a table row (see :func:`schema`)."""
    from .simulate import simulate

    t0 = time.perf_counter()
    row: dict[str, Any] = {"index": index, "invocation": invocation, "worker": _worker_name(),
                           "rejected": None, "error": None}
    try:
        scenario, kind, values = build_scenario(campaign, index)
    except ScenarioError as exc:
        row.update(kind=getattr(exc, "kind", None), seed=getattr(exc, "seed", None), rejected=str(exc))
        row.update({f"sample.{k}": v for k, v in getattr(exc, "sampled", {}).items()})
        row["wall_time"] = time.perf_counter() - t0
        return row
    row.update(kind=kind, seed=scenario.seed)
    row.update({f"sample.{k}": v for k, v in values.items()})
    try:
        result = simulate(scenario, progress=False, **campaign.simulate_options())
    except ScenarioError as exc:
        row["rejected"] = str(exc)
    except Exception as exc:  # a crash of one run is a row, not the end of the campaign
        row["error"] = f"{type(exc).__name__}: {exc}"
    else:
        row.update(flatten_metrics(result.metrics, scenario.system))
    row["wall_time"] = time.perf_counter() - t0
    return row


def run_chunk(campaign: Campaign, indices: list[int], invocation: str = "") -> list[dict[str, Any]]:
    """The rows of ``indices`` (one Dask task)."""
    return [run_one(campaign, i, invocation) for i in indices]


def flatten_metrics(metrics: dict, system: dict) -> dict[str, Any]:
    """Scalar metrics as they are; per-component dicts as ``name.component``; status bit counts as
    ``status.<bit name>`` (0 when the bit never was set)."""
    out: dict[str, Any] = {}
    names = {str(v): k for k, v in system.get("status_bits", {}).items()}
    for key, value in metrics.items():
        if key == "status_steps":
            for bit_name in names.values():
                out[f"status.{bit_name}"] = 0
            for bit, count in value.items():
                out[f"status.{names.get(bit, bit)}"] = int(count)
        elif isinstance(value, dict):
            for comp, v in value.items():
                out[f"{key}.{comp}"] = v
        elif isinstance(value, (int, float)) or value is None:
            out[key] = value
    return out


# ---------------------------------------------------------------------------------------------
# the table

def schema(campaign: Campaign):
    """The Parquet schema of a campaign's rows (the same for every part)."""
    import pyarrow as pa

    from .simulate import METRIC_KEYS

    system = read_manifest(campaign.model).get("system", {})
    kinds = {float: pa.float64(), int: pa.int64(), str: pa.string(), bool: pa.bool_()}
    cols = [("index", pa.int64()), ("kind", pa.string()), ("seed", pa.int64())]
    for d in campaign.distributions:
        f = campaign.fields.get(d.key)
        cols.append((f"sample.{d.key}", kinds[f.kind] if f else pa.string()))
    pairs = [p["name"] for p in system.get("coordination", [])]
    per = {"rms_velocity_errors": pairs, "rms_position_errors": pairs,
           "rms_force_errors": [p["name"] for p in system.get("force_scaling", [])],
           "max_wall_penetrations": list(system.get("ports", {}))}
    for key in METRIC_KEYS:
        if key in per:
            cols += [(f"{key}.{c}", pa.float64()) for c in per[key]]
        else:
            cols.append((key, pa.int64() if key in ("nan_count", "steps") else pa.float64()))
    cols.append(("duration", pa.float64()))
    cols += [(f"status.{name}", pa.int64()) for name in system.get("status_bits", {})]
    cols += [("rejected", pa.string()), ("error", pa.string()), ("wall_time", pa.float64()),
             ("worker", pa.string()), ("invocation", pa.string())]
    return pa.schema(cols)


class TableWriter:
    """Rows to Parquet parts under ``folder``: a part per ``batch`` rows (or every ``seconds``),
    each written to ``*.tmp`` and renamed, so a killed campaign leaves only whole parts."""

    def __init__(self, folder: Path, schema, batch: int = 100, seconds: float = 10.0, tag: str = ""):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.schema = schema
        self.batch, self.seconds, self.tag = batch, seconds, tag
        self.rows: list[dict] = []
        self.count = 0
        self.last = time.monotonic()

    def add(self, rows: list[dict]) -> None:
        self.rows += rows
        if len(self.rows) >= self.batch or time.monotonic() - self.last >= self.seconds:
            self.flush()

    def flush(self) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        self.last = time.monotonic()
        if not self.rows:
            return
        names = set(self.schema.names)
        table = pa.Table.from_pylist([{k: v for k, v in r.items() if k in names} for r in self.rows],
                                     schema=self.schema)
        path = self.folder / f"part-{self.tag}-{self.count:06d}.parquet"
        tmp = path.with_suffix(".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, path)
        self.count += 1
        self.rows = []


def read_table(out: Path):
    """The campaign's rows so far (runs.parquet and the parts), one per index, sorted by index."""
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    out = Path(out)
    files = ([out / "runs.parquet"] if (out / "runs.parquet").exists() else []) + sorted((out / "parts").glob("*.parquet"))
    tables = [pq.read_table(f) for f in files]
    if not tables:
        return None
    table = pa.concat_tables(tables, promote_options="default")
    index = table.column("index").to_numpy()
    _, first = np.unique(index, return_index=True)  # a part written twice (never: indices are skipped) counts once
    table = table.take(pa.array(np.sort(first)))
    return table.take(pc.sort_indices(table, [("index", "ascending")]))


def _consolidate(out: Path, table) -> None:
    import pyarrow.parquet as pq

    tmp = out / "runs.parquet.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, out / "runs.parquet")
    for part in (out / "parts").glob("*.parquet"):
        part.unlink()


# ---------------------------------------------------------------------------------------------
# summary and figures

def _finite(values) -> np.ndarray:
    a = np.array([np.nan if v is None else v for v in values], dtype=float)
    return a[np.isfinite(a)]


def _rejected_key(message: str) -> str:
    found = re.search(r"run \d+: (?:unknown key |unknown section or key \[)?([A-Za-z_][\w.<>]*)", message)
    return found.group(1) if found else message[:80]


def summarise(rows: list[dict], limit: int = 1000) -> dict[str, Any]:
    """The campaign summary of table rows (dicts): counts, violations (certificate below 0), the
    worst runs and percentiles."""
    simulated = [r for r in rows if r.get("rejected") is None and r.get("error") is None]
    rejected = [r for r in rows if r.get("rejected") is not None]
    errors = [r for r in rows if r.get("error") is not None]
    nan_runs = [r for r in simulated if (r.get("nan_count") or 0) > 0]
    g = "passivity_certificate_min"
    violations = sorted((r for r in simulated if r.get(g) is not None and r[g] < 0), key=lambda r: r[g])
    no_certificate = [r for r in simulated if r.get(g) is None]
    by_key: dict[str, int] = {}
    for r in rejected:
        k = _rejected_key(r["rejected"])
        by_key[k] = by_key.get(k, 0) + 1

    def ref(r, key):
        return {"index": r["index"], "seed": r.get("seed"), "kind": r.get("kind"), key: r.get(key)}

    def worst(key, lowest=False):
        have = [r for r in simulated if r.get(key) is not None and math.isfinite(r[key])]
        if not have:
            return None
        r = min(have, key=lambda r: r[key]) if lowest else max(have, key=lambda r: r[key])
        return ref(r, key)

    pct_keys = (g, *RMS, "energy_accounting_error", "tank_energy_min", "max_wall_penetration")
    percentiles = {}
    for key in pct_keys:
        a = _finite([r.get(key) for r in simulated])
        percentiles[key] = ({f"p{q}": float(np.percentile(a, q)) for q in PERCENTILES} if len(a) else None)
    status = sorted({k for r in simulated for k in r if k.startswith("status.")})
    return {
        "runs": len(rows),
        "simulated": len(simulated),
        "rejected": len(rejected),
        "errors": len(errors),
        "nan_runs": len(nan_runs),
        "violations": len(violations),
        "no_certificate": len(no_certificate),
        "worst_g": worst(g, lowest=True),
        "worst_rms": {k: worst(k) for k in RMS},
        "percentiles": percentiles,
        "violation_runs": [ref(r, g) for r in violations[:limit]],
        "nan_run_indices": [r["index"] for r in nan_runs[:limit]],
        "no_certificate_indices": [r["index"] for r in no_certificate[:limit]],
        "rejected_by_key": dict(sorted(by_key.items(), key=lambda kv: -kv[1])),
        "rejected_examples": [{"index": r["index"], "message": r["rejected"]} for r in rejected[:20]],
        "error_examples": [{"index": r["index"], "error": r["error"]} for r in errors[:20]],
        "runs_with_status": {k[len("status."):]: sum(1 for r in simulated if (r.get(k) or 0) > 0) for k in status},
    }


def figures(campaign: Campaign, rows: list[dict], summary: dict, folder: Path, worst: int = 3) -> list[str]:
    """Histograms of the certificate and the RMS errors; the worst runs re-simulated and plotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .simulate import plot, simulate

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    simulated = [r for r in rows if r.get("rejected") is None and r.get("error") is None]
    written = []
    keys = ("passivity_certificate_min", *RMS)
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    for ax, key in zip(axes.flat, keys):
        a = _finite([r.get(key) for r in simulated])
        if key != "passivity_certificate_min":
            a = np.log10(a[a > 0])
        if not len(a):
            continue
        lo, hi = np.percentile(a, [0.5, 99.5]) if len(a) > 200 else (a.min(), a.max())
        inside = a[(a >= lo) & (a <= hi)]
        ax.hist(inside, bins=60, color="tab:blue" if key == "passivity_certificate_min" else "tab:orange")
        ax.set_yscale("log")
        outside = f"; {len(a) - len(inside)} outside the plotted 0.5-99.5 %" if len(a) > len(inside) else ""
        if key == "passivity_certificate_min":
            ax.axvline(0.0, color="k", lw=0.8)
            ax.set_title(f"g_min [J]: {len(a)} runs, {int(np.sum(a < 0))} below 0 (min {a.min():.3g}){outside}",
                         fontsize=9)
        else:
            ax.set_title(f"log10 {key}: {len(a)} runs, worst {10 ** a.max():.3g}{outside}", fontsize=9)
        ax.set_ylabel("runs")
    fig.suptitle(f"{campaign.name} ({campaign.model}): {summary['runs']} runs, {summary['rejected']} rejected, "
                 f"{summary['nan_runs']} with NaN, {summary['violations']} certificate violations", fontsize=10)
    fig.tight_layout()
    path = folder / "histograms.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    written.append(str(path))
    picks: list[tuple[str, int]] = []
    ordered = sorted((r for r in simulated if r.get("passivity_certificate_min") is not None),
                     key=lambda r: r["passivity_certificate_min"])
    picks += [("worst_g", r["index"]) for r in ordered[:worst]]
    for key in RMS:
        w = summary["worst_rms"].get(key)
        if w:
            picks.append((f"worst_{key}", w["index"]))
    seen = set()
    for label, index in picks:
        if index in seen:
            continue
        seen.add(index)
        scenario, _, _ = build_scenario(campaign, index)
        result = simulate(scenario, progress=False, **campaign.simulate_options())
        written.append(str(plot(result, folder / f"{label}_run{index}.png")))
    return written


# ---------------------------------------------------------------------------------------------
# the campaign

def _check_folder(out: Path, campaign: Campaign, fresh: bool) -> None:
    manifest = read_manifest(campaign.model)
    info = {"spec": campaign.path, "spec_hash": campaign.spec_hash, "model": campaign.model,
            "model_hash": manifest.get("model_hash"), "generator_hash": manifest.get("generator_hash")}
    path = out / "campaign.json"
    if fresh:
        for f in [out / "runs.parquet", *(out / "parts").glob("*")]:
            f.unlink(missing_ok=True)
    elif (out / "runs.parquet").exists() or any((out / "parts").glob("*.parquet")):
        try:
            old = json.loads(path.read_text())
        except (OSError, ValueError):
            old = {}
        for key, what in (("spec_hash", "the campaign spec"), ("model_hash", f"{campaign.model}'s model file"),
                          ("generator_hash", "the generator")):
            if old.get(key) != info[key]:
                raise CampaignError(f"{out}: holds runs of another campaign ({what} differs from that of "
                                    f"{old.get('spec', 'the runs there')}); use another --out, or --fresh to "
                                    "start again")
    out.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(info, indent=2) + "\n")
    for tmp in (out / "parts").glob("*.tmp"):
        tmp.unlink()  # a part a killed campaign was writing


class _Progress:
    """tqdm on stderr when it is installed, else one line rewritten in place."""

    def __init__(self, total: int, initial: int, enabled: bool, stream):
        self.bar = None
        self.enabled, self.stream = enabled, stream
        self.total, self.n = total, initial
        self.t0 = time.monotonic()
        self.last = 0.0
        if enabled:
            try:
                from tqdm import tqdm

                self.bar = tqdm(total=total, initial=initial, unit="run", file=stream, mininterval=1.0,
                                desc="pneupass: campaign", dynamic_ncols=True)
            except ImportError:
                pass

    def update(self, k: int) -> None:
        self.n += k
        if self.bar is not None:
            self.bar.update(k)
        elif self.enabled and (time.monotonic() - self.last > 1.0 or self.n == self.total):
            self.last = time.monotonic()
            print(f"\rpneupass: campaign: {self.n}/{self.total} runs", end="", file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        elif self.enabled:
            print(file=self.stream)


def run_campaign(campaign: Campaign, out: str | Path | None = None, scheduler: str | None = None,
                 runs: int | None = None, workers: int = 2, chunk: int | None = None, batch: int = 100,
                 fresh: bool = False, make_figures: bool = True, worst: int = 3, progress: bool = True,
                 stream=sys.stderr) -> dict[str, Any]:
    """Run (or resume) ``campaign``; return the summary (also written to ``OUT/summary.json``).

    ``scheduler``: None for a LocalCluster of ``workers`` single-threaded processes, ``"none"`` to
    run in this process, else the address of a running Dask scheduler."""
    n = runs or campaign.runs
    suffix = "" if campaign.flavour == "double" else f"_{campaign.flavour}"  # the builds' tables apart
    out = Path(out) if out else PROJECT_ROOT / "out" / "campaigns" / (campaign.name + suffix)
    _check_folder(out, campaign, fresh)
    existing = read_table(out)
    done = set(existing.column("index").to_pylist()) if existing is not None else set()
    todo = [i for i in range(n) if i not in done]
    invocation = f"{time.strftime('%Y%m%dT%H%M%S')}-{os.getpid()}"
    writer = TableWriter(out / "parts", schema(campaign), batch=batch, tag=invocation)
    bar = _Progress(n, n - len(todo), progress, stream)
    t_start = time.perf_counter()
    t_dispatch = t_start
    executor, n_workers = "in-process", 1
    try:
        if todo and scheduler == "none":
            t_dispatch = time.perf_counter()
            size = chunk or 1
            for k in range(0, len(todo), size):
                rows = run_chunk(campaign, todo[k:k + size], invocation)
                writer.add(rows)
                bar.update(len(rows))
        elif todo:
            executor, n_workers, t_dispatch = _run_dask(campaign, todo, scheduler, workers, chunk, invocation,
                                                        writer, bar)
    finally:
        writer.flush()
        bar.close()
    t_end = time.perf_counter()
    table = read_table(out)
    if table is not None and all(i in set(table.column("index").to_pylist()) for i in range(n)):
        _consolidate(out, table)
    rows = [r for r in (table.to_pylist() if table is not None else []) if r["index"] < n]
    summary = {"campaign": campaign.path, "model": campaign.model, "flavour": campaign.flavour, "seed": campaign.seed,
               **summarise(rows)}
    summary["table"] = str(out / "runs.parquet")
    summary["throughput"] = {
        "executor": executor, "workers": n_workers, "runs_done": len(todo), "resumed_skipped": n - len(todo),
        "seconds": round(t_end - t_dispatch, 3), "seconds_with_startup": round(t_end - t_start, 3),
        "runs_per_s": round(len(todo) / (t_end - t_dispatch), 3) if todo and t_end > t_dispatch else None,
    }
    if make_figures and rows:
        summary["figures"] = figures(campaign, rows, summary, out / "figures", worst)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def _run_dask(campaign, todo, scheduler, workers, chunk, invocation, writer, bar):
    import logging

    from distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler:
        client = Client(scheduler, timeout="20s")
        executor = f"scheduler {scheduler}"
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                               silence_logs=logging.ERROR)
        client = Client(cluster)
        executor = f"LocalCluster ({workers} workers x 1 thread)"
    try:
        n_workers = len(client.nthreads()) if scheduler else workers
        if n_workers == 0:
            client.wait_for_workers(1, timeout=30)
            n_workers = len(client.nthreads())
        size = chunk or max(1, min(20, len(todo) // (20 * max(n_workers, 1))))
        chunks = [todo[k:k + size] for k in range(0, len(todo), size)]
        [spec] = client.scatter([campaign], broadcast=True)
        in_flight = 4 * max(n_workers, 1)
        t_dispatch = time.perf_counter()
        pending = iter(chunks)
        futures = as_completed([client.submit(run_chunk, spec, c, invocation, pure=False)
                                for c in _take(pending, in_flight)])
        for future in futures:
            rows = future.result()
            future.release()
            writer.add(rows)
            bar.update(len(rows))
            for c in _take(pending, 1):
                futures.add(client.submit(run_chunk, spec, c, invocation, pure=False))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return executor, n_workers, t_dispatch


def _take(iterator, k):
    out = []
    for _ in range(k):
        try:
            out.append(next(iterator))
        except StopIteration:
            break
    return out
