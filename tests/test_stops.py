"""Commands stop cleanly: Ctrl-C (SIGINT to the terminal's process group)
and SIGTERM end `train` and `emulate` in one line, with exit 130 / 143, no
traceback, no brick_emu left running and no temporary key folder left; an
emulated brick that dies ends `train` at once, in one line; and brick_emu
whose host is killed outright (SIGKILL: no cleanup at all) exits by itself.

Each command runs as a real process in a session of its own (as a shell
runs a foreground job), so a signal reaches it as it would from a terminal."""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from brickrl.tables.tablelog import read_log


def _start(args: list[str], tmp: Path) -> subprocess.Popen[str]:
    env = os.environ | {"HOME": str(tmp / "home")}
    (tmp / "home").mkdir(exist_ok=True)
    return subprocess.Popen(
        [sys.executable, "-m", "brickrl", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=tmp,
        start_new_session=True,
    )


def _children(pid: int) -> list[int]:
    kids: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            kids += [int(x) for x in (task / "children").read_text().split()]
        except (FileNotFoundError, ProcessLookupError):  # a thread that just ended
            continue
    return kids


def _emu_of(pid: int, timeout: float = 30) -> tuple[int, Path]:
    """brick_emu's pid and the temporary key folder on its command line."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for kid in _children(pid):
            try:
                argv = Path(f"/proc/{kid}/cmdline").read_bytes().split(b"\0")
            except FileNotFoundError:
                continue
            if argv and argv[0].endswith(b"brick_emu"):
                key = Path(argv[argv.index(b"--key-file") + 1].decode())
                return kid, key.parent
        time.sleep(0.05)
    raise AssertionError("no brick_emu started")


def _gone(pid: int, timeout: float = 5) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
        except FileNotFoundError:
            return True
        if state == "Z":  # dead, waiting for its (gone) parent's reaper
            return True
        time.sleep(0.05)
    return False


def _wait_for_log(tmp: Path, records: int, timeout: float = 60) -> Path:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for log in (tmp / "runs").glob("*/tables.qlog"):
            if log.stat().st_size and len(read_log(log).records) >= records:
                return log
        time.sleep(0.1)
    raise AssertionError("training logged nothing")


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_train_stops_in_one_line_and_leaves_nothing_behind(tmp_path: Path, sig: int, code: int) -> None:
    argv = ["train", "--room", "small", "--steps", "400000", "--dump-every", "500"]
    p = _start([*argv, "--curve-seeds", "0", "--out", str(tmp_path / "runs"), "--quiet"], tmp_path)
    emu, key_dir = _emu_of(p.pid)
    assert key_dir.is_dir()
    log = _wait_for_log(tmp_path, 2)
    os.killpg(p.pid, sig)  # the whole foreground group, as a terminal's Ctrl-C
    _, err = p.communicate(timeout=30)
    assert p.returncode == code, err
    lines = err.strip().splitlines()
    assert "Traceback" not in err and "Exception in thread" not in err, err
    assert lines[-1].startswith("brickrl train: stopped at step "), err
    n = len(read_log(log).records)  # the log reads back whole, every record it says
    assert f"; the log is whole ({n} tables): {log}" in lines[-1]
    assert _gone(emu), "brick_emu left running"
    assert not key_dir.exists(), "the temporary key folder was left behind"


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_emulate_stops_with_its_brick(tmp_path: Path, sig: int, code: int) -> None:
    p = _start(["emulate", "--key-file", str(tmp_path / "brick.key")], tmp_path)
    emu, key_dir = _emu_of(p.pid)
    assert p.stdout is not None and p.stdout.readline().startswith("channel ")
    os.killpg(p.pid, sig)
    out, err = p.communicate(timeout=30)
    assert p.returncode == code, err
    assert "Traceback" not in err, err
    assert out.strip().splitlines()[-1].startswith("stopped after "), (out, err)
    assert _gone(emu) and not key_dir.exists()


def test_a_brick_that_dies_ends_train_at_once_in_one_line(tmp_path: Path) -> None:
    argv = ["train", "--room", "small", "--steps", "400000", "--dump-every", "500"]
    p = _start([*argv, "--curve-seeds", "0", "--out", str(tmp_path / "runs"), "--quiet"], tmp_path)
    emu, key_dir = _emu_of(p.pid)
    _wait_for_log(tmp_path, 1)
    os.kill(emu, signal.SIGKILL)
    t0 = time.monotonic()
    _, err = p.communicate(timeout=60)
    took = time.monotonic() - t0
    assert p.returncode == 1, err
    assert "Traceback" not in err, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("brickrl train: the emulated brick exited (-9) at step"), err
    assert took < 2.5, f"{took:.1f} s to notice"
    assert not key_dir.exists()


@pytest.mark.parametrize("after", [1, 3])
def test_a_brick_gone_silent_ends_train_within_2_s_in_one_line(tmp_path: Path, after: int) -> None:
    """SIGSTOP: the brick neither dies nor answers (a hung program, a
    brick out of range). Stopped after 1 and after 3 logged tables, so the
    stop lands while it runs or while the host holds it for a dump."""
    argv = ["train", "--room", "small", "--steps", "400000", "--dump-every", "500"]
    p = _start([*argv, "--curve-seeds", "0", "--out", str(tmp_path / "runs"), "--quiet"], tmp_path)
    emu, key_dir = _emu_of(p.pid)
    _wait_for_log(tmp_path, after)
    os.kill(emu, signal.SIGSTOP)
    t0 = time.monotonic()
    try:
        _, err = p.communicate(timeout=60)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.kill(emu, signal.SIGCONT)
    took = time.monotonic() - t0
    assert p.returncode == 1, err
    assert "Traceback" not in err, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("brickrl train: ") and "silent" in last, err
    assert took < 2.5, f"{took:.1f} s to notice"
    assert _gone(emu), "the stopped brick_emu was left behind"
    assert not key_dir.exists()


def test_run_ends_within_2_s_when_its_brick_goes_silent(tmp_path: Path) -> None:
    """`brickrl run` against `brickrl emulate` over TCP, as against a brick
    on a serial port: a learning brick that stops answering ends the run.
    --realtime, as a brick runs: on simulated time the brick sends
    hundreds of Telemetry frames a second, a backlog no real link carries,
    which the host reads for a while after the brick has stopped."""
    key = tmp_path / "brick.key"
    emulate = _start(["emulate", "--tcp", "0", "--key-file", str(key), "--realtime"], tmp_path)
    emu, _ = _emu_of(emulate.pid)
    assert emulate.stdout is not None
    channel = emulate.stdout.readline().split()[1]
    argv = ["run", "--channel", channel, "--fd", "--key-file", str(key), "--steps", "10000000"]
    run = _start([*argv, "--dump-every", "1", "--out", str(tmp_path / "runs"), "--quiet"], tmp_path)
    try:
        _wait_for_log(tmp_path, 2)
        os.kill(emu, signal.SIGSTOP)
        t0 = time.monotonic()
        _, err = run.communicate(timeout=60)
        took = time.monotonic() - t0
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.kill(emu, signal.SIGCONT)
        run.kill()
        emulate.send_signal(signal.SIGINT)
        emulate.communicate(timeout=30)
    assert run.returncode == 1, err
    assert "Traceback" not in err, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("brickrl run: node 1 went silent"), err
    assert took < 2.5, f"{took:.1f} s to notice: {err}"


def test_brick_emu_exits_when_its_host_is_killed_outright(tmp_path: Path) -> None:
    """SIGKILL leaves no handler a chance: the idle brick must notice its
    simulator's pipe close by itself, not listen on its link for good."""
    p = _start(["emulate", "--key-file", str(tmp_path / "brick.key")], tmp_path)
    emu, _ = _emu_of(p.pid)
    assert p.stdout is not None and p.stdout.readline().startswith("channel ")
    p.kill()
    p.communicate(timeout=30)
    assert _gone(emu, timeout=3), "brick_emu outlived its host"
