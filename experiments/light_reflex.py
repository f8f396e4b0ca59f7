"""Experiment: what makes the reflex task's table settle (issue 26, point 1),
and what each part of it is worth.

light_settle.py found a 24-state space whose best learner ends at a median
84% (6 of 16 seeds at 95%); its tables' values sat within a unit or two of
each other in most rows, escapes included. The reflex task
(host/brickrl/tasks/reflex.py, firmware/core/tony.c task 2) changes three
things; this takes each away in turn, on the product's own mirror
(MirrorBrain, bit-exact with the C app), 16 seeds, 12,000 steps (20
robot-minutes), `brickrl train`'s rates (SARSA, alpha 0.45, gamma 0.9,
epsilon 0.15), the final table frozen on the 200 test starts:

1. the escape scripted (the core is not stepped while touched or escaping);
2. +3 for driving straight on when the lights read alike;
3. epsilon and alpha falling on the brick (every 64 steps, to 0 and 20/256);

and runs the whole task on two draws of seeds and rooms, in every shipped
room, and with Q-learning. The tuning was done on draws 1 and 2 (seeds 1-16
room seed 1, seeds 101-116 room seed 2); draws 3 and 4 (201-216 / 3,
301-316 / 4) were run after the choice.

Writes experiments/results/light_reflex.md:

    .venv/bin/python -m experiments.light_reflex      # about 6 minutes
"""

from __future__ import annotations

import platform
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import numpy.typing as npt

from brickrl.core import fixedpoint as fp
from brickrl.tasks import reflex
from brickrl.tasks.brains import MirrorBrain
from brickrl.tasks.episodes import train
from brickrl.tasks.registry import TASKS
from brickrl.training import evaluation as ev
from brickrl_sim.lightroom import load_room

STEPS = 12_000
DRAWS = ((1, 1), (101, 2), (201, 3), (301, 4))  # (first learner seed, room seed)
RATES = fp.Params.from_rates("sarsa", "stochastic", 0.45, 0.9, 0.15, 1)
SPEC = TASKS["reflex"]
BRAIN: type = MirrorBrain
Ints = npt.NDArray[np.int64]


def finals(room_name: str, seed0: int, room_seed: int, params: fp.Params = RATES) -> npt.NDArray[np.float64]:
    room = load_room(room_name)
    brain = BRAIN(16, params, np.arange(seed0, seed0 + 16), SPEC)
    train(brain, room, 16, STEPS, room_seed)
    scores = ev.greedy_scores(brain.core.q.copy(), SPEC, room, 200, ev.TEST_SEED)
    return np.array([s.success_rate for s in scores])


def cells(v: npt.NDArray[np.float64]) -> str:
    return f"{np.median(v):.0%} | {v.min():.0%} | {(v >= 0.95).sum()} of 16 | {(v >= 0.8).sum()}"


@contextmanager
def patched(**values: object) -> Iterator[None]:
    old = {k: getattr(reflex, k) for k in values}
    for k, v in values.items():
        setattr(reflex, k, v)
    try:
        yield
    finally:
        for k, v in old.items():
            setattr(reflex, k, v)


class _Unscripted(MirrorBrain):
    """Every row learned: the reflex task's states, rewards and schedule,
    the core stepped in touched and escaping states too (no script)."""

    def decide(self, s, new_episode):  # type: ignore[no-untyped-def]
        self.task.new_episode(new_episode)
        self.core.have_prev[new_episode] = False
        state, reward = self.task.observe(s.left, s.right, s.front, s.rear)
        reflex.schedule_step(self.steps, self.core.epsilon, self.core.alpha)
        a, _ = self.core.step(state, reward)
        self.task.act(a)
        self.steps += 1
        return a // 3, a % 3


class _AnyForward(reflex.VecReflexTask):
    """The forward bonus whatever the lights read."""

    def observe(self, left: Ints, right: Ints, front: Ints, rear: Ints) -> tuple[Ints, Ints]:
        fwd = self.have_last & (self.last_action == reflex.FORWARD)
        s, r = super().observe(left, right, front, rear)
        equal = (s >> 3) == 2
        return s, np.clip(r + np.where(fwd & ~equal, reflex.R_FORWARD, 0), -128, 127)


@contextmanager
def task_class(cls: type) -> Iterator[None]:
    """SPEC's vectorised task replaced for the block."""
    import dataclasses

    global SPEC
    old = SPEC
    SPEC = dataclasses.replace(SPEC, vec=cls)
    try:
        yield
    finally:
        SPEC = old


@contextmanager
def brain_class(cls: type) -> Iterator[None]:
    global BRAIN
    old, BRAIN = BRAIN, cls
    try:
        yield
    finally:
        BRAIN = old


def main() -> None:
    t0 = time.time()
    out = ["# What makes the reflex task's table settle (16 seeds, no selection)", ""]
    out += [
        f"Made by `python -m experiments.light_reflex` on {time.strftime('%Y-%m-%d')}, "
        f"{platform.machine()}, Python {platform.python_version()}. The final table after {STEPS:,} steps "
        f"(20 robot-minutes) from an empty one, frozen, on the 200 test starts; `brickrl train`'s rates "
        f"({RATES.describe()}). Draws 1-2 were tuned on, 3-4 run after the choice.",
        "",
    ]
    head = "| learner | room | draw | median | min | seeds at 95% | at 80% |"
    out += ["## 1. Each part taken away (default room)", "", head, "|---|---|---|---|---|---|---|"]
    variants: list[tuple[str, object]] = [
        ("the reflex task (all three parts)", lambda: patched()),
        ("no script: every row learned, the core stepped in escapes", lambda: brain_class(_Unscripted)),
        ("no forward bonus", lambda: patched(R_FORWARD=0)),
        ("the forward bonus whatever the lights read", lambda: task_class(_AnyForward)),
        (
            "no schedule (epsilon 37/256, alpha 114/256 throughout)",
            lambda: patched(EVERY_MASK=(1 << 62) - 1),
        ),
    ]
    for label, ctx in variants:
        for k, (s0, ws) in enumerate(DRAWS[:2]):
            with ctx():  # type: ignore[operator]
                v = finals("default", s0, ws)
            out.append(f"| {label} | default | {k + 1} | {cells(v)} |")
            print(out[-1], flush=True)
    out += ["", "## 2. The reflex task on every draw and room", "", head, "|---|---|---|---|---|---|---|"]
    for room in ("default", "wall", "dim", "large", "corner", "small", "two_lamps"):
        for k, (s0, ws) in enumerate(DRAWS if room == "default" else DRAWS[:2]):
            v = finals(room, s0, ws)
            out.append(f"| SARSA | {room} | {k + 1} | {cells(v)} |")
            print(out[-1], flush=True)
    ql = fp.Params.from_rates("qlearn", "stochastic", 0.45, 0.9, 0.15, 1)
    for k, (s0, ws) in enumerate(DRAWS):
        out.append(f"| Q-learning | default | {k + 1} | {cells(finals('default', s0, ws, ql))} |")
        print(out[-1], flush=True)
    out += [
        "",
        "## What it says",
        "",
        "- The script is what settles the escapes: without it (every row learned, the same rewards and",
        "  schedule) 14 and 12 of 16 seeds reach 95%, and the worst tables find the light on no start:",
        "  one-step updates cannot tell apart actions whose worth shows nine steps later. Scripted, the",
        "  core learns three rows (the light relation), each visited thousands of times.",
        "- Falling rates freeze what was learned: with epsilon and alpha held, 9 and 11 of 16.",
        "- The forward bonus is worth a seed or two (15 and 15 of 16 without it, the worst at 56-78%):",
        "  far from the lamp the light barely changes, and some tables spin in place there. Paid",
        "  whatever the lights read it does as well here (16 and 16); it is paid only when they read",
        "  alike because that did better with Q-learning in the trials that chose it.",
        "",
        f"{time.time() - t0:.0f} s.",
        "",
    ]
    path = Path(__file__).parent / "results" / "light_reflex.md"
    path.write_text("\n".join(out))
    print("\n".join(out))


if __name__ == "__main__":
    main()
