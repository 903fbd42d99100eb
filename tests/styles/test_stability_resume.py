"""The stability study (python3 -m soilbag stability) survives being stopped (issue 12,
item 9): each finished case and preparation is a restart point (run_state.json, the
RunState of the main job and the biaxial study); run again after a kill it keeps
them and runs only the interrupted case, from its start.

Quick size, 1 rank, the baseline and the case that shares its prepared sample
(load_x10): killed (the whole process group, SIGKILL) once the baseline is a restart
point, so during load_x10; run again to its end."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from soilbag.io.runner import ROOT, driver_path


def study(out):
    return subprocess.Popen([sys.executable, "-m", "soilbag", "stability", "--size", "quick", "--np", "1",
                             "--cases", "baseline", "load_x10", "--out", str(out),
                             "--build", str(driver_path(None, "liggghts").parent)],
                            env={**os.environ, "PYTHONPATH": str(ROOT / "postproc")}, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


def test_stopped_study_redoes_no_finished_case(tmp_path):
    out = tmp_path / "stab"
    state = out / "quick" / "run_state.json"
    proc = study(out)
    deadline = time.monotonic() + 300
    while True:
        if state.exists() and "baseline" in json.loads(state.read_text()).get("cases", {}):
            break
        if proc.poll() is not None:
            pytest.fail("the study ended before it could be stopped:\n" + proc.stdout.read()[-2000:])
        assert time.monotonic() < deadline, "the baseline never finished"
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    base = out / "quick" / "baseline"
    stamps = {p: p.stat().st_mtime_ns for p in base.rglob("*") if p.is_file()}
    saved = json.loads(state.read_text())
    assert not saved.get("finished") and "load_x10" not in saved["cases"]
    assert "baseline" in saved["preps"]

    again = study(out)
    text, _ = again.communicate(timeout=600)
    assert again.returncode == 0, text[-3000:]
    assert "continuing the interrupted stability study" in text
    assert "baseline: finished before (restart point), kept" in text
    assert "prepared in" not in text                            # the baseline's sample not prepared again
    assert {p: p.stat().st_mtime_ns for p in base.rglob("*") if p.is_file()} == stamps   # nothing of it rewritten
    final = json.loads(state.read_text())
    assert final["finished"] and sorted(final["cases"]) == ["baseline", "load_x10"]
    assert final["cases"]["baseline"] == saved["cases"]["baseline"]
    rows = [line for line in (out / "quick" / "summary.md").read_text().splitlines() if line.startswith("| ")]
    assert [r.split("|")[1].strip() for r in rows[1:]] == ["baseline", "load_x10"]
    assert all(r.split("|")[3].strip() == "yes" for r in rows[1:]), rows
