"""Every command and both table transfers on every transport, between the
host code (python-can, can-isotp) and the brick's C implementation."""

from __future__ import annotations

import contextlib
import queue
import time

import can
import isotp
import pytest

from brickrl.protocol import auth, defs
from brickrl.protocol.client import ProtocolError, pack_table
from brickrl.protocol.loopback import KINDS, open_link
from brickrl.protocol.mac import MacKey

TABLE = bytes((i * 37 + 5) & 0xFF for i in range(216))
KEY = bytes(range(0xA0, 0xB0))


@pytest.mark.parametrize("kind", KINDS)
def test_commands_and_table_round_trip(kind: str) -> None:
    with open_link(kind, node=3) as link:
        c, b = link.client, link.brick
        pong = c.ping()
        assert (pong["node"], pong["n_states"], pong["n_actions"]) == (3, 24, 9)
        c.set_params(algo=1, rounding=0, alpha=64, gamma=100, epsilon=10)
        assert b.params() == bytes([1, 0, 64, 100, 10])
        c.set_seed(12345)
        c.upload_table(TABLE, 24, 9)
        assert b.table() == TABLE
        dump = c.dump_table()
        assert (dump.table, dump.n_states, dump.n_actions) == (TABLE, 24, 9)
        c.control("save")
        c.control("reset_table")
        assert b.table() == bytes(216)
        c.control("restore")
        assert b.table() == TABLE
        c.control("start")
        deadline = time.monotonic() + 5
        while b.so.bs_steps() < 3 and time.monotonic() < deadline:
            time.sleep(0.02)
        c.control("stop")
        assert b.so.bs_steps() >= 3
        kinds = set()
        deadline = time.monotonic() + defs.STATUS_PERIOD_MS / 1000 + 1  # the heartbeat's period
        while not {"Telemetry", "Status", "Sensors"} <= kinds and time.monotonic() < deadline:
            with contextlib.suppress(queue.Empty):
                kinds.add(c.telemetry.get(timeout=0.1)["kind"])
        assert {"Telemetry", "Status", "Sensors"} <= kinds


@pytest.mark.parametrize("kind", ["vcan", "lnp-fd"])
def test_bad_uploads_are_refused_and_the_live_table_is_kept(kind: str) -> None:
    with open_link(kind) as link:
        c, b = link.client, link.brick
        c.upload_table(TABLE, 24, 9)
        cases = {
            "bad_shape": pack_table(bytes(24 * 8), 24, 8, seq=200),
            "bad_version": pack_table(TABLE, 24, 9, seq=201, version=defs.PROTOCOL_VERSION + 1),
            "bad_format": pack_table(TABLE, 24, 9, seq=202, fmt=9),
            "bad_length": pack_table(TABLE, 24, 9, seq=203)[:-5],
        }
        crc_broken = bytearray(pack_table(bytes(216), 24, 9, seq=204))
        crc_broken[50] ^= 0x40
        cases["bad_crc"] = bytes(crc_broken)
        assert c.auth is not None
        # signed as the client signs a transfer (its tag remembered: the Ack is bound to it)
        signed = {status: c.auth.sign(defs.frame_id("TableHeader"), p) for status, p in cases.items()}
        # a whole, good table whose trailer carries a counter the brick has taken
        for status, payload in signed.items():
            seq = payload[1]
            for _ in range(2):  # as the client does: a transfer lost on the way is sent again
                c.stack.send(payload, send_timeout=3)
                ack = c._wait("Ack", seq, defs.UPLOAD_CMD, 2.0)
                if ack is not None:
                    break
            assert ack is not None, status
            assert defs.status_name(ack["status"]) == status
            assert b.table() == TABLE, f"{status} changed the live table"
        # a whole, good table whose trailer carries a counter the brick has
        # taken: ISO-TP's frames are not signed, so it came from no one the
        # brick answers (a replay): refused in silence, counted
        taken = b.counters()[0]
        replay = pack_table(bytes(216), 24, 9, seq=205)
        stale = c.auth.sign(defs.frame_id("TableHeader"), replay, counter=taken)
        errors = b.errors()
        c.stack.send(stale, send_timeout=3)
        assert c._wait("Ack", 205, defs.UPLOAD_CMD, 1.0) is None
        assert b.errors() == (errors + 1) % 256 and b.table() == TABLE
        with pytest.raises(ProtocolError, match="shape does not match"):
            c.upload_table(bytes(24 * 8), 24, 8)


def test_bricks_act_only_on_their_own_node() -> None:
    with open_link("vcan", node=5, client_node=6, timeout=0.2, retries=1) as link:
        c, b = link.client, link.brick
        with pytest.raises(ProtocolError, match="node 6 did not answer Ping"):
            c.ping()
        with pytest.raises(ProtocolError, match="node 6 did not answer"):
            c.control("start")
        # a Control for node 6, signed with the brick's key and a counter it never took
        seq = c._send("Control", op=defs.OPS["start"])
        time.sleep(0.2)
        assert b.so.bs_running() == 0 and b.counters()[0] == 0 and seq
        assert c._wait("Ack", seq, None, 0.1) is None
        # broadcast reaches every brick
        c.node = defs.BROADCAST
        seq = c._send("Control", op=defs.OPS["start"])
        deadline = time.monotonic() + 2
        while b.so.bs_running() == 0 and time.monotonic() < deadline:
            time.sleep(0.01)
        assert b.so.bs_running() == 1 and b.counters()[0] > 0 and seq


def test_node_id_can_be_changed_and_is_kept() -> None:
    with open_link("pty", node=2) as link:
        link.client.set_node(9)
        assert link.brick.so.bs_node() == 9
        with pytest.raises(ProtocolError, match="node id out of range"):
            link.client.node = 9
            link.client.set_node(defs.MAX_NODE + 1)
        store = link.brick.store()
        assert store[2] == 9  # persisted with the table


def test_refusals_name_the_reason() -> None:
    with open_link("vcan") as link:
        with pytest.raises(ProtocolError, match="a parameter is out of range"):
            link.client.set_params(algo=7, rounding=0, alpha=1, gamma=1, epsilon=1)
        with pytest.raises(ProtocolError, match="unknown control operation"):
            link.client.command("Control", op=99)
        # pairing the new brick kept its key in its store, with the default table:
        # a store that holds nothing valid
        with link.brick.lock:
            link.brick.so.bs_store_clear()
        with pytest.raises(ProtocolError, match="no valid table"):
            link.client.control("restore")
        assert link.brick.paired()


def test_missing_device_is_a_clear_error() -> None:
    with pytest.raises(can.CanInitializationError, match="cannot open /dev/does-not-exist"):
        can.Bus(interface="brickrl-stream", channel="/dev/does-not-exist")


def test_isotp_overflow_is_refused_by_the_brick() -> None:
    with open_link("vcan", key=KEY) as link:
        # the brick's answer is bound to no request (the transfer never came whole):
        # the client does not take it, a listener on the bus sees it
        channel = link.bus.inner.channel_id  # type: ignore[attr-defined]
        sniffer = can.Bus(interface="virtual", channel=channel, protocol=can.CanProtocol.CAN_FD)
        try:
            with pytest.raises(isotp.BlockingSendFailure):
                # over the largest transfer the brick takes (a 72 x 9 table with header, CRC, trailer)
                biggest = defs.HEADER_LEN + defs.MAX_TABLE_CELLS + 2 + auth.TRAILER
                link.client.stack.send(bytes(biggest + 1), send_timeout=2)
            acks = []
            deadline = time.monotonic() + 1
            while not acks and time.monotonic() < deadline:
                msg = sniffer.recv(0.1)
                if msg is not None and msg.arbitration_id == defs.frame_id("Ack"):
                    acks.append(bytes(msg.data))
        finally:
            sniffer.shutdown()
        assert acks
        got = auth.open_frame(MacKey(KEY), auth.TO_HOST, defs.frame_id("Ack"), acks[0], [auth.UNBOUND])
        assert got is not None, "the brick's refusal is not signed with its key"
        ack = defs.db().decode_message(defs.frame_id("Ack"), got[0], decode_choices=False)
        assert ack["cmd"] == defs.UPLOAD_CMD and defs.status_name(ack["status"]) == "bad_length"
