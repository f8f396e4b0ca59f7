"""`brickrl flash`: brickOS onto the RCX when it is missing (`firmdl3`), then
the learner into a program slot (`dll`), through the IR tower the user
names (`--tty` or RCXTTY), with retries on IR errors and a message that
says what did not answer."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import threading
from collections.abc import Callable
from pathlib import Path

from brickrl.protocol.lines import reset_line

KERNEL = Path("/usr/lib/brickos/brickOS.srec")
DLL_TIMEOUT = 120  # s; a 10 KB program takes about a minute at 2400 baud
FIRMDL_TIMEOUT = 600
_PERCENT = re.compile(r"(\d{1,3})%")


class FlashError(RuntimeError):
    pass


def _tool(name: str) -> str:
    path = shutil.which(name)
    if not path:
        raise FlashError(f"{name} is not installed (Debian package brickos; `make deps` installs it)")
    return path


def tower_port(tty: str | None) -> str:
    port = tty or os.environ.get("RCXTTY")
    if not port:
        raise FlashError("no IR tower given: use --tty DEVICE or set RCXTTY")
    if port.startswith(("tcp:", "socket://")):
        raise FlashError(f"{port}: Debian's brickOS tools (dll, firmdl3) cannot reach a TCP target")
    if "usb" not in port.lower() and not Path(port).exists():
        raise FlashError(f"no IR tower at {port} (no such device)")
    return port


def _run(cmd: list[str], timeout: float, progress: Callable[[int], None] | None = None) -> tuple[int, str]:
    """Runs a brickOS tool; its "NN%" lines go to progress as they come."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    killed = threading.Event()

    def kill() -> None:
        killed.set()
        proc.kill()

    timer = threading.Timer(timeout, kill)
    timer.start()
    lines: list[str] = []
    try:
        assert proc.stdout is not None
        for raw in proc.stdout:
            for line in raw.replace("\r", "\n").splitlines():
                m = _PERCENT.fullmatch(line.strip())
                if m and progress:
                    progress(int(m.group(1)))
                elif line.strip():
                    lines.append(line.strip())
        rc = proc.wait()
    finally:
        timer.cancel()
    if killed.is_set():
        return -1, f"{Path(cmd[0]).name} took longer than {timeout:.0f} s"
    return rc, lines[-1] if lines else ""


def _tenths(say: Callable[[str], None]) -> Callable[[int], None]:
    """Progress in steps of ten percent, not a line per block."""
    shown = [-1]

    def show(pct: int) -> None:
        if pct // 10 > shown[0]:
            shown[0] = pct // 10
            say(f"  {pct}%")

    return show


def _check(lx: Path, any_key: bool) -> None:
    from brickrl.brick.flash_checks import ProgramRefused, check_program, sender_stack
    from brickrl.brick.keys import default_key_file, load_key
    from brickrl.paths import FIRMWARE

    try:
        key = load_key() if default_key_file().exists() else None
        check_program(lx, key, [sender_stack(FIRMWARE / "port" / "rcx" / "link_rcx.h")], any_key)
    except (ProgramRefused, ValueError) as e:
        raise FlashError(str(e)) from None


def download_firmware(
    port: str, kernel: Path = KERNEL, slow: bool = False, say: Callable[[str], None] = print
) -> None:
    reset_line(port)
    cmd = [_tool("firmdl3"), f"--tty={port}", *(["--slow"] if slow else []), str(kernel)]
    rc, last = _run(cmd, FIRMDL_TIMEOUT, _tenths(say))
    if rc == 0:
        return
    if "tower not responding" in last:
        raise FlashError(
            f"the IR tower on {port} does not answer (no echo): is it plugged in, with a battery?"
        )
    if "no response from rcx" in last.lower():
        raise FlashError(f"no RCX answered through the tower on {port}: is it on and facing the tower?")
    raise FlashError(f"firmdl3 failed on {port}: {last}" + ("" if slow else " (--slow may help)"))


def flash(
    lx: Path,
    tty: str | None = None,
    program: int = 1,
    firmware: str = "auto",
    retries: int = 3,
    say: Callable[[str], None] = print,
    slow: bool = False,
    run: bool = False,
    any_key: bool = False,
) -> str:
    """Returns what was done; FlashError says what did not answer, or why
    the program was refused before anything was sent."""
    if not lx.exists():
        raise FlashError(f"{lx}: no program to download (`make rcx` builds it)")
    if not lx.is_file():  # dll would wait on a FIFO, or read a device for ever
        raise FlashError(f"{lx}: not a regular file, allowed a program (.lx) file")
    _check(lx, any_key)
    if not 1 <= program <= 8:
        raise FlashError(f"program slot {program} outside 1..8")
    if firmware not in ("auto", "always", "never"):
        raise FlashError(f"--firmware {firmware}: one of auto, always, never")
    port = tower_port(tty)
    dll = _tool("dll")
    if firmware == "always":
        say(f"downloading brickOS to the RCX on {port} (about two minutes)...")
        download_firmware(port, slow=slow, say=say)
    tried_firmware = firmware == "always"
    last = ""
    while True:
        for attempt in range(1, retries + 1):
            say(f"downloading {lx.name} to program {program} on {port} (try {attempt} of {retries})...")
            reset_line(port)
            cmd = [dll, f"--tty={port}", f"--program={program}", *(["--execute"] if run else []), str(lx)]
            rc, last = _run(cmd, DLL_TIMEOUT, _tenths(say))
            if rc == 0 and run:
                return (
                    f"{lx.name} is in program slot {program} and running: RUN stops it (and saves its table)"
                )
            if rc == 0:
                return f"{lx.name} is in program slot {program}: press PRGM to choose it and RUN to start it"
            if "tcsetattr" in last or "open" in last.lower():
                raise FlashError(f"cannot use {port} as an IR tower: {last}")
        if tried_firmware or firmware == "never":
            break
        # brickOS answers the loader; a brick with LEGO's firmware (or none) does not
        say("no answer from brickOS: putting brickOS on the RCX first (about two minutes)...")
        download_firmware(port, slow=slow, say=say)
        tried_firmware = True
    raise FlashError(
        f"no brick answered the program loader on {port} after {retries} tries ({last}): "
        "is the RCX on, facing the tower, with brickOS?"
    )
