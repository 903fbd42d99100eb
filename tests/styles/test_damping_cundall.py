"""fix damping/cundall through the driver, at 1 and 2 ranks, against independent answers.

Analytic decay law of local damping on a linear spring (mass m, stiffness k):
moving away from x = 0 the damping force points with the restoring force (the
force opposes v), so the motion sees stiffness k(1+a); moving back it opposes the
restoring force, stiffness k(1-a).  Energy per quarter cycle then gives
    first extremum from v0 at x = 0:  A1 = v0 sqrt(m / (k (1+a)))
    each later extremum:              A(n+1) / A(n) = sqrt((1-a) / (1+a)).
Per degree of freedom, so each Cartesian component of a 3D motion obeys it alone.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import error_message, run
from soilbag.io.readers import read_dump, read_table

TOL = 0.01  # the bound on the decay-law error


def extrema(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """|x| at the local maxima of |x| (one per half cycle)."""
    a = np.abs(x)
    inner = (a[1:-1] >= a[:-2]) & (a[1:-1] > a[2:]) & (a[1:-1] > 1e-12 * a.max())
    return a[1:-1][inner]


def decay_errors(peaks: np.ndarray, v0: float, m: float, k: float, alpha: float) -> tuple[float, float]:
    a1 = v0 * math.sqrt(m / (k * (1 + alpha)))
    ratio = math.sqrt((1 - alpha) / (1 + alpha))
    first = abs(peaks[0] / a1 - 1)
    later = max(abs(r / ratio - 1) for r in peaks[1:] / peaks[:-1])
    return first, later


def disk_mass(dim: int) -> float:
    r, rho = 0.05, 1000.0
    return math.pi * r * r * rho if dim == 2 else 4 / 3 * math.pi * r ** 3 * rho


@pytest.mark.parametrize("alpha", [0.1, 0.3, 0.6])
def test_decay_law_2d(tmp_path, engine, ranks, alpha):
    run("damping_spring.in", tmp_path, np=ranks, engine=engine, alpha=alpha)
    d = read_table(tmp_path / "spring.txt")
    peaks = extrema(d["t[s]"], d["x[m]"])
    assert len(peaks) >= 10
    first, later = decay_errors(peaks[:10], 1.0, disk_mass(2), 100.0, alpha)
    print(f"alpha {alpha}: first-extremum error {first:.2e}, decay-ratio error {later:.2e}")
    assert first < TOL and later < TOL
    assert np.all(d["y[m]"] == 0) and np.all(d["E_diss_rot[J]"] == 0)


def test_decay_law_3d_per_component(tmp_path, engine, ranks):
    v0 = {"x": 1.0, "y": 0.5, "z": -0.25}
    run("damping_spring.in", tmp_path, np=ranks, engine=engine, dim=3, alpha=0.3, vx=v0["x"], vy=v0["y"], vz=v0["z"])
    d = read_table(tmp_path / "spring.txt")
    for c, v in v0.items():
        peaks = extrema(d["t[s]"], d[f"{c}[m]"])
        first, later = decay_errors(peaks[:10], abs(v), disk_mass(3), 100.0, 0.3)
        print(f"3D {c}: first-extremum error {first:.2e}, decay-ratio error {later:.2e}")
        assert first < TOL and later < TOL


@pytest.mark.parametrize("scale", ["scale 1 0.5", "scale v_half"])
def test_scale_keyword_scales_alpha(tmp_path, scale):
    run("damping_spring.in", tmp_path, alpha=0.6, scale=scale)
    d = read_table(tmp_path / "spring.txt")
    first, later = decay_errors(extrema(d["t[s]"], d["x[m]"])[:10], 1.0, disk_mass(2), 100.0, 0.3)
    assert first < TOL and later < TOL


def test_rotation_and_translation_on_a_sliding_disk(tmp_path, engine, ranks):
    """Coulomb sliding gives constant force and torque; with local damping the
    accelerations are (1 -/+ a) of the undamped ones, by whether the load opposes
    or follows the motion.  Phase 1: vx > 0, no spin: friction opposes v
    (1 + a) and spins the disk up (1 - a).  Phase 2: vx reversed: force and
    torque both oppose the motion (1 + a).  The lever arm of the friction force
    is the distance to the contact point of the engine's stock wall (fix
    wall/gran): LIGGGHTS puts it in the middle of the overlap load/kn, LAMMPS
    (granular model, 29 Sep 2021) on the particle's surface, a radius away."""
    alpha, mu, load, r, kn = 0.3, 0.5, 100.0, 0.05, 1e6
    run("damping_slide.in", tmp_path, np=ranks, engine=engine, alpha=alpha, mu=mu, load=load, kn=kn)
    d = read_table(tmp_path / "slide.txt")
    t, v, w = d["t[s]"], d["vx[m/s]"], d["omega_z[rad/s]"]
    m = disk_mass(2)
    inertia = 0.5 * m * r * r
    lever = r - 0.5 * load / kn if engine == "liggghts" else r
    f, torque = mu * load, mu * load * lever
    phase1 = (t > 0.002) & (t < 0.098)
    phase2 = (t > 0.102) & (t < 0.138)
    cases = [
        ("phase 1 dv/dt", np.polyfit(t[phase1], v[phase1], 1)[0], -(1 + alpha) * f / m),
        ("phase 1 domega/dt", np.polyfit(t[phase1], w[phase1], 1)[0], -(1 - alpha) * torque / inertia),
        ("phase 2 dv/dt", np.polyfit(t[phase2], v[phase2], 1)[0], (1 + alpha) * f / m),
        ("phase 2 domega/dt", np.polyfit(t[phase2], w[phase2], 1)[0], (1 + alpha) * torque / inertia),
    ]
    assert np.all(w[phase2] < 0), "phase 2 must end while the disk still spins backwards"
    for name, got, want in cases:
        print(f"{name}: {got:.6g} (analytic {want:.6g}, error {abs(got / want - 1):.2e})")
        assert got == pytest.approx(want, rel=1e-6), name  # exact but for round-off


def test_alpha_zero_conserves_energy(tmp_path, engine, ranks):
    run("damping_spring.in", tmp_path, np=ranks, engine=engine, alpha=0.0)
    d = read_table(tmp_path / "spring.txt")
    e = d["E_kin[J]"] + d["E_spring[J]"]
    drift = np.abs(e / e[0] - 1).max()
    print(f"alpha 0: max relative energy change {drift:.2e}")
    assert drift < 1e-5           # velocity Verlet at 4000 steps per period: ~(w dt)^2/8
    assert np.all(d["E_diss[J]"] == 0.0)


def test_dissipated_energy_closes_the_energy_balance(tmp_path, engine, ranks):
    """E_kin + E_spring + E_dissipated stays at E0 (a conservation law with the
    kinetic and spring energies from LIGGGHTS' own compute ke and fix spring/self)."""
    run("damping_spring.in", tmp_path, np=ranks, engine=engine, alpha=0.3)
    d = read_table(tmp_path / "spring.txt")
    e0 = d["E_kin[J]"][0] + d["E_spring[J]"][0]
    balance = d["E_kin[J]"] + d["E_spring[J]"] + d["E_diss[J]"]
    err = np.abs(balance / e0 - 1).max()
    print(f"energy balance error {err:.2e}; dissipated {d['E_diss[J]'][-1] / e0:.4f} of E0")
    assert err < 1e-4
    assert d["E_diss[J]"][-1] > 0.95 * e0
    assert np.all(np.diff(d["E_diss[J]"]) >= 0)


def _final_state_by_initial_position(folder):
    frames = read_dump(folder / "final.dump")
    first, last = frames[0], frames[-1]
    order = np.lexsort((np.round(first["x"], 9), np.round(first["y"], 9)))
    row = {int(i): k for k, i in enumerate(last["id"])}
    idx = [row[int(i)] for i in first["id"][order]]
    return {k: last[k][idx] for k in ("x", "y", "vx", "vy", "omegaz")}


def test_ranks_agree_on_a_falling_packing(tmp_path):
    """280 disks falling into a box with friction: 2 and 3 ranks (3 oversubscribed)
    give the 1-rank state to round-off."""
    states, energies = {}, {}
    for np_ in (1, 2, 3):
        folder = tmp_path / f"np{np_}"
        run("damping_packing.in", folder, np=np_, steps=6000)
        states[np_] = _final_state_by_initial_position(folder)
        energies[np_] = read_table(folder / "energy.txt")
    assert energies[1]["E_diss[J]"][-1] > 0.1 * energies[1]["E_kin[J]"].max()
    for np_ in (2, 3):
        for key, scale in (("x", 0.2), ("y", 0.2), ("vx", 1.0), ("vy", 1.0), ("omegaz", 100.0)):
            diff = np.abs(states[np_][key] - states[1][key]).max()
            assert diff < 1e-11 * scale, f"{np_} ranks, {key}: {diff}"
        e1, e = energies[1]["E_diss[J]"], energies[np_]["E_diss[J]"]
        assert np.abs(e - e1).max() < 1e-12 * e1.max()


def test_restart_continues_exactly(tmp_path):
    """10000 steps + restart + 10000 steps equals 20000 uninterrupted steps,
    dissipated energy included (it is stored in the restart file)."""
    run("damping_spring.in", tmp_path, steps=10000, write_restart=1)
    run("damping_spring_restart.in", tmp_path, steps=10000)
    run("damping_spring.in", tmp_path, steps=20000, out="full.txt")
    full = read_table(tmp_path / "full.txt")
    cont = read_table(tmp_path / "spring_restarted.txt")
    for key in ("x[m]", "E_kin[J]", "E_diss[J]"):
        assert cont[key][-1] == pytest.approx(full[key][-1], rel=1e-13, abs=1e-15), key


def test_warns_about_force_fixes_defined_after_it(tmp_path, ranks):
    res = run("damping_errors.in", tmp_path, np=ranks, extra="fix push all addforce 1 0 0")
    warnings = [w for w in res.warnings() if "damping/cundall" in w]
    assert len(warnings) == 1  # once, from rank 0
    assert ("Fix damping/cundall d: fix(es) push (addforce) come after it and may add force that is "
            "not damped; define fix damping/cundall after all force-producing fixes") in warnings[0]


def test_no_warning_for_passive_fixes_after_it(tmp_path):
    res = run("damping_errors.in", tmp_path, extra="fix e2d all enforce2d")
    assert not [w for w in res.warnings() if "damping/cundall" in w]


ERRORS = [
    ("0.3", "Fix damping/cundall d: expected 'fix ID group damping/cundall gamma_l gamma_a "
            "[scale type ratio | scale v_name] [energy yes|no]', got 1 argument(s) after the style name"),
    ("0.3 0.3 energy", "Fix damping/cundall d: keyword 'energy' needs 'yes' or 'no'"),
    ("0.3 0.3 energy maybe", "Fix damping/cundall d: keyword 'energy' needs 'yes' or 'no', got 'maybe'"),
    ("abc 0.3", "Fix damping/cundall d: gamma_l must be a number, got 'abc'"),
    ("0.3 0.3x", "Fix damping/cundall d: gamma_a must be a number, got '0.3x'"),
    ("1.0 0.3", "Fix damping/cundall d: gamma_l must be in [0,1), got 1.0"),
    ("0.3 -0.1", "Fix damping/cundall d: gamma_a must be in [0,1), got -0.1"),
    ("0.3 0.3 foo", "Fix damping/cundall d: unknown keyword 'foo'"),
    ("0.3 0.3 scale", "Fix damping/cundall d: keyword 'scale' needs 'type ratio' or 'v_name'"),
    ("0.3 0.3 scale 1", "Fix damping/cundall d: keyword 'scale' needs 'type ratio' or 'v_name'"),
    ("0.3 0.3 scale 3 1", "Fix damping/cundall d: keyword 'scale': atom type must be an integer in 1..2, got '3'"),
    ("0.3 0.3 scale 1 -1", "Fix damping/cundall d: keyword 'scale': ratio for type 1 must be a finite number >= 0, got '-1'"),
    ("0.3 0.3 scale 1 4", "Fix damping/cundall d: keyword 'scale': ratio 4 for type 1 makes a damping "
                          "coefficient gamma*ratio >= 1"),
    ("0.3 0.3 scale 1 2 scale v_small", "Fix damping/cundall d: keyword 'scale' cannot mix 'type ratio' and 'v_name'"),
    ("0.3 0.3 scale v_small scale v_small", "Fix damping/cundall d: keyword 'scale' with a variable may appear only once"),
    ("0.3 0.3 scale v_", "Fix damping/cundall d: keyword 'scale' got an empty variable name 'v_'"),
    ("0.3 0.3 scale v_nope", "Fix damping/cundall d: variable 'nope' for keyword 'scale' does not exist"),
    ("0.3 0.3 scale v_eq", "Fix damping/cundall d: variable 'eq' for keyword 'scale' is not an atom-style variable"),
    ("0.3 0.3 scale v_big", "Fix damping/cundall d: scale variable 'big' gives 4.000000 for atom ID"),
]


@pytest.mark.parametrize("args,message", ERRORS, ids=[a for a, _ in ERRORS])
def test_argument_errors(tmp_path, ranks, args, message):
    res = run("damping_errors.in", tmp_path, np=ranks, check=False, timeout=60, args=args)
    assert message in error_message(res)


def test_error_without_torque_and_omega(tmp_path, ranks):
    res = run("damping_errors.in", tmp_path, np=ranks, check=False, timeout=60, astyle="atomic",
              props="mass * 1.0")
    assert ("Fix damping/cundall d: needs per-atom radius, mass, omega and torque "
            "(atom_style granular or sphere)") in error_message(res)


def test_error_reading_energy_that_is_not_tracked(tmp_path, ranks):
    res = run("damping_errors.in", tmp_path, np=ranks, check=False, timeout=60, args="0.3 0.3 energy no",
              extra="thermo_style custom step f_d")
    assert ("Fix damping/cundall d: the dissipated energy is not tracked ('energy no'); remove "
            "'energy no' to read f_d") in error_message(res)


def test_energy_no_damps_the_same(tmp_path):
    run("damping_slide.in", tmp_path / "yes")
    run("damping_slide.in", tmp_path / "no", opts="energy no")
    yes, no = read_table(tmp_path / "yes" / "slide.txt"), read_table(tmp_path / "no" / "slide.txt")
    for key in ("vx[m/s]", "omega_z[rad/s]"):
        assert np.array_equal(yes[key], no[key])


def test_error_for_point_particles(tmp_path, ranks):
    res = run("damping_errors.in", tmp_path, np=ranks, check=False, timeout=60,
              props="set group all diameter 0.0 density 1000")
    assert ("Fix damping/cundall d: every particle of the group needs radius > 0 and mass > 0"
            in error_message(res))


def test_error_with_respa(tmp_path, ranks):
    res = run("damping_errors.in", tmp_path, np=ranks, check=False, timeout=60, extra="run_style respa 2 2")
    assert "Fix damping/cundall d: run_style respa is not supported" in error_message(res)
