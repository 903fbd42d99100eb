"""fix stress/region through the driver, at 1 and 2 ranks, against independent answers:
hand-computed tensors of static contacts (forces kn * overlap), LIGGGHTS' own
compute pair/gran/local and compute stress/atom, and the equilibrium of a
packing between stock plates (the plate forces from the overlaps)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import DECKS, error_message, run
from soilbag.io.readers import read_dump, read_table, read_thermo
from stress_helpers import COLUMNS_2D, read_spec, write_spec

KN = 1e6
R = 0.01


def rel(a, b, scale=None) -> float:
    scale = scale if scale is not None else max(np.max(np.abs(b)), 1e-300)
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / scale)


# --- two disks ------------------------------------------------------------------

@pytest.mark.parametrize("angle", [30.0, 125.0])
def test_two_disks_give_branch_times_force_over_volume(tmp_path, engine, ranks, angle):
    delta = 1e-4
    spec = write_spec(tmp_path, ["r1", "r2"])
    run("stress_two_disks.in", tmp_path, np=ranks, engine=engine, angle=angle, delta=delta, spec=spec)
    out = read_spec(tmp_path / "stress.txt")
    a = math.radians(angle)
    n = np.array([math.cos(a), math.sin(a)])
    d, f = (2 * R - delta) * n, KN * delta * n
    for region, V in (("r1", 0.1 * 0.08), ("r2", math.pi * 0.03 ** 2)):
        g = lambda c: out[f"{region}_{c}"][-1]  # noqa: E731
        want = np.outer(d, f) / V
        got = np.array([[g("sxx"), g("sxy") + g("wxy")], [g("sxy") - g("wxy"), g("syy")]])
        err = rel(got, want)
        print(f"{region}, {angle} deg: tensor error {err:.1e} (relative to max |sigma| = {np.abs(want).max():.6g} Pa)")
        assert err < 1e-12
        s1 = float(d @ f) / V
        assert g("s1") == pytest.approx(s1, rel=1e-12) and abs(g("s3")) < 1e-10 * s1
        assert g("theta") == pytest.approx(angle if angle <= 90 else angle - 180, abs=1e-9)
        assert g("p") == pytest.approx(s1 / 2, rel=1e-12) and g("q") == pytest.approx(s1 / 2, rel=1e-12)
        assert (g("contacts"), g("bonds"), g("particles"), g("Z")) == (1, 0, 2, 1)
        assert g("solid") == pytest.approx(2 * math.pi * R * R / V, rel=1e-12)
        assert g("fxx") == pytest.approx(n[0] ** 2, abs=1e-12) and g("fa") == pytest.approx(2.0, abs=1e-12)
        assert g("V") == pytest.approx(V, rel=1e-14)
    # the engine's compute pair/gran/local (in LAMMPS the package's): the one contact, its
    # branch and the force on its atom i, by hand (i is atom 1 or 2: the product is the same)
    c = read_table(tmp_path / "contact.txt")
    branch = np.array([c["x1[m]"][-1] - c["x2[m]"][-1], c["y1[m]"][-1] - c["y2[m]"][-1]])
    assert rel(np.outer(branch, [c["fx[N]"][-1], c["fy[N]"][-1]]), np.outer(d, f)) < 1e-9
    assert np.linalg.norm(branch) == pytest.approx(2 * R - delta, rel=1e-12)


def test_tangential_force_matches_compute_pair_gran_local(tmp_path, ranks):
    """Disk 1 slides across the branch: the contact carries a tangential
    (history) force.  The tensor equals (x1 - x2) (x) f / V with centres and
    force from LIGGGHTS' own compute pair/gran/local, which is defined in the
    same run (so it also checks that the fix leaves a user's compute working)."""
    spec = write_spec(tmp_path, ["r1", "r2"])
    run("stress_two_disks.in", tmp_path, np=ranks, vt=0.05, steps=200, every=50, spec=spec)
    out, c = read_spec(tmp_path / "stress.txt"), read_table(tmp_path / "contact.txt")
    assert np.array_equal(out["step"], c["step"])
    for k in range(len(c["step"])):
        d = np.array([c["x1[m]"][k] - c["x2[m]"][k], c["y1[m]"][k] - c["y2[m]"][k]])
        f = np.array([c["fx[N]"][k], c["fy[N]"][k]])
        tangential = abs(d[0] * f[1] - d[1] * f[0]) / np.linalg.norm(d)
        assert tangential > 1.0  # N: a real tangential force
        want = np.outer(d, f) / (0.1 * 0.08)
        g = lambda col: out[f"r1_{col}"][k]  # noqa: E731
        got = np.array([[g("sxx"), g("sxy") + g("wxy")], [g("sxy") - g("wxy"), g("syy")]])
        assert rel(got, want) < 1e-12
        assert abs(g("wxy")) > 0.01 * abs(g("sxy"))  # the skew part is the tangential couple
    print(f"step {int(c['step'][-1])}: tangential force {tangential:.3g} N, skew part {g('wxy'):.4g} Pa, "
          f"error {rel(got, want):.1e}")


def test_two_spheres_3d(tmp_path, ranks):
    delta, angle, elev = 1e-4, 30.0, 20.0
    spec = write_spec(tmp_path, ["r1", "r2"], dim=3, every="1")
    run("stress_two_spheres.in", tmp_path, np=ranks, angle=angle, elev=elev, delta=delta, spec=spec)
    out = read_spec(tmp_path / "stress.txt")
    a, e = math.radians(angle), math.radians(elev)
    n = np.array([math.cos(a) * math.cos(e), math.sin(a) * math.cos(e), math.sin(e)])
    d, f = (2 * R - delta) * n, KN * delta * n
    for region, V in (("r1", 0.1 * 0.08 * 0.1), ("r2", 4 / 3 * math.pi * 0.03 ** 3)):
        g = lambda c: out[f"{region}_{c}"][-1]  # noqa: E731
        want = np.outer(d, f) / V
        got = np.array([[g("sxx"), g("sxy"), g("sxz")], [g("sxy"), g("syy"), g("syz")],
                        [g("sxz"), g("syz"), g("szz")]])
        assert rel(got, want) < 1e-12
        for w in ("wxy", "wxz", "wyz"):
            assert abs(g(w)) < 1e-12 * np.abs(want).max()
        s1 = float(d @ f) / V
        assert g("s1") == pytest.approx(s1, rel=1e-12)
        assert abs(g("s2")) < 1e-10 * s1 and abs(g("s3")) < 1e-10 * s1
        assert np.allclose([g("n1x"), g("n1y"), g("n1z")], n, atol=1e-9)
        assert g("p") == pytest.approx(s1 / 3, rel=1e-12) and g("q") == pytest.approx(s1, rel=1e-12)
        assert g("solid") == pytest.approx(2 * 4 / 3 * math.pi * R ** 3 / V, rel=1e-12)
        assert g("fzz") == pytest.approx(n[2] ** 2, abs=1e-12)


# --- straddling rules by hand ------------------------------------------------------

def _straddle_expected(rule: str) -> dict[str, dict[str, float]]:
    """The four-disk configuration of stress_straddle.in, by hand."""
    s, delta, r = 0.0199, 1e-4, R
    A = np.array([0.03, 0.05])
    B = A + [s, 0]
    C = B + [s, 0]
    D = B + s * np.array([0.5, math.sqrt(3) / 2])
    contacts = [(A, B), (B, C), (B, D), (C, D)]

    def force_on(p, q):  # on p from q: kn delta along q->p
        return KN * delta * (p - q) / np.linalg.norm(p - q)

    def cpoint(p, q):  # middle of the overlap: r - delta/2 from p towards q
        return p + (r - delta / 2) * (q - p) / np.linalg.norm(q - p)

    def segment(h):  # disk area beyond a chord at distance h from the centre
        return r * r * math.acos(h / r) - h * math.sqrt(r * r - h * h)

    def lens(dist, r1, r2):
        a1 = math.acos((dist ** 2 + r1 ** 2 - r2 ** 2) / (2 * dist * r1))
        a2 = math.acos((dist ** 2 + r2 ** 2 - r1 ** 2) / (2 * dist * r2))
        return r1 ** 2 * a1 + r2 ** 2 * a2 - 0.5 * math.sqrt((-dist + r1 + r2) * (dist + r1 - r2) *
                                                             (dist - r1 + r2) * (dist + r1 + r2))

    disk = math.pi * r * r
    domains = {
        # block x >= 0.035: A's centre out, everything else in; A cut 0.005 from its centre
        "r1": dict(inside=lambda p: 0.035 <= p[0] <= 0.1 and 0 <= p[1] <= 0.1, V=0.065 * 0.1,
                   solid=3 * disk + segment(0.005)),
        # circle of radius 0.0125 around B: B whole, A, C, D cut (centres 0.0199 away)
        "r2": dict(inside=lambda p: np.linalg.norm(p - B) <= 0.0125, V=math.pi * 0.0125 ** 2,
                   solid=disk + 3 * lens(s, r, 0.0125)),
    }
    out = {}
    for name, dom in domains.items():
        inside, V = dom["inside"], dom["V"]
        S = np.zeros((2, 2))
        counted, ends = 0, 0
        centres = [p for p in (A, B, C, D) if inside(p)]
        for p, q in contacts:
            f, c = force_on(p, q), cpoint(p, q)
            ends += int(inside(p)) + int(inside(q))
            if rule == "contact" and inside(c):
                S += np.outer(p - q, f)
                counted += 1
            elif rule == "centres" and inside(p) and inside(q):
                S += np.outer(p - q, f)
                counted += 1
            elif rule == "pfc" and (inside(p) or inside(q)):
                # each inside particle: (x_c - x_p) (x) (force on p), with PFC's minus sign
                if inside(p):
                    S -= np.outer(c - p, f)
                if inside(q):
                    S -= np.outer(c - q, -f)
                counted += 1
        if rule == "pfc":
            S *= (dom["solid"] / V) / (len(centres) * disk)
        else:
            S /= V
        out[name] = dict(sxx=S[0, 0], syy=S[1, 1], sxy=0.5 * (S[0, 1] + S[1, 0]), wxy=0.5 * (S[0, 1] - S[1, 0]),
                         contacts=counted, particles=len(centres), Z=ends / len(centres),
                         solid=dom["solid"] / V, V=V)
    return out


@pytest.mark.parametrize("rule", ["contact", "centres", "pfc"])
def test_straddling_rules_give_hand_values(tmp_path, ranks, rule):
    spec = write_spec(tmp_path, ["r1", "r2"], every="1")
    run("stress_straddle.in", tmp_path, np=ranks, rule=rule, spec=spec)
    out = read_spec(tmp_path / "stress.txt")
    want = _straddle_expected(rule)
    for region, values in want.items():
        scale = max(abs(values["sxx"]), abs(values["syy"]), 1.0)
        for col, v in values.items():
            got = out[f"{region}_{col}"][-1]
            tol = 1e-12 * scale if col in ("sxx", "syy", "sxy", "wxy") else 1e-12 * max(abs(v), 1)
            assert got == pytest.approx(v, abs=tol), f"{rule} {region} {col}: {got} vs {v}"
        print(f"rule {rule}, {region}: sxx {out[f'{region}_sxx'][-1]:.6g} syy {out[f'{region}_syy'][-1]:.6g} "
              f"Pa, {values['contacts']} contacts (hand values met to 1e-12)")


# --- rule particles: contacts with particles outside the group and walls ---------------

def test_particles_rule_gives_the_boundary_sum_in_equilibrium(tmp_path, engine, ranks):
    """stress_particles.in: a column of soil disks on a plate under a non-group disk and
    a row of soil disks between two non-group disks, every force kn delta, every soil
    disk in equilibrium.  The independent answer is the boundary sum of statics,
    sigma V = -sum over the forces from outside the soil of x_c (x) f_c (the plate's
    at y = 0, the non-group disks' at their contact points), by hand; for the domain
    `right` (R3, R4: not a closed body) the half-branches by hand."""
    delta, r = 1e-4, R
    s = 2 * r - delta
    F = KN * delta
    spec = write_spec(tmp_path, ["all", "right"])
    alone = write_spec(tmp_path, ["right"], fix="s2", file="stress2.txt", name="spec2.in")
    spec.write_text(spec.read_text() + alone.read_text())
    run("stress_particles.in", tmp_path, np=ranks, engine=engine, delta=delta, spec=spec, every=1)
    out = read_spec(tmp_path / "stress.txt")
    # fix s2 (right alone: the pair pass over the atoms near it only) gives the same to the bit
    out2 = read_spec(tmp_path / "stress2.txt")
    for c in COLUMNS_2D:
        assert out2[f"right_{c}"][-1] == out[f"right_{c}"][-1], c
    # boundary forces on the soil: plate (0.03, 0) up, top disk at y_top down;
    # the row's end disks at x_l (push +x) and x_r (push -x)
    y3 = r - delta + 2 * s
    boundary = [((0.03, 0.0), (0.0, F)), ((0.03, y3 + r - delta / 2), (0.0, -F)),
                ((0.065 + r - delta / 2, 0.05), (F, 0.0)), ((0.065 + 5 * s - (r - delta / 2), 0.05), (-F, 0.0))]
    S = -sum(np.outer(xc, fc) for xc, fc in boundary)
    V = 0.2 * 0.1
    g = lambda c: out[f"all_{c}"][-1]  # noqa: E731
    got = np.array([[g("sxx"), g("sxy") + g("wxy")], [g("sxy") - g("wxy"), g("syy")]])
    print(f"{engine} np{ranks} all: sxx {g('sxx'):.9g} syy {g('syy'):.9g} Pa; boundary sum {S[0, 0] / V:.9g} "
          f"{S[1, 1] / V:.9g} Pa")
    assert rel(got, S / V) < 1e-12
    # the lengths between the outer contact points: row 4 s, column y3 + r - delta/2
    assert g("sxx") == pytest.approx(F * 4 * s / V, rel=1e-12)
    assert g("syy") == pytest.approx(F * (y3 + r - delta / 2) / V, rel=1e-12)
    # 3 + 4 soil disks; contacts: column 2 inner + plate + top, row 3 inner + 2 ends
    assert (g("particles"), g("contacts"), g("bonds")) == (7, 9, 0)
    assert g("Z") == pytest.approx(14 / 7, rel=1e-14)  # every soil disk has two contacts
    assert g("V") == pytest.approx(V, rel=1e-14)
    # right: R3 (x = 0.065 + 3 s) and R4: R3-R4 fully, R3's half-branch towards R2 and
    # R4's towards the end disk: F (s + 2 (r - delta/2)) = 2 s F
    h = lambda c: out[f"right_{c}"][-1]  # noqa: E731
    Vr = 0.09 * 0.1
    assert h("sxx") == pytest.approx(2 * s * F / Vr, rel=1e-12)
    assert abs(h("syy")) < 1e-12 * h("sxx") and abs(h("sxy")) < 1e-12 * h("sxx")
    assert (h("particles"), h("contacts")) == (2, 3)


def test_particles_rule_differs_from_centres_by_the_outside_contacts(tmp_path):
    """The same scene under rule centres: the soil's contacts with the non-group disks
    are not counted (both centres must be in the group), the plate's are: the
    difference is exactly the half-branches to the three non-group disks."""
    delta, r = 1e-4, R
    s, F = 2 * r - delta, KN * delta
    spec = write_spec(tmp_path, ["all", "right"])
    run("stress_particles.in", tmp_path, np=1, delta=delta, spec=spec, every=1, rule="centres")
    out = read_spec(tmp_path / "stress.txt")
    V = 0.2 * 0.1
    assert out["all_sxx"][-1] == pytest.approx(F * 3 * s / V, rel=1e-12)
    assert out["all_syy"][-1] == pytest.approx(F * (r - delta + 2 * s) / V, rel=1e-12)
    assert out["all_contacts"][-1] == 6


# --- whole packing against compute stress/atom --------------------------------------

@pytest.mark.parametrize("rule", ["centres", "contact"])
def test_whole_packing_equals_stress_atom(tmp_path, engine, ranks, rule):
    """Region INF holding the whole packing: both rules count every contact
    fully, so sigma V = -(sum of compute stress/atom over all atoms), which
    splits each contact half-half between its atoms (the xy entry is sum d_x f_y,
    the full tensor's xy = sxy + wxy).  The packing moves (settling, viscous
    normal damping), so the check also needs the very forces of the step.
    (Rule pfc differs here by its porosity correction: the disks pressed into
    the walls reach out of the box.  The hand-value test covers it.)"""
    spec = write_spec(tmp_path, ["whole"], columns=["sxx", "syy", "sxy", "wxy", "contacts", "V"])
    run("stress_packing.in", tmp_path, np=ranks, engine=engine, rule=rule, spec=spec)
    out, vir = read_spec(tmp_path / "stress.txt"), read_table(tmp_path / "virial.txt")
    rows = np.searchsorted(out["step"], vir["step"])
    assert np.array_equal(out["step"][rows], vir["step"]) and len(rows) >= 5
    V = 0.2 * 0.16
    assert np.all(out["whole_V"] == pytest.approx(V, rel=1e-14))
    worst = 0.0
    for ours, theirs in (("sxx", vir["Wxx[N]"]), ("syy", vir["Wyy[N]"]),
                         (None, vir["Wxy[N]"])):
        mine = (out["whole_sxy"] + out["whole_wxy"] if ours is None else out[f"whole_{ours}"])[rows] * V
        err = rel(mine, theirs, scale=np.abs(vir["Wyy[N]"]).max())
        worst = max(worst, err)
        assert err < 1e-12, f"{ours or 'sxy+wxy'}: {err}"
    assert out["whole_contacts"][-1] > 200
    print(f"rule {rule}: max difference to -sum(stress/atom)/V {worst:.1e} of max |W_yy| "
          f"over {len(rows)} samples, {int(out['whole_contacts'][-1])} contacts at the end")


# --- plates: equilibrium ------------------------------------------------------------

def test_plate_stress_with_stock_walls(tmp_path, ranks):
    """A packing at rest between two stock plates (periodic in x).  Stock walls
    report no contacts, so the fix sums the particle contacts only.  Exactly, at
    equilibrium (each particle's forces cancel),
        sum_int d_y f_y = sum_top y_i F_i - sum_bottom y_j G_j
    with the plate forces F_i, G_j from the overlaps; that is F H less the
    boundary layer of the plate-touching particles' half-branches, so
    sigma_yy(V = Lx H) = (F/Lx)(1 - h/H), h close to one mean diameter.  With
    the volume between the centre lines of the plate-touching particles,
    V = Lx (H - d_mean), the plate stress is met within 2 %: the same check the
    package's own plates allow with 'walls yes' and V = Lx H."""
    run("stress_plates.in", tmp_path, np=ranks, decks=DECKS, steps=8000, every=2000)
    d = read_table(tmp_path / "plates.txt")
    Lx, H = 13 * 0.0075, 7 * 0.0075 * math.sqrt(3) / 2 + 0.0075
    d_mean = (0.00765 + 0.0078 + 0.0075) / 3          # nominal: type fractions 0.3/0.35/0.35
    F, G = d["plate_force[N]"][-1], d["bottom_force[N]"][-1]
    assert abs(F - G) < 1e-6 * F, "not at equilibrium"
    assert d["E_kin[J]"][-1] < 1e-12 * F * H
    syy, moment = d["syy[Pa]"][-1], d["plate_moment[N]"][-1]
    identity_err = abs(syy * Lx * H / moment - 1)
    plate = F / Lx
    layer = 1 - moment / (F * H)                       # h/H
    centre_lines = syy * H / (H - d_mean)
    print(f"plate stress {plate:.6g} Pa; sigma_yy(V = Lx H) {syy:.6g} Pa = {syy / plate:.4f} of it; "
          f"equilibrium identity met to {identity_err:.1e}; boundary layer h/H = {layer:.4f} "
          f"(d_mean/H = {d_mean / H:.4f}); with V = Lx (H - d_mean): {centre_lines / plate - 1:+.2%}")
    assert identity_err < 1e-8
    assert syy < plate
    assert abs(centre_lines / plate - 1) < 0.02


# --- ranks, windows, outputs --------------------------------------------------------

def test_ranks_agree_on_a_settling_packing(tmp_path):
    """1, 2 and 3 ranks (3 oversubscribed): every column of the four domains
    agrees to round-off (only the order of summation and which rank counts a
    contact differ).  The settling packing is chaotic: round-off differences of
    the trajectories grow tenfold every ~500 steps (1e-16 at the start), so the
    run stops at 4000 steps where they are still below 1e-9."""
    regions = ["whole", "mid", "left", "cyl"]
    outs = {}
    for np_ in (1, 2, 3):
        folder = tmp_path / f"np{np_}"
        spec = write_spec(folder, regions)
        run("stress_packing.in", folder, np=np_, spec=spec, steps=4000, rule="pfc")
        outs[np_] = read_spec(folder / "stress.txt")
    for np_ in (2, 3):
        worst = 0.0
        for key, ref in outs[1].items():
            scale = 1.0 if key.split("_", 1)[-1] in COLUMNS_2D[9:] else max(np.abs(ref).max(), 1.0)
            worst = max(worst, rel(outs[np_][key], ref, scale=scale))
        print(f"{np_} ranks vs 1: max relative difference {worst:.1e}")
        assert worst < 1e-9
    assert outs[1]["mid_contacts"][-1] > 10 and outs[1]["cyl_particles"][-1] > 5


FRAGMENT = """
fix sb all stress/region 10 whole mid rule centres
fix sa all stress/region 100 whole mid rule centres average 10 5
variable a equal f_sb[1][2]
variable b equal f_sb[2][1]
variable c equal f_sa[1][2]
variable e equal f_sa[2][1]
fix p10 all print 10 "$(step) ${a} ${b}" file every10.txt screen no title "# step syy[Pa] mid_sxx[Pa]"
fix p100 all print 100 "$(step) ${c} ${e}" file every100.txt screen no title "# step syy[Pa] mid_sxx[Pa]"
fix ave all ave/time 100 1 100 f_sa[2] f_sa[1] mode vector file ave.txt
thermo_style custom step f_sa[1][2] f_sa[2][1]
thermo_modify format float %.15g
thermo 100
"""


def test_window_average_and_all_three_outputs(tmp_path):
    """`average 10 5` at N = 100 is the mean of the samples at steps 60, 70, 80,
    90, 100 of an instantaneous fix with N = 10; thermo, fix ave/time and fix
    print (through a variable) read the same values."""
    (tmp_path / "frag.in").write_text(FRAGMENT)
    res = run("stress_packing.in", tmp_path, spec=tmp_path / "frag.in", steps=1000, every=500)
    e10, e100 = read_table(tmp_path / "every10.txt"), read_table(tmp_path / "every100.txt")
    by_step = {int(s): k for k, s in enumerate(e10["step"])}
    checked = 0
    for k, step in enumerate(e100["step"]):
        window = [by_step[int(step) - m] for m in (40, 30, 20, 10, 0) if int(step) - m in by_step]
        if len(window) < 5:
            continue
        for col in ("syy[Pa]", "mid_sxx[Pa]"):
            want = e10[col][window].mean()
            assert e100[col][k] == pytest.approx(want, rel=1e-12, abs=1e-9), (step, col)
        checked += 1
    assert checked >= 8
    thermo = read_thermo(res.output)[-1]
    rows = {int(s): k for k, s in enumerate(thermo["Step"])}
    ave = _read_ave_vector(tmp_path / "ave.txt")
    for k, step in enumerate(e100["step"]):
        t = rows[int(step)]
        assert thermo["sa[1][2]"][t] == pytest.approx(e100["syy[Pa]"][k], rel=1e-12)
        assert thermo["sa[2][1]"][t] == pytest.approx(e100["mid_sxx[Pa]"][k], rel=1e-12, abs=1e-9)
        assert ave[int(step)][0, 0] == pytest.approx(e100["syy[Pa]"][k], rel=1e-5)      # %g in the file
        assert ave[int(step)][1, 1] == pytest.approx(e100["mid_sxx[Pa]"][k], rel=1e-5, abs=1e-3)
    print(f"window means met to 1e-12 at {checked} outputs; thermo, fix ave/time and fix print agree")


SPLIT = """
fix sa all stress/region 100 whole rule centres average 10 5
fix sb all stress/region 10 whole rule centres
variable a equal f_sa[1][2]
variable b equal f_sb[1][2]
fix pa all print 100 "$(step) ${a}" file a.txt screen no title "# step syy[Pa]"
fix pb all print 10 "$(step) ${b}" file b.txt screen no title "# step syy[Pa]"
run 1070
run 230
reset_timestep 0
"""


def test_window_continues_across_runs_and_restarts_after_reset_timestep(tmp_path):
    """Runs of 1070 and 230 steps, then reset_timestep 0 and 300 more: the
    window 1060..1100 spans the run boundary and is still the mean of its five
    samples (none taken twice in the second run's setup); after the reset the
    outputs at 100, 200, 300 come from fresh windows."""
    (tmp_path / "frag.in").write_text(SPLIT)
    run("stress_packing.in", tmp_path, spec=tmp_path / "frag.in", steps=300, every=100000)
    a, b = read_table(tmp_path / "a.txt"), read_table(tmp_path / "b.txt")

    def segments(t):  # split the printed series where the step goes back
        cut = int(np.argmax(np.diff(t["step"]) < 0)) + 1
        return [(t["step"][:cut], t["syy[Pa]"][:cut]), (t["step"][cut:], t["syy[Pa]"][cut:])]

    checked = []
    for (sa, va), (sb, vb) in zip(segments(a), segments(b)):
        samples = dict(zip(sb.astype(int), vb))
        for step, value in zip(sa.astype(int), va):
            window = [samples[step - m] for m in (40, 30, 20, 10, 0)]
            assert value == pytest.approx(np.mean(window), rel=1e-12, abs=1e-9), step
            checked.append(step)
    assert 1100 in checked and checked[-3:] == [100, 200, 300]


def _read_ave_vector(path) -> dict[int, np.ndarray]:
    """fix ave/time mode vector file: {step: rows x columns}."""
    blocks, lines = {}, [l.split() for l in open(path) if l.strip() and not l.startswith("#")]
    k = 0
    while k < len(lines):
        step, n = int(lines[k][0]), int(lines[k][1])
        blocks[step] = np.array([[float(v) for v in row[1:]] for row in lines[k + 1:k + 1 + n]])
        k += 1 + n
    return blocks


def test_values_at_the_setup_step(tmp_path):
    """A sample due at the first step of a run is taken in setup: thermo's step 0 shows it."""
    (tmp_path / "thermo.in").write_text("thermo_style custom step f_s[1][1]\nthermo_modify format float %.15g\n")
    res = run("stress_two_disks.in", tmp_path, spec=tmp_path / "thermo.in")
    thermo = read_thermo(res.output)[0]
    assert thermo["Step"][0] == 0
    want = (2 * R - 1e-4) * KN * 1e-4 * math.cos(math.radians(30)) ** 2 / (0.1 * 0.08)
    assert thermo["s[1][1]"][0] == pytest.approx(want, rel=1e-12)


# --- errors -----------------------------------------------------------------------

ERRORS = [
    ("1", "Fix stress/region s: expected 'fix ID group stress/region N region-ID [region-ID ...] "
          "[keyword value ...]', got 1 argument(s) after the style name"),
    ("0 r1", "Fix stress/region s: N must be a positive integer, got '0'"),
    ("ten r1", "Fix stress/region s: N must be a positive integer, got 'ten'"),
    ("1 nope", "Fix stress/region s: region 'nope' does not exist"),
    ("1 r1 r1", "Fix stress/region s: region 'r1' is given twice"),
    ("1 rule contact", "Fix stress/region s: needs at least one region ID after N"),
    ("1 r1 rule", "Fix stress/region s: keyword 'rule' needs 'contact', 'centres', 'pfc' or 'particles'"),
    ("1 r1 rule centers", "Fix stress/region s: keyword 'rule' needs 'contact', 'centres', 'pfc' or 'particles', got 'centers'"),
    ("10 r1 average 3", "Fix stress/region s: keyword 'average' needs Nevery Nrepeat"),
    ("10 r1 average 0 2", "Fix stress/region s: keyword 'average': Nevery must be a positive integer, got '0'"),
    ("10 r1 average 2 x", "Fix stress/region s: keyword 'average': Nrepeat must be a positive integer, got 'x'"),
    ("10 r1 average 3 2", "Fix stress/region s: keyword 'average': N (10) must be a multiple of Nevery (3)"),
    ("10 r1 average 2 6", "Fix stress/region s: keyword 'average': the window (Nrepeat-1)*Nevery = 10 must be "
                          "shorter than N (10)"),
    ("1 r1 walls maybe", "Fix stress/region s: keyword 'walls' needs 'yes' or 'no', got 'maybe'"),
    ("1 r1 bonds", "Fix stress/region s: keyword 'bonds' needs 'yes' or 'no'"),
    ("1 r1 pair no walls no bonds no", "Fix stress/region s: 'pair no', 'walls no' and 'bonds no' leave nothing "
                                       "to measure"),
    ("1 r1 volume r1", "Fix stress/region s: keyword 'volume' needs a region ID and a value (number or v_name)"),
    ("1 r1 volume r2 0.5", "Fix stress/region s: keyword 'volume': region 'r2' is not one of this fix's regions"),
    ("1 r1 volume r1 -2", "Fix stress/region s: keyword 'volume': the volume of region 'r1' must be a finite number > 0 "
                          "or v_name, got '-2'"),
    ("1 r1 volume r1 v_", "Fix stress/region s: keyword 'volume' got an empty variable name 'v_'"),
    ("1 r1 volume r1 v_nope", "Fix stress/region s: variable 'nope' for the volume of region 'r1' does not exist"),
    ("1 r1 volume r1 v_small", "Fix stress/region s: variable 'small' for the volume of region 'r1' is not an "
                               "equal-style variable"),
    ("1 r1 volume r1 v_neg", "Fix stress/region s: variable 'neg' for the volume of region 'r1' gives -1, must be > 0"),
    ("1 r1 rule contact foo", "Fix stress/region s: unknown keyword 'foo'"),
    ("1 p", "Fix stress/region s: region 'p' (style prism) has no volume this fix can compute; give it with "
            "'volume p value'"),
    ("1 mov", "Fix stress/region s: region 'mov' (style block, moving or varying) has no volume this fix can "
              "compute; give it with 'volume mov value'"),
    ("1 off", "Fix stress/region s: region 'off' does not reach the plane z = 0 of the 2D particles"),
]


@pytest.mark.parametrize("args,message", ERRORS, ids=[a for a, _ in ERRORS])
def test_argument_errors(tmp_path, ranks, args, message):
    res = run("stress_errors.in", tmp_path, np=ranks, check=False, timeout=60, args=args)
    assert message in error_message(res)


def test_error_without_granular_pair(tmp_path, ranks):
    res = run("stress_errors.in", tmp_path, np=ranks, check=False, timeout=60, law="own")
    assert ("Fix stress/region s: 'pair yes' needs pair_style gran, found 'none'; use 'pair no' to count only "
            "walls and bonds") in error_message(res)


def test_error_without_radius(tmp_path, ranks):
    res = run("stress_errors.in", tmp_path, np=ranks, check=False, timeout=60, astyle="atomic",
              props="mass 1 1.0", law="own")
    assert "Fix stress/region s: needs per-atom radius (atom_style granular or sphere)" in error_message(res)


def test_error_with_respa(tmp_path, ranks):
    res = run("stress_errors.in", tmp_path, np=ranks, check=False, timeout=60, extra="run_style respa 2 2")
    assert "Fix stress/region s: run_style respa is not supported" in error_message(res)


def test_regions_without_a_computable_volume_work_when_given_one(tmp_path, ranks):
    """A prism and a moving block with 'volume': the run goes through, and the
    moving block (same place as r1 at step 0..1: it moves 0.1 m/s) measures
    what r1 measures."""
    spec = write_spec(tmp_path, ["r1", "p", "mov"], every="1", columns=["particles", "solid", "V"])
    run("stress_errors.in", tmp_path, np=ranks, args="1 r1 p mov volume p 0.125 volume mov 0.5",
        extra=f"include {spec}")
    out = read_spec(tmp_path / "stress.txt")
    assert out["p_V"][-1] == 0.125 and out["mov_V"][-1] == 0.5 and out["r1_V"][-1] == 0.5
    assert out["mov_particles"][-1] == out["r1_particles"][-1] == 1
    # the disk inside r1 (radius 0.05): exact there, by quadrature in the moving block
    assert out["r1_solid"][-1] == pytest.approx(math.pi * 0.05 ** 2 / 0.5, rel=1e-12)
    assert out["mov_solid"][-1] == pytest.approx(out["r1_solid"][-1], rel=1e-12)
    # the prism cuts the disk at its top edge y = 0.5: about half of it, by quadrature
    assert out["p_solid"][-1] * 0.125 == pytest.approx(0.5 * math.pi * 0.05 ** 2, rel=0.02)


def test_volume_and_solid_fraction_of_each_region_style(tmp_path, ranks):
    """V as the doc page's table has it, and the exact solid fraction, for disks
    of radius 0.05 at (0.25, 0.5) and (0.75, 0.5) in a 1 x 1 box."""
    regions = ["r1", "r2", "cx", "sz", "edge", "cz"]
    spec = write_spec(tmp_path, regions, every="1", columns=["particles", "solid", "V"])
    run("stress_errors.in", tmp_path, np=ranks, args="1 " + " ".join(regions), extra=f"include {spec}")
    out = read_spec(tmp_path / "stress.txt")
    disk = math.pi * 0.05 ** 2
    want = {  # region: (V, particles with centre inside, particle area inside)
        "r1": (0.5, 1, disk),                              # block [0,0.5] x [0,1]
        "r2": (math.pi * 0.2 ** 2, 0, 0.0),                # circle r 0.2 at (0.5, 0.5): both disks outside
        "cx": (0.4 * 0.2, 1, disk),                        # cylinder along x: strip [0.2,0.6] x [0.4,0.6]
        "sz": (math.pi * (0.1 ** 2 - 0.06 ** 2), 1, disk),  # section at z = 0: radius 0.08
        "edge": (1.0 * 0.5, 2, disk),                      # x EDGE..EDGE, y [0, 0.5]: half of each disk
        "cz": (math.pi * 0.07 ** 2, 1, disk),              # cylinder along z, INF ends: circle r 0.07
    }
    for region, (V, n, area) in want.items():
        assert out[f"{region}_V"][-1] == pytest.approx(V, rel=1e-12), region
        assert out[f"{region}_particles"][-1] == n, region
        assert out[f"{region}_solid"][-1] == pytest.approx(area / V, rel=1e-12, abs=1e-15), region


def test_pair_no_counts_no_contacts(tmp_path):
    spec = write_spec(tmp_path, ["r1"], columns=["sxx", "contacts", "particles", "solid"])
    run("stress_two_disks.in", tmp_path, opts="pair no", spec=spec)
    out = read_spec(tmp_path / "stress.txt")
    assert out["r1_sxx"][-1] == 0.0 and out["r1_contacts"][-1] == 0.0
    assert out["r1_particles"][-1] == 2 and out["r1_solid"][-1] > 0


def test_example_deck_writes_its_documented_columns(tmp_path, engine):
    from soilbag.io.runner import ROOT, run_deck
    run_deck(ROOT / "decks" / "stress_region" / "in.stress_region", tmp_path, np=1, engine=engine,
             variables={"libdir": ROOT / "decks" / "lib", "steps": 2000, "every": 1000, "out": tmp_path})
    d = read_table(tmp_path / "stress.txt")
    names = [f"{dom}_{c}" for dom in ("left", "middle", "right", "whole")
             for c in ("sxx[Pa]", "syy[Pa]", "s1[Pa]", "s3[Pa]", "theta[deg]", "p[Pa]", "q[Pa]", "Z[-]", "solid[-]",
                       "fa[-]")]
    assert list(d) == ["step"] + names + ["plate[Pa]"]
    assert np.all(d["whole_syy[Pa]"][1:] > 0) and d["whole_syy[Pa]"][-1] < d["plate[Pa]"][-1]


# --- moving domains: the optimised passes against the reference computation --------

MOVING = """
variable mx equal 0.03*sin(2*PI*step/4000)
variable my equal 0.02*step/6000
variable th equal step*2e-4
variable rad equal 0.02+0.01*step/6000
variable vvar equal PI*v_rad*v_rad
region mmid sphere 0.1 0.04 0 0.03 move v_mx v_my NULL
region mblk block 0.02 0.08 0.01 0.06 -1 1 move v_mx v_my NULL
region mcyl cylinder z 0.15 0.05 0.025 INF INF move v_mx NULL NULL
region mrot block 0.06 0.14 0.02 0.07 -1 1 rotate v_th 0.1 0.045 0 0 0 1
region mvar cylinder z 0.1 0.05 v_rad INF INF
variable vols string "volume mmid 0.0028274333882308138 volume mblk 0.003 volume mcyl 0.0019634954084936207 volume mrot 0.004 volume mvar v_vvar"
fix fast all stress/region ${every} mmid mblk mcyl mrot mvar rule ${rule} ${vols}
fix slow all stress/region ${every} mmid mblk mcyl mrot mvar rule ${rule} ${vols} reference yes
include fast.in
include slow.in
dump pos all custom ${every} pos.dump id x y radius
dump_modify pos format "%d %.17g %.17g %.17g"
"""
MOVING_REGIONS = ["mmid", "mblk", "mcyl", "mrot", "mvar"]


def disk_rectangle_area(cx, cy, r, xlo, xhi, ylo, yhi, n=48):
    """Area of a disk inside a rectangle, independent of the fix's closed form:
    the chord length clipped to [xlo, xhi] integrated over y = cy - r cos(phi)
    (dy = r sin(phi) dphi) by Gauss-Legendre between the angles where the
    integrand has a kink (the rectangle's edges), so each piece is smooth."""
    a, b = max(ylo, cy - r), min(yhi, cy + r)
    if a >= b:
        return 0.0
    def angle(y):
        return math.acos(min(1.0, max(-1.0, (cy - y) / r)))
    cuts = {angle(a), angle(b)}
    for xe in (xlo, xhi):
        if abs(xe - cx) < r:
            s = math.asin(abs(xe - cx) / r)
            cuts.update(p for p in (s, math.pi - s) if angle(a) < p < angle(b))
    cuts = sorted(cuts)
    t, w = np.polynomial.legendre.leggauss(n)
    total = 0.0
    for p0, p1 in zip(cuts, cuts[1:]):
        phi = 0.5 * (p1 - p0) * t + 0.5 * (p0 + p1)
        half = r * np.sin(phi)
        chord = np.clip(np.minimum(cx + half, xhi) - np.maximum(cx - half, xlo), 0.0, None)
        total += 0.5 * (p1 - p0) * float(np.sum(w * chord * r * np.sin(phi)))
    return total


def disk_disk_area(d, r, R):
    """Lens area of two disks of radii r, R at centre distance d."""
    if d >= r + R:
        return 0.0
    if d <= abs(R - r):
        return math.pi * min(r, R) ** 2
    a = r * r * math.acos((d * d + r * r - R * R) / (2 * d * r))
    b = R * R * math.acos((d * d + R * R - r * r) / (2 * d * R))
    return a + b - 0.5 * math.sqrt((-d + r + R) * (d + r - R) * (d - r + R) * (d + r + R))


@pytest.mark.parametrize("rule", ["contact", "centres", "pfc"])
def test_moving_domains_equal_the_reference_computation(tmp_path, ranks, rule):
    """Domains that translate (move v_x v_y), rotate and grow (variable radius)
    over a settling packing.  The optimised passes (bounding-box filter in the
    region's moving frame, the pair loop over the atoms near a domain, exact
    overlaps of the moved circle and block) against `reference yes` (every
    point by the region's own test, every particle by quadrature, the full pair
    loop) in the same run: every stress, count, coordination and fabric column
    to the last bit, the solid fraction to the quadrature's error; the moved
    shapes' solid fraction and centre counts also from the dumped positions by
    an independent integration.  The rotating and growing domains keep the
    point-by-point path: there both computations agree in every column."""
    write_spec(tmp_path, MOVING_REGIONS, fix="fast", file="fast.txt", name="fast.in")
    write_spec(tmp_path, MOVING_REGIONS, fix="slow", file="slow.txt", name="slow.in")
    (tmp_path / "moving.in").write_text(MOVING)
    run("stress_packing.in", tmp_path, np=ranks, rule=rule, spec=tmp_path / "moving.in")
    fast, slow = read_spec(tmp_path / "fast.txt"), read_spec(tmp_path / "slow.txt")
    assert np.array_equal(fast["step"], slow["step"]) and len(fast["step"]) >= 12
    exact_cols = [c for c in COLUMNS_2D if c != "solid" and not (rule == "pfc" and c in COLUMNS_2D[:9])]
    for region in MOVING_REGIONS:
        for c in exact_cols:
            assert np.array_equal(fast[f"{region}_{c}"], slow[f"{region}_{c}"]), (region, c)
    for region in ("mrot", "mvar"):          # point by point in both
        assert np.array_equal(fast[f"{region}_solid"], slow[f"{region}_solid"]), region
    worst = 0.0
    for region in ("mmid", "mblk", "mcyl"):  # exact against 256-point quadrature
        f, s = fast[f"{region}_solid"], slow[f"{region}_solid"]
        worst = max(worst, float(np.max(np.abs(f - s))))
        assert np.all(np.abs(f - s) <= 0.01 * np.maximum(f, 0.05)), region
        if rule == "pfc":                    # the stresses scale with the solid fraction
            for c in COLUMNS_2D[:9]:
                if c == "theta":
                    assert np.allclose(fast[f"{region}_{c}"], slow[f"{region}_{c}"], atol=1e-9), (region, c)
                    continue
                np.testing.assert_allclose(fast[f"{region}_{c}"] * s, slow[f"{region}_{c}"] * f,
                                           rtol=1e-12, atol=1e-9 * np.abs(slow[f"{region}_sxx"]).max())
    # independent: the moved circle and block from the dumped positions
    frames = {fr.step: fr for fr in read_dump(tmp_path / "pos.dump")}
    checked = 0
    for k, step in enumerate(fast["step"]):
        fr = frames.get(int(step))
        if fr is None:
            continue
        x, y, r = fr["x"], fr["y"], fr["radius"]
        mx, my = 0.03 * math.sin(2 * math.pi * step / 4000), 0.02 * step / 6000
        cx, cy = 0.1 + mx, 0.04 + my
        dist = np.hypot(x - cx, y - cy)
        area = sum(disk_disk_area(d, ri, 0.03) for d, ri in zip(dist, r))
        assert fast["mmid_solid"][k] == pytest.approx(area / (math.pi * 0.03 ** 2), rel=1e-9, abs=1e-12)
        assert fast["mmid_particles"][k] == np.count_nonzero(dist <= 0.03)
        # (the block clipped to the box, x >= 0, as the doc page says: it moves across the left wall)
        area = sum(disk_rectangle_area(xi, yi, ri, max(0.02 + mx, 0.0), 0.08 + mx, 0.01 + my, 0.06 + my)
                   for xi, yi, ri in zip(x, y, r))
        assert fast["mblk_solid"][k] == pytest.approx(area / 0.003, rel=1e-10, abs=1e-12)
        checked += 1
    assert checked >= 12
    assert fast["mmid_contacts"].max() > 10 and fast["mblk_particles"].max() > 10
    print(f"rule {rule}: {len(fast['step'])} outputs equal to the reference; solid fraction exact vs quadrature "
          f"within {worst:.1e}; moved shapes checked from the positions at {checked} outputs")


def test_a_region_of_variable_size_needs_a_volume(tmp_path):
    """A cylinder of variable radius: its bounding box is the initial one, so
    the fix can neither filter by it nor compute V; it says so."""
    (tmp_path / "frag.in").write_text("variable rad equal 0.02+1e-6*step\n"
                                      "region mvar cylinder z 0.1 0.05 v_rad INF INF\n"
                                      "fix bad all stress/region 100 mvar\n")
    res = run("stress_packing.in", tmp_path, spec=tmp_path / "frag.in", steps=100, check=False, timeout=60)
    assert ("Fix stress/region bad: region 'mvar' (style cylinder, moving or varying) has no volume this fix can "
            "compute; give it with 'volume mvar value'") in error_message(res)
