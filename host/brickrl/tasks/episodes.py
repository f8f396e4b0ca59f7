"""Training and evaluation runs in the light room: a brain drives N robots
on simulated time; a robot that finds a light, or runs out of time, is
carried to a new random start (a new episode)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import numpy.typing as npt

from brickrl_sim.lightroom import Room, World
from brickrl_sim.lightroom.world import Sense

B = npt.NDArray[np.bool_]
Ints = npt.NDArray[np.int64]


class Brain(Protocol):
    def decide(self, s: Sense, new_episode: B) -> tuple[Ints, Ints]: ...


@dataclass
class Tracker:
    """Episode bookkeeping shared by every way of running the robots."""

    n: int
    limit: int  # control steps per episode
    steps: int = 0
    ep_steps: Ints = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    episodes: int = 0
    successes: int = 0
    window: list[tuple[int, bool]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.ep_steps = np.zeros(self.n, dtype=np.int64)

    def after_step(self, world: World) -> B:
        if self.n == 1:  # the emulator's robot: plain ints, numpy costs more than the step
            return self._after_step1(world)
        self.steps += self.n
        self.ep_steps += 1
        found = world.found()
        done = found | (self.ep_steps >= self.limit)
        for i in np.flatnonzero(done):
            ok = bool(found[i])
            self.episodes += 1
            self.successes += ok
            self.window.append((int(self.ep_steps[i]), ok))
        self.window = self.window[-200:]
        self.ep_steps[done] = 0
        world.reset(done)
        return done

    def _after_step1(self, world: World) -> B:
        self.steps += 1
        self.ep_steps[0] += 1
        ok = bool(world.found()[0])
        done = ok or int(self.ep_steps[0]) >= self.limit
        mask = np.array([done])
        if done:
            self.episodes += 1
            self.successes += ok
            self.window.append((int(self.ep_steps[0]), ok))
            self.window = self.window[-200:]
            self.ep_steps[0] = 0
            world.reset(mask)
        return mask

    def recent_success(self) -> float | None:
        return None if not self.window else float(np.mean([ok for _, ok in self.window]))


def episode_limit(room: Room) -> int:
    return max(1, round(room.time_limit / room.robot.period))


def train(
    brain: Brain,
    room: Room,
    n: int,
    steps: int,
    seed: int,
    every: int = 0,
    on_every: Callable[[Tracker, float], None] | None = None,
) -> Tracker:
    """steps: control steps per robot. on_every(tracker, mean reward proxy)
    is called every `every` steps (for progress and snapshots)."""
    world = World(room, n, seed)
    tr = Tracker(n, episode_limit(room))
    new = np.zeros(n, dtype=bool)
    light_sum = 0.0
    for t in range(steps):
        s = world.sense()
        light_sum += float(np.mean(s.left + s.right)) / 2
        a, c = brain.decide(s, new)
        world.step(a, c)
        new = tr.after_step(world)
        if every and on_every and (t + 1) % every == 0:
            on_every(tr, light_sum / every)
            light_sum = 0.0
    return tr
