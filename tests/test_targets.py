"""The same vectors on the ARM7TDMI build under qemu-arm, and the RCX build
linked against the packaged brickOS kernel within its budget."""

from __future__ import annotations

import random
import re
import subprocess

from brickrl.paths import FIRMWARE
from brickrl.tasks.vectors import random_script, run_binary, run_mirror


def test_arm_build_gives_identical_bytes(arm_vecrun, vecrun) -> None:  # type: ignore[no-untyped-def]
    rng = random.Random(7)
    for i in range(12):
        script = random_script(rng, 500, edge=i % 2 == 1)
        arm = run_binary(["qemu-arm", arm_vecrun], script)
        assert arm == run_binary([vecrun], script) == run_mirror(script)
        assert arm.count("dump") >= 1


def _sizes(obj) -> tuple[int, int, int]:  # type: ignore[no-untyped-def]
    out = subprocess.run(["h8300-hms-size", str(obj)], capture_output=True, text=True, check=True).stdout
    text, data, bss = (int(x) for x in out.splitlines()[1].split()[:3])
    return text, data, bss


def test_rcx_core_fits_2k_text_and_768_ram(rcx_build) -> None:  # type: ignore[no-untyped-def]
    text, data, bss = _sizes(rcx_build / "core.o")  # all of firmware/core, both tasks
    assert text <= 2048, f"core text {text} B over 2 KB"
    # The core keeps no state of its own: its RAM is the table (on the RCX
    # the Tony Tank's 24 x 9: brickOS leaves too little for the seeker's),
    # qc_core and the task, all in the application's tony_app (plus the stack).
    assert data + bss == 0
    _, app_data, app_bss = _sizes(rcx_build / "tools" / "ram_probe.o")
    assert 24 * 9 < app_data + app_bss <= 768


def test_rcx_program_links_against_the_kernel(rcx_build) -> None:  # type: ignore[no-untyped-def]
    assert (rcx_build / "tonyq.lx").stat().st_size > 0
    syms = subprocess.run(
        ["h8300-hms-nm", "-u", str(rcx_build / "tonyq.dc1")], capture_output=True, text=True, check=True
    ).stdout
    assert syms.strip() == ""  # every symbol resolved by the kernel or our code


def test_rcx_program_fits_what_brickos_leaves_it(rcx_build) -> None:  # type: ignore[no-untyped-def]
    """brickOS's own budget (brickrl/brick/brickos_memory.py, from the kernel the
    build links against and what it allocates, measured on brickEmu): the
    create block fits with room for the download's packets, and running,
    with its stack and the sender's, 1 KB stays free."""
    from brickrl.brick import brickos_memory as bm

    lx = bm.read_lx(rcx_build / "tonyq.lx")
    text, data, bss = _sizes(rcx_build / "tonyq.dc1")
    assert (lx.text, lx.data, lx.bss) == (text, data, bss)
    b = bm.check(rcx_build / "tonyq.lx", [_sender_stack()])
    assert not b.problems(), b
    # the keyed build carries 16 B of key and the code that installs it: 42 B
    # more (measured: make rcx RCX_KEY_FILE=..., then make sizes' budget; the
    # keyed build's own budget is checked in test_rcx_key_file_...)
    assert b.free_running - 42 >= bm.MARGIN, b
    assert not bm.check(rcx_build / "tonyql.lx", []).problems()  # the Q(lambda) program: no sender task


def test_rcx_budget_refuses_what_would_not_load() -> None:
    """The two ways the download failed on brickEmu before this budget: a
    create block that leaves the kernel no room for its packet buffers
    (12,278 + 2,232 B: the kernel faulted), and one too big to create."""
    from brickrl.brick import brickos_memory as bm

    kernel = bm.load_kernel()
    faulted = bm.Lx(text=12278, data=2, bss=2232, stack=0x400, base=0xB000, relocs=0)
    assert "IR packet" in bm.budget(faulted, kernel, [512]).problems()[0]
    huge = bm.Lx(text=12000, data=0, bss=3000, stack=0x400, base=0xB000, relocs=0)
    assert "over the" in bm.budget(huge, kernel, [512]).problems()[0]
    tight = bm.Lx(text=12000, data=2, bss=1700, stack=0x400, base=0xB000, relocs=0)
    assert "must stay free" in bm.budget(tight, kernel, [512]).problems()[0]


def test_rcx_key_file_is_taken_relative_to_the_caller(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from brickrl.brick import brickos_memory as bm
    from brickrl.paths import ROOT

    (tmp_path / "rel.key").write_text("00112233445566778899aabbccddeeff\n")
    build = tmp_path / "b"
    env = {**__import__("os").environ, "PWD": str(tmp_path)}
    subprocess.run(
        ["make", "-s", "-C", str(ROOT), "rcx", f"BUILD={build}", "RCX_KEY_FILE=rel.key"],
        check=True,
        capture_output=True,
        cwd=tmp_path,
        env=env,
    )
    keyed = build / "rcx" / "tonyq.lx"
    assert bytes.fromhex("00112233445566778899aabbccddeeff") in keyed.read_bytes()
    assert not bm.check(keyed, [_sender_stack()]).problems()


def test_rcx_sources_use_no_stdint() -> None:
    for path in list((FIRMWARE / "core").glob("*.[ch]")) + list((FIRMWARE / "port" / "rcx").glob("*.[ch]")):
        assert not re.search(r"#include\s*<stdint.h>", path.read_text()), path


def test_rcx_program_builds_in_a_deep_folder(tmp_path) -> None:  # type: ignore[no-untyped-def]
    # makelx rejects S-record lines over its buffer, and objcopy writes the
    # file name into the S0 record: a long build path once broke CI.
    build = tmp_path / "a-build-folder-with-a-long-name" / "and-another-one-below-it"
    subprocess.run(
        ["make", "-s", "-C", str(FIRMWARE), "rcx", f"BUILD={build}"], check=True, capture_output=True
    )
    assert (build / "rcx" / "tonyq.lx").stat().st_size > 0


def test_rcx_store_lives_where_brickos_leaves_it(rcx_build) -> None:  # type: ignore[no-untyped-def]
    # brickOS copies .data afresh and clears .bss at every program start
    # (program_run); only the text segment keeps what the program wrote
    syms = subprocess.run(
        ["h8300-hms-nm", str(rcx_build / "tonyq.dc1")], capture_output=True, text=True, check=True
    ).stdout.split("\n")
    kinds = {line.split()[2]: line.split()[1] for line in syms if len(line.split()) == 3}
    assert kinds["_persist"] == "t"


def test_rcx_program_needs_no_32_bit_unsigned_division(rcx_build) -> None:  # type: ignore[no-untyped-def]
    # the packaged kernel exports none; libmint's would go through a ROM
    # vector: the program is written to need neither
    syms = subprocess.run(
        ["h8300-hms-nm", str(rcx_build / "tonyq.dc1")], capture_output=True, text=True, check=True
    ).stdout.split()
    assert not {"___udivsi3", "___umodsi3", "___modsi3"} & set(syms)


def test_stack_reader_counts_pushes_frames_and_calls() -> None:
    from bench import rcx_stack

    dis = "\n".join(
        [
            "00000100 <_f>:",
            "     100:\t6d f4 \tmov.w\tr4,@-r7",
            "     102:\t79 03 ff f0 \tmov.w\t#0xfff0,r3",
            "     106:\t09 37 \tadd.w\tr3,r7",
            "     108:\t5e 00 02 00 \tjsr\t@0x200:24",
            "     10c:\t5e 00 90 00 \tjsr\t@0x9000:24",
            "     110:\t54 70 \trts",
            "00000200 <_g>:",
            "     200:\t1b 87 \tsubs\t#2,r7",
            "     202:\t54 70 \trts",
        ]
    )
    funcs = rcx_stack.parse(dis, 0x100, 0x300)
    assert funcs["_f"].frame == 18 and funcs["_g"].frame == 2
    assert funcs["_f"].calls == [(20, "_g"), (20, "<kernel>")]
    assert rcx_stack.worst(funcs, "_f") == (20 + rcx_stack.KERNEL_CALL, ["_f", "<kernel>"])


def _sender_stack() -> int:
    text = (FIRMWARE / "port" / "rcx" / "link_rcx.h").read_text()
    return int(re.search(r"#define LINK_RCX_SENDER_STACK (\d+)", text).group(1))  # type: ignore[union-attr]


def test_rcx_sender_task_stack_fits_with_room(rcx_build) -> None:  # type: ignore[no-untyped-def]
    """The IR sender (link_rcx.c) runs on a stack of its own, the LNP packet
    handler on top of it when the interrupt comes while it runs."""
    import subprocess

    from bench import rcx_stack

    dc1 = rcx_build / "tonyq.dc1"
    syms = subprocess.run(["h8300-hms-nm", str(dc1)], capture_output=True, text=True, check=True).stdout
    addr = {p[2]: int(p[0], 16) for p in (ln.split() for ln in syms.splitlines()) if len(p) == 3}
    dis = subprocess.run(
        ["h8300-hms-objdump", "-d", str(dc1)], capture_output=True, text=True, check=True
    ).stdout
    funcs = rcx_stack.parse(dis, addr["___text"], addr["___text_end"])
    sender, path = rcx_stack.worst(funcs, "_sender")
    isr = max(rcx_stack.worst(funcs, h)[0] for h in rcx_stack.HANDLERS)
    assert path[0] == "_sender" and sender >= rcx_stack.KERNEL_CALL  # it calls lnp_integrity_write
    assert sender + rcx_stack.ISR_ENTRY + isr <= _sender_stack() * 3 // 4, (sender, isr, path)


def test_rcx_stack_fits_with_room(rcx_build) -> None:  # type: ignore[no-untyped-def]
    from bench import rcx_stack

    r = rcx_stack.measure(rcx_build / "tonyq.dc1")
    assert r["main_path"][0] == "_main" and len(r["main_path"]) > 3
    assert r["total"] <= r["stack"] * 3 // 4, r  # type: ignore[operator]
