"""A C brick (libbrick.so) on a chosen transport, with a BrickClient on the
host side: virtual CAN (classic or FD), a pty with either framing, or TCP.
Used by the tests and the protocol benchmark."""

from __future__ import annotations

import contextlib
import hashlib
import itertools
import os
import socket
import threading
import tty
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

import can

from .cbrick import CBrick, attach_bus, attach_fd
from .client import BrickClient
from .traffic import TeeBus, Wrapper

KINDS = ["vcan", "vcan-fd", "pty", "pty-fd", "lnp", "lnp-fd", "tcp-fd"]
_channels = itertools.count()


@dataclass
class Link:
    client: BrickClient
    brick: CBrick
    bus: can.BusABC
    counters: dict[str, int]


class _CountingBus(Wrapper):
    """Wraps a python-can bus to count frames and data bytes sent."""

    def __init__(self, inner: can.BusABC, counters: dict[str, int]) -> None:
        self.inner, self.counters = inner, counters
        self.channel = getattr(inner, "channel", None) or inner.channel_info
        super().__init__(channel=self.channel)
        self.channel_info = inner.channel_info
        self._can_protocol = inner.protocol
        self.timing = getattr(inner, "timing", None)

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        self.counters["host_frames"] += 1
        self.counters["host_data"] += len(msg.data)
        self.inner.send(msg, timeout)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        return self.inner.recv(timeout), False

    def shutdown(self) -> None:
        super().shutdown()
        self.inner.shutdown()


@contextlib.contextmanager
def open_link(
    kind: str,
    node: int = 1,
    client_node: int | None = None,
    seed: int = 1,
    faults: Callable[[bytes], bytes] | None = None,
    timeout: float = 0.5,
    retries: int = 3,
    log: Path | can.Listener | None = None,
    keepalive: float | None = None,
    key: bytes | str | None = "derived",
) -> Iterator[Link]:
    """key: the pairing key built into the brick and given to the client;
    "derived" (a key made from seed, the same every run), or None: an
    unpaired brick and a client without a key."""
    if kind not in KINDS:
        raise ValueError(f"unknown link {kind!r}; one of {', '.join(KINDS)}")
    fd = kind.endswith("-fd")
    # CAN FD frames on a bus must have CAN FD lengths; byte links carry any length
    if key == "derived":
        key = hashlib.sha256(f"brickrl loopback {seed}".encode()).digest()[:16]
    assert not isinstance(key, str)
    brick = CBrick(node=node, frame_len=64 if fd else 8, seed=seed, pad=kind == "vcan-fd", key=key)
    counters = {"host_frames": 0, "host_data": 0, "host_bytes": 0, "brick_bytes": 0}
    cleanup: list[Callable[[], None]] = []
    try:
        if kind.startswith("vcan"):
            ch = f"brickrl-loop-{next(_channels)}"
            fd_bus = {"interface": "virtual", "channel": ch, "protocol": can.CanProtocol.CAN_FD}
            side = can.Bus(**fd_bus)
            bus: can.BusABC = _CountingBus(can.Bus(**fd_bus), counters)
            pump = attach_bus(brick, side)
            cleanup += [side.shutdown, pump.stop]
        elif kind.startswith(("pty", "lnp")):
            lnp = kind.startswith("lnp")
            master, slave = os.openpty()
            tty.setraw(slave)
            pump = attach_fd(brick, master, lnp=lnp, echo=lnp, faults=faults, counters=counters)
            cleanup += [lambda: os.close(slave), lambda: os.close(master), pump.stop]
            extra = {"keepalive": keepalive} if lnp else {}
            bus = _CountingBus(
                can.Bus(
                    interface="brickrl-lnp" if lnp else "brickrl-stream", channel=os.ttyname(slave), **extra
                ),
                counters,
            )
        else:
            server = socket.create_server(("127.0.0.1", 0))
            port = server.getsockname()[1]
            accepted: list[socket.socket] = []
            t = threading.Thread(target=lambda: accepted.append(server.accept()[0]), daemon=True)
            t.start()
            bus = _CountingBus(
                can.Bus(interface="brickrl-stream", channel=f"socket://127.0.0.1:{port}"), counters
            )
            t.join(5)
            conn = accepted[0]
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            pump = attach_fd(brick, conn.fileno(), lnp=False, faults=faults, counters=counters)
            cleanup += [server.close, conn.close, pump.stop]
        if log is not None:
            bus = TeeBus(bus, log)
        client = BrickClient(
            bus,
            node=node if client_node is None else client_node,
            fd=fd,
            timeout=timeout,
            retries=retries,
            key=key,
        )
        cleanup += [bus.shutdown, client.close]
        yield Link(client, brick, bus, counters)
    finally:
        for fn in reversed(cleanup):
            with contextlib.suppress(Exception):
                fn()
