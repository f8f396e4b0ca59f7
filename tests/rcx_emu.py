"""The real RCX program on an emulated RCX: brickEmu (../shared/tools/brickemu)
running Debian's brickOS, reached over its IR medium as a host reaches a
brick through an IR tower.

brickEmu's IR medium (`ir-server`) listens on a fixed port, so every rig
runs in a network namespace of its own (`unshare -n`): one rig's brick never
hears another's. Inside it a child process (`python -m tests.rcx_emu child`)
owns `ir-server`, `emu` and the tower: a pty whose bytes go onto the medium
paced to 2400 baud (11 bits a byte), as a serial IR tower sends them, and
whose reads carry everything on the air, the tower's own echo included. A
pty is a file, so `dll` and the host's own buses open it from outside the
namespace. The child relays emu's peripheral lines (LCD, motors) to its
stdout and the parent's command lines (sensors, buttons) to emu.

Nothing here copies brickEmu: it is built from its source tarball or
checkout (`BRICKEMU_SRC`) into the build folder.
"""

from __future__ import annotations

import argparse
import contextlib
import gzip
import os
import queue
import re
import shutil
import socket
import subprocess
import sys
import tarfile
import termios
import threading
import time
import tty
from dataclasses import dataclass, field
from pathlib import Path

from tests.ir_medium import favour

IR_PORT = 50637  # fixed in brickEmu's ir-server.c and serial.c
BAUD = 2400
BITS_PER_BYTE = 11  # start, 8 data, odd parity, stop
BRICKOS = Path(os.environ.get("BRICKOS", "/usr/lib/brickos"))
# without BRICKEMU_SRC: shared/ beside the checkout (../shared), or beside a folder above it
SHARED_SRC = Path("shared") / "tools" / "brickemu" / "brickEmu.tar.gz"
WHERE = (
    "brickEmu not found: set BRICKEMU_SRC to its source (a tarball or a checkout of "
    "https://github.com/BrickBot/brickEmu)"
)


def brickemu_src() -> Path | None:
    src = os.environ.get("BRICKEMU_SRC")
    if src:
        return Path(src) if Path(src).exists() else None
    for up in Path(__file__).resolve().parents[1].parents:
        if (up / SHARED_SRC).exists():
            return up / SHARED_SRC
    return None


def build_brickemu(dest: Path, src: Path | None = None) -> Path:
    """emu, ir-server and rom.coff built from brickEmu's source into dest;
    a build already there is kept when it is newer than the source."""
    src = src or brickemu_src()
    if src is None:
        raise FileNotFoundError(WHERE)
    tree = dest / "brickEmu"
    stamp = tree / ".built"
    if stamp.exists() and stamp.stat().st_mtime >= src.stat().st_mtime:
        return tree
    if tree.exists():
        shutil.rmtree(tree)
    dest.mkdir(parents=True, exist_ok=True)
    if src.is_dir():
        shutil.copytree(src, tree, ignore=shutil.ignore_patterns(".git"))
    else:
        with tarfile.open(src) as tar:
            top = {m.name.split("/")[0] for m in tar.getmembers()}
            tar.extractall(dest, filter="data")
        if top != {"brickEmu"}:
            (dest / top.pop()).rename(tree)
    subprocess.run(
        ["make", "-C", str(tree), "CROSSTOOLPREFIX=/usr/bin/h8300-hms-", "emu", "ir-server", "rom.coff"],
        check=True,
        capture_output=True,
    )
    stamp.touch()
    return tree


# ---- the child, inside the namespace ----


class _Tower:
    """A pty bridged onto the IR medium: writes paced to the baud rate."""

    def __init__(self, link: Path) -> None:
        self.master, slave = os.openpty()
        tty.setraw(slave)
        attrs = termios.tcgetattr(slave)
        attrs[3] &= ~termios.ECHO
        termios.tcsetattr(slave, termios.TCSANOW, attrs)
        self.slave = slave  # kept open: the master reads EIO while no one has the slave open
        name = os.ttyname(slave)
        with contextlib.suppress(FileNotFoundError):
            link.unlink()
        link.symlink_to(name)
        self.sock = socket.create_connection(("127.0.0.1", IR_PORT))
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.out: queue.Queue[bytes] = queue.Queue()
        threading.Thread(target=self._pace, daemon=True).start()
        threading.Thread(target=self._air_to_pty, daemon=True).start()
        threading.Thread(target=self._pty_to_air, daemon=True).start()

    def _pty_to_air(self) -> None:
        while True:
            try:
                data = os.read(self.master, 256)
            except OSError:
                time.sleep(0.01)
                continue
            if data:
                self.out.put(data)

    def _pace(self) -> None:
        per_byte = BITS_PER_BYTE / BAUD
        free_at = 0.0
        while True:
            data = self.out.get()
            for b in data:
                now = time.monotonic()
                if free_at > now:
                    time.sleep(free_at - now)
                free_at = max(free_at, now) + per_byte
                self.sock.sendall(bytes([b]))

    def _air_to_pty(self) -> None:
        while True:
            data = self.sock.recv(4096)
            if not data:
                os._exit(3)
            os.write(self.master, data)


def _child(args: argparse.Namespace) -> None:
    emu_dir = Path(args.emu).resolve()
    # the RCX, its IR and the tower keep their pace on a loaded machine
    # (ir-server and emu inherit it): they stand for hardware (tests/ir_medium.py)
    favour()
    subprocess.run(["ip", "link", "set", "lo", "up"], check=True)
    ir = subprocess.run([str(emu_dir / "ir-server")], capture_output=True, text=True, cwd=emu_dir)
    if ir.returncode != 0:
        sys.exit(f"ir-server: {ir.stdout}{ir.stderr}")
    # keep one client on the medium from the start: ir-server exits when its last leaves
    tower = _Tower(Path(args.tower))
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    port = srv.getsockname()[1]
    log = open(args.log, "ab") if args.log else subprocess.DEVNULL  # noqa: SIM115
    emu = subprocess.Popen(
        [str(emu_dir / "emu"), "-rom", str(emu_dir / "rom.coff"), "-guiserverport", str(port)],
        cwd=emu_dir,
        stdout=log,
        stderr=log,
    )
    srv.settimeout(10)
    conn, _ = srv.accept()
    conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    print("ready", flush=True)

    def from_emu() -> None:
        buf = b""
        while True:
            data = conn.recv(4096)
            if not data:
                print("exit emu", flush=True)
                os._exit(0)
            buf += data
            *lines, buf = buf.split(b"\n")
            for ln in lines:
                sys.stdout.write(ln.decode("ascii", "replace") + "\n")
            sys.stdout.flush()

    threading.Thread(target=from_emu, daemon=True).start()
    try:
        for line in sys.stdin:
            line = line.strip()
            if line:
                # whole commands only: a stray peripheral id crashes emu
                conn.sendall(line.encode("ascii") + b"\n")
    finally:
        emu.kill()
        emu.wait()
        tower.sock.close()


# ---- the parent: one emulated RCX ----

LCD_RE = re.compile(r"^L(\d+),([0-9a-f]+)$")
MOTOR_RE = re.compile(r"^M(\d),(\d),(\d+)$")


@dataclass
class Motor:
    dir: int = 0  # brickOS: 0 off, 1 rev, 2 fwd, 3 brake
    duty: int = 0


@dataclass
class RcxEmu:
    """One emulated RCX in a namespace of its own, brickOS booted."""

    emu_dir: Path
    work: Path
    lcd: dict[int, int] = field(default_factory=dict)
    motors: dict[int, Motor] = field(default_factory=lambda: {0: Motor(), 1: Motor(), 2: Motor()})

    def __post_init__(self) -> None:
        self.emu_dir = self.emu_dir.resolve()
        self.work.mkdir(parents=True, exist_ok=True)
        self.tower = self.work / "tower"
        self.log = self.work / "emu.log"
        cmd = ["unshare", "-n", "--"] if os.geteuid() == 0 else ["unshare", "-rn", "--"]
        root = Path(__file__).resolve().parents[1]
        self.proc = subprocess.Popen(
            [
                *cmd,
                sys.executable,
                "-m",
                "tests.rcx_emu",
                "child",
                "--emu",
                str(self.emu_dir),
                "--tower",
                str(self.tower),
                "--log",
                str(self.log),
            ],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
            cwd=root,
        )
        self.lines: queue.Queue[str] = queue.Queue()
        self.lock = threading.Lock()
        self.changed = threading.Condition(self.lock)
        first = self.proc.stdout.readline()  # type: ignore[union-attr]
        if first.strip() != "ready":
            raise RuntimeError(f"brickEmu did not start: {first!r} (see {self.log})")
        self._tower_attrs = self._tower_termios()
        threading.Thread(target=self._read, daemon=True).start()

    def _tower_termios(self, attrs: list | None = None) -> list:  # type: ignore[type-arg]
        """The tower pty's settings (or set them back to attrs). A dll cut
        off halfway leaves its 2400 baud and odd parity on the pty, whose
        driver never takes PARENB; the next dll then reads back what it did
        not set and stops ("tcsetattr: Invalid argument"). A real tower
        starts afresh at every open."""
        fd = os.open(self.tower, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        try:
            if attrs is not None:
                termios.tcsetattr(fd, termios.TCSANOW, attrs)
            return termios.tcgetattr(fd)
        finally:
            os.close(fd)

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            line = line.strip()
            with self.changed:
                m = LCD_RE.match(line)
                if m:
                    self.lcd[int(m.group(1))] = int(m.group(2), 16)
                m = MOTOR_RE.match(line)
                if m:
                    self.motors[int(m.group(1))] = Motor(int(m.group(2)), int(m.group(3)))
                self.changed.notify_all()
            self.lines.put(line)

    def send(self, cmd: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(cmd + "\n")
        self.proc.stdin.flush()

    def wait_for(self, pred, timeout: float) -> bool:  # type: ignore[no-untyped-def]
        end = time.monotonic() + timeout
        with self.changed:
            while not pred():
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self.changed.wait(left)
        return True

    def press(self, button: str, hold: float = 0.15) -> None:
        """O on/off, R run, P prgm, V view."""
        self.send(f"B{button}1")
        time.sleep(hold)
        self.send(f"B{button}0")

    def boot(self, firmware: Path = BRICKOS / "brickOS.srec") -> None:
        # a press before the CPU runs is lost: press until the ROM draws
        for _ in range(10):
            self.press("O")
            if self.wait_for(lambda: any(self.lcd.get(i) for i in range(9)), 1.0):
                break
        # the ROM takes a firmware only once it is up ("RCX not ready" before):
        # offer it until brickOS shows its idle screen (the man, program 0)
        # (emu says which on its stderr, our log); a second firmware on a
        # running brickOS would corrupt it
        for _ in range(20):
            time.sleep(0.3)
            mark = self.log.stat().st_size
            self.send(f"F{firmware}")
            said = ""
            end = time.monotonic() + 2
            while time.monotonic() < end and not said:
                time.sleep(0.05)
                with open(self.log, "rb") as f:
                    f.seek(mark)
                    tail = f.read().decode("ascii", "replace")
                said = "loaded" if "Firmware loaded" in tail else "not ready" if "not ready" in tail else ""
            if said == "loaded":
                break
        else:
            raise RuntimeError(f"brickEmu took no firmware (see {self.log})")
        if not self.wait_for(lambda: self.lcd.get(0) == 0x06 and self.lcd.get(1) == 0x20, 5):
            raise RuntimeError(f"brickOS did not boot: LCD {self.lcd} (see {self.log})")

    def sensor(self, channel: int, raw: int) -> None:
        """channel: 2 = input 1, 1 = input 2, 0 = input 3, 3 = battery."""
        self.send(f"A{channel}{raw & 0x3FF:03x}")

    def dll(
        self, lx: Path, program: int = 1, timeout: float = 300, extra: tuple[str, ...] = ()
    ) -> subprocess.CompletedProcess[str]:
        self._tower_termios(self._tower_attrs)  # as a freshly opened tower, whatever the last dll left
        return subprocess.run(
            ["dll", f"--tty={self.tower}", f"-p{program}", *extra, str(lx)],
            capture_output=True,
            text=True,
            timeout=timeout,
        )

    def memory(self, timeout: float = 10) -> bytes:
        """The RCX's 64 KB of memory now: emu's state save (CS), read back."""
        path = self.work / f"state{time.monotonic_ns()}.gz"
        self.send(f"CS{path}")
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            time.sleep(0.05)
            with contextlib.suppress(OSError, EOFError, gzip.BadGzipFile):
                raw = gzip.decompress(path.read_bytes())
                if raw[:8] == b"BrEmuSF0" and len(raw) >= 8 + 65536:
                    path.unlink()
                    return raw[8 : 8 + 65536]
        raise RuntimeError(f"brickEmu saved no state to {path}")

    def close(self) -> None:
        if self.proc.poll() is None:
            assert self.proc.stdin is not None
            with contextlib.suppress(BrokenPipeError):
                self.proc.stdin.close()
            try:
                self.proc.wait(5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()

    def __enter__(self) -> RcxEmu:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def main() -> None:
    ap = argparse.ArgumentParser(prog="python -m tests.rcx_emu")
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("child")
    c.add_argument("--emu", required=True)
    c.add_argument("--tower", required=True)
    c.add_argument("--log")
    sub.add_parser("check", help="say where to get brickEmu when it is missing (exit 1)")
    args = ap.parse_args()
    if args.cmd == "child":
        _child(args)
    elif args.cmd == "check" and brickemu_src() is None:
        print(WHERE, file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()


# ---- what the kernel allocates, measured ----


def heap(rcx: RcxEmu) -> list:  # type: ignore[type-arg]
    from brickrl.brick import brickos_memory as bm

    return bm.walk(rcx.memory(), bm.mm_start())


def measure_kernel(booted: list, loaded: list, running: list, lx, sender_stack: int) -> dict:  # type: ignore[no-untyped-def]
    """brickos_boot.json's numbers from three heap walks of one rig: booted,
    after dll, and while the program runs (its main and one execi'd task)."""
    from brickrl.brick import brickos_memory as bm

    def used(blocks: list) -> set:  # type: ignore[type-arg]
        return {(b.at, b.owner, b.size) for b in blocks if not b.free and b.owner != bm.OWNER_RESERVED}

    create = next(b for b in loaded if b.size == lx.create and not b.free)
    before = sorted(used(loaded) - used(booted) - {(create.at, create.owner, create.size)})
    loader = [b for b in before if b[0] < create.at]  # the kernel's packet buffers come after it
    new = sorted(used(running) - used(loaded))
    main_stack = next(b for b in new if b[2] == lx.stack)
    runner = main_stack[1]
    at_run = [b[2] for b in new if b[1] == runner and b != main_stack]
    execi = [b for b in new if b[1] != runner]
    stacks = [b for b in execi if b[2] == sender_stack]
    if len(stacks) != 1:
        raise RuntimeError(f"no one block of the sender's {sender_stack} B stack among {execi}")
    still = used(running)
    return {
        "sha256": bm.kernel_sha256(),
        "mm_start": f"{bm.mm_start():#06x}",
        "free_blocks": [[f"{b.at:#06x}", b.size] for b in booted if b.free],
        "before_create": [b[2] for b in loader],
        "at_run": at_run,
        "per_execi": [b[2] for b in execi if b != stacks[0]],
        "freed_at_run": [b[2] for b in loader if b not in still],
    }
