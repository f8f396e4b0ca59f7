"""Self-describing table files: shape, number format, version and CRC
travel with the bytes, so a dump read back is checked before it is used."""

from __future__ import annotations

import json
from pathlib import Path

from brickrl.core import fixedpoint as fp
from brickrl.tables import validate
from brickrl.tables.format import FORMAT, VERSION, crc16

__all__ = ["FORMAT", "VERSION", "crc16", "read_table", "read_table_doc", "table_text", "write_table"]


def table_text(
    table: bytes, n_states: int, n_actions: int, params: fp.Params, extra: dict[str, object] | None = None
) -> str:
    """A table file's whole text: shape, number format, version and CRC with the bytes."""
    doc = {
        "version": VERSION,
        "shape": [n_states, n_actions],
        "format": FORMAT,
        "params": params.as_dict(),
        "crc16": f"{crc16(table):04x}",
        "table": table.hex(),
    } | (extra or {})
    return json.dumps(doc, indent=1) + "\n"


def write_table(
    path: Path,
    table: bytes,
    n_states: int,
    n_actions: int,
    params: fp.Params,
    extra: dict[str, object] | None = None,
) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(table_text(table, n_states, n_actions, params, extra))
    tmp.replace(path)  # atomic: a reader never sees half a file


def read_table(path: Path) -> tuple[bytes, int, int]:
    """Table, states, actions; ValueError naming the problem and its byte offset."""
    table, ns, na, _ = read_table_doc(path)
    return table, ns, na


def read_table_doc(path: Path) -> tuple[bytes, int, int, dict]:
    """Table, states, actions and the whole document, read once and checked
    field by field (brickrl.tables.validate): ValueError naming the problem."""
    raw = validate.read_regular(path, "table file", validate.MAX_TABLE_FILE)

    def at(key: str) -> int:
        i = raw.find(f'"{key}"'.encode())
        return max(i, 0)

    try:
        doc = validate.loads_json(raw.decode("utf-8"))
    except UnicodeDecodeError as e:
        raise ValueError(f"{path}: not a table file (not UTF-8 text at byte {e.start})") from e
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not a table file (invalid JSON at byte {e.pos}: {e.msg})") from e
    except ValueError as e:  # NaN, Infinity, an integer of thousands of digits, deep nesting
        raise ValueError(f"{path}: not a table file (invalid JSON: {e})") from e
    if not isinstance(doc, dict):
        raise ValueError(f"{path}: not a table file (no JSON object at byte 0)")
    for key in ("version", "shape", "table", "crc16"):
        if key not in doc:
            raise ValueError(f"{path}: not a table file (no {key!r} field; read up to byte {len(raw)})")
    if isinstance(doc["version"], bool) or doc["version"] != VERSION:
        raise ValueError(
            f"{path}: table file version {validate.show(doc['version'])} at byte {at('version')}, "
            f"this tool reads {VERSION}"
        )
    ns, na = validate.table_meta(doc, f"{path} (near byte {at('shape')})", ("format",), "steps")
    hexed = doc["table"]
    if not isinstance(hexed, str) or not all(c in "0123456789abcdefABCDEF" for c in hexed) or len(hexed) % 2:
        raise validate.InputError("table", hexed, "hex digits, two per cell", f"{path} (byte {at('table')})")
    table = bytes.fromhex(hexed)
    crc = int(doc["crc16"], 16)
    if len(table) != ns * na:
        raise ValueError(f"{path}: {len(table)} table bytes for shape {ns}x{na} at byte {at('table')}")
    if crc16(table) != crc:
        raise ValueError(
            f"{path}: CRC {crc16(table):04x} does not match the recorded {crc:04x} "
            f"(table at byte {at('table')})"
        )
    return table, ns, na, doc
