"""The reflex task (firmware/core/tony.c with TONY_TASK_REFLEX, and its
part of firmware/app/tony_app.c) in Python, bit for bit: learned light
seeking over a scripted bump reflex, and the brick's own schedule.

Why (experiments/light_reflex.py measures it): with every row learned,
one-step updates cannot tell the actions of an escape apart (each moves the
robot 100 ms; the table's values sit within a unit or two of each other),
and far from the lamp nothing pays for driving on. Here
- a front touch starts an escape the app drives itself: back off while
  touching and for REFLEX_ESCAPE - REFLEX_TURN steps more, then turn on the
  spot; a rear touch drives on. The core is not stepped in those steps;
- the state is the seed's (light relation x 8 + front 4 + rear 2 + a bit),
  the bit meaning "escaping": only the rows with none of the three
  (0, 8, 16) are learned;
- reward: the seeker's (light change x 4, -2 a step, -2 on a touch) and +3
  when the robot drove straight on and both sensors read alike (far from
  the lamp the light barely changes and only driving on finds it; where one
  side is brighter, turning toward it must win on its own);
- every 64 steps that learn, epsilon falls by one 256th to 0 and alpha to
  20/256, from the SetParams rates: the table settles.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import numpy.typing as npt

from brickrl.core import fixedpoint as fp
from brickrl.tasks import seek, tony
from brickrl.tasks.tony import BWD, FWD, LIGHT_EQUAL, LIGHT_NAMES, Sense, TonyTask
from brickrl.tasks.tony_vec import VecTonyTask

STATES, ACTIONS = tony.STATES, tony.ACTIONS  # the seed's layout
ESCAPE = 9  # steps of escape a front touch starts
TURN = 6  # ... the last of them turning on the spot
# the C task takes these terms from the seeker's (tony.c): one definition
LIGHT_SCALE = seek.REWARD_SCALE
R_STEP = seek.R_STEP
R_TOUCH = seek.R_COLLISION
R_FORWARD = 3
FORWARD = FWD * 3 + FWD  # both motors forward
BACK_OFF = BWD * 3 + BWD  # both backward
SPIN = BWD * 3 + FWD  # A backward, C forward: on the spot
SCRIPTED = 7  # a state with any of these bits (front, rear, escaping) is the script's
EVERY_MASK = 63  # tony_app.h REFLEX_EVERY_MASK
ALPHA_END = 20
LEARNED = tuple(s for s in range(STATES) if not s & SCRIPTED)  # 0, 8, 16: the rows the core learns

Ints = npt.NDArray[np.int64]
B = npt.NDArray[np.bool_]


def scripted(front: bool, rear: bool, escape: int) -> int:
    """The escape script's action (tony_app_decide)."""
    if front:
        return BACK_OFF
    if rear:
        return FORWARD
    return BACK_OFF if escape > TURN else SPIN


def scripted_vec(front: Ints, rear: Ints, escape: Ints) -> Ints:
    return np.where(
        front != 0, BACK_OFF, np.where(rear != 0, FORWARD, np.where(escape > TURN, BACK_OFF, SPIN))
    ).astype(np.int64)


def drive(state: Ints, chosen: Ints, front: Ints, rear: Ints, escape: Ints) -> Ints:
    """The action taken: the core's choice in a learned state, the script's
    in the others (tony_app_decide)."""
    return np.where(state & SCRIPTED, scripted_vec(front, rear, escape), chosen)


class ReflexTask(TonyTask):
    def __init__(self, tolerance: int = 3) -> None:
        super().__init__(tolerance)
        self.escape = 0

    def observe(self, s: Sense) -> tuple[int, int]:
        """(state, reward for the previous action)."""
        light = (s.light_left + s.light_right) >> 1
        r = (light - self.last_light) * LIGHT_SCALE if self.have_last else 0
        r += R_TOUCH if s.front or s.rear else 0
        r += R_STEP
        rel = self.relation(s)
        if self.have_last and self.last_action == FORWARD and rel == LIGHT_EQUAL:
            r += R_FORWARD
        if s.front:
            self.escape = ESCAPE
        elif self.escape:
            self.escape -= 1
        self.last_light, self.have_last = light, True
        state = rel * 8 + (4 if s.front else 0) + (2 if s.rear else 0) + (self.escape != 0)
        return state, max(-128, min(127, r))


class VecReflexTask(VecTonyTask):
    def __init__(self, n: int, tolerance: int = 3) -> None:
        super().__init__(n, tolerance)
        self.escape = np.zeros(n, dtype=np.int64)

    def new_episode(self, which: B) -> None:
        super().new_episode(which)
        self.escape[which] = 0

    def observe(self, left: Ints, right: Ints, front: Ints, rear: Ints) -> tuple[Ints, Ints]:
        light = (left + right) >> 1
        touch = (front != 0) | (rear != 0)
        r = np.where(self.have_last, (light - self.last_light) * LIGHT_SCALE, 0)
        r = r + R_STEP + np.where(touch, R_TOUCH, 0)
        rel = self.relation(left, right)
        r = r + np.where(self.have_last & (self.last_action == FORWARD) & (rel == LIGHT_EQUAL), R_FORWARD, 0)
        self.escape = np.where(front != 0, ESCAPE, np.maximum(self.escape - 1, 0))
        self.last_light, self.have_last = light, np.ones_like(self.have_last)
        state = rel * 8 + (front != 0) * 4 + (rear != 0) * 2 + (self.escape != 0)
        return state.astype(np.int64), np.clip(r, -128, 127)


def schedule_step(steps: int, epsilon: Ints, alpha: Ints) -> None:
    """tony_app_decide's schedule for learners that learn this step, in
    place on their rates: at a step whose count so far (tony_app.steps,
    greedy steps too) is a multiple of 64, epsilon loses one 256th (to 0)
    and alpha one (to ALPHA_END)."""
    if steps & EVERY_MASK:
        return
    epsilon[:] = np.where(epsilon > 0, epsilon - 1, epsilon)
    alpha[:] = np.where(alpha > ALPHA_END, alpha - 1, alpha)


def rates_after(params: fp.Params, steps: int) -> fp.Params:
    """The rates a brick has after `steps` learning steps of this task from
    SetParams (a fresh tony_app: its step count starts at 0): what a table
    still learning at the schedule's end learns with."""
    k = (steps - 1) // (EVERY_MASK + 1) + 1 if steps > 0 else 0
    alpha = params.alpha if params.alpha <= ALPHA_END else max(ALPHA_END, params.alpha - k)
    return replace(params, epsilon=max(0, params.epsilon - k), alpha=alpha)


def state_name(state: int) -> str:
    rel, rest = divmod(state, 8)
    if not rest & SCRIPTED:
        return f"{LIGHT_NAMES[rel]} free (learned)"
    parts = ["front-hit" if rest & 4 else "", "rear-hit" if rest & 2 else "", "escaping" if rest & 1 else ""]
    return f"{LIGHT_NAMES[rel]} " + " ".join(p for p in parts if p) + " (scripted)"
