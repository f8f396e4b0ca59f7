"""python-can interfaces for byte links, so the host code above them is the
same for a CAN adapter, a serial port, a pty, a TCP socket or the IR tower.

    can.Bus(interface="brickrl-stream", channel="/dev/ttyUSB0" or "socket://host:port")
    can.Bus(interface="brickrl-lnp", channel="/dev/ttyS0")   # RCX IR tower
"""

from __future__ import annotations

import random
import socket
import threading
import time
from collections import deque
from typing import Any

import can
import serial

from .airtime import LinkTiming
from .framing import Deframer, lnp_encode, stream_encode
from .lines import available_ports, open_port

TOWER_KEEPALIVE = b"\xff"


class ByteStreamBus(can.BusABC):
    """Frames over a pyserial URL; lnp=True puts them in LNP packets."""

    def __init__(
        self,
        channel: str,
        baudrate: int = 115200,
        lnp: bool = False,
        echo: bool = False,
        keepalive: float | None = None,
        parity: str = serial.PARITY_NONE,
        listen_before_talk: bool | None = None,
        max_wait: float = 3.0,
        lbt_seed: int = 1,
        **kwargs: Any,
    ) -> None:
        try:
            self._port = open_port(channel, baudrate, parity)
        except (serial.SerialException, ValueError, OSError) as e:
            raise can.CanInitializationError(f"cannot open {channel}: {e}") from e
        # Every frame may be 64 bytes long: python-can's name for that is CAN FD.
        self._can_protocol = can.CanProtocol.CAN_FD
        # Message.channel goes into log files whose fields are split on
        # spaces (candump .log): the device or URL itself, never a sentence.
        self.channel = channel.replace(" ", "_")
        sock = getattr(self._port, "_socket", None)
        if isinstance(sock, socket.socket):
            # small frames, many round trips: Nagle would stall each of them
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._lnp = lnp
        self._deframer = Deframer(lnp=lnp)
        self._pending: deque[can.Message] = deque()
        self._echo = bytearray() if echo else None
        self._keepalive = keepalive
        self._last_tx = time.monotonic()
        # A link that echoes is one shared medium (IR): listen before talking.
        self.timing = LinkTiming(baudrate, 10 if parity == serial.PARITY_NONE else 11, lnp, half_duplex=echo)
        self._lbt = echo if listen_before_talk is None else listen_before_talk
        self._max_wait = max_wait
        self._rng = random.Random(lbt_seed)
        self._last_rx = 0.0  # when the last byte (anyone's) arrived
        self.talk_end = 0.0  # half duplex: when this end's last byte will be off the air
        self.heard_at = 0.0  # when the last byte not our own echo arrived (a live peer, damaged or not)
        self._tx_lock = threading.Lock()
        self.waited = 0.0  # seconds spent waiting for a quiet line, for benchmarks
        self.channel_info = f"{'LNP' if lnp else 'stream'} framing on {channel}"
        super().__init__(channel, **kwargs)

    @property
    def bad_frames(self) -> int:
        return self._deframer.bad

    def _write(self, data: bytes) -> None:
        try:
            self._port.write(data)
        except (serial.SerialException, OSError) as e:
            raise can.CanOperationError(f"write to {self.channel_info} failed: {e}") from e
        if self._echo is not None:
            self._echo += data
        self._last_tx = time.monotonic()
        if self.timing.half_duplex:  # when this end's bytes are off the air, the other may answer
            self.talk_end = max(self.talk_end, self._last_tx) + len(data) * self.timing.byte_time

    def _wait_quiet(self) -> None:
        """Half duplex: start only when nobody has sent a byte for the
        quiet time (plus a random part, so two waiting senders do not start
        together), or at once while this end's own burst is still going
        out (its echo not all back yet). Gives up waiting after max_wait."""
        t = self.timing
        quiet = t.quiet + self._rng.random() * t.quiet / 2
        start = time.monotonic()
        while time.monotonic() - start < self._max_wait:
            if self._echo:  # mid-burst: carry on
                break
            if time.monotonic() - self._last_rx >= quiet:
                break
            time.sleep(t.byte_time)
        self.waited += time.monotonic() - start

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        if msg.is_remote_frame or msg.is_error_frame or msg.is_extended_id:
            kind = "remote" if msg.is_remote_frame else "error" if msg.is_error_frame else "extended-id"
            raise can.CanOperationError(
                f"{self.channel_info} carries 11-bit data frames only, not {kind} frames"
            )
        data = bytes(msg.data)
        try:
            frame = (lnp_encode if self._lnp else stream_encode)(msg.arbitration_id, data)
        except ValueError as e:
            raise can.CanOperationError(f"{self.channel_info}: {e}") from e
        with self._tx_lock:
            if self._lbt:
                self._wait_quiet()
            self._write(frame)

    def wait_sent(self, timeout: float) -> None:
        """On a link that echoes (IR), until the echo of everything sent
        has come back, so the bytes are out of the air, at most timeout;
        elsewhere nothing to wait for."""
        end = time.monotonic() + timeout
        while self._echo and time.monotonic() < end:
            time.sleep(self.timing.byte_time)

    def _drop_echo(self, data: bytes) -> bytes:
        """The IR tower hears everything the host sends: drop that echo."""
        echo = self._echo
        if not echo:
            return data
        i = 0
        while i < len(data) and i < len(echo) and data[i] == echo[i]:
            i += 1
        if i < len(data) and i < len(echo):
            # Not the echo (or a garbled one): the bytes that matched may be
            # the start of the brick's own frame (every LNP packet starts
            # with F0), so they are given back to the parser, not dropped.
            echo.clear()
            return data
        del echo[:i]
        return data[i:]

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            if self._pending:
                return self._pending.popleft(), False
            if (
                self._keepalive
                and time.monotonic() - self._last_tx > self._keepalive
                and time.monotonic() - self._last_rx > self.timing.quiet
                and self._tx_lock.acquire(blocking=False)
            ):
                try:
                    self._write(TOWER_KEEPALIVE)
                finally:
                    self._tx_lock.release()
            try:
                data = self._port.read(max(1, self._port.in_waiting))
            except (serial.SerialException, OSError) as e:
                raise can.CanOperationError(f"read from {self.channel_info} failed: {e}") from e
            if data:
                self._last_rx = time.monotonic()
            data = self._drop_echo(data)
            if data:
                self.heard_at = time.monotonic()
            frames = self._deframer.feed(data)
            if not data and time.monotonic() - self._last_rx > self.timing.quiet:
                frames += self._deframer.idle()  # quiet: a frame still "under way" never ends
            for can_id, payload in frames:
                self._pending.append(
                    can.Message(
                        arbitration_id=can_id,
                        data=payload,
                        is_extended_id=False,
                        is_fd=len(payload) > 8,
                        timestamp=time.time(),
                        channel=self.channel,
                    )
                )
            if self._pending:
                continue
            if deadline is not None and time.monotonic() >= deadline:
                return None, False
            if not data:
                time.sleep(0.0005)

    def fileno(self) -> int:
        # No selectable tells when a frame waits: frames are cut from the
        # byte stream here, and one read may hold several (the rest wait in
        # _pending while the port's fd is quiet), so an event loop woken by
        # the port would leave them there. python-can's Notifier takes
        # NotImplementedError for "poll recv() instead", which is right.
        raise NotImplementedError

    @property
    def state(self) -> can.BusState:
        """Always ACTIVE: a byte link has no error-passive state, and it both
        sends and receives (python-can's BusState)."""
        return can.BusState.ACTIVE

    @state.setter
    def state(self, new_state: can.BusState) -> None:
        if new_state != can.BusState.ACTIVE:
            raise can.CanOperationError(
                f"{self.channel_info}: a byte link is always {can.BusState.ACTIVE.name}; "
                f"it cannot be {getattr(new_state, 'name', new_state)} (no listen-only mode)"
            )

    def shutdown(self) -> None:
        super().shutdown()
        self._port.close()


class StreamBus(ByteStreamBus):
    """Serial ports, ptys, `socket://` and `loop://` with the stream framing."""

    def __init__(self, channel: str, **kwargs: Any) -> None:
        super().__init__(channel, lnp=False, **kwargs)

    @staticmethod
    def _detect_available_configs() -> list[can.typechecking.AutoDetectedConfig]:
        return [{"interface": "brickrl-stream", "channel": port} for port in available_ports()]


class LnpBus(ByteStreamBus):
    """The RCX IR tower: 2400 baud 8O1, echo filtered, kept awake."""

    def __init__(
        self,
        channel: str,
        baudrate: int = 2400,
        keepalive: float | None = 3.5,
        echo: bool = True,
        **kwargs: Any,
    ) -> None:
        super().__init__(
            channel,
            baudrate=baudrate,
            lnp=True,
            echo=echo,
            keepalive=keepalive,
            parity=serial.PARITY_ODD,
            **kwargs,
        )

    @staticmethod
    def _detect_available_configs() -> list[can.typechecking.AutoDetectedConfig]:
        """Every serial port may have a tower on it; a USB tower
        (/dev/usb/legousbtower*) certainly is one."""
        return [{"interface": "brickrl-lnp", "channel": port} for port in available_ports()]
