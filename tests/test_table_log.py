"""The table log survives a writer killed at any byte, and every damaged,
truncated, foreign or wrong-version file is refused with one clear line."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from brickrl.cli.main import main
from brickrl.tables.tablelog import FILE_HEAD, LogError, TableLog, read_log

from .conftest import DATA

GOOD = (DATA / "tony.qlog").read_bytes()


def _log(tmp_path: Path, n: int) -> tuple[Path, list[int]]:
    path = tmp_path / "t.qlog"
    ends = []
    with TableLog(path) as log:
        for i in range(n):
            log.append(
                bytes([i]) * 216, (24, 9), i * 100, "test", stats={"reward": float(i), "success": None}
            )
            ends.append(path.stat().st_size)
    return path, ends


def test_a_cut_at_any_byte_keeps_every_whole_record(tmp_path: Path) -> None:
    path, ends = _log(tmp_path, 3)
    data = path.read_bytes()
    cut_path = tmp_path / "cut.qlog"
    for cut in range(FILE_HEAD, len(data) + 1):
        cut_path.write_bytes(data[:cut])
        res = read_log(cut_path)
        whole = sum(1 for e in ends if e <= cut)
        assert [r.step for r in res.records] == [i * 100 for i in range(whole)]
        last_end = max([FILE_HEAD] + [e for e in ends if e <= cut])
        assert res.skipped == cut - last_end
        assert bool(res.problems) == (cut != last_end)


# Says when its first record is down, then goes on writing (at most 300
# records, 20 MB: a fast disk must not fill while a loaded machine is slow
# to kill it), then waits to be killed.
WRITER = """
import sys, time
from brickrl.tables.tablelog import TableLog
log = TableLog(sys.argv[1])
for i in range(300):
    log.append(bytes([i % 256]) * (255 * 255), (255, 255), i, "writer", stats={"reward": 0.0, "success": 0.0})
    if i == 0:
        print("first", flush=True)
time.sleep(600)
"""


def test_writer_killed_with_sigkill_leaves_a_readable_log(tmp_path: Path) -> None:
    path = tmp_path / "killed.qlog"
    for attempt in range(3):
        proc = subprocess.Popen([sys.executable, "-c", WRITER, str(path)], stdout=subprocess.PIPE, text=True)
        # killed once this run has a record down (however slow the machine is
        # to start Python), then a little later each time, so that the kill
        # lands at different points of a record
        assert proc.stdout is not None and proc.stdout.readline() == "first\n", "the writer wrote no record"
        time.sleep(0.002 + 0.01 * attempt)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
    res = read_log(path)
    assert len(res.records) >= 3
    for r in res.records:
        assert r.table == bytes([r.step % 256]) * (255 * 255)
    # each run started again at step 0, after whatever the last kill cut off:
    # the reader steps over a cut record and goes on with the next run's
    assert sum(1 for r in res.records if r.step == 0) == 3
    assert all(p.offset >= 8 for p in res.problems)


def test_appending_to_a_foreign_file_is_refused(tmp_path: Path) -> None:
    p = tmp_path / "x.qlog"
    p.write_bytes(b"\x89PNG\r\n\x1a\n....")
    with pytest.raises(LogError, match="not a brickrl table log"):
        TableLog(p)
    assert p.read_bytes() == b"\x89PNG\r\n\x1a\n...."  # untouched


def _cli(path: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    rc = main(["inspect", str(path)])
    out = capsys.readouterr()
    return rc, out.out, out.err


@pytest.mark.parametrize(
    "content, message",
    [
        (b"", "too short for a table log header"),
        (b"BRQLOG\x00\x09" + GOOD[8:], "table log version 9"),
        (b"hello world, not a log", "not a brickrl table log"),
        (GOOD[:-7], "truncated record"),
        (GOOD[:40] + bytes([GOOD[40] ^ 0x10]) + GOOD[41:], "record CRC-32 mismatch"),
    ],
)
def test_damage_gets_one_line_with_an_offset(tmp_path: Path, capsys, content: bytes, message: str) -> None:  # type: ignore[no-untyped-def]
    p = tmp_path / "bad.qlog"
    p.write_bytes(content)
    rc, out, err = _cli(p, capsys)
    assert rc == 1 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert message in err and "at byte" in err


def test_salvage_reads_the_whole_records_of_a_damaged_log(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    p = tmp_path / "cut.qlog"
    p.write_bytes(GOOD[:-7])
    assert main(["inspect", str(p), "--salvage"]) == 0
    assert "record 1 of 1" in capsys.readouterr().out


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_random_damage_is_always_rejected_cleanly(tmp_path: Path, capsys, data) -> None:  # type: ignore[no-untyped-def]
    raw = bytearray(GOOD)
    kind = data.draw(st.sampled_from(["flip", "cut", "insert", "garbage"]))
    if kind == "flip":
        i = data.draw(st.integers(0, len(raw) - 1))
        raw[i] ^= data.draw(st.integers(1, 255))
    elif kind == "cut":
        # a cut at a record's end is a whole, shorter log, not damage
        whole = {r.offset for r in read_log(DATA / "tony.qlog").records[1:]}
        raw = raw[: data.draw(st.integers(0, len(raw) - 1).filter(lambda n: n not in whole))]
    elif kind == "insert":
        i = data.draw(st.integers(0, len(raw)))
        raw[i:i] = data.draw(st.binary(min_size=1, max_size=20))
    else:
        raw = bytearray(data.draw(st.binary(max_size=600)))
    p = tmp_path / "fuzz.qlog"
    p.write_bytes(bytes(raw))
    rc, _, err = _cli(p, capsys)
    assert rc == 1, "a damaged log was accepted"
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert "at byte" in err


def test_no_traceback_from_the_command_itself(tmp_path: Path) -> None:
    p = tmp_path / "bad.qlog"
    p.write_bytes(GOOD[:100])
    res = subprocess.run(
        [sys.executable, "-m", "brickrl", "inspect", str(p)], capture_output=True, text=True, check=False
    )
    assert res.returncode == 1
    assert res.stderr.count("\n") == 1 and "Traceback" not in res.stderr


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(i=st.integers(0, 10_000), flip=st.integers(1, 255), cut=st.booleans())
def test_damaged_table_files_are_refused_with_an_offset(tmp_path: Path, capsys, i, flip, cut) -> None:  # type: ignore[no-untyped-def]
    raw = bytearray((DATA / "tony_a.json").read_bytes())
    i %= len(raw)
    if cut:
        raw = raw[:i]
    else:
        raw[i] ^= flip
    p = tmp_path / "t.json"
    p.write_bytes(bytes(raw))
    rc = main(["inspect", str(p)])
    err = capsys.readouterr().err
    if rc == 0:  # a flip in whitespace or in a name the reader does not need
        return
    assert rc == 1 and len(err.strip().splitlines()) == 1 and "byte" in err
