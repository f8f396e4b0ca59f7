"""The shared vectors (protocol/vectors.json): every message's exact bytes
on every transport, from the Python codecs and from the brick's C code."""

from __future__ import annotations

import json
import re

import pytest
from cantools.database.can.c_source import camel_to_snake_case

from brickrl import fixedpoint as fp
from brickrl.paths import BUILD, ROOT
from brickrl.protocol import defs
from brickrl.protocol.buses import LnpBus
from brickrl.protocol.framing import Deframer, lnp_checksum, lnp_encode, stream_encode
from brickrl.vectors import run_binary

ALL = json.loads((ROOT / "protocol" / "vectors.json").read_text())
VECTORS, LNP = ALL["messages"], ALL["lnp"]
BRICK_RECEIVES = {"Ping", "Control", "SetParams", "SetSeed", "SetNode", "TableHeader"}
BRICK_RECEIVES |= {"XferBegin", "UpChunk", "XferCheck", "XferResend"}
BRICK_SENDS = {"Ack", "Pong", "Telemetry", "Status", "Sensors", "Error", "TableHeader"}
BRICK_SENDS |= {"XferState", "DownChunk"}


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


@pytest.mark.parametrize("case", LNP["streams"], ids=lambda c: c["what"])
def test_the_host_lnp_link_drops_its_echo_and_takes_the_right_frames(case: dict) -> None:
    bus = LnpBus("loop://", keepalive=None)
    try:
        bus._echo += bytes.fromhex(case["sent"])  # as if just written to the tower
        rest = bus._drop_echo(bytes.fromhex(case["echo"] + case["from_brick"]))
        assert [[i, d.hex()] for i, d in bus._deframer.feed(rest)] == case["frames"]
    finally:
        bus.shutdown()


@pytest.mark.parametrize("case", LNP["streams"], ids=lambda c: c["what"])
def test_the_c_lnp_parser_takes_the_same_frames(case: dict) -> None:
    # the emulated brick's side: it hears no tower echo, only the damage
    out = _protovec([f"feed {case['from_brick']}"])
    got = [line.split()[1:] for line in out if line.startswith("parsed-lnp")]
    assert got == [[str(i), d] for i, d in case["frames"]]


def test_the_rcx_payload_decoder_and_the_host_agree_on_every_payload() -> None:
    # on the RCX brickOS checks the LNP sum; the payload's id and CRC-16 are ours
    out = _protovec([f"payload {c['payload']}" for c in LNP["payloads"]])
    for case, line in zip(LNP["payloads"], out, strict=True):
        want = (
            ["payload", "rejected"]
            if case["frame"] is None
            else ["payload", str(case["frame"][0]), case["frame"][1]]
        )
        assert line.split() == want, case["what"]
        head = bytes([0xF0, len(bytes.fromhex(case["payload"]))]) + bytes.fromhex(case["payload"])
        host = Deframer(lnp=True).feed(head + bytes([lnp_checksum(head)]))
        assert host == (
            [] if case["frame"] is None else [(case["frame"][0], bytes.fromhex(case["frame"][1]))]
        )


def _layout() -> dict[str, int]:
    text = (BUILD / "gen" / "brickrl_msgs.h").read_text()
    return {
        k: int(v, 0) for k, v in re.findall(r"#define BRICKRL_MSGS_(\w+) \(?(0x[0-9a-f]+|\d+)u?\)?", text)
    }


def test_the_bricks_byte_layout_reads_every_vector_as_cantools_wrote_it() -> None:
    # the brick reads and writes signals at the bytes brickrl_msgs.h names;
    # those bytes must hold each vector's values, as cantools encoded them
    layout = _layout()
    for v in VECTORS:
        msg = defs.db().get_message_by_name(v["name"])
        m = camel_to_snake_case(v["name"]).upper()
        data = bytes.fromhex(v["data"])
        assert layout[f"{m}_FRAME_ID"] == v["id"] and layout[f"{m}_LENGTH"] == len(data)
        for sig in msg.signals:
            at, size = layout[f"{m}_{sig.name.upper()}_BYTE"], layout[f"{m}_{sig.name.upper()}_SIZE"]
            raw = int.from_bytes(data[at : at + size], "little", signed=sig.is_signed)
            if sig.length < 8:  # bits inside one byte, beside others
                name = f"{m}_{sig.name.upper()}"
                raw = (raw >> layout[f"{name}_SHIFT"]) & layout[f"{name}_MASK"]
            assert raw == v["signals"][sig.name], (v["name"], sig.name)


@pytest.mark.parametrize(
    "signal, complaint",
    [
        ('SG_ x : 0|16@0+ (1,0) [0|0] "" BRICK', "little-endian"),
        ('SG_ x : 4|8@1+ (1,0) [0|0] "" BRICK', "whole bytes"),
        ('SG_ x : 0|12@1+ (1,0) [0|0] "" BRICK', "whole bytes"),
        ('SG_ x : 6|4@1+ (1,0) [0|0] "" BRICK', "inside one byte"),
        ('SG_ x : 0|8@1+ (2,0) [0|0] "" BRICK', "raw integers"),
    ],
)
def test_gen_refuses_signals_the_brick_cannot_carry(signal: str, complaint: str) -> None:
    import cantools
    from protocol import gen

    dbc = f'VERSION ""\nBU_: HOST BRICK\nBO_ 256 M: 8 HOST\n {signal}\n'
    with pytest.raises(SystemExit, match=complaint):
        gen.header(cantools.database.load_string(dbc, "dbc"))


def test_generated_constants_follow_the_dbc() -> None:
    text = (BUILD / "gen" / "proto_consts.h").read_text()
    consts = dict(re.findall(r"#define PROTO_(\w+) (\d+)", text))
    assert int(consts["PROTOCOL_VERSION"]) == defs.PROTOCOL_VERSION
    assert int(consts["ISO_TP_TO_BRICK_BASE"]) == defs.TO_BRICK_BASE
    assert int(consts["UPLOAD_CMD"]) == defs.UPLOAD_CMD
    assert int(consts["MAX_TABLE_CELLS"]) == defs.MAX_TABLE_CELLS == 72 * 9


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


def test_the_specs_id_table_is_the_dbcs() -> None:
    from protocol import gen

    readme = (ROOT / "protocol" / "README.md").read_text()
    assert gen.id_table(defs.db()) in readme, "protocol/README.md is stale: run `protocol/gen.py --readme`"


def test_shared_choice_tables_are_written_once() -> None:
    text = (ROOT / "protocol" / "brickrl.dbc").read_text()
    assert defs.choices("Error", "code") == defs.choices("Ack", "status")
    assert defs.choices("Status", "mode") == defs.choices("Pong", "mode")
    assert text.count('"bad_crc"') == 1 and text.count('"greedy"') == 2  # Control.op's and Pong.mode's
