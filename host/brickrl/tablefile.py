"""Self-describing table files: shape, number format, version and CRC
travel with the bytes, so a dump read back is checked before it is used."""

from __future__ import annotations

import binascii
import json
from pathlib import Path

from . import fixedpoint as fp

FORMAT = "int8 q7.0 (1 LSB = 1 reward unit), row-major states x actions"
VERSION = 1


def crc16(data: bytes) -> int:
    return binascii.crc_hqx(data, 0xFFFF)


def write_table(
    path: Path,
    table: bytes,
    n_states: int,
    n_actions: int,
    params: fp.Params,
    extra: dict[str, object] | None = None,
) -> None:
    doc = {
        "version": VERSION,
        "shape": [n_states, n_actions],
        "format": FORMAT,
        "params": params.as_dict(),
        "crc16": f"{crc16(table):04x}",
        "table": table.hex(),
    } | (extra or {})
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(doc, indent=1) + "\n")
    tmp.replace(path)  # atomic: a reader never sees half a file


def read_table(path: Path) -> tuple[bytes, int, int]:
    """Table, states, actions; ValueError naming the problem and its byte offset."""
    try:
        raw = path.read_bytes()
    except OSError as e:
        raise ValueError(f"{path}: cannot read ({e.strerror})") from e

    def at(key: str) -> int:
        i = raw.find(f'"{key}"'.encode())
        return max(i, 0)

    try:
        doc = json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not a table file (not UTF-8 text at byte {e.start})") from e
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not a table file (invalid JSON at byte {e.pos}: {e.msg})") from e
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: not a table file (no JSON object at byte 0)")
    for key in ("version", "shape", "table", "crc16"):
        if key not in doc:
            raise ValueError(f"{path}: not a table file (no {key!r} field; read up to byte {len(raw)})")
    if doc["version"] != VERSION:
        raise ValueError(
            f"{path}: table file version {doc['version']} at byte {at('version')}, this tool reads {VERSION}"
        )
    try:
        ns, na = (int(x) for x in doc["shape"])
        table = bytes.fromhex(doc["table"])
        crc = int(doc["crc16"], 16)
    except (ValueError, TypeError) as e:
        raise ValueError(f"{path}: not a table file (bad field near byte {at('shape')}: {e})") from e
    if len(table) != ns * na:
        raise ValueError(f"{path}: {len(table)} table bytes for shape {ns}x{na} at byte {at('table')}")
    if crc16(table) != crc:
        raise ValueError(
            f"{path}: CRC {crc16(table):04x} does not match the recorded {crc:04x} "
            f"(table at byte {at('table')})"
        )
    return table, ns, na
