"""Traffic logs in python-can's standard formats (candump .log, .asc, .blf,
.trc, .csv, chosen by the file's suffix), and their decoding with the
protocol's DBC."""

from __future__ import annotations

import copy
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import can

from . import defs


class TrcWriter(can.TRCWriter):
    """python-can's TRC writer (PEAK's format, version 2.1), which drops CAN
    FD frames ("not implemented"), with them: type FD and the DLC code, as
    python-can's TRCReader and PEAK's tools read them."""

    FORMAT_FD = "{msgnr:>7} {time:13.3f} FD {channel:>2} {id:>8} {dir:>2} -  {dlc:<4} {data}"

    def on_message_received(self, msg: can.Message) -> None:
        if not msg.is_fd:
            super().on_message_received(msg)
            return
        if self.first_timestamp is None:
            self.first_timestamp = msg.timestamp
        number = can.util.channel2int(msg.channel)
        line = self.FORMAT_FD.format(
            msgnr=self.msgnr,
            time=(msg.timestamp - self.first_timestamp) * 1000,
            channel=self.channel if number is None else number + 1,  # as the writer numbers them
            id=f"{msg.arbitration_id:07X}" if msg.is_extended_id else f"{msg.arbitration_id:04X}",
            dir="Rx" if msg.is_rx else "Tx",
            dlc=can.util.len2dlc(len(msg.data)),
            data=" ".join(f"{b:02X}" for b in msg.data),
        )
        self.msgnr += 1
        self.log_event(line, msg.timestamp)


def traffic_logger(path: Path | str) -> can.Listener:
    """python-can's logger for the suffix, with FD frames kept in .trc too."""
    if str(path).lower().endswith(".trc"):
        return TrcWriter(str(path))
    return can.Logger(str(path))


class Wrapper(can.BusABC):
    """A bus around another (`inner`): its state is the inner bus's."""

    inner: can.BusABC

    @property
    def state(self) -> can.BusState:
        return self.inner.state  # as python-can defines it

    @state.setter
    def state(self, new_state: can.BusState) -> None:
        self.inner.state = new_state


class TeeBus(Wrapper):
    """A bus that writes every frame it sends or receives to a log: each
    with its direction, the time it went or came, and the inner bus's
    channel."""

    def __init__(self, inner: can.BusABC, path: Path | str | can.Listener) -> None:
        self.inner = inner
        self.logger = path if isinstance(path, can.Listener) else traffic_logger(path)
        self.channel = str(getattr(inner, "channel", None) or "bus").replace(" ", "_")
        super().__init__(channel=self.channel)
        self.channel_info = getattr(inner, "channel_info", self.channel)
        self._can_protocol = getattr(inner, "_can_protocol", self._can_protocol)
        self.timing = getattr(inner, "timing", None)  # a byte link's, for the client
        self._order = threading.Lock()

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        # Stamped before it goes and logged before anything heard after it:
        # a reply can come back while send() is still returning, and on a
        # loaded machine the sender may be put aside in between.
        with self._order:
            stamp = time.time()
            self.inner.send(msg, timeout)
            sent = copy.copy(msg)
            sent.is_rx = False
            sent.timestamp = stamp
            sent.channel = self.channel
            self.logger.on_message_received(sent)

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        msg = self.inner.recv(timeout)
        if msg is not None:
            msg.is_rx = True
            if msg.channel is None:
                msg.channel = self.channel
            with self._order:
                self.logger.on_message_received(msg)
        return msg, False

    def shutdown(self) -> None:
        super().shutdown()
        self.logger.stop()
        self.inner.shutdown()


@dataclass(frozen=True)
class Decoded:
    timestamp: float
    can_id: int
    name: str
    signals: dict[str, Any]


def decode_log(path: Path | str) -> Iterator[Decoded]:
    """Each frame of a log, named and decoded; ISO-TP frames of table
    transfers are named by direction and node, their bytes kept raw."""
    names = {m.frame_id: m.name for m in defs.db().messages}
    for msg in can.LogReader(str(path)):
        cid, data = msg.arbitration_id, bytes(msg.data)
        if cid in names:
            try:
                sig = defs.db().decode_message(cid, data, decode_choices=True)
            except Exception as e:  # a damaged frame in a log is reported, not fatal
                yield Decoded(msg.timestamp, cid, names[cid], {"error": str(e), "data": data.hex()})
                continue
            yield Decoded(
                msg.timestamp,
                cid,
                names[cid],
                {k: str(v) if not isinstance(v, int | float) else v for k, v in sig.items()},
            )
        elif defs.TO_BRICK_BASE <= cid <= defs.TO_BRICK_BASE + defs.MAX_NODE:
            name = f"isotp-to-brick-{cid - defs.TO_BRICK_BASE}"
            yield Decoded(msg.timestamp, cid, name, {"data": data.hex()})
        elif defs.TO_HOST_BASE <= cid <= defs.TO_HOST_BASE + defs.MAX_NODE:
            name = f"isotp-to-host-{cid - defs.TO_HOST_BASE}"
            yield Decoded(msg.timestamp, cid, name, {"data": data.hex()})
        else:
            yield Decoded(msg.timestamp, cid, "unknown", {"data": data.hex()})
