"""`brickrl flash` against a fake tower on a pty that answers as an RCX
with brickOS would, stays silent, has no brick behind it, or garbles its
answers: each ends in the right outcome and message. The real Debian
`dll` and `firmdl3` do the talking."""

from __future__ import annotations

from pathlib import Path

import pytest

from brickrl.cli import main
from brickrl.flash import FlashError, flash
from brickrl.paths import RCX_BUILD

from .fake_tower import CMD_CREATE, CMD_DATA, fake_tower

LX = RCX_BUILD / "tonyq.lx"


def test_program_goes_into_the_slot() -> None:
    with fake_tower("rcx") as (port, fake):
        done = flash(LX, port, program=2, firmware="never", say=lambda _: None)
    assert "program slot 2" in done
    assert CMD_CREATE in fake.commands and fake.commands.count(CMD_DATA) >= 2
    assert fake.data_bytes > 8000  # text and data of the .lx went over


def test_silent_tower_is_named() -> None:
    with fake_tower("silent") as (port, _), pytest.raises(FlashError, match="does not answer \\(no echo\\)"):
        flash(LX, port, firmware="always", say=lambda _: None)


def test_no_brick_behind_the_tower_is_named() -> None:
    with fake_tower("tower-only") as (port, fake), pytest.raises(FlashError, match="no RCX answered"):
        flash(LX, port, firmware="auto", retries=1, say=lambda _: None)
    assert fake.commands == []


def test_garbled_answers_fail_after_the_retries() -> None:
    said: list[str] = []
    with fake_tower("garbled") as (port, _), pytest.raises(FlashError, match="after 2 tries"):
        flash(LX, port, firmware="never", retries=2, say=said.append)
    assert sum("try" in s for s in said) == 2


def test_missing_tower_and_program(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(FlashError, match="no IR tower at /dev/no-tower"):
        flash(LX, "/dev/no-tower", say=lambda _: None)
    monkeypatch.delenv("RCXTTY", raising=False)
    with pytest.raises(FlashError, match="use --tty DEVICE or set RCXTTY"):
        flash(LX, None, say=lambda _: None)
    with pytest.raises(FlashError, match="no program to download"):
        flash(tmp_path / "none.lx", "/dev/null", say=lambda _: None)
    with pytest.raises(FlashError, match="cannot reach a TCP target"):
        flash(LX, "socket://localhost:9", say=lambda _: None)
    assert main(["flash", "--tty", "/dev/no-tower"]) == 1
    assert "no IR tower at /dev/no-tower" in capsys.readouterr().err


def test_rcxtty_is_the_default(monkeypatch: pytest.MonkeyPatch) -> None:
    with fake_tower("rcx") as (port, _):
        monkeypatch.setenv("RCXTTY", port)
        assert main(["flash", "--firmware", "never"]) == 0
