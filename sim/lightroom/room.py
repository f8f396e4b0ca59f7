"""Rooms and robots as data, read from small TOML files with defaults for
everything a file leaves out."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

ROOMS = Path(__file__).parent / "rooms"


@dataclass(frozen=True)
class Light:
    x: float
    y: float
    intensity: float = 80.0  # sensor units facing the light at zero distance


@dataclass(frozen=True)
class Box:
    """An axis-aligned rectangular obstacle."""

    x0: float
    y0: float
    x1: float
    y1: float


@dataclass(frozen=True)
class Robot:
    radius: float = 0.08  # m; the touch bumpers sit on this circle
    wheel_base: float = 0.12  # m
    speed: float = 0.25  # m/s of a wheel driven forward
    slip: float = 0.05  # relative wheel speed noise (standard deviation)
    sensor_angle: float = 35.0  # degrees either side of the heading
    sensor_noise: float = 0.7  # standard deviation, sensor units
    period: float = 0.1  # s of robot time per control step
    substeps: int = 2


@dataclass(frozen=True)
class Room:
    name: str = "default"
    width: float = 3.0  # m
    height: float = 2.0
    ambient: float = 12.0  # sensor units everywhere
    falloff: float = 1.0  # m at which a light's contribution halves
    lights: tuple[Light, ...] = (Light(2.6, 1.0),)
    boxes: tuple[Box, ...] = ()
    goal_radius: float = 0.3  # m from a light: the robot found it
    time_limit: float = 60.0  # s of robot time for an evaluation run
    start_min_distance: float = 1.2  # m from every light for a random start
    robot: Robot = field(default_factory=Robot)


def _build(cls: type, data: dict[str, Any], where: str) -> Any:
    names = {f.name for f in fields(cls)}
    unknown = set(data) - names
    if unknown:
        raise ValueError(
            f"{where}: unknown key(s) {', '.join(sorted(unknown))}; known: {', '.join(sorted(names))}"
        )
    return cls(**data)


def parse_room(data: dict[str, Any], where: str) -> Room:
    data = dict(data)
    robot = _build(Robot, data.pop("robot", {}), f"{where} [robot]")
    lights = tuple(_build(Light, d, f"{where} [[lights]]") for d in data.pop("lights", [])) or Room.lights
    boxes = tuple(_build(Box, d, f"{where} [[boxes]]") for d in data.pop("boxes", []))
    room = replace(_build(Room, data, where), robot=robot, lights=lights, boxes=boxes)
    check(room, where)
    return room


def check(room: Room, where: str) -> None:
    if room.width <= 4 * room.robot.radius or room.height <= 4 * room.robot.radius:
        raise ValueError(f"{where}: room {room.width}x{room.height} m is too small for the robot")
    for light in room.lights:
        if not (0 <= light.x <= room.width and 0 <= light.y <= room.height):
            raise ValueError(f"{where}: light at ({light.x}, {light.y}) is outside the room")
    for b in room.boxes:
        if not (b.x0 < b.x1 and b.y0 < b.y1):
            raise ValueError(f"{where}: box {b} has no area")
    if room.robot.period <= 0 or room.robot.substeps < 1:
        raise ValueError(f"{where}: control period and substeps must be positive")


def room_names() -> list[str]:
    return sorted(p.stem for p in ROOMS.glob("*.toml"))


def load_room(name_or_path: str) -> Room:
    """A shipped room by name, or a TOML file by path."""
    path = Path(name_or_path)
    if not path.suffix:
        path = ROOMS / f"{name_or_path}.toml"
        if not path.exists():
            raise ValueError(f"no room named {name_or_path!r}; shipped rooms: {', '.join(room_names())}")
    try:
        data = tomllib.loads(path.read_text())
    except OSError as e:
        raise ValueError(f"{path}: cannot read ({e.strerror})") from e
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path}: not valid TOML ({e})") from e
    data.setdefault("name", path.stem)
    return parse_room(data, str(path))
