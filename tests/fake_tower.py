"""A fake IR tower with a fake RCX behind it, on a pty, for the flash tests:
it echoes what the host sends (as the tower does) and answers brickOS's
program loader (LNP addressing packets) as a brick would, or stays silent,
or garbles its answers."""

from __future__ import annotations

import contextlib
import os
import threading
import tty
from collections.abc import Iterator
from dataclasses import dataclass, field

CMD_ACK, CMD_CREATE, CMD_DATA = 0, 2, 4


def _chk(b: bytes) -> int:
    return (0xFF + sum(b)) & 0xFF


@dataclass
class FakeTower:
    mode: str  # "rcx", "silent" (no tower), "tower-only" (echo, no brick), "garbled"
    commands: list[int] = field(default_factory=list)
    data_bytes: int = 0

    def serve(self, master: int, stop: threading.Event) -> None:
        buf = bytearray()
        os.set_blocking(master, False)
        while not stop.is_set():
            try:
                d = os.read(master, 4096)
            except BlockingIOError:
                stop.wait(0.002)
                continue
            except OSError:
                return
            if self.mode == "silent":
                continue
            os.write(master, d)  # the tower's echo
            if self.mode == "tower-only":
                continue
            buf += d
            self._answer(master, buf)

    def _answer(self, master: int, buf: bytearray) -> None:
        while True:
            i = buf.find(b"\xf1")
            if i < 0:
                buf.clear()
                return
            del buf[:i]
            if len(buf) < 2 or len(buf) < 3 + buf[1]:
                return
            pkt = bytes(buf[: 3 + buf[1]])
            del buf[: 3 + buf[1]]
            if _chk(pkt[:-1]) != pkt[-1]:
                continue
            dest, src, data = pkt[2], pkt[3], pkt[4:-1]
            self.commands.append(data[0])
            if data[0] == CMD_DATA:
                self.data_bytes += len(data) - 4
            reply = bytes([CMD_ACK, data[1] if len(data) > 1 else 0])
            if data[0] == CMD_CREATE:
                reply += bytes([0xB0, 0x00, 0, 0, 0, 0])  # where the program goes
            out = bytes([0xF1, len(reply) + 2, src, dest]) + reply
            last = _chk(out)
            if self.mode == "garbled":
                last ^= 0x55
            os.write(master, out + bytes([last]))


@contextlib.contextmanager
def fake_tower(mode: str) -> Iterator[tuple[str, FakeTower]]:
    master, slave = os.openpty()
    tty.setraw(slave)
    fake = FakeTower(mode)
    stop = threading.Event()
    t = threading.Thread(target=fake.serve, args=(master, stop), daemon=True)
    t.start()
    try:
        yield os.ttyname(slave), fake
    finally:
        stop.set()
        t.join(2)
        os.close(slave)
        os.close(master)
