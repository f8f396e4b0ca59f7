"""Shared fixtures: the firmware must be built (make firmware) before pytest."""

from __future__ import annotations

from pathlib import Path

import pytest

from brickrl.paths import ARM_BUILD, HOST_BUILD, RCX_BUILD, ROOT

DATA = Path(__file__).parent / "data"


def _need(path: Path) -> Path:
    if not path.exists():
        pytest.fail(f"{path} missing: run `make firmware` (make test does) before pytest")
    return path


@pytest.fixture(scope="session")
def vecrun() -> Path:
    return _need(HOST_BUILD / "vecrun")


@pytest.fixture(scope="session")
def arm_vecrun() -> Path:
    return _need(ARM_BUILD / "vecrun.elf")


@pytest.fixture(scope="session")
def tony_trace() -> Path:
    return _need(HOST_BUILD / "tony_trace")


@pytest.fixture(scope="session")
def arm_tony_trace() -> Path:
    return _need(ARM_BUILD / "tony_trace.elf")


@pytest.fixture(scope="session")
def rcx_build() -> Path:
    return _need(RCX_BUILD)


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT
