"""Progress display for long runs: percent done and time left, read from the
thermo lines a deck prints."""
from __future__ import annotations

import sys
import time
from typing import Callable, TextIO

Parser = Callable[[list[float]], tuple[float, str] | None]


def numeric_words(line: str) -> list[float] | None:
    """The numbers of an all-numeric thermo line whose first word is a step, else None."""
    words = line.split()
    if len(words) < 2 or not words[0].isdigit():
        return None
    try:
        return [float(w) for w in words]
    except ValueError:
        return None


def steps_parser(total_steps: int) -> Parser:
    """Fraction = steps done / total_steps (first column: the step)."""
    first: list[int] = []

    def parse(values: list[float]) -> tuple[float, str]:
        step = int(values[0])
        if not first:
            first.append(step)
        done = step - first[0]
        return done / max(total_steps, 1), f"step {done}/{total_steps}"
    return parse


class Progress:
    """Feed it screen lines; it shows ``[ 42%] <what the parser says>, ... left``.

    `parser(values)` turns an all-numeric thermo line into (fraction done,
    description). On a terminal the line is redrawn in place; otherwise (CI,
    pipes) one line is printed per `every` percent. ERROR and WARNING lines are
    passed through.
    """

    def __init__(self, parser: Parser, label: str = "", stream: TextIO = sys.stdout, every: float = 10.0):
        self.parser = parser
        self.label = label
        self.stream = stream
        self.every = every
        self.start = time.monotonic()
        self.last_shown = -every
        self.tty = stream.isatty()

    def feed(self, line: str) -> None:
        if line.startswith(("ERROR", "WARNING")):
            self._print(f"{self.label.strip()}: {line}" if self.label.strip() else line)  # whose, when several run
            return
        values = numeric_words(line)
        if values is None:
            return
        parsed = self.parser(values)
        if parsed is not None:
            self.show(*parsed)

    def show(self, fraction: float, description: str) -> None:
        done = min(max(fraction, 0.0), 1.0)
        pct = 100.0 * done
        elapsed = time.monotonic() - self.start
        left = elapsed * (1 - done) / done if done > 0 else float("nan")
        text = f"{self.label}[{pct:5.1f}%] {description}, {elapsed:6.1f} s elapsed, {_fmt(left)} left"
        if self.tty:
            self.stream.write("\r" + text + " " * 4)
            self.stream.flush()
        elif pct >= self.last_shown + self.every or (done >= 1.0 and self.last_shown < 100):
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
