"""Robots in one room, stepped together on simulated time: many at once in
numpy, or one in plain floats (the same model, physics.py, either way).

Motor modes per wheel: 0 forward, 1 backward, 2 stop (the firmware's
TONY_FWD/BWD/STOP); motor A drives the left wheel, C the right. Every
random draw comes from the world's seeded generator, in a fixed order, so
a run is reproducible from its seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from . import physics
from .layout import Room
from .physics import SCALAR, VECTOR

F = npt.NDArray[np.float64]
Ints = npt.NDArray[np.int64]


@dataclass
class Sense:
    """Sensor readings of every robot: lights 0..100, touches 0/1."""

    left: Ints
    right: Ints
    front: Ints
    rear: Ints


class World:
    def __init__(self, room: Room, n: int = 1, seed: int = 1) -> None:
        self.room, self.n = room, n
        self.rng = self._make_rng(seed)
        self.x = np.zeros(n)
        self.y = np.zeros(n)
        self.th = np.zeros(n)
        self.t = 0.0
        self.front = np.zeros(n, dtype=np.int64)
        self.rear = np.zeros(n, dtype=np.int64)
        self._light_list = [(lt.x, lt.y, lt.intensity) for lt in room.lights]
        self._lights = np.array(self._light_list)
        self.reset(np.ones(n, dtype=bool))

    def _make_rng(self, seed: int):  # type: ignore[no-untyped-def]
        return np.random.default_rng(seed)

    # -- placement ---------------------------------------------------------
    def _free(self, x: F, y: F) -> npt.NDArray[np.bool_]:
        r = self.room.robot.radius
        ok = (x > r) & (x < self.room.width - r) & (y > r) & (y < self.room.height - r)
        for b in self.room.boxes:
            ok &= ~((x > b.x0 - r) & (x < b.x1 + r) & (y > b.y0 - r) & (y < b.y1 + r))
        far = np.min(
            np.hypot(x[:, None] - self._lights[None, :, 0], y[:, None] - self._lights[None, :, 1]), axis=1
        )
        return ok & (far >= self.room.start_min_distance)

    def reset(self, which: npt.NDArray[np.bool_]) -> None:
        """New random starts (position and heading) for the robots chosen."""
        idx = np.flatnonzero(which)
        for _ in range(1000):
            if idx.size == 0:
                break
            x = self.rng.uniform(0, self.room.width, idx.size)
            y = self.rng.uniform(0, self.room.height, idx.size)
            th = self.rng.uniform(-np.pi, np.pi, idx.size)
            ok = self._free(x, y)
            chosen = idx[ok]
            self.x[chosen], self.y[chosen], self.th[chosen] = x[ok], y[ok], th[ok]
            idx = idx[~ok]
        if idx.size:
            raise ValueError(
                f"room {self.room.name}: no free start {self.room.start_min_distance} m from the lights"
            )
        self.front[which] = 0
        self.rear[which] = 0

    # -- physics (physics.py: the one model, on arrays or, for one robot, floats) --
    def _pose1(self) -> tuple[float, float, float]:
        return float(self.x[0]), float(self.y[0]), float(self.th[0])

    def step(self, mode_a: npt.ArrayLike, mode_c: npt.ArrayLike) -> None:
        """One control period with the given motor modes."""
        rb = self.room.robot
        z = self.rng.standard_normal((2, self.n))
        if self.n == 1:
            a = int(np.asarray(mode_a).reshape(-1)[0])
            c = int(np.asarray(mode_c).reshape(-1)[0])
            vl, vr = physics.wheel_speeds(SCALAR, rb, a, c, float(z[0, 0]), float(z[1, 0]))
            x, y, th, front, rear = physics.drive(SCALAR, self.room, *self._pose1(), vl, vr)
            self.x[0], self.y[0], self.th[0] = x, y, th
            self.front[0], self.rear[0] = int(front), int(rear)
        else:
            a = np.asarray(mode_a, dtype=np.int64)
            c = np.asarray(mode_c, dtype=np.int64)
            vl, vr = physics.wheel_speeds(VECTOR, rb, a, c, z[0], z[1])
            self.x, self.y, self.th, front, rear = physics.drive(
                VECTOR, self.room, self.x, self.y, self.th, vl, vr
            )
            self.front = np.broadcast_to(front, (self.n,)).astype(np.int64)
            self.rear = np.broadcast_to(rear, (self.n,)).astype(np.int64)
        self.t += rb.period

    # -- sensors -------------------------------------------------------------
    def sense(self) -> Sense:
        rb = self.room.robot
        ang = math.radians(rb.sensor_angle)
        noise = rb.sensor_noise * self.rng.standard_normal((2, self.n))
        if self.n == 1:
            pose = self._pose1()
            lr = [
                min(
                    max(round(physics.light(SCALAR, self.room, self._light_list, *pose, off) + float(e)), 0),
                    100,
                )
                for off, e in ((ang, noise[0, 0]), (-ang, noise[1, 0]))
            ]
            return Sense(np.array(lr[:1]), np.array(lr[1:]), self.front.copy(), self.rear.copy())
        left, right = (
            np.clip(
                np.rint(physics.light(VECTOR, self.room, self._light_list, self.x, self.y, self.th, off) + e),
                0,
                100,
            ).astype(np.int64)
            for off, e in ((ang, noise[0]), (-ang, noise[1]))
        )
        return Sense(left, right, self.front.copy(), self.rear.copy())

    def found(self) -> npt.NDArray[np.bool_]:
        """Robots within the goal radius of a light."""
        if self.n == 1:
            x, y, _ = self._pose1()
            return np.array([physics.nearest_light(SCALAR, self._light_list, x, y) < self.room.goal_radius])
        return physics.nearest_light(VECTOR, self._light_list, self.x, self.y) < self.room.goal_radius

    def nearest_lamp(self) -> Ints:
        """Each robot's nearest lamp (its index in room.lights): for a robot
        that found the light, the lamp it found."""
        d = np.hypot(self.x[:, None] - self._lights[None, :, 0], self.y[:, None] - self._lights[None, :, 1])
        return np.argmin(d, axis=1).astype(np.int64)
