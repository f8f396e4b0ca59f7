"""`make bench` (light-room part): training throughput on each path and
what the learned policies achieve beside the baselines."""

from __future__ import annotations

import time

import can
import numpy as np

from brickrl.brick.emulator import Emulator, start_learning
from brickrl.core import fixedpoint as fp
from brickrl.protocol.client import BrickClient
from brickrl.tables.tablefile import crc16
from brickrl.tasks.brains import CBrain, MirrorBrain
from brickrl.tasks.episodes import train
from brickrl.tasks.registry import TASKS
from brickrl.training import evaluation as ev
from brickrl.training.selection import VALIDATION_STARTS, choose
from brickrl.training.study import snapshots, study
from brickrl_sim.lightroom import load_room
from brickrl_sim.lightroom.gym import LightRoomEnv

ROOM = "default"
TRAIN_STEPS = 30_000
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
            with BrickClient(bus, node=1, fd=True, timeout=2.0, key=emu.key) as brick:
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


SETS = [(range(1, 17), 1), (range(101, 117), 2)]  # (learner seeds, room seed: training starts and noise)
EVERY = 500  # brickrl train's --dump-every: a candidate table every 50 s of robot time
BUDGETS = (3000, 6000, 12000, 20000, 30000)  # 12,000: 20 robot-minutes
# The reflex task (brickrl train's default) first, trained for what train
# runs by default: 20 robot-minutes.
RULES = {
    "reflex": [fp.SARSA, fp.QLEARN],
    "tony": [fp.QLEARN, fp.SARSA, fp.SEED],
    "seeker": [fp.QLEARN, fp.SARSA],
}
STEPS_OF = {"reflex": 12_000}  # else TRAIN_STEPS
HARD_ROOMS = ("wall", "dim", "large", "corner")


def _pct(v: np.ndarray) -> str:
    return f"{np.median(v):.0%} ({np.percentile(v, 10):.0%}-{np.percentile(v, 90):.0%}, min {v.min():.0%})"


def _med(values: list[float | None]) -> str:
    v = [np.inf if x is None else x for x in values]
    m = float(np.median(v))
    return "never" if not np.isfinite(m) else f"{m:.1f} s"


def learning() -> tuple[list[list[str]], list[list[str]], list[list[str]], list[str]]:
    """What training leaves on the brick, across seed sets and room seeds, on
    test starts that chose nothing, beside the baselines: the final table
    frozen and still learning first; the table model selection would keep
    (chosen on the simulator's validation starts) after, with its cost."""
    room = load_room(ROOM)
    base = ev.baseline_scores(room, EVAL_STARTS, ev.TEST_SEED)
    brait, hand = base["Braitenberg"], base["hand-written"]

    def baseline(name: str, s: ev.Score) -> list[str]:
        t = "-" if s.median_time is None else f"{s.median_time:.1f} s"
        return [name, f"{s.success_rate:.0%}", "-", "-", "-", "-", "-", _med([s.median_all]), t, "-", "-"]

    rows = [
        baseline("hand-written (light seeking, bump and turn)", hand),
        baseline("Braitenberg (crossed wiring)", brait),
        baseline("random", base["random"]),
    ]
    budget_rows = []
    for task_name, rules in RULES.items():
        task = TASKS[task_name]
        for algo in rules:
            p = params(algo)
            rasa = ev.tabula_rasa(task, p, room, EVAL_STARTS, ev.TEST_SEED)
            rows.append(baseline(f"{task_name}, {fp.ALGO_NAMES[algo]}: empty table learning online", rasa))
            steps = STEPS_OF.get(task_name, TRAIN_STEPS)
            k = sum(b <= steps for b in BUDGETS)  # the budgets this training reaches
            for seeds, world in SETS:
                label = f"{task_name}, {fp.ALGO_NAMES[algo]}, seeds {seeds[0]}-{seeds[-1]}, room seed {world}"
                label += f", {steps:,} steps" if steps != TRAIN_STEPS else ""
                runs = study(
                    task, p, room, list(seeds), steps, EVERY, world_seed=world, test_starts=EVAL_STARTS
                )
                final = np.array([r.final.success_rate for r in runs])
                finals = np.stack([r.tables[-1] for r in runs])
                at_end = ev.rates_at(task, p, steps)
                still = np.array(
                    [
                        s.success_rate
                        for s in ev.learning_scores(finals, task, at_end, room, EVAL_STARTS, ev.TEST_SEED)
                    ]
                )
                kept = np.array([r.chosen.success_rate for r in runs])
                val_hours = np.median(
                    [sum(c.mean_time * c.starts for c in r.choice.candidates) / 3600 for r in runs]  # type: ignore[union-attr]
                )
                med = float(np.median(final))
                rows.append(
                    [
                        label,
                        _pct(final),
                        _pct(still),
                        f"{(final >= 0.95).sum()} of {len(runs)}",
                        _ratio(med, hand.success_rate),
                        _ratio(med, brait.success_rate),
                        _ratio(med, rasa.success_rate),
                        _med([r.final.median_all for r in runs]),
                        _med([r.final.median_time for r in runs]),
                        _pct(kept),
                        f"{val_hours:.0f} h",
                    ]
                )
                at95 = [
                    sum(r.curve[b // EVERY - 1].success_rate >= 0.95 for r in runs)
                    for b in BUDGETS
                    if b <= steps
                ]
                reach = [str(n) for n in at95] + ["-"] * (len(BUDGETS) - k)
                budget_rows.append([label, *reach])
    same_rows, same_note = same_bytes(room)
    notes = [
        f"Test starts: {EVAL_STARTS} (start seed {ev.TEST_SEED}), never used to choose anything; room "
        f"'{ROOM}', {room.time_limit:.0f} s limit; {TRAIN_STEPS:,} training steps "
        f"({TRAIN_STEPS * room.robot.period / 60:.0f} robot-minutes), a table dumped every {EVERY}.",
        "Final table: the one the brick ends with, frozen (the brick's greedy mode) and still learning "
        "(a fresh copy per start, learning as the brick runs it). Ratios: the median final table's "
        "success over each baseline's.",
        f"Kept table: what model selection would hand on (`brickrl train --select`): the dump that does "
        f"best frozen on {VALIDATION_STARTS} validation starts (seed {ev.VALIDATION_SEED}); its "
        "cost is the robot time of those validation runs for one seed (median over seeds), which a "
        "brick in a real room would have to drive.",
        "Success columns: median over 16 seeds (10th-90th percentile, minimum). Median times: the "
        "median over seeds of each table's median time to the light, over all test starts (a miss "
        "counts as never) and over the starts that found it.",
        "Rules use alpha 115/256, epsilon 38/256, gamma 115/128 (the seed rule: 1), stochastic rounding; "
        "the reflex task's epsilon and alpha fall on the brick from there (every 64 steps, to 0 and "
        "20/256: its rows still learning learn at those).",
        same_note,
    ]
    return rows, budget_rows, same_rows, notes


def hard_rooms() -> tuple[list[list[str]], list[str]]:
    """The reflex task in the rooms built to be hard, the final table frozen
    and still learning, 16 seeds on two draws, beside the baselines there."""
    task, p = TASKS["reflex"], params(fp.SARSA)
    steps = STEPS_OF["reflex"]
    rows = []
    for name in HARD_ROOMS:
        room = load_room(name)
        base = ev.baseline_scores(room, EVAL_STARTS, ev.TEST_SEED)
        rasa = ev.tabula_rasa(task, p, room, EVAL_STARTS, ev.TEST_SEED)
        for seeds, world in SETS:
            brain = MirrorBrain(len(seeds), p, list(seeds), task)
            train(brain, room, len(seeds), steps, world)
            q = brain.core.q.copy()
            frozen = ev.greedy_scores(q, task, room, EVAL_STARTS, ev.TEST_SEED)
            final = np.array([s.success_rate for s in frozen])
            at_end = ev.rates_at(task, p, steps)
            still = np.array(
                [s.success_rate for s in ev.learning_scores(q, task, at_end, room, EVAL_STARTS, ev.TEST_SEED)]
            )
            med = float(np.median(final))
            rows.append(
                [
                    f"{name}, seeds {seeds[0]}-{seeds[-1]}, room seed {world}",
                    _pct(final),
                    _pct(still),
                    f"{(final >= 0.95).sum()} / {(final >= 0.8).sum()} of {len(seeds)}",
                    f"{base['hand-written'].success_rate:.0%}",
                    f"{base['Braitenberg'].success_rate:.0%}",
                    f"{rasa.success_rate:.0%}",
                    _ratio(med, rasa.success_rate),
                ]
            )
    notes = [
        f"The reflex task, SARSA, {steps:,} steps (20 robot-minutes) from an empty table, the final "
        f"table on {EVAL_STARTS} test starts (seed {ev.TEST_SEED}); rooms: sim/lightroom/rooms "
        "(wall: 4 x 2.5 m, a wall open 0.5 m at each end between the starts and the lamp; dim: the "
        "default room with a lamp of 30 sensor units at the bulb instead of 80; large: 6 x 4 m, two "
        "boxes, starts at least 2.5 m from the lamp, two minutes to find it; corner: the lamp in a "
        "corner). The empty learner: an empty table learning online from each start with the same rates.",
    ]
    return rows, notes


HARD_HEAD = [
    "room, learners",
    "final table, frozen",
    "final table, still learning",
    "seeds at 95% / 80%",
    "hand-written",
    "Braitenberg",
    "empty learner",
    "final / empty learner",
]


def _ratio(v: float, of: float) -> str:
    return f"{v / of:.2f} x" if of else "-"


def same_bytes(room) -> tuple[list[list[str]], str]:  # type: ignore[no-untyped-def]
    """One seed through the mirror, the C core in-process and the emulator:
    the same candidates, the same kept table and test score, and the
    emulator's table at the end byte-identical to theirs."""
    task, p = TASKS["tony"], params(fp.QLEARN, 1)
    out = []
    runs = {}
    for backend in ("mirror", "in-process"):
        at, t = snapshots(task, p, room, [1], TRAIN_STEPS, EVERY, 1, backend)
        runs[backend] = (at, t[0])
    with Emulator(room, TRAIN_STEPS, seed=1) as emu:
        bus = can.Bus(interface="brickrl-stream", channel=emu.link)
        try:
            with BrickClient(bus, node=1, fd=True, timeout=2.0, key=emu.key) as brick:
                start_learning(brick, p, task.id)
                emu.finished.wait(600)
                last = brick.dump_table()
        finally:
            bus.shutdown()
    for backend, (steps, t) in runs.items():
        c = choose(t, steps, task, room)
        s = ev.greedy_scores(t[c.index], task, room, EVAL_STARTS, ev.TEST_SEED)[0]
        out.append([backend, f"{c.step}", f"{s.success_rate:.0%}", f"{crc16(t[c.index].tobytes()):04x}"])
    same = np.array_equal(runs["mirror"][1], runs["in-process"][1])
    emu_same = last.steps == TRAIN_STEPS and last.table == runs["mirror"][1][-1].tobytes()
    note = (
        f"Mirror and in-process C: {len(runs['mirror'][0])} candidate tables "
        f"{'byte-identical' if same else 'DIFFERENT'}; the emulator's table after {last.steps} steps is "
        f"{'byte-identical to' if emu_same else 'DIFFERENT from'} theirs at {TRAIN_STEPS}; a kept table "
        "scores the same through the C apps in greedy mode as through the mirror (tests/test_selection.py)."
    )
    return out, note


THROUGHPUT_HEAD = ["path", "robots", "steps/s", "target"]
LEARN_HEAD = [
    "learner",
    "final table, frozen",
    "final table, still learning",
    "seeds at 95% frozen",
    "final / hand-written",
    "final / Braitenberg",
    "final / empty learner",
    "median time, all starts",
    "median time, found",
    "kept table (model selection)",
    "its validation, robot time",
]
BUDGET_HEAD = ["learner", *[f"{b:,} steps" for b in BUDGETS]]
SAME_HEAD = ["path (seed 1, tony, Q-learning)", "kept step", "test success", "kept table CRC-16"]
