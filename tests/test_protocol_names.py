"""The host names messages and signals only as the DBC does: a walk over
every module of the host package finds each message and signal name it
uses (the first argument of frame_id, encode_message, _send, command,
_wait, choices; the keywords of _send and command; the keys of an
encode_message dict; `m["kind"] == "Name"` and the keys read from m under
it; the keys read from a reply _wait, command, ping or unpack_table
returned; the keys read from anything decode_message returned) and checks
each against the definition. A renamed signal fails here, naming the file
and line, not at run time on a brick."""

from __future__ import annotations

import ast
import re
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from cantools.database.can import Database

from brickrl.paths import ROOT
from brickrl.protocol import defs
from brickrl.protocol.dbcload import load_text

HOST = ROOT / "host" / "brickrl"
EXTRA_KEYS = {"kind"}  # the client adds the message's name to what it decodes
NAMED_FIRST = {"frame_id", "get_message_by_name", "encode_message", "_send", "command", "_wait", "choices"}
RETURNS = {"command": "Ack", "ping": "Pong", "unpack_table": "TableHeader"}


@dataclass(frozen=True)
class Use:
    where: str
    message: str | None  # None: a reply of any message
    signal: str | None  # None: the message name alone


def _str(node: ast.AST | None) -> str | None:
    return node.value if isinstance(node, ast.Constant) and isinstance(node.value, str) else None


def _called(node: ast.Call) -> str:
    f = node.func
    return f.attr if isinstance(f, ast.Attribute) else f.id if isinstance(f, ast.Name) else ""


def _kind_test(test: ast.AST) -> tuple[str, str] | None:
    """`v["kind"] == "Name"` anywhere in an if's test: (v, Name)."""
    for node in ast.walk(test):
        if isinstance(node, ast.Compare) and len(node.ops) == 1 and isinstance(node.ops[0], ast.Eq):
            left, right = node.left, node.comparators[0]
            if (
                isinstance(left, ast.Subscript)
                and isinstance(left.value, ast.Name)
                and _str(left.slice) == "kind"
                and _str(right)
            ):
                return left.value.id, str(_str(right))
    return None


def _keys(body: list[ast.stmt], var: str) -> Iterator[tuple[int, str]]:
    for stmt in body:
        for node in ast.walk(stmt):
            if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name) and node.value.id == var:
                key = _str(node.slice)
                if key is not None:
                    yield node.lineno, key


def _aliases(body: list[ast.stmt], var: str) -> set[str]:
    names = {var}
    for stmt in body:
        for node in ast.walk(stmt):
            if isinstance(node, ast.Assign) and isinstance(node.value, ast.Name) and node.value.id == var:
                names |= {t.id for t in node.targets if isinstance(t, ast.Name)}
    return names


def uses(path: Path) -> Iterator[Use]:
    tree = ast.parse(path.read_text())
    rel = path.relative_to(ROOT)
    for fn in ast.walk(tree):
        # calls: once, over the whole module; replies and kinds: within one function
        if not isinstance(fn, ast.FunctionDef | ast.AsyncFunctionDef | ast.Module):
            continue
        body = fn.body
        for node in ast.walk(fn):
            if isinstance(fn, ast.Module) and not isinstance(node, ast.Call):
                continue
            if not isinstance(fn, ast.Module) and isinstance(node, ast.Call):
                continue
            if isinstance(node, ast.Call) and _str(node.args[0] if node.args else None):
                name, msg = _called(node), str(_str(node.args[0]))
                if name in NAMED_FIRST:
                    yield Use(f"{rel}:{node.lineno}", msg, None)
                    if name in ("_send", "command"):
                        for kw in node.keywords:
                            if kw.arg:
                                yield Use(f"{rel}:{node.lineno}", msg, kw.arg)
                    if name == "choices" and _str(node.args[1] if len(node.args) > 1 else None):
                        yield Use(f"{rel}:{node.lineno}", msg, str(_str(node.args[1])))
                    if name == "encode_message" and len(node.args) > 1 and isinstance(node.args[1], ast.Dict):
                        for key in node.args[1].keys:
                            if _str(key):
                                yield Use(f"{rel}:{node.lineno}", msg, str(_str(key)))
            if isinstance(node, ast.If) and (hit := _kind_test(node.test)):
                var, msg = hit
                yield Use(f"{rel}:{node.lineno}", msg, None)
                for alias in _aliases(node.body, var):
                    for line, key in _keys(node.body, alias):
                        yield Use(f"{rel}:{line}", msg, key)
                    if alias != var:  # read later in the function, outside the if
                        for line, key in _keys(body, alias):
                            yield Use(f"{rel}:{line}", msg, key)
            if isinstance(node, ast.Assign) and isinstance(node.value, ast.Call):
                call = node.value
                name = _called(call)
                msg: str | None
                if name == "_wait" and _str(call.args[0] if call.args else None):
                    msg = _str(call.args[0])
                elif name in RETURNS:
                    msg = RETURNS[name]
                elif name == "decode_message":
                    msg = None
                else:
                    continue
                targets = [t for t in node.targets if isinstance(t, ast.Name)]
                targets += [
                    t.elts[0]  # head, table = unpack_table(...)
                    for t in node.targets
                    if isinstance(t, ast.Tuple) and t.elts and isinstance(t.elts[0], ast.Name)
                ]
                for t in targets:
                    assert isinstance(t, ast.Name)
                    for line, key in _keys(body, t.id):
                        yield Use(f"{rel}:{line}", msg, key)


def problems(db: Database) -> list[str]:
    signals = {m.name: {s.name for s in m.signals} for m in db.messages}
    every = set().union(*signals.values()) | EXTRA_KEYS
    out = []
    for path in sorted(HOST.rglob("*.py")):
        for use in uses(path):
            if use.message is not None and use.message not in signals:
                out.append(f"{use.where}: no message {use.message!r} in the DBC")
            elif use.signal is None:
                continue
            elif use.message is None and use.signal not in every:
                out.append(f"{use.where}: no signal {use.signal!r} in any message of the DBC")
            elif use.message is not None and use.signal not in signals[use.message] | EXTRA_KEYS:
                out.append(f"{use.where}: {use.message} has no signal {use.signal!r}")
    return out


def test_every_name_the_host_uses_is_in_the_dbc() -> None:
    found = [u for p in HOST.rglob("*.py") for u in uses(p)]
    assert len([u for u in found if u.signal]) > 40  # the walk sees the host's uses
    assert problems(defs.db()) == []


def test_a_renamed_signal_is_found_where_the_host_uses_it() -> None:
    text = defs.DBC_PATH.read_text().replace(" SG_ reward :", " SG_ reward_units :")
    text = re.sub(r"VAL_ (\d+) op ", r"VAL_ \1 opcode ", text).replace(" SG_ op :", " SG_ opcode :")
    # Control's op, Pair's and PairReply's
    text = text.replace('SG_ 388 op "Pair.op"', 'SG_ 388 opcode "Pair.opcode"')
    found = problems(load_text(text))
    assert any("brick/run.py" in p and "'reward'" in p for p in found), found
    assert any("monitor.py" in p and "'reward'" in p for p in found), found
    assert any("client.py" in p and "'op'" in p for p in found), found
