"""The real keyed tonyq.lx on brickOS, on an emulated RCX, talked to by the
project's host through the IR tower (tests/rcx/conftest.py). The tests run
in file order on one brick: each leaves it running, learning."""

from __future__ import annotations

import json
import os
import queue
import secrets
import time

import can
import numpy as np
import pytest

from brickrl.brick import brickos_memory as bm
from brickrl.core.fixedpoint import Params
from brickrl.core.mirror import QCore
from brickrl.protocol import defs
from brickrl.protocol.auth import HostAuth
from brickrl.protocol.client import ProtocolError
from brickrl.tasks.app_loop import APP_TOLERANCE, app_params
from brickrl.tasks.tony import ACTIONS, STATES, Sense, TonyTask
from tests.rcx_emu import heap, measure_kernel
from tests.rcx_rig import SENDER_STACK, Rig


def _status(rig: Rig, timeout: float = 8.0) -> dict:  # type: ignore[type-arg]
    """The next Status the brick sends on its own (every second or so)."""
    assert rig.client is not None
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            m = rig.client.telemetry.get(timeout=0.5)
        except queue.Empty:
            continue
        if m["kind"] == "Status":
            return m
    raise AssertionError("no Status from the brick")


def _drain(rig: Rig) -> None:
    assert rig.client is not None
    while True:
        try:
            rig.client.telemetry.get_nowait()
        except queue.Empty:
            return


def test_program_starts_paired_with_the_tony_tank(rig: Rig) -> None:
    pong = rig.client.ping()  # type: ignore[union-attr]
    assert pong["running"] == 1 and pong["paired"] == 1
    assert (pong["n_states"], pong["n_actions"]) == (STATES, ACTIONS)


def test_memory_while_running_is_what_the_budget_says(rig: Rig) -> None:
    running = heap(rig.rcx)
    lx = bm.read_lx(rig.lx)
    fresh = measure_kernel(rig.booted, rig.loaded, running, lx, SENDER_STACK)
    if os.environ.get("RECORD"):  # make test-rcx RECORD=1: this kernel's numbers
        bm.RECORD.write_text(json.dumps(fresh, indent=1) + "\n")
    record = json.loads(bm.RECORD.read_text())
    assert fresh["sha256"] == record["sha256"], "another kernel: make test-rcx RECORD=1"
    assert fresh["free_blocks"] == record["free_blocks"], (fresh, record)
    free, largest = bm.free_bytes(running)
    assert free >= bm.MARGIN and largest >= bm.PACKET_BLOCK, (free, largest)
    model = bm.check(rig.lx, [SENDER_STACK])
    assert not model.problems()
    # the replay gives every block its size; the kernel leaves a remainder
    # too small to split inside the block it hands out (a few bytes each)
    assert abs(model.free_running - free) <= 32, (model, free)


def test_pings_answer(rig: Rig) -> None:
    for _ in range(10):
        assert rig.client.ping()["node"] == 1  # type: ignore[union-attr]


def test_the_seeker_does_not_fit_and_is_refused(rig: Rig) -> None:
    p = Params()
    with pytest.raises(ProtocolError):
        rig.client.set_params(p.algo, p.rounding, p.alpha, p.gamma, p.epsilon, task=1)  # type: ignore[union-attr]
    assert rig.client.ping()["n_states"] == STATES  # type: ignore[union-attr]


def test_learns_in_the_light_room_at_ten_steps_a_second(rig: Rig) -> None:
    c = rig.client
    assert c is not None
    rig.feed(seed=3)
    try:
        _drain(rig)
        a = _status(rig)
        t0 = time.monotonic()
        time.sleep(20)
        _drain(rig)
        b = _status(rig)
        t1 = time.monotonic()
    finally:
        rig.feeding.clear()
    rate = (b["steps"] - a["steps"]) / (t1 - t0)
    assert 9.0 <= rate <= 11.0, rate  # Status times are the host's: bench/results/rcx.md has the exact figure
    t_read = time.monotonic()
    steps, _ = rig.brick_clock()  # read from RAM where the rig thinks tony_app.steps is...
    dump = rig.client.dump_table()  # type: ignore[union-attr]
    took = time.monotonic() - t_read
    assert any(dump.table)
    # ...which the dump confirms: later by the steps of the time it took (at most 11 a second)
    assert steps <= dump.steps <= steps + 2 + int(11 * took), (steps, dump.steps, took)


def test_upload_is_verified_by_a_dump(rig: Rig) -> None:
    c = rig.client
    assert c is not None
    c.control("stop")
    table = np.random.default_rng(5).integers(-128, 128, STATES * ACTIONS).astype(np.int8).tobytes()
    c.upload_table(table, STATES, ACTIONS)
    assert c.dump_table().table == table
    c.control("start")


def test_greedy_and_learn(rig: Rig) -> None:
    c = rig.client
    assert c is not None
    c.control("greedy")
    assert c.ping()["mode"] == 1
    c.control("learn")
    assert c.ping()["mode"] == 0


def _running(rig: Rig) -> int:
    return int(rig.client.ping()["running"])  # type: ignore[union-attr]


def test_unsigned_wrong_key_and_replayed_frames_are_refused(rig: Rig) -> None:
    c = rig.client
    assert c is not None and c.auth is not None
    fid = defs.frame_id("Control")
    stop = defs.db().encode_message("Control", {"node": 1, "seq": 200, "op": defs.OPS["stop"]})
    c.send_frame(fid, stop, signed=False)  # unsigned
    time.sleep(1.5)
    assert _running(rig) == 1
    # another key (a second bus on the tower's pty would steal the first's bytes)
    c.bus.send(
        can.Message(
            arbitration_id=fid,
            data=HostAuth(secrets.token_bytes(16)).sign(fid, stop),
            is_extended_id=False,
            is_fd=True,
        )
    )
    time.sleep(1.5)
    assert _running(rig) == 1
    signed = c.auth.sign(fid, stop)  # a real stop, taken once...
    c.bus.send(can.Message(arbitration_id=fid, data=signed, is_extended_id=False, is_fd=True))
    time.sleep(1.5)
    assert _running(rig) == 0  # the frames above were refused for what they were, not for their form
    c.control("start")
    assert _running(rig) == 1
    c.bus.send(can.Message(arbitration_id=fid, data=signed, is_extended_id=False, is_fd=True))
    time.sleep(1.5)
    assert _running(rig) == 1  # ...and refused when it comes again


# Sensor segments for the bit-exact run: (left, right, front, rear), each
# held while the brick is stopped and then for one stretch of steps.
SEGMENTS = [
    (60, 40, False, False),
    (40, 62, False, False),
    (55, 55, True, False),
    (30, 70, False, True),
    (80, 20, False, False),
]


def _mirror(
    segments: list[tuple[tuple[int, int, bool, bool], int]],
    seed: int,
    last_light: int,
    last_action: int,
    run: int,
) -> bytes:
    core = QCore(STATES, ACTIONS, app_params(seed))
    task = TonyTask(APP_TOLERANCE)
    task.last_light, task.have_last, task.last_action, task.run = last_light, True, last_action, run
    seen_left = seen_right = last_light  # hal_rcx.c: a pressed touch keeps its side's last light
    for (left, right, front, rear), n in segments:
        seen_left = seen_left if front else left
        seen_right = seen_right if rear else right
        for _ in range(n):
            state, reward = task.observe(Sense(seen_left, seen_right, front, rear))
            out = core.step(state, reward)
            assert out is not None
            task.act(out[0])
    return core.table_bytes()


def _segments(rig: Rig, segments: list[tuple[int, int, bool, bool]]) -> list:  # type: ignore[type-arg]
    """Each reading set while the brick is stopped, then about 2 s of steps:
    the readings with the steps each got (a dump's header counts them,
    asked for and answered now: a Status may have waited in its slot)."""
    c = rig.client
    assert c is not None
    steps, done = c.dump_table().steps, []
    for left, right, front, rear in segments:
        rig.sense(left, right, front, rear)
        time.sleep(0.3)
        c.control("start")
        time.sleep(2.0)
        c.control("stop")
        now = c.dump_table()
        assert not now.running
        done.append(((left, right, front, rear), now.steps - steps))
        steps = now.steps
    return done


def test_h8_learns_the_mirrors_bytes(rig: Rig) -> None:
    """Same seed, same sensor stream: the table the H8/300 learned is the
    one the host's mirror learns. Sensors change only while the brick is
    stopped, so each stretch of steps saw one reading; the task's memory
    of the steps before (last action, its repeats) is not sent, so every
    value it can have is tried and one must give the brick's bytes."""
    c = rig.client
    assert c is not None
    rig.sense(50, 50)
    time.sleep(1.0)
    c.control("stop")
    p = app_params(0)
    c.set_params(p.algo, p.rounding, p.alpha, p.gamma, p.epsilon, task=0)
    seed = 0xC0FFEE
    c.set_seed(seed)
    c.control("reset_table")
    assert c.ping()["mode"] == 0  # learning
    done = _segments(rig, SEGMENTS)
    brick = c.dump_table().table
    assert sum(n for _, n in done) >= 5 * 10, done
    candidates = {(a, r): _mirror(done, seed, 50, a, r) for a in range(ACTIONS) for r in range(1, 7)}
    assert any(brick), done
    assert brick in candidates.values(), (done, brick.hex())
    c.control("start")


def test_h8_runs_the_reflex_task_as_the_mirror_does(rig: Rig) -> None:
    """The reflex task on the H8/300 (task 2: the escape script, three
    learned rows, the rates falling every 64 steps): from SetParams, which
    empties the table and restarts the task's memory, the same seed and
    sensor stream give the mirror's table and rates, byte for byte."""
    from brickrl.tasks.brains import MirrorBrain
    from brickrl.tasks.registry import TASKS
    from brickrl_sim.lightroom.world import Sense as Senses

    c = rig.client
    assert c is not None
    rig.sense(50, 50)
    time.sleep(1.0)
    c.control("stop")
    p = Params(1, 1, 115, 115, 38, 0)  # SARSA, as brickrl train runs the reflex task
    try:
        c.set_params(p.algo, p.rounding, p.alpha, p.gamma, p.epsilon, task=TASKS["reflex"].id)
        seed = 0xBEEF
        c.set_seed(seed)
        assert c.ping()["task"] == TASKS["reflex"].id
        first = c.dump_table().steps
        done = _segments(rig, SEGMENTS * 2)
        brick = c.dump_table()
        twin = MirrorBrain(1, Params(1, 1, 115, 115, 38, seed), [seed], TASKS["reflex"])
        twin.steps = first  # the schedule counts the app's steps since it started
        no = np.zeros(1, dtype=bool)
        seen_left = seen_right = 50  # hal_rcx.c: a pressed touch keeps its side's last light
        for (left, right, front, rear), n in done:
            seen_left = seen_left if front else left
            seen_right = seen_right if rear else right
            reading = Senses(*(np.array([v], dtype=np.int64) for v in (seen_left, seen_right, front, rear)))
            for _ in range(n):
                twin.decide(reading, no)
        assert sum(n for _, n in done) >= 2 * 64, done  # the rates fell at least twice
        assert brick.table == twin.table(0), (done, brick.table.hex())
        assert any(brick.table)
        # the rates fell in the mirror, so the same bytes mean they fell alike on the brick
        assert int(twin.core.epsilon[0]) < p.epsilon and int(twin.core.alpha[0]) < p.alpha
        assert (brick.n_states, brick.n_actions) == (24, 9)
    finally:
        q = app_params(0)
        c.set_params(q.algo, q.rounding, q.alpha, q.gamma, q.epsilon, task=0)
        c.control("start")


def test_table_survives_run_stop_start_and_power(rig: Rig) -> None:
    c = rig.client
    assert c is not None
    c.control("greedy")  # acting on the table changes nothing in it
    before = c.dump_table().table
    rig.rcx.press("R")  # the program stops: it saves
    time.sleep(2.0)
    rig.rcx.press("R")  # and starts again from what it saved
    time.sleep(2.0)
    assert c.ping()["running"] == 1 and c.ping()["mode"] == 1
    assert c.dump_table().table == before
    rig.rcx.press("R")
    time.sleep(2.0)
    rig.rcx.press("O")  # off: brickOS keeps the program's memory
    time.sleep(2.0)
    rig.rcx.press("O")
    time.sleep(2.0)
    rig.rcx.press("R")
    time.sleep(2.0)
    assert c.dump_table().table == before
    c.control("learn")
