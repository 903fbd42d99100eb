"""The paper's findings judged over an ensemble, and one run set beside the
ensemble (issue 13, item 4): verdicts, prediction intervals and the settings a
run must share with the ensemble, against hand-computed values."""
from __future__ import annotations

import json
import math
from types import SimpleNamespace

import pytest

from soilbag.analysis import findings as fd
from soilbag.analysis.statistics import (NOT_DECIDED, NOT_REPRODUCED, REPRODUCED, combined_verdict, interval,
                                         prediction_halfwidth)
from soilbag.analysis.summary import comparable_settings, settings_differences
from soilbag.presentation import report
from soilbag.studies.ensemble import FINDINGS_CASE, aggregate, judge


def test_prediction_interval_of_one_more_run():
    # values 1..5: mean 3, sd sqrt(2.5); t(4) = 2.776; one run: 2.776 * sqrt(2.5) * sqrt(1.2) = 4.8083
    iv = interval([1, 2, 3, 4, 5])
    assert prediction_halfwidth(iv) == pytest.approx(2.776 * math.sqrt(2.5) * math.sqrt(1.2), rel=1e-12)
    assert prediction_halfwidth(iv) == pytest.approx(4.80818, abs=1e-5)
    assert math.isnan(prediction_halfwidth(interval([3.0])))


@pytest.mark.parametrize("verdicts, expect", [
    ([REPRODUCED, REPRODUCED], REPRODUCED),
    ([REPRODUCED, NOT_DECIDED], NOT_DECIDED),
    ([NOT_DECIDED, NOT_REPRODUCED, REPRODUCED], NOT_REPRODUCED),
    ([], NOT_DECIDED)])
def test_a_finding_needs_all_its_criteria(verdicts, expect):
    assert combined_verdict(verdicts) == expect


def test_every_finding_has_criteria_and_the_criteria_hold_as_claimed():
    assert sorted({c.finding for c in fd.CRITERIA}) == list(range(1, 9)) == sorted(fd.FINDINGS)
    c = fd.Criterion(1, "x[-]", "x", "above", 1.3)
    assert c.holds(1.31) is True and c.holds(1.3) is False and c.holds(None) is None
    assert fd.Criterion(3, "y[-]", "y", "below", 0.0).holds(-1e-9) is True
    assert all("|" not in c.meaning for c in fd.CRITERIA)    # they go into markdown tables


def test_findings_over_seeds_by_hand():
    # finding 1 (slope ratio > 1.3): 1.8, 1.9, 2.0: mean 1.9, sd 0.1, ci 4.303 * 0.1 / sqrt 3 = 0.2484: low 1.65
    # finding 6: plastic_first 0.15 (above 0.02, sd 0.01) and later/first 0.2, 0.3, 0.25 (mean 0.25,
    # ci 4.303 * 0.05 / sqrt 3 = 0.124: contains 0.25): not decided
    per_seed = {1: {(FINDINGS_CASE, 0, "slope_ratio[-]"): 1.8, (FINDINGS_CASE, 0, "plastic_first[-]"): 0.14,
                    (FINDINGS_CASE, 0, "plastic_later_over_first_max[-]"): 0.2},
                2: {(FINDINGS_CASE, 0, "slope_ratio[-]"): 1.9, (FINDINGS_CASE, 0, "plastic_first[-]"): 0.15,
                    (FINDINGS_CASE, 0, "plastic_later_over_first_max[-]"): 0.3},
                3: {(FINDINGS_CASE, 0, "slope_ratio[-]"): 2.0, (FINDINGS_CASE, 0, "plastic_first[-]"): 0.16,
                    (FINDINGS_CASE, 0, "plastic_later_over_first_max[-]"): 0.25}}
    judged = {f["finding"]: f for f in judge(aggregate(per_seed))}
    one = judged[1]["criteria"][0]
    assert one["mean"] == pytest.approx(1.9) and one["ci95"] == pytest.approx(4.303 * 0.1 / math.sqrt(3))
    assert judged[1]["verdict"] == REPRODUCED
    assert [c["verdict"] for c in judged[6]["criteria"]] == [REPRODUCED, NOT_DECIDED]
    assert judged[6]["verdict"] == NOT_DECIDED
    # criteria without samples (finding 7 here): not decided, n = 0
    assert judged[7]["verdict"] == NOT_DECIDED and judged[7]["criteria"][0]["n"] == 0


def test_settings_that_differ_are_named():
    scene = {"B[m]": 0.4, "H[m]": 0.1, "n_bag[-]": 180, "soil_count[-]": 479, "materials": "m.in"}
    a = comparable_settings(scene, {"smooth": {"rate": "2.4e4", "eq_ratio": "1e-4", "mu_bw": "0"}})
    b = comparable_settings(scene, {"smooth": {"rate": "24000", "eq_ratio": "0.0001", "mu_bw": "0.0"},
                                    "friction": {"mu_bw": "0.2"}})
    assert settings_differences(a, b) == []            # equal numbers in other spellings; a lacks 'friction'
    c = comparable_settings({**scene, "B[m]": 0.3}, {"smooth": {"rate": "1.2e4", "eq_ratio": "1e-4", "mu_bw": "0"}})
    assert settings_differences(c, b) == ["scene B[m]: 0.3 vs 0.4", "smooth rate: 1.2e4 vs 24000"]


def _ensemble_file(tmp_path, settings):
    rows = [{"case": "smooth", "cycle": 1, "output": "strain_peak[-]", "n": 8, "mean": 0.30, "sd": 0.01,
             "ci95": 0.0082, "values": {}},
            {"case": "smooth", "cycle": 1, "output": "T_dem[N/m]", "n": 8, "mean": 800.0, "sd": 20.0,
             "ci95": 16.7, "values": {}}]
    path = tmp_path / "ensemble.json"
    path.write_text(json.dumps({"provenance": {"seeds": 8, "command": "make ensemble", "date": "today"},
                                "settings": settings, "rows": rows, "findings": []}))
    return path


def test_a_run_beside_the_ensemble_is_flagged_only_outside_the_range_of_one_run(tmp_path, monkeypatch):
    scene = {"B[m]": 0.4, "H[m]": 0.1}
    variables = {"rate": "24000", "eq_ratio": "1e-4"}
    path = _ensemble_file(tmp_path, comparable_settings(scene, {"smooth": variables}))
    run = SimpleNamespace(scene=object(), variables=variables)
    monkeypatch.setattr(report, "scene_summary", lambda s: scene)
    # one run's 95 % range of the peak strain: 0.30 +- 2.365 * 0.01 * sqrt(1 + 1/8) = +-0.02509
    # (the interval of the mean, +-0.0082, would wrongly flag 0.32)
    monkeypatch.setattr(report, "run_summary", lambda r: {
        "cycles": [{"cycle[-]": 1, "strain_peak[-]": 0.32}], "tension_at_peaks": [{"cycle[-]": 1, "T_dem[N/m]": 900.0}]})
    text = "\n".join(report.ensemble_section({"smooth": run}, None, path))
    strain = next(line for line in text.splitlines() if "peak strain" in line)
    tension = next(line for line in text.splitlines() if "bag tension" in line)
    assert "**outside**" not in strain and "0.2749 to 0.3251" in strain
    assert "**outside**" in tension                   # 900 against 800 +- 50.2
    assert "falls outside the range of one run for: smooth cycle 1 bag tension at the peak" in text
    # another rate: no comparison, and the difference named
    other = SimpleNamespace(scene=object(), variables={**variables, "rate": "12000"})
    text = "\n".join(report.ensemble_section({"smooth": other}, None, path))
    assert "differ from the ensemble" in text and "smooth rate: 12000 vs 24000" in text
    assert "| smooth |" not in text
    assert "Not known: no ensemble" in "\n".join(report.ensemble_section({"smooth": run}, None, tmp_path / "none"))


def test_the_findings_table_of_the_ensemble_and_of_one_run_beside_it():
    judged = [{"finding": 1, "text": "T nonlinear", "verdict": REPRODUCED,
               "criteria": [{"key": "slope_ratio[-]", "meaning": "slope ratio", "claim": "above", "threshold": 1.3,
                             "n": 8, "mean": 1.84, "ci95": 0.2, "sd": 0.24, "verdict": REPRODUCED}]},
              {"finding": 6, "text": "plastic strain", "verdict": NOT_DECIDED,
               "criteria": [{"key": "a[-]", "meaning": "a", "claim": "above", "threshold": 0.02, "n": 8, "mean": 0.1,
                             "ci95": 0.01, "sd": 0.01, "verdict": REPRODUCED},
                            {"key": "b[-]", "meaning": "b", "claim": "below", "threshold": 0.25, "n": 8, "mean": 0.25,
                             "ci95": 0.1, "sd": 0.1, "verdict": NOT_DECIDED}]}]
    plain = report.findings_table(judged)
    assert len(plain) == 2 + 3 and all(line.count("|") == 9 for line in plain)
    assert plain[2].startswith("| 1. T nonlinear | **reproduced** | slope ratio (`slope_ratio[-]`) | above 1.3 | 8 |")
    assert plain[4].startswith("| | | b (`b[-]`) | below 0.25 |")
    beside = report.findings_table(judged, {"slope_ratio[-]": 1.9, "a[-]": None})
    assert all(line.count("|") == 10 for line in beside)
    assert beside[2].endswith("| reproduced | 1.9 |") and beside[3].endswith("| reproduced | — |")


def _fake_ensemble(folder, seeds, finished, peaks, run_args=("--cycles", "1")):
    """An ensemble folder as the runner leaves it: restart points and a summary per finished seed."""
    folder.mkdir()
    state = {"format": "soilbag ensemble restart points 1",
             "options": {"seeds": list(seeds), "np": 1, "run_args": list(run_args)},
             "seeds": {str(s): 60.0 for s in finished}}
    (folder / "run_state.json").write_text(json.dumps(state))
    for s in finished:
        (folder / f"seed_{s}").mkdir()
        summary = {"scene": {"B[m]": 0.4}, "runs": {"smooth": {"variables": {"rate": "24000"},
                   "cycles": [{"cycle[-]": 1, "strain_peak[-]": peaks[s]}]}}, "findings": {"slope_ratio[-]": 1.5}}
        (folder / f"seed_{s}" / "summary.json").write_text(json.dumps(summary))


def test_ensembles_run_in_pieces_merge_into_one_result(tmp_path):
    import subprocess
    import sys
    from soilbag.io.runner import ROOT
    peaks = {1: 0.30, 2: 0.32, 5: 0.31, 6: 0.33}
    _fake_ensemble(tmp_path / "a", range(1, 9), [1, 2], peaks)       # planned 1-8, stopped after two
    _fake_ensemble(tmp_path / "b", [5, 6, 7, 8], [5, 6], peaks)
    _fake_ensemble(tmp_path / "c", [2, 3], [2], peaks)                # seed 2 again
    _fake_ensemble(tmp_path / "d", [9], [], peaks, run_args=("--cycles", "3"))

    def ens(*args):
        return subprocess.run([sys.executable, "-m", "soilbag", "ensemble", "--np", "1", *args, "--", "--cycles", "1"],
                              capture_output=True, text=True, env={"PYTHONPATH": str(ROOT / "postproc"),
                                                                   "PATH": "/usr/bin:/bin"})
    res = ens("--out", str(tmp_path / "a"), "--results-so-far", "--merge", str(tmp_path / "b"))
    assert res.returncode == 0, res.stderr
    out = json.loads((tmp_path / "a" / "results.json").read_text())
    row = next(r for r in out["rows"] if r["output"] == "strain_peak[-]")
    assert row["n"] == 4 and row["mean"] == pytest.approx(0.315)
    assert out["provenance"]["seed_list"] == [1, 2, 5, 6] and out["provenance"]["partial"] is True
    assert out["provenance"]["planned_seeds"] == list(range(1, 9))
    assert "**Partial**: the seeds finished so far (1, 2, 5, 6) of the 8 planned" in \
        (tmp_path / "a" / "results.md").read_text()
    res = ens("--out", str(tmp_path / "a"), "--results-so-far", "--merge", str(tmp_path / "c"))
    assert res.returncode != 0 and "seed(s) 2 are also finished in" in res.stderr
    res = ens("--out", str(tmp_path / "a"), "--results-so-far", "--merge", str(tmp_path / "d"))
    assert res.returncode != 0 and "holds an ensemble started with other options" in res.stderr
