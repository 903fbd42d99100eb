"""Progress display for long runs: percent done and time left, from the step
numbers a deck prints on its thermo lines (first column = step)."""
from __future__ import annotations

import sys
import time
from typing import Callable, TextIO


class Progress:
    """Feed it screen lines; it shows ``[ 42%] step 12500/30000 ... left``.

    ``describe(step)`` may add context (cycle and phase of a load program).
    On a terminal the line is redrawn in place; otherwise (CI, pipes) one line
    is printed per ``every`` percent.
    """

    def __init__(self, total_steps: int, label: str = "", stream: TextIO = sys.stdout,
                 describe: Callable[[int], str] | None = None, every: float = 10.0):
        self.total = max(int(total_steps), 1)
        self.label = label
        self.stream = stream
        self.describe = describe
        self.every = every
        self.start = time.monotonic()
        self.last_shown = -every
        self.tty = stream.isatty()
        self.first_step: int | None = None

    def feed(self, line: str) -> None:
        words = line.split()
        if not words or not words[0].isdigit() or len(words) < 2:
            if line.startswith(("ERROR", "WARNING")):
                self._print(line)
            return
        try:
            [float(w) for w in words[1:]]
        except ValueError:
            return
        step = int(words[0])
        if self.first_step is None:
            self.first_step = step
        self.show(step)

    def show(self, step: int) -> None:
        done = min(max(step - (self.first_step or 0), 0) / self.total, 1.0)
        pct = 100.0 * done
        elapsed = time.monotonic() - self.start
        left = elapsed * (1 - done) / done if done > 0 else float("nan")
        extra = f", {self.describe(step)}" if self.describe else ""
        text = (f"{self.label}[{pct:5.1f}%] step {step - (self.first_step or 0)}/{self.total}{extra}, "
                f"{elapsed:6.1f} s elapsed, {_fmt(left)} left")
        if self.tty:
            self.stream.write("\r" + text + " " * 4)
            self.stream.flush()
        elif pct >= self.last_shown + self.every or done >= 1.0 and self.last_shown < 100:
            self.last_shown = pct
            self._print(text)

    def _print(self, text: str) -> None:
        if self.tty:
            self.stream.write("\r")
        self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


def _fmt(seconds: float) -> str:
    if seconds != seconds:  # nan
        return "?"
    if seconds < 90:
        return f"{seconds:.0f} s"
    return f"{seconds / 60:.1f} min"
