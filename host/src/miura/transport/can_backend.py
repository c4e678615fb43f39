"""CAN backend: any python-can interface (socketcan on Linux, slcan on a serial adapter, a pty
or socket:// in simulation, virtual inside one process).

The client speaks JSON lines to every transport; here each request line is turned into CAN
frames by the protocol's codec (miura.protocol.can_codec, the CAN mapping of protocol/) and
every reply or event that the codec reassembles from frames is handed back as a JSON line. CAN
frames carry no request id: replies come in order, so the ids of the requests in flight are
kept here and put back on their replies.
"""

from __future__ import annotations

import json
import time
from collections import deque
from typing import Any

import can

from miura.protocol.generated import CAN_NODE_BITS
from miura.transport.base import Transport, TransportError

DEFAULT_NODE = 1
DEFAULT_BITRATE = 500_000
NODE_MAX = (1 << CAN_NODE_BITS) - 1  # node 0 is the broadcast address, never a controller's


def _codec() -> Any:
    try:
        from miura.protocol import can_codec
    except ImportError as exc:
        raise TransportError(f"the CAN mapping (miura.protocol.can_codec) is not available: {exc}") from exc
    return can_codec


class CanTransport(Transport):
    def __init__(self, interface: str, channel: str, node: int = DEFAULT_NODE, bitrate: int = DEFAULT_BITRATE) -> None:
        super().__init__()
        if not 1 <= node <= NODE_MAX:
            raise TransportError(f"CAN node {node} is outside 1..{NODE_MAX}")
        if bitrate <= 0:
            raise TransportError(f"CAN bitrate must be positive, got {bitrate}")
        self.codec = _codec()
        self.node = node
        try:
            kwargs: dict[str, Any] = {"interface": interface, "channel": channel}
            if interface in ("slcan", "serial", "pcan", "kvaser", "ixxat", "vector"):
                kwargs["bitrate"] = bitrate
            if interface == "slcan" and (channel.startswith(("socket://", "/dev/pts/", "loop://"))):
                kwargs["sleep_after_open"] = 0  # no adapter to reset behind a pty or a socket
            self.bus = can.Bus(**kwargs)
        except (can.CanError, OSError, ValueError, ImportError) as exc:
            raise TransportError(f"cannot open CAN {interface}:{channel}: {exc}") from exc
        self.assembler = self.codec.ReplyAssembler()
        self._ids: deque[int | None] = deque()

    def _write(self, data: bytes) -> None:
        for raw in data.split(b"\n"):
            if not raw.strip():
                continue
            try:
                msg = json.loads(raw)
            except json.JSONDecodeError:
                self._local_error(None, "parse_error", "not one JSON object (nothing was sent on CAN)")
                continue
            if not isinstance(msg, dict):
                self._local_error(None, "parse_error", "not one JSON object (nothing was sent on CAN)")
                continue
            if not isinstance(msg.get("cmd"), str):
                self._local_error(msg.get("id"), "bad_arg", "a request needs a string cmd (nothing was sent on CAN)")
                continue
            rid = msg.get("id")
            args = {k: v for k, v in msg.items() if k not in ("id", "cmd")}
            try:
                arb_id, payload = self.codec.encode_request(self.node, msg["cmd"], args)
            except (ValueError, KeyError, TypeError) as exc:  # what has no CAN form is refused here
                self._local_error(rid, "bad_arg", f"not expressible on CAN: {exc}")
                continue
            self._ids.append(rid if isinstance(rid, int) else None)
            try:
                self.bus.send(can.Message(arbitration_id=arb_id, data=payload, is_extended_id=False))
            except can.CanError as exc:
                raise TransportError(f"CAN send failed: {exc}") from exc

    def _local_error(self, rid: object, code: str, text: str) -> None:
        reply: dict[str, Any] = {"ok": False, "error": code, "msg": text}
        if isinstance(rid, int):
            reply = {"id": rid, **reply}
        self._buf += json.dumps(reply).encode() + b"\n"

    def _read(self, timeout: float) -> bytes:
        deadline = time.monotonic() + max(0.0, timeout)
        out = bytearray()
        while True:
            frame = self.bus.recv(timeout=max(0.0, deadline - time.monotonic()))
            if frame is None:
                return bytes(out)
            try:
                got = self.assembler.feed(frame.arbitration_id, bytes(frame.data))
            except ValueError:
                continue  # a frame out of order: that message is lost, the next one starts clean
            if got is None or (got.node != self.node and self.node != 0):
                continue
            msg = dict(got.body)
            if got.kind == "reply":
                rid = self._ids.popleft() if self._ids else None
                if rid is not None:
                    msg = {"id": rid, **msg}
            out += json.dumps(msg).encode() + b"\n"
            return bytes(out)

    def _close(self) -> None:
        self.bus.shutdown()
