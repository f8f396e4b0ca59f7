"""Tables out to .npy, .csv and .json (a self-describing table file), to a
file or to standard output ("-" or /dev/stdout, the format then named)."""

from __future__ import annotations

import io
import os
import sys
from pathlib import Path

import numpy as np

from brickrl.core import fixedpoint as fp
from brickrl.tables.snapshot import Snapshot
from brickrl.tables.tablefile import FORMAT, table_text
from brickrl.tables.validate import check_writable_target

FORMATS = ("npy", "csv", "json")


def is_stdout(out: str) -> bool:
    """ "-", or a path that is this process's standard output (/dev/stdout, /proc/self/fd/1)."""
    if out == "-":
        return True
    try:
        return os.path.samefile(out, "/dev/stdout") or Path(out) in (
            Path("/dev/stdout"),
            Path("/proc/self/fd/1"),
        )
    except OSError:
        return False


def encode(s: Snapshot, fmt: str) -> bytes:
    """The table in one of FORMATS, as the bytes of its file."""
    if fmt == "npy":
        buf = io.BytesIO()
        np.save(buf, s.q, allow_pickle=False)
        return buf.getvalue()
    if fmt == "csv":
        lines = [f"# {s.n_states} states x {s.n_actions} actions, {FORMAT}, from {s.label}"]
        lines += [",".join(str(int(v)) for v in row) for row in s.q]
        return ("\n".join(lines) + "\n").encode()
    if fmt == "json":
        p = s.meta.get("params") if isinstance(s.meta.get("params"), dict) else {}
        keys = ("algo", "rounding", "alpha", "gamma", "epsilon", "seed")
        params = fp.Params(**{k: int(p[k]) for k in keys if k in p})
        extra = {"source": str(s.meta.get("source", s.label)), "steps": s.step or 0}
        return table_text(s.table, s.n_states, s.n_actions, params, extra).encode()
    raise ValueError(f"cannot export to {fmt or '(no suffix)'}; use .npy, .csv or .json")


def export(s: Snapshot, out: str | Path, fmt: str | None = None) -> None:
    """To the file out (its suffix picks the format unless fmt does), or to
    standard output ("-", /dev/stdout: fmt, else json)."""
    if is_stdout(str(out)):
        data = encode(s, fmt or "json")
        sys.stdout.buffer.write(data)
        sys.stdout.buffer.flush()
        return
    out = Path(out)
    check_writable_target(out, "export target")  # a FIFO would block the writer; a device swallow the table
    suffix = out.suffix.lower()
    if fmt is None and suffix.lstrip(".") not in FORMATS:
        raise ValueError(f"{out}: cannot export to {suffix or '(no suffix)'}; use .npy, .csv or .json")
    data = encode(s, fmt or suffix.lstrip("."))
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_bytes(data)
    tmp.replace(out)  # atomic: a reader never sees half a file
