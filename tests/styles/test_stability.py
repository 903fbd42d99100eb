"""Stiff and extreme cases (soilbag.studies.stability, short versions): with the time
step chosen by fix timestep/critical each runs stably, and with a fixed time
step of 1.5 times the critical one it stops at once with the fix's message.

Each case prepares a small soilbag (a 0.12 m x 0.05 m bag of 58 disks, 30 soil
disks; decks/sample_prep) and runs one fast load cycle on it
(decks/soilbag_cyclic).  "Stable" means: the engine lost no particle (it stops
on one), no dangerous neighbour build, the kinetic energy never exceeds the
largest plate work put in or taken out, no soil particle outside the bag (the
leak check of fix bag/chain).  Cases run two at a time at 1 rank, and the
baseline and the overlapping start also at 2 ranks.
"""
from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import pytest

from soilbag.studies import stability as sb

@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    out = tmp_path_factory.mktemp("stability")
    jobs = [(c, 1) for c in sb.CASES if c.name != "baseline"]
    jobs += [(sb.BY_NAME["baseline"], 2), (sb.BY_NAME["overlap_start"], 2)]
    cache: dict = {}
    # the cases that share the baseline's sample need it: run the baseline first
    results = {("baseline", 1): sb.run_case(sb.BY_NAME["baseline"], "quick", out / "np1", 1, prep_cache=cache,
                                            log=lambda s: None)}
    with ThreadPoolExecutor(max_workers=2) as pool:
        futures = {(c.name, n): pool.submit(sb.run_case, c, "quick", out / f"np{n}", n,
                                            prep_cache=cache if n == 1 else None, log=lambda s: None)
                   for c, n in jobs}
        results.update({k: f.result() for k, f in futures.items()})
    print("\n" + sb.HEADER)
    for o in results.values():
        print(o.row() + (f" ERROR {o.error}" if o.error else ""))
    return results


CASES = [(c.name, 1) for c in sb.CASES] + [("baseline", 2), ("overlap_start", 2)]


@pytest.mark.parametrize("name,ranks", CASES, ids=[f"{n}-np{r}" for n, r in CASES])
def test_case_runs_stably_with_the_estimated_time_step(outcomes, name, ranks):
    o = outcomes[(name, ranks)]
    assert not o.error, o.error
    assert 0.99 * o.fraction * o.dt_crit <= o.dt <= o.fraction * o.dt_crit   # dt_fraction of the decks (0.5)
    assert o.dangerous == 0
    assert o.outside == 0
    assert o.ke_max <= o.work, (o.ke_max, o.work)
    assert o.ok


@pytest.mark.parametrize("name,ranks", CASES, ids=[f"{n}-np{r}" for n, r in CASES])
def test_case_beyond_the_limit_stops_with_the_message(outcomes, name, ranks):
    o = outcomes[(name, ranks)]
    assert not o.error, o.error
    assert o.beyond_stops, o.beyond_message
    assert "Fix timestep/critical dtc: the time step" in o.beyond_message
    assert "set by the" in o.beyond_message and "largest spring" in o.beyond_message


def test_stiff_bonds_set_the_limit_on_a_bag_particle(outcomes):
    """Bonds x1000 (kn A = 5e8 N/m, as the soil contacts, on 440 kg/m^3 disks):
    a bag particle's row sets the limit, and it is below the baseline's."""
    stiff, base = outcomes[("bond_x1000", 1)], outcomes[("baseline", 1)]
    assert "(type 1)" in stiff.set_by
    assert stiff.dt_crit < base.dt_crit


def test_stiffer_contacts_shorten_the_step_by_sqrt_10(outcomes):
    """All contact stiffnesses x10: the soil contacts set both limits, so the
    critical time step scales as 1/sqrt(10) (the contact set differs a little)."""
    ratio = outcomes[("contact_x10", 1)].dt_crit / outcomes[("baseline", 1)].dt_crit
    assert ratio == pytest.approx(10 ** -0.5, rel=0.15)


def test_same_outcome_at_one_and_two_ranks(outcomes):
    for name in ("baseline", "overlap_start"):
        a, b = outcomes[(name, 1)], outcomes[(name, 2)]
        # the two preparations diverge from round-off on (a granular packing is chaotic): the
        # estimates of the two prepared samples agree only as packings of the same kind do
        assert a.dt_crit == pytest.approx(b.dt_crit, rel=0.25)
        assert a.ok and b.ok and a.beyond_stops and b.beyond_stops
