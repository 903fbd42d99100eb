"""The neighbour-list settings every deck shares (decks/lib/granular_2d.in) miss
no contact: in a scene much faster than the decks (disks thrown together at
0.5 m/s), at every output the contacts the pair style computes are exactly the
touching pairs found by brute force over all pairs, at 1 and 2 ranks, and
their forces equal those of a conservative setting (twice the skin, a check
every step).  A deliberately unsafe setting (tiny skin, a list rebuilt every
37 steps without a check) must fail the same comparison: the check can fail."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import run
from soilbag.io.readers import read_dump
from soilbag.io.runner import ROOT

LIB = ROOT / "decks" / "lib"
CONSERVATIVE = "neighbor 0.002 bin\nneigh_modify every 1 delay 0 check yes\n"
# (rebuilt every 37 steps, so the outputs every 100 steps fall between rebuilds)
UNSAFE = "neighbor 0.00002 bin\nneigh_modify every 37 delay 0 check no\n"


def settings(folder, text):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "settings.in").write_text(text)
    return folder / "settings.in"


def frames(folder):
    """Per output step: touching pairs by brute force, and the pair style's contacts {(id1, id2): (fx, fy)}."""
    atoms = {f.step: f for f in read_dump(folder / "atoms.dump")}
    text = (folder / "contacts.dump").read_text().splitlines()
    contacts, k = {}, 0
    while k < len(text):
        if text[k].startswith("ITEM: TIMESTEP"):
            step, n = int(text[k + 1]), int(text[k + 3])
            found = {}
            for line in text[k + 9:k + 9 + n]:
                a, b, fx, fy = line.split()
                a, b = int(float(a)), int(float(b))
                sign = 1.0 if a < b else -1.0    # the force on the lower ID
                # (newton off: a contact between atoms of two ranks is listed by both)
                found[(min(a, b), max(a, b))] = (sign * float(fx), sign * float(fy))
            contacts[step] = found
            k += 9 + n
        else:
            k += 1
    out = {}
    for step, f in atoms.items():
        ids, x, y, r = f["id"].astype(int), f["x"], f["y"], f["radius"]
        dx, dy = x[:, None] - x[None, :], y[:, None] - y[None, :]
        touching = dx * dx + dy * dy < (r[:, None] + r[None, :]) ** 2
        i, j = np.nonzero(np.triu(touching, 1))
        brute = {(min(a, b), max(a, b)) for a, b in zip(ids[i], ids[j])}
        out[step] = (brute, contacts.get(step, {}))
    return out


def missed(result):
    return sum(len(brute - set(found)) for brute, found in result.values())


def test_shipped_settings_miss_no_contact(tmp_path, ranks):
    run("neighbour_contacts.in", tmp_path, np=ranks, libdir=LIB)
    result = frames(tmp_path)
    assert len(result) >= 40
    total = 0
    for step, (brute, found) in result.items():
        assert set(found) == brute, f"step {step}: missed {sorted(brute - set(found))[:5]}, extra {sorted(set(found) - brute)[:5]}"
        total += len(brute)
    assert total > 4000
    print(f"{len(result)} outputs, {total} contacts: the pair style's equal the brute-force touching pairs")


def test_shipped_settings_give_the_forces_of_a_conservative_setting(tmp_path):
    """The first 600 steps (before round-off differences of the summation order,
    which the neighbour lists change, have grown): same contacts, same forces.
    Without tangential stiffness: with it the two settings' forces part within
    the 600 steps (the next test), and a missed contact could not be told from
    that.  Why they part is not pinned down: not a kept history (both engines
    reset a separated pair's spring, tests/styles/test_tangential_history.py);
    a candidate is the summation order's round-off flipping a contact between
    sticking and sliding, which is amplified at once."""
    shipped, safe = tmp_path / "shipped", tmp_path / "conservative"
    run("neighbour_contacts.in", shipped, libdir=LIB, steps=600, kt=0)
    run("neighbour_contacts.in", safe, libdir=LIB, steps=600, kt=0, settings=settings(safe, CONSERVATIVE))
    a, b = frames(shipped), frames(safe)
    assert sorted(a) == sorted(b)
    worst = 0.0
    for step in a:
        fa, fb = a[step][1], b[step][1]
        assert set(fa) == set(fb), step
        if not fb:
            continue
        scale = max(abs(v) for pair in fb.values() for v in pair)
        worst = max(worst, max(abs(fa[k][c] - fb[k][c]) for k in fa for c in (0, 1)) / scale)
    print(f"largest force difference to the conservative setting: {worst:.1e} of the largest force")
    assert worst < 1e-9


def test_an_unsafe_setting_is_caught(tmp_path):
    run("neighbour_contacts.in", tmp_path, libdir=LIB, steps=1000, settings=settings(tmp_path, UNSAFE))
    n = missed(frames(tmp_path))
    print(f"unsafe setting: {n} contacts missed")
    assert n > 0


def test_with_friction_the_two_settings_part(tmp_path):
    """The reason the force comparison above runs without tangential stiffness:
    with it, the same contacts (no miss in either setting) carry forces that
    differ by more than 1e-6 N within 600 steps.  (Not because a separated pair
    keeps its spring in one setting: it does in neither, see
    tests/styles/test_tangential_history.py.)  If a future engine makes the two
    settings agree with friction too, this test fails and the comparison above
    can take friction back."""
    shipped, safe = tmp_path / "shipped", tmp_path / "conservative"
    run("neighbour_contacts.in", shipped, libdir=LIB, steps=600)
    run("neighbour_contacts.in", safe, libdir=LIB, steps=600, settings=settings(safe, CONSERVATIVE))
    a, b = frames(shipped), frames(safe)
    first = None
    for step in sorted(a):
        assert set(a[step][1]) == a[step][0] and set(b[step][1]) == b[step][0]   # no miss in either
        fa, fb = a[step][1], b[step][1]
        common = set(fa) & set(fb)
        if common and max(abs(fa[k][c] - fb[k][c]) for k in common for c in (0, 1)) > 1e-6:
            first = step
            break
    print(f"with friction the forces first differ at step {first}")
    assert first is not None
