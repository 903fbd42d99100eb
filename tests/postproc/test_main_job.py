"""The main job's choice to run its cyclic cases side by side (issue 17, item 4)
and the progress stream the parallel cases share."""
from __future__ import annotations

import io
import threading

import pytest

from soilbag.presentation.progress import Progress
from soilbag.studies.paper import _Lines, side_by_side


@pytest.mark.parametrize("choice,np_,ncases,expect", [
    ("auto", 2, 2, True), ("auto", 4, 2, True), ("auto", 1, 2, False), ("auto", 3, 2, False),
    ("auto", 2, 1, False), ("no", 2, 2, False), ("yes", 2, 2, True), ("yes", 4, 1, False)])
def test_side_by_side_when_the_ranks_divide_among_the_cases(choice, np_, ncases, expect):
    assert side_by_side(choice, np_, ncases) is expect


def test_side_by_side_yes_refuses_ranks_that_do_not_divide():
    with pytest.raises(SystemExit, match="3 rank"):
        side_by_side("yes", 3, 2)


def test_parallel_progress_lines_are_whole_lines():
    """Two cases reporting at once on one stream: each report is one whole line
    (never a line redrawn in place, never two reports in one line)."""
    buf = io.StringIO()
    buf.isatty = lambda: True          # a terminal: a single Progress would redraw in place

    def case(label):
        p = Progress(lambda v: (v[0] / 1000, f"step {int(v[0])}"), label=label, stream=_Lines(buf), every=1.0)
        for step in range(0, 1001, 5):
            p.feed(f"{step} 1.0")
        p.close()
    threads = [threading.Thread(target=case, args=(f"{name} ",)) for name in ("smooth", "friction")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    lines = buf.getvalue().splitlines()
    assert "\r" not in buf.getvalue()
    assert all(line.startswith(("smooth [", "friction [")) and line.count("%]") == 1 for line in lines)
    assert sum(line.startswith("smooth") for line in lines) >= 100 and sum(line.startswith("friction")
                                                                         for line in lines) >= 100
