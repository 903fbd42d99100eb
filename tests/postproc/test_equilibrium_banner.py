"""The report's banner for equilibrium holds that ended at eq_max without
equilibrium (fix wall/servo's unsettled count in cyclic.txt)."""
from types import SimpleNamespace

import numpy as np

from soilbag.presentation.report import equilibrium_banner


def table(unsettled, settled):
    n = len(unsettled)
    return SimpleNamespace(data={"t[s]": np.arange(n) * 0.01, "cycle[-]": np.array([1] * (n // 2) + [2] * (n - n // 2)),
                                 "unsettled[-]": np.array(unsettled, float), "settled[-]": np.array(settled, float)})


def test_unsettled_holds_are_named_with_the_first_one():
    runs = {"a": table([0, 0, 0, 1, 1, 2], [0, 1, 1, 1, 2, 2]), "b": table([0, 0, 0, 0], [0, 1, 2, 3])}
    lines = equilibrium_banner(runs)
    assert len(lines) == 2
    assert lines[0].startswith("> **2 of the 4 equilibrium holds of `a` ended at the maximum hold time")
    assert "the first by t = 0.030 s, cycle 2" in lines[0]


def test_runs_without_the_control_or_with_all_holds_settled_say_nothing():
    plain = SimpleNamespace(data={"t[s]": np.zeros(3)})
    assert equilibrium_banner({"plain": plain, "ok": table([0, 0], [0, 1])}) == []
