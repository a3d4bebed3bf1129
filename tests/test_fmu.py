"""FMI export (runtime/fmu.py, runtime/fmi/pneupass_fmu.c, docs/fmi.md), checked by a real importer.

Every generated model with a scenario gets both FMU kinds. FMPy validates each FMU and simulates
it; the outputs are compared with ``runtime.simulate`` on the same scenario (the same generated C,
so the numbers are expected to agree to the last bit; the bound is 1e-12 relative):

* controller: the FMU's inputs are the log's measurements (``meas_*``, sensor noise included),
  its outputs after step k are the controller's outputs of row k;
* closed loop: a noise-free copy of the scenario (the ``*_noise`` keys removed, quantisation
  kept) in tmp_path; the FMU's inputs are the log's environment columns (``x_h``, ``F_ext``),
  its plant outputs at t_k are the log's row k.

Misuse (a wrong step size, a NaN input, calls in the wrong state, two instances, use after free)
is driven by a C harness compiled with the FMU's own sources/ under -fsanitize=address,undefined;
every call must return the FMI error status with a logged message, and no sanitizer may report.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import tomllib
import zipfile
from pathlib import Path

import numpy as np
import pytest

from runtime import fmu as fmu_mod
from runtime.build import STRICT_FLAGS

ROOT = Path(__file__).resolve().parent.parent
IN_CI = os.environ.get("PNEUPASS_CI") == "1"
RTOL = 1e-12

try:
    import fmpy
    from fmpy.validation import validate_fmu
except ImportError:  # pragma: no cover - fmpy is a dev extra
    fmpy = None


def _need_fmpy():
    if fmpy is None:
        message = "FMPy is not installed: pip install -e '.[dev]' (or pip install 'fmpy>=0.3.20')"
        if IN_CI:
            pytest.fail(f"PNEUPASS_CI=1 and {message}")
        pytest.skip(message)


def _scenarios() -> dict[str, Path]:
    """Each generated model with a scenario: its free-motion scenario (else its first one)."""
    found: dict[str, list[Path]] = {}
    for path in sorted((ROOT / "scenarios").glob("*.toml")):
        model = tomllib.loads(path.read_text()).get("model")
        if model and (ROOT / "generated" / model / "manifest.json").exists():
            found.setdefault(model, []).append(path)
    return {m: next((p for p in ps if p.stem.endswith("_free")), ps[0]) for m, ps in sorted(found.items())}


SCENARIOS = _scenarios()
MODELS = sorted(SCENARIOS)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    """Built lazily: (model, kind) -> FmuInfo."""
    folder = tmp_path_factory.mktemp("fmus")
    built = {}

    def get(model, kind):
        if (model, kind) not in built:
            built[model, kind] = fmu_mod.export_fmu(model, kind, output=folder / f"{model}_{kind}.fmu")
        return built[model, kind]

    return get


def _scenario(tmp_path, model, noise: bool, duration: float):
    from runtime.scenarios import load_scenario, scenario_from_dict

    raw = tomllib.loads(SCENARIOS[model].read_text())
    if not noise:
        raw["plant"] = {k: v for k, v in raw.get("plant", {}).items() if not k.endswith("_noise")}
    raw["run"]["duration"] = min(duration, raw["run"]["duration"])
    path = tmp_path / f"{model}_fmu_check.toml"
    path.write_text(scenario_from_dict(raw, str(path)).as_toml())
    return load_scenario(path)


def _starts(info, result, scenario) -> dict[str, float]:
    """The FMU's parameters set as the runtime ran: gains, plant parameters, initial state, quanta."""
    by = {v.name: v for v in info.variables}
    starts = {}

    def put(name, value):
        if name in by and by[name].causality == "parameter":
            starts[name] = float(value)
            return True
        return False

    for k, v in result.gains.items():
        put(f"params.{k}", v)
    if info.kind == "closed-loop":
        ctrl = result.extra["controller"]
        for k, v in result.plant_parameters.items():
            assert put(f"plant.params.{k}", v) or k == "dt", f"plant parameter {k} is not an FMU parameter"
        for k, v in scenario.initial().items():
            assert put(f"init.{k}", v), f"plant_init input {k} is not an FMU parameter"
        try:
            _, quantum = scenario.noise(ctrl.meas_names, ctrl.meas_units)
        except TypeError:  # older signature
            _, quantum = scenario.noise(ctrl.meas_names)
        for name, q in zip(ctrl.meas_names, quantum):
            assert put(f"meas_quantum.{name}", q)
        starts["plant_calls"] = int(result.extra["calls_per_step"])
    return starts


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape and np.all(np.isfinite(a)) and np.all(np.isfinite(b))
    diff = np.abs(a - b)
    scale = np.abs(b)
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(diff == 0, 0.0, diff / np.where(scale > 0, scale, np.inf))
    rel[(diff > 0) & (scale == 0)] = np.inf
    return float(rel.max()) if rel.size else 0.0


def _run_fmu(info, result, scenario, inputs: dict[str, np.ndarray], **kwargs):
    n = len(result.log)
    h = 1.0 / scenario.control_rate
    assert abs(h - info.period) <= 1e-15 * info.period
    signals = np.zeros(n, dtype=[("time", "f8")] + [(k, "f8") for k in inputs])
    signals["time"] = result.log["t"]
    for k, v in inputs.items():
        signals[k] = v
    outputs = [v.name for v in info.variables if v.causality in ("output", "local") and v.variability != "constant"]
    r = fmpy.simulate_fmu(str(info.path), start_time=0.0, stop_time=n * h, output_interval=h, input=signals,
                          output=outputs, start_values=_starts(info, result, scenario), **kwargs)
    assert len(r) == n + 1 and np.allclose(r["time"], np.arange(n + 1) * h, rtol=0, atol=1e-9 * h)
    return r


def _controller_columns(info, result) -> dict[str, str]:
    """FMU controller output -> log column, by position in controller_step's output buffer."""
    out_names = result.extra["controller"].out_names
    return {v.name: out_names[v.index] for v in info.variables if v.buffer == "C_OUT"}


@pytest.mark.parametrize("model", MODELS)
def test_controller_fmu_validates_and_equals_the_runtime(model, fmus, tmp_path):
    _need_fmpy()
    from runtime.simulate import simulate

    info = fmus(model, "controller")
    assert validate_fmu(str(info.path)) == []
    scenario = _scenario(tmp_path, model, noise=True, duration=3.0)
    result = simulate(scenario, progress=False)
    log = result.log
    meas = [v for v in info.variables if v.causality == "input"]
    assert [v.name for v in meas] == [f"meas.{m}" for m in result.extra["controller"].meas_names]
    r = _run_fmu(info, result, scenario, {v.name: log[f"meas_{v.name[5:]}"] for v in meas})
    columns = _controller_columns(info, result)
    u_names = [n for n in columns if n == "u" or n.startswith("u.")]  # one valve, or one per actuator
    assert u_names and any(c.startswith("diag_") for c in columns.values())
    worst = {name: _relative(r[name][1:], log[col]) for name, col in columns.items()}
    # the initial controller state (controller_init at fmi2ExitInitializationMode)
    state0 = result.extra["controller_init_state"]
    state_vars = [v for v in info.variables if v.name.startswith("state.")]
    assert len(state_vars) == len(state0)
    worst["state at t0"] = _relative([r[v.name][0] for v in state_vars], state0)
    print(f"{model} controller FMU vs runtime: {len(columns)} outputs x {len(log)} steps, "
          f"max relative difference {max(worst.values()):.3g}")
    assert max(worst.values()) <= RTOL, {k: v for k, v in worst.items() if v > RTOL}
    first_meas = result.extra["controller"].meas_names[0]  # the comparison is not of constants
    assert all(np.ptp(r[n]) > 0 for n in u_names) and np.ptp(log[f"meas_{first_meas}"]) > 0
    # before the first step the outputs are their start values (0)
    assert all(r[name][0] == 0.0 for name in columns)


@pytest.mark.parametrize("model", MODELS)
def test_closed_loop_fmu_validates_and_equals_the_runtime(model, fmus, tmp_path):
    _need_fmpy()
    from runtime.simulate import simulate

    info = fmus(model, "closed-loop")
    assert validate_fmu(str(info.path)) == []
    scenario = _scenario(tmp_path, model, noise=False, duration=3.0)
    assert not any(k.endswith("_noise") and v for k, v in scenario.plant.items())
    result = simulate(scenario, progress=False)
    log = result.log
    env = [v for v in info.variables if v.causality == "input"]
    intent = scenario.system["ports"][scenario.human_port]["human"]["intent"]  # x_h; q_op2 on a leg
    assert f"env.{intent}" in {v.name for v in env} and any(v.name.startswith("env.F_ext") for v in env)
    r = _run_fmu(info, result, scenario, {v.name: log[v.name[4:]] for v in env})
    n = len(log)
    worst = {}
    y = [v.name for v in info.variables if v.name.startswith("y.")]
    assert y, "no plant outputs"
    for name in y:  # plant outputs at t_k: row k
        worst[name] = _relative(r[name][:n], log[name[2:]])
    for name, col in _controller_columns(info, result).items():  # controller call k: row k + 1
        worst[name] = _relative(r[name][1:], log[col])
    for v in info.variables:
        if v.name.startswith("meas."):  # what the controller saw, quantised
            worst[v.name] = _relative(r[v.name][1:], log[f"meas_{v.name[5:]}"])
        elif v.name.startswith("plant.state.") and v.name[12:] in log.dtype.names and f"y.{v.name[12:]}" not in y:
            worst[v.name] = _relative(r[v.name][:n], log[v.name[12:]])
    print(f"{model} closed-loop FMU vs runtime: {len(worst)} signals x {n} steps, "
          f"max relative difference {max(worst.values()):.3g}")
    assert max(worst.values()) <= RTOL, {k: v for k, v in worst.items() if v > RTOL}
    u_names = [n for n in _controller_columns(info, result) if n == "u" or n.startswith("u.")]
    first_y = next(n for n in y if n in ("y.x", f"y.{result.extra['controller'].meas_names[0]}"))
    assert np.ptp(r[first_y]) > 1e-3 and all(np.ptp(r[n]) > 0 for n in u_names)  # it moved
    for name, q in _starts(info, result, scenario).items():  # quantised measurements are multiples of q
        if name.startswith("meas_quantum.") and q > 0:
            seen = r["meas." + name.split(".", 1)[1]][1:] / q
            assert np.allclose(seen, np.round(seen), rtol=0, atol=1e-6)


def test_wrong_step_size_is_refused_through_fmpy(fmus):
    """A master stepping at twice the control period gets fmi2Error and the FMU's message."""
    _need_fmpy()
    from fmpy.fmi1 import FMICallException

    info = fmus(MODELS[0], "controller")
    messages = []

    def logger(env, name, status, category, message):
        messages.append((status, message.decode()))

    with pytest.raises(FMICallException) as exc:
        fmpy.simulate_fmu(str(info.path), stop_time=0.01, output_interval=2 * info.period, logger=logger)
    assert exc.value.status == 3  # fmi2Error
    assert any("communication step size" in m and "one doStep is one control period" in m for _, m in messages), \
        messages


def test_model_description_from_the_manifest(fmus):
    """Names, causality, units and start values come from the manifest, element by element."""
    import json
    import xml.etree.ElementTree as ET

    model = MODELS[0]
    manifest = json.loads((ROOT / "generated" / model / "manifest.json").read_text())
    step = next(f for f in manifest["functions"] if f["name"] == "controller_step")
    params = next(p for p in step["inputs"] if p["name"] == "params")
    info = fmus(model, "closed-loop")
    with zipfile.ZipFile(info.path) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
        names = zf.namelist()
    assert root.get("fmiVersion") == "2.0" and root.get("guid") == info.guid
    cs = root.find("CoSimulation")
    assert cs.get("modelIdentifier") == info.identifier
    assert cs.get("canHandleVariableCommunicationStepSize") == "false"
    assert f"binaries/linux64/{info.identifier}.so" in names
    sources = {f.get("name") for f in cs.find("SourceFiles")}
    assert {"pneupass_fmu.c"} < sources and all(f"sources/{s}" in names for s in sources)
    assert {"sources/fmi2Functions.h", "sources/LICENSE-fmi2-headers.txt", "sources/pneupass_fmu_config.h"} <= set(names)
    assert float(root.find("DefaultExperiment").get("stepSize")) == info.period
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    variables = {v.get("name"): v for v in root.find("ModelVariables")}
    period = fmu_mod.period_element(manifest)
    for i, element in enumerate(params["elements"]):
        name = f"params.{element}"
        if element == period:  # the control period is not a free parameter
            assert variables[name].get("causality") == "local" and variables[name].get("variability") == "constant"
            continue
        v = variables[name]
        assert v.get("causality") == "parameter"
        real = v.find("Real")
        assert float(real.get("start")) == params["defaults"][i]
        if params.get("units"):
            assert (real.get("unit") or "1") == params["units"][i]
            assert real.get("unit") is None or real.get("unit") in units
    assert variables["u"].get("causality") == "output"
    assert all(variables[f"y.{e}"].get("causality") == "output"
               for e in next(p for f in manifest["functions"] if f["name"] == "plant_step"
                             for p in f["outputs"] if p["name"] == "y")["elements"])
    # the value references are the wrapper's table: the same order as the config header
    with zipfile.ZipFile(info.path) as zf:
        config = zf.read("sources/pneupass_fmu_config.h").decode()
    table = re.findall(r'\{"([^"]+)", PP_BUF_\w+, -?\d+, \d+, [^}]+\},\s+/\* (\d+):', config)
    assert [(n, int(vr)) for n, vr in table] == [(v.get("name"), int(v.get("valueReference")))
                                                 for v in root.find("ModelVariables")]


def test_a_port_the_generator_adds_appears_as_variables():
    """A manifest with an extra element and an extra port (as the generator may add) needs no code change."""
    import copy
    import json

    manifest = json.loads((ROOT / "generated" / MODELS[0] / "manifest.json").read_text())
    changed = copy.deepcopy(manifest)
    for name in ("plant_step", "plant_init"):  # params is the last input of both: a new last element
        f = next(f for f in changed["functions"] if f["name"] == name)
        params = f["inputs"][-1]
        assert params["name"] == "params" and params["offset"] + params["shape"][0] == f["n_in"]
        params["elements"].append("gravity")
        params["defaults"].append(9.81)
        params["shape"][0] += 1
        if "units" in params:
            params["units"].append("m/s^2")
        f["n_in"] += 1
    plant = next(f for f in changed["functions"] if f["name"] == "plant_step")
    plant["inputs"].append({"name": "wind", "shape": [2, 1], "unit": "N", "offset": plant["n_in"],
                            "doc": "extra forces", "elements": ["Fx", "Fy"], "defaults": [0.5, 0.0]})
    plant["n_in"] += 2
    step = next(f for f in changed["functions"] if f["name"] == "controller_step")
    step["outputs"].append({"name": "cert", "shape": [1, 1], "unit": "J", "offset": step["n_out"], "doc": "c"})
    step["n_out"] += 1
    before = {v.name for v in fmu_mod.build_variables(manifest, "closed-loop", 1e-3)[0]}
    variables, layout = fmu_mod.build_variables(changed, "closed-loop", 1e-3)
    by = {v.name: v for v in variables}
    assert set(by) - before == {"plant.params.gravity", "plant.wind.Fx", "plant.wind.Fy", "cert"}
    assert by["plant.params.gravity"].start == 9.81 and by["plant.wind.Fx"].start == 0.5
    assert by["plant.wind.Fy"].unit == "N" and by["cert"].causality == "output"
    assert layout.macros["PP_P_N_IN"] == plant["n_in"] and layout.macros["PP_C_N_OUT"] == step["n_out"]


def test_units_parse_to_si_base_units():
    assert fmu_mod.parse_unit("N s/m") == ({"kg": 1, "s": -1}, 1.0)
    assert fmu_mod.parse_unit("W/(m^2 K)") == ({"kg": 1, "s": -3, "K": -1}, 1.0)
    assert fmu_mod.parse_unit("1/s") == ({"s": -1}, 1.0)
    assert fmu_mod.parse_unit("N/(s m^2)") == ({"kg": 1, "m": -1, "s": -3}, 1.0)
    assert fmu_mod.parse_unit("1") == ({}, 1.0)
    assert fmu_mod.parse_unit("furlong") is None and fmu_mod.parse_unit("m^") is None
    port = {"name": "p", "shape": [3, 1], "unit": "mixed", "offset": 0, "elements": ["a", "b", "c"],
            "doc": "a (N s/m): damping of a; b [Pa]; c is unitless"}
    assert fmu_mod.element_info(port) == [("a", "N s/m", "damping of a"), ("b", "Pa", None), ("c", None, None)]


def test_usage_errors_name_the_valid_choices(tmp_path):
    with pytest.raises(fmu_mod.FmuError, match="generated models are"):
        fmu_mod.export_fmu("no_such_model", output=tmp_path / "x.fmu")
    with pytest.raises(fmu_mod.FmuError, match="kinds are: controller, closed-loop"):
        fmu_mod.export_fmu(MODELS[0], "plant", output=tmp_path / "x.fmu")
    with pytest.raises(fmu_mod.FmuError, match="not a parameter or input"):
        fmu_mod.export_fmu(MODELS[0], start_values={"u": 1.0}, output=tmp_path / "x.fmu")
    assert not (tmp_path / "x.fmu").exists()


def test_cli_writes_the_fmu(tmp_path, capsys):
    import json

    from runtime.cli import main

    out = tmp_path / "c.fmu"
    assert main(["fmu", MODELS[0], "--kind", "controller", "-o", str(out), "--set", "params.rho=2.5"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["fmu"] == str(out) and out.stat().st_size == summary["bytes"]
    with zipfile.ZipFile(out) as zf:
        assert 'name="params.rho"' in (md := zf.read("modelDescription.xml").decode())
    assert re.search(r'name="params.rho"[^>]*>\s*<Real[^>]*start="2.5"', md)
    assert main(["fmu", "no_such_model"]) == 2
    assert "generated models are" in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------
# misuse, under AddressSanitizer and UndefinedBehaviorSanitizer

HARNESS = r"""
/* misuse harness: the FMU's sources linked directly, run under -fsanitize=address,undefined */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "fmi2Functions.h"

static int allocations, frees;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
  va_list ap;
  (void)env;
  printf("LOG %s %d %s: ", name, (int)status, category);
  va_start(ap, message);
  vprintf(message, ap);
  va_end(ap);
  printf("\n");
}

static void *counting_calloc(size_t n, size_t size) { ++allocations; return calloc(n, size); }
static void *failing_calloc(size_t n, size_t size) { (void)n; (void)size; return NULL; }
static void counting_free(void *p) { ++frees; free(p); }

static const fmi2CallbackFunctions callbacks = {logger, counting_calloc, counting_free, NULL, NULL};
static const fmi2CallbackFunctions no_memory = {logger, failing_calloc, counting_free, NULL, NULL};

static void report(const char *what, int status) { printf("CASE %s %d\n", what, status); fflush(stdout); }

static const fmi2ValueReference inputs[] = {VR_INPUTS};
#define N_INPUTS (sizeof inputs / sizeof inputs[0])
static const fmi2ValueReference outputs[] = {VR_OUTPUTS};
#define N_OUTPUTS (sizeof outputs / sizeof outputs[0])

static double values[N_INPUTS];

static const double *input_values(double t)
{
  size_t i;
  for (i = 0; i < N_INPUTS; ++i) values[i] = INPUT_VALUE(i, t);
  return values;
}

static fmi2Status start(fmi2Component c, double t0)
{
  fmi2Status s = fmi2SetupExperiment(c, fmi2False, 0.0, t0, fmi2False, 0.0);
  if (s == fmi2OK) s = fmi2EnterInitializationMode(c);
  if (s == fmi2OK) s = fmi2SetReal(c, inputs, N_INPUTS, input_values(t0));
  if (s == fmi2OK) s = fmi2ExitInitializationMode(c);
  return s;
}

/* steps k0 .. k0 + steps - 1 with the inputs of their times; the last outputs in `out` */
static fmi2Status run(fmi2Component c, int steps, int k0, double *out)
{
  int k;
  fmi2Status s = fmi2OK;
  for (k = k0; k < k0 + steps && s == fmi2OK; ++k) {
    const double t = k * PERIOD;
    s = fmi2SetReal(c, inputs, N_INPUTS, input_values(t));
    if (s == fmi2OK) s = fmi2DoStep(c, t, PERIOD, fmi2True);
  }
  if (s == fmi2OK) s = fmi2GetReal(c, outputs, N_OUTPUTS, out);
  return s;
}

int main(void)
{
  fmi2Component a, b, bad;
  double out_a[N_OUTPUTS], out_b[N_OUTPUTS], out_ref[N_OUTPUTS], v, nan_value = NAN;
  fmi2ValueReference vr;
  fmi2Integer calls = 0;
  size_t i;
  int same, finite;

  report("instantiate_without_callbacks", fmi2Instantiate("x", fmi2CoSimulation, GUID, "", NULL, 0, 0) == NULL);
  report("instantiate_bad_guid", fmi2Instantiate("x", fmi2CoSimulation, "{nope}", "", &callbacks, 0, 0) == NULL);
  report("instantiate_model_exchange", fmi2Instantiate("x", fmi2ModelExchange, GUID, "", &callbacks, 0, 0) == NULL);
  report("instantiate_no_name", fmi2Instantiate("", fmi2CoSimulation, GUID, "", &callbacks, 0, 0) == NULL);
  report("instantiate_out_of_memory", fmi2Instantiate("x", fmi2CoSimulation, GUID, "", &no_memory, 0, 0) == NULL);

  a = fmi2Instantiate("a", fmi2CoSimulation, GUID, "", &callbacks, 0, 1);
  report("instantiate", a != NULL);
  if (a == NULL) return 1;
  report("dostep_before_init", fmi2DoStep(a, 0.0, PERIOD, fmi2True));
  report("dostep_in_error_state", fmi2DoStep(a, 0.0, PERIOD, fmi2True));
  report("reset", fmi2Reset(a));
  report("enter_init", fmi2EnterInitializationMode(a));
  report("enter_init_twice", fmi2EnterInitializationMode(a));
  report("reset", fmi2Reset(a));
  v = 1.0;
  report("set_nan_input", fmi2SetReal(a, inputs, 1, &nan_value));
  report("reset", fmi2Reset(a));
  report("set_output", fmi2SetReal(a, outputs, 1, &v));
  report("reset", fmi2Reset(a));
  vr = 100000;
  report("set_unknown_reference", fmi2SetReal(a, &vr, 1, &v));
  report("reset", fmi2Reset(a));
  report("get_into_null", fmi2GetReal(a, outputs, 1, NULL));
  report("reset", fmi2Reset(a));
  vr = VR_CONSTANT;
  report("set_constant", fmi2SetReal(a, &vr, 1, &v));
  report("reset", fmi2Reset(a));
  report("get_integer_of_real", fmi2GetInteger(a, outputs, 1, &calls));
  report("reset", fmi2Reset(a));
  report("get_fmu_state", fmi2GetFMUstate(a, NULL));
  report("reset", fmi2Reset(a));

  report("start", start(a, 0.0));
  report("dostep_twice_the_period", fmi2DoStep(a, 0.0, 2.0 * PERIOD, fmi2True));
  report("reset", fmi2Reset(a));
  report("start", start(a, 0.0));
  report("dostep_half_the_period", fmi2DoStep(a, 0.0, 0.5 * PERIOD, fmi2True));
  report("reset", fmi2Reset(a));
  report("start", start(a, 0.0));
  report("dostep_nan_size", fmi2DoStep(a, 0.0, nan_value, fmi2True));
  report("reset", fmi2Reset(a));
  report("start", start(a, 0.0));
  report("dostep_skipping_time", fmi2DoStep(a, 5.0 * PERIOD, PERIOD, fmi2True));
  report("reset", fmi2Reset(a));
  report("start", start(a, 0.0));
  report("set_nan_input_in_step_mode", fmi2SetReal(a, inputs, 1, &nan_value));
  report("reset", fmi2Reset(a));
#ifdef VR_FIXED
  report("start", start(a, 0.0));
  vr = VR_FIXED;
  report("set_fixed_in_step_mode", fmi2SetReal(a, &vr, 1, &v));
  report("reset", fmi2Reset(a));
#endif
#ifdef VR_CALLS
  vr = VR_CALLS;
  calls = 0;
  report("set_zero_plant_calls", fmi2SetInteger(a, &vr, 1, &calls));
  report("reset", fmi2Reset(a));
#endif

  /* a good run, then the same run on two interleaved instances */
  report("start", start(a, 0.0));
  report("run", run(a, STEPS, 0, out_ref));
  finite = 1;
  for (i = 0; i < N_OUTPUTS; ++i) finite = finite && isfinite(out_ref[i]);
  report("outputs_finite", finite);
  report("reset", fmi2Reset(a));
  b = fmi2Instantiate("b", fmi2CoSimulation, GUID, "", &callbacks, 0, 0);
  report("instantiate_second", b != NULL);
  if (b == NULL) return 1;
  report("start", start(a, 0.0));
  report("start", start(b, 0.0));
  report("run_a_half", run(a, STEPS / 2, 0, out_a));
  report("run_b_all", run(b, STEPS, 0, out_b));
  report("run_a_rest", run(a, STEPS - STEPS / 2, STEPS / 2, out_a));
  same = 1;
  for (i = 0; i < N_OUTPUTS; ++i) same = same && out_a[i] == out_ref[i] && out_b[i] == out_ref[i];
  report("two_instances_equal_one", same);
  report("allocations_during_steps", allocations);
  report("terminate", fmi2Terminate(a));
  report("dostep_after_terminate", fmi2DoStep(a, STEPS * PERIOD, PERIOD, fmi2True));

  /* free, then reuse: refused, nothing touched */
  fmi2FreeInstance(a);
  report("freed_dostep", fmi2DoStep(a, 0.0, PERIOD, fmi2True));
  report("freed_get", fmi2GetReal(a, outputs, N_OUTPUTS, out_a));
  report("freed_set", fmi2SetReal(a, inputs, 1, &v));
  report("freed_reset", fmi2Reset(a));
  report("freed_terminate", fmi2Terminate(a));
  fmi2FreeInstance(a);
  report("freed_twice", 1);
  report("null_component", fmi2DoStep(NULL, 0.0, PERIOD, fmi2True));
  bad = (fmi2Component)&allocations;
  report("foreign_pointer", fmi2GetReal(bad, outputs, 1, out_a));
  report("b_still_runs", run(b, 10, STEPS, out_b));
  fmi2FreeInstance(b);
  report("frees", frees);
  return 0;
}
"""

EXPECTED = {  # case -> status (fmi2OK 0, fmi2Discard 2, fmi2Error 3) or truth value
    "instantiate_without_callbacks": 1, "instantiate_bad_guid": 1, "instantiate_model_exchange": 1,
    "instantiate_no_name": 1, "instantiate_out_of_memory": 1, "instantiate": 1,
    "dostep_before_init": 3, "dostep_in_error_state": 3, "reset": 0, "enter_init": 0, "enter_init_twice": 3,
    "set_nan_input": 3, "set_output": 3, "set_unknown_reference": 3, "get_into_null": 3, "set_constant": 3,
    "get_integer_of_real": 3, "get_fmu_state": 3, "start": 0, "dostep_twice_the_period": 3,
    "dostep_half_the_period": 3, "dostep_nan_size": 3, "dostep_skipping_time": 3,
    "set_nan_input_in_step_mode": 3, "set_fixed_in_step_mode": 3, "set_zero_plant_calls": 3,
    "run": 0, "outputs_finite": 1, "instantiate_second": 1, "run_a_half": 0, "run_b_all": 0, "run_a_rest": 0,
    "two_instances_equal_one": 1, "allocations_during_steps": 2, "terminate": 0, "dostep_after_terminate": 3,
    "freed_dostep": 3, "freed_get": 3, "freed_set": 3, "freed_reset": 3, "freed_terminate": 3, "freed_twice": 1,
    "null_component": 3, "foreign_pointer": 3, "b_still_runs": 0, "frees": 2,
}

MESSAGES = (  # logged by the FMU (stdout of the harness) for the refused calls
    "fmi2Instantiate: the GUID does not match", "fmi2Instantiate: this FMU implements co-simulation only",
    "fmi2Instantiate: an instance name is required", "fmi2Instantiate: out of memory",
    "fmi2DoStep is not allowed in the state instantiated", "fmi2DoStep is not allowed in the state error",
    "fmi2EnterInitializationMode is not allowed in the state initialization mode",
    "values must be finite", "cannot be set (an output, local or constant)", "no variable has the value reference",
    "value reference or value array is NULL", "is not an Integer", "fmi2GetFMUstate is not supported",
    "refused: one doStep is one control period", "communication step size nan s refused",
    "currentCommunicationPoint", "fmi2DoStep is not allowed in the state terminated",
)


def _sanitizer_build(info, folder: Path) -> Path:
    cc = os.environ.get("CC", "gcc")
    if shutil.which(cc) is None:
        pytest.fail(f"no C compiler '{cc}'")
    fmu_mod.extract_sources(info.path, folder)
    by = {v.name: v for v in info.variables}
    inputs = [v for v in info.variables if v.causality == "input"]
    outputs = [v for v in info.variables if v.causality == "output"]
    constant = next(v for v in info.variables if v.variability == "constant")
    fixed = next((v for v in info.variables if v.causality == "parameter" and v.variability == "fixed"
                  and v.type == "Real"), None)
    # inputs: their start values, plausible sensor readings for the controller, the position or
    # intent moving (1 cm at 2 Hz) so that the run does something
    plausible = {"meas.x": 0.05, "meas.P1": 3.0e5, "meas.P2": 3.0e5}
    if "init.x" in by:
        plausible["env.x_h"] = by["init.x"].start
    starts = [plausible.get(v.name, float(v.start)) for v in inputs]
    moving = [i for i, v in enumerate(inputs) if v.name in ("env.x_h", "meas.x")]
    value = "".join(f"(i) == {i} ? {starts[i]!r} + 0.01 * sin(12.566370614359172 * (t)) : " for i in moving)
    prefix = ("static const double starts[] = {" + ", ".join(map(repr, starts)) + "};\n"
              f"#define INPUT_VALUE(i, t) ({value}starts[i])\n")
    (folder / "harness.c").write_text(prefix + HARNESS)
    defines = [f"-DGUID=\"{info.guid}\"", f"-DPERIOD={info.period!r}", "-DSTEPS=200",
               f"-DVR_INPUTS={','.join(str(v.value_reference) for v in inputs)}",
               f"-DVR_OUTPUTS={','.join(str(v.value_reference) for v in outputs)}",
               f"-DVR_CONSTANT={constant.value_reference}"]
    if fixed is not None:
        defines.append(f"-DVR_FIXED={fixed.value_reference}")
    if "plant_calls" in by:
        defines.append(f"-DVR_CALLS={by['plant_calls'].value_reference}")
    with zipfile.ZipFile(info.path) as zf:
        md = zf.read("modelDescription.xml").decode()
    c_files = re.findall(r'<File name="([^"]+)"', md)
    exe = folder / "harness"
    cmd = [cc, *STRICT_FLAGS, "-g", "-O1", "-fno-omit-frame-pointer", "-fsanitize=address,undefined",
           "-fno-sanitize-recover=all", "-ffp-contract=off", "-pthread", *defines, f"-I{folder}",
           *(str(folder / c) for c in c_files), str(folder / "harness.c"), "-o", str(exe), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, f"sanitizer build failed:\n{' '.join(cmd)}\n{proc.stderr}"
    return exe


@pytest.mark.parametrize("kind", fmu_mod.KINDS)
def test_misuse_is_refused_under_sanitizers(kind, fmus, tmp_path):
    info = fmus(MODELS[0], kind)
    exe = _sanitizer_build(info, tmp_path)
    env = {**os.environ, "ASAN_OPTIONS": "detect_leaks=1:abort_on_error=0:halt_on_error=1",
           "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
    proc = subprocess.run([str(exe)], capture_output=True, text=True, timeout=120, env=env)
    report = proc.stdout + proc.stderr
    for word in ("AddressSanitizer", "LeakSanitizer", "runtime error:", "UndefinedBehaviorSanitizer"):
        assert word not in report, report[-4000:]
    assert proc.returncode == 0, report[-4000:]
    cases = re.findall(r"^CASE (\w+) (-?\d+)$", proc.stdout, re.M)
    seen = {name for name, _ in cases}
    expected = {k: v for k, v in EXPECTED.items()
                if not (k in ("set_fixed_in_step_mode",) and kind == "controller")
                and not (k == "set_zero_plant_calls" and kind == "controller")}
    assert seen == set(expected), set(expected) ^ seen
    wrong = [(name, int(status), expected[name]) for name, status in cases if int(status) != expected[name]]
    assert not wrong, (wrong, proc.stdout[-4000:])
    for message in MESSAGES:
        assert message in proc.stdout, (message, proc.stdout[-4000:])
    assert proc.stdout.count("refused: one doStep is one control period") == 3  # 2x, 1/2x, NaN
    if kind == "closed-loop":
        assert "cannot be set in step mode (a fixed parameter" in proc.stdout
        assert "allowed 1 to 1000" in proc.stdout
    # use after free: refused with a message on stderr (no environment is left to log to)
    assert proc.stderr.count("is not a live instance of this FMU") >= 8, proc.stderr
    assert re.search(r"^LOG a 0 logAll: fmi2Instantiate", proc.stdout, re.M)  # logging on: info lines


def test_sources_rebuild_with_the_strict_flags(fmus, tmp_path):
    """sources/ alone makes the FMU's library (the user's rebuild for another platform)."""
    import ctypes

    info = fmus(MODELS[0], "closed-loop")
    fmu_mod.extract_sources(info.path, tmp_path)
    with zipfile.ZipFile(info.path) as zf:
        md = zf.read("modelDescription.xml").decode()
    c_files = re.findall(r'<File name="([^"]+)"', md)
    lib = tmp_path / f"{info.identifier}.so"
    cmd = [os.environ.get("CC", "gcc"), *STRICT_FLAGS, "-O2", "-fPIC", "-ffp-contract=off", "-fvisibility=hidden",
           "-pthread", "-shared", f"-I{tmp_path}", *(str(tmp_path / c) for c in c_files), "-o", str(lib), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    exported = subprocess.run(["nm", "-D", "--defined-only", str(lib)], capture_output=True, text=True).stdout
    names = set(re.findall(r" T (\w+)$", exported, re.M))
    assert "fmi2DoStep" in names and "fmi2Instantiate" in names
    assert not [n for n in names if not n.startswith("fmi2")], names  # the generated functions stay hidden
    version = ctypes.CDLL(str(lib)).fmi2GetVersion
    version.restype = ctypes.c_char_p
    assert version() == b"2.0"
    # the rebuilt library in place of the shipped one: FMPy gets the same numbers
    _need_fmpy()
    unpacked = tmp_path / "unpacked"
    with zipfile.ZipFile(info.path) as zf:
        zf.extractall(unpacked)
    shipped = fmpy.simulate_fmu(str(unpacked), stop_time=0.3)
    shutil.copyfile(lib, unpacked / "binaries" / "linux64" / lib.name)
    rebuilt = fmpy.simulate_fmu(str(unpacked), stop_time=0.3)
    assert len(shipped) == 301 and shipped.dtype == rebuilt.dtype
    assert all(np.array_equal(shipped[k], rebuilt[k]) for k in shipped.dtype.names)
    assert np.ptp(shipped["u"]) > 0
