"""Golden trace: the application loop on recorded readings, diffed line by
line on the host build, the ARM build and the Python replay."""

from __future__ import annotations

import difflib

from brickrl.tasks.app_loop import parse_readings, replay
from brickrl.tasks.vectors import run_binary

from .conftest import DATA

SENSORS = (DATA / "tony_sensors.txt").read_text()
GOLDEN = (DATA / "tony_trace.golden").read_text()


def _same(got: str, want: str = GOLDEN) -> None:
    diff = "".join(difflib.unified_diff(want.splitlines(True), got.splitlines(True), "golden", "run", n=1))
    assert not diff, diff[:3000]


def test_host_build_matches_golden(tony_trace) -> None:  # type: ignore[no-untyped-def]
    _same(run_binary([tony_trace, "1"], SENSORS))


def test_arm_build_matches_golden(arm_tony_trace) -> None:  # type: ignore[no-untyped-def]
    _same(run_binary(["qemu-arm", arm_tony_trace, "1"], SENSORS))


def test_python_replay_matches_golden() -> None:
    _same(replay(parse_readings(SENSORS), seed=1))


def test_trace_depends_on_the_seed(tony_trace) -> None:  # type: ignore[no-untyped-def]
    assert run_binary([tony_trace, "2"], SENSORS) != GOLDEN
