"""Shared fixtures: the firmware must be built (make firmware) before pytest."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

from brickrl.paths import ARM_BUILD, HOST_BUILD, RCX_BUILD, ROOT

DATA = Path(__file__).parent / "data"
# The emulated RCX's suite (tests/rcx) boots brickEmu: `make test-rcx` runs it.
collect_ignore = [] if os.environ.get("BRICKRL_TEST_RCX") else ["rcx"]

# CI gives the same verdict on every run: hypothesis draws from a fixed seed
# unless HYPOTHESIS_PROFILE=explore asks it to search afresh.
settings.register_profile("ci", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture(autouse=True, scope="session")
def _own_key_file(tmp_path_factory: pytest.TempPathFactory) -> None:
    """The CLI's pairing key file in a folder of the run's, never the user's
    ~/.config (subprocesses inherit it), and a key in it from the start: a
    paired host, whichever tests ran before on this worker (a test of the
    unpaired host points BRICKRL_KEY_FILE elsewhere)."""
    from brickrl.brick.keys import key_for_emulator

    path = tmp_path_factory.mktemp("keys") / "brick.key"
    os.environ["BRICKRL_KEY_FILE"] = str(path)
    key_for_emulator(path, say=lambda _: None)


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
