"""The emulated brick: build/host/brick_emu as a process, its sensors and
motors served by the light-room simulator in this process, its host link a
pty or a TCP port that any host tool can open like a real brick's."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from brickrl.core import fixedpoint as fp
from brickrl.paths import host_binary
from brickrl.protocol import auth
from brickrl.protocol.client import BrickClient
from brickrl.tasks.episodes import Tracker, episode_limit
from brickrl_sim.lightroom import Room
from brickrl_sim.lightroom.world import World


def start_learning(brick: BrickClient, params: fp.Params, task: int = 0) -> None:
    """Parameters and task (SetParams.task: 0 tony, 1 seeker), seed, an
    empty table, learning mode, go: how every run on the emulator begins."""
    brick.set_params(params.algo, params.rounding, params.alpha, params.gamma, params.epsilon, task)
    brick.set_seed(params.seed)
    brick.control("reset_table")
    brick.control("learn")
    brick.control("start")


def parse_stats(out: str) -> dict[str, int]:
    """brick_emu's last line: `stats NAME VALUE NAME VALUE ...`."""
    for line in reversed(out.splitlines()):
        words = line.split()
        if words[:1] == ["stats"] and len(words) % 2 == 1:
            return {k: int(v) for k, v in zip(words[1::2], words[2::2], strict=True)}
    return {}


class Emulator:
    """Start with `with Emulator(room, steps, seed) as emu:` and connect to
    `emu.link` (a pty path or socket:// URL). The simulator ends the run
    after `steps` control steps by answering "stop".

    realtime: the brick's clock is the wall clock (a step every control
    period, as a real brick) instead of simulated time. air_baud, air_bits:
    the brick's transmitter as a UART of that rate (0: no limit), so a frame
    of n bytes keeps it busy n * air_bits / air_baud seconds; quiet_ms: no
    frame starts within this long of a byte heard (default 12 byte times
    with air_baud). telemetry_every: Telemetry every this many steps instead
    of the DBC's TelemetryEverySteps. tcp: a TCP port of localhost (port;
    0: any free one) instead of a pty. lnp: LNP framing on the link (as the
    RCX over IR; the host uses brickrl-lnp) instead of the stream framing.
    After close(), stats() gives what the brick counted
    (firmware/port/host/emu_main.c)."""

    def __init__(
        self,
        room: Room,
        steps: int,
        seed: int = 1,
        node: int = 1,
        tcp: bool = False,
        port: int = 0,
        store: str | None = None,
        realtime: bool = False,
        air_baud: int = 0,
        air_bits: int = 11,
        quiet_ms: float | None = None,
        telemetry_every: int | None = None,
        lnp: bool = False,
        key: bytes | None = None,
        pair_open: bool = False,
        on_code: Callable[[int | None], None] | None = None,
        unpaired: bool = False,
        hold_every: int = 0,
    ) -> None:
        """key: the pairing key built into the emulated program (a new one
        when None, unless unpaired); emu.key is the one to give BrickClient.
        A store that holds a pairing of its own wins over it, as on a brick.
        pair_open: a hand on the brick for the whole run (Pair is taken);
        the code it shows is emu.pair_code, and on_code is told each one
        (None: the display cleared).
        hold_every: the simulator stops the brick after every this many steps
        (as it stops it at `steps`) and sets `held`; the host looks at the
        brick (a dump is then the table of exactly that step), clears `held`
        and sends Control start. Learning is as without the holds: a stop
        between steps touches neither the table nor the PRNG."""
        self.room, self.target = room, steps
        self.hold_every = hold_every
        self.held = threading.Event()
        self._held_at = 0
        self.world = World(room, 1, seed)
        self.tracker = Tracker(1, episode_limit(room))
        self.finished = threading.Event()
        self.error: Exception | None = None  # what stopped the simulator, if anything did
        self.light_sum = 0.0
        self.last_request = time.monotonic()  # wall clock: a watchdog on a process, not simulation
        req_r, req_w = os.pipe()  # brick -> simulator
        resp_r, resp_w = os.pipe()  # simulator -> brick
        cmd = [
            str(host_binary("brick_emu")),
            "--sim-out",
            str(req_w),
            "--sim-in",
            str(resp_r),
            "--node",
            str(node),
            "--seed",
            str(seed),
        ]
        if tcp:
            cmd += ["--tcp", str(port)]
        if store:
            cmd += ["--store", store]
        if realtime:
            cmd += ["--realtime"]
        if air_baud:
            cmd += ["--air-baud", str(air_baud), "--air-bits", str(air_bits)]
        if quiet_ms is not None:
            cmd += ["--quiet-ms", str(quiet_ms)]
        if telemetry_every is not None:
            cmd += ["--telemetry-every", str(telemetry_every)]
        if lnp:
            cmd += ["--lnp"]
        self.key = None if unpaired else key if key is not None else auth.new_key()
        self._key_dir: tempfile.TemporaryDirectory[str] | None = None
        if self.key is not None:  # in a file of the owner's, not on the command line
            self._key_dir = tempfile.TemporaryDirectory(prefix="brickrl-key-")
            path = Path(self._key_dir.name) / "brick.key"
            auth.write_key(path, self.key)
            cmd += ["--key-file", str(path)]
        if pair_open:
            cmd += ["--pair-open"]
        self._stats: dict[str, int] | None = None
        # Its own session: Ctrl-C at a terminal reaches this process, which
        # stops the brick itself, in order (its link closed first, so no
        # reader thread meets a dead pty). If this process dies unasked,
        # brick_emu sees its sensor pipe close and exits.
        self.proc = subprocess.Popen(
            cmd,
            pass_fds=(req_w, resp_r),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        os.close(req_w)
        os.close(resp_r)
        assert self.proc.stdout is not None
        first = self.proc.stdout.readline().split()
        if len(first) != 2 or first[0] != "link":
            self.proc.kill()
            raise RuntimeError(
                f"brick_emu did not start: {self.proc.stderr.read() if self.proc.stderr else ''}"
            )
        self.link = first[1]
        # The brick's display for pairing: brick_emu's "pair-code" lines,
        # read as they come (the last line, its stats, is kept for close()).
        self.pair_code: int | None = None
        self.on_code = on_code
        self._out: list[str] = []
        self._lines: threading.Thread | None = None
        if pair_open:
            self._lines = threading.Thread(target=self._read_lines, daemon=True)
            self._lines.start()
        self._req = os.fdopen(req_r, "rb", buffering=0)
        self._resp = os.fdopen(resp_w, "wb", buffering=0)
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _read_lines(self) -> None:
        assert self.proc.stdout is not None
        with contextlib.suppress(OSError, ValueError):
            for line in self.proc.stdout:
                words = line.split()
                if words[:1] != ["pair-code"] or len(words) != 2:
                    self._out.append(line)
                    continue
                self.pair_code = None if words[1] == "none" else int(words[1])
                if self.on_code is not None:
                    self.on_code(self.pair_code)

    @property
    def feeder_id(self) -> int | None:
        """The native id of the thread that serves the brick its room (a test
        harness may raise it, as it raises the brick: tests/ir_medium.py)."""
        return self._thread.native_id

    def _serve(self) -> None:
        fresh = 0
        buf = b""
        world, tr = self.world, self.tracker
        try:
            while True:
                while b"\n" not in buf:
                    chunk = self._req.read(4096)
                    if not chunk:
                        return
                    buf += chunk
                line, buf = buf.split(b"\n", 1)
                self.last_request = time.monotonic()
                if line == b"S":
                    if tr.steps >= self.target:
                        self._resp.write(b"stop\n")
                        self.finished.set()
                        continue
                    if (
                        self.hold_every
                        and tr.steps
                        and tr.steps % self.hold_every == 0
                        and (self._held_at != tr.steps)
                    ):
                        self._held_at = tr.steps
                        self._resp.write(b"stop\n")  # asked again for this step after the host's start
                        self.held.set()
                        continue
                    s = world.sense()
                    self.light_sum += (s.left[0] + s.right[0]) / 2
                    self._resp.write(
                        b"%d %d %d %d %d\n" % (s.left[0], s.right[0], s.front[0], s.rear[0], fresh)
                    )
                elif line.startswith(b"D "):
                    _, a, c = line.split()
                    world.step(np.array([int(a)]), np.array([int(c)]))
                    fresh = int(tr.after_step(world)[0])
        except OSError:  # the pipes closed: the brick ended
            return
        except Exception as e:  # any: a dead simulator must not leave the brick waiting unheard
            if self._req.closed:  # close() while a read was waiting: the run is over
                return
            # the brick would wait for sensors for ever and training would blame the link
            self.error = e
            self.finished.set()

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()  # brick_emu prints its stats line and exits
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.proc.pid, signal.SIGCONT)  # a stopped one (SIGSTOP) too, not in 2 s
        try:
            self.proc.wait(2)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        for f in (self._resp, self._req):
            with contextlib.suppress(OSError):
                f.close()
        if self._key_dir is not None:
            self._key_dir.cleanup()
            self._key_dir = None
        if self._lines is not None:
            self._lines.join(2)
            self._stats = parse_stats("".join(self._out))
        if self._stats is None and self.proc.stdout is not None:
            with contextlib.suppress(OSError, ValueError):
                self._stats = parse_stats(self.proc.stdout.read())
                self.proc.stdout.close()

    def stats(self) -> dict[str, int]:
        """After close(): steps (control steps run), first_ms and last_ms
        (the brick's clock at the first and the last), clock_ms (at the
        end), ms (the brick's clock while it was running), frames and bytes
        sent, air_us and air_ms (the transmitter's busy time, 0 without
        air_baud), late_max_ms (the latest a step ran after it was due)."""
        if self._stats is None:
            raise RuntimeError("the emulator's stats come after close()")
        return self._stats

    def __enter__(self) -> Emulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
