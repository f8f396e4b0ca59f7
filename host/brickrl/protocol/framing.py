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
        sof = LNP_INTEGRITY if self.lnp else SOF
        for b in data:
            if not self.buf and b != sof:
                self.junk += 1
                continue
            self.buf.append(b)
            self._parse(out, sof)
        return out

    def _resync(self, sof: int) -> None:
        self.bad += 1
        i = self.buf.find(bytes([sof]), 1)
        del self.buf[: i if i > 0 else len(self.buf)]

    def _parse(self, out: list[tuple[int, bytes]], sof: int) -> None:
        b = self.buf
        while len(b) >= 2:
            if self.lnp:
                n = b[1]
                if not 4 <= n <= 4 + MAX_DATA:
                    self._resync(sof)
                    continue
                total = 3 + n
                if len(b) < total:
                    return
                p = bytes(b[2 : 2 + n])
                ok = lnp_checksum(bytes(b[: 2 + n])) == b[2 + n] and p[0] <= MAX_ID >> 8
                ok = ok and crc16(p[:-2]) == int.from_bytes(p[-2:], "big")
                frame = ((p[0] << 8) | p[1], p[2:-2])
            else:
                n = b[1]
                if n > MAX_DATA or (len(b) >= 3 and b[2] > MAX_ID >> 8):
                    self._resync(sof)
                    continue
                total = 6 + n
                if len(b) < total:
                    return
                ok = crc16(bytes(b[1 : 4 + n])) == int.from_bytes(b[4 + n : 6 + n], "big")
                frame = ((b[2] << 8) | b[3], bytes(b[4 : 4 + n]))
            if not ok:
                self._resync(sof)
                continue
            del b[:total]
            out.append(frame)
