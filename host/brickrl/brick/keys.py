"""Where the host keeps a brick's pairing key (protocol/auth.py has the
format: 32 hex digits, the file readable by its owner only)."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from pathlib import Path

from brickrl.protocol import auth


def default_key_file() -> Path:
    """$BRICKRL_KEY_FILE, else ~/.config/brickrl/brick.key."""
    env = os.environ.get("BRICKRL_KEY_FILE")
    if env:
        return Path(env)
    base = Path(os.environ.get("XDG_CONFIG_HOME") or Path.home() / ".config")
    return base / "brickrl" / "brick.key"


def load_key(path: str | Path | None = None) -> bytes:
    """The key in path (None: the default file); ValueError saying how to
    get one when there is none."""
    p = Path(path) if path is not None else default_key_file()
    if not p.exists():
        raise ValueError(
            f"no pairing key in {p}: `brickrl pair` pairs a brick and writes it there; "
            "`brickrl emulate` writes one for its emulated brick"
        )
    return auth.read_key(p)


def key_for_emulator(path: str | Path | None = None, say: Callable[[str], None] | None = None) -> bytes:
    """The key in path (None: the default file), or a new one written
    there, and said where (on stderr unless say is given): the emulated
    brick and the tools that talk to it (run, monitor, upload) share it."""
    p = Path(path) if path is not None else default_key_file()
    if p.exists() or p.is_symlink():
        return auth.read_key(p)
    key = auth.new_key()
    auth.write_key(p, key)
    (say or _stderr)(f"made a new pairing key in {p} (readable by you only)")
    return key


def _stderr(text: str) -> None:
    print(text, file=sys.stderr)


def main() -> None:
    """`python -m brickrl.brick.keys`: the host's key file, made when there is
    none, and its path printed (what `make flash` builds into the RCX)."""
    path = default_key_file()
    key_for_emulator(path)
    print(path)


if __name__ == "__main__":
    main()
