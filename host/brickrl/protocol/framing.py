"""Byte framings for links without CAN: the stream framing (serial, pty,
TCP) and frames inside LNP integrity packets (the RCX's IR). Both mirror
firmware/proto (stream.c, lnp_frame.c, cobs.c) and agree on the shared
vectors and on every byte stream (tests/test_framing_agree.py).

Both keep a start or end byte out of every frame's data with COBS (the
`cobs` package): the stream framing keeps 0x00 out and ends each frame
with it; an LNP payload keeps 0xF0, LNP's start byte, out. So nothing a
frame carries can be read as another frame, however a link damages it."""

from __future__ import annotations

import binascii
from dataclasses import dataclass, field

from cobs import cobs

MAX_DATA = 64
MAX_ID = 0x7FF
END = 0x00
LNP_INTEGRITY = 0xF0
STREAM_PIECE_MAX = 5 + MAX_DATA + 1  # encoded len, id, data, crc
LNP_PAYLOAD_MAX = 4 + MAX_DATA + 1


FD_LENGTHS = (12, 16, 20, 24, 32, 48, 64)  # CAN FD data lengths above 8


def fd_length(n: int) -> int:
    """The CAN FD length a frame of n data bytes goes out at: n up to 8,
    else the next of FD_LENGTHS (the brick's frame_fd_len)."""
    if n <= 8:
        return n
    for k in FD_LENGTHS:
        if n <= k:
            return k
    raise ValueError(f"{n} data bytes: a CAN FD frame holds at most {MAX_DATA}")


def is_fd_length(n: int) -> bool:
    return n <= 8 or n in FD_LENGTHS


def crc16(data: bytes) -> int:
    return binascii.crc_hqx(data, 0xFFFF)


def _check(can_id: int, data: bytes) -> None:
    if not 0 <= can_id <= MAX_ID:
        raise ValueError(f"frame id 0x{can_id:x} is not an 11-bit id")
    if len(data) > MAX_DATA:
        raise ValueError(f"frame of {len(data)} data bytes, at most {MAX_DATA}")


def _xor(data: bytes, key: int) -> bytes:
    return bytes(b ^ key for b in data) if key else data


def cobs_encode(data: bytes, avoid: int) -> bytes:
    """COBS with `avoid` kept out of the output (firmware/proto/cobs.h)."""
    return _xor(cobs.encode(data), avoid)


def cobs_decode(data: bytes, avoid: int) -> bytes | None:
    try:
        return cobs.decode(_xor(data, avoid))
    except cobs.DecodeError:
        return None


def stream_encode(can_id: int, data: bytes) -> bytes:
    _check(can_id, data)
    body = bytes([len(data), can_id >> 8, can_id & 0xFF]) + data
    return cobs_encode(body + crc16(body).to_bytes(2, "big"), END) + bytes([END])


def stream_piece(piece: bytes) -> tuple[int, bytes] | None:
    """The bytes between two 00s: (id, data) if they are a whole frame."""
    body = cobs_decode(piece, END)
    if body is None or len(body) < 5 or body[0] > MAX_DATA or len(body) != 5 + body[0]:
        return None
    if body[1] > MAX_ID >> 8 or crc16(body[:-2]) != int.from_bytes(body[-2:], "big"):
        return None
    return (body[1] << 8) | body[2], body[3:-2]


def lnp_payload(can_id: int, data: bytes) -> bytes:
    _check(can_id, data)
    body = bytes([can_id >> 8, can_id & 0xFF]) + data
    return cobs_encode(body + crc16(body).to_bytes(2, "big"), LNP_INTEGRITY)


def lnp_payload_decode(payload: bytes) -> tuple[int, bytes] | None:
    if not 5 <= len(payload) <= LNP_PAYLOAD_MAX:
        return None
    p = cobs_decode(payload, LNP_INTEGRITY)
    if p is None or len(p) < 4 or p[0] > MAX_ID >> 8 or crc16(p[:-2]) != int.from_bytes(p[-2:], "big"):
        return None
    return (p[0] << 8) | p[1], p[2:-2]


def lnp_checksum(data: bytes) -> int:
    return (0xFF + sum(data)) & 0xFF


def lnp_encode(can_id: int, data: bytes) -> bytes:
    p = lnp_payload(can_id, data)
    head = bytes([LNP_INTEGRITY, len(p)]) + p
    return head + bytes([lnp_checksum(head)])


@dataclass
class Deframer:
    """Incremental parser for either framing; `bad` counts the pieces or
    candidate packets dropped, `junk` the bytes skipped (as the C parsers
    count them: stream.c, hunt.c)."""

    lnp: bool = False
    buf: bytearray = field(default_factory=bytearray)
    bad: int = 0
    junk: int = 0
    _overlong: bool = False

    def feed(self, data: bytes) -> list[tuple[int, bytes]]:
        return self._feed_lnp(data) if self.lnp else self._feed_stream(data)

    def idle(self) -> list[tuple[int, bytes]]:
        """The line has been quiet a while (stream.c / lnp_stream.c *_idle):
        the stream's piece under way ends as if its 00 had come; an LNP
        candidate still short of the length it claims is dropped and the
        bytes behind it parsed."""
        if not self.lnp:
            return self._feed_stream(bytes([END])) if self.buf or self._overlong else []
        out: list[tuple[int, bytes]] = []
        while self.buf:
            self.bad += 1
            del self.buf[:1]
            nxt = self.buf.find(LNP_INTEGRITY)
            nxt = len(self.buf) if nxt < 0 else nxt
            self.junk += nxt
            del self.buf[:nxt]
            out += self._feed_lnp(b"")
        return out

    def _feed_stream(self, data: bytes) -> list[tuple[int, bytes]]:
        out: list[tuple[int, bytes]] = []
        *pieces, rest = bytes(data).split(bytes([END]))
        for chunk in pieces:
            self._collect(chunk)
            if self._overlong:
                self._overlong = False
            elif self.buf:
                frame = stream_piece(bytes(self.buf))
                if frame is None:
                    self.bad += 1
                    self.junk += len(self.buf)
                else:
                    out.append(frame)
            self.buf.clear()
        self._collect(rest)
        return out

    def _collect(self, chunk: bytes) -> None:
        """Bytes of a piece not yet ended: a piece longer than any frame is
        dropped at once and skipped to its 00."""
        if self._overlong:
            self.junk += len(chunk)
            return
        self.buf += chunk
        if len(self.buf) > STREAM_PIECE_MAX:
            self.bad += 1
            self.junk += len(self.buf)
            self.buf.clear()
            self._overlong = True

    def _feed_lnp(self, data: bytes) -> list[tuple[int, bytes]]:
        """LNP packets: a candidate whose length is impossible loses its start
        byte, and the hunt for the next F0 goes on among the bytes already
        read; a whole candidate that fails its checks is dropped whole, so a
        packet an attacker placed inside another's bytes is never read
        (brickOS's own receiver, a byte-at-a-time state machine, does not
        go back either)."""
        out: list[tuple[int, bytes]] = []
        self.buf += data
        b, pos, n = self.buf, 0, len(self.buf)
        while True:
            if pos < n and b[pos] != LNP_INTEGRITY:
                nxt = b.find(LNP_INTEGRITY, pos)
                nxt = n if nxt < 0 else nxt
                self.junk += nxt - pos
                pos = nxt
            if n - pos < 2:
                break
            length = b[pos + 1]
            if not 5 <= length <= LNP_PAYLOAD_MAX:
                self.bad += 1
                pos += 1
                continue
            total = 3 + length
            if n - pos < total:
                break
            f = bytes(b[pos : pos + total])
            frame = lnp_payload_decode(f[2:-1]) if lnp_checksum(f[:-1]) == f[-1] else None
            if frame is None:  # dropped whole: no packet placed inside its bytes is read
                self.bad += 1
                pos += total
                continue
            out.append(frame)
            pos += total
        del b[:pos]
        return out
