"""What a room file may say: every key typed and bounded, checked before a
Room is built, and the built room checked as a whole (lamps and boxes
inside it, room to start in, steps short enough for the physics).

A refusal is a RoomError, one line: `WHERE: FIELD: VALUE, allowed RANGE`.
The bounds (docs/tables.md, "What the tools accept") are wide enough for any room a robot could
drive in and narrow enough that nothing later overflows, divides by zero,
or runs for hours: at most MAX_LIGHTS lamps and MAX_BOXES boxes, rooms of
0.1 to 100 m a side, episodes of at most MAX_EPISODE_STEPS control steps.
"""

from __future__ import annotations

import datetime
import math
import os
import stat
import unicodedata
from typing import Any

import numpy as np

from .layout import Box, Light, Robot, Room

MAX_LIGHTS = 64
MAX_BOXES = 64
MAX_EPISODE_STEPS = 10_000  # time_limit / period: an evaluation start runs at most this long
MAX_NAME = 100
MIN_FREE_SHARE = 0.02  # of the room where a start may go: World.reset draws 1,000 times per robot
MAX_ROOM_FILE = 1 << 20

# key: (low, high, what) for numbers; substeps is the one whole number
ROOM_RANGES: dict[str, tuple[float, float, str]] = {
    "width": (0.1, 100.0, "m"),
    "height": (0.1, 100.0, "m"),
    "ambient": (0.0, 100.0, "sensor units"),
    "falloff": (0.01, 100.0, "m"),
    "goal_radius": (0.01, 10.0, "m"),
    "time_limit": (1.0, 600.0, "s"),
    "start_min_distance": (0.0, 100.0, "m"),
}
ROBOT_RANGES: dict[str, tuple[float, float, str]] = {
    "radius": (0.01, 1.0, "m"),
    "wheel_base": (0.01, 2.0, "m"),
    "speed": (0.01, 5.0, "m/s"),
    "slip": (0.0, 1.0, "(relative)"),
    "sensor_angle": (0.0, 90.0, "degrees"),
    "sensor_noise": (0.0, 100.0, "sensor units"),
    "period": (0.01, 1.0, "s"),
}
SUBSTEPS = (1, 100)
LIGHT_RANGES: dict[str, tuple[float, float, str]] = {"intensity": (0.0, 1000.0, "sensor units")}
POSITION = ("x", "y")
BOX = ("x0", "y0", "x1", "y1")


def unprintable(c: str) -> bool:
    """Control, format, unassigned or private characters, and the line and
    paragraph separators (str.splitlines breaks on them)."""
    return unicodedata.category(c)[0] == "C" or unicodedata.category(c) in ("Zl", "Zp")


class Plain(str):
    """A description standing in for a value (`missing`, `a FIFO`): shown unquoted."""


MISSING = Plain("missing")


def file_kind(mode: int) -> str:
    """What a file that is not a regular one is (brickrl.tables.validate says it the same way)."""
    for test, name in (
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


class RoomError(ValueError):
    """A refused room: `WHERE: FIELD: VALUE, allowed ALLOWED`, one line."""

    def __init__(self, where: str, field: str, value: object, allowed: str) -> None:
        self.where, self.field, self.value, self.allowed = where, field, value, allowed
        super().__init__(f"{_line(where)}: {field}: {_show(value)}, allowed {allowed}")


def _line(text: str, limit: int = 200) -> str:
    text = "".join(c if not unprintable(c) else c.encode("unicode_escape").decode() for c in text)
    return text if len(text) <= limit else text[:limit] + "..."


def _show(value: object) -> str:
    if isinstance(value, Plain):
        return _line(str(value), 60)
    if isinstance(value, dict):
        value = "a table " + repr(value) if value else "an empty table"
    elif isinstance(value, list):
        value = "an array " + repr(value) if value else "an empty array"
    elif isinstance(value, datetime.date | datetime.time):
        value = f"a date/time {value.isoformat()}"
    else:
        value = repr(value)
    return _line(value, 60)


def _number(value: object, where: str, field: str, lo: float, hi: float, unit: str) -> float:
    # bool is an int in Python, and a huge TOML int overflows float(): compare before converting
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if ok and isinstance(value, float):
        ok = math.isfinite(value)
    if not ok or not lo <= value <= hi:  # type: ignore[operator]
        raise RoomError(where, field, value, f"numbers {lo:g}..{hi:g} {unit}".rstrip())
    return float(value)  # type: ignore[arg-type]


def _table(
    value: object, where: str, field: str, known: tuple[str, ...], required: tuple[str, ...] = ()
) -> dict:
    if not isinstance(value, dict):
        raise RoomError(where, field, value, "a table of " + ", ".join(known))
    prefix = f"{field}." if field != "room" else ""
    unknown = [k for k in value if k not in known]
    if unknown:
        k = unknown[0]
        raise RoomError(
            where, f"unknown key {prefix}{_line(str(k), 40)}", value[k], "only " + ", ".join(known)
        )
    for k in required:
        if k not in value:
            raise RoomError(where, f"{prefix}{k}", MISSING, "a number (required)")
    return value


def _array(value: object, where: str, field: str, lo: int, hi: int) -> list:
    if not isinstance(value, list):
        raise RoomError(where, field, value, f"{lo}..{hi} [[{field}]] tables")
    if not lo <= len(value) <= hi:
        raise RoomError(where, field, len(value), f"{lo}..{hi} [[{field}]] tables")
    return value


def check_name(value: object, where: str) -> str:
    """A room's name names its runs' folders: a name, never a path."""
    ok = (
        isinstance(value, str)
        and 1 <= len(value) <= MAX_NAME
        and not any(c in "/\\" or unprintable(c) for c in value)
        and value not in (".", "..")
    )
    if not ok:
        raise RoomError(
            where, "name", value, f"1..{MAX_NAME} printable characters without '/' or '\\', not '.' or '..'"
        )
    return value  # type: ignore[return-value]


def check_data(data: dict[str, Any], where: str) -> None:
    """The parsed TOML of a room file, before anything is built from it."""
    known = tuple(f for f in Room.__dataclass_fields__)
    _table(data, where, "room", known)
    if "name" in data:
        check_name(data["name"], where)
    if "seed" in data:
        _seed(data["seed"], where)
    for key, (lo, hi, unit) in ROOM_RANGES.items():
        if key in data:
            _number(data[key], where, key, lo, hi, unit)
    if "lights" not in data:
        raise RoomError(where, "lights", MISSING, f"1..{MAX_LIGHTS} [[lights]] tables, each with x and y")
    for i, lt in enumerate(_array(data["lights"], where, "lights", 1, MAX_LIGHTS)):
        f = f"lights[{i}]"
        _table(lt, where, f, tuple(Light.__dataclass_fields__), POSITION)
        for k in POSITION:
            _number(lt[k], where, f"{f}.{k}", 0.0, 100.0, "m")
        if "intensity" in lt:
            _number(lt["intensity"], where, f"{f}.intensity", *LIGHT_RANGES["intensity"])
    for i, b in enumerate(_array(data.get("boxes", []), where, "boxes", 0, MAX_BOXES)):
        f = f"boxes[{i}]"
        _table(b, where, f, tuple(Box.__dataclass_fields__), BOX)
        for k in BOX:
            _number(b[k], where, f"{f}.{k}", 0.0, 100.0, "m")
    rb = _table(data.get("robot", {}), where, "robot", tuple(Robot.__dataclass_fields__))
    for key, (lo, hi, unit) in ROBOT_RANGES.items():
        if key in rb:
            _number(rb[key], where, f"robot.{key}", lo, hi, unit)
    if "substeps" in rb:
        s = rb["substeps"]
        if isinstance(s, bool) or not isinstance(s, int) or not SUBSTEPS[0] <= s <= SUBSTEPS[1]:
            raise RoomError(where, "robot.substeps", s, f"whole numbers {SUBSTEPS[0]}..{SUBSTEPS[1]}")


def _free_share(room: Any) -> float:
    """The share of the room where World.reset may put a robot, on a grid."""
    r = room.robot.radius
    x, y = np.meshgrid(np.linspace(0, room.width, 201), np.linspace(0, room.height, 201))
    x, y = x.ravel(), y.ravel()
    ok = (x > r) & (x < room.width - r) & (y > r) & (y < room.height - r)
    for b in room.boxes:
        ok &= ~((x > b.x0 - r) & (x < b.x1 + r) & (y > b.y0 - r) & (y < b.y1 + r))
    for lt in room.lights:
        ok &= np.hypot(x - lt.x, y - lt.y) >= room.start_min_distance
    return float(ok.mean())


SEED_MAX = 0xFFFFFFFF


def _seed(value: object, where: str) -> None:
    if value is not None and (
        isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= SEED_MAX
    ):
        raise RoomError(where, "seed", value, f"whole numbers 0..{SEED_MAX}")


def check_room(room: Any, where: str) -> None:
    """A built Room as a whole (also one made in code, not read from a file)."""
    if not isinstance(room, Room):
        raise RoomError(where, "room", room, "a lightroom.Room")
    check_name(room.name, where)
    _seed(room.seed, where)
    for key, (lo, hi, unit) in ROOM_RANGES.items():
        _number(getattr(room, key), where, key, lo, hi, unit)
    rb = room.robot
    for key, (lo, hi, unit) in ROBOT_RANGES.items():
        _number(getattr(rb, key), where, f"robot.{key}", lo, hi, unit)
    if (
        isinstance(rb.substeps, bool)
        or not isinstance(rb.substeps, int)
        or not 1 <= rb.substeps <= SUBSTEPS[1]
    ):
        raise RoomError(where, "robot.substeps", rb.substeps, f"whole numbers {SUBSTEPS[0]}..{SUBSTEPS[1]}")
    if not 1 <= len(room.lights) <= MAX_LIGHTS:
        raise RoomError(where, "lights", len(room.lights), f"1..{MAX_LIGHTS} lamps")
    if len(room.boxes) > MAX_BOXES:
        raise RoomError(where, "boxes", len(room.boxes), f"0..{MAX_BOXES} boxes")
    if room.width <= 4 * rb.radius or room.height <= 4 * rb.radius:
        raise RoomError(
            where,
            "width x height",
            Plain(f"{room.width} x {room.height} m"),
            f"more than 4 robot radii ({4 * rb.radius:g} m) a side",
        )
    for i, lt in enumerate(room.lights):
        _number(lt.x, where, f"lights[{i}].x", 0.0, room.width, "m (anything else is outside the room)")
        _number(lt.y, where, f"lights[{i}].y", 0.0, room.height, "m (anything else is outside the room)")
        _number(lt.intensity, where, f"lights[{i}].intensity", *LIGHT_RANGES["intensity"])
    for i, b in enumerate(room.boxes):
        for k, hi in (("x0", room.width), ("x1", room.width), ("y0", room.height), ("y1", room.height)):
            _number(getattr(b, k), where, f"boxes[{i}].{k}", 0.0, hi, "m (inside the room)")
        if not (b.x0 < b.x1 and b.y0 < b.y1):
            raise RoomError(
                where,
                f"boxes[{i}]",
                Plain(f"({b.x0}, {b.y0})-({b.x1}, {b.y1})"),
                "x0 < x1 and y0 < y1 (an area)",
            )
    travel = rb.speed * rb.period / rb.substeps
    if travel > rb.radius:
        raise RoomError(
            where,
            "robot.speed x period / substeps",
            Plain(f"{travel:g} m"),
            f"at most the robot's radius ({rb.radius:g} m): it must not pass through a box in one substep",
        )
    episode = room.time_limit / rb.period
    if episode > MAX_EPISODE_STEPS:
        raise RoomError(
            where, "time_limit / robot.period", Plain(f"{episode:g} steps"), f"1..{MAX_EPISODE_STEPS} steps"
        )
    if room.time_limit < rb.period:
        raise RoomError(
            where, "time_limit", room.time_limit, f"at least one control period ({rb.period:g} s)"
        )
    share = _free_share(room)
    if share < MIN_FREE_SHARE:
        raise RoomError(
            where,
            "start_min_distance",
            room.start_min_distance,
            f"a distance that leaves {MIN_FREE_SHARE:.0%} of the room free to start in "
            f"(free: {share:.1%}, away from walls, boxes and lamps)",
        )


def read_room_text(src: Any, where: str) -> str:
    """A room file's text. A path must be a regular file of at most
    MAX_ROOM_FILE bytes: a FIFO or a device would block the reader or never
    end. Shipped rooms (package resources) are read as they are."""
    from pathlib import Path

    if not isinstance(src, Path):
        return str(src.read_text())
    try:
        st = os.stat(src)
        if not stat.S_ISREG(st.st_mode):
            raise RoomError(where, "room file", Plain(file_kind(st.st_mode)), "a regular file")
        if st.st_size > MAX_ROOM_FILE:
            raise RoomError(
                where, "room file", Plain(f"{st.st_size} bytes"), f"files up to {MAX_ROOM_FILE} bytes"
            )
        # O_NONBLOCK: should the path turn into a FIFO after the stat, open() must not wait for a writer
        fd = os.open(src, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY)
        with os.fdopen(fd, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                raise RoomError(
                    where, "room file", Plain(file_kind(os.fstat(f.fileno()).st_mode)), "a regular file"
                )
            raw = f.read(MAX_ROOM_FILE + 1)
    except OSError as e:
        raise RoomError(where, "room file", Plain(str(e.strerror)), "a readable regular file") from None
    if len(raw) > MAX_ROOM_FILE:
        raise RoomError(
            where,
            "room file",
            Plain(f"more than {MAX_ROOM_FILE} bytes"),
            f"files up to {MAX_ROOM_FILE} bytes",
        )
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise RoomError(
            where, "room file", Plain(f"not UTF-8 at byte {e.start}"), "UTF-8 TOML text"
        ) from None
