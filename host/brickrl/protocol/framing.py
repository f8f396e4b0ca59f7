"""Byte framings for links without CAN: the stream framing (serial, pty,
TCP) and frames inside LNP integrity packets (the RCX's IR). Both mirror
firmware/proto (stream.c, lnp_frame.c) and agree on tests/data vectors."""

from __future__ import annotations

import binascii
from dataclasses import dataclass, field

MAX_DATA = 64
MAX_ID = 0x7FF
SOF = 0xA5
LNP_INTEGRITY = 0xF0


def crc16(data: bytes) -> int:
    return binascii.crc_hqx(data, 0xFFFF)


def _check(can_id: int, data: bytes) -> None:
    if not 0 <= can_id <= MAX_ID:
        raise ValueError(f"frame id 0x{can_id:x} is not an 11-bit id")
    if len(data) > MAX_DATA:
        raise ValueError(f"frame of {len(data)} data bytes, at most {MAX_DATA}")


def stream_encode(can_id: int, data: bytes) -> bytes:
    _check(can_id, data)
    body = bytes([len(data), can_id >> 8, can_id & 0xFF]) + data
    return bytes([SOF]) + body + crc16(body).to_bytes(2, "big")


def lnp_payload(can_id: int, data: bytes) -> bytes:
    _check(can_id, data)
    body = bytes([can_id >> 8, can_id & 0xFF]) + data
    return body + crc16(body).to_bytes(2, "big")


def lnp_checksum(data: bytes) -> int:
    return (0xFF + sum(data)) & 0xFF


def lnp_encode(can_id: int, data: bytes) -> bytes:
    p = lnp_payload(can_id, data)
    head = bytes([LNP_INTEGRITY, len(p)]) + p
    return head + bytes([lnp_checksum(head)])


@dataclass
class Deframer:
    """Incremental parser with resynchronisation, for either framing.

    feed() returns the whole, valid frames found; a frame that fails a
    check loses only its start byte and the hunt goes on among the bytes
    already read (the C parser does the same)."""

    lnp: bool = False
    buf: bytearray = field(default_factory=bytearray)
    bad: int = 0
    junk: int = 0

    def feed(self, data: bytes) -> list[tuple[int, bytes]]:
        out: list[tuple[int, bytes]] = []
        self.buf += data
        b, pos, n = self.buf, 0, len(self.buf)
        sof = LNP_INTEGRITY if self.lnp else SOF
        head = 3 if self.lnp else 6  # bytes around the data
        while True:
            if pos < n and b[pos] != sof:  # hunt for the next start byte
                nxt = b.find(sof, pos)
                nxt = n if nxt < 0 else nxt
                self.junk += nxt - pos
                pos = nxt
            if n - pos < 2:
                break
            length = b[pos + 1]
            if self.lnp:
                bad_len = not 4 <= length <= 4 + MAX_DATA
                total = head + length
            else:
                bad_len = length > MAX_DATA or (n - pos >= 3 and b[pos + 2] > MAX_ID >> 8)
                total = head + length
            if bad_len:
                self.bad += 1
                pos += 1
                continue
            if n - pos < total:
                break
            frame = self._check(bytes(b[pos : pos + total]))
            if frame is None:
                self.bad += 1
                pos += 1  # only the start byte is lost: hunt among what follows
                continue
            out.append(frame)
            pos += total
        del b[:pos]
        return out

    def _check(self, f: bytes) -> tuple[int, bytes] | None:
        """A whole candidate frame: (id, data) if it passes its checks."""
        if self.lnp:
            p = f[2:-1]
            if lnp_checksum(f[:-1]) != f[-1] or p[0] > MAX_ID >> 8:
                return None
            if crc16(p[:-2]) != int.from_bytes(p[-2:], "big"):
                return None
            return (p[0] << 8) | p[1], p[2:-2]
        if crc16(f[1:-2]) != int.from_bytes(f[-2:], "big"):
            return None
        return (f[2] << 8) | f[3], f[4:-2]
