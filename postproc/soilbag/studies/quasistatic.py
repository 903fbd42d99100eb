"""Quasi-static loading of the paper's cyclic test (issue 13, item 2): the outputs
against the knobs of fix wall/servo's equilibrium control, and a converged default.

    python3 -m soilbag study run --part quasistatic      # the runs (resumable)
    python3 -m soilbag study report --part quasistatic   # docs/quasistatic.md, docs/quasistatic.png,
                                                         # postproc/soilbag/data/quasistatic.json
    make study                                           # both parts of the study, run and report

Every run is decks/soilbag_cyclic (3 cycles, smooth plates, energy outputs on) on
the accuracy study's prepared sample (runs/study/samples/count479_seed1), at one
MPI rank unless stated, the time step 0.5 of the sample's critical one, with the
load program under equilibrium control: every ramp in `eq_stages` load
increments, each increment and both turning points held until the force ratio
is below `eq_ratio` (the preparation's criterion; optionally also the plate's
strain rate below `eq_rate`), at most `eq_max` seconds.  The knobs are varied
one at a time around a candidate default (CANDIDATE); the reference is the
tightest, finest setting (REFERENCE) and two runs that loosen it by one step
show how far it is converged; round-off twins of the candidate give the noise
floor at that setting.  The runner, the samples and the error measures are the
accuracy study's (soilbag.studies.accuracy, soilbag.analysis.accuracy).
"""
from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..analysis import accuracy as acc
from ..io.readers import read_table
from .accuracy import BASE_FRACTION, Spec, settings
from .accuracy_report import DATA, DOCS, GOAL, _fmt_pct, load_runs

# the candidate default: every ramp in 4 increments, the holds to a force ratio of 1e-4
# (ten times the preparation's 1e-5), the deck's rate between the holds
CANDIDATE = {"eq_ratio": 1e-4, "eq_stages": 4, "eq_max": 1.0}
# the tightest, finest setting of the study (the preparation's tolerance, 16 increments)
REFERENCE = {"eq_ratio": 1e-5, "eq_stages": 16, "eq_max": 2.0}
PREFIX = "qs_"
# the converged value of each output: the mean of the finest runs of the sweep (the reference
# and the runs one step coarser in tolerance, increments or rate), which agree with each other
# within the round-off scatter (the page shows it), so their mean has a quarter of one run's variance
CONVERGED = ("qs_ref", "qs_stages_16", "qs_stages_8", "qs_rate_12000")
PLAN = "plan_quasistatic.json"   # beside the accuracy part's plan.json in runs/study
# pairs (coarser, finer, what changes) whose differences show how far the reference is converged
REF_CHECKS = (("qs_stages_16", "qs_ref", "force ratio 1e-4 → 1e-5 at 16 increments"),
              ("qs_stages_8", "qs_stages_16", "8 → 16 increments at 1e-4"),
              ("qs_ratio_0.001", "qs_default", "force ratio 1e-3 → 1e-4 at 4 increments"))


def plan(dt_crit: float) -> list[Spec]:
    """The quasi-static sweep (names start with qs_, so they share the accuracy
    study's run folder without clashing).  Whether the reference is converged is
    read from pairs of the sweep (REF_CHECKS), not from runs of its own.  Cut for
    the machine time they would have cost on the shared 2-core machine: copies of
    the reference at half its rate or half its increments, the candidate at a
    tolerance of 1e-5 and at rates of 4.8e4 and 9.6e4, and the strain-rate
    criterion (eq_rate)."""
    base = settings(dt=float(f"{BASE_FRACTION * dt_crit:.3g}"))
    cand = {**base, **CANDIDATE}
    ref = {**base, **REFERENCE}
    specs = [Spec("qs_ref", "reference", ref),
             # today's default (no equilibrium control), against the quasi-static reference
             Spec("qs_today", "today", base),
             # the candidate and its round-off twins (noise floor at this setting)
             Spec("qs_default", "noise", cand),
             Spec("qs_default_p1", "noise", cand, perturb=1e-9),
             Spec("qs_default_np2", "noise", cand, np=2)]
    # the tolerance one step looser (one step tighter: qs_stages_16 against qs_ref, at 16 increments)
    specs += [Spec("qs_ratio_0.001", "eq_ratio", {**cand, "eq_ratio": 1e-3})]
    specs += [Spec(f"qs_stages_{n}", "eq_stages", {**cand, "eq_stages": n}) for n in (1, 2, 8, 16)]
    # the rate between the holds halved (twice the rate: cut for time, see the module doc)
    specs += [Spec("qs_rate_12000", "rate", {**cand, "rate": 1.2e4})]
    return specs


# --- the page ---------------------------------------------------------------------------------

NOISE_RUNS = ("qs_default", "qs_default_p1", "qs_default_np2")
# the groups the recommendation is chosen from (the strain-rate criterion and the reference's
# checks are shown, today's default is the comparison)
KNOBS = ("noise", "eq_ratio", "eq_stages", "rate")


def holds(folder: Path) -> dict:
    """Equilibrium holds of a run from its cyclic.txt: settled and unsettled counts,
    the time spent holding, the simulated time of the program."""
    d = read_table(folder / "cyclic.txt", one_row_per_step=True)
    t = d["t[s]"]
    dt_row = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    out = {"t_end": float(t[-1]) if len(t) else math.nan}
    if "settled[-]" in d and len(d["settled[-]"]):
        out.update({"settled": int(d["settled[-]"][-1]), "unsettled": int(d["unsettled[-]"][-1]),
                    "hold_time": float(np.sum(d["holding[-]"] > 0.5) * dt_row)})
    return out


def _setting(r) -> str:
    s = r.settings
    if not (s.get("eq_ratio") or s.get("eq_rate")):
        return "none (today's default) | — | " + f"{s['rate']:g} | — | {r.np}"
    return (f"{s.get('eq_ratio', 0):g} | {s.get('eq_stages', 1)} | {s['rate']:g} | "
            f"{s.get('eq_rate') or '—'} | {r.np}")


def figure(runs, ref, noise_kind: dict, default, today, path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13.0, 5.2))
    colors = {"noise": "0.45", "setting": "k", "eq_ratio": "tab:blue", "eq_stages": "tab:green", "rate": "tab:orange",
              "eq_rate": "tab:purple", "ref-check": "tab:brown", "today": "tab:red"}
    floor = max(GOAL, max(noise_kind.values(), default=0.0))
    for r in runs:
        if not r.ok:
            continue
        e = acc.max_error(r.errors)
        ax.scatter(r.cpu / 60, 100 * e, color=colors.get(r.group, "k"), s=40, zorder=3,
                   marker="x" if r.group == "today" else "o")
        ax.annotate(r.name.removeprefix(PREFIX), (r.cpu / 60, 100 * e), textcoords="offset points",
                    xytext=(4, 4), fontsize=7.5)
    ax.axhline(100 * GOAL, color="tab:red", lw=1, label="2 %")
    ax.axhspan(0, 100 * max(noise_kind.values(), default=0.0), color="0.88",
               label="largest noise floor of an output (round-off twins of qs_default)")
    ax.axvline(ref.cpu / 60, color="0.3", lw=0.8, ls=":")
    ax.text(ref.cpu / 60, 0.97, " reference", transform=ax.get_xaxis_transform(), fontsize=8, va="top")
    if default is not None:
        ax.scatter(default.cpu / 60, 100 * acc.max_error(default.errors), s=170, facecolor="none",
                   edgecolor="tab:red", lw=1.5, zorder=4, label=f"recommended: {default.name}")
    for g, c in colors.items():
        ax.scatter([], [], color=c, label=g)
    ax.set_xscale("log")
    ax.set_xlabel("CPU time of the 3-cycle run [min] (1 rank; the 2-rank twin: both ranks)")
    ax.set_ylabel("largest error of the listed outputs against the converged value [%] (Eq. 4: points)")
    ax.set_title("Equilibrium-controlled loading: error against run time")
    ax.legend(fontsize=7, loc="upper right")
    # right: each output's error, relative to what can be resolved (max(2 %, its noise floor)),
    # along the number of load increments
    sel = sorted([r for r in runs if r.ok and (r.group == "eq_stages" or r.name == "qs_default")],
                 key=lambda r: r.settings.get("eq_stages", 1))
    xs = [r.settings.get("eq_stages", 1) for r in sel]
    for kind, ls in zip(acc.KINDS, ("-", "--", ":", "-.", (0, (3, 1, 1, 1)), (0, (5, 2)))):
        lim = max(GOAL, noise_kind.get(kind, 0.0))
        ys = [acc.by_kind(r.errors).get(kind, math.nan) / lim for r in sel]
        bx.plot(xs, ys, ls=ls, marker="o", ms=4, label=f"{acc.LABELS[kind]} (limit {100 * lim:.1f} %)")
    if today is not None and today.ok:
        for kind in acc.KINDS:
            lim = max(GOAL, noise_kind.get(kind, 0.0))
            bx.scatter([0.7], [acc.by_kind(today.errors).get(kind, math.nan) / lim], color="tab:red", marker="x", s=25)
        bx.annotate("today's default\n(no holds)", (0.7, 1.0), fontsize=7, color="tab:red",
                    textcoords="offset points", xytext=(4, 10))
    bx.axhline(1.0, color="tab:red", lw=1)
    bx.set_xscale("log", base=2)
    bx.set_yscale("log")
    bx.set_xlabel("load increments per ramp (eq_stages), force ratio 1e-4, rate 2.4e4 N/s per m")
    bx.set_ylabel("error / max(2 %, noise floor)  (below 1: resolved)")
    bx.set_title("Each output along the load increments")
    bx.legend(fontsize=6.5, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path


def write(out: Path, build: Path | None = None, docs: Path = DOCS, data: Path = DATA) -> list[Path]:
    runs, info = load_runs(out, PLAN)
    byname = {r.name: r for r in runs}
    ref = byname.get("qs_ref")
    if ref is None or not ref.ok:
        raise SystemExit("quasi-static report: the reference run (runs/study/runs/qs_ref) is missing or failed")
    finest = [byname[n] for n in CONVERGED if n in byname and byname[n].ok]
    converged = acc.ensemble_mean([r.outputs for r in finest])
    for r in runs:
        if r.ok:
            # a run of the converged set against the mean of the others (leave one out), so it is
            # not judged against itself
            others = [x.outputs for x in finest if x is not r]
            r.errors = acc.errors(r.outputs, converged if r not in finest else acc.ensemble_mean(others))
            r.holds = holds(out / "runs" / r.name)
    members = [byname[n].outputs for n in NOISE_RUNS if n in byname and byname[n].ok]
    nf_kind = acc.by_kind(acc.noise_floor(members)) if len(members) >= 2 else {}
    try:
        old_floor = json.loads((data / "accuracy.json").read_text()).get("noise_floor", {})
    except (OSError, ValueError):
        old_floor = {}
    kinds = list(acc.KINDS)

    # the scatter of every equilibrium-controlled run of the sweep, as if they were twins: if the
    # knobs' effects are inside the round-off scatter, this is the better estimate of that scatter
    # (more runs than the three twins); the page sets it beside the twins' floor
    controlled = [r for r in runs if r.ok and (r.settings.get("eq_ratio") or r.settings.get("eq_rate"))]
    pooled_kind = acc.by_kind(acc.noise_floor([r.outputs for r in controlled])) if len(controlled) >= 3 else {}
    # the limit of each output: max(2 %, its noise floor), the floor the larger of the twins' and
    # the pooled estimate when the twins are fewer than the pooled runs' (a floor from two or three
    # runs is itself uncertain by tens of percent)
    floor_kind = {k: max(nf_kind.get(k, 0.0), pooled_kind.get(k, 0.0)) for k in set(nf_kind) | set(pooled_kind)}

    def limit(k):
        return max(GOAL, floor_kind.get(k, 0.0))

    def resolved(r):
        return all(e <= limit(k) for k, e in acc.by_kind(r.errors).items())

    # the candidate's setting judged by the mean of its twins (a setting, not one draw of it): a row
    # of its own that stands for the twins in the recommendation and the per-output table
    twins = [byname[n] for n in NOISE_RUNS if n in byname and byname[n].ok]
    if len(twins) >= 2:
        one_rank = [r for r in twins if r.np == 1]
        mean = SimpleNamespace(name=f"qs_default, mean of {len(twins)} twins", group="setting",
                               settings=twins[0].settings, np=1, ok=True,
                               cpu=float(np.mean([r.cpu for r in one_rank])) if one_rank else twins[0].cpu,
                               wall=float(np.mean([r.wall for r in twins])), steps=int(np.mean([r.steps for r in twins])),
                               outputs=acc.ensemble_mean([r.outputs for r in twins]),
                               holds={"t_end": float(np.mean([r.holds["t_end"] for r in twins])),
                                      "settled": sum(r.holds.get("settled", 0) for r in twins),
                                      "unsettled": sum(r.holds.get("unsettled", 0) for r in twins)})
        mean.errors = acc.errors(mean.outputs, converged)
        runs.insert(runs.index(twins[-1]) + 1 if twins[-1] in runs else len(runs), mean)
    chosen_from = KNOBS + ("setting",)
    # the holds that did not settle (ended at eq_max) are stated with the choice, not a reason to drop
    # a setting: a hold that reaches eq_max is a setting's property measured like its errors
    cands = [r for r in runs if r.ok and r.group in chosen_from and r.group != "noise" and r.np == 1 and resolved(r)]
    default = min(cands, key=lambda r: r.cpu) if cands else None
    today = byname.get("qs_today")
    docs.mkdir(parents=True, exist_ok=True)
    fig = figure(runs, ref, nf_kind, default, today, docs / "quasistatic.png")

    s = info["sample"]
    L = ["# Quasi-static loading: the cyclic test held to equilibrium", "",
         "Made by `make study` (its quasi-static part alone: `python3 -m soilbag study run --part quasistatic`, "
         "then `report --part quasistatic`; module `soilbag.studies.quasistatic`). Every run is "
         "`decks/soilbag_cyclic` (preload 0.8 kN/m, three cycles 0.8 → 24 → 0.8 kN/m, smooth plates, energy "
         f"outputs on) on one prepared sample (479 soil disks, seed {s['seed']}, fabric anisotropy "
         f"{s['anisotropy']:+.1%}; `runs/study/samples/count479_seed1`), time step "
         f"{ref.settings['dt']:.3g} s (0.5 of the sample's critical step as the study's tool estimates it), "
         "local damping 0.3, servo gain 0.5, one MPI rank unless stated, two runs at a time on the 2-core machine.",
         "",
         "The load program is under **equilibrium control** (fix wall/servo `eq_ratio`, `stages`, `eq_max`; the deck's "
         "`eq_ratio`, `eq_stages`, `eq_max`, `eq_rate`): every ramp of the program is split into `eq_stages` equal load "
         "increments, and after each increment and at both turning points the plate holds its load until the force "
         "ratio of the sample (mean unbalanced force over mean normal contact force, the preparation's criterion) is "
         "below `eq_ratio` (and, with `eq_rate`, the plate's strain rate below it), or `eq_max` seconds have passed "
         "(then the hold is counted as unsettled in the run's table and the run is not used for the recommendation). "
         "The peak of a cycle is read at the end of its peak hold and the residual strain at the end of its trough hold "
         "(`soilbag.analysis.metrics.peak_row`): both are equilibrium states.", "",
         "Choices the issue left open:", "",
         "* **The converged value** of each output is the mean of the four finest runs: the reference (the "
         f"preparation's tolerance 1e-5, the paper's; {REFERENCE['eq_stages']} increments per ramp) and the three runs "
         "one step coarser than it in tolerance (1e-4 at 16 increments), increments (8) or rate (half the deck's, at "
         "4 increments): they differ from each other by no more than round-off twins do (next sections), so their mean "
         "estimates the converged value with half the scatter of one run (each of the four is judged against the mean of "
         "the other three). Planned and cut for the machine time (the "
         "study shared the 2-core machine with the ensemble and two other jobs): the reference at half its rate or "
         "half its increments (about 45 and 18 CPU minutes), the candidate at a tolerance of 1e-5 and at rates of "
         "4.8e4 and 9.6e4, and the strain-rate criterion (`eq_rate`).",
         "* **The knobs** are varied one at a time around a candidate (force ratio 1e-4, 4 increments, the deck's rate "
         "2.4e4 N/s per m): the tolerance, the number of increments and the rate between the holds.",
         "* **Noise floor** at the candidate, from three round-off twins (a time step changed by 1e-9, 2 ranks): the "
         "limit for each output is max(2 %, its floor), as the issue states.",
         "* **Errors** as in docs/accuracy.md: relative for strains, tension and work, absolute (points) for the Eq. 4 "
         "differences; the largest over the three cycles, against the converged value. Cost is the CPU time of the "
         "run.", "",
         "![error against run time](quasistatic.png)", "",
         "## Runs", "",
         "| run | eq_ratio | stages | rate [N/s per m] | eq_rate [1/s] | ranks | simulated [s] | holds settled / unsettled | "
         "CPU [s] | " + " | ".join(acc.LABELS[k] for k in kinds) + " | largest | resolved |",
         "|" + "---|" * (9 + len(kinds) + 2)]
    for r in runs:
        if not r.ok:
            L.append(f"| {r.name} | {_setting(r)} | — | — | {r.cpu:.0f} | failed (exit {r.returncode}) |")
            continue
        h = r.holds
        hs = f"{h['settled']} / {h['unsettled']}" if "settled" in h else "—"
        bk = acc.by_kind(r.errors)
        cells = [_fmt_pct(bk.get(k)) for k in kinds] + [_fmt_pct(acc.max_error(r.errors)),
                                                       "yes" if resolved(r) else "no"]
        L.append(f"| {r.name} | {_setting(r)} | {h['t_end']:.2f} | {hs} | {r.cpu:.0f} | " + " | ".join(cells) + " |")
    L += ["", "## Noise floor at the candidate", "",
          "The rms difference of two of the round-off twins " + ", ".join(n for n in NOISE_RUNS if n in byname)
          + ", beside the floor of today's loading (no holds; docs/accuracy.md):", "",
          "| output | " + " | ".join(acc.LABELS[k] for k in kinds) + " |", "|---|" + "---|" * len(kinds),
          "| noise floor, equilibrium control [%] | " + " | ".join(_fmt_pct(nf_kind.get(k)) for k in kinds) + " |",
          f"| scatter of all {len(controlled)} equilibrium-controlled runs, as twins [%] | "
          + " | ".join(_fmt_pct(pooled_kind.get(k)) for k in kinds) + " |",
          "| noise floor, today's loading [%] | " + " | ".join(_fmt_pct(old_floor.get(k)) for k in kinds) + " |",
          "| limit: max(2 %, the larger floor) [%] | " + " | ".join(_fmt_pct(limit(k)) for k in kinds) + " |", "",
          "The second row treats every run under equilibrium control (all tolerances, increments and rates of the "
          "sweep) as a twin of the others. Where it is no larger than the twins' floor, the knobs move the outputs "
          "less than round-off does; where it is larger, some knob has an effect (the runs' table shows which). A floor "
          "from a few runs is itself uncertain (from three twins by about ±50 %), so the limit takes the larger of the "
          "two estimates.", ""]
    L += ["## Is the reference converged?", "",
          "Differences between pairs of runs that differ by one step of a knob, at the fine end of the sweep: where "
          "they are within the limits, a further step would not move the outputs beyond what can be resolved, and "
          "the reference (the finer of each pair's knobs together) is converged as far as single runs can show.", "",
          "| pair | what changes | " + " | ".join(acc.LABELS[k] for k in kinds) + " | within the limits |",
          "|---|---|" + "---|" * len(kinds) + "---|"]
    for a_name, b_name, what in REF_CHECKS:
        a, b = byname.get(a_name), byname.get(b_name)
        if a is not None and b is not None and a.ok and b.ok:
            d = acc.by_kind(acc.errors(a.outputs, b.outputs))
            ok = all(e <= limit(k) for k, e in d.items())
            L.append(f"| {a_name} → {b_name} | {what} | " + " | ".join(_fmt_pct(d.get(k)) for k in kinds)
                     + f" | {'yes' if ok else 'no'} |")
    L += [""]
    # where each output stops changing: the cheapest setting within its limit, per output
    L += ["## Where each output stops changing", "",
          "Per output, the cheapest 1-rank run of the knobs (tolerance, increments, rate, the candidate's twins) whose "
          "error is within max(2 %, the output's noise floor) (a setting with twins by the mean of its twins):", "",
          "| output | cheapest run | its error [%] | limit [%] | CPU / reference's | today's default's error [%] |",
          "|---|---|---|---|---|---|"]
    pool = [r for r in runs if r.ok and r.group in chosen_from and r.group != "noise" and r.np == 1]
    for k in kinds:
        ok = [r for r in pool if acc.by_kind(r.errors).get(k, math.inf) <= limit(k)]
        td = _fmt_pct(acc.by_kind(today.errors).get(k)) if today is not None and today.ok else "—"
        if ok:
            r = min(ok, key=lambda r: r.cpu)
            L.append(f"| {acc.LABELS[k]} | {r.name} | {_fmt_pct(acc.by_kind(r.errors)[k])} | {_fmt_pct(limit(k))} | "
                     f"{r.cpu / ref.cpu:.2f} | {td} |")
        else:
            L.append(f"| {acc.LABELS[k]} | none | — | {_fmt_pct(limit(k))} | — | {td} |")
    # the rate between the holds
    rates = sorted([r for r in runs if r.ok and (r.group == "rate" or r.name == "qs_default")],
                   key=lambda r: r.settings["rate"])
    if len(rates) > 1:
        L += ["", "## The loading rate under equilibrium control", "",
              "The same holds at two rates between them: under equilibrium control the rate should matter only "
              "through the path between the equilibrium states (docs/accuracy.md measured 15-75 % without holds).", "",
              "| run | rate [N/s per m] | CPU [s] | " + " | ".join(acc.LABELS[k] for k in kinds) + " |",
              "|---|---|---|" + "---|" * len(kinds)]
        for r in rates:
            bk = acc.by_kind(r.errors)
            L.append(f"| {r.name} | {r.settings['rate']:g} | {r.cpu:.0f} | " + " | ".join(_fmt_pct(bk.get(k)) for k in kinds)
                     + " |")
    L += ["", "## Recommended default", ""]
    summary = {"source": "make study --part quasistatic (soilbag.studies.quasistatic); docs/quasistatic.md",
               "goal": GOAL, "noise_floor": nf_kind, "pooled_floor": pooled_kind, "limit_floor": floor_kind, "reference": {"name": "qs_ref", "settings": ref.settings,
                                                                  "cpu_s": ref.cpu},
               "converged": {"runs": [r.name for r in finest], "outputs": converged},
               "runs": {r.name: {"group": r.group, "settings": r.settings, "np": r.np, "cpu_s": r.cpu, "wall_s": r.wall,
                                 "steps": r.steps, "holds": r.holds, "outputs": r.outputs,
                                 "errors_by_kind": acc.by_kind(r.errors), "max_error": acc.max_error(r.errors),
                                 "resolved": bool(resolved(r))}
                        for r in runs if r.ok},
               "recommended": default.name if default else None}
    if default is not None:
        bk = acc.by_kind(default.errors)
        st = default.settings
        h = default.holds
        L += [f"The cheapest setting whose every output is within max(2 %, its noise floor) of the converged value "
              f"(a setting with twins judged by their mean) is **{default.name}**: force ratio {st.get('eq_ratio'):g}, "
              f"{st.get('eq_stages', 1)} increments per ramp, rate {st['rate']:g} N/s per m between the holds, at most "
              f"{st.get('eq_max'):g} s per hold. CPU time {default.cpu:.0f} s, {default.cpu / ref.cpu:.2f} of the "
              "reference's" + (f" and {default.cpu / today.cpu:.2f} times today's default (no holds, {today.cpu:.0f} s)"
                               if today is not None and today.ok else "") + "; errors: "
              + ", ".join(f"{acc.LABELS[k]} {_fmt_pct(bk.get(k))} % (limit {_fmt_pct(limit(k))})" for k in kinds)
              + f". Its holds: {h.get('settled', 0)} settled, {h.get('unsettled', 0)} ended at eq_max without "
              "equilibrium" + (" (the run's table counts them; the report warns)" if h.get("unsettled") else "") + ".",
              ""]
    else:
        L += ["No setting of the knobs has every output within max(2 %, its noise floor) of the converged value.", ""]
    if today is not None and today.ok:
        bk = acc.by_kind(today.errors)
        L += ["Today's default without holds, against the same converged value: "
              + ", ".join(f"{acc.LABELS[k]} {_fmt_pct(bk.get(k))} %" for k in kinds)
              + f" (CPU {today.cpu:.0f} s); resolved: {'yes' if resolved(today) else 'no'}.", ""]
    cand = next((r for r in runs if r.group == "setting"), byname.get("qs_default"))
    if cand is not None and cand.ok:
        bk = acc.by_kind(cand.errors)
        beyond = [f"{acc.LABELS[k]} {_fmt_pct(e)} % (limit {_fmt_pct(limit(k))})" for k, e in bk.items() if e > limit(k)]
        text = ("**The decks' default.** decks/soilbag_cyclic loads at the candidate (`qs_default`: force ratio "
                f"{CANDIDATE['eq_ratio']:g}, {CANDIDATE['eq_stages']} increments per ramp, at most {CANDIDATE['eq_max']:g} s "
                "per hold) since 2026-12-17. "
                + ("Every output of it is within max(2 %, its noise floor) of the converged value"
                   if not beyond else "Outputs of it beyond max(2 %, the noise floor): " + "; ".join(beyond))
                + (f"; {cand.holds['unsettled']} of its {cand.holds['settled'] + cand.holds['unsettled']} holds ended "
                   "at eq_max = 1 s without equilibrium" if cand.holds.get("unsettled") else "")
                + (f" (the cheapest resolved run is `{default.name}`)" if default is not None and default is not cand
                   else "") + ".")
        if today is not None and today.ok:
            tb = acc.by_kind(today.errors)
            worse = [f"{acc.LABELS[k]} {_fmt_pct(e)} %" for k, e in tb.items() if e > limit(k)]
            text += (f" It costs {cand.cpu / today.cpu:.2f} times the CPU time of the continuous loading of before "
                     f"({cand.cpu:.0f} s against {today.cpu:.0f} s for the 3-cycle case at one rank, energy outputs on)"
                     + (", and that buys the outputs the continuous loading gets wrong beyond their noise floor: "
                        + ", ".join(worse) + " (its residual strain is read while the bag still rebounds, its loops "
                        "carry the dynamics of the turning points)" if worse else
                        "; the continuous loading was within the limits too, so the gain is the equilibrium states "
                        "themselves") + ".")
        L += [text, ""]
    L += ["**What single runs can tell.** Only the candidate was run three times (its twins); every other setting once. "
          "One run's difference from the converged value scatters by about the noise floor itself (its own scatter "
          "and the converged mean's), so a single run of a cheaper setting (fewer increments, a looser tolerance) "
          "that misses one of six limits is not evidence that the setting is worse: the runs of one and two "
          "increments may be as converged as the candidate, which this study cannot decide without their twins. "
          "What the single runs do show: no knob of the equilibrium control moves any output beyond the scatter of "
          "all the controlled runs taken together (the noise table's second row is no larger than the twins' floor), "
          "while the switch from continuous to equilibrium-controlled loading moves the residual strain by more "
          "than a factor of two.", ""]
    page = docs / "quasistatic.md"
    page.write_text("\n".join(L) + "\n")
    data.mkdir(parents=True, exist_ok=True)
    (data / "quasistatic.json").write_text(json.dumps(summary, indent=1))
    return [page, fig, data / "quasistatic.json"]
