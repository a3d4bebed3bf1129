"""The operation-time experiment of THEORY §9 (runtime/experiment.py, `pneupass experiment`)."""
import json

import pytest

from runtime import experiment


def _cycles(rms_x, rms_F=None):
    return [{"rms_x": x, "rms_F": (rms_F or [1.0] * len(rms_x))[i], "air": 1e-4, "exergy": 10.0, "switches": None}
            for i, x in enumerate(rms_x)]


def test_failure_is_the_first_cycle_above_three_times_cycles_2_to_4():
    # cycle 1 (the start) does not count in the reference; cycles 2-4 RMS 1.0
    assert experiment.first_failure(_cycles([9.0, 1.0, 1.0, 1.0, 2.9, 2.9])) is None
    assert experiment.first_failure(_cycles([9.0, 1.0, 1.0, 1.0, 2.9, 3.1, 5.0])) == 6
    assert experiment.first_failure(_cycles([1.0, 1.0, 1.0, 1.0, 1.0], [1.0, 2.0, 2.0, 2.0, 6.5])) == 5
    assert experiment.first_failure(_cycles([1.0, 1.0, 1.0])) is None  # no reference yet
    run = experiment.Run("m", "press", cycles=_cycles([9.0, 1.0, 1.0, 1.0, 1.0, 4.0]))
    run.failed_cycle = experiment.first_failure(run.cycles)
    s = run.summary()
    assert s["failed"] and s["operation_time"] == 5.0 / experiment.FREQUENCY and s["air_per_cycle"] == 1e-4


def test_experiment_json_and_figure_on_a_short_run(tmp_path, capsys):
    """A few cycles of the press task (no failure yet): the JSON has the issue's shape, the pair has
    drawn less air per cycle than the 5/3 valve, every run is passive, and the figure is written."""
    from runtime.cli import main

    fig = tmp_path / "op.png"
    assert main(["experiment", "operation-time", "hpa_rs_iso", "hpa_im_iso", "--task", "press", "--max-time", "6",
                 "--figure", str(fig)]) == 0
    out = capsys.readouterr()
    d = json.loads(out.out)
    t = d["tasks"]["press"]
    assert set(t) >= {"ratio", "operation_time", "air_per_cycle", "exergy_per_cycle", "passivity_certificate_min"}
    assert t["ratio"] is None and t["operation_time"] == {"hpa_rs_iso": None, "hpa_im_iso": None}  # 6 s: alive
    assert t["air_per_cycle"]["hpa_im_iso"] < 0.5 * t["air_per_cycle"]["hpa_rs_iso"]
    assert t["exergy_per_cycle"]["hpa_im_iso"] < t["exergy_per_cycle"]["hpa_rs_iso"]
    assert all(g >= 0 for g in t["passivity_certificate_min"].values())
    assert t["runs"]["hpa_im_iso"]["switches_per_cycle"]["max"] <= 2
    assert fig.exists() and fig.stat().st_size > 10000
    assert "pneupass: experiment: press on hpa_im_iso" in out.err


def test_a_model_without_reservoir_is_refused(capsys):
    from runtime.cli import main

    assert main(["experiment", "operation-time", "hpa_iso", "hpa_im_iso", "--task", "press", "--max-time", "6"]) == 2
    assert "no supply reservoir" in capsys.readouterr().err


@pytest.mark.parametrize("model", ["hpa_rs_iso", "hpa_im_iso", "hpa_rs_adb", "hpa_im_adb"])
@pytest.mark.parametrize("task", experiment.TASKS)
def test_every_task_is_a_scenario_the_model_accepts(model, task):
    """Each task's scenario validates like a file on every reservoir model (the lifting person's
    intent, 28 mm above the load at 300 N/m, once left the stroke and the task was rejected)."""
    sc = experiment.task_scenario(model, task, 10.0, None, None)
    lo, hi = sc.system["ports"][sc.human_port]["range"]
    intent = sc.data["human"]["intent"]
    assert lo <= intent["offset"] - intent["amplitude"] and intent["offset"] + intent["amplitude"] <= hi
