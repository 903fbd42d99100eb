"""The quasi-static part of the study (soilbag.studies.quasistatic): its plan, and
the report's accuracy section for a run under equilibrium control."""
from __future__ import annotations

import json

from soilbag.presentation.report import accuracy_section
from soilbag.studies import quasistatic as qs


def test_the_plan_varies_one_knob_at_a_time_around_the_candidate():
    specs = {s.name: s for s in qs.plan(4e-6)}
    assert len(specs) == len(qs.plan(4e-6))                       # unique names
    assert all(n.startswith(qs.PREFIX) for n in specs)
    cand = specs["qs_default"].settings
    ref = specs["qs_ref"].settings
    # the reference is the tightest tolerance and the most increments of the plan
    eq = [s.settings for s in specs.values() if s.settings.get("eq_ratio")]
    assert ref["eq_ratio"] == min(s["eq_ratio"] for s in eq)
    assert ref["eq_stages"] == max(s["eq_stages"] for s in eq)
    # each knob run differs from the candidate in its own knob only
    knob = {"eq_ratio": "eq_ratio", "eq_stages": "eq_stages", "rate": "rate", "eq_rate": "eq_rate"}
    for s in specs.values():
        if s.group in knob:
            diff = {k for k in set(cand) | set(s.settings) if cand.get(k) != s.settings.get(k)}
            assert diff == {knob[s.group]}, s.name
    # the twins: the same settings, a perturbed time step or 2 ranks
    assert specs["qs_default_p1"].settings == cand and specs["qs_default_p1"].perturb > 0
    assert specs["qs_default_np2"].settings == cand and specs["qs_default_np2"].np == 2
    # today's default loads continuously (eq_ratio 0, one increment) whatever the deck's default
    assert (specs["qs_today"].variables()["eq_ratio"], specs["qs_today"].variables()["eq_stages"]) == (0, 1)
    v = specs["qs_default"].variables()
    assert (v["eq_ratio"], v["eq_stages"], v["eq_max"]) == (1e-4, 4, 1.0)


def test_the_report_quotes_the_study_run_of_the_same_settings(tmp_path, monkeypatch):
    study = {"goal": 0.02, "noise_floor": {"eps_peak": 0.01, "eps_res": 0.05, "T_peak": 0.03, "W": 0.1,
                                           "dyy": 0.2, "dxx": 0.15},
             "reference": {"settings": {"eq_ratio": 1e-5, "eq_stages": 16}},
             "runs": {"qs_default": {"group": "noise", "np": 1,
                                     "settings": {"eq_ratio": 1e-4, "eq_stages": 4, "eq_max": 1.0, "rate": 24000.0,
                                                  "alpha": 0.3, "servo_alpha": 0.5},
                                     "errors_by_kind": {"eps_peak": 0.012, "eps_res": 0.08, "T_peak": 0.01, "W": 0.05,
                                                        "dyy": 0.1, "dxx": 0.1}}}}
    path = tmp_path / "quasistatic.json"
    path.write_text(json.dumps(study))
    monkeypatch.setattr("soilbag.presentation.report.QUASISTATIC_FILE", path)
    variables = {"eq_ratio": "1e-4", "eq_stages": "4", "eq_max": "1", "eq_rate": "0", "rate": "2.4e4",
                 "alpha": "0.3", "servo_alpha": "0.5", "dt_fraction": "0.5", "dt": "0"}
    text = "\n".join(accuracy_section(variables))
    assert "the quasi-static study's run `qs_default`" in text
    assert "| peak strain | 1.20 | 1.00 | yes |" in text              # within 2 %
    assert "| residual strain | 8.00 | 5.00 | no |" in text          # above max(2 %, 5 %)
    text = "\n".join(accuracy_section({**variables, "eq_stages": "8"}))
    assert "has no run at these settings (force ratio 0.0001, 8 load increments" in text


def test_a_setting_with_twins_is_quoted_by_the_mean_of_its_twins(tmp_path, monkeypatch):
    settings = {"eq_ratio": 1e-4, "eq_stages": 4, "eq_max": 1.0, "rate": 24000.0, "alpha": 0.3, "servo_alpha": 0.5}
    errs = {"eps_peak": 0.05, "eps_res": 0.05, "T_peak": 0.05, "W": 0.05, "dyy": 0.05, "dxx": 0.05}
    study = {"goal": 0.02, "noise_floor": {k: 0.01 for k in errs}, "limit_floor": {k: 0.06 for k in errs},
             "reference": {"settings": {"eq_ratio": 1e-5, "eq_stages": 16}},
             "runs": {"qs_default": {"group": "noise", "np": 1, "settings": settings,
                                     "errors_by_kind": {k: 0.2 for k in errs}},
                      "qs_default, mean of 3 twins": {"group": "setting", "np": 1, "settings": settings,
                                                      "errors_by_kind": errs}}}
    path = tmp_path / "quasistatic.json"
    path.write_text(json.dumps(study))
    monkeypatch.setattr("soilbag.presentation.report.QUASISTATIC_FILE", path)
    text = "\n".join(accuracy_section({"eq_ratio": "1e-4", "eq_stages": "4", "eq_max": "1", "rate": "24000",
                                       "alpha": "0.3", "servo_alpha": "0.5"}))
    assert "run `qs_default, mean of 3 twins`" in text
    # the limit is the larger floor (6 %), not the twins' alone (1 %)
    assert "| peak strain | 5.00 | 6.00 | yes |" in text
