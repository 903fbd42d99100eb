"""The scene description (soilbag.io.scene) as the generator writes it, for a bag
that is not the paper's: every value against its closed form or against the
data file it describes; the deck include's variables and checks; the reader's
refusal of a folder without one."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from soilbag.io.decks import read_deck
from soilbag.io.runner import ROOT
from soilbag.io.scene import DECK_GEOMETRY, SceneError, load

B, H, D_BAG = 0.3, 0.12, 0.005


def generate(folder, *args):
    return subprocess.run([sys.executable, "-m", "soilbag", "generate", "--out", str(folder / "bag.data"), *args],
                          capture_output=True, text=True)


@pytest.fixture(scope="module")
def stack(tmp_path_factory):
    folder = tmp_path_factory.mktemp("scene") / "deeper" / "still"     # the generator creates the folders
    res = generate(folder, "--B", str(B), "--H", str(H), "--count", "60", "--bags", "2", "--seed", "7")
    assert res.returncode == 0, res.stderr
    return folder


def generate_here(folder, capsys, *args):
    """The generator in this process (argparse's errors: SystemExit 2 and a message)."""
    from soilbag.io.generator import main
    try:
        code = main(["--out", str(folder / "bag.data"), *args])
    except SystemExit as e:
        code = e.code
    return code, capsys.readouterr().err


def _atoms(folder):
    lines = (folder / "bag.data").read_text().split("Atoms")[1].strip().splitlines()
    return [l.split() for l in lines]


def test_the_scene_describes_the_data_file_and_its_closed_forms(stack):
    s = load(stack)
    atoms = _atoms(stack)
    bag = [a for a in atoms if a[1] == "1"]
    assert (s.B, s.H, s.d_bag, s.nbags, s.soil_count, s.seed) == (B, H, D_BAG, 2, 60, 7)
    assert s.atoms == len(atoms) and s.n_bag * s.nbags == len(bag)
    assert s.chains == [(1, s.n_bag), (s.n_bag + 1, 2 * s.n_bag)]
    assert (s.r0, s.l0) == pytest.approx((H / 2, B - H))
    assert s.perimeter == pytest.approx(2 * math.pi * H / 2 + 2 * (B - H))                     # Eq. 8
    assert s.area == pytest.approx(math.pi * (H / 2) ** 2 + 2 * (H / 2) * (B - H))            # Eq. 9
    assert s.pitch == pytest.approx(H + D_BAG) and s.yc == 0.0
    # the lowest bag's particles lie on its stadium: y from -H/2 to H/2 around yc
    ys = [float(a[5]) for a in bag[:s.n_bag]]
    assert (min(ys), max(ys)) == pytest.approx((-H / 2, H / 2), abs=1e-12)
    d_soil = [float(a[2]) / s.start_scale for a in atoms if a[1] == "2"]
    assert (min(d_soil), max(d_soil)) == pytest.approx(s.soil_d_final, rel=1e-9)
    assert not s.is_paper_bag
    assert s.written_by["command"].startswith("python3 -m soilbag generate --out ")
    d = json.loads((stack / "scene.json").read_text())
    assert d["derived"]["r0[m]"] == pytest.approx(H / 2) and d["derived"]["n_bonds_per_bag[-]"] == s.n_bag


def test_the_deck_include_defines_the_geometry_and_stops_on_a_contradiction(stack):
    text = (stack / "scene.in").read_text()
    s = load(stack)
    for name, _, _ in DECK_GEOMETRY:
        assert f"variable {name} index ${{scene_{name}}}" in text
        assert f'if "${{{name}}} != ${{scene_{name}}}" then &' in text
    assert 'variable scene_chains string "chain ids 1 {0} closed chain ids {1} {2} closed"'.format(
        s.n_bag, s.n_bag + 1, 2 * s.n_bag) in text
    # what the decks see: the cyclic deck's loads and domains from this scene's B and H
    d = read_deck(ROOT / "decks/soilbag_cyclic/in.soilbag_cyclic", {"scenedir": stack}, ROOT)
    v = d.record()
    assert (float(v["B"]), float(v["H"]), int(v["nbags"])) == (B, H, 2)
    assert float(v["preload"]) == pytest.approx(2000 * B) and float(v["fmax"]) == pytest.approx(60000 * B)
    assert float(v["r_dom"]) == pytest.approx(H / 4) and float(v["x_side"]) == pytest.approx((B - H) / 2)
    assert d.declared["B"] == stack / "scene.in" and not d.unresolved and not d.missing_includes


def test_a_folder_without_a_scene_is_refused_with_the_way_to_make_one(tmp_path):
    with pytest.raises(SceneError) as e:
        load(tmp_path)
    msg = str(e.value)
    assert "no scene description (scene.json)" in msg and "never assumes the paper's bag" in msg
    assert f"python3 -m soilbag generate --out {tmp_path}/bag.data" in msg
    (tmp_path / "scene.json").write_text('{"format": "something else"}')
    with pytest.raises(SceneError, match="not a soilbag scene description"):
        load(tmp_path)


@pytest.mark.parametrize("args,message", [
    (["--B", "0.1", "--H", "0.2"], "--B 0.1 must be >= --H 0.2"),
    (["--B", "nan"], "--B must be a finite number > 0, got nan"),
    (["--bags", "0"], "--bags must be an integer >= 1 (and < 2^31), got 0"),
    (["--d-bag", "0"], "--d-bag must be a finite number > 0, got 0.0"),
    (["--materials", "no/such.in"], "--materials no/such.in: no such file"),
])
def test_the_generator_refuses_bad_options(tmp_path, capsys, args, message):
    code, err = generate_here(tmp_path, capsys, *args)
    assert code == 2 and message in err, err
    assert not (tmp_path / "scene.json").exists()
