"""The seeker task in C (firmware/core/seek.h: tony_task_observe with the
seek switch) against its Python twin host/brickrl/tasks/seek.py: the same states
and rewards for the same readings, through the shared library and through
the vector runner on the host (ASan+UBSan) and under qemu-arm."""

from __future__ import annotations

import ctypes
import random

from hypothesis import given, settings
from hypothesis import strategies as st

from brickrl.core.corelib import CTonySense, lib
from brickrl.tasks import seek, tony
from brickrl.tasks.registry import TASKS
from brickrl.tasks.vectors import run_binary, run_mirror

# Readings that lean on the edges: the brightness levels' thresholds (mean
# light 24/25 and 39/40, reached from both sides), equal lights, the
# tolerance's edge, the ends of the range; touches on a third of the steps.
EDGE_MEANS = (0, 1, 24, 25, 39, 40, 50, 99, 100)


def _reading(rng: random.Random, tol: int) -> tuple[int, int, bool, bool]:
    k = rng.random()
    if k < 0.35:  # a mean on a level edge: left + right = 2 * mean or 2 * mean + 1
        mean = rng.choice(EDGE_MEANS)
        total = min(200, 2 * mean + rng.randrange(2))
        left = rng.randint(max(0, total - 100), min(100, total))
        right = total - left
    elif k < 0.55:  # just inside, on, or just past the tolerance
        left = rng.randint(0, 100)
        right = max(0, min(100, left + rng.choice((-1, 1)) * (tol + rng.choice((-1, 0, 1)))))
    elif k < 0.65:
        left = right = rng.randint(0, 100)
    else:
        left, right = rng.randint(0, 100), rng.randint(0, 100)
    return left, right, rng.random() < 0.2, rng.random() < 0.15


def _actions(rng: random.Random) -> int:
    # long runs of one action as often as changes: the repeat bit
    return rng.randrange(9) if rng.random() < 0.4 else -1  # -1: the last action again


class CTask:
    """A C tony_task observed for one task (tony_task_observe's task id)."""

    def __init__(self, tol: int, task: int) -> None:
        self.so, self.id = lib(), task
        self.task = ctypes.create_string_buffer(self.so.tony_task_size())
        self.so.tony_init(self.task, tol)
        self.r = ctypes.c_int8()

    def observe(self, left: int, right: int, front: bool, rear: bool) -> tuple[int, int]:
        s = self.so.tony_task_observe(self.task, CTonySense(left, right, front, rear), self.r, self.id)
        return s, self.r.value

    def act(self, a: int) -> None:
        self.so.tony_act(self.task, a)


def _CSeek(tol: int) -> CTask:
    return CTask(tol, TASKS["seeker"].id)


@settings(max_examples=60, deadline=None)
@given(tol=st.integers(0, 12), seed=st.integers(0, 2**32 - 1), steps=st.integers(500, 3000))
def test_c_seeker_matches_python_step_for_step(tol: int, seed: int, steps: int) -> None:
    rng = random.Random(seed)
    c, py = _CSeek(tol), seek.SeekTask(tol)
    last = 0
    for _ in range(steps):
        if rng.random() < 0.01:  # a new episode: the task's memory restarts
            c, py = _CSeek(tol), seek.SeekTask(tol)
        left, right, front, rear = _reading(rng, tol)
        got = c.observe(left, right, front, rear)
        assert got == py.observe(tony.Sense(left, right, front, rear)), (left, right, front, rear)
        assert 0 <= got[0] < seek.STATES and -128 <= got[1] <= 127
        a = _actions(rng)
        last = last if a < 0 else a
        c.act(last)
        py.act(last)


# Any readings with the action taken after each: (left, right, front, rear, action).
READINGS = st.lists(
    st.tuples(st.integers(0, 100), st.integers(0, 100), st.booleans(), st.booleans(), st.integers(0, 8)),
    min_size=1,
    max_size=80,
)


@settings(max_examples=200, deadline=None)
@given(tol=st.integers(0, 20), seq=READINGS)
def test_c_seeker_matches_python_on_any_readings(tol: int, seq: list) -> None:
    c, py = _CSeek(tol), seek.SeekTask(tol)
    for left, right, f, b, action in seq:
        assert c.observe(left, right, f, b) == py.observe(tony.Sense(left, right, f, b))
        c.act(action)
        py.act(action)


def test_the_generic_observe_gives_each_task_its_own_numbers() -> None:
    so = lib()
    r = ctypes.c_int8()
    for task_id, twin in ((0, tony.TonyTask(3)), (1, seek.SeekTask(3))):
        t = ctypes.create_string_buffer(so.tony_task_size())
        so.tony_init(t, 3)
        for left, right, f, b in ((50, 40, 0, 0), (60, 20, 1, 0), (24, 26, 0, 1), (100, 100, 0, 0)):
            s = so.tony_task_observe(t, CTonySense(left, right, f, b), r, task_id)
            assert (s, r.value) == twin.observe(tony.Sense(left, right, bool(f), bool(b)))


def test_state_layout_and_rewards() -> None:
    t = seek.SeekTask(3)
    # first reading: no light change, the step cost only; L>R, mean 45: bright
    assert t.observe(tony.Sense(50, 40)) == ((0 * 3 + 2) * 8, -2)
    # mean 40 (bright still), a touch: (40 - 45) * 4 - 2 - 2
    assert t.observe(tony.Sense(60, 20, front=True)) == ((0 * 3 + 2) * 8 + 4, -24)
    # equal within tolerance, mean 25: mid; rear touch
    assert t.observe(tony.Sense(24, 26, rear=True)) == ((2 * 3 + 1) * 8 + 2, (25 - 40) * 4 - 4)
    # mean 24: dim; L<R by 4
    assert t.observe(tony.Sense(22, 26)) == ((1 * 3 + 0) * 8, (24 - 25) * 4 - 2)
    for _ in range(5):
        t.act(4)
    # 5 in a row: the state bit, and no penalty, however long the run
    assert t.observe(tony.Sense(39, 39)) == ((2 * 3 + 1) * 8 + 1, (39 - 24) * 4 - 2)
    for _ in range(50):
        t.act(4)
    assert t.observe(tony.Sense(40, 40)) == ((2 * 3 + 2) * 8 + 1, 4 - 2)
    t.act(0)
    assert t.observe(tony.Sense(40, 40)) == ((2 * 3 + 2) * 8, -2)
    t = seek.SeekTask(3)
    t.observe(tony.Sense(0, 0))
    assert t.observe(tony.Sense(100, 100))[1] == 127  # 400 - 2 saturates
    t.observe(tony.Sense(100, 100, front=True))
    assert t.observe(tony.Sense(0, 0, rear=True))[1] == -128  # -400 - 4 too
    # equal, bright, both touches: 70; the top state, 71, adds the repeat bit
    assert seek.SeekTask(0).observe(tony.Sense(100, 100, True, True)) == (70, -2 - 2)


def test_every_state_is_reachable_and_the_registry_agrees() -> None:
    c = _CSeek(3)
    seen = set()
    for left in range(0, 101, 1):
        for right in (0, left, 100, max(0, left - 5), min(100, left + 5)):
            for f in (0, 1):
                for b in (0, 1):
                    for run in (0, 5):
                        c = _CSeek(3)
                        for _ in range(run):
                            c.act(2)
                        seen.add(c.observe(left, right, bool(f), bool(b))[0])
    assert seen == set(range(seek.STATES))
    spec = TASKS["seeker"]
    assert (spec.id, spec.n_states, spec.n_actions) == (1, seek.STATES, seek.ACTIONS)


def _seek_script(rng: random.Random, steps: int) -> str:
    tol = rng.choice((0, 3, 7))
    lines = [f"seek {tol}"]
    last = 0
    for _ in range(steps):
        if rng.random() < 0.01:
            lines.append(f"seek {tol}")
        left, right, f, b = _reading(rng, tol)
        lines.append(f"observe {left} {right} {int(f)} {int(b)}")
        a = _actions(rng)
        last = last if a < 0 else a
        # now and then an index over 8: the motors stop, the run counts it
        lines.append(f"act {200 if rng.random() < 0.02 else last}")
    return "\n".join(lines) + "\n"


def test_vector_runner_host_and_arm_match_the_mirror(vecrun, arm_vecrun) -> None:  # type: ignore[no-untyped-def]
    rng = random.Random(11)
    for _ in range(3):
        script = _seek_script(rng, 3000)
        want = run_mirror(script)
        assert run_binary([vecrun], script) == want
        assert run_binary(["qemu-arm", arm_vecrun], script) == want
        assert want.count("observe") == 3000
