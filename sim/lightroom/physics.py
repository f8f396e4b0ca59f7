"""The robot's physics, written once: wheels, walls and boxes, light sensors.

Every formula is here, in terms of a handful of operations (`Ops`); World
evaluates it on numpy arrays for many robots (`VECTOR`) and on plain floats
for one (`SCALAR`), since numpy's per-call cost dominates a 1-element array
and the emulator and the Gymnasium environment step one robot at a time.
One model, two evaluations: the only differences are the last bits that
libm and numpy's loops may round differently."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .layout import Robot, Room

WHEEL = (1.0, -1.0, 0.0)  # forward, backward, stop: the firmware's TONY_FWD/BWD/STOP


@dataclass(frozen=True)
class Ops:
    cos: Callable[[Any], Any]
    sin: Callable[[Any], Any]
    hypot: Callable[[Any, Any], Any]
    minimum: Callable[[Any, Any], Any]
    maximum: Callable[[Any, Any], Any]
    where: Callable[[Any, Any, Any], Any]
    any: Callable[[Any], bool]
    wheel: Callable[[Any], Any]  # motor modes to wheel directions


_WHEELS = np.array(WHEEL)
VECTOR = Ops(np.cos, np.sin, np.hypot, np.minimum, np.maximum, np.where, np.any, lambda m: _WHEELS[m])
SCALAR = Ops(math.cos, math.sin, math.hypot, min, max, lambda c, a, b: a if c else b, bool, WHEEL.__getitem__)


def wheel_speeds(o: Ops, rb: Robot, a: Any, c: Any, slip_a: Any, slip_c: Any) -> tuple[Any, Any]:
    """Left and right wheel speeds (m/s) for motor modes a, c and the slip draws."""
    return (
        o.wheel(a) * rb.speed * (1.0 + rb.slip * slip_a),
        o.wheel(c) * rb.speed * (1.0 + rb.slip * slip_c),
    )


def collide(o: Ops, room: Room, x: Any, y: Any, th: Any) -> tuple[Any, Any, Any, Any, Any]:
    """Robots pushed out of walls and boxes; the contact's direction (cx, cy) and whether one was hit."""
    r, w, h = room.robot.radius, room.width, room.height
    out = []
    hit: Any = False
    for pos, lo, hi in ((x, r, w - r), (y, r, h - r)):
        under, over = pos < lo, pos > hi
        out.append((o.minimum(o.maximum(pos, lo), hi), over * 1.0 - under * 1.0))
        hit = hit | under | over
    (x, cx), (y, cy) = out
    for b in room.boxes:
        nx = o.minimum(o.maximum(x, b.x0), b.x1)
        ny = o.minimum(o.maximum(y, b.y0), b.y1)
        dx, dy = x - nx, y - ny
        d = o.hypot(dx, dy)
        inside = d < r
        if not o.any(inside):
            continue
        away = d > 1e-9  # at the box's very edge the robot backs out the way it came
        safe = o.where(away, d, 1.0)
        ux = o.where(away, dx / safe, -o.cos(th))
        uy = o.where(away, dy / safe, -o.sin(th))
        x = o.where(inside, nx + ux * r, x)
        y = o.where(inside, ny + uy * r, y)
        cx = o.where(inside, cx - ux, cx)
        cy = o.where(inside, cy - uy, cy)
        hit = hit | inside
    return x, y, cx, cy, hit


def drive(o: Ops, room: Room, x: Any, y: Any, th: Any, vl: Any, vr: Any) -> tuple[Any, Any, Any, Any, Any]:
    """One control period at wheel speeds vl, vr: the new pose and which bumpers closed."""
    rb = room.robot
    v, w = (vl + vr) / 2, (vr - vl) / rb.wheel_base
    dt = rb.period / rb.substeps
    front: Any = False
    rear: Any = False
    for _ in range(rb.substeps):
        th = (th + w * dt + math.pi) % (2 * math.pi) - math.pi
        cos, sin = o.cos(th), o.sin(th)
        x = x + v * cos * dt
        y = y + v * sin * dt
        x, y, cx, cy, hit = collide(o, room, x, y, th)
        ahead = cx * cos + cy * sin
        front = front | (hit & (ahead > 0.2))
        rear = rear | (hit & (ahead < -0.2))
    return x, y, th, front, rear


def light(
    o: Ops, room: Room, lights: Sequence[tuple[float, float, float]], x: Any, y: Any, th: Any, offset: float
) -> Any:
    """What a light sensor pointing `offset` radians off the heading reads, before noise."""
    rb = room.robot
    face = th + offset
    fc, fs = o.cos(face), o.sin(face)
    sx = x + rb.radius * o.cos(th)
    sy = y + rb.radius * o.sin(th)
    total: Any = None
    for lx, ly, intensity in lights:
        dx, dy = lx - sx, ly - sy
        d = o.hypot(dx, dy) + 1e-9
        cosang = (dx * fc + dy * fs) / d
        gain = o.minimum(o.maximum(cosang, 0.0), 1.0) ** 2 * 0.8 + 0.2  # mostly forward, a little diffuse
        term = intensity * gain * (1.0 / (1.0 + (d / room.falloff) ** 2))
        total = term if total is None else total + term  # as numpy sums a short axis: left to right
    return room.ambient + total


def nearest_light(o: Ops, lights: Sequence[tuple[float, float, float]], x: Any, y: Any) -> Any:
    """Distance to the nearest light."""
    near: Any = None
    for lx, ly, _ in lights:
        d = o.hypot(x - lx, y - ly)
        near = d if near is None else o.minimum(near, d)
    return near
