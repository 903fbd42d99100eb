"""The main job survives being stopped (issue 12, item 9): `python3 -m soilbag run`
writes restart points at its block boundaries (each judged sample, the accepted
sample, each finished cyclic case: runs/<out>/run_state.json, written to a
temporary file and renamed), and run again after a kill it continues from the
last one; a block interrupted half-way is run again from its start in an emptied
folder.  At 1 rank the engine is deterministic, so the resumed job's outputs must
be byte-identical to an uninterrupted job's.

A small scene (B 0.2 m, H 0.06 m, 60 soil disks, one cycle at 4x the paper's rate),
1 rank: the whole process group (python, mpirun, the engine) is killed with SIGKILL
half-way through the sample preparation, the same command run again and killed
half-way through the cyclic test, and run again to its end."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from soilbag.io.readers import read_table
from soilbag.io.runner import ROOT

ARGS = ["--np", "1", "--B", "0.2", "--H", "0.06", "--count", "60", "--seed", "3", "--tries", "1", "--cycles", "1",
        "--rate", "9.6e4", "--no-friction"]
COMPARED = ["prep_seed3/prep_state.txt", "prep_seed3/prep.txt", "prep_seed3/prep_atoms.dump",
            "cyclic_smooth/cyclic.txt", "cyclic_smooth/snapshots.txt", "cyclic_smooth/leaks.txt",
            "cyclic_smooth/snap_3_atoms.dump", "cyclic_smooth/snap_2_bonds.dump"]


def command(out: Path) -> list[str]:
    return [sys.executable, "-m", "soilbag", "run", *ARGS, "--out", str(out)]


def env() -> dict:
    return {**os.environ, "PYTHONPATH": str(ROOT / "postproc")}


def rows(path: Path, column: str = "t[s]") -> int:
    try:
        return len(read_table(path)[column])
    except (OSError, ValueError, KeyError):
        return 0


def kill_when(out: Path, ready, timeout: float = 300) -> None:
    """Starts the job in its own process group and kills the whole group (python,
    mpirun, the engine) with SIGKILL once ready() is true."""
    proc = subprocess.Popen(command(out), env=env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.monotonic() + timeout
    try:
        while not ready():
            assert proc.poll() is None, "the job ended before it could be killed"
            assert time.monotonic() < deadline, "the job never got there"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


def test_a_killed_main_job_continues_from_its_restart_point(tmp_path):
    whole, killed = tmp_path / "whole", tmp_path / "killed"
    res = subprocess.run(command(whole), env=env(), capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    n_whole = rows(whole / "cyclic_smooth" / "cyclic.txt")
    assert n_whole > 20

    # the same job, killed (process group, SIGKILL) half-way through its sample preparation ...
    kill_when(killed, lambda: rows(killed / "prep_seed3" / "prep.txt", "step") >= 10)
    state = json.loads((killed / "run_state.json").read_text())
    assert "prep" not in state and not (killed / "prep_seed3" / "soil_packed.restart").exists()
    # ... run again and killed once its cyclic test is about half-way ...
    kill_when(killed, lambda: rows(killed / "cyclic_smooth" / "cyclic.txt") >= n_whole // 2)
    state = json.loads((killed / "run_state.json").read_text())
    assert "prep" in state and "smooth" not in state.get("cases", {}) and not state.get("finished")
    assert 0 < rows(killed / "cyclic_smooth" / "cyclic.txt") < n_whole
    # ... and run to its end
    res = subprocess.run(command(killed), env=env(), capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "continuing the interrupted main job" in res.stdout
    assert "sample of seed 3: prepared before (restart point in run_state.json), kept" in res.stdout
    for name in COMPARED:
        assert (killed / name).read_bytes() == (whole / name).read_bytes(), f"{name} differs from the uninterrupted run"
    a, b = (json.loads((f / "summary.json").read_text()) for f in (whole, killed))
    for s in (a, b):
        s.pop("walls", None), s.pop("main", None)
    same = json.dumps(b, sort_keys=True, default=str).replace(str(killed), str(whole))
    assert json.dumps(a, sort_keys=True, default=str) == same, "summary.json differs beyond the folder names"
    assert json.loads((killed / "main.json").read_text())["resumed"] == 2
    assert json.loads((killed / "run_state.json").read_text())["finished"] is True
