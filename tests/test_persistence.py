"""What the brick keeps in persistent memory survives a restart; a store
that fails its check is reported and the brick starts empty, never with it."""

from __future__ import annotations

import ctypes

import pytest

from brickrl.protocol import cbrick, defs
from brickrl.protocol.cbrick import CBrick
from brickrl.protocol.client import pack_table

TABLE = bytes((i * 11 + 3) & 0xFF for i in range(216))
# app/store.h: 14 head bytes (magic, version, node, params, seed, task,
# mode), room for the seeker's 72 x 9 table, CRC
STORE_SIZE = 14 + defs.MAX_TABLE_CELLS + 2


def _upload_and_save(b: CBrick) -> None:
    payload = pack_table(TABLE, 24, 9, seq=1)
    # single ISO-TP transfer in 64-byte frames, straight into the brick
    to_brick = defs.TO_BRICK_BASE + 1
    b.rx_frame(to_brick, bytes([0x10 | (len(payload) >> 8), len(payload) & 0xFF]) + payload[:62])
    pos, sn = 62, 1
    while pos < len(payload):
        b.rx_frame(to_brick, bytes([0x20 | sn]) + payload[pos : pos + 63])
        pos, sn = pos + 63, (sn + 1) & 0xF
    assert b.table() == TABLE
    b.rx_frame(defs.frame_id("Control"), defs.db().encode_message("Control", {"node": 1, "seq": 2, "op": 3}))
    b.tx_frames()  # drop the acks


def test_table_params_and_node_survive_a_restart() -> None:
    b = CBrick(node=1, frame_len=64)
    _upload_and_save(b)
    again = CBrick(node=1, frame_len=64, keep_store=True)
    assert again.store_ok
    assert again.table() == TABLE


@pytest.mark.parametrize("where", [0, 1, 5, 12, 13, 100, 229, 400, STORE_SIZE - 1])
def test_a_damaged_store_is_reported_and_never_used(where: int) -> None:
    b = CBrick(node=1, frame_len=64)
    _upload_and_save(b)
    n = ctypes.c_uint()
    mem = b.so.bs_store(ctypes.byref(n))
    assert n.value == STORE_SIZE
    mem[where] ^= 0x5A
    again = CBrick(node=1, frame_len=64, keep_store=True)
    assert not again.store_ok
    assert again.table() == bytes(216)  # reset, not the damaged one
    again.now()
    again.so.bs_poll()  # the first heartbeat
    frames = again.tx_frames()
    errors = [d for cid, d in frames if cid == defs.frame_id("Error")]
    assert errors, "no error report at start"
    code = defs.db().decode_message("Error", errors[0], decode_choices=False)["code"]
    assert defs.status_name(code) in ("bad_crc", "bad_version")
    status = [d for cid, d in frames if cid == defs.frame_id("Status")]
    assert defs.db().decode_message("Status", status[0])["table_crc_ok"] == 0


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
