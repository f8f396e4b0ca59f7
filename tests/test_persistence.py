"""What the brick keeps in persistent memory survives a restart; a store
that fails its check is reported and the brick starts empty, never with it."""

from __future__ import annotations

import ctypes

import pytest

from brickrl.protocol import cbrick, defs
from brickrl.protocol.cbrick import CBrick
from brickrl.protocol.client import pack_table
from brickrl.protocol.framing import crc16

from .signing import KEY, raw_frames, tx_frames

TABLE = bytes((i * 11 + 3) & 0xFF for i in range(216))
# app/store.h: 14 head bytes (magic, version, node, params, seed, task,
# mode), 25 of the pairing (paired, key, host and brick counter floors),
# room for the seeker's 72 x 9 table, CRC
SETTINGS, HEAD = 14, 39
PAIRED, KEY_AT, RX_FLOOR, TX_FLOOR = 14, 15, 31, 35
STORE_SIZE = HEAD + defs.MAX_TABLE_CELLS + 2
ACK, ERROR, STATUS, PING = (defs.frame_id(n) for n in ("Ack", "Error", "Status", "Ping"))
CONTROL, TABLE_HEADER = defs.frame_id("Control"), defs.frame_id("TableHeader")


def _decode(can_id: int, data: bytes) -> dict[str, int]:
    return {k: int(v) for k, v in defs.db().decode_message(can_id, data, decode_choices=False).items()}


def _acks(b: CBrick) -> list[str]:
    return [defs.status_name(_decode(i, d)["status"]) for i, d in tx_frames(b) if i == ACK]


def _upload_and_save(b: CBrick) -> None:
    """The table, signed whole by the brick's host, then Control save."""
    assert b.host is not None
    payload = b.host.sign(TABLE_HEADER, pack_table(TABLE, 24, 9, seq=1))
    # single ISO-TP transfer in 64-byte frames, straight into the brick
    to_brick = defs.TO_BRICK_BASE + 1
    b.rx_frame(to_brick, bytes([0x10 | (len(payload) >> 8), len(payload) & 0xFF]) + payload[:62])
    pos, sn = 62, 1
    while pos < len(payload):
        b.rx_frame(to_brick, bytes([0x20 | sn]) + payload[pos : pos + 63])
        pos, sn = pos + 63, (sn + 1) & 0xF
    assert b.table() == TABLE
    b.rx_frame(CONTROL, defs.db().encode_message("Control", {"node": 1, "seq": 2, "op": defs.OPS["save"]}))
    assert _acks(b) == ["ok", "ok"]  # the upload's and the save's


def test_table_params_node_and_pairing_survive_a_restart() -> None:
    b = CBrick(node=1, frame_len=64, host_key=KEY)
    _upload_and_save(b)
    assert b.host is not None
    stop = defs.db().encode_message("Control", {"node": 1, "seq": 3, "op": defs.OPS["stop"]})
    recorded = b.host.sign(CONTROL, stop)  # a frame signed before the restart, never sent
    rx, tx = b.counters()
    blob = b.store()
    assert len(blob) == STORE_SIZE and blob[:2] == bytes([0x51, 3])  # magic, STORE_VERSION 3
    assert blob[PAIRED] == 1 and blob[KEY_AT:RX_FLOOR] == KEY
    again = CBrick(node=1, frame_len=64, keep_store=True)  # no key built in: paired by its store alone
    assert again.store_ok and again.paired()
    assert again.table() == TABLE
    # the counters start above every one taken and used before the restart
    assert again.counters()[0] > rx and again.counters()[1] >= tx
    assert int.from_bytes(blob[RX_FLOOR:TX_FLOOR], "little") == again.counters()[0]
    # the same host goes on: its Ping learns the brick's counter, its next command is taken
    again.host = b.host
    ping = {"node": 1, "seq": 4, "host_version": defs.PROTOCOL_VERSION}
    again.rx_frame(PING, defs.db().encode_message("Ping", ping))
    (pong,) = [_decode(i, d) for i, d in tx_frames(again) if i == defs.frame_id("Pong")]
    assert pong["paired"] == 1 and pong["counter"] == again.counters()[0]
    b.host.raise_to(pong["counter"])
    learn = defs.db().encode_message("Control", {"node": 1, "seq": 5, "op": defs.OPS["learn"]})
    again.rx_frame(CONTROL, learn)
    assert _acks(again) == ["ok"]
    # and what was signed before the restart is stale after it: refused in
    # silence, counted in Status's errors
    errors = again.errors()
    again.so.bs_rx_frame(CONTROL, recorded, len(recorded))
    assert _acks(again) == [] and again.errors() == errors + 1


def _reported(again: CBrick) -> list[str]:
    """A brick that found its store bad: reset, unpaired, and says so at
    start; the codes it reported."""
    assert not again.store_ok
    assert again.table() == bytes(216)  # reset, not the damaged one
    assert not again.paired()  # nor with the key the bad store held
    again.now()
    again.so.bs_poll()  # the first heartbeat
    frames = raw_frames(again)  # unsigned: it has no key
    errors = [defs.status_name(_decode(ERROR, d)["code"]) for cid, d in frames if cid == ERROR]
    assert errors, "no error report at start"
    status = [d for cid, d in frames if cid == STATUS]
    assert _decode(STATUS, status[0])["table_crc_ok"] == 0
    return errors


@pytest.mark.parametrize(
    "where", [0, 1, 5, 12, 13, PAIRED, 20, RX_FLOOR + 1, TX_FLOOR + 3, 100, 254, 425, STORE_SIZE - 1]
)
def test_a_damaged_store_is_reported_and_never_used(where: int) -> None:
    b = CBrick(node=1, frame_len=64, host_key=KEY)
    _upload_and_save(b)
    n = ctypes.c_uint()
    mem = b.so.bs_store(ctypes.byref(n))
    assert n.value == STORE_SIZE
    mem[where] ^= 0x5A
    assert _reported(CBrick(node=1, frame_len=64, keep_store=True))[0] in ("bad_crc", "bad_version")


def test_a_store_of_version_2_is_refused() -> None:
    b = CBrick(node=1, frame_len=64, host_key=KEY)
    _upload_and_save(b)
    blob = b.store()
    # version 2's layout and length (the 14 head bytes, the table buffer, CRC): not read at all
    old = bytes([0x51, 2]) + blob[2:SETTINGS] + blob[HEAD:-2]
    b.so.bs_store_clear()
    assert b.so.bs_store_load(old + crc16(old).to_bytes(2, "big"), len(old) + 2) == 0
    again = CBrick(node=1, frame_len=64, keep_store=True)
    assert not again.store_ok and again.table() == bytes(216) and not again.paired()
    # version 2 in a blob of today's length, its CRC right: reported, never used
    body = bytes([0x51, 2]) + blob[2:-2]
    again.so.bs_store_clear()
    assert again.so.bs_store_load(body + crc16(body).to_bytes(2, "big"), STORE_SIZE) == 0
    assert _reported(CBrick(node=1, frame_len=64, keep_store=True)) == ["bad_version"]


def test_a_fresh_brick_reports_no_error() -> None:
    b = CBrick(node=1, frame_len=64)
    assert not b.store_ok
    assert all(cid != defs.frame_id("Error") for cid, _ in b.tx_frames())


class _RamStore(ctypes.Structure):
    _fields_ = [("mem", ctypes.POINTER(ctypes.c_ubyte)), ("cap", ctypes.c_uint16)]


def _ram_store(cap: int, content: bytes = b"") -> tuple[_RamStore, ctypes.Array]:
    mem = (ctypes.c_ubyte * (2 + cap)).from_buffer_copy(content.ljust(2 + cap, b"\0"))
    return _RamStore(ctypes.cast(mem, ctypes.POINTER(ctypes.c_ubyte)), cap), mem


def _read(so: ctypes.CDLL, s: _RamStore, n: int) -> bytes | None:
    out = (ctypes.c_ubyte * max(n, 1))(*([0xEE] * max(n, 1)))
    rc = so.ram_store_read(ctypes.byref(s), out, ctypes.c_uint16(n))
    return bytes(out[:n]) if rc == 0 else None


def test_ram_store_never_written_holds_nothing_and_keeps_what_it_is_given() -> None:
    # the RCX's store is zeroed memory after a download: nothing stored, so
    # no "bad table" report at the first start
    so = cbrick.lib()
    s, _ = _ram_store(16)
    assert so.ram_store_len(ctypes.byref(s)) == 0
    assert _read(so, s, 4) is None
    assert so.ram_store_write(ctypes.byref(s), b"abcdef", ctypes.c_uint16(6)) == 0
    assert _read(so, s, 6) == b"abcdef"
    assert _read(so, s, 5) is None  # not the length stored: refused whole
    assert so.ram_store_write(ctypes.byref(s), b"x" * 17, ctypes.c_uint16(17)) == -1  # over cap
    assert _read(so, s, 6) == b"abcdef"  # and what was there stays


def test_ram_store_ignores_a_length_its_memory_cannot_hold() -> None:
    so = cbrick.lib()
    s, _ = _ram_store(8, bytes([0xFF, 0xFF]) + b"garbage!")
    assert so.ram_store_len(ctypes.byref(s)) == 0
    assert _read(so, s, 8) is None
