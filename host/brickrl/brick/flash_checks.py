"""What `brickrl flash` checks in a program before it downloads it: that it
fits the brickOS it targets (brickos_memory.py) and that it carries the
host's pairing key (firmware/port/rcx/main.c puts the key after a marker)."""

from __future__ import annotations

import re
from pathlib import Path

from brickrl.brick import brickos_memory as bm

KEY_MARK = b"brkrlKEY"
KEY_BYTES = 16


class ProgramRefused(ValueError):
    pass


def sender_stack(header: Path) -> int:
    """The IR sender task's stack (firmware/port/rcx/link_rcx.h), or the
    value this host was built with when the header is not beside it."""
    if header.exists():
        m = re.search(r"#define LINK_RCX_SENDER_STACK (\d+)", header.read_text())
        if m:
            return int(m.group(1))
    return 256


def built_in_key(lx: Path) -> bytes | None:
    raw = lx.read_bytes()
    at = raw.find(KEY_MARK)
    return None if at < 0 else raw[at + len(KEY_MARK) : at + len(KEY_MARK) + KEY_BYTES]


def check_program(lx: Path, host_key: bytes | None, task_stacks: list[int], any_key: bool = False) -> None:
    """ProgramRefused, in one line, when lx will not load or not talk to this host."""
    try:
        b = bm.check(lx, task_stacks)
    except bm.BudgetError as e:
        raise ProgramRefused(str(e)) from None
    problems = b.problems()
    if problems:
        raise ProgramRefused(f"{lx.name} will not fit brickOS: {problems[0]}")
    if any_key:
        return
    key = built_in_key(lx)
    if key is None:
        raise ProgramRefused(
            f"{lx.name} was built without a pairing key: it would answer Ping only "
            "(`make flash` builds it with the host's key; --any-key downloads it anyway)"
        )
    if host_key is None:
        raise ProgramRefused(f"{lx.name} carries a key and the host has no key file to talk to it with")
    if key != host_key:
        raise ProgramRefused(
            f"{lx.name} carries another key than the host's key file: the host could not talk to it "
            "(--any-key downloads it anyway)"
        )
