"""Many robots in one room, stepped together on simulated time.

Motor modes per wheel: 0 forward, 1 backward, 2 stop (the firmware's
TONY_FWD/BWD/STOP); motor A drives the left wheel, C the right. Every
random draw comes from the world's seeded generator, in a fixed order, so
a run is reproducible from its seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .room import Room

F = npt.NDArray[np.float64]
Ints = npt.NDArray[np.int64]
WHEEL = np.array([1.0, -1.0, 0.0])  # forward, backward, stop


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
        self._lights = np.array([[lt.x, lt.y, lt.intensity] for lt in room.lights])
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

    # -- physics -------------------------------------------------------------
    def _collide(self) -> tuple[F, F, npt.NDArray[np.bool_]]:
        """Push robots out of walls and boxes; the contact's direction."""
        r, w, h = self.room.robot.radius, self.room.width, self.room.height
        cx = np.zeros(self.n)
        cy = np.zeros(self.n)
        hit = np.zeros(self.n, dtype=bool)
        for lo, hi, pos, sign in ((r, w - r, self.x, cx), (r, h - r, self.y, cy)):
            under, over = pos < lo, pos > hi
            sign[under] -= 1.0
            sign[over] += 1.0
            hit |= under | over
            np.minimum(np.maximum(pos, lo, out=pos), hi, out=pos)  # np.clip's wrapper costs more
        for b in self.room.boxes:
            nx = np.minimum(np.maximum(self.x, b.x0), b.x1)
            ny = np.minimum(np.maximum(self.y, b.y0), b.y1)
            dx, dy = self.x - nx, self.y - ny
            d = np.hypot(dx, dy)
            inside = d < r
            if not inside.any():
                continue
            safe = np.where(d > 1e-9, d, 1.0)
            ux, uy = (
                np.where(d > 1e-9, dx / safe, -np.cos(self.th)),
                np.where(d > 1e-9, dy / safe, -np.sin(self.th)),
            )
            self.x = np.where(inside, nx + ux * r, self.x)
            self.y = np.where(inside, ny + uy * r, self.y)
            cx = np.where(inside, cx - ux, cx)
            cy = np.where(inside, cy - uy, cy)
            hit |= inside
        return cx, cy, hit

    def step(self, mode_a: npt.ArrayLike, mode_c: npt.ArrayLike) -> None:
        """One control period with the given motor modes."""
        rb = self.room.robot
        a = np.asarray(mode_a, dtype=np.int64)
        c = np.asarray(mode_c, dtype=np.int64)
        slip = 1.0 + rb.slip * self.rng.standard_normal((2, self.n))
        vl = WHEEL[a] * rb.speed * slip[0]
        vr = WHEEL[c] * rb.speed * slip[1]
        v, w = (vl + vr) / 2, (vr - vl) / rb.wheel_base
        dt = rb.period / rb.substeps
        front = np.zeros(self.n, dtype=bool)
        rear = np.zeros(self.n, dtype=bool)
        for _ in range(rb.substeps):
            self.th = (self.th + w * dt + np.pi) % (2 * np.pi) - np.pi
            cos, sin = np.cos(self.th), np.sin(self.th)
            self.x = self.x + v * cos * dt
            self.y = self.y + v * sin * dt
            cx, cy, hit = self._collide()
            ahead = cx * cos + cy * sin
            front |= hit & (ahead > 0.2)
            rear |= hit & (ahead < -0.2)
        self.front, self.rear = front.astype(np.int64), rear.astype(np.int64)
        self.t += rb.period

    # -- sensors -------------------------------------------------------------
    def _light(self, offset: float) -> F:
        rb, room = self.room.robot, self.room
        face = self.th + offset
        sx = self.x + rb.radius * np.cos(self.th)
        sy = self.y + rb.radius * np.sin(self.th)
        dx = self._lights[None, :, 0] - sx[:, None]
        dy = self._lights[None, :, 1] - sy[:, None]
        d = np.hypot(dx, dy) + 1e-9
        cosang = (dx * np.cos(face)[:, None] + dy * np.sin(face)[:, None]) / d
        gain = np.minimum(np.maximum(cosang, 0.0), 1.0) ** 2 * 0.8 + 0.2  # mostly forward, a little diffuse
        falloff = 1.0 / (1.0 + (d / room.falloff) ** 2)
        return room.ambient + np.sum(self._lights[None, :, 2] * gain * falloff, axis=1)

    def sense(self) -> Sense:
        rb = self.room.robot
        ang = np.radians(rb.sensor_angle)
        noise = rb.sensor_noise * self.rng.standard_normal((2, self.n))
        left = np.clip(np.rint(self._light(ang) + noise[0]), 0, 100).astype(np.int64)
        right = np.clip(np.rint(self._light(-ang) + noise[1]), 0, 100).astype(np.int64)
        return Sense(left, right, self.front.copy(), self.rear.copy())

    def found(self) -> npt.NDArray[np.bool_]:
        """Robots within the goal radius of a light."""
        d = np.hypot(self.x[:, None] - self._lights[None, :, 0], self.y[:, None] - self._lights[None, :, 1])
        return np.min(d, axis=1) < self.room.goal_radius
