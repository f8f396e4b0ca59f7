"""BrickClient: commands, acknowledgements and table transfers over any
python-can bus (a CAN adapter, or one of brickrl's byte-link interfaces)."""

from __future__ import annotations

import queue
import random
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import can
import isotp
from cantools.database.errors import EncodeError

from . import auth, chunked, defs, pairing
from .airtime import LinkTiming, backoff
from .errors import BrickSilent, ProtocolError
from .framing import crc16, fd_length, is_fd_length

# Pair's ops by name, from the DBC (code, key, confirm)
PAIR_OPS = {
    str(name): value
    for value, name in defs.db().get_message_by_name("Pair").get_signal_by_name("op").choices.items()
}


@dataclass(frozen=True)
class TableDump:
    table: bytes
    n_states: int
    n_actions: int
    steps: int
    running: bool
    greedy: bool = False  # the brick was in greedy mode (header flags bit 1)


def pack_table(
    table: bytes,
    n_states: int,
    n_actions: int,
    seq: int,
    steps: int = 0,
    version: int | None = None,
    fmt: int | None = None,
) -> bytes:
    head = defs.db().encode_message(
        "TableHeader",
        {
            "version": defs.PROTOCOL_VERSION if version is None else version,
            "seq": seq,
            "format": defs.TABLE_FORMAT_INT8 if fmt is None else fmt,
            "n_states": n_states,
            "n_actions": n_actions,
            "steps": steps,
            "flags": 0,
        },
    )
    body = head + table
    return body + crc16(body).to_bytes(2, "big")


def unpack_table(data: bytes) -> tuple[dict[str, int], bytes]:
    """Header and table of a transfer; ValueError naming what is wrong."""
    n = defs.HEADER_LEN
    if len(data) < n + 2:
        raise ValueError(f"table transfer of {len(data)} bytes is shorter than its header")
    head = defs.db().decode_message("TableHeader", data[:n], decode_choices=False)
    if head["version"] != defs.PROTOCOL_VERSION:
        raise ValueError(f"table transfer version {head['version']}, expected {defs.PROTOCOL_VERSION}")
    if head["format"] != defs.TABLE_FORMAT_INT8:
        raise ValueError(f"table number format {head['format']} is unknown")
    cells = head["n_states"] * head["n_actions"]
    if len(data) != n + cells + 2:
        shape = f"{head['n_states']}x{head['n_actions']}"
        raise ValueError(f"table transfer of {len(data)} bytes for shape {shape}")
    if crc16(data[:-2]) != int.from_bytes(data[-2:], "big"):
        raise ValueError("table transfer CRC mismatch")
    return {k: int(v) for k, v in head.items()}, data[n:-2]


class TelemetryQueue(queue.Queue):  # type: ignore[type-arg]
    """Telemetry frames as they came, decoded only when taken: a training
    run over a fast link receives thousands a second and reads few."""

    def __init__(self, names: dict[int, str], maxsize: int) -> None:
        super().__init__(maxsize)
        self.names = names

    def get(self, block: bool = True, timeout: float | None = None) -> dict[str, Any]:
        can_id, data = super().get(block, timeout)
        sig = defs.db().decode_message(can_id, data, decode_choices=False)
        return {"kind": self.names[can_id], **sig}


class _Heard(can.Listener):
    """The client's ears on the Notifier: frames to the client, and a read
    that failed (a pty whose brick died, a serial adapter pulled) to the
    client as well, not as a traceback from the Notifier's thread."""

    def __init__(self, on_message: Any, on_error: Any) -> None:
        self._on_message, self._on_error = on_message, on_error

    def on_message_received(self, msg: can.Message) -> None:
        self._on_message(msg)

    def on_error(self, exc: Exception) -> None:
        self._on_error(exc)


# A transfer's wait on a full-duplex link beyond the air time: the brick's
# loop and the host's scheduling (a loaded machine included; a later answer
# is still taken).
TRANSFER_SLACK = 0.1
_LINK_DOWN = can.Message(arbitration_id=0)  # wakes whoever waits for a reply: the link failed


class BrickClient:
    """One brick (node) on a bus. Every command waits for its Ack and is
    retried when none comes; refusals raise ProtocolError with the reason."""

    def __init__(
        self,
        bus: can.BusABC,
        node: int = 1,
        fd: bool = False,
        timeout: float = 1.0,
        retries: int = 3,
        seed: int = 0,
        transfers: str = "auto",
        transfer_budget: float = 60.0,
        key: bytes | None = None,
        silent_after: float | None = None,
    ) -> None:
        """transfers: "isotp", "chunks" (chunked.py: selective repeat), or
        "auto": chunks on a byte link (a bus that tells its timing), ISO-TP
        on CAN. transfer_budget: seconds a table transfer may take in all.
        key: the brick's pairing key (auth.py): every frame is signed with
        it and only the brick's answers to this host's frames are taken;
        without one the host can only Ping and pair.
        silent_after: once the brick has been heard, a wait raises
        BrickSilent when nothing (no frame of its, no byte on a byte link)
        has come for this many seconds (longer than the brick's heartbeat
        in the state it is in); None: only the retries bound a wait."""
        if transfers not in ("auto", "isotp", "chunks"):
            raise ValueError(f"transfers {transfers!r}: auto, isotp or chunks")
        if not 0 <= node <= defs.MAX_NODE:
            raise ValueError(f"node {node} outside 0..{defs.MAX_NODE}")
        if key is not None and len(key) != auth.KEY_BYTES:
            raise ValueError(f"a pairing key is {auth.KEY_BYTES} bytes, not {len(key)}")
        if key is not None and bus.protocol == can.CanProtocol.CAN_20:
            raise ValueError(
                "classic CAN frames hold 8 bytes, too few for a signed frame (its body and an "
                f"{auth.TRAILER}-byte trailer): use a CAN FD bus or a byte link"
            )
        self.auth = auth.HostAuth(key) if key is not None else None
        self._pairing: auth.HostAuth | None = None
        self.refused = 0  # frames from this node that failed their tag or counter
        self.bus, self.node, self.fd = bus, node, fd
        self.timeout, self.retries = timeout, retries
        # A byte link says how fast it is (buses.ByteStreamBus.timing): every
        # wait below then counts the bytes on the wire; CAN is fast enough
        # that `timeout` alone does.
        self.timing: LinkTiming | None = getattr(bus, "timing", None)
        self.chunked = transfers == "chunks" or (transfers == "auto" and self.timing is not None)
        self.transfer_budget = transfer_budget
        framing = self._framing = self.timing.frame_bytes(0) if self.timing else 0
        head = defs.db().get_message_by_name("UpChunk").length
        # a signed frame's body leaves room for the trailer in the 64 bytes a frame may have
        frame = 64 if fd else 8
        body = min(frame, 64 - auth.TRAILER)
        self.chunk_sizer = chunked.ChunkSizer(
            body - head,
            head + framing + auth.TRAILER,
            head + auth.TRAILER,
            most_copies=chunked.MOST_COPIES_HALF
            if self.timing and self.timing.half_duplex
            else chunked.MOST_COPIES,
        )
        # a dump's chunk frames carry no trailer: their data may take its room
        self.dump_room = (frame - body) if key is not None else 0
        self._chunk_frames: queue.Queue[tuple[int, int, bytes]] = queue.Queue()
        # the last chunked transfer's XferBegins sent and its rounds of chunks (benchmarks)
        self.last_transfer: dict[str, int] = {"begins": 0, "rounds": 0}
        # the tags of the last chunked dump's XferBegins: the dump is bound to one of them
        self.dump_binds: list[bytes] = []
        self._down_chunk = defs.frame_id("DownChunk")
        self._xfer_state = defs.frame_id("XferState")
        self._chunk_head = defs.db().get_message_by_name("DownChunk").length
        self._rng = random.Random(node * 7919 + seed)
        self.tries: dict[str, list[int]] = {}  # how many sends each answered command took
        self._seq = 0
        self._replies: queue.Queue[can.Message] = queue.Queue()
        self._ids = {defs.frame_id(n) for n in ("Ack", "Pong", "XferState")}
        self._pong = defs.frame_id("Pong")
        self._pair_reply = defs.frame_id("PairReply")
        self._pong_seq = defs.db().get_message_by_name("Pong").get_signal_by_name("seq").start // 8
        self._pong_len = defs.db().get_message_by_name("Pong").length
        self._ack_cmd = defs.db().get_message_by_name("Ack").get_signal_by_name("cmd").start // 8
        self._unsigned_pongs: queue.Queue[bytes] = queue.Queue()
        self._pongs: dict[int, float] = {}  # when a Pong of each seq came
        self._pinged: dict[int, float] = {}  # when this host sent the Ping of each seq
        self.twins = False  # two bricks answered one Ping
        self._tele = {defs.frame_id(n): n for n in ("Telemetry", "Status", "Sensors", "Error")}
        self._tele_len = {i: defs.db().get_message_by_frame_id(i).length for i in self._tele}
        self._answers, self._ack_answers = self._bind_ids()
        self._lengths = {m.frame_id: m.length for m in defs.db().messages}
        self.telemetry = TelemetryQueue(self._tele, maxsize=100_000)
        self.link_error: Exception | None = None  # the bus read that failed, if one did
        self.silent_after = silent_after
        self._heard_at: float | None = None  # the last frame from this node
        self.notifier = can.Notifier(bus, [_Heard(self._on_message, self._on_link_error)], timeout=0.01)
        self._open_isotp()

    def _open_isotp(self) -> None:
        addr = isotp.Address(
            isotp.AddressingMode.Normal_11bits,
            txid=defs.TO_BRICK_BASE + self.node,
            rxid=defs.TO_HOST_BASE + self.node,
        )
        params = {
            "tx_data_length": 64 if self.fd else 8,
            "can_fd": self.fd,
            "blocking_send": True,
            "rx_flowcontrol_timeout": 1000,
            "rx_consecutive_frame_timeout": 1000,
            "stmin": 0,
            "blocksize": 0,
            "tx_padding": 0xCC if self.fd else None,
        }
        self.stack = isotp.NotifierBasedCanStack(self.bus, self.notifier, address=addr, params=params)
        self.stack.start()

    def close(self) -> None:
        self.stack.stop()
        self.notifier.stop()

    def __enter__(self) -> BrickClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @staticmethod
    def _bind_ids() -> tuple[dict[int, tuple[int, ...]], dict[int, tuple[int, ...]]]:
        """The host frames a brick frame may answer (their tags are its
        binds): by frame id (Pong), and for an Ack by its cmd. What is in
        neither is bound to nothing: the brick's unasked frames."""
        fid = defs.frame_id
        answers = {fid("Pong"): (fid("Ping"),)}
        acks = {m.frame_id & 0xFF: (m.frame_id,) for m in defs.db().messages if m.senders == ["HOST"]}
        acks[defs.UPLOAD_CMD] = (fid("TableHeader"),)  # the upload's Ack: bound to the upload
        return answers, acks

    def _authentic(self, can_id: int, data: bytes) -> bytes | None:
        """The body of a brick frame signed with this host's key and bound
        to what this host asked (or unasked and fresh); None otherwise."""
        if can_id in (self._down_chunk, self._xfer_state):
            return data  # not signed: the dump they carry is, and what XferState steers is
        if can_id == defs.frame_id("Ack"):
            ids = self._ack_answers.get(data[self._ack_cmd], ()) if len(data) > self._ack_cmd else ()
        else:
            ids = self._answers.get(can_id, ())
        for who in (self._pairing, self.auth):
            if who is None:
                continue
            binds = who.asked(*ids) if ids else [auth.UNBOUND]
            body = who.accept(can_id, data, binds) if binds else None
            if body is not None:
                return body
        if self.auth is None and len(data) == self._lengths.get(can_id):
            return data  # pairing, keyless: an unpaired brick's answer (a refusal) is unsigned
        return None

    def _on_message(self, msg: can.Message) -> None:
        if msg.is_error_frame or not msg.data or msg.data[0] != self.node:
            return
        self._heard_at = time.monotonic()  # a damaged or badly signed frame is a live brick too
        if not is_fd_length(len(msg.data)):  # no brick sends it: a damaged or foreign frame
            self.refused += 1
            return
        if msg.arbitration_id == self._pong and len(msg.data) > self._pong_seq:
            self._check_twin(msg.data[self._pong_seq])  # signed or not: a brick with another key counts
        if msg.arbitration_id == self._pair_reply:
            if len(msg.data) in (self._lengths[self._pair_reply], pairing.KEY_FRAME):
                self._replies.put(msg)  # never signed: what it carries is checked by the confirm
            return
        if self.auth is not None or self._pairing is not None:
            body = self._authentic(msg.arbitration_id, bytes(msg.data))
            if body is None:
                if msg.arbitration_id == self._pong and len(msg.data) == self._pong_len:
                    self._unsigned_pongs.put(bytes(msg.data))  # an unpaired brick: said so, never obeyed
                self.refused += 1
                return
            msg = can.Message(arbitration_id=msg.arbitration_id, data=body, is_extended_id=False)
        if msg.arbitration_id in self._ids:
            self._replies.put(msg)
        elif msg.arbitration_id == self._down_chunk and len(msg.data) >= self._chunk_head:
            n = self._chunk_head
            head = defs.db().decode_message(self._down_chunk, bytes(msg.data[:n]), decode_choices=False)
            self._chunk_frames.put((int(head["seq"]), int(head["index"]), bytes(msg.data[n:])))
        elif (
            msg.arbitration_id in self._tele  # a frame too short to decode is a foreign one: skip it
            and len(msg.data) >= self._tele_len[msg.arbitration_id]
            and not self.telemetry.full()
        ):
            self.telemetry.put((msg.arbitration_id, bytes(msg.data)))

    def _check_twin(self, seq: int) -> None:
        """Two Pongs to one Ping of this host's, within 2 s of it: two
        bricks answer this node id. (A Ping replayed later, which the brick
        answers again, is outside the window.)"""
        now = time.monotonic()
        if now - self._pinged.get(seq, -10.0) > 2.0:
            return
        if now - self._pongs.get(seq, -10.0) < 2.0:
            self.twins = True
            warnings.warn(
                f"two bricks answer node {self.node}: give one of them another id "
                "(or someone replayed this host's Ping)",
                stacklevel=1,
            )
        self._pongs[seq] = now

    def _next_seq(self) -> int:
        self._seq = (self._seq + 1) & 0xFF
        return self._seq

    def _send(self, name: str, **signals: int) -> int:
        head = {"node": self.node, "seq": (self._seq + 1) & 0xFF}
        try:
            data = defs.db().encode_message(name, head | signals)
        except EncodeError as e:  # a value the definition does not allow: nothing is sent
            raise ValueError(f"{name}: {e}") from None
        seq = self._next_seq()
        self.send_frame(defs.frame_id(name), data)
        return seq

    def send_frame(self, can_id: int, body: bytes, counter: int | None = None, signed: bool = True) -> None:
        """One frame, signed when this host has a key (each call with a new
        counter, copies too: the brick takes a counter once); signed=False:
        unsigned even with a key (tests: what an outsider sends)."""
        # a CAN FD length, padded with 0: before the trailer when signed
        # (the brick takes the chunk's length from the transfer, a command's
        # from its message), at the end when not
        if self.auth is not None and signed:
            body = body + bytes(fd_length(len(body) + auth.TRAILER) - auth.TRAILER - len(body))
            data = self.auth.sign(can_id, body, counter)
        else:
            data = body + bytes(fd_length(len(body)) - len(body))
        self.bus.send(
            can.Message(arbitration_id=can_id, data=data, is_extended_id=False, is_fd=len(data) > 8)
        )

    def _sync(self, budget: float | None = None) -> None:
        """Before the first signed command: a Ping, whose Pong tells the
        highest counter the brick took; this host goes on above it.
        budget: keep asking this many seconds (a transfer's), not retries."""
        if self.auth is not None and not self.auth.synced:
            self.ping(budget)

    def _on_link_error(self, exc: Exception) -> None:
        self.link_error = exc
        self._replies.put(_LINK_DOWN)

    def check_link(self) -> None:
        """ProtocolError at once when the bus failed under the client (no
        reply can come any more: waiting out the retries would only hang)."""
        if self.link_error is not None:
            raise ProtocolError(f"the link to node {self.node} failed: {self.link_error}")

    def last_heard(self) -> float | None:
        """time.monotonic() of the last frame from this node (or byte on a byte link)."""
        byte = getattr(self.bus, "heard_at", None)  # a byte link hears damaged frames' bytes too
        times = [t for t in (self._heard_at, byte) if t]
        return max(times) if times else None

    def _check_silence(self) -> None:
        """BrickSilent once the brick, heard before, has said nothing at all
        for silent_after while this host waits on it: longer than its
        heartbeat (Status, Telemetry), so a live brick would have spoken,
        even one whose reply was lost (that is a retry's business)."""
        heard = self.last_heard()
        if self.silent_after is None or heard is None:
            return  # never heard: the retries' own message says more
        # half duplex: the brick cannot speak while this host's bytes are on the air
        since = max(heard, getattr(self.bus, "talk_end", 0.0))
        quiet = time.monotonic() - since
        if quiet >= self.silent_after:
            raise BrickSilent(
                f"node {self.node} went silent: nothing heard from it for {quiet:.1f} s, "
                "asked and unanswered: hung, switched off or out of range?"
            )

    def _reply(self, timeout: float) -> can.Message | None:
        self.check_link()
        end = time.monotonic() + timeout
        while True:  # in slices, so a brick gone silent is seen within one
            try:
                msg = self._replies.get(timeout=max(0.0, min(end - time.monotonic(), 0.1)))
                break
            except queue.Empty:
                self._check_silence()
                if time.monotonic() >= end:
                    return None
        if msg is _LINK_DOWN:
            self._replies.put(msg)  # for every later wait too
            self.check_link()
        return msg

    def _wait(
        self, reply: str, seq: int | set[int], cmd: int | None, timeout: float
    ) -> dict[str, int] | None:
        seqs = seq if isinstance(seq, set) else {seq}
        deadline = time.monotonic() + timeout
        want = defs.frame_id(reply)
        self.check_link()
        while (left := deadline - time.monotonic()) > 0:
            if (msg := self._reply(left)) is None:
                return None
            if msg.arbitration_id != want:
                continue
            sig = defs.db().decode_message(msg.arbitration_id, msg.data, decode_choices=False)
            if sig["seq"] in seqs and (cmd is None or sig["cmd"] == cmd):
                return {k: int(v) for k, v in sig.items()}
        return None

    def _wait_transfer(self, seq: int, timeout: float) -> dict[str, Any] | None:
        """A chunked upload's answer to XferCheck: its XferState, or an Ack
        (the upload's, or the brick's no_transfer)."""
        deadline = time.monotonic() + timeout
        check = defs.frame_id("XferCheck") & 0xFF
        while (left := deadline - time.monotonic()) > 0:
            if (msg := self._reply(left)) is None:
                return None
            sig = defs.db().decode_message(msg.arbitration_id, msg.data, decode_choices=False)
            kind = defs.db().get_message_by_frame_id(msg.arbitration_id).name
            if sig["seq"] != seq or kind == "Pong":
                continue
            if kind == "Ack" and sig["cmd"] not in (defs.UPLOAD_CMD, check):
                continue
            return {"kind": kind, **{k: int(v) for k, v in sig.items()}}
        return None

    def _drain_chunks(self) -> None:
        while not self._chunk_frames.empty():
            self._chunk_frames.get_nowait()

    def _reply_wait(self, request: int, reply: int) -> float:
        """How long an answer may take: on a half-duplex link the other end
        may be in the middle of its longest frame, then the request and the
        reply take their air time."""
        t = self.timing
        if t is None or not t.half_duplex:
            return self.timeout
        return max(self.timeout, t.quiet * 2 + t.longest_frame + t.air(request) + t.air(reply) + 0.2)

    def _transfer_wait(self, request: int, reply: int) -> float:
        """A transfer's wait for an answer. On a full-duplex link the brick
        answers as soon as it has read the request, and an answer that comes
        late is still taken by the next wait (the tags it may be bound to are
        kept), so a retry costs only its copies' bytes: wait the air time
        and TRANSFER_SLACK, not a command's timeout (at 10% byte damage most
        round trips fail, and each failed one used to cost the timeout).
        Half duplex: as _reply_wait (the air is shared: a copy costs time)."""
        t = self.timing
        if t is None or t.half_duplex:
            return self._reply_wait(request, reply)
        return min(self._reply_wait(request, reply), t.air(request) + t.air(reply) + TRANSFER_SLACK)

    def _pause(self, attempt: int) -> None:
        """Before a retry: a random part, so this host and the brick's own
        periodic traffic (or another host) do not stay in step."""
        if attempt:
            base = self.timing.longest_frame if self.timing and self.timing.half_duplex else 0.02
            time.sleep(backoff(self._rng, attempt, base))

    def _count(self, what: str, tries: int) -> None:
        self.tries.setdefault(what, []).append(tries)

    def command(self, name: str, **signals: int) -> dict[str, int]:
        cmd = defs.frame_id(name) & 0xFF
        msg = defs.db().get_message_by_name(name)
        wait = self._reply_wait(
            msg.length + self._trailer, defs.db().get_message_by_name("Ack").length + self._trailer
        )
        self._sync()
        resynced = False
        for attempt in range(self.retries + 1):
            self._pause(attempt)
            seq = self._send(name, **signals)
            ack = self._wait("Ack", seq, cmd, wait)
            if ack is None:
                resynced = resynced or self.resync(wait)
                continue
            self._count(name, attempt + 1)
            if ack["status"] != defs.STATUS["ok"]:
                raise ProtocolError(self._refusal(name, ack["status"]))
            return ack
        why = (
            "is the brick on and on this node id?"
            if self.auth is not None
            else "a brick takes only frames signed with its key, and this host has none "
            "(--key-file, or `brickrl pair`)"
        )
        raise ProtocolError(
            f"node {self.node} did not answer {name} ({self.retries + 1} tries, {wait:.2g} s each): {why}"
        )

    def resync(self, budget: float) -> bool:
        """After a frame went unanswered: a paired brick refuses a stale
        counter in silence, as any bad frame (it may have restarted from
        its stored floor, above this host's, or another host of the key
        went higher), so learn its counter again from a Ping, within
        budget. True when it was tried (once a command is enough)."""
        if self.auth is None:
            return False
        self.auth.synced = False
        try:
            self._sync(budget)
        except BrickSilent:
            raise
        except ProtocolError:
            pass  # unanswered too: the command's own retries go on, and say so
        return True

    def _refusal(self, what: str, status: int) -> str:
        name = defs.status_name(status)
        return f"node {self.node} refused {what}: {defs.STATUS_TEXT.get(name, name)} ({name})"

    @property
    def _trailer(self) -> int:
        return auth.TRAILER if self.auth is not None else 0

    def ping(self, budget: float | None = None) -> dict[str, int]:
        """The brick's versions and state. With a key, the Ping carries a
        fresh nonce and only a Pong signed with the key and bound to it is
        taken; it tells the brick's counters (the next command goes above).
        budget: try for this many seconds instead of retries + 1 times, and
        on a byte link send as many copies (each its own seq and nonce) as
        its measured error rate asks for, as a transfer's frames are."""
        request = defs.db().get_message_by_name("Ping").length + self._trailer
        # with a budget (a transfer's), waited for as a transfer's frames:
        # short waits, copies doubling while unanswered, a late Pong to an
        # earlier try taken
        waiting = self._reply_wait if budget is None else self._transfer_wait
        wait = waiting(request, self._pong_len + self._trailer)
        trip = request + self._pong_len + self._trailer + 2 * self._framing
        deadline = None if budget is None else time.monotonic() + budget
        while not self._unsigned_pongs.empty():
            self._unsigned_pongs.get_nowait()
        attempt = 0
        seqs: set[int] = set()
        while attempt <= self.retries if deadline is None else time.monotonic() < deadline:
            self._pause(min(attempt, 3))
            attempt += 1
            unanswered = 0 if budget is None else attempt - 1
            copies = self.chunk_sizer.retry_copies(trip, unanswered) if self.timing else 1
            if budget is None:
                seqs = set()
            for _ in range(copies):
                head = {
                    "node": self.node,
                    "seq": (self._seq + 1) & 0xFF,
                    "host_version": defs.PROTOCOL_VERSION,
                }
                data = defs.db().encode_message("Ping", head)
                seq = self._next_seq()
                seqs.add(seq)
                self._pinged[seq] = time.monotonic()
                self.send_frame(defs.frame_id("Ping"), data, auth.nonce() if self.auth is not None else None)
            pong = self._wait("Pong", seqs, None, wait)
            self.chunk_sizer.observe_frames(1, pong is None, trip, copies)
            if pong is not None:
                self._count("Ping", attempt)
                if pong["protocol_version"] != defs.PROTOCOL_VERSION:
                    raise ProtocolError(
                        f"node {self.node} speaks protocol {pong['protocol_version']}, "
                        f"this host {defs.PROTOCOL_VERSION}"
                    )
                if self.auth is not None:
                    self.auth.raise_to(pong["counter"])
                return pong
            if not self._unsigned_pongs.empty():
                raise ProtocolError(
                    f"node {self.node} answered unsigned: it is not paired (an RCX: `make flash` "
                    "builds the key in; an emulator: --key-file, or `brickrl pair` with --pair-open)"
                )
        raise ProtocolError(f"node {self.node} did not answer Ping: no brick, wrong node id or a dead link")

    def pair(self, ask_code: Callable[[], str | int]) -> bytes:
        """Pair with the brick over the air and return the new key (16
        bytes), which this host signs with from then on. The brick must
        have a hand on it (the emulator's --pair-open); it shows a code,
        which ask_code (called once the brick has drawn it) returns as the
        user typed it. The key comes from an X25519 exchange masked with
        the code (pairing.py): it never crosses the air."""
        if not self.fd:
            raise ValueError("pairing sends 48-byte frames: use a CAN FD bus or a byte link (--fd)")
        self._exchange_pair("code", b"")
        typed = ask_code()
        code = typed if isinstance(typed, int) else pairing.parse_code(typed)
        attempt = pairing.HostPairing(code)
        key = attempt.key_from(self._exchange_pair("key", attempt.sent))
        offer = auth.HostAuth(key)
        pair_id = defs.frame_id("Pair")
        cmd = pair_id & 0xFF
        ack_len = self._lengths[defs.frame_id("Ack")]
        wait = self._reply_wait(self._lengths[pair_id] + auth.TRAILER, ack_len + auth.TRAILER)
        self._pairing = offer
        try:
            for n in range(self.retries + 1):
                self._pause(n)
                seq = self._next_seq()
                body = self._pair_body(seq, "confirm")
                trip = 2 * (len(body) + auth.TRAILER + self._framing)
                copies = self.chunk_sizer.copies(trip)
                for _ in range(copies):  # each with its counter: the brick answers every good one
                    data = offer.sign(pair_id, body)  # with the new key: the brick checks it has the same
                    msg = can.Message(arbitration_id=pair_id, data=data, is_extended_id=False, is_fd=True)
                    self.bus.send(msg)
                ack = self._wait("Ack", seq, cmd, wait)
                self.chunk_sizer.observe_frames(1, ack is None, trip, copies)
                if ack is None:
                    continue
                if ack["status"] == defs.STATUS["bad_tag"]:
                    raise ProtocolError(
                        f"node {self.node} did not take the key: the code was mistyped, or someone is "
                        "between this host and the brick. It shows a new code now: pair again"
                    )
                if ack["status"] != defs.STATUS["ok"]:
                    raise ProtocolError(self._refusal("the pairing", ack["status"]))
                self.auth, offer.brick_counter = offer, None
                self.auth.synced = False
                self._sync()
                return key
        finally:
            self._pairing = None
        raise ProtocolError(f"node {self.node} did not answer the pairing's confirm")

    def _pair_body(self, seq: int, op: str) -> bytes:
        return defs.db().encode_message("Pair", {"node": self.node, "seq": seq, "op": PAIR_OPS[op]})

    def _exchange_pair(self, op: str, extra: bytes) -> bytes:
        """Pair op (code or key, unsigned: nothing is agreed yet) until its
        PairReply comes; the bytes after the reply's message."""
        pair_id, reply_id = defs.frame_id("Pair"), defs.frame_id("PairReply")
        head = self._lengths[pair_id]
        size = fd_length(head + len(extra))
        wait = self._reply_wait(size, size)
        for n in range(self.retries + 1):
            self._pause(n)
            seq = self._next_seq()
            body = self._pair_body(seq, op) + extra
            # copies as the link's measured damage asks: the brick answers a
            # copy as it answered the first (the same code, the same key)
            copies = self.chunk_sizer.copies(2 * size + 2 * self._framing)
            for _ in range(copies):
                self.send_frame(pair_id, body, signed=False)
            got = self._pair_answer(seq, op, head, len(extra), reply_id, wait)
            self.chunk_sizer.observe_frames(1, got is None, 2 * size + 2 * self._framing, copies)
            if got is not None:
                return got
        raise ProtocolError(
            f"node {self.node} did not answer the pairing: is a hand on the brick (the emulator's "
            "--pair-open)? An RCX takes its key when `make flash` builds it in"
        )

    def _pair_answer(self, seq: int, op: str, head: int, n: int, reply_id: int, wait: float) -> bytes | None:
        """The n bytes after PairReply op's message for seq, None on silence;
        ProtocolError when the brick refuses (an Ack)."""
        pair_id = defs.frame_id("Pair")
        deadline = time.monotonic() + wait
        self.check_link()
        while (left := deadline - time.monotonic()) > 0:
            if (msg := self._reply(left)) is None:
                break
            sig = defs.db().decode_message(msg.arbitration_id, msg.data[:head], decode_choices=False)
            if sig["seq"] != seq:
                continue
            if msg.arbitration_id == reply_id and sig["op"] == PAIR_OPS[op]:
                return bytes(msg.data[head : head + n])
            if msg.arbitration_id == defs.frame_id("Ack") and sig["cmd"] == pair_id & 0xFF:
                raise ProtocolError(self._refusal("the pairing", int(sig["status"])))
        return None

    def control(self, op: str) -> None:
        """One of the DBC's ops by name (defs.OPS): start, stop, greedy, ..."""
        try:
            code = defs.OPS[op]
        except KeyError:
            raise ValueError(f"no control op {op!r}; ops: {', '.join(defs.OPS)}") from None
        self.command("Control", op=code)

    def set_params(
        self, algo: int, rounding: int, alpha: int, gamma: int, epsilon: int, task: int = 0
    ) -> None:
        """The core's bytes and the task (defs.TASKS: 0 tony, 1 seeker). A
        task other than the brick's current one empties its table."""
        self.command(
            "SetParams", algo=algo, rounding=rounding, alpha=alpha, gamma=gamma, epsilon=epsilon, task=task
        )

    def set_seed(self, seed: int) -> None:
        self.command("SetSeed", seed=seed)

    def set_node(self, new_node: int) -> None:
        self.command("SetNode", new_node=new_node)

    def _transfer_time(self, size: int) -> float:
        """How long sending a transfer of `size` bytes may take: 3 timeouts
        for each 256 bytes (230 bytes take 1.3 s on IR, a 72 x 9 table's 660
        about 3.5 s)."""
        return 3 * self.timeout * -(-size // 256)

    def _drain_isotp(self) -> None:
        while self.stack.available():
            self.stack.recv()

    def dump_table(self) -> TableDump:
        """A consistent snapshot; retried when a transfer arrives damaged.
        The transfer itself answers the request; an Ack only refuses it."""
        if self.chunked:
            return self._dump_chunked()
        problems = []
        control = defs.frame_id("Control") & 0xFF
        begin = self._reply_wait(defs.db().get_message_by_name("Control").length, 64)
        for attempt in range(self.retries + 1):
            self._pause(attempt)
            self._drain_isotp()
            self._sync()
            seq = self._send("Control", op=defs.OPS["dump"])
            deadline = time.monotonic() + max(3 * self.timeout, begin)  # for the transfer to begin
            data = None
            # one under way may take longer (a 72 x 9 table on IR): the ISO-TP
            # stack drops it when a frame is over a second late
            while data is None and (time.monotonic() < deadline or self.stack.is_rx_active()):
                data = self.stack.recv(block=True, timeout=0.01)
                ack = self._wait("Ack", seq, control, 0)
                if ack is not None and ack["status"] != defs.STATUS["ok"]:
                    if defs.status_name(ack["status"]) != "busy":
                        raise ProtocolError(self._refusal("dump", ack["status"]))
                    problems.append("busy")
                    time.sleep(0.05)
                    break
            if data is None:
                problems.append("no transfer")
                continue
            try:
                head, table = unpack_table(self._open_transfer(bytes(data), defs.frame_id("Control")))
            except ValueError as e:
                problems.append(str(e))
                continue
            if head["seq"] != seq:
                problems.append(f"stale transfer (seq {head['seq']}, asked {seq})")
                continue
            self._count("dump", attempt + 1)
            return TableDump(
                table,
                head["n_states"],
                head["n_actions"],
                head["steps"],
                bool(head["flags"] & 1),
                bool(head["flags"] & 2),
            )
        raise ProtocolError(
            f"table dump from node {self.node} failed {self.retries + 1} times: " + "; ".join(problems)
        )

    def _dump_chunked(self) -> TableDump:
        deadline = time.monotonic() + self.transfer_budget
        problems = []
        self._sync(self.transfer_budget)
        while (left := deadline - time.monotonic()) > 0:
            data = chunked.dump(self, left)
            try:
                opened = self._open_transfer(data, defs.frame_id("XferBegin"), self.dump_binds)
                head, table = unpack_table(opened)
            except ValueError as e:  # every chunk passed its frame's CRC: the brick's own fault
                if str(e) not in problems:
                    problems.append(str(e))
                continue
            self._count("dump", 1 + len(problems))
            shape, flags = (head["n_states"], head["n_actions"]), head["flags"]
            return TableDump(table, *shape, head["steps"], bool(flags & 1), bool(flags & 2))
        raise ProtocolError(f"table dump from node {self.node} failed: " + "; ".join(problems))

    def _open_transfer(self, data: bytes, request: int, sent: list[bytes] | None = None) -> bytes:
        """A dump's bytes without their trailer, once its tag (bound to the
        request that asked for it: the tags kept for its id, or sent, those
        of the requests this dump sent) is this brick's; ValueError otherwise."""
        if self.auth is None:
            return data
        binds = sent if sent else self.auth.asked(request)
        body = self.auth.accept(defs.frame_id("TableHeader"), data, binds, ordered=False)
        if body is None:
            raise ValueError("table transfer not signed by this brick for this request")
        return body

    def _seal_transfer(self, payload: bytes) -> bytes:
        """An upload's trailer: the transfer signed whole, with its own counter."""
        if self.auth is None:
            return payload
        return self.auth.sign(defs.frame_id("TableHeader"), payload)

    def _upload_chunked(self, table: bytes, n_states: int, n_actions: int) -> None:
        deadline = time.monotonic() + self.transfer_budget
        tries = 0
        self._sync(self.transfer_budget)
        while (left := deadline - time.monotonic()) > 0:
            tries += 1
            ack = chunked.upload(
                self, lambda seq: self._seal_transfer(pack_table(table, n_states, n_actions, seq)), left
            )
            name = defs.status_name(ack["status"])
            if name == "ok":
                self._count("upload", tries)
                return
            if name == "stale" and self.auth is not None:
                self.auth.synced = False
                self._sync(max(deadline - time.monotonic(), 0.0))
                continue
            if name not in ("bad_crc", "bad_length", "busy"):
                raise ProtocolError(self._refusal("the table upload", ack["status"]))
        budget = self.transfer_budget
        raise ProtocolError(f"table upload to node {self.node} did not complete in {budget:.0f} s")

    def upload_table(self, table: bytes, n_states: int, n_actions: int) -> None:
        """Applied by the brick only when it arrived whole and verified."""
        if self.chunked:
            return self._upload_chunked(table, n_states, n_actions)
        problems = []
        self._sync()
        for attempt in range(self.retries + 1):
            self._pause(attempt)
            seq = self._next_seq()
            payload = self._seal_transfer(pack_table(table, n_states, n_actions, seq))
            try:
                self.stack.send(payload, send_timeout=self._transfer_time(len(payload)))
            except isotp.BlockingSendFailure as e:
                problems.append(f"send failed ({e})")
                continue
            # the stack is done when the port has the bytes, not when the air
            # has carried them: the wait for the Ack counts their air time
            air = self.timing.transfer(len(payload)) if self.timing else 0.0
            ack = self._wait("Ack", seq, defs.UPLOAD_CMD, air + self._reply_wait(0, 5 + self._trailer))
            if ack is None:
                problems.append("no ack")
                continue
            name = defs.status_name(ack["status"])
            if name == "ok":
                self._count("upload", attempt + 1)
                return
            if name == "stale" and self.auth is not None:
                problems.append(name)
                self.auth.synced = False
                self._sync()
                continue
            if name in ("bad_crc", "bad_length", "busy"):  # damaged on the way: send again
                problems.append(name)
                continue
            raise ProtocolError(self._refusal("the table upload", ack["status"]))
        raise ProtocolError(
            f"table upload to node {self.node} failed {self.retries + 1} times: " + "; ".join(problems)
        )
