"""`brickrl flash` against a fake tower on a pty that answers as an RCX
with brickOS would, as a brick with only its ROM (no brickOS yet), stays
silent, has no brick behind it, or garbles its answers: each ends in the
right outcome and message. The real Debian `dll` and `firmdl3` do the
talking."""

from __future__ import annotations

from pathlib import Path

import pytest

from brickrl.brick.flash import FlashError, flash
from brickrl.cli.main import main
from brickrl.paths import RCX_BUILD

from .fake_tower import CMD_CREATE, CMD_DATA, CMD_RUN, ROM_TRANSFER, ROM_UNLOCK, fake_tower

LX = RCX_BUILD / "tonyq.lx"


def test_program_goes_into_the_slot() -> None:
    with fake_tower("rcx") as (port, fake):
        done = flash(LX, port, program=2, firmware="never", say=lambda _: None, any_key=True)
    assert "program slot 2" in done
    assert CMD_CREATE in fake.commands and fake.commands.count(CMD_DATA) >= 2
    assert fake.data_bytes > 8000  # text and data of the .lx went over
    assert CMD_RUN not in fake.commands


def test_run_starts_the_program_after_the_download() -> None:
    with fake_tower("rcx") as (port, fake):
        done = flash(LX, port, program=3, firmware="never", say=lambda _: None, any_key=True, run=True)
    assert "program slot 3 and running" in done
    assert fake.commands[-1] == CMD_RUN


@pytest.mark.parametrize("slow", [False, True])
def test_a_brick_without_brickos_gets_it_then_the_program(slow: bool) -> None:
    said: list[str] = []
    with fake_tower("rom") as (port, fake):
        done = flash(
            LX, port, program=1, firmware="auto", retries=1, say=said.append, slow=slow, any_key=True
        )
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
        flash(LX, port, firmware="never", retries=1, say=lambda _: None, any_key=True)
    assert fake.rom_commands == [] and not fake.brickos


def test_a_firmware_download_that_keeps_failing_says_so() -> None:
    with (
        fake_tower("rom-garbled") as (port, fake),
        pytest.raises(FlashError, match=r"firmdl3 failed on .*--slow may help"),
    ):
        flash(LX, port, firmware="always", retries=1, say=lambda _: None, any_key=True)
    assert not fake.brickos


def test_silent_tower_is_named() -> None:
    with fake_tower("silent") as (port, _), pytest.raises(FlashError, match="does not answer \\(no echo\\)"):
        flash(LX, port, firmware="always", say=lambda _: None, any_key=True)


def test_no_brick_behind_the_tower_is_named() -> None:
    with fake_tower("tower-only") as (port, fake), pytest.raises(FlashError, match="no RCX answered"):
        flash(LX, port, firmware="auto", retries=1, say=lambda _: None, any_key=True)
    assert fake.commands == []


def test_garbled_answers_fail_after_the_retries() -> None:
    said: list[str] = []
    with fake_tower("garbled") as (port, _), pytest.raises(FlashError, match="after 2 tries"):
        flash(LX, port, firmware="never", retries=2, say=said.append, any_key=True)
    assert sum("try" in s for s in said) == 2


def test_missing_tower_and_program(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(FlashError, match="no IR tower at /dev/no-tower"):
        flash(LX, "/dev/no-tower", say=lambda _: None, any_key=True)
    monkeypatch.delenv("RCXTTY", raising=False)
    with pytest.raises(FlashError, match="use --tty DEVICE or set RCXTTY"):
        flash(LX, None, say=lambda _: None, any_key=True)
    with pytest.raises(FlashError, match="no program to download"):
        flash(tmp_path / "none.lx", "/dev/null", say=lambda _: None)
    with pytest.raises(FlashError, match="cannot reach a TCP target"):
        flash(LX, "socket://localhost:9", say=lambda _: None, any_key=True)
    assert main(["flash", "--tty", "/dev/no-tower", "--any-key"]) == 1
    assert "no IR tower at /dev/no-tower" in capsys.readouterr().err


def test_rcxtty_is_the_default(monkeypatch: pytest.MonkeyPatch) -> None:
    with fake_tower("rcx") as (port, _):
        monkeypatch.setenv("RCXTTY", port)
        assert main(["flash", "--firmware", "never", "--any-key"]) == 0


def _keyed(tmp_path: Path, key: bytes) -> Path:
    import subprocess

    from brickrl.paths import FIRMWARE

    (tmp_path / "k.key").write_text(key.hex() + "\n")
    build = tmp_path / "b"
    subprocess.run(
        [
            "make",
            "-s",
            "-C",
            str(FIRMWARE),
            f"{build}/rcx/tonyq.lx",
            f"BUILD={build}",
            f"RCX_KEY_FILE={tmp_path / 'k.key'}",
        ],
        check=True,
        capture_output=True,
    )
    return build / "rcx" / "tonyq.lx"


def test_refuses_a_program_without_the_hosts_key(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from brickrl.protocol import auth

    host_key = auth.new_key()
    auth.write_key(tmp_path / "host.key", host_key)
    monkeypatch.setenv("BRICKRL_KEY_FILE", str(tmp_path / "host.key"))
    # nothing reaches the tower: /dev/no-tower would fail after the checks
    with pytest.raises(FlashError, match="built without a pairing key"):
        flash(LX, "/dev/no-tower", say=lambda _: None)
    other = _keyed(tmp_path, auth.new_key())
    with pytest.raises(FlashError, match="another key than the host's key file"):
        flash(other, "/dev/no-tower", say=lambda _: None)
    with fake_tower("rcx") as (port, _):
        done = flash(_keyed(tmp_path, host_key), port, firmware="never", say=lambda _: None)
    assert "program slot 1" in done


def test_refuses_a_program_brickos_cannot_hold(tmp_path: Path) -> None:
    big = bytearray(LX.read_bytes())
    big[16:18] = (3000).to_bytes(2, "big")  # bss: the create block no longer leaves room
    (tmp_path / "big.lx").write_bytes(bytes(big))
    refused = r"will not fit brickOS: create block \d+ B over the \d+ B brickOS has free"
    with pytest.raises(FlashError, match=refused):
        flash(tmp_path / "big.lx", "/dev/no-tower", say=lambda _: None, any_key=True)
    (tmp_path / "not.lx").write_bytes(b"hello")
    with pytest.raises(FlashError, match="not a brickOS program"):
        flash(tmp_path / "not.lx", "/dev/no-tower", say=lambda _: None, any_key=True)
