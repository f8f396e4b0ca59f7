"""The shared vectors (protocol/vectors.json): every message's exact bytes
on every transport, from the Python codecs and from the brick's C code."""

from __future__ import annotations

import json
import re

import pytest

from brickrl import fixedpoint as fp
from brickrl.paths import BUILD, ROOT
from brickrl.protocol import defs
from brickrl.protocol.framing import Deframer, lnp_encode, stream_encode
from brickrl.vectors import run_binary

VECTORS = json.loads((ROOT / "protocol" / "vectors.json").read_text())["messages"]
BRICK_RECEIVES = {"Ping", "Control", "SetParams", "SetSeed", "SetNode", "TableHeader"}
BRICK_SENDS = {"Ack", "Pong", "Telemetry", "Status", "Sensors", "Error", "TableHeader"}


def test_every_message_has_vectors() -> None:
    assert {v["name"] for v in VECTORS} == {m.name for m in defs.db().messages}
    assert {m.name for m in defs.db().messages} == BRICK_RECEIVES | BRICK_SENDS


@pytest.mark.parametrize("v", VECTORS, ids=lambda v: f"{v['name']}-{v['data'][:6]}")
def test_python_codecs_match_vectors(v: dict) -> None:
    msg = defs.db().get_message_by_name(v["name"])
    data = bytes.fromhex(v["data"])
    assert msg.encode(v["signals"]) == data
    assert msg.decode(data, decode_choices=False) == v["signals"]
    assert stream_encode(v["id"], data).hex() == v["stream"]
    assert lnp_encode(v["id"], data).hex() == v["lnp"]
    assert Deframer().feed(bytes.fromhex(v["stream"])) == [(v["id"], data)]
    assert Deframer(lnp=True).feed(bytes.fromhex(v["lnp"])) == [(v["id"], data)]


def _protovec(lines: list[str]) -> list[str]:
    return run_binary([BUILD / "host" / "protovec"], "\n".join(lines) + "\n").splitlines()


def test_c_framings_match_vectors() -> None:
    out = _protovec([f"frame {v['id']} {v['data']}" for v in VECTORS])
    assert len(out) == 4 * len(VECTORS)
    for i, v in enumerate(VECTORS):
        stream, parsed_s, lnp, parsed_l = out[4 * i : 4 * i + 4]
        assert stream == f"stream {v['stream']}"
        assert lnp == f"lnp {v['lnp']}"
        assert parsed_s.split() == ["parsed-stream", str(v["id"]), v["data"]][: 3 if v["data"] else 2]
        assert parsed_l.split() == ["parsed-lnp", str(v["id"]), v["data"]][: 3 if v["data"] else 2]


def test_c_message_codecs_match_vectors() -> None:
    lines, expect = [], []
    for v in VECTORS:
        msg = defs.db().get_message_by_name(v["name"])
        if v["name"] in BRICK_RECEIVES:
            lines.append(f"unpack {v['name']} {v['data']}")
            fields = " ".join(f"{s.name}={v['signals'][s.name]}" for s in msg.signals)
            expect.append(f"unpack {v['name']} 0 {fields}")
        if v["name"] in BRICK_SENDS:
            lines.append(f"pack {v['name']} " + " ".join(str(v["signals"][s.name]) for s in msg.signals))
            expect.append(f"pack {v['data']}")
    assert _protovec(lines) == expect


def test_generated_constants_follow_the_dbc() -> None:
    text = (BUILD / "gen" / "proto_consts.h").read_text()
    consts = dict(re.findall(r"#define PROTO_(\w+) (\d+)", text))
    assert int(consts["PROTOCOL_VERSION"]) == defs.PROTOCOL_VERSION
    assert int(consts["ISO_TP_TO_BRICK_BASE"]) == defs.TO_BRICK_BASE
    assert int(consts["UPLOAD_CMD"]) == defs.UPLOAD_CMD


def test_core_error_codes_are_the_protocol_status_codes() -> None:
    s = defs.STATUS
    assert (s["null"], s["bad_shape"], s["bad_state"], s["bad_action"], s["bad_param"]) == (
        fp.E_NULL,
        fp.E_SHAPE,
        fp.E_STATE,
        fp.E_ACTION,
        fp.E_PARAM,
    )
    assert set(defs.STATUS_TEXT) <= set(s)
