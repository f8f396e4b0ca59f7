"""The host's key files (protocol/auth.py, keys.py): written so that a
planted link receives nothing and a crash leaves the old key or the new
one whole, readable by the owner only; a path that is not a regular file
refused in one line, never read (a FIFO would hang) or written through;
a key never made without saying where."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest

from brickrl.brick.keys import key_for_emulator
from brickrl.protocol import auth


def test_a_key_is_written_whole_and_private(tmp_path: Path) -> None:
    path = tmp_path / "cfg" / "brick.key"
    key = auth.new_key()
    auth.write_key(path, key)
    assert auth.read_key(path) == key
    st = os.lstat(path)
    assert stat.S_ISREG(st.st_mode) and stat.S_IMODE(st.st_mode) == 0o600
    assert sorted(p.name for p in path.parent.iterdir()) == ["brick.key"]  # no temporary left


def test_a_planted_link_receives_nothing(tmp_path: Path) -> None:
    path = tmp_path / "brick.key"
    evil = tmp_path / "evil"
    # where a writer that opens "<key>.tmp" would write: a link the attacker made
    (tmp_path / "brick.key.tmp").symlink_to(evil)
    auth.write_key(path, auth.new_key())
    assert not evil.exists()
    assert stat.S_ISREG(os.lstat(path).st_mode)
    # the key path itself a link: refused, the link's target untouched
    other = tmp_path / "other.key"
    other.symlink_to(evil)
    with pytest.raises(ValueError, match="not a regular file"):
        auth.write_key(other, auth.new_key())
    assert not evil.exists()


def test_a_fifo_or_device_is_refused_at_once(tmp_path: Path) -> None:
    fifo = tmp_path / "fifo.key"
    os.mkfifo(fifo)
    for p in (fifo, Path("/dev/zero")):
        with pytest.raises(ValueError, match="not a regular file"):
            auth.read_key(p)
        with pytest.raises(ValueError, match="not a regular file"):
            key_for_emulator(p)
    with pytest.raises(ValueError, match="not a regular file"):
        auth.write_key(fifo, auth.new_key())


def test_a_new_key_says_where(tmp_path: Path) -> None:
    said: list[str] = []
    path = tmp_path / "brick.key"
    key = key_for_emulator(path, say=said.append)
    assert said == [f"made a new pairing key in {path} (readable by you only)"]
    assert key_for_emulator(path, say=said.append) == key and len(said) == 1  # an old one: nothing said
