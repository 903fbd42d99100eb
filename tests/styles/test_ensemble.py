"""The ensemble runner (python3 -m soilbag ensemble, issue 13 item 3) resumes after
being stopped part-way without redoing finished samples, and its statistics are
those of the seeds' own summaries (recomputed here by hand)."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from soilbag.io.runner import ROOT

RUN = ["--", "--B", "0.2", "--H", "0.06", "--count", "60", "--cycles", "1", "--rate", "9.6e4", "--no-friction"]


def ensemble(out, seeds, **kw):
    return subprocess.Popen([sys.executable, "-m", "soilbag", "ensemble", "--out", str(out), "--np", "1",
                             "--seeds", *map(str, seeds), *RUN], env={**os.environ, "PYTHONPATH": str(ROOT / "postproc")},
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True, **kw)


def test_ensemble_resumes_without_redoing_finished_seeds(tmp_path):
    out = tmp_path / "ens"
    proc = ensemble(out, [3, 4])
    state = out / "run_state.json"
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline:          # stop it once the first seed is a restart point
        if state.exists() and json.loads(state.read_text()).get("seeds", {}).get("3"):
            break
        if proc.poll() is not None:
            pytest.fail("the ensemble ended before it could be stopped:\n" + proc.stdout.read()[-2000:])
        time.sleep(0.5)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    first = out / "seed_3" / "cyclic_smooth" / "cyclic.txt"
    stamp = first.stat().st_mtime_ns
    assert not (out / "results.json").exists()
    # the results so far need two finished seeds: one is refused, naming the count, and nothing runs
    res = subprocess.run([sys.executable, "-m", "soilbag", "ensemble", "--out", str(out), "--np", "1", "--seeds", "3",
                          "4", "--results-so-far", *RUN], env={**os.environ, "PYTHONPATH": str(ROOT / "postproc")},
                         capture_output=True, text=True, timeout=60)
    assert res.returncode != 0 and "1 seed(s) finished so far; an interval needs 2" in res.stderr + res.stdout
    assert not (out / "results.json").exists() and first.stat().st_mtime_ns == stamp
    again = ensemble(out, [3, 4])
    text, _ = again.communicate(timeout=900)
    assert again.returncode == 0, text[-3000:]
    assert "seed 3: finished before (restart point), kept" in text
    assert first.stat().st_mtime_ns == stamp                  # seed 3 not run again
    res = json.loads((out / "results.json").read_text())
    rows = {(r["case"], r["cycle"], r["output"]): r for r in res["rows"]}
    peak = rows[("smooth", 1, "strain_peak[-]")]
    by_hand = [json.loads((out / f"seed_{s}" / "summary.json").read_text())["runs"]["smooth"]["cycles"][0]
               ["strain_peak[-]"] for s in (3, 4)]
    assert peak["n"] == 2 and peak["mean"] == pytest.approx(np.mean(by_hand))
    assert peak["sd"] == pytest.approx(abs(by_hand[0] - by_hand[1]) / math.sqrt(2))
    assert peak["ci95"] == pytest.approx(12.706 * peak["sd"] / math.sqrt(2))
    assert by_hand[0] != by_hand[1]                         # two samples, two draws
    assert "peak strain" in (out / "results.md").read_text()
