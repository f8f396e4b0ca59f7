"""Run folders that never collide: `PREFIX-YYYYmmddTHHMMSSZ-XXXXXX` in UTC,
the suffix random and the folder made with exclusive create, so two runs
started in the same second (two shells, two machines on one share) each
get their own folder and their own table log."""

from __future__ import annotations

import secrets
import time
from pathlib import Path


def new_run_dir(out: Path | str, prefix: str) -> Path:
    if not prefix or "/" in prefix or "\\" in prefix or "\0" in prefix:
        # the prefix is a room's name, a name: as a path it could write outside `out`
        raise ValueError(f"run folder prefix {prefix!r}: a name, not a path")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    for _ in range(100):
        stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
        path = out / f"{prefix}-{stamp}-{secrets.token_hex(3)}"
        try:
            path.mkdir()
        except FileExistsError:
            continue
        return path
    raise FileExistsError(f"{out}: could not make a new run folder for {prefix}")
