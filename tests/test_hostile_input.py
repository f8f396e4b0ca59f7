"""Hostile input: table files of every format, log records, rooms and CLI
arguments. Every bad input gets one line naming its field and exit code 1
(2 for an argument argparse refuses), never a traceback, never a hang, and
nothing is written under or outside --out; every good one is taken.

Each oracle below is written from the documented ranges (docs/tables.md "What the
tools accept"), not from brickrl.tables.validate, so a check that drifts from the
documentation fails here."""

from __future__ import annotations

import contextlib
import datetime
import json
import math
import os
import re
import signal
import struct
import subprocess
import sys
import traceback
import unicodedata
import zlib
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from brickrl.cli.main import main
from brickrl.tables.tablefile import FORMAT, crc16
from brickrl.tables.tablelog import MAGIC, TableLog, read_log

from .conftest import DATA

GOOD_DOC: dict[str, Any] = json.loads((DATA / "tony_a.json").read_text())
GOOD_TABLE = bytes.fromhex(GOOD_DOC["table"])
FUNC = [HealthCheck.function_scoped_fixture, HealthCheck.too_slow]
HANG_SECONDS = 20  # one in-process command; the slowest good one here takes about a second
TALLY: Counter[str] = Counter()  # inputs tried / refused / accepted, by family

# -- the documented ranges (docs/tables.md), restated for the oracles -------------------------------
PARAMS = {
    "algo": (0, 2),
    "rounding": (0, 2),
    "alpha": (0, 255),
    "gamma": (0, 128),
    "epsilon": (0, 255),
    "seed": (0, 2**32 - 1),
    "task": (0, 1),
}
COUNT_MAX = 2**53
TIME_MAX = 253402300799.0


def unprintable(c: str) -> bool:
    """Control, format, unassigned or private characters, and the line and
    paragraph separators (str.splitlines breaks on them)."""
    return unicodedata.category(c)[0] == "C" or unicodedata.category(c) in ("Zl", "Zp")


def is_int(v: object, lo: int, hi: int) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and lo <= v <= hi


def is_num(v: object, lo: float, hi: float) -> bool:
    if isinstance(v, bool) or not isinstance(v, int | float):
        return False
    return (isinstance(v, int) or math.isfinite(v)) and lo <= v <= hi


def is_text(v: object, limit: int = 256) -> bool:
    return isinstance(v, str) and len(v) <= limit and all(not unprintable(c) for c in v)


def finite_json(v: object) -> bool:
    """JSON proper: NaN and Infinity are not JSON numbers."""
    if isinstance(v, float):
        return math.isfinite(v)
    if isinstance(v, list):
        return all(finite_json(x) for x in v)
    if isinstance(v, dict):
        return all(finite_json(x) for x in v.values())
    return True


def stats_value_ok(v: object, depth: int = 0) -> bool:
    if v is None or isinstance(v, bool):
        return True
    if isinstance(v, int | float):
        return is_num(v, -1e15, 1e15)
    if isinstance(v, str):
        return is_text(v)
    if isinstance(v, list | dict):
        if depth >= 6 or len(v) > 4096:
            return False
        items = v.values() if isinstance(v, dict) else v
        return all(stats_value_ok(x, depth + 1) for x in items)
    return False


def stats_ok(v: object) -> bool:
    if not isinstance(v, dict):
        return False
    for k in ("light", "reward"):
        if v.get(k) is not None and not is_num(v[k], -1e15, 1e15):
            return False
    if v.get("success") is not None and not is_num(v["success"], 0, 1):
        return False
    return stats_value_ok(v)


def params_ok(v: object) -> bool:
    return isinstance(v, dict) and all(k in PARAMS and is_int(x, *PARAMS[k]) for k, x in v.items())


def field_ok(field: str, v: object, n_states: int = 24) -> bool:
    """Is v a good value for this field of a 24 x 9 table's metadata?"""
    if not finite_json(v):
        return False
    top, _, sub = field.partition(".")
    if top == "params" and sub:
        return sub in PARAMS and is_int(v, *PARAMS[sub])
    if top == "stats" and sub:
        return stats_ok({sub: v})
    return {
        "version": lambda: is_int(v, 1, 1),
        "shape": lambda: (
            isinstance(v, list)
            and len(v) == 2
            and all(is_int(x, 1, 255) for x in v)
            and v[0] * v[1] == len(GOOD_TABLE)
        ),
        "format": lambda: v == FORMAT,
        "params": lambda: params_ok(v),
        "crc16": lambda: isinstance(v, str) and v.lower() == f"{crc16(GOOD_TABLE):04x}",
        "table": lambda: isinstance(v, str) and v.lower() == GOOD_TABLE.hex(),
        "steps": lambda: v is None or is_int(v, 0, COUNT_MAX),
        "step": lambda: is_int(v, 0, COUNT_MAX),
        "episodes": lambda: is_int(v, 0, COUNT_MAX),
        "time": lambda: is_num(v, 0, TIME_MAX),
        "source": lambda: is_text(v),
        "visits": lambda: (
            isinstance(v, list) and len(v) == n_states and all(is_int(x, 0, COUNT_MAX) for x in v)
        ),
        "stats": lambda: stats_ok(v),
        "task": lambda: is_text(v, 64) or is_int(v, 0, 255),
    }[top]()


# -- running the CLI in-process ---------------------------------------------------------------
@contextlib.contextmanager
def no_hang(what: str) -> Iterator[None]:
    """TimeoutError after HANG_SECONDS: a blocked open() of a FIFO fails the test instead of hanging it."""

    def hang(signum: int, frame: object) -> None:
        raise TimeoutError(f"{what} hung (a special file read or written?)")

    old = signal.signal(signal.SIGALRM, hang)
    signal.setitimer(signal.ITIMER_REAL, HANG_SECONDS)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def run(argv: list[str], capsys: pytest.CaptureFixture[str]) -> tuple[int, str, str]:
    """main(argv) with any exception but SystemExit counted as a traceback."""
    capsys.readouterr()
    try:
        with no_hang("brickrl " + " ".join(argv)):
            rc = main(argv)
    except SystemExit as e:
        rc = e.code if isinstance(e.code, int) else 2
    except BaseException:  # anything escaping main is the bug this suite looks for
        pytest.fail(f"traceback from brickrl {' '.join(argv)}:\n{traceback.format_exc()}")
    out = capsys.readouterr()
    assert "Traceback" not in out.err
    return rc, out.out, out.err


def refused(rc: int, err: str, *words: str, usage: bool = False) -> None:
    """Exit 1 and one line naming the field (2 and argparse's error line for usage)."""
    lines = err.strip().splitlines()
    if usage:
        assert rc == 2, err
        line = lines[-1]
        assert "error:" in line and len([x for x in lines if "error:" in x]) == 1, err
    else:
        assert rc == 1, f"accepted (exit {rc}): {err}"
        assert len(lines) == 1, f"not one line: {err!r}"
        line = lines[0]
    assert line.startswith("brickrl "), line
    low = line.lower()
    assert any(w.lower() in low for w in words), f"{words} not named in: {line}"


class Case:
    """A fresh folder per hypothesis example: inputs in it, --out beside them
    (never made unless the run is good), and a listing to prove nothing else
    appeared."""

    n = 0

    def __init__(self, root: Path) -> None:
        Case.n += 1
        self.dir = root / f"c{Case.n}"
        self.dir.mkdir()
        self.out = self.dir / "out"

    def file(self, name: str, data: bytes | str) -> Path:
        p = self.dir / name
        if isinstance(data, str):
            data = data.encode("utf-8", "surrogatepass")
        p.write_bytes(data)
        return p

    def listing(self) -> set[str]:
        return {str(p.relative_to(self.dir)) for p in self.dir.rglob("*")}


def nothing_written(case: Case, before: set[str]) -> None:
    after = case.listing()
    assert after == before, f"written: {sorted(after - before)}"


# -- JSON table files ---------------------------------------------------------------------------
class Raw:
    """JSON text spliced in as it stands: what json.dumps would never write."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return f"Raw({self.text[:20]!r})"


RAWS = [
    Raw("1e400"),
    Raw("-1e400"),
    Raw("NaN"),
    Raw("Infinity"),
    Raw("9" * 5000),
    Raw("[" * 3000 + "]" * 3000),
]
VALUES = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.integers(-300, 300),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.lists(st.integers(-300, 300), max_size=30),
    st.lists(st.floats(), max_size=3),
    st.dictionaries(st.text(max_size=6), st.integers(-(2**60), 2**60) | st.floats() | st.none(), max_size=3),
    st.sampled_from(
        [
            {},
            [],
            [24, 9],
            [216, 1],
            [8, 27],
            [0, 9],
            [24.0, 9],
            [24, 9, 1],
            [-24, -9],
            [300, 1],
            1,
            1.0,
            "445f",
            "445F",
            "0x445f",
            FORMAT,
            "float32 little-endian",
            GOOD_DOC["table"],
            GOOD_DOC["table"].upper(),
            " " + GOOD_DOC["table"],
            "cliff",
            "tony",
            "a\nb",
            "a\u2028b",
            "\x85",
            "\x1b[2J",
            {"alpha": 1e400},
            {"alpha": 115, "bogus": 1},
            {"seed": 2**32},
            {"seed": -1},
            {"reward": {}},
            {"success": 2},
            {"reward": None, "success": None},
            {"chosen": {"index": 0, "validation": {"success_rate": 1.0}}},
        ]
    ),
    st.sampled_from(RAWS),
)
TABLE_FIELDS = [
    "version",
    "shape",
    "format",
    "params",
    "params.alpha",
    "params.seed",
    "params.algo",
    "params.bogus",
    "crc16",
    "table",
    "steps",
    "time",
    "source",
    "visits",
    "stats",
    "stats.reward",
    "stats.success",
    "task",
    "episodes",
]
KEYWORD = {"crc16": "crc", "steps": "steps", "step": "step"}


def with_field(meta: dict[str, Any], field: str, value: object) -> str:
    """meta as JSON text with field set to value (Raw values spliced in)."""
    doc = json.loads(json.dumps(meta))
    top, _, sub = field.partition(".")
    marker = "@@RAW@@"
    put = marker if isinstance(value, Raw) else value
    if sub:
        inner = doc.get(top) if isinstance(doc.get(top), dict) else {}
        inner[sub] = put
        doc[top] = inner
    else:
        doc[top] = put
    text = json.dumps(doc, ensure_ascii=False)
    return text.replace(f'"{marker}"', value.text) if isinstance(value, Raw) else text


def named(field: str, value: object, unparsable: str) -> list[str]:
    """What a refusal must name: the field, or (for text that is no JSON) the parse failure."""
    top = field.partition(".")[0]
    words = [KEYWORD.get(top, top)]
    if isinstance(value, Raw) or not finite_json(value):
        words.append(unparsable)
    return words


def expect_from(field: str, value: object, n_states: int = 24) -> bool:
    return not isinstance(value, Raw) and field_ok(field, value, n_states)


@settings(max_examples=300, deadline=None, suppress_health_check=FUNC)
@given(field=st.sampled_from(TABLE_FIELDS), value=VALUES)
def test_json_table_fields(tmp_path: Path, capsys, field: str, value: object) -> None:  # type: ignore[no-untyped-def]
    case = Case(tmp_path)
    path = case.file("t.json", with_field(GOOD_DOC, field, value))
    good = expect_from(field, value)
    before = case.listing()
    out = case.dir / "x.npy"
    for argv in (["inspect", str(path)], ["export", str(path), str(out)]):
        rc, _, err = run(argv, capsys)
        TALLY["json table: runs"] += 1
        if good:
            assert rc == 0, f"a good table refused: {err}"
            TALLY["json table: accepted good"] += 1
        else:
            refused(rc, err, *named(field, value, "not a table file (invalid JSON"))
            nothing_written(case, before)
            TALLY["json table: refused bad"] += 1


# -- table-log records ----------------------------------------------------------------------------
def record(meta_text: str, table: bytes) -> bytes:
    raw = meta_text.encode("utf-8", "surrogatepass")
    body = struct.pack(">H", len(raw)) + raw + table
    return b"QR" + struct.pack(">I", len(body)) + body + struct.pack(">I", zlib.crc32(body))


def log_bytes(*records: bytes) -> bytes:
    return MAGIC + struct.pack(">H", 1) + b"".join(records)


GOOD_META: dict[str, Any] = read_log(DATA / "tony.qlog").records[0].meta
LOG_FIELDS = [f if f != "steps" else "step" for f in TABLE_FIELDS if f not in ("table", "episodes", "task")]


@settings(max_examples=300, deadline=None, suppress_health_check=FUNC)
@given(field=st.sampled_from(LOG_FIELDS), value=VALUES, salvage=st.booleans())
def test_log_record_fields(tmp_path: Path, capsys, field: str, value: object, salvage: bool) -> None:  # type: ignore[no-untyped-def]
    case = Case(tmp_path)
    meta = with_field(GOOD_META, field, value)
    assume(len(meta.encode("utf-8", "surrogatepass")) < 65536)
    path = case.file("t.qlog", log_bytes(record(meta, GOOD_TABLE)))
    good = expect_from(field, value)
    before = case.listing()
    rc, _, err = run(["inspect", str(path)] + (["--salvage"] if salvage else []), capsys)
    TALLY["log record: runs"] += 1
    if good:
        assert rc == 0, f"a good record refused: {err}"
        TALLY["log record: accepted good"] += 1
    else:
        # without --salvage the damaged record is named; with it, no whole record is left
        words = ["no whole record"] if salvage else named(field, value, "record metadata unreadable")
        refused(rc, err, *words)
        nothing_written(case, before)
        TALLY["log record: refused bad"] += 1


@settings(max_examples=150, deadline=None, suppress_health_check=FUNC)
@given(
    field=st.sampled_from(["step", "source", "params", "stats", "stats.reward", "stats.success"]),
    value=VALUES,
)
def test_the_writer_never_writes_what_the_reader_refuses(tmp_path: Path, field: str, value: object) -> None:
    case = Case(tmp_path)
    path = case.dir / "w.qlog"
    assume(not isinstance(value, Raw))
    kw: dict[str, Any] = {"step": 0, "source": "test", "params": {}, "stats": None}
    top, _, sub = field.partition(".")
    kw[top] = {sub: value} if sub else value
    try:
        with TableLog(path) as log:
            log.append(GOOD_TABLE, (24, 9), **kw)
    except ValueError:
        TALLY["log writer: refused"] += 1
        res = read_log(path)
        assert res.records == [] and res.problems == []  # nothing half written
        return
    res = read_log(path)
    assert len(res.records) == 1 and not res.problems
    TALLY["log writer: written and read back"] += 1


# -- .npy and .csv tables ---------------------------------------------------------------------
DTYPES = st.one_of(
    hnp.integer_dtypes(),
    hnp.unsigned_integer_dtypes(),
    hnp.floating_dtypes(),
    hnp.complex_number_dtypes(),
    hnp.boolean_dtypes(),
    hnp.datetime64_dtypes(),
    hnp.timedelta64_dtypes(),
    hnp.byte_string_dtypes(max_len=4),
    hnp.unicode_string_dtypes(max_len=4),
    st.just(np.dtype([("a", "i1"), ("b", "f4")])),
)


def npy_ok(a: np.ndarray) -> bool:
    if a.dtype.kind not in "iuf" or a.ndim != 2 or not all(1 <= n <= 255 for n in a.shape):
        return False
    v = a.astype(np.float64) if a.dtype.kind == "f" else a
    if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
        return False
    return bool(np.all((v >= -128) & (v <= 127) & (v == np.round(v))))


@settings(max_examples=200, deadline=None, suppress_health_check=FUNC)
@given(arr=hnp.arrays(DTYPES, hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=6)))
def test_npy_tables(tmp_path: Path, capsys, arr: np.ndarray) -> None:  # type: ignore[no-untyped-def]
    case = Case(tmp_path)
    path = case.dir / "t.npy"
    np.save(path, arr, allow_pickle=False)
    before = case.listing()
    rc, _, err = run(["inspect", str(path)], capsys)
    TALLY["npy: runs"] += 1
    if npy_ok(arr):
        assert rc == 0, f"a good array refused: {err}"
        TALLY["npy: accepted good"] += 1
    else:
        refused(rc, err, "dtype", "shape", "value")
        nothing_written(case, before)
        TALLY["npy: refused bad"] += 1


CELLS = st.one_of(
    st.integers(-200, 200).map(str),
    st.sampled_from(
        ["x", "", " 5", "5 ", "1_0", "\u0663", "1e2", "+5", "-0", "127", "128", "-129", "9" * 20, "nan"]
    ),
)
_CELL = re.compile(r" *[+-]?[0-9]{1,4} *", re.ASCII)  # "1, 2, 3" is a good row


@settings(max_examples=200, deadline=None, suppress_health_check=FUNC)
@given(rows=st.lists(st.lists(CELLS, min_size=1, max_size=5), max_size=5), bom=st.booleans())
def test_csv_tables(tmp_path: Path, capsys, rows: list[list[str]], bom: bool) -> None:  # type: ignore[no-untyped-def]
    case = Case(tmp_path)
    path = case.file("t.csv", "\ufeff" * bom + "\n".join(",".join(r) for r in rows) + "\n")
    kept = [r for r in rows if r != [""]]  # an empty line is no row
    good = (
        bool(kept)
        and all(_CELL.fullmatch(c) and -128 <= int(c) <= 127 for r in kept for c in r)
        and len({len(r) for r in kept}) == 1
    )
    before = case.listing()
    rc, _, err = run(["inspect", str(path)], capsys)
    TALLY["csv: runs"] += 1
    if good:
        assert rc == 0, f"a good CSV refused: {err}"
        TALLY["csv: accepted good"] += 1
    else:
        refused(rc, err, "line", "CSV")
        nothing_written(case, before)
        TALLY["csv: refused bad"] += 1


def _npy_header(shape: tuple[int, ...], descr: str = "<i1") -> bytes:
    head = repr({"descr": descr, "fortran_order": False, "shape": shape}).encode()
    head += b" " * (63 - (len(head) + 10) % 64) + b"\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(head)) + head


def _special_files(root: Path) -> dict[str, Path]:
    fifo = root / "fifo.qlog"
    os.mkfifo(fifo)
    for suffix in (".json", ".npy", ".csv"):
        os.mkfifo(root / f"fifo{suffix}")
    (root / "dir.qlog").mkdir()
    (root / "link.json").symlink_to(root / "fifo.json")
    return {
        "fifo.qlog": fifo,
        "fifo.json": root / "fifo.json",
        "fifo.npy": root / "fifo.npy",
        "fifo.csv": root / "fifo.csv",
        "dir.qlog": root / "dir.qlog",
        "link.json": root / "link.json",
    }


def _fixed_bad_tables(root: Path) -> list[tuple[Path, tuple[str, ...]]]:
    """The issue's examples, one file each, with the words their refusal must contain."""
    bad: list[tuple[Path, tuple[str, ...]]] = []

    def add(name: str, data: bytes | str, *words: str) -> None:
        p = root / name
        p.write_bytes(data.encode() if isinstance(data, str) else data)
        bad.append((p, words))

    add("inf_shape.json", with_field(GOOD_DOC, "shape", Raw("[1e400, 9]")), "shape")
    add("alpha_1e400.json", with_field(GOOD_DOC, "params.alpha", Raw("1e400")), "params.alpha")
    add("format.json", with_field(GOOD_DOC, "format", "float32"), "format")
    add("params_obj.json", with_field(GOOD_DOC, "params.alpha", {}), "params.alpha")
    add(
        "stats_obj.qlog",
        log_bytes(record(with_field(GOOD_META, "stats.reward", {}), GOOD_TABLE)),
        "stats.reward",
    )
    add("params_obj.qlog", log_bytes(record(with_field(GOOD_META, "params", []), GOOD_TABLE)), "params")
    add("time_big.qlog", log_bytes(record(with_field(GOOD_META, "time", 1e300), GOOD_TABLE)), "time")
    add("shape_300.qlog", log_bytes(record(with_field(GOOD_META, "shape", [300, 1]), b"\0" * 300)), "shape")
    for kind, arr in [
        ("str", np.array([["a", "b"]])),
        ("bytes", np.array([[b"a", b"b"]])),
        ("datetime", np.array([["2020-01-01"]], dtype="datetime64[D]")),
        ("timedelta", np.array([[1, 2]], dtype="timedelta64[s]")),
        ("complex", np.array([[1 + 2j]])),
        ("struct", np.zeros((2, 2), dtype=[("a", "i1")])),
    ]:
        p = root / f"{kind}.npy"
        np.save(p, arr, allow_pickle=False)
        bad.append((p, ("dtype",)))
    p = root / "object.npy"
    np.save(p, np.array([[object()]], dtype=object), allow_pickle=True)
    bad.append((p, ("dtype", "npy")))
    buf = root / "zip.npz"
    np.savez(buf, a=np.zeros((24, 9), dtype=np.int8))
    add("npz_named.npy", buf.read_bytes(), "npy")
    add("huge_header.npy", _npy_header((99999, 99999)), "shape")
    add("truncated.npy", _npy_header((24, 9)) + b"\0" * 10, "npy")
    add("garbage_header.npy", b"\x93NUMPY\x01\x00\x10\x00{'descr': <<<<}\n", "npy")
    add("big_int.csv", "99999999999999999999,1\n", "line 1")
    add("nul.csv", "1,\0\n", "line 1", "csv")
    return bad


COMMANDS = [
    ["inspect", "{f}"],
    ["diff", "{f}", "{f}"],
    ["export", "{f}", "{out}/t.json"],
    ["plot", "{f}", "--out", "{out}/plots"],
    ["evaluate", "{f}", "--starts", "1"],
    ["upload", "{f}", "--interface", "virtual", "--channel", "hostile", "--timeout", "0.2"],
]


def test_every_command_refuses_the_issues_table_files(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    inputs = tmp_path / "in"
    inputs.mkdir()
    cases = _fixed_bad_tables(inputs) + [(p, ("regular file",)) for p in _special_files(inputs).values()]
    out = tmp_path / "out"
    for path, words in cases:
        for cmd in COMMANDS:
            argv = [a.format(f=path, out=out) for a in cmd]
            if cmd[0] == "upload" and "--timeout" in argv:
                argv = argv[: argv.index("--timeout")]  # upload takes no --timeout: the file is refused first
            rc, _, err = run(argv, capsys)
            TALLY["fixed table files x commands: runs"] += 1
            refused(rc, err, *words)
            assert not out.exists(), f"{argv} made {out}"
            TALLY["fixed table files x commands: refused"] += 1


def test_export_never_writes_into_a_special_file(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    target = tmp_path / "out.npy"
    os.mkfifo(target)
    rc, _, err = run(["export", str(DATA / "tony.qlog"), str(target)], capsys)
    refused(rc, err, "regular file")


# -- rooms --------------------------------------------------------------------------------------
def toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, datetime.date | datetime.time):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))} = {toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(v)


def toml_doc(doc: dict[str, Any]) -> str:
    return "".join(f"{json.dumps(k)} = {toml_value(v)}\n" for k, v in doc.items())


BASE_ROOM: dict[str, Any] = {
    "name": "hostile",
    "width": 3.0,
    "height": 2.0,
    "lights": [{"x": 2.6, "y": 1.0, "intensity": 80.0}],
    "boxes": [{"x0": 1.4, "y0": 0.75, "x1": 1.6, "y1": 1.25}],
    "robot": {"radius": 0.08, "speed": 0.25, "period": 0.1, "substeps": 2},
}
# documented ranges of one field alone (cross-field rules come on top)
ROOM_RANGE = {
    "width": (0.1, 100),
    "height": (0.1, 100),
    "ambient": (0, 100),
    "falloff": (0.01, 100),
    "goal_radius": (0.01, 10),
    "time_limit": (1, 600),
    "start_min_distance": (0, 100),
    "robot.radius": (0.01, 1),
    "robot.wheel_base": (0.01, 2),
    "robot.speed": (0.01, 5),
    "robot.slip": (0, 1),
    "robot.sensor_angle": (0, 90),
    "robot.sensor_noise": (0, 100),
    "robot.period": (0.01, 1),
    "lights[0].intensity": (0, 1000),
    "lights[0].x": (0, 3.0),
    "lights[0].y": (0, 2.0),
    "boxes[0].x0": (0, 3.0),
}
ROOM_FIELDS = [
    *ROOM_RANGE,
    "robot.substeps",
    "name",
    "lights",
    "boxes",
    "robot",
    "lights[0]",
    "bogus",
    "robot.bogus",
]
ROOM_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-2, 10),
    st.integers(-5, 200),
    st.integers(-(2**80), 2**80),
    st.booleans(),
    st.text(max_size=10),
    st.dates(),
    st.datetimes(),
    st.lists(st.floats(0, 2), max_size=3),
    st.sampled_from(
        [
            {},
            [],
            [{}],
            [{"x": 1.0}],
            [{"x": 1.0, "y": 1.0}] * 65,
            [{"x": 1.0, "y": 1.0, "intensity": -1.0}],
            "../h3_room_escape",
            "/tmp/abs_escape",
            "a/b",
            "..",
            ".",
            " padded ",
            "ok room \u00fc",
            "tab\there",
            1e-9,
            1e9,
            0,
            2.0,
        ]
    ),
)


def set_room_field(doc: dict[str, Any], field: str, value: object) -> dict[str, Any]:
    doc = json.loads(json.dumps(doc))
    m = re.fullmatch(r"(\w+)\[0\](?:\.(\w+))?", field)
    if m:
        lst, key = m.groups()
        if key:
            doc[lst][0][key] = value
        else:
            doc[lst][0] = value
    elif "." in field:
        sect, key = field.split(".")
        doc[sect][key] = value
    else:
        doc[field] = value
    return doc


def room_field_ok(field: str, v: object) -> bool | None:
    """True/False for a field whose range alone decides; None when the other
    fields decide too (the room as a whole must then be refused or work)."""
    if field in ROOM_RANGE:
        return None if is_num(v, *ROOM_RANGE[field]) else False
    if field == "robot.substeps":
        return None if is_int(v, 1, 100) else False
    if field == "name":
        ok = isinstance(v, str) and 1 <= len(v) <= 100 and v not in (".", "..")
        return ok and not any(c in "/\\" or unprintable(c) for c in v)
    if field in ("bogus", "robot.bogus"):
        return False
    if field == "lights":
        ok = (
            isinstance(v, list)
            and 1 <= len(v) <= 64
            and all(isinstance(x, dict) and {"x", "y"} <= set(x) for x in v)
        )
        return None if ok else False
    if field == "lights[0]":
        ok = isinstance(v, dict) and {"x", "y"} <= set(v) and set(v) <= {"x", "y", "intensity"}
        return None if ok else False
    if field == "boxes":
        return None if isinstance(v, list) and len(v) <= 64 else False
    if field == "robot":
        return None if isinstance(v, dict) and set(v) <= {"radius", "wheel_base", "speed"} else False
    raise AssertionError(field)


def room_runs(path: Path) -> None:
    """An accepted room must be one the simulator can run."""
    from brickrl_sim.lightroom import World, load_room

    room = load_room(str(path))
    w = World(room, 8, seed=1)
    rng = np.random.default_rng(0)
    for _ in range(20):
        w.step(rng.integers(0, 3, 8), rng.integers(0, 3, 8))
        s = w.sense()
        assert np.all((s.left >= 0) & (s.left <= 100)) and np.all(np.isfinite(w.x))


@settings(max_examples=300, deadline=None, suppress_health_check=FUNC)
@given(field=st.sampled_from(ROOM_FIELDS), value=ROOM_VALUES, cmd=st.sampled_from(["train", "evaluate"]))
def test_room_fields(tmp_path: Path, capsys, field: str, value: object, cmd: str) -> None:  # type: ignore[no-untyped-def]
    import tomllib

    case = Case(tmp_path)
    text = toml_doc(set_room_field(BASE_ROOM, field, value))
    path = case.file("room.toml", text)
    try:
        tomllib.loads(text)
        parses = True
    except tomllib.TOMLDecodeError:
        parses = False  # e.g. a NUL or DEL in a string: TOML has no way to say it
    verdict = room_field_ok(field, value) if parses else False
    before = case.listing()
    escape = Path("/tmp/abs_escape")
    if verdict is not False:
        from brickrl_sim.lightroom import load_room

        try:
            load_room(str(path))
        except ValueError as e:
            assert verdict is None, f"a good room refused: {e}"
            msg = str(e)
            assert "\n" not in msg and ": " in msg
            TALLY["room: refused (whole room out of range)"] += 1
            return
        room_runs(path)
        TALLY["room: accepted good"] += 1
        return
    if cmd == "train":
        argv = ["train", "--backend", "mirror", "--room", str(path), "--steps", "20", "--dump-every", "10"]
        argv += ["--curve-seeds", "0", "--eval-starts", "1", "--out", str(case.out), "--quiet"]
    else:
        argv = ["evaluate", str(DATA / "tony.qlog"), "--room", str(path), "--starts", "1"]
    rc, _, err = run(argv, capsys)
    TALLY["room: runs"] += 1
    words = [field.split(".")[-1].split("[")[0], "TOML", "unknown key", "lights", "robot"]
    refused(rc, err, *words)
    nothing_written(case, before)
    assert not list(escape.parent.glob(escape.name + "*")), "a room's name wrote outside --out"
    TALLY["room: refused bad"] += 1


GOOD_ROOMS = st.fixed_dictionaries(
    {
        "name": st.text(
            st.characters(codec="utf-8", exclude_categories=["C", "Zl", "Zp"], exclude_characters="/\\"),
            min_size=1,
            max_size=20,
        ).filter(lambda n: n not in (".", "..")),
        "width": st.floats(1.0, 100.0),
        "height": st.floats(1.0, 100.0),
        "ambient": st.floats(0, 100),
        "falloff": st.floats(0.01, 100),
        "goal_radius": st.floats(0.01, 0.2),
        "time_limit": st.floats(1, 600),
        "lamps": st.lists(
            st.tuples(st.floats(0, 1), st.floats(0, 1), st.floats(0, 1000)), min_size=1, max_size=64
        ),
        "boxes": st.lists(st.tuples(st.floats(0, 0.9), st.floats(0, 0.9), st.floats(0.01, 0.1)), max_size=3),
        "start": st.floats(0, 1),
        "radius": st.floats(0.01, 0.2),
        "wheel_base": st.floats(0.01, 2),
        "speed": st.floats(0.01, 5),
        "slip": st.floats(0, 1),
        "angle": st.floats(0, 90),
        "noise": st.floats(0, 100),
        "period": st.floats(0.06, 1),
        "substeps": st.integers(1, 100),
    }
)


@settings(max_examples=120, deadline=None, suppress_health_check=FUNC)
@given(g=GOOD_ROOMS)
def test_good_rooms_are_taken(tmp_path: Path, g: dict[str, Any]) -> None:
    """Rooms inside every documented range, the cross-field rules kept by
    construction: none may be refused, and each must run."""
    w, h = g["width"], g["height"]
    r = min(g["radius"], min(w, h) / 10)
    substeps = max(g["substeps"], math.ceil(g["speed"] * g["period"] / r))
    assume(substeps <= 100)
    # lamps keep their start exclusion small: 64 lamps of 1/40 of the room leave most of it free
    start = g["start"] * min(w, h) / (4 * math.sqrt(len(g["lamps"])))
    doc = {
        "name": g["name"],
        "width": w,
        "height": h,
        "ambient": g["ambient"],
        "falloff": g["falloff"],
        "goal_radius": g["goal_radius"],
        "time_limit": max(g["time_limit"], g["period"]),
        "start_min_distance": start,
        "lights": [{"x": a * w, "y": b * h, "intensity": i} for a, b, i in g["lamps"]],
        "boxes": [{"x0": a * w, "y0": b * h, "x1": (a + s) * w, "y1": (b + s) * h} for a, b, s in g["boxes"]],
        "robot": {
            "radius": r,
            "wheel_base": g["wheel_base"],
            "speed": g["speed"],
            "slip": g["slip"],
            "sensor_angle": g["angle"],
            "sensor_noise": g["noise"],
            "period": g["period"],
            "substeps": substeps,
        },
    }
    case = Case(tmp_path)
    path = case.file("good.toml", toml_doc(doc))
    room_runs(path)
    TALLY["good rooms: accepted"] += 1


def test_shipped_rooms_and_a_good_room_train(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    room = tmp_path / "mine.toml"
    room.write_text(toml_doc({**BASE_ROOM, "name": "Küche mit Lampe"}))
    for spec in ("default", "small", "two_lamps", str(room)):
        out = tmp_path / "out"
        argv = ["train", "--backend", "mirror", "--room", spec, "--steps", "20", "--dump-every", "10"]
        rc, _, err = run(
            [*argv, "--curve-seeds", "0", "--eval-starts", "1", "--out", str(out), "--quiet"], capsys
        )
        assert rc == 0, err
        (run_dir,) = out.iterdir()
        assert (run_dir / "tables.qlog").is_file()
        for p in out.rglob("*"):
            assert out in p.resolve().parents
        for p in list(out.rglob("*"))[::-1]:
            p.rmdir() if p.is_dir() else p.unlink()
        out.rmdir()


@pytest.mark.parametrize("name", ["../h3_room_escape", "/tmp/h3_abs_escape", "a/../../b", "x\\y", "\u202e"])
def test_a_rooms_name_is_never_a_path(tmp_path: Path, capsys, name: str) -> None:  # type: ignore[no-untyped-def]
    room = tmp_path / "escape.toml"
    room.write_text(toml_doc({**BASE_ROOM, "name": name}))
    out = tmp_path / "out"
    argv = ["train", "--backend", "mirror", "--room", str(room), "--steps", "20", "--dump-every", "10"]
    rc, _, err = run([*argv, "--curve-seeds", "0", "--out", str(out), "--quiet"], capsys)
    refused(rc, err, "name")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["escape.toml"]
    assert not list(Path("/tmp").glob("h3_abs_escape*")), "a room's name wrote outside --out"


def test_special_room_files_are_refused(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    fifo = tmp_path / "r.toml"
    os.mkfifo(fifo)
    (tmp_path / "d.toml").mkdir()
    for spec in (fifo, tmp_path / "d.toml", Path("/dev/zero.toml")):
        rc, _, err = run(["evaluate", str(DATA / "tony.qlog"), "--room", str(spec), "--starts", "1"], capsys)
        refused(rc, err, "regular file", "no such room file")


# -- arguments ------------------------------------------------------------------------------------
U32 = 2**32 - 1
# (command prefix, option, oracle for the value's text); the prefix makes every other argument good
TRAIN = ["train", "--backend", "mirror", "--curve-seeds", "0", "--quiet"]
CLIFF = ["train", "--task", "cliff", "--quiet"]
EVAL = ["evaluate", str(DATA / "tony.qlog")]
RUN = ["run", "--interface", "virtual", "--channel", "hostile-args"]
ASCII_INT = re.compile(r"[+-]?[0-9]+", re.ASCII)


def int_in(lo: int, hi: int):  # type: ignore[no-untyped-def]
    return lambda t: bool(ASCII_INT.fullmatch(t.strip())) and lo <= int(t) <= hi


def float_in(lo: float, hi: float, lo_open: bool = False, hi_open: bool = False):  # type: ignore[no-untyped-def]
    def ok(t: str) -> bool:
        try:
            v = float(t)
        except ValueError:
            return False
        if not math.isfinite(v):
            return False
        return (lo < v if lo_open else lo <= v) and (v < hi if hi_open else v <= hi)

    return ok


ARGS = [
    (TRAIN, "--seed", int_in(0, U32)),
    (TRAIN, "--steps", int_in(1, 2**31 - 1)),
    (TRAIN, "--dump-every", int_in(1, 2**31 - 1)),
    (TRAIN, "--eval-starts", int_in(1, 100_000)),
    (TRAIN, "--alpha", float_in(0, 1, hi_open=True)),
    (TRAIN, "--epsilon", float_in(0, 1, hi_open=True)),
    (TRAIN, "--gamma", float_in(0, 1)),
    (CLIFF, "--log-every", int_in(1, 10_000_000)),
    (CLIFF, "--episodes", int_in(1, 10_000_000)),
    (CLIFF, "--seed", int_in(0, U32)),
    (EVAL, "--starts", int_in(1, 100_000)),
    (EVAL, "--seed", int_in(0, U32)),
    (EVAL, "--step", int_in(0, 2**63)),
    (RUN, "--seed", int_in(0, U32)),
    (RUN, "--steps", int_in(1, 2**31 - 1)),
    (RUN, "--dump-every", float_in(0, math.inf, lo_open=True)),
]
ARG_TEXT = st.one_of(
    st.integers(-(2**70), 2**70).map(str),
    st.integers(-3, 3).map(str),
    st.sampled_from(
        [
            "18446744073709551616",
            "4294967296",
            "4294967295",
            "-1",
            "0",
            "-5",
            "1e400",
            "nan",
            "inf",
            "-inf",
            "1_000",
            "0x10",
            "\u0661",
            "",
            " 7",
            "1.5",
            "0.999",
            "1.0",
        ]
    ),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
)


@settings(max_examples=400, deadline=None, suppress_health_check=FUNC)
@given(which=st.sampled_from(range(len(ARGS))), text=ARG_TEXT)
def test_arguments(tmp_path: Path, capsys, which: int, text: str) -> None:  # type: ignore[no-untyped-def]
    from brickrl.cli.limits import check_args
    from brickrl.cli.main import _parser
    from brickrl.tables.validate import InputError

    prefix, opt, ok = ARGS[which]
    case = Case(tmp_path)
    out = ["--out", str(case.out)] if prefix[0] in ("train", "run") else []
    argv = [*prefix, *out, f"{opt}={text}"]
    if ok(text):
        # a good value must parse and pass; running it would be a whole training
        args = _parser().parse_args(argv)
        try:
            check_args(args)
        except InputError as e:
            # good alone, out of a bound joining it to another argument (--steps and --dump-every)
            assert "--steps" in str(e) or "--dump-every" in str(e), e
            TALLY["arguments: refused (joined bound)"] += 1
            return
        TALLY["arguments: accepted good"] += 1
        return
    before = case.listing()
    rc, _, err = run(argv, capsys)
    TALLY["arguments: runs"] += 1
    refused(rc, err, opt, opt.lstrip("-").replace("-", "_"), usage=rc == 2)
    nothing_written(case, before)
    TALLY["arguments: refused bad"] += 1


@pytest.mark.parametrize(
    "argv, word",
    [
        (["--steps", "100", "--dump-every", "500"], "--dump-every"),
        (["--steps", "2000000", "--dump-every", "1"], "--steps / --dump-every"),
        (["--seed", "4294967290", "--curve-seeds", "16"], "--seed + --curve-seeds"),
        (["--eval-starts", "100000"], "robots"),
    ],
)
def test_arguments_taken_together(tmp_path: Path, capsys, argv: list[str], word: str) -> None:  # type: ignore[no-untyped-def]
    rc, _, err = run(["train", "--backend", "mirror", "--out", str(tmp_path / "out"), *argv], capsys)
    refused(rc, err, word)
    assert not (tmp_path / "out").exists()


# -- a few real processes: exit codes, stderr and hangs ------------------------------------------
def cli(*argv: str, timeout: float = 30) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "brickrl", *argv],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def test_processes_answer_with_one_line(tmp_path: Path) -> None:
    fifo = tmp_path / "t.qlog"
    os.mkfifo(fifo)
    room = tmp_path / "nan.toml"
    room.write_text(toml_doc(set_room_field(BASE_ROOM, "robot.speed", math.nan)))
    slow = tmp_path / "slow.toml"
    slow.write_text(toml_doc(set_room_field(BASE_ROOM, "robot.period", 1e-9)))
    out = tmp_path / "out"
    for argv, code, word in [
        (["inspect", str(fifo)], 1, "a FIFO"),
        (
            ["train", "--room", str(room), "--steps", "20", "--dump-every", "10", "--out", str(out)],
            1,
            "speed",
        ),
        (["evaluate", str(DATA / "tony.qlog"), "--room", str(slow), "--starts", "1"], 1, "period"),
        (["train", "--seed", "18446744073709551616", "--out", str(out)], 2, "--seed"),
        (["train", "--task", "cliff", "--log-every", "0", "--out", str(out)], 2, "--log-every"),
    ]:
        res = cli(*argv)
        assert res.returncode == code, (argv, res.stderr)
        assert "Traceback" not in res.stderr and word in res.stderr.strip().splitlines()[-1], res.stderr
        if code == 1:
            assert res.stderr.count("\n") == 1, res.stderr
        assert not out.exists()


@pytest.fixture(scope="module", autouse=True)
def _tally() -> Any:
    yield
    if os.environ.get("HOSTILE_SUMMARY"):
        sys.__stdout__.write("\n" + "\n".join(f"{k}: {v}" for k, v in sorted(TALLY.items())) + "\n")


def test_plot_of_the_largest_table_is_bounded(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """A 255 x 255 table drawn at full size was a 160-megapixel figure that took minutes."""
    path = tmp_path / "big.npy"
    np.save(path, np.random.default_rng(0).integers(-128, 128, (255, 255)).astype(np.int8))
    rc, _, err = run(["plot", str(path), "--out", str(tmp_path / "plots")], capsys)
    assert rc == 0, err
    assert all(p.stat().st_size < 5_000_000 for p in (tmp_path / "plots").iterdir())


GOOD_DTYPES = st.one_of(hnp.integer_dtypes(), hnp.unsigned_integer_dtypes(), hnp.floating_dtypes())


@settings(max_examples=60, deadline=None, suppress_health_check=FUNC)
@given(
    arr=hnp.arrays(
        GOOD_DTYPES,
        st.tuples(st.integers(1, 255), st.integers(1, 12)),
        elements=st.integers(0, 127),
    ),
    negate=st.booleans(),
)
def test_good_tables_are_taken(tmp_path: Path, capsys, arr: np.ndarray, negate: bool) -> None:  # type: ignore[no-untyped-def]
    """Every int or float array of whole numbers -128..127, 1..255 x 1..255,
    as .npy and as .csv, reads back as the same int8 table."""
    if negate and arr.dtype.kind != "u":
        arr = -arr
    want = arr.astype(np.int8)
    case = Case(tmp_path)
    npy = case.dir / "t.npy"
    np.save(npy, arr, allow_pickle=False)
    csv = case.file(
        "t.csv", "# a comment\n" + "\n".join(",".join(str(int(v)) for v in row) for row in want) + "\n"
    )
    for path in (npy, csv):
        rc, _, err = run(["export", str(path), str(case.dir / f"back{path.suffix}.json")], capsys)
        assert rc == 0, f"a good {path.suffix} table refused: {err}"
        doc = json.loads((case.dir / f"back{path.suffix}.json").read_text())
        assert bytes.fromhex(doc["table"]) == want.tobytes() and doc["shape"] == list(want.shape)
        TALLY["good npy/csv tables: accepted"] += 1


MIRROR_RUN = ["train", "--backend", "mirror", "--steps", "20", "--dump-every", "10", "--curve-seeds", "0"]
MIRROR_RUN += ["--eval-starts", "1", "--quiet"]


def test_paths_that_look_like_markup_are_printed_as_they_are(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """rich reads "[/]" as a closing tag: a path holding one raised MarkupError after the work was done."""
    odd = tmp_path / "a["
    odd.mkdir()
    table = odd / "]b.json"
    table.write_bytes((DATA / "tony_a.json").read_bytes())
    out = odd / "]o"
    for argv in (
        ["inspect", str(table)],
        ["export", str(table), str(odd / "]t.csv")],
        ["evaluate", str(table), "--starts", "1"],
        ["plot", str(table), "--out", str(out)],
        ["train", "--task", "cliff", "--episodes", "20", "--out", str(out), "--quiet"],
        [*MIRROR_RUN, "--room", "small", "--out", str(out)],
    ):
        rc, _, err = run(argv, capsys)
        assert rc in (0, 1) and "Error" not in err, (argv, err)  # cliff: 1 when 20 episodes miss the goal


def test_special_files_are_never_opened_for_writing_or_flashing(tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    from brickrl.tables.validate import InputError

    fifo = tmp_path / "t.qlog"
    os.mkfifo(fifo)
    with no_hang("TableLog(FIFO)"), pytest.raises(InputError, match="a FIFO, allowed a regular file"):
        TableLog(fifo)
    lx = tmp_path / "p.lx"
    os.mkfifo(lx)
    rc, _, err = run(["flash", str(lx), "--tty", "/dev/null"], capsys)
    refused(rc, err, "not a regular file")


@pytest.mark.parametrize("name", ["a\nb.json", "a\u2028b.qlog", "a\rb.csv", "a\x85b.npy"])
def test_file_names_that_break_lines_get_one_line(tmp_path: Path, capsys, name: str) -> None:  # type: ignore[no-untyped-def]
    path = tmp_path / name
    path.write_bytes(b"not a table at all")
    rc, _, err = run(["inspect", str(path)], capsys)
    refused(rc, err, "not a", "line 1")


@pytest.mark.parametrize(
    "argv",
    [
        [*MIRROR_RUN, "--room", "small", "--seed", "4294967295"],
        [*MIRROR_RUN, "--curve-seeds", "1", "--room", "small", "--seed", "4294967294"],
        [*MIRROR_RUN, "--room", "small", "--seed", "0"],
        ["evaluate", str(DATA / "tony.qlog"), "--starts", "1", "--seed", "4294967295"],
        ["train", "--task", "cliff", "--episodes", "5", "--mirror", "--seed", "4294967295", "--quiet"],
    ],
)
@pytest.mark.filterwarnings("error::RuntimeWarning")  # a one-seed band once warned of an all-NaN slice
def test_the_edges_of_the_ranges_run(tmp_path: Path, capsys, argv: list[str]) -> None:  # type: ignore[no-untyped-def]
    if argv[0] == "train":
        argv = [*argv, "--out", str(tmp_path / "out")]
    rc, _, err = run(argv, capsys)
    assert rc == 0 or (rc == 1 and "cliff" in argv and not err), err  # cliff: 1 when 5 episodes miss the goal


def test_a_simulator_that_dies_is_reported_not_waited_for() -> None:
    """A room the simulator cannot run (here: one whose sensing fails) used to kill the emulator's
    simulator thread silently; the brick then waited for sensors for ever."""
    import io
    import threading

    from brickrl.brick.emulator import Emulator

    class Broken:
        def sense(self) -> None:
            raise ValueError("room hostile: no free start")

    emu = Emulator.__new__(Emulator)  # the simulator side only: no brick_emu process
    emu.world, emu.target, emu.light_sum, emu.error = Broken(), 10, 0.0, None
    emu.hold_every, emu._held_at, emu.held = 0, 0, threading.Event()
    emu.tracker = type("T", (), {"steps": 0})()
    emu.finished = threading.Event()
    emu._req, emu._resp = io.BytesIO(b"S\n"), io.BytesIO()
    emu._serve()
    assert emu.finished.is_set() and "no free start" in str(emu.error)
