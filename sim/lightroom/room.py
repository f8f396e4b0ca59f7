"""Rooms read from small TOML files, with defaults (layout.py) for
everything a file leaves out."""

from __future__ import annotations

import tomllib
from dataclasses import fields, replace
from importlib.resources import files
from pathlib import Path
from typing import Any

from .layout import Box, Light, Robot, Room
from .room_check import check_data, check_room, read_room_text

__all__ = ["Box", "Light", "Robot", "Room", "check", "load_room", "parse_room", "room_names", "room_source"]

ROOMS = files("brickrl_sim.lightroom") / "rooms"  # package data: the shipped rooms


def _build(cls: type, data: dict[str, Any], where: str) -> Any:
    names = {f.name for f in fields(cls)}
    unknown = set(data) - names
    if unknown:
        raise ValueError(
            f"{where}: unknown key(s) {', '.join(sorted(unknown))}; known: {', '.join(sorted(names))}"
        )
    return cls(**data)


def parse_room(data: dict[str, Any], where: str) -> Room:
    check_data(data, where)  # types and bounds first: nothing below may see a string for a width
    data = dict(data)
    robot = _build(Robot, data.pop("robot", {}), f"{where} [robot]")
    lights = tuple(_build(Light, d, f"{where} [[lights]]") for d in data.pop("lights", [])) or Room.lights
    boxes = tuple(_build(Box, d, f"{where} [[boxes]]") for d in data.pop("boxes", []))
    room = replace(_build(Room, data, where), robot=robot, lights=lights, boxes=boxes)
    check(room, where)
    return room


def check(room: Room, where: str) -> None:
    """RoomError (a ValueError) naming the first field out of its range."""
    check_room(room, where)


def room_names() -> list[str]:
    return sorted(p.name.removesuffix(".toml") for p in ROOMS.iterdir() if p.name.endswith(".toml"))


def room_source(name_or_path: str):  # type: ignore[no-untyped-def]
    """The file a room comes from (a shipped room's package resource, or a
    path), checked to exist: ValueError naming the choices if not."""
    path = Path(name_or_path)
    if not path.suffix:
        res = ROOMS / f"{name_or_path}.toml"
        # a shipped room's name is a name: "../x" must not reach a file beside the package
        if name_or_path not in room_names() or not res.is_file():
            raise ValueError(f"no room named {name_or_path!r}; shipped rooms: {', '.join(room_names())}")
        return res
    if not path.exists():  # a FIFO or device exists: read_room_text refuses it by name
        raise ValueError(
            f"{path}: no such room file (a TOML file, or a shipped room's name: {', '.join(room_names())})"
        )
    return path


def load_room(name_or_path: str) -> Room:
    """A shipped room by name, or a TOML file by path."""
    src = room_source(name_or_path)
    where = str(src)
    text = read_room_text(src, where)
    try:
        data = tomllib.loads(text)
    except RecursionError:  # tomllib recurses into nested arrays and inline tables
        raise ValueError(f"{where}: not valid TOML (nested too deeply)") from None
    except OSError as e:
        raise ValueError(f"{where}: cannot read ({e.strerror})") from e
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{where}: not valid TOML ({e})") from e
    except UnicodeDecodeError as e:
        raise ValueError(f"{where}: not a text file ({e.reason} at byte {e.start})") from e
    except ValueError as e:  # an integer of thousands of digits: int() refuses it inside tomllib
        raise ValueError(f"{where}: not valid TOML ({e})") from e
    data.setdefault("name", Path(src.name).stem)
    return parse_room(data, where)
