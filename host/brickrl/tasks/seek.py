"""The improved light seeker (firmware/core/seek.h, tony.c) in Python, bit for bit:
one robot (SeekTask) and many at once (VecSeekTask).

Why it differs from the seed's task (measured, bench/results/lightroom.md):
- a brightness level in the state (mean light under 25, under 40, or more):
  with the lamp behind it both sensors see only diffuse light, so "equal"
  with a dim level means turn round and "equal" with a bright one means go;
- a time cost of -2 every step on top of the light change: turning toward
  the lamp and back again (which the light change alone pays for, since a
  sensor facing the lamp reads more) now loses, and only approaching wins;
- no penalty for repeating an action: driving straight at the lamp for a
  long time is what it should do.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from brickrl.tasks.tony import REPEAT_LIMIT, Sense, TonyTask
from brickrl.tasks.tony_vec import VecTonyTask

STATES = 72
ACTIONS = 9
LEVELS = (25, 40)  # mean light thresholds: dim / middle / bright
LEVEL_NAMES = ("dim", "mid", "bright")
R_STEP = -2
R_COLLISION = -2
REWARD_SCALE = 4  # the light change, as in the seed's task

Ints = npt.NDArray[np.int64]


def level(light: int) -> int:
    return (light >= LEVELS[0]) + (light >= LEVELS[1])


class SeekTask(TonyTask):
    """The Tony Tank task's memory and repeat counter, another observe."""

    def observe(self, s: Sense) -> tuple[int, int]:
        """(state, reward for the previous action)."""
        light = (s.light_left + s.light_right) >> 1
        r = (light - self.last_light) * REWARD_SCALE if self.have_last else 0
        r += R_STEP + (R_COLLISION if s.front or s.rear else 0)
        self.last_light, self.have_last = light, True
        state = (self.relation(s) * 3 + level(light)) * 8 + (4 if s.front else 0) + (2 if s.rear else 0)
        state += 1 if self.run >= REPEAT_LIMIT else 0
        return state, max(-128, min(127, r))


class VecSeekTask(VecTonyTask):
    def observe(self, left: Ints, right: Ints, front: Ints, rear: Ints) -> tuple[Ints, Ints]:
        light = (left + right) >> 1
        touch = (front != 0) | (rear != 0)
        r = np.where(self.have_last, (light - self.last_light) * REWARD_SCALE, 0)
        r = r + R_STEP + np.where(touch, R_COLLISION, 0)
        self.last_light, self.have_last = light, np.ones_like(self.have_last)
        rel = self.relation(left, right)
        lvl = (light >= LEVELS[0]).astype(np.int64) + (light >= LEVELS[1])
        state = (rel * 3 + lvl) * 8 + (front != 0) * 4 + (rear != 0) * 2 + (self.run >= REPEAT_LIMIT)
        return state.astype(np.int64), np.clip(r, -128, 127)
