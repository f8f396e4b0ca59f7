"""Speaking for a C brick's paired host in raw-frame tests: the brick's
frames taken one by one with their trailers checked (CBrick.tx_frames
cannot take an unbound frame: Telemetry, Status, Sensors and Error come
back from it with their trailers, counted in bad_tags)."""

from __future__ import annotations

import ctypes

from brickrl.protocol import auth, defs
from brickrl.protocol.cbrick import CBrick

KEY = bytes(range(0x40, 0x50))  # the pairing key the tests' bricks start with
UNASKED = {defs.frame_id(n) for n in ("Telemetry", "Status", "Sensors", "Error")}


def isotp(can_id: int) -> bool:
    """ISO-TP's own frames: not signed one by one (their transfer is)."""
    return any(base <= can_id < base + 256 for base in (defs.TO_BRICK_BASE, defs.TO_HOST_BASE))


def raw_frames(brick: CBrick) -> list[tuple[int, bytes]]:
    """What the brick sends, as it sends it: trailers and all."""
    out, cid, buf = [], ctypes.c_uint(), ctypes.create_string_buffer(64)
    while (n := brick.so.bs_tx_frame(ctypes.byref(cid), buf)) >= 0:
        out.append((cid.value, buf.raw[:n]))
    return out


def opened(host: auth.HostAuth, can_id: int, data: bytes, unbound_replies: bool = False) -> bytes | None:
    """A brick frame's body when its tag is the brick's under host's key,
    bound to nothing (the unasked kinds) or to a frame host sent (the
    others; or to nothing, with unbound_replies: the answers to frames too
    short to hold a trailer), and its counter above the brick's last one
    (which it becomes); None otherwise."""
    binds = [auth.UNBOUND] if can_id in UNASKED else host.asked_all()
    if unbound_replies:
        binds = [*binds, auth.UNBOUND]
    got = auth.open_frame(host.key, auth.TO_HOST, can_id, data, binds)
    if got is None:
        return None
    body, counter, _ = got
    if host.brick_counter is not None and counter <= host.brick_counter:
        return None
    host.brick_counter = counter
    return body


def tx_frames(brick: CBrick, unbound_replies: bool = False) -> list[tuple[int, bytes]]:
    """The brick's frames without their trailers, each one checked as the
    paired host checks it (CBrick(host_key=...)): a frame that fails fails
    the test."""
    assert brick.host is not None, "a brick of the test's host: CBrick(..., host_key=KEY)"
    out = []
    for can_id, data in raw_frames(brick):
        if isotp(can_id) or can_id in (defs.frame_id("DownChunk"), defs.frame_id("XferState")):
            out.append(
                (can_id, data)
            )  # not signed: their transfer is (a dump's chunks, an upload's progress)
            continue
        body = opened(brick.host, can_id, data, unbound_replies)
        assert body is not None, f"frame {can_id:#x} {data.hex()}: not signed by the brick for this host"
        out.append((can_id, body))
    return out
