"""Worst-case stack depth of the RCX program, from its disassembly.

gcc 3.4 has no -fstack-usage, so this reads `h8300-hms-objdump -d` of the
linked program: each function's pushes, pops and stack adjustments in
order, and at every `jsr` the depth there plus the callee's worst case.
Kernel and ROM routines are outside the program: a kernel routine that is
a leaf (read from the kernel's own image, brickOS.srec: no call, no jump,
every branch before its first return; memcpy and memset are) costs what
it pushes, any other call KERNEL_CALL bytes. Interrupts run on the interrupted task's stack in
brickOS, so the program's interrupt handler (the LNP packet handler, which
decodes a frame) is added on top with a kernel allowance for the interrupt
entry. The main task's stack is the .lx's (makelx -s, firmware/Makefile).

    python -m bench.rcx_stack [build/rcx/tonyq.dc1]
"""

from __future__ import annotations

import re
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

from brickrl.brick.brickos_memory import read_lx
from brickrl.paths import RCX_BUILD

KERNEL_SREC = Path("/usr/lib/brickos/brickOS.srec")

KERNEL_CALL = 96  # bytes for any kernel or ROM routine the program calls
ISR_ENTRY = 64  # bytes the kernel's interrupt entry and LNP byte handler take
# Calls through a pointer: the ISO-TP link's send callback is brick_link's
# isotp_out; the LNP handler is installed with lnp_integrity_set_handler.
POINTER_TARGETS = ["_isotp_out"]
HANDLERS = ["_on_packet"]

_FUNC = re.compile(r"^([0-9a-f]+) <(_[\w.]+)>:$")
_INSN = re.compile(r"^\s*([0-9a-f]+):\s+(?:[0-9a-f]{2} )+\s*\t(\S+)\s*(.*)$")


@dataclass
class Function:
    name: str
    start: int
    frame: int = 0  # deepest own stack use, bytes
    calls: list[tuple[int, str]] = field(default_factory=list)  # (depth at the call, callee)


def parse(disassembly: str, lo: int, hi: int, leaf_srec: bool = True) -> dict[str, Function]:
    funcs: dict[str, Function] = {}
    by_addr: dict[int, str] = {}
    cur: Function | None = None
    sp = body = 0
    imm: dict[str, int] = {}
    for line in disassembly.splitlines():
        m = _FUNC.match(line)
        if m:
            addr = int(m.group(1), 16)
            if not lo <= addr < hi or m.group(2).startswith("_.L"):
                continue
            cur = funcs[m.group(2)] = Function(m.group(2), addr)
            by_addr[addr] = cur.name
            sp = body = 0
            imm = {}
            continue
        m = _INSN.match(line)
        if not m or cur is None:
            continue
        op, args = m.group(2), m.group(3).replace(" ", "")
        if op == "mov.w" and args.endswith(",@-r7"):
            sp += 2
        elif op == "mov.w" and args.startswith("@r7+,"):
            sp -= 2
        elif op in ("subs", "adds") and args.endswith(",r7"):
            n = int(args[1:].split(",")[0], 0)
            sp += n if op == "subs" else -n
        elif op == "mov.w" and args.startswith("#"):
            value, reg = args[1:].split(",")
            imm[reg] = int(value, 0)
        elif op == "add.w" and args.endswith(",r7"):
            v = imm.get(args.split(",")[0], 0)
            sp -= v - 0x10000 if v & 0x8000 else v
        elif op == "jsr":
            target = args.split(":")[0]
            if target.startswith("@@"):
                cur.calls.append((sp + 2, "<rom>"))
            elif target.startswith("@r"):
                cur.calls.extend((sp + 2, t) for t in POINTER_TARGETS)
            else:
                addr = int(target[1:], 0)
                cur.calls.append((sp + 2, f"@{addr:x}"))
        elif op == "rts":
            sp = body  # code after a mid-function return runs at the body's depth
        if not cur.calls and op not in ("mov.w", "subs", "add.w"):
            body = max(body, sp)
        cur.frame = max(cur.frame, sp)
    outside = {int(c[1:], 16) for f in funcs.values() for _, c in f.calls if c.startswith("@")} - set(by_addr)
    leaves = kernel_leaves(outside) if outside and leaf_srec else {}
    for f in funcs.values():
        f.calls = [(d, _callee(c, by_addr, leaves)) for d, c in f.calls]
    return funcs


_BRANCH = re.compile(r"\(0x([0-9a-f]+)\)")


def kernel_leaf(disassembly: str, entry: int) -> int | None:
    """Stack bytes a kernel routine at entry pushes, if it is a leaf; else None."""
    sp = deepest = 0
    targets: list[int] = []
    for line in disassembly.splitlines():
        m = _INSN.match(line)
        if not m or int(m.group(1), 16) < entry:
            continue
        at, op, args = int(m.group(1), 16), m.group(2), m.group(3).replace(" ", "")
        pushes, pops = args.endswith(",@-r7"), args.startswith("@r7+,")
        if op in ("jsr", "jmp", "trapa", "rte", "sleep") or ("r7" in args and not (pushes or pops)):
            return None
        if pushes or pops:
            sp += (2 if op.endswith(".w") else 1) * (1 if pushes else -1)
        deepest = max(deepest, sp)
        b = _BRANCH.search(args)
        if b:
            targets.append(int(b.group(1), 16))
        if op == "rts":
            # every branch lands between the entry and this return: all of it was read
            return deepest if sp == 0 and all(entry <= t <= at for t in targets) else None
    return None


def kernel_leaves(addrs: set[int], srec: Path = KERNEL_SREC) -> dict[int, int]:
    """The leaves among the kernel routines at addrs, with what each pushes."""
    out: dict[int, int] = {}
    for a in sorted(addrs):
        dis = _tool(
            "h8300-hms-objdump",
            "-m",
            "h8300",
            "-D",
            "-b",
            "srec",
            str(srec),
            f"--start-address={a:#x}",
            f"--stop-address={a + 256:#x}",
        )
        frame = kernel_leaf(dis, a)
        if frame is not None:
            out[a] = frame
    return out


def _callee(call: str, by_addr: dict[int, str], leaves: dict[int, int]) -> str:
    """@ADDR: one of the program's functions, a kernel leaf, or another kernel routine."""
    if not call.startswith("@"):
        return call
    a = int(call[1:], 16)
    if a in by_addr:
        return by_addr[a]
    return f"<leaf {a:x}:{leaves[a]}>" if a in leaves else "<kernel>"


def _tool(*cmd: str) -> str:
    return subprocess.run(list(cmd), capture_output=True, text=True, check=True).stdout


def worst(funcs: dict[str, Function], name: str, seen: tuple[str, ...] = ()) -> tuple[int, list[str]]:
    if name in ("<kernel>", "<rom>"):
        return KERNEL_CALL, [name]
    if name.startswith("<leaf "):
        return int(name[:-1].rsplit(":", 1)[1]), [name]
    if name in seen:
        raise SystemExit(f"recursion through {' -> '.join((*seen, name))}: no bound")
    f = funcs[name]
    best, path = f.frame, [name]
    for depth, callee in f.calls:
        d, p = worst(funcs, callee, (*seen, name))
        if depth + d > best:
            best, path = depth + d, [name, *p]
    return best, path


def measure(dc1: Path) -> dict[str, object]:
    syms = subprocess.run(["h8300-hms-nm", str(dc1)], capture_output=True, text=True, check=True).stdout
    addr = {p[2]: int(p[0], 16) for p in (ln.split() for ln in syms.splitlines()) if len(p) == 3}
    dis = subprocess.run(
        ["h8300-hms-objdump", "-d", str(dc1)], capture_output=True, text=True, check=True
    ).stdout
    funcs = parse(dis, addr["___text"], addr["___text_end"])
    main, main_path = worst(funcs, "_main")
    isr = max((worst(funcs, h) for h in HANDLERS), key=lambda t: t[0])
    total = main + ISR_ENTRY + isr[0]
    stack = read_lx(dc1.with_suffix(".lx")).stack
    return {
        "main": main,
        "main_path": main_path,
        "isr": isr[0],
        "isr_path": isr[1],
        "total": total,
        "stack": stack,
    }


def table(r: dict[str, object]) -> str:
    return "\n".join(
        [
            "| stack of the RCX program | bytes |",
            "|---|---|",
            f"| main loop, worst call path | {r['main']} |",
            f"| LNP packet handler (runs on the same stack) | {r['isr']} |",
            f"| kernel allowances (each kernel call {KERNEL_CALL}, interrupt entry {ISR_ENTRY}) | included |",
            f"| worst case in all | {r['total']} of {r['stack']} |",
            "",
            "main's deepest path: " + " -> ".join(str(x) for x in r["main_path"]),
        ]
    )


if __name__ == "__main__":
    print(table(measure(Path(sys.argv[1]) if len(sys.argv) > 1 else RCX_BUILD / "tonyq.dc1")))
