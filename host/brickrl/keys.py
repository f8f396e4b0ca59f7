"""Where the host keeps a brick's pairing key (protocol/auth.py has the
format: 32 hex digits, the file readable by its owner only)."""

from __future__ import annotations

import os
from pathlib import Path

from .protocol import auth


def default_key_file() -> Path:
    """$BRICKRL_KEY_FILE, else ~/.config/brickrl/brick.key."""
    env = os.environ.get("BRICKRL_KEY_FILE")
    if env:
        return Path(env)
    base = Path(os.environ.get("XDG_CONFIG_HOME") or Path.home() / ".config")
    return base / "brickrl" / "brick.key"


def load_key(path: str | Path) -> bytes:
    """The key in path; ValueError saying how to get one when there is none."""
    p = Path(path)
    if not p.exists():
        raise ValueError(
            f"no pairing key in {p}: `brickrl pair` pairs a brick and writes it there; "
            "`brickrl emulate` writes one for its emulated brick"
        )
    return auth.read_key(p)


def key_for_emulator(path: str | Path) -> bytes:
    """The key in path, or a new one written there: the emulated brick and
    the tools that talk to it (run, monitor, upload) share it."""
    p = Path(path)
    if p.exists():
        return auth.read_key(p)
    key = auth.new_key()
    auth.write_key(p, key)
    return key
