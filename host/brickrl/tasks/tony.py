"""The Tony Tank task (firmware/core/tony.c) in Python, bit for bit."""

from __future__ import annotations

from dataclasses import dataclass

STATES = 24
ACTIONS = 9
LIGHT_LEFT, LIGHT_RIGHT, LIGHT_EQUAL = 0, 1, 2
FWD, BWD, STOP = 0, 1, 2
REPEAT_LIMIT = 5
R_COLLISION = -2
R_REPEAT = -3
REWARD_SCALE = 4  # rewards reach the core in quarter units (tony.h)
MODE_NAMES = {FWD: "fwd", BWD: "bwd", STOP: "stop"}
LIGHT_NAMES = {LIGHT_LEFT: "L>R", LIGHT_RIGHT: "L<R", LIGHT_EQUAL: "L=R"}


@dataclass
class Sense:
    light_left: int
    light_right: int
    front: bool = False
    rear: bool = False


class TonyTask:
    def __init__(self, tolerance: int = 3) -> None:
        self.tolerance = tolerance
        self.last_light = 0
        self.have_last = False
        self.last_action = 0
        self.run = 0

    def relation(self, s: Sense) -> int:
        d = s.light_left - s.light_right
        if d > self.tolerance:
            return LIGHT_LEFT
        if -d > self.tolerance:
            return LIGHT_RIGHT
        return LIGHT_EQUAL

    def observe(self, s: Sense) -> tuple[int, int]:
        """(state, reward for the previous action)."""
        light = (s.light_left + s.light_right) >> 1
        r = light - self.last_light if self.have_last else 0
        if s.front or s.rear:
            r += R_COLLISION
        if self.run > REPEAT_LIMIT:
            r += R_REPEAT
        self.last_light, self.have_last = light, True
        r *= REWARD_SCALE
        state = self.relation(s) * 8 + (4 if s.front else 0) + (2 if s.rear else 0)
        state += 1 if self.run >= REPEAT_LIMIT else 0
        return state, max(-128, min(127, r))

    def act(self, action: int) -> None:
        if self.run and action == self.last_action:
            self.run = min(255, self.run + 1)
        else:
            self.run = 1
        self.last_action = action


def motors(action: int) -> tuple[int, int]:
    if not 0 <= action < ACTIONS:
        return STOP, STOP
    return divmod(action, 3)


def state_name(state: int) -> str:
    rel, rest = divmod(state, 8)
    return " ".join(
        (
            LIGHT_NAMES[rel],
            "front-hit" if rest & 4 else "front-free",
            "rear-hit" if rest & 2 else "rear-free",
            "repeat" if rest & 1 else "no-repeat",
        )
    )


def action_name(action: int) -> str:
    a, c = motors(action)
    return f"A:{MODE_NAMES[a]} C:{MODE_NAMES[c]}"
