"""`make bench` (protocol part): wire bytes and time per 216-byte table dump
on each transport, from the frames the real brick code produced."""

from __future__ import annotations

import time

import can

from brickrl.protocol import defs
from brickrl.protocol.framing import lnp_encode, stream_encode
from brickrl.protocol.loopback import open_link

IR_BYTES_PER_S = 2400 / 11  # 8 data bits, odd parity, start and stop: 218 B/s
CAN_BPS = 500_000
CAN_FD_DATA_BPS = 2_000_000


class Collect(can.Listener):
    def __init__(self) -> None:
        self.frames: list[tuple[int, int]] = []

    def on_message_received(self, msg: can.Message) -> None:
        self.frames.append((msg.arbitration_id, len(msg.data)))


def can_bits(n: int, fd: bool) -> tuple[float, float]:
    """(bits at the arbitration rate, bits at the data rate) of one frame,
    without stuff bits (which add up to about a fifth)."""
    if not fd:
        return 47 + 8 * n, 0
    crc = 17 if n <= 16 else 21
    return 30, 8 * n + crc + 10


def dump_frames(kind: str, tries: int = 5) -> list[tuple[int, int]]:
    """The frames of one dump that needed no retry: a request the client
    sent again (a busy machine can delay the emulator past its timeout)
    is the machine's cost, not the protocol's, so that dump is measured
    again."""
    # ISO-TP on CAN; chunked transfers (XferBegin, its Ack, DownChunk) on byte links
    requests = {defs.frame_id("Control"), defs.frame_id("XferBegin")}
    ours = requests | {defs.TO_BRICK_BASE + 1, defs.TO_HOST_BASE + 1, defs.frame_id("DownChunk")}
    ours |= {defs.frame_id("Ack"), defs.frame_id("XferResend")}
    for _ in range(tries):
        log = Collect()
        with open_link(kind, log=log, timeout=3.0) as link:
            link.client.ping()
            time.sleep(0.05)
            log.frames.clear()
            dump = link.client.dump_table()
            assert dump.table == link.brick.table()
        frames = [f for f in log.frames if f[0] in ours]
        if sum(f[0] in requests for f in frames) == 1 and defs.frame_id("XferResend") not in dict(frames):
            return frames
    raise SystemExit(f"{kind}: every one of {tries} dumps needed a retry")


def rows() -> list[list[str]]:
    out = []
    table_ir = 216 / IR_BYTES_PER_S
    for kind, label in [
        ("lnp-fd", "RCX IR, LNP, 64-byte frames"),
        ("lnp", "RCX IR, LNP, 8-byte frames"),
        ("pty-fd", "serial/pty/TCP stream, 64-byte"),
        ("pty", "serial/pty stream, 8-byte"),
        ("vcan", "CAN 2.0 (virtual bus)"),
        ("vcan-fd", "CAN FD (virtual bus)"),
    ]:
        frames = dump_frames(kind)
        transfer = [f for f in frames if f[0] not in (defs.frame_id("Control"), defs.frame_id("XferBegin"))]
        transfer = [f for f in transfer if f[0] != defs.frame_id("Ack")]
        data = sum(n for _, n in frames)
        if kind.startswith(("lnp", "pty")):
            enc = lnp_encode if kind.startswith("lnp") else stream_encode
            wire = sum(len(enc(i, bytes(n))) for i, n in frames)  # each frame as the link's encoder sends it
            wire_t = sum(len(enc(i, bytes(n))) for i, n in transfer)
            secs, secs_t = wire / IR_BYTES_PER_S, wire_t / IR_BYTES_PER_S
            out.append(
                [
                    label,
                    str(len(frames)),
                    str(data),
                    str(wire),
                    f"{secs:.2f} s at 2400 8O1",
                    f"{secs / table_ir:.2f} (transfer alone {secs_t / table_ir:.2f})",
                ]
            )
        else:
            fd = kind.endswith("fd")
            bits = [can_bits(n, fd) for _, n in frames]
            secs = sum(a / CAN_BPS + d / CAN_FD_DATA_BPS for a, d in bits)
            raw = 216 * 8 / (CAN_FD_DATA_BPS if fd else CAN_BPS)
            rate = "500k/2M" if fd else "500 kbit/s"
            out.append(
                [
                    label,
                    str(len(frames)),
                    str(data),
                    f"{sum(a + d for a, d in bits) / 8:.0f}",
                    f"{secs * 1000:.2f} ms at {rate}",
                    f"{secs / raw:.2f}",
                ]
            )
    return out


HEAD = ["transport", "frames", "data bytes", "wire bytes", "time per dump", "x the wire's time for 216 B"]
