"""Tables out to .npy, .csv and .json (a self-describing table file)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from brickrl.core import fixedpoint as fp
from brickrl.tables.snapshot import Snapshot
from brickrl.tables.tablefile import FORMAT, write_table
from brickrl.tables.validate import check_writable_target


def export(s: Snapshot, out: Path) -> None:
    check_writable_target(out, "export target")  # a FIFO would block the writer; a device swallow the table
    suffix = out.suffix.lower()
    if suffix == ".npy":
        np.save(out, s.q, allow_pickle=False)
    elif suffix == ".csv":
        lines = [f"# {s.n_states} states x {s.n_actions} actions, {FORMAT}, from {s.label}"]
        lines += [",".join(str(int(v)) for v in row) for row in s.q]
        out.write_text("\n".join(lines) + "\n")
    elif suffix == ".json":
        p = s.meta.get("params") if isinstance(s.meta.get("params"), dict) else {}
        keys = ("algo", "rounding", "alpha", "gamma", "epsilon", "seed")
        params = fp.Params(**{k: int(p[k]) for k in keys if k in p})
        write_table(
            out,
            s.table,
            s.n_states,
            s.n_actions,
            params,
            {"source": str(s.meta.get("source", s.label)), "steps": s.step or 0},
        )
    else:
        raise ValueError(f"{out}: cannot export to {suffix or '(no suffix)'}; use .npy, .csv or .json")
