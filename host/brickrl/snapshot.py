"""One table to look at, from whatever file holds it: a table log (.qlog,
a record chosen by step or the last), a table file (.json), or an array
(.npy, .csv). Names for states and actions come with it."""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import cliff, tony
from .tablefile import read_table
from .tablelog import LogError, read_log
from .tasks import TASKS_BY_SHAPE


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

    def state_name(self, s: int) -> str:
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
    if step is None:
        rec = res.records[-1]
    else:
        found = [r for r in res.records if r.step == step]
        if not found:
            steps = ", ".join(str(r.step) for r in res.records[-8:])
            raise ValueError(f"{path}: no record at step {step} (last steps: {steps})")
        rec = found[-1]
    ns, na = rec.shape
    idx = res.records.index(rec) + 1
    label = f"{path} record {idx} of {len(res.records)}"
    return Snapshot(rec.table, ns, na, label, rec.step, rec.meta)


def from_array(arr: np.ndarray, label: str) -> Snapshot:
    if arr.ndim != 2 or not (1 <= arr.shape[0] <= 255 and 1 <= arr.shape[1] <= 255):
        raise ValueError(f"{label}: a table must be 2-D, states x actions (got shape {arr.shape})")
    if arr.size and (arr.min() < -128 or arr.max() > 127 or not np.all(arr == np.round(arr))):
        raise ValueError(f"{label}: values must be whole numbers in -128..127 (int8)")
    q = arr.astype(np.int8)
    return Snapshot(q.tobytes(), q.shape[0], q.shape[1], label)


def load(spec: str, step: int | None = None, salvage: bool = False) -> Snapshot:
    """spec is a path, or PATH:STEP for a record of a log."""
    path = Path(spec)
    if not path.exists() and ":" in spec:
        head, _, tail = spec.rpartition(":")
        if tail.isdigit():
            path, step = Path(head), int(tail)
    if not path.exists():
        raise ValueError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".qlog":
        return _select(path, step, salvage)
    if suffix == ".json":
        table, ns, na = read_table(path)
        meta = json.loads(path.read_text())
        return Snapshot(table, ns, na, str(path), meta.get("steps"), meta)
    if suffix == ".npy":
        try:
            arr = np.load(path, allow_pickle=False)
        except (ValueError, OSError) as e:
            raise ValueError(f"{path}: not a readable .npy array ({e})") from e
        return from_array(arr, str(path))
    if suffix == ".csv":
        try:
            rows = [
                [int(x) for x in row]
                for row in csv.reader(io.StringIO(path.read_text()))
                if row and not row[0].startswith("#")
            ]
            arr = np.array(rows)
        except ValueError as e:
            raise ValueError(f"{path}: CSV must hold whole numbers, one state a row ({e})") from e
        return from_array(arr, str(path))
    raise ValueError(f"{path}: unknown table file type {suffix or '(none)'}; use .qlog, .json, .npy or .csv")
