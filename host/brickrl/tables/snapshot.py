"""One table to look at, from whatever file holds it: a table log (.qlog,
a record chosen by step or the last), a table file (.json), or an array
(.npy, .csv). Names for states and actions come with it."""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from brickrl.tables.tablefile import read_table_doc
from brickrl.tables.tablelog import LogError, read_log
from brickrl.tables.validate import MAX_SIDE, MAX_TABLE_FILE, InputError, one_line, read_regular
from brickrl.tasks import cliff, tony
from brickrl.tasks.registry import TASKS_BY_ID, TASKS_BY_SHAPE

# one cell: ASCII digits, spaces around them ("1, 2, 3"); int() would also take "1_0" or "٣"
_CELL = re.compile(r" *[+-]?[0-9]{1,4} *", re.ASCII)


@dataclass(frozen=True)
class Snapshot:
    table: bytes
    n_states: int
    n_actions: int
    label: str
    step: int | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def q(self) -> np.ndarray:
        return np.frombuffer(self.table, dtype=np.int8).reshape(self.n_states, self.n_actions)

    @property
    def visits(self) -> list[int] | None:
        v = self.meta.get("visits")
        return [int(x) for x in v] if isinstance(v, list) and len(v) == self.n_states else None

    @property
    def task_id(self) -> object:
        """The task its record names (params.task), or None."""
        p = self.meta.get("params")
        return p.get("task") if isinstance(p, dict) else None

    def state_name(self, s: int) -> str:
        task = TASKS_BY_ID.get(self.task_id) if isinstance(self.task_id, int) else None
        if task is None or (task.n_states, task.n_actions) != (self.n_states, self.n_actions):
            task = TASKS_BY_SHAPE.get((self.n_states, self.n_actions))
        if task is not None:
            return task.state_name(s)
        if (self.n_states, self.n_actions) == (cliff.N_STATES, cliff.N_ACTIONS):
            return f"row {s // cliff.COLS} col {s % cliff.COLS}"
        return f"state {s}"

    def action_name(self, a: int) -> str:
        if (self.n_states, self.n_actions) in TASKS_BY_SHAPE:
            return tony.action_name(a)
        if (self.n_states, self.n_actions) == (cliff.N_STATES, cliff.N_ACTIONS):
            return cliff.ACTION_NAMES[a]
        return f"action {a}"


def _select(path: Path, step: int | None, salvage: bool) -> Snapshot:
    res = read_log(path)
    if res.problems and not salvage:
        first = res.problems[0]
        raise LogError(path, first.offset, f"{first.what} ({res.summary()}; --salvage reads the rest)")
    if not res.records:
        raise LogError(path, 8, "no whole record in the log")
    near = ""
    if step is None:
        rec = res.records[-1]
    else:
        # the record at that step (the last, if a log holds two), else the
        # nearest one, the earlier of two as near, said in the label
        gap = min(abs(r.step - step) for r in res.records)
        rec = [r for r in res.records if r.step == step][-1:] or [
            next(r for r in res.records if abs(r.step - step) == gap)
        ]
        rec = rec[0]
        if rec.step != step:
            near = f" (no record at step {step}: the nearest, step {rec.step})"
    ns, na = rec.shape
    idx = res.records.index(rec) + 1
    label = f"{path} record {idx} of {len(res.records)}{near}"
    return Snapshot(rec.table, ns, na, label, rec.step, rec.meta)


def from_array(arr: np.ndarray, label: str) -> Snapshot:
    """An array of whole numbers -128..127, states x actions: InputError
    naming the first thing that is not (strings, dates, complex numbers and
    records have no int8 reading at all)."""
    dtype = getattr(arr, "dtype", None)
    if dtype is None or dtype.kind not in "iuf" or dtype.fields is not None or dtype.subdtype is not None:
        raise InputError("dtype", str(dtype or type(arr).__name__), "integer or float arrays", label)
    if arr.ndim != 2 or not (1 <= arr.shape[0] <= MAX_SIDE and 1 <= arr.shape[1] <= MAX_SIDE):
        raise InputError(
            "shape", tuple(arr.shape), f"a 2-D table, states x actions, each 1..{MAX_SIDE}", label
        )
    if dtype.kind == "f":
        bad = ~np.isfinite(arr)
        bad |= np.where(bad, False, (arr < -128) | (arr > 127) | (arr != np.round(arr)))
    else:
        bad = (arr < -128) | (arr > 127)
    if bad.any():
        i, j = (int(k) for k in np.argwhere(bad)[0])
        value = arr[i, j].item()
        raise InputError(f"value at state {i}, action {j}", value, "whole numbers in -128..127 (int8)", label)
    q = arr.astype(np.int8)
    return Snapshot(q.tobytes(), q.shape[0], q.shape[1], label)


def _read_npy(path: Path) -> np.ndarray:
    """An .npy array whose header is checked before any data is read: a
    header can claim 99999 x 99999, or a dtype no table has."""
    from numpy.lib import format as npformat

    raw = read_regular(path, "table file", MAX_TABLE_FILE)
    f = io.BytesIO(raw)
    try:
        version = npformat.read_magic(f)
        if version == (1, 0):
            shape, _, dtype = npformat.read_array_header_1_0(f)
        elif version == (2, 0):
            shape, _, dtype = npformat.read_array_header_2_0(f)
        else:
            raise ValueError(f"format version {version[0]}.{version[1]} (a table is 1.0 or 2.0)")
    except (ValueError, TypeError, KeyError, SyntaxError, OverflowError, RecursionError, EOFError) as e:
        raise ValueError(f"{path}: not a readable .npy array ({one_line(str(e))})") from e
    if dtype.kind not in "iuf" or dtype.fields is not None or dtype.subdtype is not None:
        raise InputError("dtype", str(dtype), "integer or float arrays", path)
    if len(shape) != 2 or not all(1 <= n <= MAX_SIDE for n in shape):
        raise InputError("shape", tuple(shape), f"a 2-D table, states x actions, each 1..{MAX_SIDE}", path)
    f.seek(0)
    try:
        return npformat.read_array(f, allow_pickle=False)
    except (ValueError, OSError, EOFError) as e:
        raise ValueError(f"{path}: not a readable .npy array ({one_line(str(e))})") from e


def _read_csv(path: Path) -> np.ndarray:
    raw = read_regular(path, "table file", MAX_TABLE_FILE)
    try:
        lines = csv.reader(io.StringIO(raw.decode("utf-8-sig")))  # a spreadsheet's BOM is no cell
        rows: list[list[int]] = []
        for n, row in enumerate(lines, 1):
            if not row or row[0].lstrip().startswith("#"):
                continue
            if len(rows) == MAX_SIDE or len(row) > MAX_SIDE:
                raise InputError(
                    "CSV table", f"more than {MAX_SIDE} rows or columns", f"1..{MAX_SIDE} each", path
                )
            for col, cell in enumerate(row, 1):
                if not _CELL.fullmatch(cell) or not -128 <= int(cell) <= 127:
                    raise InputError(
                        f"line {n}, column {col}",
                        cell,
                        "whole numbers in -128..127 (int8), one state a row",
                        path,
                    )
            if rows and len(row) != len(rows[0]):
                raise InputError(
                    f"line {n}", f"{len(row)} values", f"{len(rows[0])}, as in the first row", path
                )
            rows.append([int(c) for c in row])
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not a CSV table (not UTF-8 text at byte {e.start})") from e
    except csv.Error as e:
        raise ValueError(f"{path}: not a CSV table ({one_line(str(e))})") from e
    if not rows:
        raise InputError("CSV table", "no rows", f"1..{MAX_SIDE} rows of whole numbers", path)
    return np.array(rows, dtype=np.int64)


def load(spec: str, step: int | None = None, salvage: bool = False) -> Snapshot:
    """spec is a path, or PATH:STEP for a record of a log."""
    path = Path(spec)
    if not path.exists() and ":" in spec:
        head, _, tail = spec.rpartition(":")
        if tail.isascii() and tail.isdigit():
            path, step = Path(head), int(tail)
    if not path.exists():
        raise ValueError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".qlog":
        return _select(path, step, salvage)
    if suffix == ".json":
        table, ns, na, meta = read_table_doc(path)  # one read: the file cannot change in between
        return Snapshot(table, ns, na, str(path), meta.get("steps"), meta)
    if suffix == ".npy":
        return from_array(_read_npy(path), str(path))
    if suffix == ".csv":
        return from_array(_read_csv(path), str(path))
    raise ValueError(f"{path}: unknown table file type {suffix or '(none)'}; use .qlog, .json, .npy or .csv")
