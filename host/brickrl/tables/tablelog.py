"""Append-only logs of Q-table snapshots, safe against a writer killed at
any byte: each record stands alone with its own length and CRC-32.

File:   b"BRQLOG" | version u16 BE
Record: b"QR" | body length u32 BE | body | CRC-32 of body u32 BE
Body:   meta length u16 BE | meta (UTF-8 JSON) | table bytes
meta:   time, step, source, params, shape, format, version, crc16 of the
        table, and optionally visits (per state) and stats (reward, success).
No pickle: reading a log never runs code.
"""

from __future__ import annotations

import json
import os
import struct
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO

from brickrl.tables import validate
from brickrl.tables.tablefile import FORMAT, crc16

MAGIC = b"BRQLOG"
VERSION = 1
FILE_HEAD = len(MAGIC) + 2
REC_MAGIC = b"QR"
REC_HEAD = 6
REC_TAIL = 4
MAX_BODY = 1 << 20


class LogError(ValueError):
    """A problem in a log, with the byte offset where it starts."""

    def __init__(self, path: Path, offset: int, what: str) -> None:
        self.path, self.offset, self.what = path, offset, what
        super().__init__(f"{path}: {what} at byte {offset}")


@dataclass(frozen=True)
class Record:
    offset: int
    meta: dict[str, Any]
    table: bytes

    @property
    def step(self) -> int:
        return int(self.meta.get("step", 0))

    @property
    def shape(self) -> tuple[int, int]:
        ns, na = self.meta["shape"]
        return int(ns), int(na)


@dataclass
class ReadResult:
    records: list[Record] = field(default_factory=list)
    problems: list[LogError] = field(default_factory=list)
    skipped: int = 0  # bytes not part of any whole record

    def summary(self) -> str:
        return f"{len(self.records)} whole records, {self.skipped} bytes skipped"


class TableLog:
    """Appends records; each is written by one write() and flushed."""

    def __init__(
        self, path: Path | str, fsync: bool = False, create: bool = False, wall_clock: bool = True
    ) -> None:
        """create: a new log, refused (FileExistsError) if the file exists,
        so a run never appends into another run's log. wall_clock=False:
        records carry no "time" (a run on simulated time, whose log is then
        the same bytes every time it is run with the same seed)."""
        self.path = Path(path)
        self.fsync = fsync
        self.wall_clock = wall_clock
        if create:
            try:
                self._f: BinaryIO = self.path.open("xb")
            except FileExistsError:
                raise FileExistsError(f"{self.path} exists (another run's log?): not appending") from None
            self._write(MAGIC + struct.pack(">H", VERSION))
            return
        if self.path.exists():
            validate.check_regular(self.path, "table log")  # appending to a FIFO would block
        new = not self.path.exists() or self.path.stat().st_size == 0
        if not new:
            with self.path.open("rb") as f:
                head = f.read(FILE_HEAD)
            check_head(self.path, head)
        self._f = self.path.open("ab")
        if new:
            self._write(MAGIC + struct.pack(">H", VERSION))

    def _write(self, data: bytes) -> None:
        self._f.write(data)
        self._f.flush()
        if self.fsync:
            os.fsync(self._f.fileno())

    def append(
        self,
        table: bytes,
        shape: tuple[int, int],
        step: int,
        source: str,
        params: dict[str, Any] | None = None,
        visits: list[int] | None = None,
        stats: dict[str, float | None] | None = None,
        when: float | None = None,
    ) -> None:
        ns, na = shape
        if len(table) != ns * na:
            raise ValueError(f"{len(table)} table bytes for shape {ns}x{na}")
        meta: dict[str, Any] = (
            {"time": time.time() if when is None else when} if self.wall_clock or when else {}
        )
        meta |= {
            "step": step,
            "source": source,
            "params": params or {},
            "shape": [ns, na],
            "format": FORMAT,
            "version": VERSION,
            "crc16": f"{crc16(table):04x}",
        }
        if visits is not None:
            meta["visits"] = list(visits)
        if stats is not None:
            meta["stats"] = stats
        validate.table_meta(meta, None, (), "step")  # never write a record the reader would refuse
        raw = json.dumps(meta, separators=(",", ":"), allow_nan=False).encode()
        body = struct.pack(">H", len(raw)) + raw + table
        self._write(REC_MAGIC + struct.pack(">I", len(body)) + body + struct.pack(">I", zlib.crc32(body)))

    def append_dump(
        self, dump: Any, source: str, params: dict[str, Any], stats: dict[str, float | None]
    ) -> None:
        """A table dump from a brick (anything with table, n_states, n_actions, steps)."""
        self.append(dump.table, (dump.n_states, dump.n_actions), dump.steps, source, params, stats=stats)

    def close(self) -> None:
        self._f.close()

    def __enter__(self) -> TableLog:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def check_head(path: Path, head: bytes) -> None:
    if len(head) < FILE_HEAD:
        raise LogError(path, 0, f"file of {len(head)} bytes is too short for a table log header")
    if head[: len(MAGIC)] != MAGIC:
        raise LogError(path, 0, "not a brickrl table log (bad magic)")
    version = struct.unpack(">H", head[len(MAGIC) : FILE_HEAD])[0]
    if version != VERSION:
        raise LogError(path, len(MAGIC), f"table log version {version}, this tool reads {VERSION}")


def _parse_body(path: Path, offset: int, body: bytes) -> Record:
    if len(body) < 2:
        raise LogError(path, offset, "record body too short")
    n = struct.unpack(">H", body[:2])[0]
    try:
        meta = validate.loads_json(body[2 : 2 + n].decode())
    except ValueError as e:  # UnicodeDecodeError and JSONDecodeError are ValueErrors
        raise LogError(path, offset, f"record metadata unreadable ({e})") from e
    if isinstance(meta, dict) and (isinstance(meta.get("version"), bool) or meta.get("version") != VERSION):
        shown = validate.show(meta.get("version"))
        raise LogError(path, offset, f"record version {shown}, this tool reads {VERSION}")
    try:
        # a record the writer never made (a foreign writer, or damage under a recomputed CRC)
        # is damage too: every field a tool reads is checked here, once
        ns, na = validate.table_meta(meta, None, ("version", "shape", "format", "crc16"), "step")
    except validate.InputError as e:
        raise LogError(path, offset, f"record metadata {e}") from e
    want = int(meta["crc16"], 16)
    table = body[2 + n :]
    if len(table) != ns * na:
        raise LogError(path, offset, f"record holds {len(table)} table bytes for shape {ns}x{na}")
    if crc16(table) != want:
        raise LogError(path, offset, "table CRC-16 does not match its bytes")
    return Record(offset, meta, table)


def read_log(path: Path | str) -> ReadResult:
    """Every whole, valid record; damage is skipped (resynchronising on the
    next record start) and reported with its offset."""
    path = Path(path)
    data = validate.read_regular(path, "table log", validate.MAX_LOG_FILE)
    check_head(path, data[:FILE_HEAD])
    res = ReadResult()
    pos = FILE_HEAD
    while pos < len(data):
        start = pos
        problem = None
        if data[pos : pos + 2] != REC_MAGIC:
            problem = "no record starts here"
        elif len(data) - pos < REC_HEAD:
            problem = "truncated record header"
        else:
            size = struct.unpack(">I", data[pos + 2 : pos + REC_HEAD])[0]
            end = pos + REC_HEAD + size + REC_TAIL
            if size > MAX_BODY:
                problem = f"record length {size} is implausible"
            elif end > len(data):
                problem = f"truncated record ({len(data) - pos} of {end - pos} bytes)"
            else:
                body = data[pos + REC_HEAD : pos + REC_HEAD + size]
                crc = struct.unpack(">I", data[end - REC_TAIL : end])[0]
                if zlib.crc32(body) != crc:
                    problem = "record CRC-32 mismatch"
                else:
                    try:
                        res.records.append(_parse_body(path, start, body))
                        pos = end
                        continue
                    except LogError as e:
                        problem = e.what
        nxt = data.find(REC_MAGIC, start + 1)
        nxt = len(data) if nxt < 0 else nxt
        res.problems.append(LogError(path, start, problem))
        res.skipped += nxt - start
        pos = nxt
    return res
