"""The DBC changed the ways a maintainer changes it: each change, applied to
a copy, either follows end to end (the brick built from the copy and the
host reading it agree on a live exchange) or fails the build with a
message naming what no longer fits. Never builds and silently disagrees.

Each build is the brick's shared library for the host (the code the
emulator runs) and the RCX's brick_link.o from h8300-hms-gcc 3.4.6; the
live exchange runs in a subprocess whose host reads the copy
(BRICKRL_DBC) and loads the library built from it (BRICKRL_BUILD)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from brickrl.paths import FIRMWARE, ROOT

DBC = (ROOT / "protocol" / "brickrl.dbc").read_text()


def _edit(*pairs: tuple[str, str]) -> str:
    text = DBC
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new)
    return text


CHANGES = {
    "a signal added to Ack": (
        _edit(
            ("BO_ 384 Ack: 8 BRICK", "BO_ 384 Ack: 9 BRICK"),
            (
                ' SG_ detail : 32|8@1+ (1,0) [0|255] "" HOST\n',
                ' SG_ detail : 32|8@1+ (1,0) [0|255] "" HOST\n SG_ extra : 40|8@1+ (1,0) [0|255] "" HOST\n',
            ),
        ),
        "ACK_code_follows_the_dbc",
    ),
    "Telemetry.reward renamed": (
        _edit((" SG_ reward :", " SG_ reward_units :")),
        "BRICKRL_MSGS_TELEMETRY_REWARD_BYTE",
    ),
    "SetParams.alpha widened to 16 bits": (
        _edit(
            ("BO_ 258 SetParams: 8 HOST", "BO_ 258 SetParams: 12 HOST"),
            (' SG_ task : 56|8@1+ (1,0) [0|255] "" BRICK', ' SG_ task : 64|8@1+ (1,0) [0|255] "" BRICK'),
            (" SG_ epsilon : 48|8@1+", " SG_ epsilon : 56|8@1+"),
            (" SG_ gamma : 40|8@1+", " SG_ gamma : 48|8@1+"),
            (" SG_ alpha : 32|8@1+ (1,0) [0|255]", " SG_ alpha : 32|16@1+ (1,0) [0|65535]"),
        ),
        "SET_PARAMS_ALPHA_is_wider_than_the_byte_the_code_keeps",
    ),
    "SetNode.new_node and Ack.detail widened to 16 bits": (
        _edit(
            # both fit the padding their messages have (SetNode 4 bytes, Ack 8)
            (" SG_ new_node : 16|8@1+ (1,0) [0|255]", " SG_ new_node : 16|16@1+ (1,0) [0|65535]"),
            (" SG_ detail : 32|8@1+ (1,0) [0|255]", " SG_ detail : 32|16@1+ (1,0) [0|65535]"),
        ),
        None,
    ),
    "Telemetry.reward made unsigned": (
        _edit((" SG_ reward : 48|8@1- (1,0) [-128|127]", " SG_ reward : 48|8@1+ (1,0) [0|255]")),
        "TELEMETRY_signed_signals_differ_from_the_code",
    ),
    "SetParams.alpha made signed": (
        _edit((" SG_ alpha : 32|8@1+ (1,0) [0|255]", " SG_ alpha : 32|8@1- (1,0) [-128|127]")),
        "SET_PARAMS_signed_signals_differ_from_the_code",
    ),
    "a Control op given one value twice": (
        _edit(('VAL_ 257 op 0 "start" 1 "stop"', 'VAL_ 257 op 0 "start" 0 "stop"')),
        "VAL_ 257 op: the value 0 is given twice",
    ),
    "SetNode moved from 260 to 0x1A4": (
        _edit(("BO_ 260 SetNode:", "BO_ 420 SetNode:"), ("CM_ BO_ 260 ", "CM_ BO_ 420 ")),
        None,
    ),
    "Control moved, an op renumbered, an ISO-TP base changed": (
        _edit(
            ("BO_ 257 Control:", "BO_ 266 Control:"),
            ("CM_ BO_ 257 ", "CM_ BO_ 266 "),
            ('VAL_ 257 op 0 "start" 1 "stop"', 'VAL_ 266 op 0 "start" 9 "stop"'),
            ('BA_ "IsoTpToBrickBase" 1536;', 'BA_ "IsoTpToBrickBase" 1280;'),
        ),
        None,
    ),
}

LIVE = r"""
import json
from brickrl.protocol import defs
from brickrl.protocol.client import ProtocolError
from brickrl.protocol.loopback import open_link

out = {}
with open_link("vcan") as link:
    c, b = link.client, link.brick
    out["pong"] = c.ping()["n_states"]
    c.control("stop")
    c.set_params(1, 1, 40, 115, 38)
    out["params"] = list(b.params())
    table = bytes((i * 7) & 0xFF for i in range(24 * 9))
    c.upload_table(table, 24, 9)
    out["uploaded"] = b.table() == table
    out["dumped"] = c.dump_table().table == table
    try:
        c.set_node(300)
        out["node_300"] = "accepted"
    except (ProtocolError, ValueError) as e:  # the brick's refusal, or cantools' (8 bits)
        out["node_300"] = f"{type(e).__name__}: {e}"
    out["node_after_300"] = b.so.bs_node()
    c.set_node(5)
    c.node = 5
    out["node"] = b.so.bs_node()
    ack = c.command("Control", op=defs.OPS["stop"])
    out["ack_len"] = defs.db().get_message_by_name("Ack").length
    out["ack_keys"] = sorted(ack)
print(json.dumps(out))
"""


def _build(tmp: Path, dbc: Path) -> subprocess.CompletedProcess[str]:
    py = Path(sys.executable)
    targets = [str(tmp / "host" / "libbrick.so"), str(tmp / "rcx" / "app" / "brick_link.o")]
    return subprocess.run(
        ["make", "-s", "-C", str(FIRMWARE), *targets, f"BUILD={tmp}", f"DBC={dbc}", f"PYTHON={py}"],
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.mark.parametrize("change", list(CHANGES))
def test_a_dbc_change_follows_or_fails_the_build_clearly(tmp_path: Path, change: str) -> None:
    text, complaint = CHANGES[change]
    dbc = tmp_path / "brickrl.dbc"
    dbc.write_text(text)
    built = _build(tmp_path, dbc)
    if complaint is not None:
        assert built.returncode != 0, f"{change}: built, but the brick's code cannot follow it"
        assert complaint in built.stderr, built.stderr[-2000:]
        # where: the brick's code that cannot follow, or the DBC's own line
        line = next(n for n, t in enumerate(text.splitlines(), 1) if t.startswith("VAL_ 257 "))
        assert "brick_link.c" in built.stderr or f"brickrl.dbc:{line}:" in built.stderr, built.stderr[-2000:]
        if "reward made unsigned" in change:
            assert "TELEMETRY_REWARD_is_signed_in_the_code_not_in_the_dbc" in built.stderr
        return
    assert built.returncode == 0, built.stderr[-3000:]
    env = os.environ | {"BRICKRL_DBC": str(dbc), "BRICKRL_BUILD": str(tmp_path)}
    run = subprocess.run(
        [sys.executable, "-c", LIVE], capture_output=True, text=True, env=env, timeout=300, cwd=ROOT
    )
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout.splitlines()[-1])
    assert out["pong"] == 24 and out["params"] == [1, 1, 40, 115, 38]
    assert out["uploaded"] and out["dumped"]
    assert out["node"] == 5
    assert out["node_300"] != "accepted" and out["node_after_300"] == 1
    if "16 bits" in change:  # the host could say 300: the brick refused it
        assert "ProtocolError" in out["node_300"] and "bad_node" in out["node_300"], out["node_300"]
    assert out["ack_keys"] == ["cmd", "detail", "kind", "node", "seq", "status"] or out["ack_keys"] == [
        "cmd",
        "detail",
        "node",
        "seq",
        "status",
    ]
