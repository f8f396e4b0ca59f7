"""The shared vectors (protocol/vectors.json): every message's exact bytes
on every transport, from the Python codecs and from the brick's C code."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from cantools.database.can.c_source import camel_to_snake_case

from brickrl.core import fixedpoint as fp
from brickrl.paths import BUILD, ROOT
from brickrl.protocol import auth, defs
from brickrl.protocol.buses import LnpBus
from brickrl.protocol.cbrick import CBrick
from brickrl.protocol.framing import Deframer, lnp_checksum, lnp_encode, stream_encode
from brickrl.protocol.mac import MacKey
from brickrl.tasks.vectors import run_binary

ALL = json.loads((ROOT / "protocol" / "vectors.json").read_text())
VECTORS, LNP, SIGNED, PAIRING = ALL["messages"], ALL["lnp"], ALL["signed"], ALL["pairing"]
BRICK_RECEIVES = {"Ping", "Control", "SetParams", "SetSeed", "SetNode", "TableHeader"}
BRICK_RECEIVES |= {"XferBegin", "UpChunk", "XferCheck", "XferResend", "Pair", "AuthTrailer"}
BRICK_SENDS = {"Ack", "Pong", "Telemetry", "Status", "Sensors", "Error", "TableHeader"}
BRICK_SENDS |= {"XferState", "DownChunk", "AuthTrailer", "PairReply"}


def test_every_message_has_vectors() -> None:
    assert {v["name"] for v in VECTORS} == {m.name for m in defs.db().messages}
    assert {m.name for m in defs.db().messages} == BRICK_RECEIVES | BRICK_SENDS
    assert ALL["protocol_version"] == defs.PROTOCOL_VERSION == 5
    # signed vectors both ways, bound and unbound, and a signed table transfer
    assert {v["direction"] for v in SIGNED} == {auth.TO_BRICK, auth.TO_HOST}
    assert {v["bind"] != auth.UNBOUND.hex() for v in SIGNED} == {True, False}
    assert defs.frame_id("TableHeader") in {v["id"] for v in SIGNED}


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


@pytest.mark.parametrize("v", SIGNED, ids=lambda v: v["what"])
def test_python_seals_every_signed_vector(v: dict) -> None:
    key, body, bind = MacKey(bytes.fromhex(v["key"])), bytes.fromhex(v["body"]), bytes.fromhex(v["bind"])
    frame = bytes.fromhex(v["frame"])
    assert auth.seal(key, v["direction"], v["id"], body, v["counter"], bind) == frame
    trailer = defs.db().decode_message("AuthTrailer", frame[len(body) :])
    assert trailer["counter"] == v["counter"] and len(frame) == len(body) + auth.TRAILER
    assert auth.open_frame(key, v["direction"], v["id"], frame, [bind]) == (body, v["counter"], bind)
    # the tag covers direction, id, body, counter and bind: any other opens nothing
    other = bytes(b ^ 1 for b in bind)
    assert auth.open_frame(key, v["direction"], v["id"], frame, [other]) is None
    assert auth.open_frame(key, 1 - v["direction"], v["id"], frame, [bind]) is None
    assert auth.open_frame(key, v["direction"], v["id"] ^ 1, frame, [bind]) is None
    for at in (0, len(body) - 1, len(body), len(frame) - 1):  # a body byte, the counter, the tag
        damaged = bytearray(frame)
        damaged[at] ^= 0x20
        assert auth.open_frame(key, v["direction"], v["id"], bytes(damaged), [bind]) is None
    wrong_key = MacKey(bytes(b ^ 0x80 for b in bytes.fromhex(v["key"])))
    assert auth.open_frame(wrong_key, v["direction"], v["id"], frame, [bind]) is None


def _signed(what: str) -> dict:
    return next(v for v in SIGNED if v["what"] == what)


def _brick_frames(brick: CBrick) -> list[tuple[int, bytes]]:
    """What the brick sent, without ISO-TP's own (unsigned) frames."""
    isotp = range(defs.TO_HOST_BASE, defs.TO_HOST_BASE + defs.MAX_NODE + 1)
    return [(i, d) for i, d in brick.tx_frames() if i not in isotp]


def _opened(key: MacKey, can_id: int, data: bytes, bind: bytes) -> dict[str, int]:
    got = auth.open_frame(key, auth.TO_HOST, can_id, data, [bind])
    assert got is not None, f"frame {can_id:#x} not signed by the brick under the key, bound to {bind.hex()}"
    return {k: int(v) for k, v in defs.db().decode_message(can_id, got[0], decode_choices=False).items()}


def _isotp_to_brick(brick: CBrick, node: int, payload: bytes) -> None:
    """A transfer as 64-byte ISO-TP frames (first, then consecutive)."""
    to_brick = defs.TO_BRICK_BASE + node
    brick.rx_frame(to_brick, bytes([0x10 | (len(payload) >> 8), len(payload) & 0xFF]) + payload[:62])
    pos, sn = 62, 1
    while pos < len(payload):
        brick.rx_frame(to_brick, bytes([0x20 | sn]) + payload[pos : pos + 63])
        pos, sn = pos + 63, (sn + 1) & 0xF


def test_the_c_brick_takes_the_signed_vectors_and_signs_as_python_does() -> None:
    params_v, ack_v = _signed("SetParams from the host"), _signed("its Ack, bound to its tag")
    ping_v, upload_v = _signed("a Ping, its counter a nonce"), _signed("a table upload, signed whole")
    key = MacKey(bytes.fromhex(params_v["key"]))
    tag = {v["what"]: bytes.fromhex(v["frame"])[-auth.TAG :] for v in SIGNED}
    fid, status = defs.frame_id, defs.STATUS
    b = CBrick(node=1, frame_len=64)  # not paired: the vectors' key is built in below
    b.so.bs_set_time(0)
    b.tx_frames()
    assert not b.paired()
    b.rx_frame(params_v["id"], bytes.fromhex(params_v["frame"]))
    assert _brick_frames(b) == [] and b.errors() == 1  # not_paired, refused in silence

    b.so.bs_builtin_key(bytes.fromhex(params_v["key"]))  # as a program built with the key
    assert b.paired()

    # the host's SetParams: the brick's tag over it is Python's, so it is applied
    before = b.params()
    damaged = bytearray.fromhex(params_v["frame"])
    damaged[-1] ^= 1
    b.rx_frame(params_v["id"], bytes(damaged))
    assert _brick_frames(b) == [] and b.errors() == 2  # bad_tag, in silence
    assert b.params() == before
    b.rx_frame(params_v["id"], bytes.fromhex(params_v["frame"]))  # within the hold-off: not checked
    assert _brick_frames(b) == [] and b.errors() == 3 and b.params() == before
    b.so.bs_set_time(defs.AUTH_HOLDOFF_MS)
    b.rx_frame(params_v["id"], bytes.fromhex(params_v["frame"]))
    [(i, d)] = _brick_frames(b)
    assert b.params() == bytes([0, 0, 32, 115, 25])
    # its Ack is the vector's body, signed as the vector is (its counter the brick's own)
    body, counter = d[: -auth.TRAILER], int.from_bytes(d[-auth.TRAILER : -auth.TAG], "little")
    assert (i, body.hex()) == (ack_v["id"], ack_v["body"])
    bind = bytes.fromhex(ack_v["bind"])
    assert bind == tag[params_v["what"]]
    assert d == auth.seal(key, ack_v["direction"], ack_v["id"], body, counter, bind)
    assert b.counters()[0] == params_v["counter"]
    b.rx_frame(params_v["id"], bytes.fromhex(params_v["frame"]))  # a replay: its counter is used
    assert _brick_frames(b) == [] and b.errors() == 4  # stale, in silence

    # the Ping: its counter a nonce, below the last taken, and answered
    b.rx_frame(ping_v["id"], bytes.fromhex(ping_v["frame"]))
    [(i, d)] = _brick_frames(b)
    pong = _opened(key, i, d, tag[ping_v["what"]])
    assert i == fid("Pong") and (pong["seq"], pong["paired"]) == (4, 1)
    assert pong["counter"] == params_v["counter"]

    # the table upload, signed whole, by ISO-TP
    _isotp_to_brick(b, 1, bytes.fromhex(upload_v["frame"]))
    acks = [(i, d) for i, d in _brick_frames(b) if i == fid("Ack")]
    assert [_opened(key, i, d, tag[upload_v["what"]])["status"] for i, d in acks] == [status["ok"]]
    assert b.counters()[0] == upload_v["counter"]

    # the brick's unasked frames (Status, as the Telemetry vector) are bound to nothing
    b.so.bs_set_time(10 * defs.STATUS_PERIOD_MS)
    b.so.bs_poll()
    unasked = [(i, d) for i, d in _brick_frames(b) if i == fid("Status")]
    assert unasked and all(_opened(key, i, d, auth.UNBOUND)["node"] == 1 for i, d in unasked)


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
    # given the text, the complaint names the signal's line
    with pytest.raises(SystemExit, match=f"^brickrl.dbc:4: M.x: .*{complaint}"):
        gen.header(cantools.database.load_string(dbc, "dbc"), dbc)


def test_gen_refuses_a_choice_given_twice_naming_its_line(tmp_path: Path) -> None:
    from protocol import gen

    text = (ROOT / "protocol" / "brickrl.dbc").read_text()
    for old, new, what in (
        ('VAL_ 261 dir 0 "upload" 1 "dump"', 'VAL_ 261 dir 0 "upload" 1 "upload"', "the name upload"),
        ('VAL_ 261 dir 0 "upload" 1 "dump"', 'VAL_ 261 dir 1 "upload" 1 "dump"', "the value 1"),
    ):
        dbc = tmp_path / "twice.dbc"
        dbc.write_text(text.replace(old, new))
        line = next(n for n, t in enumerate(text.splitlines(), 1) if t.startswith("VAL_ 261 "))
        with pytest.raises(SystemExit, match=f"twice.dbc:{line}: VAL_ 261 dir: {what} is given twice"):
            gen.generate(tmp_path / "out", dbc)
        assert not (tmp_path / "out" / "brickrl_msgs.h").exists()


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


def test_the_c_brick_pairs_as_the_pairing_vector_says() -> None:
    """The brick's half of a pairing (C: SHA-256, X25519, the masks and the
    key) gives the vector's bytes, which Python's half made."""
    v = PAIRING
    frames = {f["what"]: (f["id"], bytes.fromhex(f["frame"])) for f in v["frames"]}
    key = MacKey(bytes.fromhex(v["key"]))
    b = CBrick(node=1, frame_len=64)
    b.tx_frames()
    b.give_entropy(bytes.fromhex(v["brick_entropy"]))
    b.hand_on()
    b.rx_frame(*frames["Pair code"])
    assert _brick_frames(b) == [frames["PairReply code"]]
    assert b.pair_code() == v["code"]  # on the brick's display
    b.rx_frame(*frames["Pair key"])
    assert _brick_frames(b) == [frames["PairReply key"]]
    assert not b.paired()
    confirm_id, confirm = frames["Pair confirm, signed with the key"]
    b.rx_frame(confirm_id, confirm)
    [(i, d)] = _brick_frames(b)
    assert i == defs.frame_id("Ack")
    assert _opened(key, i, d, confirm[-auth.TAG :])["status"] == defs.STATUS["ok"]
    assert b.paired() and b.pair_code() is None


def test_every_frame_has_a_can_fd_length_signed_or_not() -> None:
    """A message alone, or with its 8-byte trailer, is a CAN FD frame (0-8,
    12, 16, 20, 24, 32, 48, 64): the DBC's lengths are chosen so (the bytes
    after the last signal are padding); a Pair key and its PairReply carry
    a masked public key, padded to 48."""
    from brickrl.protocol.framing import is_fd_length

    trailer = defs.db().get_message_by_name("AuthTrailer").length
    variable = {"UpChunk", "DownChunk", "TableHeader", "AuthTrailer"}  # chunks: the sizer picks FD lengths
    for m in defs.db().messages:
        if m.name in variable:
            continue
        assert is_fd_length(m.length), m.name
        assert is_fd_length(m.length + trailer), f"{m.name}: {m.length} + {trailer}"
    for f in PAIRING["frames"]:
        assert is_fd_length(len(bytes.fromhex(f["frame"]))), f["what"]
    for v in SIGNED:
        if "table" not in v["what"]:  # a signed table transfer travels in chunks
            assert is_fd_length(len(bytes.fromhex(v["frame"]))), v["what"]
