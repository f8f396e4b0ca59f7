"""`brickrl flash` against a fake tower on a pty that answers as an RCX
with brickOS would, as a brick with only its ROM (no brickOS yet), stays
silent, has no brick behind it, or garbles its answers: each ends in the
right outcome and message. The real Debian `dll` and `firmdl3` do the
talking."""

from __future__ import annotations

from pathlib import Path

import pytest

from brickrl.cli import main
from brickrl.flash import FlashError, flash
from brickrl.paths import RCX_BUILD

from .fake_tower import CMD_CREATE, CMD_DATA, CMD_RUN, ROM_TRANSFER, ROM_UNLOCK, fake_tower

LX = RCX_BUILD / "tonyq.lx"


def test_program_goes_into_the_slot() -> None:
    with fake_tower("rcx") as (port, fake):
        done = flash(LX, port, program=2, firmware="never", say=lambda _: None)
    assert "program slot 2" in done
    assert CMD_CREATE in fake.commands and fake.commands.count(CMD_DATA) >= 2
    assert fake.data_bytes > 8000  # text and data of the .lx went over
    assert CMD_RUN not in fake.commands


def test_run_starts_the_program_after_the_download() -> None:
    with fake_tower("rcx") as (port, fake):
        done = flash(LX, port, program=3, firmware="never", say=lambda _: None, run=True)
    assert "program slot 3 and running" in done
    assert fake.commands[-1] == CMD_RUN


@pytest.mark.parametrize("slow", [False, True])
def test_a_brick_without_brickos_gets_it_then_the_program(slow: bool) -> None:
    said: list[str] = []
    with fake_tower("rom") as (port, fake):
        done = flash(LX, port, program=1, firmware="auto", retries=1, say=said.append, slow=slow)
    assert "program slot 1" in done
    assert fake.brickos and fake.firmware_bytes > 10_000  # the whole kernel went over
    speeds = {speed for speed, op in fake.rom_commands if op == ROM_TRANSFER}
    assert speeds == ({"slow"} if slow else {"slow", "fast"})  # fast: the stub goes slow first
    assert ("slow" if slow else "fast", ROM_UNLOCK) == fake.rom_commands[-1]
    assert any("putting brickOS on the RCX" in s for s in said)
    assert "  100%" in said  # firmdl3's progress came through
    assert fake.data_bytes > 8000  # and then the program


def test_a_brick_without_brickos_and_firmware_never_is_told_so() -> None:
    with fake_tower("rom") as (port, fake), pytest.raises(FlashError, match="with brickOS\\?"):
        flash(LX, port, firmware="never", retries=1, say=lambda _: None)
    assert fake.rom_commands == [] and not fake.brickos


def test_a_firmware_download_that_keeps_failing_says_so() -> None:
    with (
        fake_tower("rom-garbled") as (port, fake),
        pytest.raises(FlashError, match=r"firmdl3 failed on .*--slow may help"),
    ):
        flash(LX, port, firmware="always", retries=1, say=lambda _: None)
    assert not fake.brickos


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
