"""Everything the host knows about the protocol, read from the DBC: message
layouts, ids, status names and the global attributes. Nothing is copied."""

from __future__ import annotations

import os
from functools import lru_cache
from importlib.resources import files
from pathlib import Path

from cantools.database.can import Database

from brickrl.paths import ROOT

from .dbcload import load_text

# A checkout reads the repository's one DBC (protocol/brickrl.dbc); an
# installed package the copy its build step put beside this module.
# BRICKRL_DBC points both at another definition (the tests that change the
# DBC and check that host and brick follow).
_CHECKOUT_DBC = ROOT / "protocol" / "brickrl.dbc"
_OVERRIDE = os.environ.get("BRICKRL_DBC")
if _OVERRIDE:
    DBC_PATH = Path(_OVERRIDE)
elif _CHECKOUT_DBC.is_file():
    DBC_PATH = _CHECKOUT_DBC
else:
    DBC_PATH = Path(str(files(__package__) / "brickrl.dbc"))


@lru_cache(maxsize=1)
def db() -> Database:
    if _OVERRIDE or DBC_PATH is _CHECKOUT_DBC:
        return load_text(DBC_PATH.read_text())
    return load_text((files(__package__) / "brickrl.dbc").read_text())


def attr(name: str) -> int:
    return int(db().dbc.attributes[name].value)


def frame_id(message: str) -> int:
    return int(db().get_message_by_name(message).frame_id)


def choices(message: str, signal: str) -> dict[str, int]:
    sig = db().get_message_by_name(message).get_signal_by_name(signal)
    return {str(name): int(value) for value, name in sig.choices.items()}


def status_name(code: int) -> str:
    for name, value in choices("Ack", "status").items():
        if value == code:
            return name
    return f"status {code}"


PROTOCOL_VERSION = attr("ProtocolVersion")
BROADCAST = attr("BroadcastNode")
MAX_NODE = attr("MaxNode")
TABLE_FORMAT_INT8 = attr("TableFormatInt8")
UPLOAD_CMD = attr("UploadCmd")
TO_BRICK_BASE = attr("IsoTpToBrickBase")
TO_HOST_BASE = attr("IsoTpToHostBase")
MAX_TABLE_CELLS = attr("MaxTableCells")  # the largest table a brick holds (the seeker's 72 x 9)
# The brick's unsolicited traffic (protocol/README.md, "Link discipline"):
TELEMETRY_EVERY_STEPS = attr("TelemetryEverySteps")  # a Telemetry every this many control steps
SENSORS_EVERY_STEPS = attr("SensorsEverySteps")
STATUS_PERIOD_MS = attr("StatusPeriodMs")
HOST_WINDOW_MS = attr("HostWindowMs")  # after a host frame the brick sends only replies this long
AUTH_HOLDOFF_MS = attr("AuthHoldoffMs")  # after a bad tag the brick checks none this long
XFER_IDLE_MS = attr("XferIdleMs")  # a transfer with no frame of it this long has ended
HEADER_LEN = db().get_message_by_name("TableHeader").length
OPS = choices("Control", "op")
TASKS = choices("SetParams", "task")  # task name -> the id SetParams carries
MODES = choices("Status", "mode")  # learn, greedy
STATUS = choices("Ack", "status")

STATUS_TEXT = {
    "ok": "ok",
    "bad_shape": "the table's shape does not match the brick's",
    "bad_state": "state index out of range",
    "bad_action": "action index out of range",
    "bad_param": "a parameter is out of range",
    "bad_crc": "the table's CRC does not match its bytes",
    "bad_length": "wrong length (a message or transfer was cut short or too long)",
    "bad_version": "protocol version mismatch",
    "bad_format": "unknown table number format",
    "busy": "the brick is busy with another transfer",
    "unknown_command": "the brick does not know this command",
    "store_corrupt": "the brick's persistent memory holds no valid table",
    "bad_node": "node id out of range",
    "bad_op": "unknown control operation",
    "node_taken": "another brick answers on that node id",
    "not_paired": "the brick is not paired: an RCX gets its key when `make flash` builds it in; "
    "an emulator takes --key-file, or `brickrl pair` while it runs with --pair-open",
    "unsigned": "the frame carried no signature, and the brick is paired",
    "bad_tag": "the frame's signature is not of the brick's key (another host's, or damaged)",
    "stale": "the frame's counter is not above the last the brick took (a replay, or an old frame)",
    "pair_closed": "the brick takes a new key only while a hand is on it (the emulator's --pair-open; "
    "an RCX takes none over the air: `make flash` builds the key in)",
}
