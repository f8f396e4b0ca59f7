"""Two bricks, two hosts and an attacker in one room (issue 16): on a
virtual CAN FD bus, and on a shared byte medium in LNP framing, where every
party hears every byte (as everyone hears IR). Each brick is paired with
its own host's key. The attacker records everything, replays every frame
the hosts sent, and forges commands, uploads and SetNodes unsigned, with a
wrong key and with stale counters. Nothing a brick's own host did not ask
for changes; every refusal is reported (a signed Ack naming why, or the
brick's error count for the frames no Ack answers); each host takes only
its own answers, also while another host talks to its brick with the
wrong key and the same sequence numbers."""

from __future__ import annotations

import contextlib
import hashlib
import os
import select
import socket
import threading
import time
import tty
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from itertools import count

import can
import pytest

from brickrl.protocol import auth, defs
from brickrl.protocol.cbrick import CBrick, attach_bus, attach_fd
from brickrl.protocol.client import BrickClient, ProtocolError, pack_table

KEY_A = hashlib.sha256(b"host A").digest()[:16]
KEY_B = hashlib.sha256(b"host B").digest()[:16]
KEY_X = hashlib.sha256(b"attacker").digest()[:16]
_channels = count()
FROM_HOST = {m.frame_id for m in defs.db().messages if m.senders == ["HOST"]}
REFUSED = {defs.STATUS[s] for s in ("unsigned", "bad_tag", "stale", "not_paired")}


class SharedAir(threading.Thread):
    """Every byte one party sends reaches every other party; the hosts'
    towers hear their own bytes too (the echo the LNP bus expects)."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.fds: list[tuple[int, bool]] = []  # (fd, hears its own echo)
        self._halt = threading.Event()

    def add(self, fd: int, echo: bool) -> None:
        os.set_blocking(fd, False)
        self.fds.append((fd, echo))

    def run(self) -> None:
        while not self._halt.is_set():
            ready, _, _ = select.select([f for f, _ in self.fds], [], [], 0.01)
            for fd in ready:
                try:
                    data = os.read(fd, 4096)
                except (BlockingIOError, OSError):
                    continue
                for other, echo in self.fds:
                    if other != fd or echo:
                        with contextlib.suppress(OSError):
                            os.write(other, data)

    def stop(self) -> None:
        self._halt.set()
        self.join(2)


@dataclass
class Room:
    bricks: list[CBrick]
    hosts: list[BrickClient]
    attacker: can.BusABC
    heard: list[can.Message] = field(default_factory=list)
    make_bus: object = None  # another host's bus on the same medium

    def replies(self, node: int) -> list[dict[str, int]]:
        """Every Ack the attacker heard from node (its trailer cut off)."""
        ack = defs.frame_id("Ack")
        out = []
        for m in list(self.heard):
            if m.arbitration_id == ack and m.data[0] == node:
                body = bytes(m.data[: defs.db().get_message_by_name("Ack").length])
                out.append(dict(defs.db().decode_message(ack, body, decode_choices=False)))
        return out


def _record(room: Room) -> can.Notifier:
    return can.Notifier(room.attacker, [room.heard.append], timeout=0.01)


def _stop(rec: can.Notifier, hosts: list[BrickClient], pumps: list) -> None:  # type: ignore[type-arg]
    rec.stop()
    for h in hosts:
        h.close()
    for p in pumps:
        p.stop()


@contextmanager
def vcan_room() -> Iterator[Room]:
    ch = f"brickrl-auth-{next(_channels)}"

    def bus() -> can.BusABC:
        return can.Bus(interface="virtual", channel=ch, protocol=can.CanProtocol.CAN_FD)

    a, b = CBrick(node=1, frame_len=64, key=KEY_A), CBrick(node=2, frame_len=64, key=KEY_B, copy=1)
    sides = [bus(), bus()]
    pumps = [attach_bus(a, sides[0]), attach_bus(b, sides[1])]
    host_buses = [bus(), bus(), bus()]
    hosts = [
        BrickClient(host_buses[0], node=1, fd=True, key=KEY_A, timeout=0.3),
        BrickClient(host_buses[1], node=2, fd=True, key=KEY_B, timeout=0.3),
    ]
    room = Room([a, b], hosts, host_buses[2], make_bus=bus)
    rec = _record(room)
    extra: list[can.BusABC] = []
    room.make_bus = lambda: extra.append(bus()) or extra[-1]
    try:
        yield room
    finally:
        _stop(rec, hosts, pumps)
        for x in [*sides, *host_buses, *extra]:
            x.shutdown()


@contextmanager
def lnp_room() -> Iterator[Room]:
    air = SharedAir()
    cleanup = []
    a, b = CBrick(node=1, frame_len=64, key=KEY_A), CBrick(node=2, frame_len=64, key=KEY_B, copy=1)
    pumps = []
    for brick in (a, b):
        mine, theirs = socket.socketpair()
        cleanup += [mine.close, theirs.close]
        air.add(theirs.fileno(), echo=False)
        pumps.append(attach_fd(brick, mine.fileno(), lnp=True))

    def tower() -> can.BusABC:
        master, slave = os.openpty()
        tty.setraw(slave)
        air.add(master, echo=True)
        cleanup.extend([lambda: os.close(slave), lambda: os.close(master)])
        bus = can.Bus(interface="brickrl-lnp", channel=os.ttyname(slave), baudrate=115200, keepalive=None)
        cleanup.append(bus.shutdown)
        return bus

    buses = [tower(), tower(), tower()]
    air.start()
    hosts = [
        BrickClient(buses[0], node=1, fd=True, key=KEY_A, timeout=0.5),
        BrickClient(buses[1], node=2, fd=True, key=KEY_B, timeout=0.5),
    ]
    room = Room([a, b], hosts, buses[2], make_bus=tower)
    rec = _record(room)
    try:
        yield room
    finally:
        _stop(rec, hosts, pumps)
        air.stop()
        for fn in reversed(cleanup):
            with contextlib.suppress(OSError):
                fn()


ROOMS = {"vcan-fd": vcan_room, "lnp": lnp_room}


def state(b: CBrick) -> tuple[object, ...]:
    with b.lock:
        return (b.table(), b.params(), b.so.bs_node(), b.so.bs_running(), b.task(), b.greedy(), b.store())


def _own_work(room: Room) -> None:
    """What each host asks of its own brick while the attacker listens."""
    for i, (host, brick) in enumerate(zip(room.hosts, room.bricks, strict=True)):
        host.set_params(0, 0, 40 + i, 100 + i, 20 + i)
        host.set_seed(1234 + i)
        table = bytes((7 * k + i) % 256 for k in range(216))
        host.upload_table(table, 24, 9)
        host.control("start")
        host.control("stop")
        host.control("save")
        host.set_node(5 + i)
        host.node = 5 + i
        host.set_node(1 + i)
        host.node = 1 + i
        assert host.dump_table().table == table == brick.table()


def _send(bus: can.BusABC, can_id: int, data: bytes) -> None:
    bus.send(can.Message(arbitration_id=can_id, data=data, is_extended_id=False, is_fd=len(data) > 8))


def _forgeries(node: int) -> list[tuple[str, int, bytes]]:
    """Commands, an upload and SetNodes as an attacker makes them: unsigned,
    signed with its own key, and signed with the brick's key but a stale
    counter (as a host whose counter went back would)."""
    db = defs.db()
    plain = [
        (
            "SetParams",
            db.encode_message(
                "SetParams", dict(node=node, seq=9, algo=0, rounding=0, alpha=1, gamma=1, epsilon=1, task=0)
            ),
        ),
        ("Control", db.encode_message("Control", dict(node=node, seq=9, op=defs.OPS["reset_table"]))),
        ("Control", db.encode_message("Control", dict(node=node, seq=9, op=defs.OPS["start"]))),
        ("SetNode", db.encode_message("SetNode", dict(node=node, seq=9, new_node=9))),
        ("SetSeed", db.encode_message("SetSeed", dict(node=node, seq=9, seed=7))),
        ("XferCheck", db.encode_message("XferCheck", dict(node=node, seq=9))),
        (
            "XferResend",
            db.encode_message("XferResend", dict(node=node, seq=9, first=0, bits=0xFFFFFFFF, copies=4)),
        ),
        (
            "XferBegin",
            db.encode_message("XferBegin", dict(node=node, seq=9, dir=0, chunk=40, size=236, copies=1)),
        ),
    ]
    payload = pack_table(bytes(216), 24, 9, 9)
    up = [
        (
            "UpChunk",
            db.encode_message("UpChunk", dict(node=node, seq=9, index=i)) + payload[40 * i : 40 * i + 40],
        )
        for i in range(6)
    ]
    x = auth.MacKey(KEY_X)
    mine = auth.MacKey(KEY_A if node == 1 else KEY_B)
    out = []
    for name, body in plain + up:
        fid = defs.frame_id(name)
        out.append((f"unsigned {name}", fid, body))
        out.append((f"wrong key {name}", fid, auth.seal(x, auth.TO_BRICK, fid, body, 10**6)))
        out.append((f"stale {name}", fid, auth.seal(mine, auth.TO_BRICK, fid, body, 1)))
    return out


# A Ping replayed within 2 s of the host's own is answered again: the host
# warns of two answers (two bricks on one node, or a replay), as it should.
@pytest.mark.filterwarnings("ignore:two bricks answer")
@pytest.mark.parametrize("medium", list(ROOMS))
def test_a_brick_obeys_only_its_own_host(medium: str) -> None:
    with ROOMS[medium]() as room:
        time.sleep(0.3)
        _own_work(room)
        time.sleep(0.3)
        iso = {defs.TO_BRICK_BASE + n for n in (1, 2)}  # ISO-TP uploads (CAN)
        recorded = [m for m in room.heard if m.arbitration_id in FROM_HOST | iso]
        assert len(recorded) > 20  # every kind of command, and the frames of two uploads
        before = [state(b) for b in room.bricks]
        errors = [b.errors() for b in room.bricks]
        heard = [len(room.replies(n)) for n in (1, 2)]

        # every frame the hosts sent, again
        for m in recorded:
            _send(room.attacker, m.arbitration_id, bytes(m.data))
            time.sleep(0.002)
        time.sleep(0.5)
        assert [state(b) for b in room.bricks] == before, "a replayed frame changed a brick"

        # forged ones, to each brick
        sent = {1: 0, 2: 0}
        for node in (1, 2):
            for _what, fid, data in _forgeries(node):
                _send(room.attacker, fid, data)
                sent[node] += 1
                time.sleep(0.003)
        time.sleep(0.5)
        assert [state(b) for b in room.bricks] == before, "a forged frame changed a brick"

        for i, node in enumerate((1, 2)):
            acks = room.replies(node)[heard[i] :]
            # refused in silence: no answer spends the brick's air on an attacker
            assert acks == [], f"node {node} answered an attacker: {acks}"
            # and counted, for its owner to see (chunks and copies too)
            assert (room.bricks[i].errors() - errors[i]) % 256 >= sent[node]

        # the hosts go on, each with its own answers
        for host in room.hosts:
            host.ping()
        _own_work(room)
        assert all(h.refused >= 0 for h in room.hosts)


@pytest.mark.parametrize("medium", list(ROOMS))
def test_a_host_never_takes_another_hosts_answers(medium: str) -> None:
    """Host A commands brick 1 while host B, paired with brick 2, sends
    brick 1 commands with the same sequence numbers: brick 1 refuses B's
    in silence (counted in its Status errors), A goes on undisturbed, and B
    is told its brick did not answer."""
    with ROOMS[medium]() as room:
        host_a = room.hosts[0]
        stray = BrickClient(room.make_bus(), node=1, fd=True, key=KEY_B, timeout=0.2, retries=1)
        errors: list[BaseException] = []

        def a_work() -> None:
            try:
                for k in range(20):
                    host_a.set_params(0, 0, 30 + k, 100, 10)
            except BaseException as e:  # reported below
                errors.append(e)

        def b_work() -> None:
            for k in range(6):
                with pytest.raises(ProtocolError, match="did not answer"):
                    stray.set_params(0, 0, 99, 99, 99 - k)

        assert stray.auth is not None
        stray.auth.synced = True  # it sends its commands, not Pings brick 1 would not answer it
        stray._seq = host_a._seq  # the same sequence numbers
        errors_before = room.bricks[0].errors()
        threads = [threading.Thread(target=a_work), threading.Thread(target=b_work)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(60)
        stray.close()
        assert not errors, errors
        assert room.bricks[0].params()[2] == 30 + 19  # A's last alpha; none of B's
        assert not [a for a in room.replies(1) if a["status"] in REFUSED]  # B got no answer
        assert (room.bricks[0].errors() - errors_before) % 256 >= 6  # B's commands, counted


def test_an_unpaired_brick_answers_ping_and_pairing_only() -> None:
    with vcan_room() as room:
        brick = CBrick(node=3, frame_len=64, copy=2)
        side = room.make_bus()
        pump = attach_bus(brick, side)
        try:
            plain = BrickClient(room.make_bus(), node=3, fd=True, timeout=0.3, retries=1)
            assert plain.ping()["paired"] == 0
            errors = brick.errors()
            with pytest.raises(ProtocolError, match="only frames signed with its key"):
                plain.set_params(0, 0, 40, 100, 20)  # refused in silence, and counted
            assert brick.errors() == errors + 2  # both tries
            shown: list[int | None] = []

            def read_brick() -> int:  # the user reads the brick's display
                shown.append(brick.pair_code())
                assert shown[-1] is not None
                return shown[-1]

            with pytest.raises(ProtocolError, match="pair_closed"):
                plain.pair(read_brick)  # no hand on the brick
            assert not brick.paired() and not shown
            brick.hand_on()
            new = plain.pair(read_brick)
            brick.hand_on(False)
            assert brick.paired() and brick.pair_code() is None  # the display cleared
            assert len(new) == auth.KEY_BYTES and plain.auth is not None
            plain.set_params(0, 0, 41, 100, 20)  # now signed with the new key
            assert brick.params()[2] == 41
            other = BrickClient(room.make_bus(), node=3, fd=True, key=KEY_X, timeout=0.3, retries=1)
            with pytest.raises(ProtocolError):
                other.pair(read_brick)  # a paired brick, no hand on it: refused
            with pytest.raises(ProtocolError, match=r"not paired with this key|did not answer"):
                other.set_params(0, 0, 1, 1, 1)
            assert brick.params()[2] == 41
            other.close()
            plain.close()
        finally:
            pump.stop()


def test_counters_survive_a_restart() -> None:
    """The brick keeps counter floors in its store: after a restart a
    frame recorded before it is still refused."""
    with vcan_room() as room:
        host = room.hosts[0]
        host.set_params(0, 0, 44, 100, 20)
        time.sleep(0.2)
        recorded = [
            m for m in room.heard if m.arbitration_id == defs.frame_id("SetParams") and m.data[0] == 1
        ]
        host.set_params(0, 0, 45, 100, 20)
        rx, _tx = room.bricks[0].counters()
    again = CBrick(node=1, frame_len=64, key=KEY_A, keep_store=True)
    assert again.paired()
    assert again.counters()[0] >= rx
    errors = again.errors()
    for m in recorded:
        again.rx_frame(m.arbitration_id, bytes(m.data))
    assert again.params()[2] != 44
    # stale: refused in silence, and counted
    assert not [f for f in again.tx_frames() if f[0] == defs.frame_id("Ack")]
    assert again.errors() == errors + len(recorded) > errors
