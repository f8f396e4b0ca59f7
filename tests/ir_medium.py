"""An infrared link as hostile as the real one, between two byte streams.

The RCX's IR is one half-duplex channel: every byte takes its air time at
the baud rate (11 bits at 8O1), everyone in the room hears it, the sender
included (its echo), and bytes from both ends that overlap in the air
garble each other at every receiver. `IrMedium` relays bytes between a
"host" side (a pty that a tower-side bus opens, as it would open
/dev/ttyS0) and a "brick" side (any file descriptor, e.g. the emulated
brick's pty), with:
- air time: a side's bytes go out one after another, each byte_time long,
  and reach the receivers when its last bit has;
- echo: each side hears its own bytes back (the IR tower does; a brick's
  receiver does too);
- collisions: a byte whose air time overlaps a byte of the other side
  arrives as a random byte at every receiver, both echoes included;
- damage: a share of bursts (bytes sent back to back) has one byte
  flipped, and a share is cut short (the rest of the burst never arrives).
All randomness comes from one seeded generator. It runs on the wall clock
(the brick and the host do), in one thread; `stats` counts what it did.
"""

from __future__ import annotations

import contextlib
import os
import random
import select
import threading
import time
import tty
from dataclasses import dataclass, field

# What stands for hardware (the air, a brick with a CPU of its own) keeps its
# pace whatever else the machine runs: its processes and threads are raised
# above the host's when the user may (root); the host side is never raised,
# so a loaded machine still slows the host as it would a real one.
FAVOURED = -10


def favour(tid: int = 0) -> bool:
    """Raise a process's or thread's (native id) priority; False when not allowed."""
    try:
        os.setpriority(os.PRIO_PROCESS, tid, FAVOURED)
    except (PermissionError, ProcessLookupError):
        return False
    return True


HOST, BRICK = 0, 1


@dataclass
class AirStats:
    bytes: list[int] = field(default_factory=lambda: [0, 0])  # sent by host, brick
    air: list[float] = field(default_factory=lambda: [0.0, 0.0])  # seconds on the air
    collided: int = 0  # bytes garbled by an overlap
    damaged: int = 0  # bursts with a flipped byte
    cut: int = 0  # bursts cut short


@dataclass
class _Byte:
    side: int
    value: int
    start: float
    end: float
    garbled: bool = False
    lost: bool = False


class IrMedium:
    def __init__(
        self,
        brick_fd: int,
        baud: int = 2400,
        bits: int = 11,
        damage: float = 0.0,
        cut: float = 0.0,
        seed: int = 1,
    ) -> None:
        self.byte_time = bits / baud
        self.damage, self.cut = damage, cut
        self.rng = random.Random(seed)
        self.stats = AirStats()
        master, slave = os.openpty()
        tty.setraw(slave)
        self.host_path = os.ttyname(slave)
        self._slave = slave  # kept open so the pty survives the host's close
        self._fds = [master, brick_fd]  # then each add_tower()'s
        self._towers: list[int] = []
        for fd in self._fds:
            os.set_blocking(fd, False)
        self._busy = [0.0, 0.0]  # when each side's transmitter is free again
        self._last_end = [0.0, 0.0]
        self._burst = [[0, -1, -1], [0, -1, -1]]  # per side: byte index in the burst, flip at, cut from
        self._air: list[_Byte] = []  # scheduled and not yet delivered, in start order per side
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    # -- air ---------------------------------------------------------------
    def _schedule(self, side: int, data: bytes, now: float) -> None:
        for b in data:
            start = max(now, self._busy[side])
            if start > self._last_end[side] + self.byte_time:  # a new burst: is it hit, and where?
                flip = self.rng.randrange(7) if self.rng.random() < self.damage else -1
                cut = self.rng.randrange(1, 7) if self.rng.random() < self.cut else -1
                self._burst[side] = [0, flip, cut]
                self.stats.damaged += flip >= 0
                self.stats.cut += cut >= 0
            k, flip, cut = self._burst[side]
            byte = _Byte(
                side, b ^ (1 << self.rng.randrange(8)) if k == flip else b, start, start + self.byte_time
            )
            byte.lost = 0 <= cut <= k
            self._burst[side][0] = k + 1
            self._busy[side] = self._last_end[side] = byte.end
            self.stats.bytes[side] += 1
            self.stats.air[side] += self.byte_time
            self._air.append(byte)

    def _deliver(self, now: float) -> None:
        due = [b for b in self._air if b.end <= now]
        if not due:
            return
        self._air = [b for b in self._air if b.end > now]
        out: list[bytearray] = [bytearray() for _ in self._fds]
        for b in due:
            other = [
                o for o in (*due, *self._air) if o.side != b.side and o.start < b.end and b.start < o.end
            ]
            if other and not b.garbled:
                b.garbled = True
                self.stats.collided += 1
            if b.lost:
                continue
            value = self.rng.randrange(256) if b.garbled else b.value
            for heard in out:  # everyone hears it, the sender too
                heard.append(value)
        for side in range(len(out)):
            if out[side]:
                with contextlib.suppress(BlockingIOError, OSError):
                    os.write(self._fds[side], bytes(out[side]))

    def _run(self) -> None:
        favour(threading.get_native_id())
        while not self._stop.is_set():
            now = time.monotonic()
            nxt = min((b.end for b in self._air), default=now + 0.01)
            try:
                ready, _, _ = select.select(self._fds, [], [], max(0.0, min(0.01, nxt - now)))
            except (OSError, ValueError):
                return
            now = time.monotonic()
            for side, fd in enumerate(list(self._fds)):
                if fd in ready:
                    try:
                        data = os.read(fd, 4096)
                    except (BlockingIOError, OSError):
                        data = b""
                    if data:
                        self._schedule(side, data, now)
            self._deliver(time.monotonic())

    def add_tower(self) -> str:
        """Another tower in the room (a second host, an outsider): a pty of
        its own, whose bytes take the air like the others', collide with
        them and are heard by all; its path, to open as the host's is."""
        master, slave = os.openpty()
        tty.setraw(slave)
        os.set_blocking(master, False)
        self._towers.append(slave)
        for per_side in (self._busy, self._last_end, self.stats.bytes, self.stats.air):
            per_side.append(0)
        self._burst.append([0, -1, -1])
        self._fds.append(master)  # last: the relay thread reads it from now on
        return os.ttyname(slave)

    def air_share(self, seconds: float) -> tuple[float, float]:
        """Share of `seconds` each side spent transmitting."""
        return self.stats.air[HOST] / seconds, self.stats.air[BRICK] / seconds

    def close(self) -> None:
        self._stop.set()
        self._thread.join(1)
        for fd in (self._fds[0], self._slave, *self._fds[2:], *self._towers):
            with contextlib.suppress(OSError):
                os.close(fd)

    def __enter__(self) -> IrMedium:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
