"""Where the build products live: make's build/ in a checkout (or
$BRICKRL_BUILD), else the C pieces the installed package compiled
(brickrl/_native, setup.py)."""

from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
# In an installed package ROOT is site-packages' parent: not a checkout.
IN_CHECKOUT = (ROOT / "firmware" / "Makefile").is_file() and (ROOT / "host" / "brickrl").is_dir()
BUILD_FROM_ENV = os.environ.get("BRICKRL_BUILD")
BUILD = Path(BUILD_FROM_ENV or ROOT / "build")
HOST_BUILD = BUILD / "host"
ARM_BUILD = BUILD / "arm"
RCX_BUILD = BUILD / "rcx"
FIRMWARE = ROOT / "firmware"


class MissingBuild(FileNotFoundError):
    """A C piece that was never built; its message says how to build it."""


def packaged_binary(name: str) -> Path:
    return Path(str(files("brickrl") / "_native" / name))


def how_to_build(name: str) -> str:
    if IN_CHECKOUT or BUILD_FROM_ENV:
        fix = f"run `make host` in {ROOT}" if IN_CHECKOUT else f"build it into {HOST_BUILD}"
    else:
        fix = "reinstall brickrl where a C compiler is found (`pip install --force-reinstall brickrl`)"
    return f"{name} is missing: {fix}"


def host_binary(name: str) -> Path:
    """BRICKRL_BUILD wins; then a checkout's build/host; then the package's own."""
    path = HOST_BUILD / name
    if path.exists():
        return path
    if not BUILD_FROM_ENV:
        packaged = packaged_binary(name)
        if packaged.exists():
            return packaged
    raise MissingBuild(how_to_build(name) + f" (looked for {path})")
