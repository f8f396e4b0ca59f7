"""Rooms and robots as data: frozen dataclasses with a default for every
field a room file may leave out (room.py reads the files, room_check.py
says what they may hold; both import this module, which imports neither)."""

from __future__ import annotations

from dataclasses import dataclass, field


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
    seed: int | None = None  # the room's own draws (starts, slip, noise); None: the caller's seed
