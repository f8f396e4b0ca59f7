"""The Chaskey-12 MAC (firmware/core/mac.c, host/brickrl/protocol/mac.py):
the published vectors, the C on the host (ASan+UBSan) and on ARM under
qemu-arm against the Python, and the RCX object's size and needs."""

from __future__ import annotations

import json
import random
import struct
import subprocess
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from brickrl.paths import ARM_BUILD, HOST_BUILD, RCX_BUILD
from brickrl.protocol.mac import KEY_BYTES, TAG_BYTES, MacKey

VECTORS = json.loads((Path(__file__).parent / "data" / "mac_vectors.json").read_text())
REF_KEY = bytes.fromhex(VECTORS["key_hex"])


def _words_to_tag(words: list[str]) -> bytes:
    return struct.pack("<4I", *(int(w, 16) for w in words))


def _need(path: Path) -> Path:
    if not path.exists():
        pytest.fail(f"{path} missing: run `make firmware` (make test does) before pytest")
    return path


@pytest.fixture(scope="module")
def host_macvec() -> list[str]:
    return [str(_need(HOST_BUILD / "macvec"))]


@pytest.fixture(scope="module")
def arm_macvec() -> list[str]:
    return ["qemu-arm", str(_need(ARM_BUILD / "macvec.elf"))]


def _run(cmd: list[str], lines: list[str]) -> list[str]:
    res = subprocess.run(cmd, input="\n".join(lines) + "\n", capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stderr[-2000:]
    out = res.stdout.splitlines()
    assert len(out) == len(lines), out[-3:]
    return out


def _hex(b: bytes) -> str:
    return b.hex() or "-"


def test_key_words_are_the_reference_key() -> None:
    assert struct.pack("<4I", *(int(w, 16) for w in VECTORS["key_words"])) == REF_KEY


@pytest.mark.parametrize(("table", "rounds"), [("chaskey12", 12), ("chaskey8", 8)])
def test_python_reproduces_every_published_vector(table: str, rounds: int) -> None:
    key = MacKey(REF_KEY, rounds=rounds)
    assert len(VECTORS[table]) == 64
    for i, words in enumerate(VECTORS[table]):
        assert key.tag(bytes(range(i))) == _words_to_tag(words), f"{table} vector {i}"


def _vector_lines(cmd: str, extra: str = "") -> list[str]:
    return [f"{cmd} {REF_KEY.hex()} {_hex(bytes(range(i)))}{extra}" for i in range(64)]


@pytest.mark.parametrize("target", ["host_macvec", "arm_macvec"])
def test_c_reproduces_every_published_vector(target: str, request: pytest.FixtureRequest) -> None:
    cmd = request.getfixturevalue(target)
    want = [f"tag {_words_to_tag(w).hex()}" for w in VECTORS["chaskey12"]]
    assert _run(cmd, _vector_lines("tag")) == want
    # incrementally, in pieces that do and do not line up with the 16-byte blocks
    for chunk in (1, 3, 16, 17):
        assert _run(cmd, _vector_lines("inc", f" {chunk}")) == want, chunk


def _random_cases(seed: int, n: int) -> list[tuple[bytes, bytes]]:
    rng = random.Random(seed)
    cases = []
    for i in range(n):
        key = rng.randbytes(KEY_BYTES)
        if i % 50 == 0:
            key = bytes([0xFF] * KEY_BYTES)  # every subkey reduction taken
        cases.append((key, rng.randbytes(rng.randint(0, 80))))
    return cases


@pytest.mark.parametrize("target", ["host_macvec", "arm_macvec"])
def test_c_agrees_with_python_on_2000_random_keys_and_messages(
    target: str, request: pytest.FixtureRequest
) -> None:
    cmd = request.getfixturevalue(target)
    cases = _random_cases(2026, 2000)
    lines = [f"tag {k.hex()} {_hex(m)}" for k, m in cases]
    want = [f"tag {MacKey(k).tag(m).hex()}" for k, m in cases]
    assert _run(cmd, lines) == want
    rng = random.Random(5)
    inc = [f"inc {k.hex()} {_hex(m)} {rng.randint(1, 20)}" for k, m in cases[:500]]
    assert _run(cmd, inc) == want[:500]


def test_c_constant_time_compare(host_macvec: list[str]) -> None:
    a = bytes(range(1, 17))
    lines, want = [f"eq {a.hex()} {a.hex()}"], ["eq 1"]
    for i in range(16):
        for bit in (0x01, 0x80):
            b = bytearray(a)
            b[i] ^= bit
            lines.append(f"eq {a.hex()} {b.hex()}")
            want.append("eq 0")
    # only the first n bytes count: a truncated tag
    lines.append(f"eq {a[:8].hex()} {(a[:8] + b'junk').hex()}")
    want.append("eq 1")
    assert _run(host_macvec, lines) == want


@given(st.binary(max_size=80), st.binary(min_size=KEY_BYTES, max_size=KEY_BYTES))
def test_python_tag_is_16_bytes_and_verifies_truncated(msg: bytes, key: bytes) -> None:
    k = MacKey(key)
    tag = k.tag(msg)
    assert len(tag) == TAG_BYTES
    assert k.verify(msg, tag[:8]) and k.verify(msg, tag)
    # the padding keeps a message and the same message with a zero byte more apart
    assert k.tag(msg + b"\x00") != tag
    assert not k.verify(msg, bytes(b ^ 1 for b in tag[:8]))
    assert not k.verify(msg, b"")


def test_python_refuses_a_wrong_key_length() -> None:
    with pytest.raises(ValueError):
        MacKey(bytes(15))


def _rcx(*tool_args: str) -> str:
    return subprocess.run(list(tool_args), capture_output=True, text=True, check=True).stdout


def test_rcx_mac_object_is_small_and_self_contained(tmp_path: Path) -> None:
    obj = _need(RCX_BUILD / "core" / "mac.o")
    text, data, bss = (int(x) for x in _rcx("h8300-hms-size", str(obj)).splitlines()[1].split()[:3])
    # MAC.md: 840 B with gcc 3.4.6 -Os; SipHash-2-4 was 4.4 KB and needed libgcc
    assert text <= 1024, f"mac text {text} B"
    assert data + bss == 0  # no state of its own: the caller owns key and context
    # nothing from outside: no libgcc 64-bit or division helpers, which brickOS lacks
    assert _rcx("h8300-hms-nm", "-u", str(obj)).strip() == ""


def test_rcx_mac_stack_is_small(tmp_path: Path) -> None:
    from bench import rcx_stack

    obj = _need(RCX_BUILD / "core" / "mac.o")
    image = tmp_path / "mac.x"
    # linked alone at a fixed address so each jsr names its callee
    _rcx("h8300-hms-ld", "-Ttext", "0x8000", "-e", "_mac_tag", str(obj), "-o", str(image))
    funcs = rcx_stack.parse(_rcx("h8300-hms-objdump", "-d", str(image)), 0x8000, 0x10000)
    depth, path = rcx_stack.worst(funcs, "_mac_tag")
    assert "<kernel>" not in path and depth <= 96, (depth, path)
