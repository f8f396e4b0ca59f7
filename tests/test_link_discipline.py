"""The brick's link discipline (protocol/README.md): replies before
unsolicited frames, one held frame of each unsolicited kind (the newest),
nothing unsolicited within HostWindowMs of a host frame, telemetry at the
DBC's rates; and in the emulator, a control loop that keeps its period on
the wall clock whatever its link does."""

from __future__ import annotations

import contextlib
import os
import time
import tty
from collections.abc import Iterator

import can

from brickrl.brick.emulator import Emulator
from brickrl.protocol import defs
from brickrl.protocol.auth import HostAuth
from brickrl.protocol.cbrick import CBrick
from brickrl.protocol.client import BrickClient
from brickrl.protocol.framing import Deframer, crc16, lnp_encode, stream_encode
from brickrl_sim.lightroom import load_room

from .signing import KEY, tx_frames

TELEMETRY, STATUS, SENSORS = (defs.frame_id(n) for n in ("Telemetry", "Status", "Sensors"))
UNSOLICITED = {TELEMETRY, STATUS, SENSORS}
ACK, PONG, CONTROL = defs.frame_id("Ack"), defs.frame_id("Pong"), defs.frame_id("Control")
WINDOW = defs.HOST_WINDOW_MS
PERIOD = 100  # ms, the control period (TONY_APP_PERIOD_MS)
TRAILER = defs.db().get_message_by_name("AuthTrailer").length
# a dump: the table header, the 24 x 9 table, its CRC and the transfer's trailer
DUMP_SIZE = defs.HEADER_LEN + 24 * 9 + 2 + TRAILER


def _decode(can_id: int, data: bytes) -> dict[str, int]:
    return {k: int(v) for k, v in defs.db().decode_message(can_id, data, decode_choices=False).items()}


class Brick:
    """The C brick on a clock the test sets, frame by frame."""

    def __init__(self, telemetry_every: int | None = None, frame_len: int = 64) -> None:
        self.b = CBrick(node=1, frame_len=frame_len, host_key=KEY)  # paired: what it is given is signed
        if telemetry_every is not None:
            self.b.telemetry_every(telemetry_every)
        self.so, self.seq = self.b.so, 0
        self.at(0)
        self.tx()  # the first heartbeat

    def at(self, ms: int) -> None:
        self.t = ms
        self.so.bs_set_time(ms)
        self.so.bs_poll()

    def tx(self) -> list[tuple[int, bytes]]:
        """What the brick sent, each frame's trailer checked and cut off."""
        return tx_frames(self.b)

    def command(self, name: str, node: int = 1, **signals: int) -> int:
        self.seq = (self.seq + 1) & 0xFF
        self.b.rx_frame(
            defs.frame_id(name), defs.db().encode_message(name, {"node": node, "seq": self.seq, **signals})
        )
        return self.seq

    def ping(self, node: int = 1) -> int:
        return self.command("Ping", node=node, host_version=defs.PROTOCOL_VERSION)

    def steps(self) -> int:
        return int(self.so.bs_steps())

    def start(self) -> list[tuple[int, bytes]]:
        """Started now: steps 0, 1, 2 run within the host's window (their
        unsolicited frames held), then at the window's end what was held
        goes; returns that."""
        self.command("Control", op=defs.OPS["start"])
        assert _kinds(self.tx()) == [ACK]
        t0 = self.t
        for k in range(3):
            self.at(t0 + k * PERIOD)
            assert _kinds(self.tx()) == []
        self.at(t0 + WINDOW)
        assert self.steps() == 3
        return self.tx()


def _kinds(frames: list[tuple[int, bytes]]) -> list[int]:
    return [i for i, _ in frames]


def test_replies_jump_ahead_of_queued_telemetry() -> None:
    b = Brick(telemetry_every=1)
    b.start()
    b.at(b.t + PERIOD)  # a step: its telemetry waits in its slot, nothing taken
    seq = b.ping()
    out = b.tx()
    assert _kinds(out) == [PONG] and _decode(*out[0])["seq"] == seq  # the older telemetry waits
    b.at(b.t + PERIOD)
    b.at(b.t + WINDOW - PERIOD)
    (tele,) = [f for f in b.tx() if f[0] == TELEMETRY]
    assert _decode(*tele)["step"] == b.steps() - 1  # the newest only: the one before was replaced


def test_a_dump_goes_before_the_telemetry_of_the_steps_it_spans() -> None:
    b = Brick(telemetry_every=1, frame_len=8)  # classic CAN frames: a long transfer
    b.start()
    b.command("Control", op=defs.OPS["dump"])
    assert _kinds(b.tx()) == [defs.TO_HOST_BASE + 1]  # its first frame, and nothing else
    b.b.rx_frame(defs.TO_BRICK_BASE + 1, bytes([0x30, 0, 0]))  # flow control: send everything
    frames: list[tuple[int, bytes]] = []
    for _ in range(20):  # the steps go on while the table goes out
        b.at(b.t + PERIOD)
        frames += b.tx()
    kinds = _kinds(frames)
    last_tp = max(i for i, k in enumerate(kinds) if k == defs.TO_HOST_BASE + 1)
    first_unsolicited = min(i for i, k in enumerate(kinds) if k in UNSOLICITED)
    assert last_tp < first_unsolicited, "telemetry went out during the transfer"
    # 6 bytes in the first frame, 7 in each next one
    assert kinds.count(defs.TO_HOST_BASE + 1) == -(-(DUMP_SIZE - 6) // 7)
    assert TELEMETRY in kinds[first_unsolicited:]  # and then the telemetry goes on


def test_a_queue_full_of_telemetry_never_drops_an_ack() -> None:
    b = Brick(telemetry_every=1)
    b.start()
    for _ in range(50):  # 50 steps, nothing taken: telemetry, status and sensors pile up
        b.at(b.t + PERIOD)
    ring = int(b.so.bs_txq_size())
    seqs = [b.command("Control", op=defs.OPS["learn"]) for _ in range(ring)]
    out = b.tx()
    assert _kinds(out) == [ACK] * ring, "an ack was dropped or telemetry went first"
    assert [_decode(*f)["seq"] for f in out] == seqs
    b.at(b.t + WINDOW)
    out = b.tx()
    assert _kinds(out) == [TELEMETRY, STATUS, SENSORS]  # one of each kind
    assert _decode(*out[0])["step"] == b.steps() - 1  # the newest


def test_a_queue_full_of_replies_keeps_the_first_and_a_transfer_leaves_room() -> None:
    b = Brick()
    ring, spare = int(b.so.bs_txq_size()), int(b.so.bs_tx_spare())
    seqs = [b.ping() for _ in range(ring + 2)]
    out = b.tx()
    # the ring holds what came first; the rest is lost, and the host retries it
    assert [_decode(*f)["seq"] for f in out] == seqs[:ring] and _kinds(out) == [PONG] * ring
    # a dump's data frames leave `spare` slots: acks still fit while it waits
    b = Brick(frame_len=8)
    b.command("Control", op=defs.OPS["dump"])
    b.b.rx_frame(defs.TO_BRICK_BASE + 1, bytes([0x30, 0, 0]))
    b.at(b.t + 1)
    pings = [b.ping() for _ in range(spare)]
    out = b.tx()
    tp = [f for f in out if f[0] == defs.TO_HOST_BASE + 1]
    assert len(tp) == ring - spare  # the first frame and the data frames that fit
    assert [_decode(*f)["seq"] for f in out if f[0] == PONG] == pings
    for _ in range(20):  # and the transfer goes on to its end
        b.at(b.t + 1)
        tp += [f for f in b.tx() if f[0] == defs.TO_HOST_BASE + 1]
    assert len(tp) == 1 + -(-(DUMP_SIZE - 6) // 7)
    whole = b"".join(data[2:] if i == 0 else data[1:] for i, (_, data) in enumerate(tp))[:DUMP_SIZE]
    table = b.b.host.accept(defs.frame_id("TableHeader"), whole, b.b.host.asked(CONTROL), ordered=False)
    assert table is not None, "the dump's trailer is not the brick's, for the request"
    assert crc16(table[:-2]) == int.from_bytes(table[-2:], "big")  # nothing lost on the way


def test_nothing_unsolicited_within_the_host_window_then_telemetry_resumes() -> None:
    b = Brick(telemetry_every=1)
    b.start()
    for _ in range(3):  # the line is free: a telemetry a step
        b.at(b.t + PERIOD)
        assert TELEMETRY in _kinds(b.tx())
    for host_frame in ("ping", "isotp", "broadcast"):
        heard = b.t
        if host_frame == "ping":
            b.ping()
        elif host_frame == "isotp":  # any ISO-TP frame to this brick (a stray flow control)
            b.b.rx_frame(defs.TO_BRICK_BASE + 1, bytes([0x30, 0, 0]))
        else:
            b.ping(node=defs.BROADCAST)
        got: list[int] = []
        before = b.steps()
        for ms in range(heard, heard + WINDOW, 10):  # the brick's clock, every 10 ms
            b.at(ms)
            got += _kinds(b.tx())
        assert b.steps() - before == 2, "the steps did not go on"
        assert not UNSOLICITED & set(got), f"unsolicited frames within the window after {host_frame}: {got}"
        b.at(heard + WINDOW)
        assert TELEMETRY in _kinds(b.tx()), "telemetry did not resume"
        b.at(b.t + PERIOD)
        assert TELEMETRY in _kinds(b.tx())
    # traffic for another brick leaves the line to this one
    b.ping(node=2)
    b.at(b.t + PERIOD)
    assert TELEMETRY in _kinds(b.tx())


def test_the_host_has_the_line_again_after_the_bricks_reply() -> None:
    """The window is counted again from when the reply went out: the port
    asks brick_tx for a frame once its transmitter is free."""
    b = Brick(telemetry_every=1)
    b.start()
    b.ping()
    b.at(b.t + 200)  # the port's transmitter was busy until now: the Pong goes
    assert _kinds(b.tx()) == [PONG]
    sent = b.t
    got: list[int] = []
    for ms in range(sent, sent + WINDOW, 10):
        b.at(ms)
        got += _kinds(b.tx())
    assert not UNSOLICITED & set(got), got  # the host's next frame would find the line free
    b.at(sent + WINDOW)
    assert TELEMETRY in _kinds(b.tx())


def test_telemetry_sensors_and_status_come_at_the_dbcs_rates() -> None:
    b = Brick()  # the DBC's TelemetryEverySteps, SensorsEverySteps, StatusPeriodMs
    seen: dict[int, list[int]] = {TELEMETRY: [], SENSORS: [], STATUS: []}

    def note(frames: list[tuple[int, bytes]]) -> None:
        for can_id, data in frames:
            if can_id == TELEMETRY:
                seen[can_id].append(_decode(can_id, data)["step"])
            elif can_id == SENSORS:
                seen[can_id].append(b.steps() - 1)  # taken at once: the step just run
            elif can_id == STATUS:
                seen[can_id].append(b.t)

    note(b.start())
    for _ in range(120):
        b.at(b.t + PERIOD)
        note(b.tx())
    t_every, s_every = defs.TELEMETRY_EVERY_STEPS, defs.SENSORS_EVERY_STEPS
    assert (t_every, s_every, defs.STATUS_PERIOD_MS) == (10, 20, 2000)
    assert seen[TELEMETRY] == list(range(0, b.steps(), t_every))  # from the first step
    # the first Sensors (step 0's) waited for the window; then every s_every steps
    assert seen[SENSORS][1:] == list(range(s_every, b.steps(), s_every))
    assert len(seen[STATUS]) >= 5
    assert {y - x for x, y in zip(seen[STATUS], seen[STATUS][1:], strict=False)} == {defs.STATUS_PERIOD_MS}


def test_the_unsolicited_air_budget_at_2400_baud() -> None:
    """protocol/README.md's numbers: a paired brick's LNP frames (data
    bytes and the 8-byte trailer, + 8, from the encoder), 11 bits a byte,
    10 control steps a second."""
    byte_ms = 11 / 2400 * 1000
    names = ("Telemetry", "Status", "Sensors")
    signed = {n: defs.db().get_message_by_name(n).length + TRAILER for n in names}
    length = {n: len(lnp_encode(0, bytes(signed[n]))) for n in names}
    per_s = {
        "Telemetry": length["Telemetry"] * 10 / defs.TELEMETRY_EVERY_STEPS,
        "Status": length["Status"] * 1000 / defs.STATUS_PERIOD_MS,
        "Sensors": length["Sensors"] * 10 / defs.SENSORS_EVERY_STEPS,
    }
    share = sum(per_s.values()) * byte_ms / 1000
    assert length == {"Telemetry": 24, "Status": 24, "Sensors": 24}
    assert round(share * 100, 1) == 22.0
    readme = (defs.DBC_PATH.parent / "README.md").read_text()
    assert "(22.0%)" in readme and "48 B" in readme


# ---- the emulator (build/host/brick_emu) on the wall clock ----


@contextlib.contextmanager
def _running(emu: Emulator, baud: int) -> Iterator[tuple[BrickClient, float]]:
    """A paired host that has started the brick; and when the brick started:
    the start's Ack (signed, with its trailer) was on the air since then."""
    ack_air = _signed_wire("Ack") * 11 / baud
    bus = can.Bus(interface="brickrl-stream", channel=emu.link)
    try:
        with BrickClient(bus, node=1, fd=True, timeout=2.0, key=emu.key) as c:
            c.control("start")
            yield c, time.monotonic() - ack_air
    finally:
        bus.shutdown()


def _signed_wire(name: str) -> int:
    """The bytes of a signed frame of this kind on the stream framing."""
    length = defs.db().get_message_by_name(name).length + TRAILER
    return len(stream_encode(defs.frame_id(name), bytes(length)))


def _rate(s: dict[str, int]) -> float:
    return (s["steps"] - 1) * 1000 / (s["last_ms"] - s["first_ms"])


def test_realtime_emulator_takes_10_steps_a_wall_second_within_its_air_budget() -> None:
    steps = 20
    with (
        Emulator(load_room("small"), steps, realtime=True, air_baud=2400) as emu,
        _running(emu, 2400) as (_, t0),
    ):
        assert emu.finished.wait(10)
        wall = time.monotonic() - t0
    s = emu.stats()
    assert s["steps"] == steps
    assert abs(wall - steps / 10) <= 0.05 * steps / 10, f"{steps} steps in {wall:.3f} s of wall time"
    assert abs(_rate(s) - 10) <= 0.5, s
    # the brick's own air share: the DBC's rates of signed frames on stream
    # framing, plus the Pong and the Ack the host waited for and the first
    # heartbeat of a short run
    byte_ms = 11 / 2400 * 1000
    wire = {n: _signed_wire(n) for n in ("Telemetry", "Status", "Sensors", "Ack", "Pong")}
    rates = (
        (
            wire["Telemetry"] * 10 / defs.TELEMETRY_EVERY_STEPS
            + wire["Status"] * 1000 / defs.STATUS_PERIOD_MS
            + wire["Sensors"] * 10 / defs.SENSORS_EVERY_STEPS
        )
        * byte_ms
        / 1000
    )
    extra = sum(wire[n] for n in ("Ack", "Pong", "Status", "Sensors")) * byte_ms / s["clock_ms"]
    assert 0.5 * rates < s["air_us"] / 1000 / s["clock_ms"] < rates + extra, (s, rates, extra)


def test_the_control_loop_keeps_its_period_when_the_link_cannot_keep_up() -> None:
    """Telemetry every step at 1200 baud (23 bytes signed, 211 ms of air
    each, a step every 100 ms): the transmitter is never free, the steps stay on
    time, the oldest telemetry is dropped."""
    steps = 20
    with (
        Emulator(load_room("small"), steps, realtime=True, air_baud=1200, telemetry_every=1) as emu,
        _running(emu, 1200) as (c, _),
    ):
        assert emu.finished.wait(10)
        time.sleep(0.3)
        tele = []
        while not c.telemetry.empty():
            m = c.telemetry.get()
            if m["kind"] == "Telemetry":
                tele.append(m["step"])
    s = emu.stats()
    assert s["steps"] == steps and abs(_rate(s) - 10) <= 0.5, s
    assert s["late_max_ms"] < PERIOD / 2, s
    assert s["air_us"] / 1000 >= 0.9 * (s["last_ms"] - s["first_ms"]), "the transmitter was not kept busy"
    assert tele == sorted(tele) and 5 < len(tele) < steps - 2, tele  # newest first wins, oldest dropped


def test_the_emulated_brick_listens_before_it_talks() -> None:
    with Emulator(load_room("small"), 10_000, realtime=True, air_baud=2400, telemetry_every=1) as emu:
        fd = os.open(emu.link, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        try:
            tty.setraw(fd)
            de = Deframer()

            def read() -> list[tuple[int, bytes]]:
                with contextlib.suppress(BlockingIOError):
                    return de.feed(os.read(fd, 4096))
                return []

            def run(seconds: float, babble: bool) -> list[tuple[int, bytes]]:
                got, end = [], time.monotonic() + seconds
                while time.monotonic() < end:
                    if babble:
                        os.write(fd, b"\x00")  # bytes that are no frame: only the line is busy
                    got += read()
                    time.sleep(0.004)
                return got

            start = defs.db().encode_message("Control", {"node": 1, "seq": 1, "op": defs.OPS["start"]})
            assert emu.key is not None  # a paired emulator: its host signs what it says
            os.write(fd, stream_encode(CONTROL, HostAuth(emu.key).sign(CONTROL, start)))
            assert TELEMETRY in _kinds(run(1.0, babble=False))
            run(0.15, babble=True)  # what had started before the babble
            quiet = run(0.8, babble=True)
            assert quiet == [], "the brick talked over the host"
            assert TELEMETRY in _kinds(run(0.5, babble=False))
        finally:
            os.close(fd)
    s = emu.stats()
    assert abs(_rate(s) - 10) <= 0.5 and s["late_max_ms"] < PERIOD / 2, s
