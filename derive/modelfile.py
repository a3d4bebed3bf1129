"""Model files: the TOML parameter files a user edits (``models/*.toml``).

A model file is read with :mod:`tomllib` into a frozen, validated :class:`Model`. Every key is
required and typed; an unknown, missing, mistyped or out-of-range key raises :class:`ModelError`
with one message naming the file, the key, the value and the allowed range. Nothing is written
for a bad file because generation starts only after :func:`load_model` returned.

The model's identity is :attr:`Model.hash`, the SHA-256 of the canonical content (the parsed
values as sorted JSON): comments, whitespace and key order do not change it.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any


class ModelError(ValueError):
    """A model or scenario file is invalid; the message names file, key, value and allowed range."""


@dataclass(frozen=True)
class Field:
    """One key of a parameter file: its type, unit, allowed range and meaning."""

    key: str
    kind: type  # float, int, str or bool
    unit: str
    doc: str
    low: float | None = None  # allowed range; open ends are strict
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] = ()

    def describe_range(self) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind is bool:
            return "true or false"
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        left = "(" if (self.low is None or self.low_open) else "["
        right = ")" if (self.high is None or self.high_open) else "]"
        return f"{left}{lo}, {hi}{right}" + (f" {self.unit}" if self.unit and self.unit != "1" else "")

    def check(self, value: Any, where: str) -> Any:
        """Return ``value`` converted to the field's type, or raise ModelError."""
        if self.kind is float:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ModelError(f"{where}: expected a number in {self.describe_range()}, got {value!r}")
            value = float(value)
            if not math.isfinite(value):
                raise ModelError(f"{where} = {value!r}: must be finite, allowed {self.describe_range()}")
        elif self.kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise ModelError(f"{where}: expected an integer in {self.describe_range()}, got {value!r}")
        elif self.kind is bool:
            if not isinstance(value, bool):
                raise ModelError(f"{where}: expected true or false, got {value!r}")
            return value
        elif self.kind is str:
            if not isinstance(value, str):
                raise ModelError(f"{where}: expected a string ({self.describe_range()}), got {value!r}")
            if self.choices and value not in self.choices:
                raise ModelError(f"{where} = {value!r}: allowed {self.describe_range()}")
            return value
        bad = (
            (self.low is not None and (value < self.low or (self.low_open and value == self.low)))
            or (self.high is not None and (value > self.high or (self.high_open and value == self.high)))
        )
        if bad:
            raise ModelError(f"{where} = {value!r}: allowed range {self.describe_range()}")
        return value


def _pos(key: str, unit: str, doc: str, high: float | None = None) -> Field:
    return Field(key, float, unit, doc, low=0.0, low_open=True, high=high)


# The schema: section -> fields. The docs (docs/models.md) and the error messages come from here.
MODEL_SCHEMA: dict[str, tuple[Field, ...]] = {
    "model": (
        Field("name", str, "", "model name; must equal the file name without .toml"),
        Field("description", str, "", "one line shown in listings"),
        Field("design_process", str, "", "thermodynamic process of the controller's design model",
              choices=("isothermal", "adiabatic")),
    ),
    "gas": (
        _pos("R", "J/(kg K)", "specific gas constant of air"),
        Field("gamma", float, "1", "ratio of specific heats", low=1.0, low_open=True, high=1.67),
    ),
    "ambient": (
        _pos("Po", "Pa", "ambient (atmospheric) pressure, absolute"),
        _pos("To", "K", "ambient temperature"),
    ),
    "supply": (
        _pos("Ps", "Pa", "supply pressure, absolute; must exceed ambient.Po"),
        _pos("Ts", "K", "supply temperature"),
    ),
    "cylinder": (
        _pos("bore", "m", "piston diameter"),
        Field("rod", float, "m", "rod diameter (0 for none); must be smaller than bore", low=0.0),
        _pos("stroke", "m", "piston stroke L; x runs over [0, L]"),
        _pos("dead_length_1", "m", "dead volume of chamber 1 (cap side) as a length at bore area"),
        _pos("dead_length_2", "m", "dead volume of chamber 2 (rod side) as a length at annulus area"),
    ),
    "valve": (
        _pos("u_max", "m^2", "largest effective orifice area of the 5/3 valve (discharge included)"),
        Field("laminar_ratio", float, "1", "pressure ratio above which the flow law is linearised",
              low=0.9, high=1.0, high_open=True),
        Field("lag", float, "s", "first-order time constant of the valve spool", low=0.0),
    ),
    "load": (
        _pos("mass", "kg", "moving mass: piston, rod and load"),
    ),
}


@dataclass(frozen=True)
class Model:
    """A validated model file. Sections are plain dicts of floats/strings, keyed as in the file."""

    path: Path
    data: dict[str, dict[str, Any]]
    hash: str

    @property
    def name(self) -> str:
        return self.data["model"]["name"]

    @property
    def design_process(self) -> str:
        return self.data["model"]["design_process"]

    def __getitem__(self, section: str) -> dict[str, Any]:
        return self.data[section]

    def short_hash(self) -> str:
        return self.hash[:16]


def canonical_hash(data: dict[str, Any]) -> str:
    """SHA-256 of the canonical JSON form of parsed file content (sorted keys, repr floats)."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def check_table(table: Any, fields: tuple[Field, ...], label: str, where: str, optional: tuple[str, ...] = (),
                also_allowed: tuple[str, ...] = (), error: type[ModelError] = ModelError) -> dict[str, Any]:
    """One table against its fields: converted values, or ``error`` naming file, key, value and range.

    Keys in ``optional`` may be absent; keys in ``also_allowed`` are left for the caller to check."""
    if not isinstance(table, dict):
        raise error(f"{where}: [{label}] must be a table, got {table!r}")
    allowed = {f.key for f in fields} | set(also_allowed)
    extra = sorted(set(table) - allowed)
    if extra:
        raise error(f"{where}: unknown key {label}.{extra[0]}; allowed keys in [{label}]: "
                    + ", ".join(sorted(allowed)))
    values = {}
    for f in fields:
        key = f"{where}: {label}.{f.key}"
        if f.key not in table:
            if f.key in optional:
                continue
            raise error(f"{key} is missing ({f.doc}; allowed {f.describe_range()})")
        try:
            values[f.key] = f.check(table[f.key], key)
        except ModelError as exc:
            raise error(str(exc)) from None
    return values


def validate_tables(raw: dict[str, Any], schema: dict[str, tuple[Field, ...]], where: str,
                    optional_sections: tuple[str, ...] = ()) -> dict[str, dict[str, Any]]:
    """Check ``raw`` against ``schema``; return the converted sections or raise ModelError."""
    unknown = sorted(set(raw) - set(schema))
    if unknown:
        raise ModelError(f"{where}: unknown section [{unknown[0]}]; allowed sections: "
                         + ", ".join(f"[{s}]" for s in schema))
    out: dict[str, dict[str, Any]] = {}
    for section, fields in schema.items():
        if section not in raw:
            if section in optional_sections:
                continue
            raise ModelError(f"{where}: missing section [{section}] with keys "
                             + ", ".join(f.key for f in fields))
        values = check_table(raw[section], fields, section, where)
        out[section] = values
    return out


def read_toml(path: Path) -> dict[str, Any]:
    """Parse a TOML file, turning syntax and I/O errors into ModelError."""
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ModelError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{path}: not valid TOML: {exc}") from None


def _cross_checks(d: dict[str, dict[str, Any]], where: str, stem: str) -> None:
    def fail(key: str, value: Any, rule: str) -> None:
        raise ModelError(f"{where}: {key} = {value!r}: {rule}")

    if not re.fullmatch(r"[a-z][a-z0-9_]*", d["model"]["name"]):
        fail("model.name", d["model"]["name"], "allowed: lower-case letters, digits and '_' (a C identifier)")
    if d["model"]["name"] != stem:
        fail("model.name", d["model"]["name"], f"must equal the file name '{stem}'")
    if d["supply"]["Ps"] <= d["ambient"]["Po"]:
        fail("supply.Ps", d["supply"]["Ps"], f"allowed range ({d['ambient']['Po']:g}, inf) Pa: above ambient.Po")
    if d["cylinder"]["rod"] >= d["cylinder"]["bore"]:
        fail("cylinder.rod", d["cylinder"]["rod"], f"allowed range [0, {d['cylinder']['bore']:g}) m: below cylinder.bore")


def load_model(path: str | Path) -> Model:
    """Read and validate a model file; raise ModelError naming the file, key, value and range."""
    path = Path(path)
    where = str(path)
    raw = read_toml(path)
    data = validate_tables(raw, MODEL_SCHEMA, where)
    _cross_checks(data, where, path.stem)
    return Model(path=path, data=data, hash=canonical_hash(data))


def schema_markdown(schema: dict[str, tuple[Field, ...]] = MODEL_SCHEMA) -> str:
    """The schema as a Markdown table (docs/models.md is checked against this)."""
    rows = ["| key | unit | allowed | meaning |", "|---|---|---|---|"]
    for section, fields in schema.items():
        for f in fields:
            rows.append(f"| `{section}.{f.key}` | {f.unit or '-'} | {f.describe_range()} | {f.doc} |")
    return "\n".join(rows) + "\n"


def replace(model: Model, section: str, **values: Any) -> Model:
    """A copy of ``model`` with some values changed (revalidated, rehashed); for tests and studies."""
    data = {s: dict(t) for s, t in model.data.items()}
    data[section].update(values)
    checked = validate_tables(data, MODEL_SCHEMA, f"{model.path} (modified)")
    _cross_checks(checked, f"{model.path} (modified)", model.path.stem)
    return dataclasses.replace(model, data=checked, hash=canonical_hash(checked))
