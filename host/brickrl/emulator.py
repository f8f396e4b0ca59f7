"""The emulated brick: build/host/brick_emu as a process, its sensors and
motors served by the light-room simulator in this process, its host link a
pty or a TCP port that any host tool can open like a real brick's."""

from __future__ import annotations

import contextlib
import os
import subprocess
import threading

import numpy as np

from lightroom import Room
from lightroom.world1 import OneRobotWorld

from . import fixedpoint as fp
from .episodes import Tracker, episode_limit
from .paths import host_binary
from .protocol.client import BrickClient


def start_learning(brick: BrickClient, params: fp.Params, task: int = 0) -> None:
    """Parameters and task (SetParams.task: 0 tony, 1 seeker), seed, an
    empty table, learning mode, go: how every run on the emulator begins."""
    brick.set_params(params.algo, params.rounding, params.alpha, params.gamma, params.epsilon, task)
    brick.set_seed(params.seed)
    brick.control("reset_table")
    brick.control("learn")
    brick.control("start")


class Emulator:
    """Start with `with Emulator(room, steps, seed) as emu:` and connect to
    `emu.link` (a pty path or socket:// URL). The simulator ends the run
    after `steps` control steps by answering "stop"."""

    def __init__(
        self,
        room: Room,
        steps: int,
        seed: int = 1,
        node: int = 1,
        tcp: bool = False,
        store: str | None = None,
    ) -> None:
        self.room, self.target = room, steps
        self.world = OneRobotWorld(room, seed)
        self.tracker = Tracker(1, episode_limit(room))
        self.finished = threading.Event()
        self.light_sum = 0.0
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
            cmd += ["--tcp", "0"]
        if store:
            cmd += ["--store", store]
        self.proc = subprocess.Popen(
            cmd, pass_fds=(req_w, resp_r), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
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
        self._req = os.fdopen(req_r, "rb", buffering=0)
        self._resp = os.fdopen(resp_w, "wb", buffering=0)
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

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
                if line == b"S":
                    if tr.steps >= self.target:
                        self._resp.write(b"stop\n")
                        self.finished.set()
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
        except (OSError, ValueError):
            return

    def close(self) -> None:
        for f in (self._resp, self._req):
            with contextlib.suppress(OSError):
                f.close()
        self.proc.terminate()
        try:
            self.proc.wait(2)
        except subprocess.TimeoutExpired:
            self.proc.kill()

    def __enter__(self) -> Emulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
