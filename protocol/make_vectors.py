"""Writes protocol/vectors.json: every message with sample signal values and
its exact bytes on each transport. Both the C tests (through
firmware/tools/protovec) and the Python tests read the file; rerun this
after changing brickrl.dbc, and the tests tell whether both sides follow."""

from __future__ import annotations

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "host"))

from brickrl.protocol import defs
from brickrl.protocol.framing import lnp_encode, stream_encode


def samples(msg):  # type: ignore[no-untyped-def]
    lo = {s.name: int(s.minimum if s.minimum is not None else 0) for s in msg.signals}
    hi = {s.name: int(s.maximum if s.maximum is not None else 0) for s in msg.signals}
    mid = {s.name: (i * 37 + 11) % (int(s.maximum or 1) + 1) for i, s in enumerate(msg.signals)}
    for s in msg.signals:
        if s.is_signed:
            mid[s.name] = -(mid[s.name] % 100) - 1
        if s.name == "node":
            mid[s.name] = 5
    return [lo, hi, mid]


def main() -> None:
    out = {"protocol_version": defs.PROTOCOL_VERSION, "messages": []}
    for msg in defs.db().messages:
        for sig in samples(msg):
            data = msg.encode(sig)
            out["messages"].append(
                {
                    "name": msg.name,
                    "id": msg.frame_id,
                    "signals": sig,
                    "data": data.hex(),
                    "stream": stream_encode(msg.frame_id, data).hex(),
                    "lnp": lnp_encode(msg.frame_id, data).hex(),
                }
            )
    path = Path(__file__).with_name("vectors.json")
    path.write_text(json.dumps(out, indent=1) + "\n")
    print(f"{len(out['messages'])} vectors written to {path}")


if __name__ == "__main__":
    main()
