"""`make bench` (link part): talking to a brick while it learns, on the IR
test medium (tests/ir_medium.py: air time at 2400 baud 8O1, echoes,
collisions, damaged frames), on the stream link (a pty) and on a virtual
CAN bus. The emulated brick runs its control loop on the wall clock, as a
real one, with its telemetry on."""

from __future__ import annotations

import contextlib
import os
import random
import statistics
import time
import tty
from collections.abc import Iterator
from dataclasses import dataclass, field

import can
from tests.ir_medium import IrMedium, favour

from brickrl.brick.emulator import Emulator, start_learning
from brickrl.brick.keys import default_key_file, key_for_emulator
from brickrl.core import fixedpoint as fp
from brickrl.protocol.cbrick import CBrick, attach_bus
from brickrl.protocol.client import BrickClient, ProtocolError
from brickrl_sim.lightroom import load_room

PARAMS = fp.Params(fp.QLEARN, fp.ROUND_STOCHASTIC, 115, 115, 38, 3)


@dataclass
class Rig:
    brick: BrickClient | None
    emu: Emulator | None = None
    ir: IrMedium | None = None
    started: float = field(default_factory=time.monotonic)


@contextlib.contextmanager
def ir_rig(damage: float = 0.0, seed: int = 1, client: bool = True) -> Iterator[Rig]:
    """The emulated brick (LNP framing, its UART at 2400 baud) behind the IR
    medium; the host on the medium's pty through brickrl-lnp (client=False:
    the pty is left for another program, e.g. the CLI)."""
    room = load_room("small")
    # another program (the CLI) finds the key where it looks for it
    key = None if client else key_for_emulator(default_key_file())
    with Emulator(room, 10**7, seed=1, realtime=True, air_baud=2400, air_bits=11, lnp=True, key=key) as emu:
        favour(emu.proc.pid)  # the brick and the room it senses keep their pace (tests/ir_medium.py)
        if emu.feeder_id is not None:
            favour(emu.feeder_id)
        fd = os.open(emu.link, os.O_RDWR | os.O_NOCTTY)
        tty.setraw(fd)
        try:
            with IrMedium(fd, baud=2400, damage=damage, seed=seed) as ir:
                if not client:
                    yield Rig(None, emu, ir)
                    return
                bus = can.Bus(interface="brickrl-lnp", channel=ir.host_path, lbt_seed=seed)
                try:
                    with BrickClient(bus, node=1, fd=True, timeout=1.0, seed=seed, key=emu.key) as brick:
                        yield Rig(brick, emu, ir)
                finally:
                    bus.shutdown()
        finally:
            os.close(fd)


@contextlib.contextmanager
def stream_rig() -> Iterator[Rig]:
    room = load_room("small")
    with Emulator(room, 10**7, seed=1, realtime=True) as emu:
        bus = can.Bus(interface="brickrl-stream", channel=emu.link)
        try:
            with BrickClient(bus, node=1, fd=True, timeout=1.0, key=emu.key) as brick:
                yield Rig(brick, emu)
        finally:
            bus.shutdown()


@contextlib.contextmanager
def can_rig() -> Iterator[Rig]:
    """The C brick in-process on python-can's virtual bus, on the wall clock:
    a CAN FD bus (signed commands are longer than 8 bytes), tables by
    ISO-TP in classic 8-byte frames."""
    chan = f"brickrl-bench-{os.getpid()}-{time.monotonic_ns()}"
    fd = {
        "interface": "virtual",
        "channel": chan,
        "receive_own_messages": False,
        "protocol": can.CanProtocol.CAN_FD,
    }
    brick_bus, host_bus = can.Bus(**fd), can.Bus(**fd)
    key = bytes(range(16))
    cbrick = CBrick(node=1, frame_len=8, key=key)
    cbrick.so.bs_set_sense(40, 20, 0, 0)
    pump = attach_bus(cbrick, brick_bus)
    try:
        with BrickClient(host_bus, node=1, fd=False, timeout=1.0, key=key) as brick:
            yield Rig(brick)
    finally:
        pump.stop()
        host_bus.shutdown()
        brick_bus.shutdown()


@dataclass
class LinkResult:
    pings: list[int] = field(default_factory=list)  # tries each took; 0 = never answered
    ping_s: list[float] = field(default_factory=list)
    dumps: list[float] = field(default_factory=list)  # seconds each
    dump_failures: int = 0
    uploads_ok: int = 0
    uploads_false_failure: int = 0  # reported failed, but the brick has the table
    uploads_failed: int = 0
    wrong_tables: int = 0  # a table the brick holds that is neither the old nor the sent one
    commands: list[float] = field(default_factory=list)  # seconds to the Ack
    seconds: float = 0.0

    def first_try(self) -> float:
        return sum(t == 1 for t in self.pings) / max(1, len(self.pings))

    def within(self, n: int) -> float:
        return sum(0 < t <= n for t in self.pings) / max(1, len(self.pings))

    @staticmethod
    def pct(v: list[float], q: float) -> float:
        return (
            statistics.quantiles(v, n=20)[int(q * 20) - 1] if len(v) >= 2 else (v[0] if v else float("nan"))
        )


def exercise(rig: Rig, pings: int, dumps: int, uploads: int, commands: int, seed: int = 1) -> LinkResult:
    """Learner running: pings, dumps, uploads (each checked by a dump) and
    parameter/control commands, one after another."""
    rng = random.Random(seed)
    brick, res = rig.brick, LinkResult()
    assert brick is not None, "a rig without a client"
    t0 = time.monotonic()
    brick.ping()
    start_learning(brick, PARAMS)
    time.sleep(1.0)  # the learner is running and talking
    for _ in range(pings):
        before = len(brick.tries.get("Ping", []))
        t = time.monotonic()
        try:
            brick.ping()
            res.pings.append(brick.tries["Ping"][before])
            res.ping_s.append(time.monotonic() - t)
        except ProtocolError:
            res.pings.append(0)
        time.sleep(rng.uniform(0.05, 0.3))
    for _ in range(dumps):
        t = time.monotonic()
        try:
            brick.dump_table()
            res.dumps.append(time.monotonic() - t)
        except ProtocolError:
            res.dump_failures += 1
    for _ in range(commands):
        t = time.monotonic()
        brick.set_params(PARAMS.algo, PARAMS.rounding, PARAMS.alpha, PARAMS.gamma, PARAMS.epsilon)
        res.commands.append(time.monotonic() - t)
        t = time.monotonic()
        brick.control("start")
        res.commands.append(time.monotonic() - t)
    # greedy mode: the loop runs and talks as before, but the table holds
    # still, so a dump can tell whether the upload was applied
    brick.control("greedy")
    for _ in range(uploads):
        old = brick.dump_table().table
        table = bytes(rng.randrange(256) for _ in range(len(old)))
        try:
            brick.upload_table(table, 24, 9)
            sent_ok = True
        except ProtocolError:
            sent_ok = False
        now = brick.dump_table().table
        if now == table:
            res.uploads_ok += sent_ok
            res.uploads_false_failure += not sent_ok
        elif now == old:
            res.uploads_failed += 1
        else:
            res.wrong_tables += 1
    brick.control("learn")
    res.seconds = time.monotonic() - t0
    return res


LINK_HEAD = [
    "link",
    "pings 1st try",
    "pings within 3",
    "ping median",
    "dump median",
    "dump p95",
    "uploads ok / false failures / wrong",
    "commands median",
    "brick steps/s (its clock)",
    "brick air share (all its frames)",
]
N = {"pings": 100, "dumps": 20, "uploads": 10, "commands": 20}


def _row(name: str, rig_cm, n: dict[str, int]) -> list[str]:  # type: ignore[no-untyped-def]
    with rig_cm as rig:
        res = exercise(rig, **n)
        air = rig.ir.air_share(res.seconds)[1] if rig.ir else None
        emu = rig.emu
    stats = emu.stats() if emu else None
    rate = f"{stats['steps'] / (stats['ms'] / 1000):.2f}" if stats and stats.get("ms") else "-"
    if air is None and stats and stats.get("ms") and stats.get("air_ms") is not None:
        air = stats["air_ms"] / stats["ms"]
    return [
        name,
        f"{res.first_try():.0%}",
        f"{res.within(3):.0%}",
        f"{statistics.median(res.ping_s):.2f} s" if res.ping_s else "-",
        f"{statistics.median(res.dumps):.2f} s" if res.dumps else "-",
        f"{LinkResult.pct(res.dumps, 0.95):.2f} s" if res.dumps else "-",
        f"{res.uploads_ok} / {res.uploads_false_failure} / {res.wrong_tables} of {n['uploads']}",
        f"{statistics.median(res.commands):.2f} s" if res.commands else "-",
        rate,
        "-" if air is None else f"{air:.0%}",
    ]


def link_rows() -> tuple[list[list[str]], list[str]]:
    rows = [
        _row("IR medium, LNP, 2400 baud 8O1", ir_rig(), N),
        _row("IR medium, 1% of frames damaged", ir_rig(damage=0.01, seed=5), N),
        _row("stream link (pty)", stream_rig(), N),
        _row("virtual CAN bus (C brick in-process)", can_rig(), N),
    ]
    notes = [
        "The learner runs throughout (10 steps a second of wall time, telemetry on); uploads are made in "
        "greedy mode (the loop runs, the table holds still) and each is checked by a dump: a false failure "
        "is an upload reported failed that the brick applied, a wrong table one that is neither the old "
        "nor the sent table.",
        "The brick's air share counts all it sent (the dumps' chunks included) over the run; its "
        "unasked traffic alone is 21.8% of the air, every frame signed "
        "(protocol/README.md, tests/test_link_discipline.py).",
        "Goals (IR): 99% of pings first try, 100% within three; dump median <= 2.0 s, 95th percentile "
        "<= 3.0 s; commands <= 0.5 s median; 10.0 steps/s within 1%.",
    ]
    return rows, notes
