"""One gate for everything the host reads from outside: table files of every
format, table-log records, and the files behind them.

Every refusal is an InputError: one line `FIELD: VALUE, allowed RANGE`
(prefixed with the file it came from), which the CLI prints as
`brickrl CMD: ...` with exit code 1. The checks are by type and bound and
never by trying the value: a value that passes is one every later step
(numpy, the brick's bytes, matplotlib, time formatting) can take.
Rooms are checked in brickrl_sim.lightroom.room_check (the simulator does not import
brickrl); CLI arguments in brickrl.cli.args and brickrl.cli.limits."""

from __future__ import annotations

import json
import math
import os
import re
import stat
import unicodedata
from pathlib import Path
from typing import Any

from brickrl.protocol.defs import TASKS
from brickrl.tables.format import FORMAT, VERSION
from brickrl_sim.lightroom.room_check import file_kind

MAX_TABLE_FILE = 4 << 20  # a 255 x 255 table as JSON hex is 130 KB; as int64 .npy 520 KB
MAX_LOG_FILE = 4 << 30  # read whole into memory: 60,000 dumps of the largest table
MAX_SIDE = 255  # states and actions each fit the brick's byte (DBC, pack_table)
MAX_COUNT = 2**53  # steps, visits, episodes: exact in JSON's doubles
MAX_TIME = 253402300799.0  # 9999-12-31 23:59:59 UTC: the last second time.gmtime can print
MAX_TEXT = 256
MAX_DEPTH = 6  # of nested objects in a record's stats
MAX_ITEMS = 4096  # keys of an object or items of a list inside stats
MAX_ABS = 1e15  # any number inside stats

# The core's bytes (fixedpoint.Params.check) and the task id (SetParams.task).
PARAM_RANGES = {
    "algo": (0, 2),
    "rounding": (0, 2),
    "alpha": (0, 255),
    "gamma": (0, 128),
    "epsilon": (0, 255),
    "seed": (0, 0xFFFFFFFF),
    "task": (0, max(TASKS.values())),
}


def unprintable(c: str) -> bool:
    """Control, format, unassigned or private characters, and the line and
    paragraph separators (str.splitlines breaks on them)."""
    return unicodedata.category(c)[0] == "C" or unicodedata.category(c) in ("Zl", "Zp")


class InputError(ValueError):
    """A refused input: `[WHERE: ]FIELD: VALUE, allowed ALLOWED`, one line."""

    def __init__(self, field: str, value: object, allowed: str, where: str | os.PathLike[str] | None = None):
        self.field, self.value, self.allowed = field, value, allowed
        self.where = None if where is None else str(where)
        head = f"{one_line(self.where)}: " if self.where else ""
        super().__init__(f"{head}{field}: {show(value)}, allowed {allowed}")


def one_line(text: str, limit: int = 200) -> str:
    """Text safe to print as part of one line: no control characters, bounded."""
    text = "".join(c if not unprintable(c) else c.encode("unicode_escape").decode() for c in text)
    return text if len(text) <= limit else text[:limit] + "..."


class Plain(str):
    """A description standing in for a value (`a FIFO`, `missing`): shown as it is, unquoted."""


def show(value: object, limit: int = 60) -> str:
    """A value as the refusal names it: short, on one line."""
    if isinstance(value, Plain):
        text = str(value)
    elif isinstance(value, str):
        text = repr(value)
    elif isinstance(value, dict):
        text = "{}" if not value else "an object " + repr(value)
    elif isinstance(value, list):
        text = "[]" if not value else "a list " + repr(value)
    else:
        text = repr(value)
    return one_line(text, limit)


# -- files -------------------------------------------------------------------
def check_regular(path: Path | str, what: str) -> os.stat_result:
    """Stat a path that is about to be read: a special file would block a
    reader (a FIFO with no writer) or never end (a device), so only
    regular files pass."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError(what, Plain("no such file"), "an existing regular file", path) from None
    except (OSError, ValueError) as e:  # ValueError: a NUL byte in the path
        reason = getattr(e, "strerror", None) or str(e)
        raise InputError(what, Plain(reason), "a readable regular file", path) from None
    if not stat.S_ISREG(st.st_mode):
        raise InputError(what, Plain(file_kind(st.st_mode)), "a regular file", path)
    return st


def read_regular(path: Path | str, what: str, max_bytes: int) -> bytes:
    """A regular file's bytes, at most max_bytes; InputError otherwise."""
    st = check_regular(path, what)
    if st.st_size > max_bytes:
        raise InputError(what, Plain(f"{st.st_size} bytes"), f"files up to {max_bytes} bytes", path)
    try:
        # O_NONBLOCK: should the path turn into a FIFO after the stat, open() must not wait for a writer
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY)
    except OSError as e:
        raise InputError(what, Plain(str(e.strerror)), "a readable regular file", path) from None
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise InputError(what, Plain(file_kind(os.fstat(fd).st_mode)), "a regular file", path)
        try:
            data = f.read(max_bytes + 1)
        except OSError as e:
            raise InputError(what, Plain(str(e.strerror)), "a readable regular file", path) from None
    if len(data) > max_bytes:
        raise InputError(what, Plain(f"more than {max_bytes} bytes"), f"files up to {max_bytes} bytes", path)
    return data


def check_writable_target(path: Path | str, what: str) -> None:
    """A file about to be written: absent or a regular file, never a FIFO,
    device or directory (writing one would block or go somewhere else)."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return
    except (OSError, ValueError) as e:
        reason = getattr(e, "strerror", None) or str(e)
        raise InputError(what, Plain(reason), "a path that can be written", path) from None
    if not stat.S_ISREG(st.st_mode):
        raise InputError(what, Plain(file_kind(st.st_mode)), "a new or regular file", path)


# -- JSON ----------------------------------------------------------------------
def _no_constant(name: str) -> float:
    raise ValueError(f"{name} is not a JSON number")


def loads_json(text: str) -> Any:
    """json.loads without NaN/Infinity; ValueError (JSONDecodeError when it
    has a position) for anything it cannot take. Deep nesting raises
    RecursionError inside the json module: refused here as a ValueError."""
    try:
        return json.loads(text, parse_constant=_no_constant)
    except RecursionError:
        raise ValueError("nested too deeply") from None


# -- values --------------------------------------------------------------------
def integer(value: object, field: str, lo: int, hi: int, where: object = None) -> int:
    """A JSON whole number lo..hi (bool is not a number here)."""
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise InputError(field, value, f"whole numbers {lo}..{hi}", _where(where))
    return value


def number(value: object, field: str, lo: float, hi: float, where: object = None) -> float:
    """A finite JSON number lo..hi."""
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if not ok or not math.isfinite(float(value)) or not lo <= value <= hi:  # type: ignore[arg-type, operator]
        raise InputError(field, value, f"finite numbers {lo:g}..{hi:g}", _where(where))
    return float(value)  # type: ignore[arg-type]


def text(value: object, field: str, where: object = None, limit: int = MAX_TEXT) -> str:
    """Printable text up to `limit` characters (it is shown on terminals)."""
    if not isinstance(value, str) or len(value) > limit or any(unprintable(c) for c in value):
        raise InputError(field, value, f"text of up to {limit} printable characters", _where(where))
    return value


def _where(where: object) -> str | None:
    return None if where is None else str(where)


def shape(value: object, where: object = None) -> tuple[int, int]:
    """[states, actions], each 1..255."""
    if not isinstance(value, list) or len(value) != 2:
        raise InputError(
            "shape", value, f"[states, actions], each a whole number 1..{MAX_SIDE}", _where(where)
        )
    ns = integer(value[0], "shape[0] (states)", 1, MAX_SIDE, where)
    na = integer(value[1], "shape[1] (actions)", 1, MAX_SIDE, where)
    return ns, na


def params(value: object, where: object = None) -> dict[str, int]:
    """The core's bytes by name (fixedpoint.Params.as_dict, plus the task)."""
    if not isinstance(value, dict):
        raise InputError(
            "params", value, "an object of the core's bytes: " + ", ".join(PARAM_RANGES), _where(where)
        )
    for k, v in value.items():
        if k not in PARAM_RANGES:
            raise InputError(f"params.{one_line(k, 40)}", v, "only " + ", ".join(PARAM_RANGES), _where(where))
        lo, hi = PARAM_RANGES[k]
        integer(v, f"params.{k}", lo, hi, where)
    return value


def crc16_field(value: object, where: object = None) -> int:
    if not isinstance(value, str) or not re.fullmatch(r"[0-9a-fA-F]{4}", value):
        raise InputError("crc16", value, "4 hex digits", _where(where))
    return int(value, 16)


def _stats_value(value: object, field: str, where: object, depth: int) -> None:
    if value is None or isinstance(value, bool):
        return
    if isinstance(value, int | float):
        number(value, field, -MAX_ABS, MAX_ABS, where)
    elif isinstance(value, str):
        text(value, field, where)
    elif isinstance(value, list | dict):
        if depth >= MAX_DEPTH or len(value) > MAX_ITEMS:
            raise InputError(field, value, f"up to {MAX_ITEMS} items nested {MAX_DEPTH} deep", _where(where))
        items = value.items() if isinstance(value, dict) else enumerate(value)
        for k, v in items:
            _stats_value(v, f"{field}.{one_line(str(k), 40)}", where, depth + 1)
    else:
        raise InputError(field, value, "JSON values", _where(where))


def stats(value: object, where: object = None) -> dict[str, Any]:
    """A record's stats: the learning curve's numbers by name (light,
    reward: numbers; success: a share 0..1; each may be null), and the
    kept table's evaluation (objects of numbers)."""
    if not isinstance(value, dict):
        raise InputError("stats", value, "an object of numbers by name", _where(where))
    for key in ("light", "reward"):
        if value.get(key) is not None:
            number(value[key], f"stats.{key}", -MAX_ABS, MAX_ABS, where)
    if value.get("success") is not None:
        number(value["success"], "stats.success", 0.0, 1.0, where)
    _stats_value(value, "stats", where, 0)
    return value


def table_meta(meta: object, where: object, required: tuple[str, ...], step_key: str) -> tuple[int, int]:
    """A table file's or log record's metadata: every field the tools read,
    typed and bounded; the shape. Fields no tool reads are left alone."""
    if not isinstance(meta, dict):
        raise InputError("metadata", meta, "a JSON object", _where(where))
    for key in required:
        if key not in meta:
            raise InputError(key, Plain("missing"), "a field every table carries", _where(where))
    integer(meta.get("version", VERSION), "version", VERSION, VERSION, where)
    ns, na = shape(meta.get("shape"), where)
    if "format" in meta and meta["format"] != FORMAT:
        raise InputError("format", meta["format"], repr(FORMAT) + " (the only number format)", _where(where))
    crc16_field(meta.get("crc16"), where)
    if "params" in meta:
        params(meta["params"], where)
    # a table file's "steps" may be null (no step known); a record's "step" is its step (Record.step)
    if step_key in meta and (meta[step_key] is not None or step_key == "step"):
        integer(meta[step_key], step_key, 0, MAX_COUNT, where)
    if "time" in meta:
        number(meta["time"], "time", 0.0, MAX_TIME, where)
    if "source" in meta:
        text(meta["source"], "source", where)
    if "visits" in meta:
        v = meta["visits"]
        if not isinstance(v, list) or len(v) != ns:
            raise InputError("visits", v, f"a list of {ns} counts, one per state", _where(where))
        for i, x in enumerate(v):
            integer(x, f"visits[{i}]", 0, MAX_COUNT, where)
    if "stats" in meta:
        stats(meta["stats"], where)
    if "episodes" in meta:
        integer(meta["episodes"], "episodes", 0, MAX_COUNT, where)
    if "task" in meta:
        if isinstance(meta["task"], str):  # the cliff's table file names its task
            text(meta["task"], "task", where, 64)
        else:
            integer(meta["task"], "task", 0, MAX_SIDE, where)
    return ns, na
