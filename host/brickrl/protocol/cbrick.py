"""The C brick (firmware app + protocol, built as build/host/libbrick.so)
in this process, attached to a python-can bus or a byte stream by a pump
thread: what the tests talk to through the real host code."""

from __future__ import annotations

import ctypes
import os
import random
import shutil
import tempfile
import threading
import time
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path

import can

from brickrl.paths import host_binary

from . import defs
from .auth import TRAILER, UNBOUND, HostAuth
from .framing import fd_length


def _isotp(can_id: int) -> bool:
    """ISO-TP's own frames, which are not signed (their transfer is)."""
    return (
        defs.TO_BRICK_BASE <= can_id < defs.TO_BRICK_BASE + 256
        or defs.TO_HOST_BASE <= can_id < defs.TO_HOST_BASE + 256
    )


@lru_cache(maxsize=8)
def lib(copy: int = 0) -> ctypes.CDLL:
    """The brick library; copy n > 0 loads a copy of it, a second brick
    with statics of its own (two bricks on one bus in one process)."""
    path = host_binary("libbrick.so")
    if copy:
        dup = Path(tempfile.gettempdir()) / f"brickrl-libbrick-{os.getpid()}-{copy}.so"
        shutil.copyfile(path, dup)
        path = dup
    so = ctypes.CDLL(str(path))
    c_uint, c_buf = ctypes.c_uint, ctypes.c_char_p
    so.bs_init.argtypes = [c_uint, c_uint, c_uint, c_uint]
    so.bs_set_time.argtypes = [ctypes.c_ulong]
    so.bs_set_sense.argtypes = [c_uint] * 4
    so.bs_rx_frame.argtypes = [c_uint, c_buf, c_uint]
    so.bs_tx_frame.argtypes = [ctypes.POINTER(c_uint), ctypes.c_void_p]
    so.bs_stream_feed.argtypes = [c_buf, c_uint]
    so.bs_lnp_feed.argtypes = [c_buf, c_uint]
    so.bs_take.argtypes = [ctypes.c_void_p, c_uint, ctypes.c_int]
    so.bs_take.restype = c_uint
    so.bs_table.argtypes = [ctypes.c_void_p]
    so.bs_table_size.restype = c_uint
    so.bs_steps.restype = ctypes.c_ulong
    so.bs_params.argtypes = [ctypes.c_void_p]
    so.bs_store.argtypes = [ctypes.POINTER(c_uint)]
    so.bs_store.restype = ctypes.POINTER(ctypes.c_ubyte)
    so.bs_store_load.argtypes = [c_buf, c_uint]
    so.bs_set_telemetry_every.argtypes = [c_uint]
    so.bs_txq_size.restype = c_uint
    so.bs_tx_spare.restype = c_uint
    so.bs_builtin_key.argtypes = [c_buf]
    so.bs_set_pair_open.argtypes = [c_uint]
    so.bs_pair_code.restype = ctypes.c_ulong
    so.bs_give_entropy.argtypes = [c_buf, c_uint]
    so.bs_rx_counter.restype = ctypes.c_ulong
    so.bs_tx_counter.restype = ctypes.c_ulong
    return so


class CBrick:
    """The one C brick of libbrick.so (it keeps its state in statics)."""

    def __init__(
        self,
        node: int = 1,
        frame_len: int = 8,
        seed: int = 1,
        pad: bool = False,
        keep_store: bool = False,
        copy: int = 0,
        key: bytes | None = None,
        host_key: bytes | None = None,
    ) -> None:
        """key: the pairing key built into the program (taken when the store
        holds no pairing); None: a brick that must be paired first.
        host_key: the test speaks for the brick's paired host (and key
        defaults to it): rx_frame signs what it is given, tx_frames checks
        each frame's trailer (bound to what was sent, or unasked) and
        returns it without; bad_tags counts the frames that failed."""
        self.host = HostAuth(host_key) if host_key is not None else None
        self.bad_tags = 0
        key = host_key if key is None else key
        self.so = lib(copy)
        self.t0 = time.monotonic()
        if not keep_store:  # a new brick, not one restarted with its memory
            self.so.bs_store_clear()
        self.store_ok = self.so.bs_init(node, frame_len, int(pad), seed) == 1
        if key is not None:
            if len(key) != 16:
                raise ValueError(f"a pairing key is 16 bytes, not {len(key)}")
            self.so.bs_builtin_key(key)
        self.lock = threading.Lock()

    def hand_on(self, held: bool = True) -> None:
        """A hand on the brick (the emulator's --pair-open): Pair is taken."""
        with self.lock:
            self.so.bs_set_pair_open(int(held))

    def paired(self) -> bool:
        return bool(self.so.bs_paired())

    def pair_code(self) -> int | None:
        """The code the brick shows for pairing, None when it shows none."""
        with self.lock:
            code = int(self.so.bs_pair_code())
        return None if code == 0xFFFFFFFF else code

    def give_entropy(self, data: bytes) -> None:
        """The brick's next random bytes for pairing (shared vectors); the
        kernel's after them."""
        with self.lock:
            self.so.bs_give_entropy(data, len(data))

    def counters(self) -> tuple[int, int]:
        """The highest host counter the brick took, and its own last one."""
        return int(self.so.bs_rx_counter()), int(self.so.bs_tx_counter())

    def errors(self) -> int:
        """What the brick's Status reports: commands refused since it started (mod 256)."""
        return int(self.so.bs_errors())

    def now(self) -> None:
        self.so.bs_set_time(int((time.monotonic() - self.t0) * 1000))

    def telemetry_every(self, steps: int) -> None:
        """Telemetry every `steps` control steps (0: none) instead of the
        DBC's TelemetryEverySteps, as the emulator's --telemetry-every."""
        self.so.bs_set_telemetry_every(steps)

    def rx_frame(self, can_id: int, data: bytes, pad: bool = True) -> None:
        """A frame from the host, signed with host_key if there is one and,
        as every host does, padded to a CAN FD length with 0 (before the
        trailer when signed); pad=False: the bytes exactly as given."""
        signed = self.host is not None and not _isotp(can_id)
        if pad and not _isotp(can_id):
            t = TRAILER if signed else 0
            data = data + bytes(fd_length(len(data) + t) - t - len(data))
        if signed:
            assert self.host is not None
            data = self.host.sign(can_id, data)
        self.so.bs_rx_frame(can_id, data, len(data))

    def tx_frames(self) -> list[tuple[int, bytes]]:
        out, cid, buf = [], ctypes.c_uint(), ctypes.create_string_buffer(64)
        while (n := self.so.bs_tx_frame(ctypes.byref(cid), buf)) >= 0:
            out.append((cid.value, self._checked(cid.value, buf.raw[:n])))
        return out

    def _checked(self, can_id: int, data: bytes) -> bytes:
        if (
            self.host is None
            or _isotp(can_id)
            or can_id in (defs.frame_id("DownChunk"), defs.frame_id("XferState"))
        ):
            return data  # not signed: their transfer is (the dump's chunks, the upload's progress)
        body = self.host.accept(can_id, data, [UNBOUND, *self.host.asked_all()], ordered=False)
        if body is None:
            self.bad_tags += 1
            return data
        return body

    def feed(self, data: bytes, lnp: bool) -> None:
        (self.so.bs_lnp_feed if lnp else self.so.bs_stream_feed)(data, len(data))

    def take(self, lnp: bool) -> bytes:
        buf = ctypes.create_string_buffer(4096)
        n = self.so.bs_take(buf, 4096, int(lnp))
        return buf.raw[:n]

    def table(self) -> bytes:
        """The live table, of the current task's shape."""
        buf = ctypes.create_string_buffer(self.so.bs_table_size())
        self.so.bs_table(buf)
        return buf.raw

    def task(self) -> int:
        return int(self.so.bs_task())

    def greedy(self) -> bool:
        return bool(self.so.bs_greedy())

    def params(self) -> bytes:
        buf = ctypes.create_string_buffer(5)
        self.so.bs_params(buf)
        return buf.raw

    def store(self) -> bytes:
        n = ctypes.c_uint()
        p = self.so.bs_store(ctypes.byref(n))
        return bytes(p[: n.value])


class _Pump(threading.Thread):
    def __init__(self, brick: CBrick, step: Callable[[], bool]) -> None:
        super().__init__(daemon=True)
        self.brick, self._step, self._halt = brick, step, threading.Event()

    def run(self) -> None:
        while not self._halt.is_set():
            with self.brick.lock:
                self.brick.now()
                busy = self._step()
                self.brick.so.bs_poll()
            if not busy:
                time.sleep(0.0005)

    def stop(self) -> None:
        self._halt.set()
        self.join(2)


def attach_bus(brick: CBrick, bus: can.BusABC) -> _Pump:
    """Shuttle frames between a python-can bus and the C brick."""

    def step() -> bool:
        busy = False
        while (msg := bus.recv(0)) is not None:
            brick.rx_frame(msg.arbitration_id, bytes(msg.data))
            busy = True
        for can_id, data in brick.tx_frames():
            bus.send(can.Message(arbitration_id=can_id, data=data, is_extended_id=False, is_fd=len(data) > 8))
            busy = True
        return busy

    pump = _Pump(brick, step)
    pump.start()
    return pump


class Faults:
    """Seeded byte damage on a link: drop, flip or duplicate at `rate`."""

    def __init__(self, rate: float, seed: int) -> None:
        self.rate, self.rng = rate, random.Random(seed)

    def __call__(self, data: bytes) -> bytes:
        if not self.rate:
            return data
        out = bytearray()
        for b in data:
            r = self.rng.random()
            if r < self.rate / 3:
                continue
            if r < 2 * self.rate / 3:
                b ^= 1 << self.rng.randrange(8)
            elif r < self.rate:
                out.append(b)
            out.append(b)
        return bytes(out)


def attach_fd(
    brick: CBrick,
    fd: int,
    lnp: bool,
    echo: bool = False,
    faults: Callable[[bytes], bytes] | None = None,
    counters: dict[str, int] | None = None,
) -> _Pump:
    """Serve the brick on a file descriptor (a pty master, a socket).
    faults damages bytes both ways; counters gets the bytes each side sent."""
    os.set_blocking(fd, False)
    damage = faults or (lambda d: d)
    count = counters if counters is not None else {"host_bytes": 0, "brick_bytes": 0}

    last = [time.monotonic()]

    def step() -> bool:
        busy = False
        try:
            data = os.read(fd, 4096)
        except BlockingIOError:
            data = b""
        if not data and time.monotonic() - last[0] > 0.02:
            brick.so.bs_idle()  # the host went quiet: the parsers end what they hold
            last[0] = float("inf")
        if data:
            last[0] = time.monotonic()
            busy = True
            count["host_bytes"] = count.get("host_bytes", 0) + len(data)
            if echo:  # the IR tower repeats what the host says
                os.write(fd, data)
            brick.feed(damage(data), lnp)
        out = brick.take(lnp)
        if out:
            count["brick_bytes"] = count.get("brick_bytes", 0) + len(out)
            try:
                os.write(fd, damage(out))
            except BrokenPipeError:  # the host end closed first: nobody is listening
                return False
            busy = True
        return busy

    pump = _Pump(brick, step)
    pump.start()
    return pump
