"""``pneupass check``: the obligation table, all green on the committed tree; non-zero exit on a failure."""
import io
import subprocess

from conftest import ROOT
from verify import check, obligations

PNEUPASS = str(ROOT / ".venv" / "bin" / "pneupass")


def test_check_prints_a_green_table_for_a_model():
    proc = subprocess.run([PNEUPASS, "check", "hpa_adb"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[0].split()[:4] == ["obligation", "model", "result", "worst"]
    rows = lines[1:-1]
    assert len(rows) == len(obligations.CHECKS)
    assert all(" pass " in row and "hpa_adb" in row for row in rows)
    for item in ("2 ", "3 ", "4 ", "5 "):
        assert any(row.startswith(item) for row in rows), item
    assert lines[-1] == f"{len(rows)} of {len(rows)} obligations hold"


def test_a_failing_obligation_is_reported_and_exits_1():
    def broken(ctx):
        return obligations.Outcome("9 broken on purpose", ctx.name, False, 1.0, 0.5, "J", "demo")

    def crashing(ctx):
        raise RuntimeError("boom")

    out = io.StringIO()
    status = check.run(["hpa_iso"], checks=(obligations.storage_zero_at_reference, broken, crashing), out=out)
    text = out.getvalue()
    assert status == 1
    assert "FAIL" in text and "9 broken on purpose" in text and "RuntimeError: boom" in text
    assert "1 of 3 obligations hold" in text


def test_unknown_model_is_a_usage_error():
    proc = subprocess.run([PNEUPASS, "check", "hpa_nope"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2 and "hpa_adb, " in proc.stderr and "hpa_iso, " in proc.stderr


def test_a_system_family_is_named_with_where_its_proofs_are():
    """The teleoperation and leg families are systems: ``pneupass check`` names their proofs instead of
    failing inside the single-rig obligations (and leaves them out when no model is named)."""
    proc = subprocess.run([PNEUPASS, "check", "leg_iso"], capture_output=True, text=True, cwd=ROOT)
    assert proc.returncode == 2 and "leg family" in proc.stderr and "tests/test_leg.py" in proc.stderr
    assert "Traceback" not in proc.stderr
