"""The MCAP writer behind ``--record``: one channel per kind of line.

| topic | what |
|---|---|
| /link/request | every line the host sent (a request: cmd, id, arguments) |
| /link/reply | every reply (it has an id) |
| /link/event | every event but status (evt) |
| /telemetry | the controller's status stream ({"evt": "status"}, `telemetry ms=N`) |
| /link/unparsed | a received line that is not a JSON object (kept as text) |

Messages are JSON (message encoding ``json``), schemas JSON Schema; log time is the host's receive
(or send) time in ns since the epoch. Each message is the line's own object, so Foxglove plots its
fields directly; ``/link/unparsed`` carries ``{"line": TEXT}``.
"""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import IO, Any

from mcap.writer import Writer

from miura import __version__
from miura.transport import Transport

OBJECT = {"type": "object", "additionalProperties": True}
CHANNELS: dict[str, dict[str, Any]] = {
    "/link/request": {"title": "miura request", **OBJECT, "required": ["cmd"]},
    "/link/reply": {"title": "miura reply", **OBJECT, "required": ["ok"]},
    "/link/event": {"title": "miura event", **OBJECT, "required": ["evt"]},
    "/telemetry": {"title": "miura status event", **OBJECT, "required": ["evt"]},
    "/link/unparsed": {"title": "a line that is not JSON", "type": "object",
                       "properties": {"line": {"type": "string"}, "direction": {"type": "string"}}},
}


def topic_of(direction: str, msg: dict[str, Any] | None) -> str:
    if msg is None:
        return "/link/unparsed"
    if direction == "tx":
        return "/link/request"
    if "evt" in msg:
        return "/telemetry" if msg.get("evt") == "status" else "/link/event"
    return "/link/reply"


class Recorder:
    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f: IO[bytes] = self.path.open("wb")
        self._w = Writer(self._f)
        self._w.start(profile="", library=f"miura {__version__}")
        self._ids: dict[str, int] = {}
        for topic, schema in CHANNELS.items():
            sid = self._w.register_schema(name=str(schema["title"]), encoding="jsonschema",
                                          data=json.dumps(schema).encode())
            self._ids[topic] = self._w.register_channel(topic=topic, message_encoding="json", schema_id=sid)
        self._lock = threading.Lock()  # a realtime link may deliver from another thread
        self._seq = 0
        self.closed = False

    def tap(self, direction: str, line: str) -> None:
        if direction == "close":
            self.close()
            return
        try:
            parsed = json.loads(line)
        except ValueError:
            parsed = None
        msg = parsed if isinstance(parsed, dict) else None
        topic = topic_of(direction, msg)
        body = msg if msg is not None else {"line": line, "direction": direction}
        self.write(topic, body)

    def write(self, topic: str, body: dict[str, Any], t_ns: int | None = None) -> None:
        t = time.time_ns() if t_ns is None else t_ns
        data = json.dumps(body, allow_nan=False, separators=(",", ":")).encode()
        with self._lock:
            if self.closed:
                return
            self._w.add_message(channel_id=self._ids[topic], log_time=t, publish_time=t, data=data, sequence=self._seq)
            self._seq += 1

    def close(self) -> None:
        with self._lock:
            if self.closed:
                return
            self.closed = True
            self._w.finish()  # type: ignore[no-untyped-call]
            self._f.close()


def attach(transport: Transport, path: str | Path) -> Recorder:
    """Record `transport`'s traffic to `path` until it closes."""
    rec = Recorder(path)
    transport.taps.append(rec.tap)
    return rec
