"""Chunked table transfers with selective repeat (firmware/app/chunks.c is
the brick's side; protocol/README.md, "Chunked transfers"): what byte links
use, IR above all, where ISO-TP loses the whole transfer with any frame.

A transfer is cut into chunks, each in a frame of its own with its index.
Uploads: the host sends every chunk, then asks (XferCheck) and the brick
answers with its first missing chunk and a bitmap of the 32 after it
(XferState), or, once the transfer is whole and checked, with the upload's
Ack; the host sends those chunks again, and so on. Dumps: the brick sends
every chunk after its Ack, the host asks again for the ones it lacks
(XferResend). A lost frame costs that frame again, never the transfer.

The chunk size follows the link: the host estimates the byte error rate
from the share of chunk frames lost, and picks the chunk that carries the
most data per byte on the wire at that rate (ChunkSizer); a transfer whose
first round shows the chunk far too long starts again with a shorter one.
Every wait is sized from the link's air time; a transfer has a time budget,
not a count of tries."""

from __future__ import annotations

import math
import queue
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

from . import defs
from .airtime import LinkTiming
from .auth import HostAuth
from .errors import ProtocolError
from .framing import is_fd_length


class BrickClient(Protocol):
    """What a transfer uses of client.BrickClient (which calls this module,
    so this module names the client's shape, not its class)."""

    node: int
    bus: Any
    auth: HostAuth | None
    timing: LinkTiming | None
    chunk_sizer: ChunkSizer
    dump_room: int
    last_transfer: dict[str, int]
    dump_binds: list[bytes]
    _chunk_frames: queue.Queue[Any]

    def send_frame(
        self, can_id: int, body: bytes, counter: int | None = None, signed: bool = True
    ) -> None: ...
    def _next_seq(self) -> int: ...
    def _sync(self, budget: float | None = None) -> None: ...
    def resync(self, budget: float) -> bool: ...
    def _wait(
        self, reply: str, seq: int | set[int], cmd: int | None, timeout: float
    ) -> dict[str, int] | None: ...
    def _wait_transfer(self, seq: int, timeout: float) -> dict[str, Any] | None: ...
    def check_link(self) -> None: ...
    def _drain_chunks(self) -> None: ...
    def _reply_wait(self, request: int, reply: int) -> float: ...
    def _transfer_wait(self, request: int, reply: int) -> float: ...
    def _pause(self, attempt: int) -> None: ...
    def _refusal(self, what: str, status: int) -> str: ...
    @property
    def _trailer(self) -> int: ...


MIN_CHUNK = 4
HEAD = defs.db().get_message_by_name("UpChunk").length  # a chunk frame's header (DownChunk's too)
WINDOW = 32  # chunks after the first missing one that XferState and XferResend name
# Copies of one frame at most: on a full-duplex link a copy costs only its
# bytes and a round trip lost a wait, so a very bad link (10% of bytes
# damaged: a signed handshake's two legs are whole together ~1% of the
# time) gets many; on the shared half-duplex air every copy costs its air
# time, and the brick's answers theirs.
MOST_COPIES = 12
MOST_COPIES_HALF = 4


@dataclass
class ChunkSizer:
    """The chunk size and the copies to send next, from the byte error rate
    estimated on every frame seen lost or through so far."""

    max_chunk: int
    overhead: int  # bytes a chunk frame carries besides its data: header and framing
    frame_head: int = 0  # a chunk frame's data bytes besides the chunk: header and trailer (0: any length)
    most_copies: int = MOST_COPIES_HALF
    weight: float = 0.0
    errors: float = 0.0

    def observe(self, sent: int, lost: int, chunk: int, copies: int = 1) -> None:
        """A round of `sent` chunks of `chunk` bytes, each sent `copies`
        times, `lost` of them missing after it (all their copies lost)."""
        self.observe_frames(sent, lost, chunk + self.overhead, copies)

    def observe_frames(self, sent: int, lost: int, nbytes: int, copies: int = 1) -> None:
        """sent frames (or round trips) of nbytes on the wire in all, lost
        of them failing each of their copies: a frame was lost with
        probability (lost/sent)^(1/copies), a byte damaged with
        1 - (1 - that)^(1/nbytes). Old rounds fade (weight 1/2 a round) so
        the estimate follows a link that changes."""
        if sent <= 0 or nbytes <= 0:
            return
        frame_loss = min((min(lost, sent) / sent) ** (1 / copies), 0.95)
        e = 1 - (1 - frame_loss) ** (1 / nbytes)
        self.weight = self.weight / 2 + sent
        self.errors = self.errors / 2 + sent * e

    @property
    def byte_error(self) -> float:
        return self.errors / self.weight if self.weight > 0 else 0.0

    def copies(self, nbytes: int, target: float = 0.75) -> int:
        """How many times to send a frame of nbytes (data and framing) so
        that one copy gets through with probability target, at most
        most_copies: on a bad link a round trip lost costs a wait, a copy
        only its bytes (and on half-duplex air, their time)."""
        e = self.byte_error
        if e <= 0:
            return 1
        ok = (1 - e) ** nbytes
        if ok >= target:
            return 1
        if ok <= 0:
            return self.most_copies
        return min(self.most_copies, max(1, math.ceil(math.log(1 - target) / math.log(1 - ok))))

    def retry_copies(self, nbytes: int, failed: int) -> int:
        """copies() for a frame whose last `failed` tries in a row went
        unanswered: doubled for each (the estimate, mostly from one-way
        chunks, was too good for a round trip that needs both legs whole),
        up to most_copies."""
        return min(self.most_copies, self.copies(nbytes) << min(failed, 4))

    def chunk(self, spare: int = 0, room: int = 0) -> int:
        """argmax over c of c (1 - e)^(c + h) / (c + h + 2): data delivered
        per byte sent, with two bytes of line time between frames. spare:
        bytes a frame of this kind does without (a dump's chunk frames
        carry no trailer); room: how much longer its data may be for it
        (as much, unless the frame length limits it)."""
        e, h = self.byte_error, self.overhead - spare
        top = self.max_chunk + room
        # only chunks whose frames have a CAN FD length (the last one's is
        # padded up to the same length)
        head = self.frame_head - spare
        sizes = [c for c in range(MIN_CHUNK, top + 1) if not self.frame_head or is_fd_length(head + c)]
        if e <= 0:
            return sizes[-1]
        return max(sizes, key=lambda c: goodput(c, h, e))


def goodput(c: int, h: int, e: float) -> float:
    """Data delivered per byte sent for chunks of c bytes in frames of h
    more, each byte damaged with probability e, two bytes of line time
    between frames."""
    return c * math.exp(math.log1p(-e) * (c + h)) / (c + h + 2)


# Copies the brick may be asked to send of each dump chunk (XferBegin's and
# XferResend's `copies`, the same range in the DBC): its sends are on its
# own air and in its two reply slots.
BRICK_COPIES = int(defs.db().get_message_by_name("XferResend").get_signal_by_name("copies").maximum)


def _brick_copies(n: int) -> int:
    return min(n, BRICK_COPIES)


def _head(name: str, client: BrickClient, seq: int, **signals: int) -> bytes:
    return defs.db().encode_message(name, {"node": client.node, "seq": seq, **signals})


def _chunks(payload: bytes, chunk: int) -> list[bytes]:
    return [payload[i : i + chunk] for i in range(0, len(payload), chunk)]


def _window(missing: list[int]) -> tuple[int, int]:
    """XferResend's first and bits for the first missing chunks."""
    first, bits = missing[0], 0
    for i in missing[1:]:
        if i - first - 1 < WINDOW:
            bits |= 1 << (i - first - 1)
    return first, bits


def _named(first: int, bits: int) -> list[int]:
    """The chunks a (first, bits) pair names."""
    return [first, *(first + 1 + k for k in range(WINDOW) if bits >> k & 1)]


def _on_the_air(client: BrickClient, payload: int, frames: int) -> None:
    """Half duplex: the frames just written are in the port, not yet on the
    air; the answer to what follows them cannot come before they are out.
    A link that echoes says when (its echo is back); else their air time."""
    t = client.timing
    if t is None or not t.half_duplex:
        return
    bus: object = client.bus
    while hasattr(bus, "inner"):
        bus = bus.inner
    wait_sent = getattr(bus, "wait_sent", None)
    if wait_sent is not None:
        wait_sent(t.air(payload, frames) + t.quiet)
    else:
        time.sleep(t.air(payload, frames))


def _framing(client: BrickClient) -> int:
    return client.timing.frame_bytes(0) if client.timing else 0


def _send(client: BrickClient, can_id: int, data: bytes) -> None:
    """Signed, each copy with a counter of its own, the queries (XferCheck,
    XferResend) too: a paired brick acts on nothing unsigned (one unsigned
    XferResend once had it send a whole dump again)."""
    client.send_frame(can_id, data)


def _begin(
    client: BrickClient,
    seq: int,
    direction: str,
    chunk: int,
    size: int,
    deadline: float,
    copies: int = 1,
    tags: list[bytes] | None = None,
) -> None:
    """XferBegin until the brick acknowledges it (or refuses: ProtocolError).
    tags: receives the tag of every copy sent (a dump is bound to the first
    copy the brick took, which may be older than the tags the host keeps)."""
    cmd = defs.frame_id("XferBegin") & 0xFF
    dirs = defs.choices("XferBegin", "dir")
    data = _head("XferBegin", client, seq, dir=dirs[direction], chunk=chunk, size=size, copies=copies)
    wait = client._transfer_wait(len(data), defs.db().get_message_by_name("Ack").length)
    attempt = 0
    resynced = False
    while time.monotonic() < deadline:
        client._pause(min(attempt, 3))  # a budget in time: the pauses stop growing
        attempt += 1
        trip = len(data) + defs.db().get_message_by_name("Ack").length + 2 * _framing(client)
        sends = client.chunk_sizer.retry_copies(trip, attempt - 1)
        client.last_transfer["begins"] += 1
        for _ in range(sends):
            _send(client, defs.frame_id("XferBegin"), data)
            if tags is not None and client.auth is not None:
                tags.append(client.auth.asked(defs.frame_id("XferBegin"))[0])
        ack = client._wait("Ack", seq, cmd, wait)
        client.chunk_sizer.observe_frames(1, ack is None, trip, sends)
        if ack is None:
            # perhaps refused in silence as stale: the brick restarted (RUN,
            # or Off and On) and took up its counters from their stored
            # floors, above this host's; learn them from a Ping, once
            resynced = resynced or client.resync(max(0.0, min(deadline - time.monotonic(), 4 * wait)))
            continue
        name = defs.status_name(ack["status"])
        if name == "ok":
            return
        if name != "busy":
            raise ProtocolError(client._refusal(f"the chunked {direction}", ack["status"]))
    raise ProtocolError(f"node {client.node} did not answer XferBegin ({direction}) within the budget")


def upload(client: BrickClient, make_payload: Callable[[int], bytes], budget: float) -> dict[str, int]:
    """Sends the payload make_payload(seq) builds until the brick answers
    with the upload's Ack (returned, whatever its status); ProtocolError
    when the budget runs out first."""
    deadline = time.monotonic() + budget
    sizer = client.chunk_sizer
    client.last_transfer = {"begins": 0, "rounds": 0}
    up, state_len = defs.frame_id("UpChunk"), defs.db().get_message_by_name("XferState").length
    while time.monotonic() < deadline:
        seq = client._next_seq()
        payload = make_payload(seq)
        chunk = sizer.chunk()
        parts = _chunks(payload, chunk)
        _begin(client, seq, "upload", chunk, len(payload), deadline)
        pending = list(range(len(parts)))
        check = _head("XferCheck", client, seq)
        wait = client._transfer_wait(len(check), state_len)
        first_round = True
        while time.monotonic() < deadline:
            copies = sizer.copies(chunk + sizer.overhead)
            client.last_transfer["rounds"] += 1
            for _ in range(copies):  # copy after copy, not frame after frame: a burst hits one copy
                for i in pending:
                    _send(client, up, _head("UpChunk", client, seq, index=i) + parts[i])
            _on_the_air(client, chunk + HEAD, copies * len(pending))
            reply = None
            trip = len(check) + state_len + 2 * _framing(client)
            unanswered = 0
            while reply is None and time.monotonic() < deadline:
                checks = sizer.retry_copies(trip, unanswered)
                for _ in range(checks):
                    _send(client, defs.frame_id("XferCheck"), check)
                reply = client._wait_transfer(seq, wait)
                sizer.observe_frames(1, reply is None, trip, checks)
                unanswered += 1
            if reply is None:
                break
            if reply["kind"] == "Ack":
                if reply["cmd"] == defs.UPLOAD_CMD:
                    sizer.observe(len(pending), 0, chunk, copies)
                    return reply
                break  # the brick lost the transfer (no_transfer): begin again
            missing = [i for i in _named(reply["first"], reply["bits"]) if i < len(parts)]
            # chunks past the window may be missing too, unseen: count only what it covers
            seen = [i for i in pending if i <= reply["first"] + WINDOW]
            sizer.observe(len(seen), len(set(missing) & set(seen)), chunk, copies)
            pending = missing
            if first_round and sizer.chunk() * 2 <= chunk:
                break  # far too long for this link: begin again with shorter chunks
            first_round = False
    raise ProtocolError(f"table upload to node {client.node} did not complete within {budget:.0f} s")


def _size(got: dict[int, bytes], trailer: int) -> int | None:
    """The transfer's length in bytes, once its header (in the first chunks)
    is in; trailer: the signature's bytes after the CRC (0 unsigned)."""
    head, i = b"", 0
    while len(head) < defs.HEADER_LEN and i in got:
        head += got[i]
        i += 1
    if len(head) < defs.HEADER_LEN:
        return None
    sig = defs.db().decode_message("TableHeader", head[: defs.HEADER_LEN], decode_choices=False)
    return defs.HEADER_LEN + int(sig["n_states"]) * int(sig["n_actions"]) + 2 + trailer


def dump(client: BrickClient, budget: float) -> bytes:
    """The brick's table transfer, whole: header, table and CRC as sent."""
    deadline = time.monotonic() + budget
    sizer = client.chunk_sizer
    client.last_transfer = {"begins": 0, "rounds": 0}
    # A dump's chunks are not signed one by one (the dump is, whole, bound
    # to its request): their frames have the trailer's room for data.
    spare, room = client._trailer, client.dump_room
    while time.monotonic() < deadline:
        seq = client._next_seq()
        chunk = sizer.chunk(spare, room)
        client._drain_chunks()
        copies = _brick_copies(sizer.copies(chunk + sizer.overhead - spare))
        client.dump_binds = []
        _begin(client, seq, "dump", chunk, 0, deadline, copies, client.dump_binds)
        got: dict[int, bytes] = {}
        n: int | None = None
        size: int | None = None
        asked: set[int] | None = None  # what the last XferResend asked for (None: everything)
        had, stuck = 0, 0  # chunks in at the last XferResend; XferResends in a row that brought none
        resend_len = defs.db().get_message_by_name("XferResend").length
        gap = client._transfer_wait(resend_len, chunk + HEAD)
        first_round = True
        while time.monotonic() < deadline:
            client.check_link()
            try:
                cseq, index, data = client._chunk_frames.get(timeout=gap)
            except queue.Empty:
                cseq = None
            if cseq == seq:
                got[index] = data[:chunk]  # a frame's 0s after its chunk are padding
                size = size if size is not None else _size(got, client._trailer)
                n = None if size is None else -(-size // chunk)
                if n is None or len(got) < n:
                    continue
            elif cseq is not None:
                continue  # an older transfer's chunk
            if n is not None and size is not None and all(i in got for i in range(n)):
                sizer.observe(len(asked) if asked is not None else n, 0, chunk - spare, copies)
                return b"".join(got[i] for i in range(n))[:size]
            # the line went quiet with chunks missing: ask for them again
            span = range(n) if n is not None else range(max(got, default=0) + WINDOW + 1)
            missing = [i for i in span if i not in got]
            sent = asked if asked is not None else set(span)
            sizer.observe(len(sent), len(sent & set(missing)), chunk - spare, copies)
            if first_round and sizer.chunk(spare, room) * 2 <= chunk:
                break  # far too long for this link: begin again with shorter chunks
            first_round = False
            first, bits = _window(missing)
            asked = set(_named(first, bits))
            copies = _brick_copies(sizer.copies(chunk + sizer.overhead - spare))
            client.last_transfer["rounds"] += 1
            resend = _head("XferResend", client, seq, first=first, bits=bits, copies=copies)
            stuck = stuck + 1 if len(got) == had else 0  # rounds in a row that brought nothing
            had = len(got)
            for _ in range(sizer.retry_copies(len(resend) + _framing(client), stuck)):
                _send(client, defs.frame_id("XferResend"), resend)
    raise ProtocolError(f"table dump from node {client.node} did not complete within {budget:.0f} s")
