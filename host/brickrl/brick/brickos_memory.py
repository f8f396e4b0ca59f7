"""What brickOS does with a program's memory, from its kernel's own terms.

brickOS (kernel/mm.c) keeps its free memory as a chain of blocks, each with
a 4-byte header (owner, size in words; owner 0 free, 0xFFFF reserved), and
allocates first fit. At boot its own tasks take stacks from the first
block. `dll`'s create is ONE malloc of text + 2 x data + bss (the second
copy of data restores it at each start); during the download the kernel
mallocs each IR packet it receives (up to 254 bytes and a header) from
what is left; RUN then allocates the main task (a task structure and the
`.lx`'s stack) and every `execi` a task structure, a small block and its
stack.

The layout after boot and what each allocation costs were measured on
brickEmu running the kernel unchanged (`make test-rcx` measures them again
and fails when they differ from the record): `brickos_boot.json` beside
this file holds them with the kernel's SHA-256, and a kernel that is not
the recorded one is refused, never guessed at.
"""

from __future__ import annotations

import hashlib
import json
import re
import struct
from dataclasses import dataclass
from pathlib import Path

BRICKOS = Path("/usr/lib/brickos")
RECORD = Path(__file__).with_name("brickos_boot.json")
HEADER = 4  # owner and size words before every block
OWNER_FREE, OWNER_RESERVED = 0x0000, 0xFFFF
MARGIN = 1024  # bytes left free while the program runs: the kernel allocates later
PACKET_BLOCK = 254 + HEADER  # the largest block the kernel takes while a program downloads
LX_MAGIC = b"brickOS\0"


class BudgetError(ValueError):
    """The program does not fit the brickOS it targets, or cannot be read."""


@dataclass(frozen=True)
class Lx:
    """A brickOS program's header (brickOS's lx.h, big-endian words)."""

    text: int
    data: int
    bss: int
    stack: int
    base: int
    relocs: int

    @property
    def create(self) -> int:
        return self.text + 2 * self.data + self.bss


def read_lx(path: Path) -> Lx:
    raw = Path(path).read_bytes()[:24]
    if len(raw) < 24 or raw[:8] != LX_MAGIC:
        raise BudgetError(f"{path}: not a brickOS program (.lx): no 'brickOS' header")
    version, base, text, data, bss, stack, _offset, relocs = struct.unpack(">8H", raw[8:24])
    if version != 0:
        raise BudgetError(f"{path}: .lx version {version}, brickOS's is 0")
    return Lx(text, data, bss, stack, base, relocs)


@dataclass(frozen=True)
class Block:
    at: int  # the header's address
    owner: int
    size: int  # bytes after the header

    @property
    def free(self) -> bool:
        return self.owner == OWNER_FREE

    @property
    def end(self) -> int:
        return self.at + HEADER + self.size


def walk(memory: bytes, start: int, end: int = 0x10000) -> list[Block]:
    """The kernel's block chain in a 64 KB memory image, from _mm_start."""
    blocks: list[Block] = []
    at = start
    while at + HEADER <= end:
        owner, words = struct.unpack(">HH", memory[at : at + HEADER])
        b = Block(at, owner, 2 * words)
        if b.end > end or not words:
            raise BudgetError(f"heap chain broken at {at:#06x} (owner {owner:#06x}, {words} words)")
        blocks.append(b)
        if b.end >= end:
            break
        at = b.end
    return blocks


def free_bytes(blocks: list[Block]) -> tuple[int, int]:
    """Free bytes in all and in the largest free block (adjacent free blocks
    count as one: the kernel merges them when it allocates)."""
    runs: list[int] = []
    cur = -1
    for b in blocks:
        if b.free:
            cur = (cur + HEADER if cur >= 0 else 0) + b.size
        elif cur >= 0:
            runs.append(cur)
            cur = -1
    if cur >= 0:
        runs.append(cur)
    return sum(runs), max(runs, default=0)


def mm_start(lds: Path = BRICKOS / "brickOS.lds") -> int:
    """_mm_start as the program is linked (the linker script's value plus
    the 0x8000 its kernel symbols are based at)."""
    m = re.search(r"\b_mm_start\s*=\s*(0x[0-9a-fA-F]+)", lds.read_text())
    if not m:
        raise BudgetError(f"{lds}: no _mm_start")
    return int(m.group(1), 16) + 0x8000


def kernel_sha256(srec: Path = BRICKOS / "brickOS.srec") -> str:
    return hashlib.sha256(srec.read_bytes()).hexdigest()


@dataclass(frozen=True)
class Kernel:
    """What a kernel leaves a program, as measured (brickos_boot.json)."""

    sha256: str
    mm_start: int
    free_blocks: list[tuple[int, int]]  # (header address, bytes) free once booted
    before_create: list[int]  # blocks the loader takes before the create block
    at_run: list[int]  # blocks RUN takes beside the .lx's stack (task structure, ...)
    per_execi: list[int]  # blocks each execi takes beside its stack
    freed_at_run: list[int]  # blocks of the loader's the kernel gives back at RUN

    def largest(self) -> int:
        return max(size for _, size in self.free_blocks)


def load_kernel(
    record: Path = RECORD, srec: Path = BRICKOS / "brickOS.srec", lds: Path = BRICKOS / "brickOS.lds"
) -> Kernel:
    data = json.loads(record.read_text())
    sha = kernel_sha256(srec)
    if data["sha256"] != sha:
        raise BudgetError(
            f"{srec} (sha256 {sha[:12]}) is not the kernel measured in {record.name} "
            f"({data['sha256'][:12]}): `make test-rcx RECORD=1` measures it"
        )
    k = Kernel(
        data["sha256"],
        int(data["mm_start"], 16),
        [(int(a, 16), n) for a, n in data["free_blocks"]],
        data["before_create"],
        data["at_run"],
        data["per_execi"],
        data["freed_at_run"],
    )
    if k.mm_start != mm_start(lds):
        raise BudgetError(f"{lds}: _mm_start {mm_start(lds):#06x}, measured {k.mm_start:#06x}")
    return k


@dataclass(frozen=True)
class Budget:
    create: int  # the create block
    largest: int  # the largest free block when it is asked for
    after_create: int  # the largest block left once created
    running: int  # bytes RUN and the execi calls take, headers included
    free_running: int  # free in all while it runs
    largest_running: int  # the largest free block while it runs

    def problems(self) -> list[str]:
        if self.create > self.largest:
            return [f"create block {self.create} B over the {self.largest} B brickOS has free"]
        if self.after_create < PACKET_BLOCK:
            return [
                f"create block {self.create} B leaves {self.after_create} B: the kernel needs "
                f"{PACKET_BLOCK} B for each IR packet of the download"
            ]
        if self.free_running < MARGIN or self.largest_running < PACKET_BLOCK:
            return [
                f"running, {self.free_running} B free (largest block {self.largest_running} B): "
                f"at least {MARGIN} B must stay free, {PACKET_BLOCK} B in one block"
            ]
        return []


def _cost(n: int) -> int:
    return n + (n & 1) + HEADER


def budget(lx: Lx, kernel: Kernel, task_stacks: list[int]) -> Budget:
    """Replay brickOS's first-fit allocations: the loader's, the create
    block, then RUN's and one execi for each of task_stacks."""
    blocks = [[at, size] for at, size in kernel.free_blocks]

    def malloc(n: int) -> bool:
        for b in blocks:
            if b[1] >= _cost(n) - HEADER:
                b[1] = max(0, b[1] - _cost(n))
                b[0] += _cost(n)
                return True
        return False

    for n in kernel.before_create:
        malloc(n)
    largest = max(size for _, size in blocks)
    if not malloc(lx.create):
        return Budget(lx.create, largest, 0, 0, 0, 0)
    after = max(size for _, size in blocks)
    runs = [*kernel.at_run, lx.stack]
    for s in task_stacks:
        runs += [*kernel.per_execi, s]
    need = sum(_cost(r) for r in runs) - sum(_cost(r) for r in kernel.freed_at_run)
    blocks.append([0, sum(_cost(r) - HEADER for r in kernel.freed_at_run)])
    for r in runs:
        if not malloc(r):
            return Budget(lx.create, largest, after, need, 0, 0)
    return Budget(lx.create, largest, after, need, sum(s for _, s in blocks), max(s for _, s in blocks))


def check(lx_path: Path, task_stacks: list[int], kernel: Kernel | None = None) -> Budget:
    """The program's budget on the installed brickOS (BudgetError: it cannot be known)."""
    return budget(read_lx(lx_path), kernel or load_kernel(), task_stacks)


def main(argv: list[str] | None = None) -> int:
    """`python -m brickrl.brick.brickos_memory PROGRAM.lx [TASK_STACK ...]`: the
    program's brickOS budget in one line; exit 1 when it does not fit."""
    import sys

    args = sys.argv[1:] if argv is None else argv
    if not args:
        print("usage: python -m brickrl.brick.brickos_memory PROGRAM.lx [TASK_STACK ...]", file=sys.stderr)
        return 2
    try:
        b = check(Path(args[0]), [int(s) for s in args[1:]])
    except (BudgetError, OSError, ValueError) as e:
        print(f"{args[0]}: {e}", file=sys.stderr)
        return 1
    print(
        f"brickOS budget of {Path(args[0]).name}: create block {b.create} of {b.largest} B, "
        f"running {b.free_running} B free (largest block {b.largest_running} B; at least {MARGIN})"
    )
    for p in b.problems():
        print(f"{args[0]}: {p}", file=sys.stderr)
    return 1 if b.problems() else 0


if __name__ == "__main__":
    raise SystemExit(main())
