"""The Tony Tank task for many robots at once, bit-exact with tony.c."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from brickrl.tasks.tony import (
    LIGHT_EQUAL,
    LIGHT_LEFT,
    LIGHT_RIGHT,
    R_COLLISION,
    R_REPEAT,
    REPEAT_LIMIT,
    REWARD_SCALE,
)

Ints = npt.NDArray[np.int64]


class VecTonyTask:
    def __init__(self, n: int, tolerance: int = 3) -> None:
        self.tolerance = tolerance
        self.last_light = np.zeros(n, dtype=np.int64)
        self.have_last = np.zeros(n, dtype=bool)
        self.last_action = np.zeros(n, dtype=np.int64)
        self.run = np.zeros(n, dtype=np.int64)

    def new_episode(self, which: npt.NDArray[np.bool_]) -> None:
        self.last_light[which] = 0
        self.have_last[which] = False
        self.last_action[which] = 0
        self.run[which] = 0

    def observe(self, left: Ints, right: Ints, front: Ints, rear: Ints) -> tuple[Ints, Ints]:
        light = (left + right) >> 1
        r = np.where(self.have_last, light - self.last_light, 0)
        r = r + np.where((front != 0) | (rear != 0), R_COLLISION, 0)
        r = r + np.where(self.run > REPEAT_LIMIT, R_REPEAT, 0)
        self.last_light, self.have_last = light, np.ones_like(self.have_last)
        rel = self.relation(left, right)
        state = rel * 8 + (front != 0) * 4 + (rear != 0) * 2 + (self.run >= REPEAT_LIMIT)
        return state.astype(np.int64), np.clip(r * REWARD_SCALE, -128, 127)

    def relation(self, left: Ints, right: Ints) -> Ints:
        """tony.c's light_relation for every robot."""
        d = left - right
        return np.where(
            d > self.tolerance, LIGHT_LEFT, np.where(-d > self.tolerance, LIGHT_RIGHT, LIGHT_EQUAL)
        )

    def act(self, action: Ints) -> None:
        same = (self.run > 0) & (action == self.last_action)
        self.run = np.where(same, np.minimum(self.run + 1, 255), 1)
        self.last_action = action.copy()
