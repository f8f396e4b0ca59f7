"""Opening the byte links' devices: serial ports and ptys (with a line
reset first), pyserial URLs (socket://, loop://), and devices that are not
ttys at all, such as the LEGO USB IR tower (/dev/usb/legousbtower0), a
character device without termios, opened as a plain file. Shared by the
buses and by `brickrl flash`."""

from __future__ import annotations

import contextlib
import os
import stat
import termios
import tty
from pathlib import Path
from typing import Any

import serial
from serial.tools import list_ports

USB_TOWERS = "/dev/usb/legousbtower*"


def reset_line(port: str) -> None:
    """Raw line settings, no parity, 9600 baud: one program (or an earlier
    open with odd parity) can leave a pty in a state whose next tcsetattr
    is refused with EINVAL. Not a tty: nothing to do."""
    try:
        fd = os.open(port, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError:
        return
    try:
        tty.setraw(fd)
        attrs = termios.tcgetattr(fd)
        attrs[2] &= ~(termios.PARENB | termios.PARODD)
        attrs[4] = attrs[5] = termios.B9600
        termios.tcsetattr(fd, termios.TCSANOW, attrs)
    except (termios.error, OSError):
        pass
    finally:
        os.close(fd)


class PlainPort:
    """The little of pyserial's Serial that the buses use, over a device
    or FIFO that is not a tty: non-blocking reads and writes, no line
    settings (a USB tower sets its own speed)."""

    def __init__(self, path: str) -> None:
        self.name = path
        self._fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)

    @property
    def in_waiting(self) -> int:
        return 0  # unknown without FIONREAD: read() takes what is there

    def read(self, size: int = 1) -> bytes:
        try:
            return os.read(self._fd, max(size, 256))
        except BlockingIOError:
            return b""

    def write(self, data: bytes) -> int:
        view, done = memoryview(data), 0
        while done < len(data):
            try:
                done += os.write(self._fd, view[done:])
            except BlockingIOError:
                os.sched_yield()
        return done

    def close(self) -> None:
        with contextlib.suppress(OSError):
            os.close(self._fd)


def _not_a_tty(path: str) -> bool:
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    if not (stat.S_ISCHR(mode) or stat.S_ISFIFO(mode)):
        return False
    try:
        fd = os.open(path, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
    except OSError:
        return False
    try:
        return not os.isatty(fd)
    finally:
        os.close(fd)


def open_port(channel: str, baudrate: int, parity: str) -> Any:
    """A pyserial-like port on channel; OSError, ValueError or
    serial.SerialException with the reason when it cannot be opened."""
    if "://" not in channel and _not_a_tty(channel):
        return PlainPort(channel)
    if "://" not in channel:
        reset_line(channel)
    try:
        return serial.serial_for_url(channel, baudrate=baudrate, parity=parity, timeout=0)
    except termios.error as e:  # pyserial lets tcsetattr's own error through
        raise serial.SerialException(f"the line settings were refused: {e.args[-1]}") from e


def available_ports() -> list[str]:
    """Serial ports (pyserial's list) and USB IR towers present now."""
    found = [p.device for p in list_ports.comports()]
    found += sorted(str(p) for p in Path("/").glob(USB_TOWERS.lstrip("/")))
    return found
