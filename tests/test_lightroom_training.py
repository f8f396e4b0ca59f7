"""The real firmware learning in the simulated room: in the emulator over
the protocol, in-process, and in the mirror, with the same bytes."""

from __future__ import annotations

import time

import can
import numpy as np

from brickrl.brick.emulator import Emulator, start_learning
from brickrl.core import fixedpoint as fp
from brickrl.protocol.client import BrickClient
from brickrl.tasks.brains import CBrain, MirrorBrain
from brickrl.tasks.episodes import Tracker, episode_limit, train
from brickrl_sim.lightroom import World, load_room

from .conftest import DATA

PARAMS = fp.Params(fp.QLEARN, fp.ROUND_STOCHASTIC, 115, 115, 38, 7)


def emulator_table(room_name: str, steps: int, params: fp.Params, telemetry: list | None = None) -> bytes:
    """The table the emulator learns; with `telemetry`, its Telemetry of
    every step too (--telemetry-every 1: the DBC's rate sends one in ten)."""
    room = load_room(room_name)
    with Emulator(room, steps, seed=params.seed, telemetry_every=None if telemetry is None else 1) as emu:
        bus = can.Bus(interface="brickrl-stream", channel=emu.link)
        try:
            with BrickClient(bus, node=1, fd=True, timeout=2.0, key=emu.key) as brick:
                start_learning(brick, params)
                assert emu.finished.wait(120), "the emulator did not finish"
                time.sleep(0.2)
                dump = brick.dump_table()
                assert dump.steps == steps
                if telemetry is not None:
                    while not brick.telemetry.empty():
                        m = brick.telemetry.get()
                        if m["kind"] == "Telemetry":
                            telemetry.append(m)
                return dump.table
        finally:
            bus.shutdown()


def test_emulator_in_process_and_mirror_learn_the_same_bytes() -> None:
    room = load_room("default")
    steps = 3000
    mirror = MirrorBrain(1, PARAMS, [PARAMS.seed])
    train(mirror, room, 1, steps, PARAMS.seed)
    c = CBrain(1, PARAMS, [PARAMS.seed])
    train(c, room, 1, steps, PARAMS.seed)
    assert c.table(0) == mirror.table(0)
    assert emulator_table("default", steps, PARAMS) == mirror.table(0)
    assert any(mirror.table(0))


def _trace(rows: list[tuple[int, int, int, int, int]]) -> str:
    return "".join(
        f"step {a} state {b} action {c} reward {d} {'explore' if e else 'greedy'}\n" for a, b, c, d, e in rows
    )


def test_emulator_golden_trace() -> None:
    """The first 80 steps of an emulator run in the small room, as its
    telemetry reports them, diffed with the golden file and with the
    mirror's own decisions on the same simulated readings."""
    got: list = []
    emulator_table("small", 80, PARAMS, telemetry=got)
    assert [m["step"] for m in got] == list(range(80)), "a step's telemetry is missing"
    got_rows = [(m["step"], m["state"], m["action"], m["reward"], m["explored"]) for m in got]
    golden = (DATA / "emulator_trace.golden").read_text()
    assert _trace(got_rows) == golden

    room = load_room("small")
    world = World(room, 1, PARAMS.seed)
    brain = MirrorBrain(1, PARAMS, [PARAMS.seed])
    tr = Tracker(1, episode_limit(room))
    rows = []
    new = np.zeros(1, dtype=bool)
    for step in range(80):
        s = world.sense()
        brain.task.new_episode(new)
        brain.core.have_prev[new] = False
        st, rw = brain.task.observe(s.left, s.right, s.front, s.rear)
        a, explored = brain.core.step(st, rw)
        brain.task.act(a)
        rows.append((step, int(st[0]), int(a[0]), int(rw[0]), int(explored[0])))
        world.step(a // 3, a % 3)
        new = tr.after_step(world)
    assert _trace(rows) == golden


def test_emulator_over_tcp_keeps_its_memory_in_a_file(tmp_path) -> None:  # type: ignore[no-untyped-def]
    room = load_room("small")
    store = str(tmp_path / "brick.mem")
    with Emulator(room, 200, seed=2, tcp=True, store=store) as emu:
        assert emu.link.startswith("socket://127.0.0.1:")
        bus = can.Bus(interface="brickrl-stream", channel=emu.link)
        try:
            with BrickClient(bus, node=1, fd=True, timeout=2.0, key=emu.key) as brick:
                brick.control("start")
                assert emu.finished.wait(60)
                time.sleep(0.2)
                learned = brick.dump_table().table
                brick.control("save")
                brick.set_node(4)
        finally:
            bus.shutdown()
        key = emu.key
    # a new emulator process on the same store file: the table, the node id
    # and the pairing are back (the store's pairing wins over a built-in key)
    with Emulator(room, 0, seed=9, store=store, node=1, key=bytes(16)) as emu:
        bus = can.Bus(interface="brickrl-stream", channel=emu.link)
        try:
            with BrickClient(bus, node=4, fd=True, timeout=2.0, key=key) as brick:
                assert brick.ping()["node"] == 4
                assert brick.dump_table().table == learned
        finally:
            bus.shutdown()
    assert any(learned)
