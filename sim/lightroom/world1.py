"""The same world for one robot, in plain floats: numpy's per-call cost
dominates a 1-element array, and the emulator's link steps one robot at a
time. Same model, same random draws in the same order as World;
tests/test_lightroom_sim.py keeps the two within rounding of each other."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from .world import WHEEL, Sense, World

TWO_PI = 2 * math.pi


class OneRobotWorld(World):
    def __init__(self, room, seed: int = 1) -> None:  # type: ignore[no-untyped-def]
        super().__init__(room, 1, seed)
        self._light_list = [(lt.x, lt.y, lt.intensity) for lt in room.lights]

    def _collide1(self, x: float, y: float, th: float) -> tuple[float, float, float, float, bool]:
        r, w, h = self.room.robot.radius, self.room.width, self.room.height
        cx = cy = 0.0
        hit = False
        if x < r:
            x, cx, hit = r, cx - 1.0, True
        elif x > w - r:
            x, cx, hit = w - r, cx + 1.0, True
        if y < r:
            y, cy, hit = r, cy - 1.0, True
        elif y > h - r:
            y, cy, hit = h - r, cy + 1.0, True
        for b in self.room.boxes:
            nx = min(max(x, b.x0), b.x1)
            ny = min(max(y, b.y0), b.y1)
            dx, dy = x - nx, y - ny
            d = math.hypot(dx, dy)
            if d >= r:
                continue
            ux, uy = (dx / d, dy / d) if d > 1e-9 else (-math.cos(th), -math.sin(th))
            x, y = nx + ux * r, ny + uy * r
            cx, cy, hit = cx - ux, cy - uy, True
        return x, y, cx, cy, hit

    def step(self, mode_a: npt.ArrayLike, mode_c: npt.ArrayLike) -> None:
        rb = self.room.robot
        a = int(np.asarray(mode_a).reshape(-1)[0])
        c = int(np.asarray(mode_c).reshape(-1)[0])
        slip = self.rng.standard_normal((2, 1))
        vl = WHEEL[a] * rb.speed * (1.0 + rb.slip * slip[0, 0])
        vr = WHEEL[c] * rb.speed * (1.0 + rb.slip * slip[1, 0])
        v, w = (vl + vr) / 2, (vr - vl) / rb.wheel_base
        dt = rb.period / rb.substeps
        x, y, th = float(self.x[0]), float(self.y[0]), float(self.th[0])
        front = rear = False
        for _ in range(rb.substeps):
            th = (th + w * dt + math.pi) % TWO_PI - math.pi
            cos, sin = math.cos(th), math.sin(th)
            x, y = x + v * cos * dt, y + v * sin * dt
            x, y, cx, cy, hit = self._collide1(x, y, th)
            ahead = cx * cos + cy * sin
            front |= hit and ahead > 0.2
            rear |= hit and ahead < -0.2
        self.x[0], self.y[0], self.th[0] = x, y, th
        self.front[0], self.rear[0] = int(front), int(rear)
        self.t += rb.period

    def _light1(self, offset: float) -> float:
        rb, room = self.room.robot, self.room
        th = float(self.th[0])
        face = th + offset
        fc, fs = math.cos(face), math.sin(face)
        sx = float(self.x[0]) + rb.radius * math.cos(th)
        sy = float(self.y[0]) + rb.radius * math.sin(th)
        total = room.ambient
        for lx, ly, inten in self._light_list:
            dx, dy = lx - sx, ly - sy
            d = math.hypot(dx, dy) + 1e-9
            cosang = (dx * fc + dy * fs) / d
            gain = min(max(cosang, 0.0), 1.0) ** 2 * 0.8 + 0.2
            total += inten * gain / (1.0 + (d / room.falloff) ** 2)
        return total

    def sense(self) -> Sense:
        rb = self.room.robot
        ang = math.radians(rb.sensor_angle)
        noise = rb.sensor_noise * self.rng.standard_normal((2, 1))
        left = min(max(round(self._light1(ang) + noise[0, 0]), 0), 100)
        right = min(max(round(self._light1(-ang) + noise[1, 0]), 0), 100)
        return Sense(np.array([left]), np.array([right]), self.front.copy(), self.rear.copy())

    def found(self) -> npt.NDArray[np.bool_]:
        x, y = float(self.x[0]), float(self.y[0])
        near = min(math.hypot(x - lx, y - ly) for lx, ly, _ in self._light_list)
        return np.array([near < self.room.goal_radius])


def make_world(room, n: int, seed: int) -> World:  # type: ignore[no-untyped-def]
    """One robot: the plain-float world; more: the vectorised one."""
    return OneRobotWorld(room, seed) if n == 1 else World(room, n, seed)
