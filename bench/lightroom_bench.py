"""`make bench` (light-room part): training throughput on each path and
what the learned policies achieve beside the baselines."""

from __future__ import annotations

import time

import can
import numpy as np

from brickrl import fixedpoint as fp
from brickrl.emulator import Emulator, start_learning
from brickrl.episodes import evaluate, train
from brickrl.protocol.client import BrickClient
from brickrl.seeker import BraitenbergBrain, CBrain, GreedyBrain, MirrorBrain, RandomBrain
from lightroom import load_room
from lightroom.gym import LightRoomEnv

ROOM = "default"
TRAIN_STEPS = 30_000
SEEDS = 8
EVAL_STARTS = 200


def params(algo: int, seed: int = 1) -> fp.Params:
    gamma = fp.GAMMA_ONE if algo == fp.SEED else 115
    return fp.Params(algo, fp.ROUND_STOCHASTIC, 115, gamma, 38, seed)


def _rate(fn, steps: int) -> float:  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    fn()
    return steps / (time.perf_counter() - t0)


def gym_loop(steps: int) -> None:
    """A plain Python learner on the Gymnasium env: dict Q-table, epsilon-greedy."""
    env = LightRoomEnv(ROOM)
    rng = np.random.default_rng(1)
    q: dict[tuple, np.ndarray] = {}
    obs, _ = env.reset(seed=1)
    key = (int(obs[0] > obs[1]), int(obs[2]), int(obs[3]))
    for _ in range(steps):
        row = q.setdefault(key, np.zeros(9))
        a = int(rng.integers(9)) if rng.random() < 0.15 else int(np.argmax(row))
        obs, r, term, trunc, _ = env.step(a)
        nkey = (int(obs[0] > obs[1]), int(obs[2]), int(obs[3]))
        nrow = q.setdefault(nkey, np.zeros(9))
        row[a] += 0.45 * (r + 0.9 * nrow.max() - row[a])
        key = nkey
        if term or trunc:
            obs, _ = env.reset()


def emulator_run(steps: int, p: fp.Params) -> tuple[float, bytes]:
    room = load_room(ROOM)
    with Emulator(room, steps, seed=p.seed) as emu:
        bus = can.Bus(interface="brickrl-stream", channel=emu.link)
        try:
            with BrickClient(bus, node=1, fd=True, timeout=2.0) as brick:
                t0 = time.perf_counter()
                start_learning(brick, p)
                emu.finished.wait(600)
                rate = steps / (time.perf_counter() - t0)
                return rate, brick.dump_table().table
        finally:
            bus.shutdown()


def throughput() -> list[list[str]]:
    room = load_room(ROOM)
    rows = []
    paths = [
        ("vectorised mirror + simulator", MirrorBrain, [(10_000, 60), (1_000, 200)], ">= 1,000,000"),
        ("C firmware in-process (tony_batch) + simulator", CBrain, [(1_000, 200), (1, 3000)], ">= 50,000"),
    ]
    for label, kind, sizes, target in paths:
        for n, steps in sizes:
            b = kind(n, params(fp.QLEARN), np.arange(n) + 1)
            rate = _rate(lambda b=b, n=n, s=steps: train(b, room, n, s, 1), n * steps)
            rows.append([label, f"{n:,} rooms", f"{rate:,.0f}", target])
    rate, _ = emulator_run(10_000, params(fp.QLEARN))
    rows.append(["emulator process over its pty link", "1 room", f"{rate:,.0f}", ">= 5,000"])
    rows.append(
        [
            "plain Python Gymnasium loop (dict Q-table)",
            "1 room",
            f"{_rate(lambda: gym_loop(5000), 5000):,.0f}",
            "(reference)",
        ]
    )
    return rows


def learning() -> tuple[list[list[str]], list[str]]:
    room = load_room(ROOM)
    brait = evaluate(BraitenbergBrain(EVAL_STARTS), room, EVAL_STARTS, seed=1000)
    rand = evaluate(RandomBrain(EVAL_STARTS, 1), room, EVAL_STARTS, seed=1000)
    rows = [
        ["Braitenberg (hand-coded)", "-", "-", f"{brait.success_rate:.0%}", "-", "-"],
        ["random", "-", "-", f"{rand.success_rate:.0%}", "-", "-"],
    ]
    goal = 0.9 * brait.success_rate
    for name, algo in [("Q-learning", fp.QLEARN), ("SARSA", fp.SARSA), ("seed rule (gamma 1)", fp.SEED)]:
        brain = MirrorBrain(SEEDS, params(algo), np.arange(SEEDS) + 1)
        train(brain, room, SEEDS, TRAIN_STEPS, 1)
        ev = np.array(
            [
                evaluate(
                    GreedyBrain(EVAL_STARTS, brain.table(i), 1), room, EVAL_STARTS, seed=1000
                ).success_rate
                for i in range(SEEDS)
            ]
        )
        rows.append(
            [
                f"{name}, mirror",
                f"{TRAIN_STEPS:,}",
                f"{TRAIN_STEPS / 600:.0f} min",
                f"{ev.mean():.0%} (median {np.median(ev):.0%})",
                f"{ev.max():.0%}",
                f"{(ev >= goal).sum()} of {SEEDS}",
            ]
        )
    _, table = emulator_run(TRAIN_STEPS, params(fp.QLEARN, 1))
    mirror1 = MirrorBrain(1, params(fp.QLEARN, 1), [1])
    train(mirror1, room, 1, TRAIN_STEPS, 1)
    same = table == mirror1.table(0)
    ev = evaluate(GreedyBrain(EVAL_STARTS, table, 1), room, EVAL_STARTS, seed=1000).success_rate
    rows.append(
        [
            "Q-learning, C firmware in the emulator (seed 1)",
            f"{TRAIN_STEPS:,}",
            f"{TRAIN_STEPS / 600:.0f} min",
            f"{ev:.0%}",
            "-",
            "yes" if ev >= goal else "no",
        ]
    )
    notes = [
        f"Goal: a learned policy at least 90% of Braitenberg's success rate ({goal:.0%}).",
        f"The emulator's table after {TRAIN_STEPS} steps is "
        f"{'byte-identical to' if same else 'DIFFERENT from'} the mirror's with the same seed.",
        f"Learners: {SEEDS} seeds, {TRAIN_STEPS} steps each (10 steps per second of robot time); greedy "
        f"evaluation from {EVAL_STARTS} seeded random starts, {room.time_limit:.0f} s limit.",
    ]
    return rows, notes


THROUGHPUT_HEAD = ["path", "robots", "steps/s", "target"]
LEARN_HEAD = [
    "learner",
    "training steps",
    "robot time",
    "greedy success",
    "best seed",
    "reaches 90% of Braitenberg",
]
