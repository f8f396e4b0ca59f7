"""A fake IR tower with a fake RCX behind it, on a pty, for the flash tests:
it echoes what the host sends (as the tower does) and answers brickOS's
program loader (LNP addressing packets) as a brick would, or stays silent,
or garbles its answers; or it is a brick with no brickOS yet, whose ROM
takes a firmware download (firmdl3's slow mode, and its fast mode once the
fast-download stub is in) and then runs brickOS."""

from __future__ import annotations

import contextlib
import os
import termios
import threading
import tty
from collections.abc import Iterator
from dataclasses import dataclass, field

CMD_ACK, CMD_CREATE, CMD_DATA, CMD_RUN = 0, 2, 4, 5
# RCX ROM opcodes (toggle bit 0x08 masked): payload bytes after the opcode
ROM_ALIVE, ROM_DELETE, ROM_START, ROM_TRANSFER, ROM_UNLOCK = 0x10, 0x65, 0x75, 0x45, 0xA5
ROM_ARGS = {ROM_ALIVE: 0, ROM_DELETE: 5, ROM_START: 5, ROM_UNLOCK: 5}
UNLOCK_REPLY = b"Just a bit off the block!"


def _chk(b: bytes) -> int:
    return (0xFF + sum(b)) & 0xFF


@dataclass
class FakeTower:
    mode: str  # "rcx", "silent" (no tower), "tower-only" (echo, no brick), "garbled", "rom", "rom-garbled"
    commands: list[int] = field(default_factory=list)
    data_bytes: int = 0
    rom_commands: list[tuple[str, int]] = field(default_factory=list)  # (speed, opcode)
    firmware_bytes: int = 0
    fast_stub: bool = False  # firmdl3's fast-download stub is running
    brickos: bool = False  # a firmware download completed

    def __post_init__(self) -> None:
        self.brickos = not self.mode.startswith("rom")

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
            if self.brickos:
                self._answer(master, buf)
            else:
                fast = termios.tcgetattr(master)[4] == termios.B4800
                self._rom(master, buf, fast)

    def _rom(self, master: int, buf: bytearray, fast: bool) -> None:
        """The RCX ROM (slow: 55 FF 00, each byte and its complement, sum
        and its complement) or the fast stub (FF, bytes, sum)."""
        while True:
            head = b"\xff" if fast else b"\x55\xff\x00"
            i = buf.find(head)
            if i < 0:
                del buf[: max(0, len(buf) - len(head) + 1)]
                return
            del buf[:i]
            body = bytes(buf[len(head) :])
            if not fast:
                if len(body) % 2:
                    body = body[:-1]
                if any(body[k] ^ body[k + 1] != 0xFF for k in range(0, len(body), 2)):
                    del buf[:1]  # a bad complement: not a message
                    continue
                body = body[::2]
            if not body:
                return
            op = body[0] & ~0x08
            if op == ROM_TRANSFER:
                if len(body) < 5:
                    return
                n = 5 + (body[3] | body[4] << 8) + 1
            elif op in ROM_ARGS:
                n = 1 + ROM_ARGS[op]
            else:
                del buf[:1]
                continue
            if len(body) < n + 1:
                return
            del buf[: len(head) + (n + 1) * (1 if fast else 2)]
            payload = body[:n]
            if body[n] != sum(payload) & 0xFF or (fast and not self.fast_stub):
                continue  # the ROM hears no 4800 baud, and no bad sum
            self.rom_commands.append(("fast" if fast else "slow", op))
            reply = bytes([~body[0] & 0xFF])
            if op == ROM_START:
                self.firmware_bytes = 0
                reply += b"\x00"
            elif op == ROM_TRANSFER:
                block = payload[5:-1]
                self.firmware_bytes += len(block)
                reply += b"\x00" if sum(block) & 0xFF == payload[-1] else b"\x03"
            elif op == ROM_UNLOCK:
                reply += UNLOCK_REPLY
                # a small image is firmdl3's fast stub; a big one, brickOS
                if self.firmware_bytes > 4096:
                    self.brickos = True
                elif not fast:
                    self.fast_stub = True
            out = self._rom_reply(reply, fast)
            if self.mode == "rom-garbled" and op == ROM_TRANSFER:
                out = out[:-1] + bytes([out[-1] ^ 0x5A])  # the ROM's answers to data arrive damaged
            os.write(master, out)

    @staticmethod
    def _rom_reply(payload: bytes, fast: bool) -> bytes:
        out = b"\x55\xff\x00"
        if fast:
            return out + payload + bytes([sum(payload) & 0xFF])
        for b in [*payload, sum(payload) & 0xFF]:
            out += bytes([b, ~b & 0xFF])
        return out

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
