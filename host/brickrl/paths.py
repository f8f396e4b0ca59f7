"""Where the repository's build products live."""

from __future__ import annotations

import os
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BUILD = Path(os.environ.get("BRICKRL_BUILD", ROOT / "build"))
HOST_BUILD = BUILD / "host"
ARM_BUILD = BUILD / "arm"
RCX_BUILD = BUILD / "rcx"
FIRMWARE = ROOT / "firmware"


def host_binary(name: str) -> Path:
    path = HOST_BUILD / name
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: run `make firmware` first")
    return path
