"""Model files: the TOML description of a machine a user edits (``models/*.toml``).

A model file describes a **system**: its gas, ambient and supply; one or more pneumatic
actuators (cylinder, valve arrangement, the valve's command map, how it is mounted); the
mechanism they move (linear loads, or a serial linkage by its Denavit-Hartenberg table); a
master; and the controller family with its design process. It is read with :mod:`tomllib` into a
frozen, validated :class:`Model`. An unknown, missing, mistyped or out-of-range key raises
:class:`ModelError` with one message naming the file, the key, the value and the allowed range;
nothing is written for a bad file because generation starts only after :func:`load_model`
returned. docs/models.md lists every key (checked against :func:`schema_markdown`).

The model's identity is :attr:`Model.hash`, the SHA-256 of the file's parsed content as canonical
JSON (fileschema.file_hash): comments, whitespace and key order do not change it, and the runtime
computes the same hash without this module to refuse a model whose generated code is stale.

Files in the 0.1 single-rig form (sections ``[cylinder]``, ``[valve]``, ``[load]``) still load:
:func:`upgrade` converts them (actuator ``drive`` on the linear load ``load``) and a one-line note
says how to update the file (``pneupass upgrade FILE``).

Physics modules read one actuator at a time through :meth:`Model.rig`, a view with the sections
``gas``, ``ambient``, ``supply``, ``cylinder``, ``valve``, ``command`` and ``load`` (the load the
actuator moves, with ``gravity_x``, gravity's acceleration along +x). For a system with one
actuator ``model["cylinder"]`` etc. read that view directly.
"""
from __future__ import annotations

import copy
import dataclasses
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fileschema import Field, FileError, canonical_hash, check_table, read_toml

__all__ = ["Field", "Model", "ModelError", "check_table", "load_model", "read_toml", "schema_markdown", "upgrade"]


class ModelError(FileError):
    """A model or scenario file is invalid; the message names file, key, value and allowed range."""


def _pos(key: str, unit: str, doc: str, high: float | None = None, **kw) -> Field:
    return Field(key, float, unit, doc, low=0.0, low_open=True, high=high, **kw)


FAMILIES = ("amplifier", "teleoperation", "leg", "metering")
BUILT_FAMILIES = ("amplifier", "teleoperation", "metering", "leg")  # families whose controller and plant derive/ emits today
STANDARD_GRAVITY = 9.80665

# section -> fields of the plain tables
MODEL_SCHEMA: dict[str, tuple[Field, ...]] = {
    "model": (
        Field("name", str, "", "model name; must equal the file name without .toml"),
        Field("description", str, "", "one line shown in listings"),
        Field("family", str, "", "controller family (THEORY §6 amplifier, §7 teleoperation, §8 leg, "
              "§9 metering)", choices=FAMILIES, default="amplifier"),
        Field("design_process", str, "", "thermodynamic process of the controller's design model",
              choices=("isothermal", "adiabatic")),
    ),
    "gas": (
        _pos("R", "J/(kg K)", "specific gas constant of air", 1e5),
        Field("gamma", float, "1", "ratio of specific heats", low=1.0, low_open=True, high=1.67),
    ),
    "ambient": (
        _pos("Po", "Pa", "ambient (atmospheric) pressure, absolute", 1e6),
        _pos("To", "K", "ambient temperature", 1e3),
    ),
    "supply": (
        Field("kind", str, "", "constant pressure, or a charged reservoir behind a regulator (THEORY §9)",
              choices=("constant", "reservoir"), default="constant"),
        _pos("Ps", "Pa", "supply pressure, absolute (a reservoir's regulator set point); must exceed ambient.Po",
             1e8),
        _pos("Ts", "K", "supply temperature", 1e3),
        _pos("volume", "m^3", "reservoir volume (kind = 'reservoir')", 10.0),
        _pos("charge_pressure", "Pa", "reservoir pressure at the start, absolute (kind = 'reservoir')", 1e8),
        _pos("charge_temperature", "K", "reservoir temperature at the start (kind = 'reservoir')", 1e3),
        Field("heat_transfer", float, "W/K", "reservoir wall heat transfer h A (kind = 'reservoir')",
              low=0.0, high=1e6),
    ),
}
SUPPLY_RESERVOIR_KEYS = ("volume", "charge_pressure", "charge_temperature", "heat_transfer")

# per actuator (tables [actuators.<name>.cylinder], ...)
ACTUATOR_SCHEMA: dict[str, tuple[Field, ...]] = {
    "cylinder": (
        _pos("bore", "m", "piston diameter", 1.0),
        Field("rod", float, "m", "rod diameter (0 for none); must be smaller than bore", low=0.0, high=1.0),
        _pos("stroke", "m", "piston stroke L; x runs over [0, L]", 10.0),
        _pos("dead_length_1", "m", "dead volume of chamber 1 (cap side) as a length at bore area", 10.0),
        _pos("dead_length_2", "m", "dead volume of chamber 2 (rod side) as a length at annulus area", 10.0),
    ),
    "valve": (
        Field("kind", str, "", "one 5/3 servo valve, or a pair of 3/2 valves (one per chamber, THEORY §9)",
              choices=("5/3", "3/2 pair"), default="5/3"),
        _pos("u_max", "m^2", "largest effective orifice area of a valve path (discharge included), the "
             "controller's; optional with sonic_conductance or nominal_flow, which give it", 1e-2),
        Field("laminar_ratio", float, "1", "pressure ratio above which the flow law is linearised",
              low=0.9, high=1.0, high_open=True),
        Field("lag", float, "s", "first-order time constant of the valve spool", low=0.0, high=1.0),
        # the real valve as its datasheet gives it (ISO 6358-1): the plant follows it, the controller's
        # u_max is its equivalent area S = C rho0 sqrt(R T0)/C1 (derive/valve.py equivalent_area)
        _pos("sonic_conductance", "m^3/(s Pa)", "ISO 6358-1 sonic conductance C of a valve path at ANR "
             "(1 dm^3/(s bar) = 1e-8); optional", 2e-5),
        Field("critical_ratio", float, "1", "ISO 6358-1 critical pressure ratio b (with sonic_conductance or "
              "nominal_flow; default: the isentropic 0.528)", low=0.0, high=0.9),
        Field("subsonic_index", float, "1", "ISO 6358-1 subsonic index m (with sonic_conductance or "
              "nominal_flow; default 0.5)", low=0.1, high=1.0),
        _pos("nominal_flow", "m^3/s", "standard nominal flow qn at ANR, 6 -> 5 bar gauge (1 l/min = 1/60000 "
             "m^3/s); instead of sonic_conductance; optional", 1.0),
    ),
    "command": (
        Field("kind", str, "", "what the valve takes: the effective area itself, or a signal mapped to area "
              "by a monotone table with its dead band", choices=("area", "table"), default="area"),
        Field("unit", str, "", "unit of the signal (kind = 'table'), e.g. 'V'"),
        Field("signal", list, "", "signal breakpoints, increasing (kind = 'table')"),
        Field("area", list, "m^2", "signed effective area at each breakpoint, non-decreasing from -u_max to "
              "+u_max, 0 over the dead band (kind = 'table')", low=-1e-2, high=1e-2),
    ),
    "mount": (
        Field("kind", str, "", "on a linear load (x along the load's axis) or on a joint of the linkage "
              "through r(theta)", choices=("linear", "joint")),
        Field("load", str, "", "the [loads.<name>] it moves (kind = 'linear')"),
        Field("joint", int, "1", "joint it drives, 1 = first row of the DH table (kind = 'joint')", low=1),
        _pos("arm", "m", "distance from the joint axis to the rod eye (kind = 'joint')", 10.0),
        _pos("base", "m", "distance from the joint axis to the cylinder's pivot (kind = 'joint')", 10.0),
        Field("angle_offset", float, "deg", "angle between arm and base at theta = 0 (kind = 'joint')",
              low=-360.0, high=360.0),
    ),
}
ACTUATOR_OPTIONAL = ("command",)
VALVE_DATASHEET_KEYS = ("sonic_conductance", "critical_ratio", "subsonic_index", "nominal_flow")
COMMAND_TABLE_KEYS = ("unit", "signal", "area")
MOUNT_KEYS = {"linear": ("load",), "joint": ("joint", "arm", "base", "angle_offset")}

LOAD_FIELDS = (
    _pos("mass", "kg", "moving mass: load, piston and rod", 1e5),
    Field("axis", str, "", "direction of +x: horizontal, or vertical with +x up (gravity pulls towards -x)",
          choices=("horizontal", "vertical"), default="horizontal"),
    Field("gravity", float, "m/s^2", "gravitational acceleration (axis = 'vertical')", low=0.0, high=100.0,
          default=STANDARD_GRAVITY),
)
LINK_FIELDS = (  # one row of [[mechanism.links]]: Denavit-Hartenberg (standard) and inertia
    Field("a", float, "m", "link length a_i", low=0.0, high=10.0),
    Field("alpha", float, "deg", "link twist alpha_i", low=-360.0, high=360.0),
    Field("d", float, "m", "link offset d_i", low=-10.0, high=10.0),
    Field("theta_offset", float, "deg", "joint angle offset", low=-360.0, high=360.0, default=0.0),
    _pos("mass", "kg", "link mass", 1e4),
    Field("com", list, "m", "centre of mass [x, y, z] in the link frame", low=-10.0, high=10.0),
    Field("inertia", list, "kg m^2", "inertia about the centre of mass [Ixx, Iyy, Izz, Ixy, Ixz, Iyz] in the link frame",
          low=-1e4, high=1e4),
)
MECHANISM_FIELDS = (
    Field("kind", str, "", "the linkage the actuators drive through joints", choices=("serial",)),
)
MASTER_FIELDS = (
    Field("kind", str, "", "device the person handles: none (the person pushes the load), a pneumatic "
          "actuator, or an electric device", choices=("none", "pneumatic", "electric"), default="none"),
    Field("actuator", str, "", "the [actuators.<name>] that drives the master (kind = 'pneumatic')"),
    _pos("mass", "kg", "apparent mass (or inertia in kg m^2) of an electric master (kind = 'electric')", 1e4),
    _pos("force_limit", "N", "largest force (torque in N m) of an electric master (kind = 'electric')", 1e5),
)
MASTER_KEYS = {"none": (), "pneumatic": ("actuator",), "electric": ("mass", "force_limit")}
COUPLING_FIELDS = (  # one [couplings.<name>]: a spring-damper between a load and the load an actuator moves
    Field("load", str, "", "the [loads.<name>] held by the coupling (a load no actuator moves directly, e.g. "
          "a plate carried by several slaves)"),
    Field("actuator", str, "", "the [actuators.<name>] whose load the spring is attached to"),
    _pos("stiffness", "N/m", "spring stiffness k_c: F = k_c (x_load - x_actuator) + b_c (x_load' - x_actuator')",
         1e8),
    Field("damping", float, "N s/m", "spring damping b_c", low=0.0, high=1e6),
)
TOP_SECTIONS = ("model", "gas", "ambient", "supply", "actuators", "loads", "mechanism", "master", "couplings")


@dataclass(frozen=True)
class Model:
    """A validated model file: ``data`` holds the checked sections (the system form)."""

    path: Path
    data: dict[str, Any]
    hash: str
    legacy: bool = False  # read from the 0.1 single-rig form

    @property
    def name(self) -> str:
        return self.data["model"]["name"]

    @property
    def design_process(self) -> str:
        return self.data["model"]["design_process"]

    @property
    def family(self) -> str:
        return self.data["model"]["family"]

    @property
    def actuators(self) -> dict[str, dict[str, Any]]:
        return self.data["actuators"]

    @property
    def loads(self) -> dict[str, dict[str, Any]]:
        return self.data.get("loads", {})

    def short_hash(self) -> str:
        return self.hash[:16]

    def rig(self, actuator: str | None = None) -> "Rig":
        """One actuator with everything its physics needs, as the sections of a single rig."""
        if actuator is None:
            if len(self.actuators) != 1:
                raise KeyError(f"{self.path}: {len(self.actuators)} actuators; name one of "
                               + ", ".join(self.actuators))
            actuator = next(iter(self.actuators))
        a = self.actuators[actuator]
        sections = {k: self.data[k] for k in ("model", "gas", "ambient", "supply")}
        sections.update(cylinder=a["cylinder"], valve=a["valve"], command=a["command"], mount=a["mount"])
        mount = a["mount"]
        if mount["kind"] == "linear":
            load = self.loads[mount["load"]]
            g_x = -load["gravity"] if load["axis"] == "vertical" else 0.0
            sections["load"] = {"mass": load["mass"], "gravity_x": g_x, "name": mount["load"]}
        return Rig(self, actuator, sections)

    def __getitem__(self, section: str) -> dict[str, Any]:
        if section in self.data:
            return self.data[section]
        if section in ("cylinder", "valve", "command", "mount", "load") and len(self.actuators) == 1:
            return self.rig()[section]
        raise KeyError(section)


@dataclass(frozen=True)
class Rig:
    """One actuator of a :class:`Model` seen as a single rig (what the physics modules take)."""

    system: Model
    actuator: str
    sections: dict[str, Any]

    @property
    def name(self) -> str:
        return self.system.name

    @property
    def design_process(self) -> str:
        return self.system.design_process

    @property
    def path(self) -> Path:
        return self.system.path

    @property
    def hash(self) -> str:
        return self.system.hash

    def __getitem__(self, section: str) -> dict[str, Any]:
        return self.sections[section]


# ---------------------------------------------------------------------------------------------
# the 0.1 single-rig form

LEGACY_SECTIONS = ("model", "gas", "ambient", "supply", "cylinder", "valve", "load")
LEGACY_ACTUATOR, LEGACY_LOAD = "drive", "load"


def is_legacy(raw: dict[str, Any]) -> bool:
    return isinstance(raw, dict) and "cylinder" in raw and "actuators" not in raw


def upgrade(raw: dict[str, Any]) -> dict[str, Any]:
    """The 0.1 single-rig form (``[cylinder]``, ``[valve]``, ``[load]``) as a system: actuator
    ``drive`` (one 5/3 valve, the command is the area) on the horizontal linear load ``load``.
    Content in the system form is returned unchanged."""
    if not is_legacy(raw):
        return raw
    raw = copy.deepcopy(raw)
    out = {k: raw.pop(k) for k in ("model", "gas", "ambient", "supply") if k in raw}
    actuator = {"cylinder": raw.pop("cylinder"), "mount": {"kind": "linear", "load": LEGACY_LOAD}}
    if "valve" in raw:
        actuator["valve"] = raw.pop("valve")
    out["actuators"] = {LEGACY_ACTUATOR: actuator}
    if "load" in raw:
        out["loads"] = {LEGACY_LOAD: raw.pop("load")}
    out.update(raw)  # anything else is left for validation to name
    return out


def to_toml(data: dict[str, Any]) -> str:
    """TOML text of nested tables (what ``pneupass upgrade`` writes): scalars first, then sub-tables."""
    lines: list[str] = []

    def value(v) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        return repr(v)

    def table(prefix: str, t: dict[str, Any]) -> None:
        scalars = {k: v for k, v in t.items() if not isinstance(v, dict)
                   and not (isinstance(v, list) and v and all(isinstance(x, dict) for x in v))}
        if prefix and scalars:
            lines.append(f"\n[{prefix}]")
        lines.extend(f"{k} = {value(v)}" for k, v in scalars.items())
        for k, v in t.items():
            if isinstance(v, dict):
                table(f"{prefix}.{k}" if prefix else k, v)
            elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
                for row in v:
                    lines.append(f"\n[[{prefix}.{k}]]" if prefix else f"\n[[{k}]]")
                    lines.extend(f"{rk} = {value(rv)}" for rk, rv in row.items())

    table("", data)
    return "\n".join(lines).lstrip("\n") + "\n"


# ---------------------------------------------------------------------------------------------
# validation

def _named_tables(raw: Any, label: str, where: str) -> dict[str, Any]:
    if not isinstance(raw, dict) or not raw:
        raise ModelError(f"{where}: [{label}] must hold at least one named table [{label}.<name>], got {raw!r}")
    for name, table in raw.items():
        if not re.fullmatch(r"[a-z][a-z0-9_]*", name):
            raise ModelError(f"{where}: {label}.{name}: names are lower-case letters, digits and '_' "
                             "(they become C identifiers)")
        if not isinstance(table, dict):
            raise ModelError(f"{where}: {label}.{name} must be a table, got {table!r}")
    return raw


def _check_valve(v: dict[str, Any], gas: dict[str, Any] | None, label: str, where: str) -> dict[str, Any]:
    """A datasheet valve (ISO 6358-1 ``C``, ``b``, ``m`` or the nominal flow ``qn``): the keys go
    together as docs/models.md says, and a missing ``u_max`` becomes the equivalent area ``S`` of the
    valve's sonic conductance (derive/valve.py ``datasheet``, ``equivalent_area``)."""
    if "sonic_conductance" in v and "nominal_flow" in v:
        _fail(where, f"{label}.nominal_flow", v["nominal_flow"], "give sonic_conductance or nominal_flow, not both")
    sheet_given = "sonic_conductance" in v or "nominal_flow" in v
    for k in ("critical_ratio", "subsonic_index"):
        if k in v and not sheet_given:
            _fail(where, f"{label}.{k}", v[k], "only with sonic_conductance or nominal_flow")
    if "u_max" in v:
        return v
    if not sheet_given:
        raise ModelError(f"{where}: {label}.u_max is missing (largest effective orifice area, m^2; or give the "
                         "datasheet's sonic_conductance or nominal_flow)")
    from .valve import datasheet

    R, gamma = (gas["R"], gas["gamma"]) if gas else (287.05, 1.4)
    return {**v, "u_max": datasheet(v, R, gamma).S}


def _check_actuator(name: str, raw: dict[str, Any], where: str, gas: dict[str, Any] | None = None) -> dict[str, Any]:
    label = f"actuators.{name}"
    unknown = sorted(set(raw) - set(ACTUATOR_SCHEMA))
    if unknown:
        raise ModelError(f"{where}: unknown key {label}.{unknown[0]}; allowed tables in [{label}]: "
                         + ", ".join(ACTUATOR_SCHEMA))
    out = {}
    for part, fields in ACTUATOR_SCHEMA.items():
        if part not in raw:
            if part in ACTUATOR_OPTIONAL:
                out[part] = {"kind": "area"}
                continue
            raise ModelError(f"{where}: {label}.{part} is missing (a table with keys "
                             + ", ".join(f.key for f in fields) + ")")
        optional = {"command": COMMAND_TABLE_KEYS, "mount": sum(MOUNT_KEYS.values(), ()),
                    "valve": ("u_max",) + VALVE_DATASHEET_KEYS}.get(part, ())
        out[part] = check_table(raw[part], fields, f"{label}.{part}", where, optional, error=ModelError)
    out["valve"] = _check_valve(out["valve"], gas, f"{label}.valve", where)
    cyl = out["cylinder"]
    if cyl["rod"] >= cyl["bore"]:
        _fail(where, f"{label}.cylinder.rod", cyl["rod"], f"allowed range [0, {cyl['bore']:g}) m: below "
              f"{label}.cylinder.bore")
    _check_command(out["command"], out["valve"]["u_max"], f"{label}.command", where)
    mount = out["mount"]
    _require(mount, MOUNT_KEYS[mount["kind"]], f"{label}.mount", f"kind = '{mount['kind']}'", where)
    return out


def _check_command(c: dict[str, Any], u_max: float, label: str, where: str) -> None:
    if c["kind"] == "area":
        extra = [k for k in COMMAND_TABLE_KEYS if k in c]
        if extra:
            _fail(where, f"{label}.{extra[0]}", c[extra[0]], "only with kind = 'table'")
        return
    _require(c, COMMAND_TABLE_KEYS, label, "kind = 'table'", where)
    s, a = c["signal"], c["area"]
    if len(s) != len(a) or len(s) < 3:
        _fail(where, f"{label}.area", a, f"allowed: as many entries as {label}.signal ({len(s)}), at least 3")
    if any(s2 <= s1 for s1, s2 in zip(s, s[1:])):
        _fail(where, f"{label}.signal", s, "allowed: strictly increasing")
    if any(a2 < a1 for a1, a2 in zip(a, a[1:])):
        _fail(where, f"{label}.area", a, "allowed: non-decreasing (a monotone valve)")
    tol = 1e-9 * u_max
    if abs(a[0] + u_max) > tol or abs(a[-1] - u_max) > tol:
        _fail(where, f"{label}.area", a, f"allowed: from -u_max to +u_max ({-u_max:g} to {u_max:g} m^2)")
    if not any(v == 0.0 for v in a):
        _fail(where, f"{label}.area", a, "allowed: 0 at one breakpoint at least (the closed valve)")


def _require(table: dict, keys, label: str, because: str, where: str) -> None:
    for k in keys:
        if k not in table:
            raise ModelError(f"{where}: {label}.{k} is missing (needed with {because})")


def _fail(where: str, key: str, value: Any, rule: str):
    raise ModelError(f"{where}: {key} = {value!r}: {rule}")


def validate(raw: dict[str, Any], where: str, stem: str) -> dict[str, Any]:
    """Check content in the system form; return the converted data or raise ModelError."""
    unknown = sorted(set(raw) - set(TOP_SECTIONS))
    if unknown:
        raise ModelError(f"{where}: unknown section [{unknown[0]}]; allowed sections: "
                         + ", ".join(f"[{s}]" for s in TOP_SECTIONS))
    data: dict[str, Any] = {}
    for section, fields in MODEL_SCHEMA.items():
        if section not in raw:
            raise ModelError(f"{where}: missing section [{section}] with keys " + ", ".join(f.key for f in fields))
        optional = SUPPLY_RESERVOIR_KEYS if section == "supply" else ()
        data[section] = check_table(raw[section], fields, section, where, optional, error=ModelError)
    if "actuators" not in raw:
        raise ModelError(f"{where}: missing section [actuators.<name>] (one table per pneumatic actuator, with "
                         "cylinder, valve and mount)")
    data["actuators"] = {n: _check_actuator(n, t, where, data["gas"])
                         for n, t in _named_tables(raw["actuators"], "actuators", where).items()}
    if "loads" in raw:
        data["loads"] = {n: check_table(t, LOAD_FIELDS, f"loads.{n}", where, error=ModelError)
                         for n, t in _named_tables(raw["loads"], "loads", where).items()}
    if "mechanism" in raw:
        m = raw["mechanism"]
        if not isinstance(m, dict):
            _fail(where, "mechanism", m, "allowed: a table with kind = 'serial' and [[mechanism.links]]")
        mech = check_table({k: v for k, v in m.items() if k != "links"}, MECHANISM_FIELDS, "mechanism", where,
                           error=ModelError)
        links = m.get("links")
        if not isinstance(links, list) or not links:
            raise ModelError(f"{where}: mechanism.links is missing (one [[mechanism.links]] table per joint: "
                             + ", ".join(f.key for f in LINK_FIELDS) + ")")
        mech["links"] = [check_table(row, LINK_FIELDS, f"mechanism.links[{i}]", where, error=ModelError)
                         for i, row in enumerate(links)]
        for i, row in enumerate(mech["links"]):
            for key, size in (("com", 3), ("inertia", 6)):
                if len(row[key]) != size:
                    _fail(where, f"mechanism.links[{i}].{key}", row[key], f"allowed: {size} numbers")
        data["mechanism"] = mech
    data["master"] = check_table(raw.get("master", {}), MASTER_FIELDS, "master", where,
                                 optional=("actuator", "mass", "force_limit"), error=ModelError)
    if "couplings" in raw:
        data["couplings"] = {n: check_table(t, COUPLING_FIELDS, f"couplings.{n}", where, error=ModelError)
                             for n, t in _named_tables(raw["couplings"], "couplings", where).items()}
    _cross_checks(data, where, stem)
    return data


def _cross_checks(d: dict[str, Any], where: str, stem: str) -> None:
    name = d["model"]["name"]
    if not re.fullmatch(r"[a-z][a-z0-9_]*", name):
        _fail(where, "model.name", name, "allowed: lower-case letters, digits and '_' (a C identifier)")
    if name != stem:
        _fail(where, "model.name", name, f"must equal the file name '{stem}'")
    s, Po = d["supply"], d["ambient"]["Po"]
    if s["Ps"] <= Po:
        _fail(where, "supply.Ps", s["Ps"], f"allowed range ({Po:g}, 1e+08] Pa: above ambient.Po")
    if s["kind"] == "reservoir":
        _require(s, SUPPLY_RESERVOIR_KEYS, "supply", "kind = 'reservoir'", where)
    else:
        extra = [k for k in SUPPLY_RESERVOIR_KEYS if k in s]
        if extra:
            _fail(where, f"supply.{extra[0]}", s[extra[0]], "only with kind = 'reservoir'")
    loads, links = d.get("loads", {}), d.get("mechanism", {}).get("links", [])
    for a_name, a in d["actuators"].items():
        mount = a["mount"]
        if mount["kind"] == "linear" and mount["load"] not in loads:
            _fail(where, f"actuators.{a_name}.mount.load", mount["load"],
                  "allowed: one of " + (", ".join(repr(n) for n in loads) or "the [loads.<name>] tables (none given)"))
        if mount["kind"] == "joint" and mount["joint"] > len(links):
            _fail(where, f"actuators.{a_name}.mount.joint", mount["joint"],
                  f"allowed range [1, {len(links)}]: a row of [[mechanism.links]]")
    master = d["master"]
    _require(master, MASTER_KEYS[master["kind"]], "master", f"kind = '{master['kind']}'", where)
    if master["kind"] == "pneumatic" and master["actuator"] not in d["actuators"]:
        _fail(where, "master.actuator", master["actuator"], "allowed: one of " + ", ".join(map(repr, d["actuators"])))
    _check_family(d, where)


def _check_leg(d: dict[str, Any], where: str) -> None:
    """The leg family (derive/leg.py): a serial linkage, one 5/3 cylinder on each joint, an electric master."""
    if d.get("mechanism", {}).get("kind") != "serial":
        _fail(where, "mechanism", d.get("mechanism"), "the leg family needs a [mechanism] with kind = 'serial'")
    links = d["mechanism"]["links"]
    if len(links) != 3:
        _fail(where, "mechanism.links", len(links), "the leg family drives exactly 3 joints (hip yaw, thigh, knee)")
    joints = []
    for name, a in d["actuators"].items():
        if a["mount"]["kind"] != "joint":
            _fail(where, f"actuators.{name}.mount.kind", a["mount"]["kind"], "allowed: 'joint' with the leg family")
        if a["valve"]["kind"] != "5/3":
            _fail(where, f"actuators.{name}.valve.kind", a["valve"]["kind"], "allowed: '5/3' with the leg family")
        joints.append(int(a["mount"]["joint"]))
    if sorted(joints) != [1, 2, 3]:
        _fail(where, "actuators.*.mount.joint", sorted(joints), "the leg family needs one cylinder on each of joints "
              "1, 2, 3")
    if d["master"]["kind"] != "electric":
        _fail(where, "master.kind", d["master"]["kind"], "allowed: 'electric' with the leg family (the PHANToM)")


def _check_family(d: dict[str, Any], where: str) -> None:
    """The combinations the built controller families can derive; anything else is named."""
    family = d["model"]["family"]
    if family not in BUILT_FAMILIES:
        _fail(where, "model.family", family, "allowed: " + ", ".join(map(repr, BUILT_FAMILIES))
              + f" (the {family} family is not built yet; its components validate, but derive/ cannot emit it)")
    if family == "teleoperation":
        _check_teleoperation(d, where)
    if family == "metering":
        _check_metering(d, where)
    if family == "leg":
        _check_leg(d, where)
    if family == "amplifier":
        acts = d["actuators"]
        if len(acts) != 1:
            _fail(where, "actuators", sorted(acts), "the amplifier family drives exactly one actuator")
        (a_name, a), = acts.items()
        if a["mount"]["kind"] != "linear":
            _fail(where, f"actuators.{a_name}.mount.kind", a["mount"]["kind"],
                  "allowed: 'linear' with the amplifier family (a joint mount needs the leg family)")
        if a["valve"]["kind"] != "5/3":
            _fail(where, f"actuators.{a_name}.valve.kind", a["valve"]["kind"],
                  "allowed: '5/3' with the amplifier family (a 3/2 pair needs the metering family)")
        if d["supply"]["kind"] != "constant":
            _fail(where, "supply.kind", d["supply"]["kind"],
                  "allowed: 'constant' with the amplifier family (a reservoir needs the metering family)")
        if d["master"]["kind"] != "none":
            _fail(where, "master.kind", d["master"]["kind"],
                  "allowed: 'none' with the amplifier family (a master needs the teleoperation family)")
        if "mechanism" in d:
            _fail(where, "mechanism.kind", d["mechanism"]["kind"],
                  "not used by the amplifier family (a linkage needs the leg family)")


def _check_teleoperation(d: dict[str, Any], where: str) -> None:
    """What derive/teleoperator.py derives: a pneumatic or electric master, at least one pneumatic
    slave, each actuator with a 5/3 valve on its own horizontal linear load, a constant supply,
    and couplings that hang a load no actuator moves on slaves (THEORY §7)."""
    acts, loads, master = d["actuators"], d.get("loads", {}), d["master"]
    if master["kind"] == "none":
        _fail(where, "master.kind", "none", "allowed: 'pneumatic' or 'electric' with the teleoperation family")
    slaves = [a for a in acts if not (master["kind"] == "pneumatic" and master["actuator"] == a)]
    if not slaves:
        _fail(where, "actuators", sorted(acts), "the teleoperation family needs at least one slave actuator "
              "besides the master")
    moved: dict[str, str] = {}
    for a_name, a in acts.items():
        if a["mount"]["kind"] != "linear":
            _fail(where, f"actuators.{a_name}.mount.kind", a["mount"]["kind"],
                  "allowed: 'linear' with the teleoperation family")
        if a["valve"]["kind"] != "5/3":
            _fail(where, f"actuators.{a_name}.valve.kind", a["valve"]["kind"],
                  "allowed: '5/3' with the teleoperation family")
        load = a["mount"]["load"]
        if load in moved:
            _fail(where, f"actuators.{a_name}.mount.load", load, f"allowed: a load of its own ({load!r} is moved "
                  f"by actuators.{moved[load]}; couple shared loads with [couplings.<name>])")
        moved[load] = a_name
        if loads[load]["axis"] != "horizontal":
            _fail(where, f"loads.{load}.axis", loads[load]["axis"], "allowed: 'horizontal' with the teleoperation "
                  "family (its stage 1 carries no weight, THEORY §7)")
    if d["supply"]["kind"] != "constant":
        _fail(where, "supply.kind", d["supply"]["kind"], "allowed: 'constant' with the teleoperation family")
    if "mechanism" in d:
        _fail(where, "mechanism.kind", d["mechanism"]["kind"], "not used by the teleoperation family")
    for c_name, c in d.get("couplings", {}).items():
        if c["load"] not in loads:
            _fail(where, f"couplings.{c_name}.load", c["load"], "allowed: one of " + ", ".join(map(repr, loads)))
        if c["load"] in moved:
            _fail(where, f"couplings.{c_name}.load", c["load"], f"allowed: a load no actuator moves (this one is "
                  f"moved by actuators.{moved[c['load']]})")
        if loads[c["load"]]["axis"] != "horizontal":
            _fail(where, f"loads.{c['load']}.axis", loads[c["load"]]["axis"], "allowed: 'horizontal' with the "
                  "teleoperation family")
        if c["actuator"] not in slaves:
            _fail(where, f"couplings.{c_name}.actuator", c["actuator"], "allowed: one of the slaves "
                  + ", ".join(map(repr, slaves)))


def _check_metering(d: dict[str, Any], where: str) -> None:
    """The metering family (THEORY §9): the amplifier's one linear actuator, any valve arrangement and
    supply (derive/metering.py, derive/reservoir_plant.py)."""
    acts = d["actuators"]
    if len(acts) != 1:
        _fail(where, "actuators", sorted(acts), "the metering family drives exactly one actuator")
    (a_name, a), = acts.items()
    if a["mount"]["kind"] != "linear":
        _fail(where, f"actuators.{a_name}.mount.kind", a["mount"]["kind"], "allowed: 'linear' with the metering family")
    if d["master"]["kind"] != "none":
        _fail(where, "master.kind", d["master"]["kind"], "allowed: 'none' with the metering family")
    if "mechanism" in d:
        _fail(where, "mechanism.kind", d["mechanism"]["kind"], "not used by the metering family")
    s = d["supply"]
    if s["kind"] == "reservoir" and s["charge_pressure"] < d["ambient"]["Po"]:
        _fail(where, "supply.charge_pressure", s["charge_pressure"],
              f"allowed range [{d['ambient']['Po']:g}, 1e+08] Pa: at least ambient.Po")


def load_model(path: str | Path, note=sys.stderr) -> Model:
    """Read and validate a model file; raise ModelError naming the file, key, value and range.

    A file in the 0.1 single-rig form is converted, with a one-line note on ``note`` (None: silent)."""
    path = Path(path)
    where = str(path)
    raw = read_toml(path, error=ModelError)
    legacy = is_legacy(raw)
    if legacy and note is not None:
        print(f"pneupass: note: {path} is in the 0.1 single-rig form; read as actuator '{LEGACY_ACTUATOR}' on "
              f"load '{LEGACY_LOAD}'. Update it with `pneupass upgrade {path}` (docs/models.md)", file=note)
    data = validate(upgrade(raw), where, path.stem)
    return Model(path=path, data=data, hash=canonical_hash(raw), legacy=legacy)


def schema_markdown() -> str:
    """Every key as a Markdown table (docs/models.md is checked against this)."""
    rows = ["| key | unit | allowed | default | meaning |", "|---|---|---|---|---|"]

    def add(prefix: str, fields) -> None:
        for f in fields:
            default = "-" if f.default is None else f"`{f.default!r}`"
            rows.append(f"| `{prefix}{f.key}` | {f.unit or '-'} | {f.describe_range()} | {default} | {f.doc} |")

    for section, fields in MODEL_SCHEMA.items():
        add(f"{section}.", fields)
    for part, fields in ACTUATOR_SCHEMA.items():
        add(f"actuators.<name>.{part}.", fields)
    add("loads.<name>.", LOAD_FIELDS)
    add("mechanism.", MECHANISM_FIELDS)
    add("mechanism.links[i].", LINK_FIELDS)
    add("master.", MASTER_FIELDS)
    add("couplings.<name>.", COUPLING_FIELDS)
    return "\n".join(rows) + "\n"


def replace(model: Model, section: str, **values: Any) -> Model:
    """A copy of ``model`` with some values changed (revalidated, rehashed); for tests and studies.

    ``section`` is a top-level section or, for a one-actuator model, a rig section (``cylinder``,
    ``valve``, ``command``, ``mount``; ``load`` edits the load the actuator moves)."""
    data = copy.deepcopy(model.data)
    if section in data and section not in ("actuators", "loads"):
        data[section].update(values)
    elif section in ("cylinder", "valve", "command", "mount"):
        data["actuators"][model.rig().actuator][section].update(values)
    elif section == "load":
        data["loads"][model.rig()["load"]["name"]].update(values)
    else:
        raise KeyError(section)
    where = f"{model.path} (modified)"
    checked = validate(data, where, model.path.stem)
    return dataclasses.replace(model, data=checked, hash=canonical_hash(data))

