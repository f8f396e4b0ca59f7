"""The reflex task's sensor side in C (tony_task_observe, task 2) against
its Python twin host/brickrl/tasks/reflex.py, one robot and many, through
the shared library and the vector runner (host, ASan+UBSan, and qemu-arm);
and what the task is for: from an empty table, the table the brick ends
with finds the light (bench/results/lightroom.md has the 16-seed figures)."""

from __future__ import annotations

import random

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from brickrl.core import fixedpoint as fp
from brickrl.tasks import reflex, tony
from brickrl.tasks.brains import MirrorBrain
from brickrl.tasks.episodes import train
from brickrl.tasks.registry import TASKS
from brickrl.tasks.vectors import run_binary, run_mirror
from brickrl.training import evaluation as ev
from brickrl_sim.lightroom import load_room
from tests.test_seek_task import READINGS, CTask

TASK = TASKS["reflex"].id


def _CReflex(tol: int) -> CTask:
    return CTask(tol, TASK)


@settings(max_examples=200, deadline=None)
@given(tol=st.integers(0, 20), seq=READINGS)
def test_c_reflex_matches_python_on_any_readings(tol: int, seq: list) -> None:
    c, py = _CReflex(tol), reflex.ReflexTask(tol)
    vec = reflex.VecReflexTask(1, tol)
    for left, right, f, b, action in seq:
        got = c.observe(left, right, f, b)
        assert got == py.observe(tony.Sense(left, right, f, b))
        vs, vr = vec.observe(*(np.array([int(x)]) for x in (left, right, f, b)))
        assert (int(vs[0]), int(vr[0])) == got
        assert 0 <= got[0] < reflex.STATES and -128 <= got[1] <= 127
        c.act(action)
        py.act(action)
        vec.act(np.array([action]))


def test_state_layout_and_rewards() -> None:
    t = reflex.ReflexTask(3)
    # first reading: the step cost alone; L>R, free
    assert t.observe(tony.Sense(50, 40)) == (0, -2)
    t.act(reflex.FORWARD)
    # straight on, and now equal: light change x 4, -2, +3
    assert t.observe(tony.Sense(46, 46)) == (16, (46 - 45) * 4 - 2 + 3)
    t.act(reflex.FORWARD)
    # straight on into a L<R reading: no bonus (turning must win on its own there)
    assert t.observe(tony.Sense(40, 50)) == (8, (45 - 46) * 4 - 2)
    t.act(reflex.SPIN)
    # a front touch: escaping starts (the bit), the touch costs 2
    assert t.observe(tony.Sense(40, 50, front=True)) == (8 + 4 + 1, -2 - 2)
    for k in range(reflex.ESCAPE - 1):  # 8 more steps escaping, then free
        assert t.observe(tony.Sense(40, 50)) == (8 + 1, -2)
        assert t.escape == reflex.ESCAPE - 1 - k
    assert t.observe(tony.Sense(40, 50)) == (8, -2)
    assert t.observe(tony.Sense(40, 50, rear=True)) == (8 + 2, -4)  # a rear touch starts no escape
    # the script: front backs off, then rear drives on, then back off, then turn on the spot
    assert [
        reflex.scripted(f, b, e) for f, b, e in ((1, 1, 0), (0, 1, 9), (0, 0, 7), (0, 0, 6), (0, 0, 1))
    ] == [
        reflex.BACK_OFF,
        reflex.FORWARD,
        reflex.BACK_OFF,
        reflex.SPIN,
        reflex.SPIN,
    ]
    assert TASKS["reflex"].state_name(16) == "L=R free (learned)"
    assert "scripted" in TASKS["reflex"].state_name(13)


def test_vector_runner_host_and_arm_match_the_mirror(vecrun, arm_vecrun) -> None:  # type: ignore[no-untyped-def]
    rng = random.Random(5)
    lines, last = ["reflex 3"], 0
    for _ in range(3000):
        if rng.random() < 0.01:
            lines.append("reflex 3")
        left, right = rng.randint(0, 100), rng.randint(0, 100)
        lines.append(f"observe {left} {right} {int(rng.random() < 0.15)} {int(rng.random() < 0.1)}")
        last = rng.randrange(9) if rng.random() < 0.5 else last
        lines.append(f"act {last}")
    script = "\n".join(lines) + "\n"
    want = run_mirror(script)
    assert run_binary([vecrun], script) == want
    assert run_binary(["qemu-arm", arm_vecrun], script) == want
    assert want.count("observe") == 3000


def test_the_table_the_brick_ends_with_finds_the_light() -> None:
    """Four empty tables, 20 robot-minutes each with `brickrl train`'s
    rates, no table chosen: each final table, frozen, finds the light on
    nearly every test start (the 16-seed figures are the benchmark's)."""
    p = fp.Params.from_rates("sarsa", "stochastic", 0.45, 0.9, 0.15, 1)
    room, seeds = load_room("default"), [41, 42, 43, 44]
    brain = MirrorBrain(len(seeds), p, seeds, TASKS["reflex"])
    train(brain, room, len(seeds), 12_000, 9)
    assert (int(brain.core.epsilon[0]), int(brain.core.alpha[0])) == (0, reflex.ALPHA_END)
    tables = brain.core.q.copy()
    scores = ev.greedy_scores(tables, TASKS["reflex"], room, 100, ev.TEST_SEED)
    assert min(s.success_rate for s in scores) >= 0.9, [s.success_rate for s in scores]
    # and the empty table with the same rates, learning from each start, does worse
    rasa = ev.tabula_rasa(TASKS["reflex"], p, room, 100, ev.TEST_SEED)
    assert rasa.success_rate < min(s.success_rate for s in scores)
