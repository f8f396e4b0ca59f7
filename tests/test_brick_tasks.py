"""The brick runs either task and has a greedy mode (firmware/app): SetParams
picks the task and with it the table's shape, Control greedy/learn switch
the mode, the store keeps both. Through the C brick (libbrick.so), driven
frame by frame where every step must be known, and through BrickClient on
the transports where the transfers must work."""

from __future__ import annotations

import contextlib
import queue
import random
import time

import pytest

from brickrl.core import fixedpoint as fp
from brickrl.core.mirror import QCore
from brickrl.protocol import defs
from brickrl.protocol.cbrick import CBrick
from brickrl.protocol.client import ProtocolError, pack_table
from brickrl.protocol.loopback import KINDS, open_link
from brickrl.tasks import seek, tony
from brickrl.tasks.registry import TASKS

SHAPES = {0: (tony.STATES, tony.ACTIONS), 1: (seek.STATES, seek.ACTIONS)}
KEY = bytes(range(0x30, 0x40))  # the brick's pairing key: Drive speaks as its host
PARAMS = fp.Params(fp.QLEARN, fp.ROUND_STOCHASTIC, 115, 128, 38, 77)


def _decode(can_id: int, data: bytes) -> dict[str, int]:
    return {k: int(v) for k, v in defs.db().decode_message(can_id, data, decode_choices=False).items()}


class Drive:
    """One C brick stepped by hand: commands as frames, a step per call, the
    simulated clock moved by exactly one control period. Telemetry comes
    every step (not the DBC's one in TelemetryEverySteps), and the clock
    moves on by HostWindowMs after each command, when the brick may send
    unsolicited frames again: every step's telemetry is seen. The brick is
    paired with KEY and Drive is its host: every frame is signed, every
    answer's trailer checked; a Ping first learns the counter the brick
    took last (a restarted brick keeps it in its store)."""

    def __init__(self, keep_store: bool = False) -> None:
        self.b = CBrick(node=1, frame_len=64, keep_store=keep_store, host_key=KEY)
        assert self.b.host is not None and self.b.paired()
        self.host = self.b.host
        self.b.telemetry_every(1)
        self.so, self.t, self.seq = self.b.so, 0, 0
        self.so.bs_set_time(0)
        self.frames()
        self.host.raise_to(self.ping()["counter"])

    def frames(self) -> list[tuple[int, bytes]]:
        """What the brick sent, each frame signed with KEY (its trailer off)."""
        out = self.b.tx_frames()
        assert self.b.bad_tags == 0, "a frame from the brick failed its tag"
        return out

    def _after_host(self) -> None:
        self.t += defs.HOST_WINDOW_MS

    def send(self, name: str, **signals: int) -> str:
        """A command; the status name of its Ack."""
        self.seq = (self.seq + 1) & 0xFF
        data = defs.db().encode_message(name, {"node": 1, "seq": self.seq, **signals})
        self.b.rx_frame(defs.frame_id(name), data)
        acks = [_decode(i, d) for i, d in self.frames() if i == defs.frame_id("Ack")]
        assert len(acks) == 1, name
        self._after_host()
        return defs.status_name(acks[0]["status"])

    def params(self, p: fp.Params, task: int) -> str:
        return self.send(
            "SetParams",
            algo=p.algo,
            rounding=p.rounding,
            alpha=p.alpha,
            gamma=p.gamma,
            epsilon=p.epsilon,
            task=task,
        )

    def upload(self, table: bytes, n_states: int, n_actions: int) -> str:
        payload = self.host.sign(
            defs.frame_id("TableHeader"), pack_table(table, n_states, n_actions, seq=self.seq)
        )
        to_brick = defs.TO_BRICK_BASE + 1
        self.b.rx_frame(to_brick, bytes([0x10 | (len(payload) >> 8), len(payload) & 0xFF]) + payload[:62])
        pos, sn = 62, 1
        while pos < len(payload):
            self.b.rx_frame(to_brick, bytes([0x20 | sn]) + payload[pos : pos + 63])
            pos, sn = pos + 63, (sn + 1) & 0xF
        acks = [_decode(i, d) for i, d in self.frames() if i == defs.frame_id("Ack")]
        assert len(acks) == 1
        self._after_host()
        return defs.status_name(acks[0]["status"])

    def step(self, left: int, right: int, front: bool, rear: bool) -> dict[str, int]:
        self.so.bs_set_sense(left, right, int(front), int(rear))
        self.so.bs_set_time(self.t)
        self.so.bs_poll()
        self.t += 100
        tele = [_decode(i, d) for i, d in self.frames() if i == defs.frame_id("Telemetry")]
        assert len(tele) == 1
        return tele[0]

    def ping(self) -> dict[str, int]:
        self.b.rx_frame(defs.frame_id("Ping"), bytes([1, 9, defs.PROTOCOL_VERSION]))
        pong = next(_decode(i, d) for i, d in self.frames() if i == defs.frame_id("Pong"))
        self._after_host()
        return pong


def _readings(rng: random.Random, n: int) -> list[tuple[int, int, bool, bool]]:
    out = []
    for _ in range(n):
        mean = rng.choice((10, 24, 25, 39, 40, 70, rng.randint(0, 100)))
        d = rng.choice((0, 2, 3, 4, 9, 30))
        left = max(0, min(100, mean + rng.choice((-1, 1)) * d))
        out.append((left, max(0, min(100, 2 * mean - left)), rng.random() < 0.1, rng.random() < 0.1))
    return out


def _twin_task(task: int) -> tony.TonyTask | seek.SeekTask:
    return tony.TonyTask(3) if task == 0 else seek.SeekTask(3)


@pytest.mark.parametrize("task", [0, 1])
def test_greedy_mode_acts_on_the_table_and_learn_resumes_as_the_mirror_does(task: int) -> None:
    ns, na = SHAPES[task]
    d = Drive()
    assert d.params(PARAMS, task) == "ok"
    assert d.send("SetSeed", seed=PARAMS.seed) == "ok"
    assert d.send("Control", op=defs.OPS["start"]) == "ok"
    core, twin, rng = QCore(ns, na, PARAMS), _twin_task(task), random.Random(task)

    def mirror_step(reading: tuple[int, int, bool, bool], greedy: bool) -> int:
        s, r = twin.observe(tony.Sense(*reading))
        a = core.greedy(s) if greedy else core.step(s, r)[0]  # type: ignore[index]
        twin.act(a)
        return a

    for reading in _readings(rng, 400):  # learn something first
        assert d.step(*reading)["action"] == mirror_step(reading, False)
    learned = d.b.table()
    assert learned == core.table_bytes() and any(learned)

    assert d.send("Control", op=defs.OPS["greedy"]) == "ok"
    core.episode_start()
    for reading in _readings(rng, 2000):
        tele = d.step(*reading)
        row = learned[tele["state"] * na : (tele["state"] + 1) * na]
        signed = [v - 256 if v > 127 else v for v in row]
        assert tele["action"] == signed.index(max(signed)), "not qc_greedy's lowest-index best"
        assert tele["explored"] == 0
        assert tele["action"] == mirror_step(reading, True)
    assert d.b.table() == learned, "greedy mode changed the table"

    assert d.send("Control", op=defs.OPS["learn"]) == "ok"
    core.episode_start()
    for reading in _readings(rng, 400):
        assert d.step(*reading)["action"] == mirror_step(reading, False)
    assert d.b.table() == core.table_bytes() != learned  # learning again, PRNG where it was


def test_greedy_and_learn_are_idempotent_and_told_by_pong_status_and_dumps() -> None:
    with open_link("vcan") as link:
        c, b = link.client, link.brick
        assert c.ping()["mode"] == 0 and not b.greedy()
        c.control("greedy")
        c.control("greedy")
        assert b.greedy()
        assert c.ping()["mode"] == defs.MODES["greedy"] == 1
        dump = c.dump_table()
        assert dump.greedy and not dump.running
        c.control("start")
        deadline = time.monotonic() + defs.STATUS_PERIOD_MS / 1000 + 1  # the heartbeat's period
        status: dict = {}
        while not status.get("running") and time.monotonic() < deadline:
            with contextlib.suppress(queue.Empty):
                m = c.telemetry.get(timeout=0.1)
                status = m if m["kind"] == "Status" else status
        assert (status["running"], status["mode"]) == (1, 1)
        pong = c.ping()
        assert (pong["running"], pong["mode"]) == (1, 1)
        c.control("learn")
        c.control("stop")
        assert not b.greedy() and (c.ping()["running"], c.ping()["mode"]) == (0, 0)
        assert not c.dump_table().greedy
        with pytest.raises(ValueError, match="no control op 'greedier'"):
            c.control("greedier")


@pytest.mark.parametrize("kind", KINDS)
def test_the_seeker_task_gives_72x9_tables_both_ways(kind: str) -> None:
    table = bytes((i * 53 + 7) & 0xFF for i in range(seek.STATES * seek.ACTIONS))
    with open_link(kind) as link:
        c, b = link.client, link.brick
        c.set_params(PARAMS.algo, PARAMS.rounding, PARAMS.alpha, PARAMS.gamma, PARAMS.epsilon, task=1)
        pong = c.ping()
        assert (pong["n_states"], pong["n_actions"]) == (72, 9) and b.task() == 1
        dump = c.dump_table()
        assert (dump.n_states, dump.n_actions, dump.table) == (72, 9, bytes(648))
        c.upload_table(table, 72, 9)
        assert b.table() == table
        assert c.dump_table().table == table


def test_a_table_of_the_other_task_is_refused_and_changes_nothing() -> None:
    table = bytes((i * 29 + 1) & 0xFF for i in range(648))
    with open_link("vcan-fd") as link:
        c, b = link.client, link.brick
        c.set_params(1, 1, 100, 128, 20, task=defs.TASKS["seeker"])
        c.upload_table(table, 72, 9)
        with pytest.raises(ProtocolError, match=r"shape does not match.*bad_shape"):
            c.upload_table(bytes(range(216)), 24, 9)
        assert b.table() == table and b.task() == 1
        assert c.ping()["n_states"] == 72
        # and the other way round: back to tony, a seeker table does not fit
        c.set_params(1, 1, 100, 128, 20, task=0)
        assert b.table() == bytes(216)
        with pytest.raises(ProtocolError, match="bad_shape"):
            c.upload_table(table, 72, 9)
        assert b.table() == bytes(216)


def test_changing_the_task_empties_the_table_keeping_it_does_not() -> None:
    d = Drive()
    tony_table = bytes((i * 7) & 0xFF for i in range(216))
    assert d.upload(tony_table, 24, 9) == "ok"
    assert d.params(PARAMS, 0) == "ok"  # the same task: table and shape kept
    assert d.b.table() == tony_table
    assert d.params(PARAMS, 1) == "ok"
    assert d.b.table() == bytes(648) and d.ping()["n_states"] == 72
    assert d.so.bs_table_tail_nonzero() == 0
    assert d.params(PARAMS, 0) == "ok"
    assert d.b.table() == bytes(216) and d.ping()["n_states"] == 24
    assert d.so.bs_table_tail_nonzero() == 0  # nothing of the seeker's table left behind


@pytest.mark.parametrize("task", [3, 255])
def test_an_unknown_task_is_refused_whole(task: int) -> None:
    d = Drive()
    assert d.params(fp.Params(fp.SARSA, fp.ROUND_FLOOR, 10, 100, 5, 1), 1) == "ok"
    table = bytes(range(216)) * 3
    assert d.upload(table, 72, 9) == "ok"
    before = d.b.params(), d.b.table(), d.b.task()
    assert d.params(fp.Params(fp.QLEARN, fp.ROUND_HALF_UP, 99, 99, 99, 1), task) == "bad_param"
    assert (d.b.params(), d.b.table(), d.b.task()) == before
    # bad parameters with a good new task: nothing changes either
    assert d.params(fp.Params(7, 0, 1, 1, 1, 1), 0) == "bad_param"
    assert (d.b.params(), d.b.table(), d.b.task()) == before
    with open_link("vcan") as link, pytest.raises(ProtocolError, match="a parameter is out of range"):
        link.client.set_params(0, 1, 115, 128, 38, task=task)


def test_task_table_and_mode_survive_a_restart() -> None:
    d = Drive()
    table = bytes((i * 13 + 5) & 0xFF for i in range(648))
    assert d.params(PARAMS, 1) == "ok"
    assert d.upload(table, 72, 9) == "ok"
    assert d.send("Control", op=defs.OPS["greedy"]) == "ok"
    assert d.send("Control", op=defs.OPS["save"]) == "ok"
    taken = d.b.counters()[0]
    again = Drive(keep_store=True)
    assert again.b.store_ok
    assert (again.b.task(), again.b.greedy(), again.b.table()) == (1, True, table)
    assert again.b.counters()[0] > taken  # the counters it took are never taken again
    pong = again.ping()
    assert (pong["n_states"], pong["n_actions"], pong["mode"]) == (72, 9, 1)
    p = PARAMS
    assert again.b.params() == bytes([p.algo, p.rounding, p.alpha, p.gamma, p.epsilon])
    # and back: tony, learning, saved, restarted
    assert again.params(PARAMS, 0) == "ok"
    assert again.send("Control", op=defs.OPS["learn"]) == "ok"
    assert again.send("Control", op=defs.OPS["save"]) == "ok"
    third = Drive(keep_store=True)
    assert (third.b.task(), third.b.greedy(), third.b.table()) == (0, False, bytes(216))


def test_a_store_of_the_old_version_is_refused() -> None:
    d = Drive()
    assert d.params(PARAMS, 1) == "ok"
    assert d.send("Control", op=defs.OPS["save"]) == "ok"
    blob = bytearray(d.b.store())
    assert blob[:2] == bytes([0x51, 3])  # magic, STORE_VERSION 3 (2 had no pairing)
    # version 1's layout and length (12 head bytes, a 24 x 9 table, CRC): not read at all
    from brickrl.protocol.framing import crc16

    old = bytes([0x51, 1, 1, *blob[3:12]]) + bytes(range(216))
    d.so.bs_store_clear()
    assert d.so.bs_store_load(old + crc16(old).to_bytes(2, "big"), len(old) + 2) == 0
    again = Drive(keep_store=True)
    assert not again.b.store_ok and again.b.table() == bytes(216) and again.b.task() == 0
    # version 2's layout and length (14 head bytes, a 72 x 9 table, CRC): not read either
    v2 = bytes([0x51, 2, 1, *blob[3:14]]) + bytes(range(216)) * 3
    again.so.bs_store_clear()
    assert again.so.bs_store_load(v2 + crc16(v2).to_bytes(2, "big"), len(v2) + 2) == 0
    second = CBrick(node=1, frame_len=64, keep_store=True)
    assert not second.store_ok and second.table() == bytes(216) and second.task() == 0
    # versions 1 and 2 in a blob of today's length, its CRC right: reported, never used
    for version in (1, 2):
        blob[1] = version
        body = bytes(blob[:-2])
        again.so.bs_store_clear()
        assert again.so.bs_store_load(body + crc16(body).to_bytes(2, "big"), len(blob)) == 0
        third = CBrick(node=1, frame_len=64, keep_store=True)
        assert not third.store_ok and third.task() == 0
        errors = [_decode(i, x) for i, x in third.tx_frames() if i == defs.frame_id("Error")]
        assert [defs.status_name(e["code"]) for e in errors] == ["bad_version"]


def test_the_dbcs_tasks_are_the_host_registrys() -> None:
    assert {name: spec.id for name, spec in TASKS.items()} == defs.TASKS
    assert max(s.n_states * s.n_actions for s in TASKS.values()) == defs.MAX_TABLE_CELLS
    assert {defs.OPS["greedy"], defs.OPS["learn"]} == {6, 7}


@pytest.mark.parametrize("name", ["seeker", "reflex"])
def test_the_emulator_in_process_and_mirror_learn_the_same_bytes(name: str) -> None:
    import can

    from brickrl.brick.emulator import Emulator, start_learning
    from brickrl.protocol.client import BrickClient
    from brickrl.tasks.brains import CBrain, MirrorBrain
    from brickrl.tasks.episodes import train
    from brickrl_sim.lightroom import load_room

    room, steps, spec = load_room("default"), 2000, TASKS[name]
    mirror = MirrorBrain(1, PARAMS, [PARAMS.seed], task=spec)
    train(mirror, room, 1, steps, PARAMS.seed)
    c = CBrain(1, PARAMS, [PARAMS.seed], task=spec)
    train(c, room, 1, steps, PARAMS.seed)
    cells = spec.n_states * spec.n_actions
    assert c.table(0) == mirror.table(0) and len(c.table(0)) == cells and any(c.table(0))
    with Emulator(room, steps, seed=PARAMS.seed) as emu:
        bus = can.Bus(interface="brickrl-stream", channel=emu.link)
        try:
            with BrickClient(bus, node=1, fd=True, timeout=2.0, key=emu.key) as brick:
                start_learning(brick, PARAMS, task=spec.id)
                assert emu.finished.wait(120), "the emulator did not finish"
                time.sleep(0.2)
                dump = brick.dump_table()
        finally:
            bus.shutdown()
    assert (dump.n_states, dump.n_actions, dump.steps) == (spec.n_states, spec.n_actions, steps)
    assert dump.table == mirror.table(0)


def _sense(reading: tuple[int, int, bool, bool]):  # type: ignore[no-untyped-def]
    import numpy as np

    from brickrl_sim.lightroom.world import Sense

    return Sense(*(np.array([int(x)], dtype=np.int64) for x in reading))


def test_the_reflex_brick_scripts_its_escapes_learns_three_rows_and_lowers_its_rates() -> None:
    """tony_app with task 2 against the mirror's MirrorBrain, step for step:
    in a touched or escaping state the action is the script's and nothing
    is learned there; epsilon and alpha fall by one every 64 steps."""
    import numpy as np

    from brickrl.tasks import reflex
    from brickrl.tasks.brains import GreedyBrain, MirrorBrain

    p = fp.Params(fp.SARSA, fp.ROUND_STOCHASTIC, 115, 115, 38, 5)
    d = Drive()
    assert d.params(p, defs.TASKS["reflex"]) == "ok"
    assert d.send("SetSeed", seed=p.seed) == "ok"
    assert d.ping()["task"] == defs.TASKS["reflex"] == TASKS["reflex"].id
    assert d.send("Control", op=defs.OPS["start"]) == "ok"
    twin = MirrorBrain(1, p, [p.seed], TASKS["reflex"])
    no = np.zeros(1, dtype=bool)
    rng, scripted, steps = random.Random(3), 0, 0
    for reading in _readings(rng, 3000):
        tele = d.step(*reading)
        a, c = twin.decide(_sense(reading), no)
        assert tele["action"] == int(a[0] * 3 + c[0])
        if tele["state"] & 7:
            scripted += 1
            assert tele["action"] == reflex.scripted(reading[2], reading[3], int(twin.task.escape[0]))
            assert tele["explored"] == 0
        steps += 1
    assert 300 < scripted < 2700  # both kinds of step were taken often
    table = np.frombuffer(d.b.table(), dtype=np.int8).reshape(24, 9)
    assert table.tobytes() == twin.table(0)
    assert not table[[s for s in range(24) if s & 7]].any(), "a scripted row was learned"
    assert table[list(reflex.LEARNED)].any()
    at = reflex.rates_after(p, steps)  # 3000 steps: 47 falls; epsilon stops at 0, alpha goes on
    assert (at.epsilon, at.alpha) == (0, 115 - 47) == (d.b.params()[4], d.b.params()[2])
    assert reflex.rates_after(p, 64 * 10 + 1) == fp.Params(p.algo, p.rounding, 115 - 11, 115, 38 - 11, 5)

    # greedy mode: the script still drives the escapes, the rows act as they are
    assert d.send("Control", op=defs.OPS["greedy"]) == "ok"
    frozen = GreedyBrain(d.b.table(), 1, TASKS["reflex"])
    for reading in _readings(rng, 1000):
        tele = d.step(*reading)
        a, c = frozen.decide(_sense(reading), no)
        assert tele["action"] == int(a[0] * 3 + c[0]) and tele["explored"] == 0
    assert d.b.table() == table.tobytes()
    assert d.b.params()[4] == 0  # greedy steps change no rate either
