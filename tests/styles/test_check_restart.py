"""check_restart FILE (issue 12, item 6; docs/check_restart.md): the whole restart
file in the format of the driver's engine, before read_restart trusts its lengths.

Good files of both engines, written at 1 and 2 ranks by a scene with the package's
fix records (bag/chain, wall/servo, damping/cundall) and the engine's own (contact
history), pass; the same files cut at every byte of their header, force-field and
fix-record sections and at every 13th byte of the atom chunks, with a flipped
magic string, a wrong version or format revision, the other byte order, other
integer sizes, a damaged chunk length or bytes appended, each stop with the
message naming the byte offset (never a crash; at 2 ranks never a hang).  The
engine's own read_restart on some of these cut files crashes, hangs or reads them
without complaint: that is why the check exists."""
from __future__ import annotations

import struct
import subprocess
from pathlib import Path

import pytest

from conftest import DECKS, LIBDIR, run
from soilbag.io.runner import driver_path, engine_available, mpirun_path

TOOL = "soilbag-check-restart"
NAME = {"liggghts": "LIGGGHTS 3.8", "lammps": "LAMMPS 29 Sep 2021"}
MAGIC = b"LammpS RestartT\0"


def tool() -> Path:
    return driver_path(None, "liggghts").parent / TOOL


def check_with_tool(engine: str, files: list[Path]) -> dict[str, str]:
    """The tool's verdict line per file name (the walk of the command)."""
    res = subprocess.run([str(tool()), "--engine", engine, *map(str, files)], capture_output=True, text=True,
                         timeout=120)
    assert res.returncode in (0, 1), res.stderr
    out = {}
    for line in res.stdout.splitlines():
        name, _, verdict = line.partition(": ")
        out[Path(name).name] = verdict
    return out


def engines() -> list[str]:
    return [e for e in ("liggghts", "lammps") if engine_available(e)]


@pytest.fixture(scope="module")
def good(tmp_path_factory) -> dict[tuple[str, int], bytes]:
    """state.restart of check_restart_writer.in per (engine, ranks)."""
    files = {}
    for engine in engines():
        for np_ in (1, 2):
            folder = tmp_path_factory.mktemp(f"writer_{engine}_{np_}")
            run("check_restart_writer.in", folder, np=np_, engine=engine, timeout=120)
            files[(engine, np_)] = (folder / "state.restart").read_bytes()
    return files


def check_in_engine(engine: str, folder: Path, data: bytes, np_: int, read: bool = False):
    """check_restart (and, with read, read_restart) of `data` in the driver of `engine`."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "state.restart").write_bytes(data)
    deck = folder / "in.check"
    deck.write_text("check_restart state.restart\n" + ("read_restart state.restart\n" if read else ""))
    return run_raw(engine, folder, deck, np_)


def run_raw(engine: str, folder: Path, deck: Path, np_: int, timeout: float = 60):
    cmd = [str(mpirun_path()), "-np", str(np_), str(driver_path(None, engine)), "-in", str(deck), "-log", "none"]
    try:
        res = subprocess.run(cmd, cwd=folder, capture_output=True, text=True, errors="replace", timeout=timeout)
    except subprocess.TimeoutExpired:
        return None
    return res


# ---------------------------------------------------------------------------------------------


def test_good_files_of_both_engines_pass(good, tmp_path):
    """The command in its engine at the rank count that wrote the file (and the other),
    and the tool on every file: complete, with the header's atom count and chunks."""
    for (engine, np_), data in good.items():
        for ranks in (np_, 3 - np_):
            res = check_in_engine(engine, tmp_path / f"{engine}_{np_}_{ranks}", data, ranks)
            assert res is not None and res.returncode == 0, (engine, np_, ranks, res and res.stdout[-800:])
            line = [l for l in res.stdout.splitlines() if l.startswith("check_restart: state.restart: a complete")]
            assert line and f"a complete {NAME[engine]} restart file ({len(data)} bytes; step 200, 15 atoms in " \
                             f"{np_} chunk(s)" in line[0], res.stdout[-800:]
            records = line[0].split("fix records: ")[1].rstrip(")").split(", ")
            assert {"bag", "floor", "top", "damp"} <= set(records), line[0]
        if ranks == 1:
            break


def chunks_at(data: bytes) -> int:
    """The end of the fix records: the last per-atom record's style (the writer's fixes, then the
    engine's contact history, defined at the first run) and its largest size."""
    styles = (b"wall/servo\0", b"contacthistory\0", b"NEIGH_HISTORY\0")
    return max(data.rfind(st) + len(st) for st in styles if st in data) + 4


def cuts(data: bytes, engine: str) -> list[int]:
    """Every byte up to the first atom chunk (header, groups, force field, fix records),
    every 13th byte of the chunks, and the last 24 bytes."""
    first_chunk = chunks_at(data)
    offsets = set(range(0, first_chunk + 24)) | set(range(first_chunk, len(data), 13))
    offsets |= set(range(len(data) - 24, len(data)))
    return sorted(offsets)


@pytest.mark.parametrize("engine", ["liggghts", "lammps"])
def test_every_cut_is_reported_with_its_offset(good, tmp_path, engine):
    if (engine, 2) not in good:
        pytest.skip(f"{engine} driver not built")
    data = good[(engine, 2)]
    offsets = cuts(data, engine)
    files = []
    for n in offsets:
        path = tmp_path / f"cut_{n}.restart"
        path.write_bytes(data[:n])
        files.append(path)
    verdicts = check_with_tool(engine, files)
    assert len(verdicts) == len(offsets)
    bad = []
    for n in offsets:
        v = verdicts[f"cut_{n}.restart"]
        at = int(v.split()[2].rstrip(":")) if v.startswith("at byte ") else -1
        if not (0 <= at <= n and ("truncated" in v or (n == 0 and "an empty file" in v))):
            bad.append((n, v))
    print(f"{engine}: {len(offsets)} cuts of a {len(data)}-byte file, each reported")
    assert not bad, bad[:5]


def damaged(data: bytes, engine: str) -> dict[str, tuple[bytes, str]]:
    """name -> (file, part of the expected message)."""
    def patched(at: int, new: bytes) -> bytes:
        return data[:at] + new + data[at + len(new):]
    # LAMMPS: the file-layout flags (MULTIPROC 0, MPIIO 0, -1) and the chunk's PERPROC flag first
    chunk_len_at = chunks_at(data) + (24 if engine == "lammps" else 0)
    if engine == "lammps":
        cases = {
            "flipped magic": (patched(0, b"l"), "at byte 0: expected LAMMPS' magic string 'LammpS RestartT'"),
            "wrong format revision": (patched(20, struct.pack("<i", 7)),
                                      "at byte 20: expected the format revision of LAMMPS 29 Sep 2021's restart "
                                      "files, 2, found 7"),
            "other byte order": (patched(16, struct.pack(">i", 1)),
                                 "at byte 16: expected the byte-order mark 1, found it byte-swapped"),
            "other tagint size": (patched(data.find(struct.pack("<2i", 2, 4), 40) + 4, struct.pack("<i", 8)),
                                  "expected the header field TAGINT of this build's engine, 4 bytes, found 8"),
            "closing magic damaged": (data[:-3] + b"XYZ", "expected LAMMPS' closing magic string"),
        }
    else:
        cases = {
            "flipped magic": (patched(0, struct.pack("<i", 9)),
                              "at byte 0: expected the header's first flag 0 (the version string), found 9"),
            "wrong version": (patched(8, b"Version LAMMPS  "),
                              "at byte 8: expected the version string of a LIGGGHTS restart file"),
            "other byte order": (patched(4, struct.pack(">i", struct.unpack_from("<i", data, 4)[0])),
                                 f"(byte-swapped it reads {struct.unpack_from('<i', data, 4)[0]}: a file written on "
                                 "a machine of the other byte order?)"),
            "other tagint size": (patched(data.find(struct.pack("<2i", 2, 4), 8) + 4, struct.pack("<i", 8)),
                                  "expected the header field TAGINT of this build's engine, 4 bytes, found 8"),
        }
    n0 = struct.unpack_from("<i", data, chunk_len_at)[0]
    cases["chunk length damaged"] = (patched(chunk_len_at, struct.pack("<i", n0 + 1000)),
                                     f"at byte {chunk_len_at}: the atom chunk of processor 0 of 2 declares {n0 + 1000} "
                                     "doubles")
    cases["bytes appended"] = (data + b"\0" * 12, f"at byte {len(data)}: expected the end of the file after")
    cases["other engine's file"] = (MAGIC + data if engine == "liggghts" else data[16:], "at byte 0: expected")
    return cases


@pytest.mark.parametrize("engine", ["liggghts", "lammps"])
def test_damaged_files_stop_with_the_message(good, tmp_path, engine):
    """Each damage: the walk's message with the offset and what was expected (the tool);
    two of them through the command at 2 ranks before read_restart: one ERROR line
    naming the command, the file, the offset; no crash, no hang."""
    if (engine, 2) not in good:
        pytest.skip(f"{engine} driver not built")
    cases = damaged(good[(engine, 2)], engine)
    files = []
    for name, (blob, _) in cases.items():
        files.append(tmp_path / (name.replace(" ", "_").replace("'", "") + ".restart"))
        files[-1].write_bytes(blob)
    verdicts = check_with_tool(engine, files)
    failures = [f"{name}: {verdicts[path.name]!r} lacks {expect!r}" for (name, (_, expect)), path
                in zip(cases.items(), files) if expect not in verdicts[path.name]]
    for name in ("chunk length damaged", "flipped magic"):
        blob, expect = cases[name]
        res = check_in_engine(engine, tmp_path / name.replace(" ", "_"), blob, 2, read=True)
        if res is None:
            failures.append(f"{name}: hung")
            continue
        errors = [l for l in res.stdout.splitlines() if l.startswith("ERROR")]
        if res.returncode <= 0 or not errors:
            failures.append(f"{name}: exit {res.returncode}, no ERROR line: {res.stdout[-300:]!r}")
        elif not (errors[0].startswith(f"ERROR: check_restart: state.restart is not a complete {NAME[engine]} "
                                       "restart file") and expect in errors[0]):
            failures.append(f"{name}: {errors[0]!r} lacks {expect!r}")
    assert not failures, failures


def test_liggghts_read_restart_misbehaves_on_cut_files(good, tmp_path):
    """Why the check exists: LIGGGHTS 3.8's read_restart, at 1 rank, on the 2-rank file
    cut at 60 % and 40 bytes short of its end: some cut crashes (signal), hangs, or is read
    without complaint (exit 0); check_restart reports each."""
    data = good[("liggghts", 2)]
    outcomes = {}
    for n in (len(data) * 60 // 100, len(data) - 40):
        folder = tmp_path / f"cut_{n}"
        folder.mkdir()
        (folder / "state.restart").write_bytes(data[:n])
        deck = folder / "in.read"
        deck.write_text("atom_modify map array\nread_restart state.restart\n")
        res = run_raw("liggghts", folder, deck, 1, timeout=15)
        outcomes[n] = ("hang" if res is None else "crash" if res.returncode < 0 or res.returncode > 128 or
                       "signal" in res.stdout + res.stderr else "read" if res.returncode == 0 else "error")
        (tmp_path / f"cut_{n}.restart").write_bytes(data[:n])
    verdicts = check_with_tool("liggghts", [tmp_path / f"cut_{n}.restart" for n in outcomes])
    print("read_restart on the cut files:", outcomes)
    assert len(verdicts) == len(outcomes) and all(v.startswith("at byte ") for v in verdicts.values()), verdicts
    assert set(outcomes.values()) - {"error"}, outcomes
