"""Signed frames: the host's half of the pairing (firmware/app/auth.c is the
brick's; protocol/README.md, "Pairing and signed frames").

A paired brick and its host share a 16-byte key. Every frame either sends
ends in an AuthTrailer (DBC): a counter, above every counter that sender
used before, and a tag, the first AuthTagBytes of Chaskey-12 under the key
over direction, frame id, the frame's bytes before the trailer, counter
and bind. bind is the tag of the host frame a brick answer answers (so a
host takes only answers to what it asked) and zeros otherwise.
"""

from __future__ import annotations

import contextlib
import os
import re
import secrets
import stat
import threading
from collections import deque
from pathlib import Path

from . import defs
from .mac import KEY_BYTES, MacKey

TRAILER = defs.db().get_message_by_name("AuthTrailer").length
TAG = defs.attr("AuthTagBytes")
TO_BRICK, TO_HOST = 0, 1
UNBOUND = bytes(TAG)
_MAX_COUNTER = 0xFFFFFFFF - defs.attr("CounterFloorStep")  # the brick refuses counters above this


def tag(
    key: MacKey, direction: int, frame_id: int, body: bytes, counter: int, bind: bytes = UNBOUND
) -> bytes:
    msg = bytes([direction]) + frame_id.to_bytes(2, "little") + body + counter.to_bytes(4, "little") + bind
    return key.tag(msg)[:TAG]


def seal(
    key: MacKey, direction: int, frame_id: int, body: bytes, counter: int, bind: bytes = UNBOUND
) -> bytes:
    """body followed by its trailer."""
    return body + counter.to_bytes(4, "little") + tag(key, direction, frame_id, body, counter, bind)


def open_frame(
    key: MacKey,
    direction: int,
    frame_id: int,
    data: bytes,
    binds: list[bytes] | tuple[bytes, ...] = (UNBOUND,),
) -> tuple[bytes, int, bytes] | None:
    """(body, counter, the bind it matched) when data's trailer holds a tag
    that matches under one of binds; None otherwise."""
    if len(data) < TRAILER + 1:
        return None
    body, counter, got = data[:-TRAILER], int.from_bytes(data[-TRAILER:-TAG], "little"), data[-TAG:]
    for bind in binds:
        if secrets.compare_digest(tag(key, direction, frame_id, body, counter, bind), got):
            return body, counter, bind
    return None


def parse_key(text: str) -> bytes:
    """32 hex digits (what `brickrl pair` writes and brick_emu --key-file reads)."""
    hexed = text.strip()
    if not re.fullmatch(r"[0-9a-fA-F]{32}", hexed):
        raise ValueError("a pairing key is 32 hex digits (16 bytes)")
    return bytes.fromhex(hexed)


def _regular(path: Path, follow: bool = True) -> bool | None:
    """True: a regular file; None: nothing there; False: anything else (a
    FIFO or a device would hang a read, a link is not ours to write through)."""
    try:
        st = os.stat(path) if follow else os.lstat(path)
    except FileNotFoundError:
        return None
    return stat.S_ISREG(st.st_mode)


def read_key(path: Path) -> bytes:
    if _regular(path) is False:
        raise ValueError(f"key file {path}: not a regular file")
    try:
        text = path.read_text()
    except OSError as e:
        raise ValueError(f"key file {path}: {e.strerror or e}") from None
    try:
        return parse_key(text)
    except ValueError as e:
        raise ValueError(f"key file {path}: {e}") from None


def write_key(path: Path, key: bytes) -> None:
    """Written to a new file beside it (created, never opened through a
    link: O_EXCL, O_NOFOLLOW), readable by its owner only, synced, then
    renamed over it: a crash never leaves half a key, nothing else on the
    machine reads it, and a planted link receives nothing."""
    if len(key) != KEY_BYTES:
        raise ValueError(f"a pairing key is {KEY_BYTES} bytes, not {len(key)}")
    if _regular(path, follow=False) is False:
        raise ValueError(f"key file {path}: not a regular file (a link, a FIFO or a device): not written")
    path.parent.mkdir(parents=True, exist_ok=True)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0)
    for _ in range(8):
        tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
        try:
            fd = os.open(tmp, flags, 0o600)
            break
        except FileExistsError:
            continue
    else:
        raise ValueError(f"key file {path}: no new temporary file beside it")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(key.hex() + "\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    with contextlib.suppress(OSError):  # the rename itself, on disk
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)


def new_key() -> bytes:
    """A fresh key from the operating system's generator: a secret, not a
    simulation's choice, so no seed."""
    return secrets.token_bytes(KEY_BYTES)


# Tags kept per frame id: a transfer's late answer may be bound to any copy
# of its last few attempts (chunked.MOST_COPIES copies each).
ASKED_KEPT = 48


class HostAuth:
    """The host's side of one pairing: the key, the host's counter and the
    brick's, and the tags of what the host asked lately (what the brick's
    answers may be bound to), per frame id."""

    def __init__(self, key: bytes) -> None:
        self.key = MacKey(key)
        self.counter = 0  # the last one used; raised past the brick's (Pong.counter) before use
        self.brick_counter: int | None = None  # the brick's last, once an answer proved it fresh
        self.synced = False
        self._lock = threading.Lock()
        self._asked: dict[int, deque[bytes]] = {}

    def next_counter(self) -> int:
        with self._lock:
            if self.counter >= _MAX_COUNTER:
                raise ValueError("the pairing's counter is used up: pair the brick again with a new key")
            self.counter += 1
            return self.counter

    def raise_to(self, brick_seen: int) -> None:
        """The brick took counters up to brick_seen: go on above it."""
        with self._lock:
            self.counter = max(self.counter, brick_seen)
            self.synced = True

    def sign(self, frame_id: int, body: bytes, counter: int | None = None) -> bytes:
        """body signed with the next counter (or counter: a Ping's nonce),
        its tag remembered under frame_id (what the answers are bound to)."""
        ctr = self.next_counter() if counter is None else counter
        data = seal(self.key, TO_BRICK, frame_id, body, ctr)
        with self._lock:
            self._asked.setdefault(frame_id, deque(maxlen=ASKED_KEPT)).append(data[-TAG:])
        return data

    def asked(self, *frame_ids: int) -> list[bytes]:
        """The tags of the frames of these ids sent lately, newest first."""
        with self._lock:
            out: list[bytes] = []
            for i in frame_ids:
                out += reversed(self._asked.get(i, ()))
            return out

    def asked_all(self) -> list[bytes]:
        with self._lock:
            return [t for q in self._asked.values() for t in q]

    def accept(self, frame_id: int, data: bytes, binds: list[bytes], ordered: bool = True) -> bytes | None:
        """A brick frame's body when its tag matches under one of binds and
        its counter is above the brick's last (the first answer bound to a
        fresh request sets that); None for anything else. An unbound frame
        (binds == [UNBOUND]) is taken only once the brick's counter is known.
        ordered=False: no counter check (a table transfer, signed before
        the frames that carried it, is fresh by its binding alone)."""
        got = open_frame(self.key, TO_HOST, frame_id, data, binds)
        if got is None:
            return None
        body, counter, bind = got
        if not ordered:  # fresh by its binding (the caller gives no UNBOUND), or unchecked
            return body
        with self._lock:
            if self.brick_counter is None:
                if bind == UNBOUND:
                    return None  # could be a recording: nothing fresh has been seen yet
            elif counter <= self.brick_counter:
                return None  # a replay or a copy
            self.brick_counter = counter
        return body


def nonce() -> int:
    """A Ping's counter: never checked by the brick, it makes the Pong's
    binding fresh, so a recorded Pong cannot answer this Ping."""
    return secrets.randbits(32)
