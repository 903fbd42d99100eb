"""The engines study's statistics (soilbag.studies.engines): paired differences by seed and
their verdicts, checked on made-up per-seed outputs whose differences are known, and its
command line's refusals."""
from __future__ import annotations

import math

import numpy as np
import pytest

from soilbag.studies import engines as st


def made_up(shift: float, twin_noise: float, n: int = 8) -> dict:
    rng = np.random.default_rng(1)
    per_seed = {}
    for s in range(n):
        base = {k: float(rng.normal(0.15, 0.02)) for k, *_ in st.OUTPUTS}
        lmp = {k: v + shift + (0.001 if s % 2 else -0.001) for k, v in base.items()}
        twin = {k: v + twin_noise * (1 if s % 2 else -1) for k, v in base.items()}
        per_seed[s] = {"liggghts": base, "lammps": lmp, "twin": twin}
    return per_seed


def test_paired_difference_is_the_mean_of_the_per_seed_differences_with_students_interval():
    rows = st.aggregate(made_up(shift=0.01, twin_noise=0.02))
    r = next(r for r in rows if r["output"] == "strain_peak")
    e = r["lammps-liggghts"]
    assert e["n"] == 8 and e["mean"] == pytest.approx(0.01)
    sd = np.std([0.001 if s % 2 else -0.001 for s in range(8)], ddof=1)
    assert e["sd"] == pytest.approx(sd)
    assert e["ci95"] == pytest.approx(2.365 * sd / math.sqrt(8))       # t(7) = 2.365
    assert e["verdict"] == "above 0"
    t = r["twin-liggghts"]
    assert t["mean"] == pytest.approx(0.0, abs=1e-12) and t["verdict"] == "within the scatter"


def test_a_shift_inside_the_scatter_is_within_it_and_a_negative_one_below():
    rows = st.aggregate(made_up(shift=0.0002, twin_noise=0.0))
    assert all(r["lammps-liggghts"]["verdict"] == "within the scatter" for r in rows)
    rows = st.aggregate(made_up(shift=-0.01, twin_noise=0.0))
    assert all(r["lammps-liggghts"]["verdict"] == "below 0" for r in rows)


def test_only_seeds_both_variants_finished_are_paired():
    per_seed = made_up(shift=0.01, twin_noise=0.0, n=5)
    del per_seed[2]["lammps"]
    r = st.aggregate(per_seed)[0]
    assert r["lammps-liggghts"]["seeds"] == [0, 1, 3, 4] and r["liggghts"]["n"] == 5 and r["lammps"]["n"] == 4


def test_markdown_and_figure(tmp_path):
    per_seed = made_up(shift=0.01, twin_noise=0.02)
    rows = st.aggregate(per_seed)
    prov = {"seeds_finished": 8, "seeds_text": "0-7", "np": 1, "twin_np": 2, "command": "x", "date": "d",
            "machine": "m", "runs_wall_s_sum": 1.0}
    md = "\n".join(st.markdown(rows, prov))
    assert "| strain at the peak |" in md and "above 0" in md and "within the scatter" in md
    assert st.figure(tmp_path, per_seed, rows).stat().st_size > 10_000


@pytest.mark.parametrize("args,message", [
    (["--seeds", "3"], "at least two"),
    (["--seeds", "3", "3"], "each once"),
    (["--np", "2", "--twin-np", "2"], "equals --np"),
])
def test_command_line_refusals(capsys, args, message):
    with pytest.raises(SystemExit) as e:
        st.main(args)
    assert e.value.code == 2
    assert message in capsys.readouterr().err
