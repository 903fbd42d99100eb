"""What the decks declare: the ``variable NAME index VALUE`` lines of a deck and
its include files.  The deck headers are the one list of a deck's variables;
this module reads them so that the runner can refuse a ``-var`` the deck does
not declare (LIGGGHTS 3.8 ignores an unknown ``-var`` silently and keeps the
first of two with one name) and record the values a run used.
(decks/lib is also the one source of truth of the paper's contact and plate
parameters: :func:`materials`.)"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

from .runner import ROOT

DECKS = ROOT / "decks"

_VAR = re.compile(r"^\s*variable\s+(\w+)\s+(index|string|equal)\s+(.*?)\s*$")
_INCLUDE = re.compile(r"^\s*include\s+(\S+)\s*$")
_SUBST = re.compile(r"\$\{(\w+)\}")
_IMMEDIATE = re.compile(r"\$\(([^()]*(?:\([^()]*\)[^()]*)*)\)")


def deck_variables(*files: Path) -> dict[str, float]:
    """`variable NAME index VALUE` lines with a numeric VALUE of deck include files, and of
    the files they include from the package's decks/lib (`include ${libdir}/NAME.in`, read
    where the line stands; an index variable's first definition holds, as in the engine)."""
    out: dict[str, float] = {}

    def read(f: Path, seen: tuple) -> None:
        for line in Path(f).read_text().splitlines():
            inc = re.match(r"\s*include\s+\$\{libdir\}/([\w./-]+)\s*$", line)
            if inc and "$" not in inc.group(1):
                target = DECKS / "lib" / inc.group(1)
                if target.exists() and target not in seen:
                    read(target, seen + (target,))
                continue
            m = re.match(r"\s*variable\s+(\w+)\s+index\s+(\S+)", line)
            if m and m.group(1) not in out:
                try:
                    out[m.group(1)] = float(m.group(2))
                except ValueError:
                    pass

    for f in files:
        read(Path(f), (Path(f),))
    return out


def materials() -> dict[str, float]:
    return deck_variables(DECKS / "lib" / "materials_paper.in", DECKS / "lib" / "plates_paper.in")


@dataclass
class DeckVariables:
    """A deck's index variables (the ones ``-var`` may set) as a run sees them:
    where each is declared, its value (given on the command line, else the
    declared default as the engine would resolve it, where this reader can),
    and which files were read."""
    deck: Path
    declared: dict[str, Path] = field(default_factory=dict)    # name -> file that declares it
    values: dict[str, str] = field(default_factory=dict)       # index and string variables
    given: dict[str, str] = field(default_factory=dict)
    files: list[Path] = field(default_factory=list)
    unresolved: list[str] = field(default_factory=list)        # defaults this reader could not evaluate
    missing_includes: list[str] = field(default_factory=list)  # include lines whose file does not exist (yet)

    def unknown(self, names) -> list[str]:
        return [n for n in names if n not in self.declared]

    def record(self) -> dict[str, str]:
        """The index variables with the values the run used."""
        return {n: self.values.get(n, "?") for n in self.declared}


def _logical_lines(text: str):
    """Lines of a deck with '&' continuations joined and '#' comments (outside quotes) removed."""
    buf = ""
    for raw in text.splitlines():
        line = _strip_comment(raw)
        if line.rstrip().endswith("&"):
            buf += line.rstrip()[:-1] + " "
            continue
        yield buf + line
        buf = ""
    if buf:
        yield buf


def _strip_comment(line: str) -> str:
    quote = None
    for i, c in enumerate(line):
        if quote:
            if c == quote:
                quote = None
        elif c in "\"'":
            quote = c
        elif c == "#":
            return line[:i]
    return line


def _unquote(s: str) -> str:
    s = s.strip()
    if len(s) >= 2 and s[0] == s[-1] and s[0] in "\"'":
        return s[1:-1]
    return s


class _Resolver:
    def __init__(self, given: Mapping[str, str]):
        self.values: dict[str, str] = dict(given)
        self.formulas: dict[str, str] = {}
        self.failed = False

    def text(self, s: str) -> str:
        """${name} and $(expression) substituted, as LIGGGHTS does when it reads a line."""
        s = _SUBST.sub(lambda m: self.values[m.group(1)] if m.group(1) in self.values else self._fail(m.group(0)), s)
        return _IMMEDIATE.sub(lambda m: self._immediate(m.group(1), m.group(0)), s)

    def _fail(self, original: str) -> str:
        self.failed = True
        return original

    def _immediate(self, expr: str, original: str) -> str:
        value = self.evaluate(expr)
        return original if value is None else format(value, ".15g")

    def evaluate(self, expr: str, depth: int = 0) -> float | None:
        if depth > 20:
            return None
        def ref(m):
            name = m.group(1)
            if name in self.formulas:
                v = self.evaluate(self.formulas[name], depth + 1)
            else:
                v = _number(self.values.get(name))
            if v is None:
                raise ValueError(name)
            return f"({v!r})"
        try:
            e = re.sub(r"\bv_(\w+)", ref, expr)
        except ValueError:
            self.failed = True
            return None
        e = re.sub(r"\bPI\b", repr(math.pi), e).replace("^", "**")
        if not re.fullmatch(r"[0-9eE+\-*/(). <>=!&|sqrt]*", e):
            self.failed = True
            return None
        e = e.replace("&&", " and ").replace("||", " or ")
        try:
            return float(eval(e, {"__builtins__": {}}, {"sqrt": math.sqrt}))  # noqa: S307 (checked characters)
        except Exception:
            self.failed = True
            return None


def _number(s: str | None) -> float | None:
    try:
        return float(s) if s is not None else None
    except ValueError:
        return None


def read_deck(deck: str | Path, given: Mapping[str, object] | None = None,
              cwd: str | Path | None = None, engine: str = "liggghts") -> DeckVariables:
    """The index variables of `deck` and of every file it includes (include
    paths resolved with the given and declared values, relative ones from the
    run's folder `cwd`), with the values a run with `given` (-var name value) uses.
    `engine` is the value the driver gives the variable engine (liggghts-soilbag:
    liggghts, lmp-soilbag: lammps), which selects the includes decks/lib/<engine>/."""
    deck = Path(deck).resolve()
    base = Path(cwd) if cwd is not None else Path.cwd()
    g = {k: str(v) for k, v in (given or {}).items()}
    out = DeckVariables(deck, given=g)
    r = _Resolver({**g, "engine": engine, "quit_error": "quit 1" if engine == "lammps" else "quit"})

    def walk(path: Path, depth: int = 0):
        if depth > 10 or path in out.files:
            return
        out.files.append(path)
        for line in _logical_lines(path.read_text(errors="replace")):
            m = _VAR.match(line)
            if m:
                name, style, rest = m.groups()
                if style == "index":
                    if name not in out.declared:
                        out.declared[name] = path
                    if name not in r.values:
                        r.failed = False
                        r.values[name] = r.text(_unquote(rest))
                        if r.failed:
                            out.unresolved.append(name)
                elif style == "string":
                    r.values[name] = r.text(_unquote(rest))
                else:
                    r.formulas[name] = r.text(rest)
                continue
            m = _INCLUDE.match(line)
            if m:
                r.failed = False
                target = r.text(_unquote(m.group(1)))
                p = Path(target)
                if p.name.startswith((".check_vars_", ".resume_")):
                    continue        # the range checks' verdict (decks/lib/check_vars.sh) or the resume state
                    #                 (decks/lib/restart_point.sh), written at run time
                if not p.is_absolute():
                    p = base / p
                if r.failed or not p.exists():
                    out.missing_includes.append(target)
                else:
                    walk(p.resolve(), depth + 1)

    walk(deck)
    out.values = r.values
    return out


# --- the decks' range checks (decks/lib/check_vars.sh), evaluated before a run --------------
_CHECK = re.compile(r"^\s*shell\s+sh\s+\S*check_vars\.sh\s+\S+\s+(\S+)\s+(.*)$")
_NUMBER = re.compile(r"^[+-]?([0-9]+[.]?[0-9]*|[.][0-9]+)([eE][+-]?[0-9]+)?$")
INT_MAX = 2147483647


def _finite_number(s: str) -> bool:
    return bool(_NUMBER.match(s)) and math.isfinite(float(s))


def judge(value: str, rules: str) -> tuple[bool | None, str]:
    """(whether `value` obeys `rules`, the allowed range in words) with the rules of
    decks/lib/check_vars.sh (the same words and messages); None when a bound
    could not be resolved (another variable's value not known before the run)."""
    parts = rules.split(",")
    kind = "an integer" if "int" in parts else "a finite number"
    ok: bool | None = True
    desc = []
    for part in parts:
        word, _, arg = part.partition(":")
        if word == "oneof":
            words = arg.split("/")
            kind = "one of " + ", ".join(words)
            ok = value in words
            continue
        if word == "file":
            kind = "an existing, readable file"
            ok = Path(value).is_file()
            continue
        if word in ("num", "int"):
            continue
        name, eq, bval = arg.rpartition("=")
        if not eq:
            bval = arg
        if not _finite_number(bval):
            continue            # a bound not known before the run: the deck judges it
        btxt = format(float(bval), ".10g")
        btxt = f"{name} = {btxt}" if eq else btxt
        b = float(bval)
        text = {"gt": f"> {btxt}", "ge": f">= {btxt}", "lt": f"< {btxt}", "le": f"<= {btxt}",
                "divides": f"a divisor of {btxt}", "multiple": f"a multiple of {btxt}"}.get(word)
        if text is None:
            return None, ""     # a rule this reader does not know: left to the deck
        desc.append(text)
        if _finite_number(value):
            v = float(value)
            good = {"gt": v > b, "ge": v >= b, "lt": v < b, "le": v <= b,
                    "divides": v > 0 and math.fmod(b, v) == 0, "multiple": b > 0 and math.fmod(v, b) == 0}[word]
            if not good:
                ok = False
    if kind == "an integer":
        if not (re.fullmatch(r"[+-]?[0-9]+", value) and abs(int(value)) <= INT_MAX):
            ok = False
            if re.fullmatch(r"[+-]?[0-9]+", value):
                desc.append("within 32 bits (-2147483648 .. 2147483647)")
    elif kind == "a finite number" and not _finite_number(value):
        ok = False
    if desc and desc[0].startswith("a "):
        desc[0] = "and " + desc[0]
    return ok, kind + (" " + " and ".join(desc) if desc else "")


def range_errors(deck: str | Path, given: Mapping[str, object], cwd: str | Path | None = None) -> list[str]:
    """The messages the deck's header checks (decks/lib/check_vars.sh lines of the
    deck and of its includes) would stop on for the variables in `given`,
    found before the run: ``deck soilbag_cyclic: variable every = 25, but it must
    be ...``.  Only the given variables are judged (the defaults are the deck's),
    and a rule whose bound is not known before the run (a value from the scene)
    is left to the deck."""
    deck = Path(deck).resolve()
    g = {k: str(v) for k, v in given.items()}
    info = read_deck(deck, g, cwd)
    r = _Resolver(info.values)
    errors = []
    for path in info.files:
        for line in _logical_lines(path.read_text(errors="replace")):
            m = _CHECK.match(line)
            if not m:
                continue
            r.failed = False
            name_of_deck = r.text(m.group(1))
            if r.failed:
                name_of_deck = deck.name[3:] if deck.name.startswith("in.") else deck.stem
            words = m.group(2).split()
            for pair, rules in zip(words[0::2], words[1::2]):
                var, _, _ = pair.partition("=")
                if var not in g:
                    continue
                rules_text = ",".join(r.text(part) for part in rules.split(","))   # unresolved parts stay $..
                ok, allowed = judge(g[var], rules_text)
                if ok is False:
                    errors.append(f"{name_of_deck}: variable {var} = {g[var] or '(empty)'}, but it must be {allowed}")
    return errors
