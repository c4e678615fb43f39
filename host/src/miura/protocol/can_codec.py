"""CAN 2.0 mapping of the command protocol (protocol/can.md), driven by the generated tables.

Frames are (can_id, data) pairs of 11-bit ids and up to 8 data bytes, so that the python-can
transport only wraps them in can.Message. Nothing here is typed twice: layouts, widths and
codes come from miura.protocol.generated (itself generated from protocol/commands.toml).

    frame = encode_request(node, "ik", {"seg": 0, "x": 10.0, "y": 120.0})
    asm = ReplyAssembler()
    for can_id, data in frames_received:
        msg = asm.feed(can_id, data)   # None until the last frame of a message
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from miura.protocol import generated as G

WIDTHS: dict[str, int] = {"none": 0, "u8": 1, "i8": 1, "u16": 2, "i16": 2, "u24": 3, "i24": 3, "u32": 4, "i32": 4}
DEFAULT_CAN = {"int": "u16", "mm": "i24", "deg": "i24", "deg2": "i24", "bool": "u8", "enum": "u8"}
MM_SCALE = 256.0                # i24 wire units per mm (Q15.8)
RAD_SCALE = float(1 << 20)      # i24 wire units per radian (Q3.20)
LAST = 0x80                     # reply/event frame header: last frame of the message
KEY_SERVO = "servo"
ERR_BY_CODE = {v: k for k, v in G.ERRORS.items()}
CMD_BY_TYPE = {c["can"]: name for name, c in G.COMMANDS.items()}
EVT_BY_TYPE = {e["can"]: name for name, e in G.EVENTS.items()}
CONFIG_BY_KEY = {f["key"]: f for f in G.CONFIG_FIELDS}
CONFIG_BY_NAME = {f["name"]: f for f in G.CONFIG_FIELDS}


class CanCodecError(ValueError):
    """A frame or a value that the mapping cannot carry."""


def can_id(msg_type: int, node: int) -> int:
    if not 0 <= node < (1 << G.CAN_NODE_BITS):
        raise CanCodecError(f"node {node} outside 0..{(1 << G.CAN_NODE_BITS) - 1}")
    return (msg_type << G.CAN_NODE_BITS) | node


def split_id(cid: int) -> tuple[int, int]:
    """(message type, node) of an 11-bit id."""
    return cid >> G.CAN_NODE_BITS, cid & ((1 << G.CAN_NODE_BITS) - 1)


def _width(f: dict[str, Any]) -> str:
    return str(f.get("can", DEFAULT_CAN.get(f["type"], "u8")))


def _pack_int(v: int, w: str) -> bytes:
    n = WIDTHS[w]
    lo, hi = (-(1 << (8 * n - 1)), (1 << (8 * n - 1)) - 1) if w[0] == "i" else (0, (1 << (8 * n)) - 1)
    if not lo <= v <= hi:
        raise CanCodecError(f"{v} does not fit {w}")
    return (v & ((1 << (8 * n)) - 1)).to_bytes(n, "little")


def _unpack_int(b: bytes, w: str) -> int:
    v = int.from_bytes(b, "little")
    n = WIDTHS[w]
    if w[0] == "i" and v >= 1 << (8 * n - 1):
        v -= 1 << (8 * n)
    return v


def _sentinel(w: str) -> int:
    n = WIDTHS[w]
    return -(1 << (8 * n - 1)) if w[0] == "i" else (1 << (8 * n)) - 1


def _to_wire(f: dict[str, Any], v: Any) -> list[int]:
    t = f["type"]
    if t == "int":
        return [int(round(int(v) / f.get("can_scale", 1)))]
    if t == "mm":
        return [int(round(float(v) * MM_SCALE))]
    if t == "deg":
        return [int(round(math.radians(float(v)) * RAD_SCALE))]
    if t == "deg2":
        a, b = v
        return [int(round(math.radians(float(a)) * RAD_SCALE)), int(round(math.radians(float(b)) * RAD_SCALE))]
    if t == "bool":
        return [1 if v else 0]
    if t == "enum":
        return [f["values"].index(v)]
    raise CanCodecError(f"type {t} has no CAN form")


def _from_wire(f: dict[str, Any], ws: list[int]) -> Any:
    t = f["type"]
    if t == "int":
        return ws[0] * f.get("can_scale", 1)
    if t == "mm":
        return ws[0] / MM_SCALE
    if t == "deg":
        return math.degrees(ws[0] / RAD_SCALE)
    if t == "deg2":
        return [math.degrees(ws[0] / RAD_SCALE), math.degrees(ws[1] / RAD_SCALE)]
    if t == "bool":
        return ws[0] != 0
    if t == "enum":
        vals = f["values"]
        return vals[ws[0]] if ws[0] < len(vals) else ws[0]
    raise CanCodecError(f"type {t} has no CAN form")


def _count(f: dict[str, Any]) -> int:
    return 2 if f["type"] == "deg2" else 1


# ------------------------------------------------------------------ config key/value
def config_raw(name: str, value: Any) -> int:
    """The raw fixed-point int32 of a config value (mm Q16.16, deg Q3.28 rad, enum index)."""
    f = CONFIG_BY_NAME[name]
    t = f["type"]
    if t == "int":
        return int(value)
    if t == "mm":
        return int(round(float(value) * 65536.0))
    if t == "deg":
        return int(round(math.radians(float(value)) * (1 << 28)))
    if t == "bool":
        return 1 if value else 0
    return int(f["values"].index(value))


def config_value(name: str, raw: int) -> Any:
    f = CONFIG_BY_NAME[name]
    t = f["type"]
    if t == "int":
        return raw
    if t == "mm":
        return raw / 65536.0
    if t == "deg":
        return math.degrees(raw / float(1 << 28))
    if t == "bool":
        return raw != 0
    return f["values"][raw]


# ------------------------------------------------------------------ requests
def encode_request(node: int, cmd: str, args: dict[str, Any] | None = None) -> tuple[int, bytes]:
    """One request frame. Arguments not carried on CAN (can = none) are refused, not dropped."""
    args = dict(args or {})
    spec = G.COMMANDS.get(cmd)
    if spec is None:
        raise CanCodecError(f"unknown command {cmd}")
    cid = can_id(spec["can"], node)
    if spec["can_layout"] == "keyvalue":
        return cid, _encode_keyvalue(cmd, args)
    out = b""
    for f in spec["args"]:
        w = _width(f)
        if w == "none":
            if f["name"] in args:
                raise CanCodecError(f"{cmd}.{f['name']} is not carried on CAN")
            continue
        if f["name"] in args:
            vals = _to_wire(f, args.pop(f["name"]))
        elif f.get("optional"):
            vals = [_sentinel(w)] * _count(f)
        else:
            raise CanCodecError(f"{cmd}: missing {f['name']}")
        out += b"".join(_pack_int(v, w) for v in vals)
    if args:
        raise CanCodecError(f"{cmd}: unknown arguments {sorted(args)}")
    if len(out) > 8:
        raise CanCodecError(f"{cmd}: {len(out)} bytes do not fit one frame")
    return cid, out


def _encode_keyvalue(cmd: str, args: dict[str, Any]) -> bytes:
    servo = int(args.pop(KEY_SERVO, 0))
    if cmd == "config_get":
        name = args.pop("field")
        if args:
            raise CanCodecError(f"config_get: unknown arguments {sorted(args)}")
        return bytes([CONFIG_BY_NAME[name]["key"], servo])
    if len(args) != 1:
        raise CanCodecError("config_set on CAN carries exactly one field per frame")
    (name, value), = args.items()
    return bytes([CONFIG_BY_NAME[name]["key"], servo]) + _pack_int(config_raw(name, value), "i32")


# ------------------------------------------------------------------ replies and events
def reply_type(cmd: str) -> int:
    return int(G.COMMANDS[cmd]["can"]) + G.CAN_REPLY_BASE


def frames_of(msg_type: int, node: int, data: bytes) -> list[tuple[int, bytes]]:
    """Splits a reply or event body into frames: header byte (index | LAST) + up to 7 bytes."""
    chunks = [data[i:i + 7] for i in range(0, len(data), 7)] or [b""]
    if len(chunks) > 0x7F:
        raise CanCodecError("message too long for 127 frames")
    cid = can_id(msg_type, node)
    return [(cid, bytes([i | (LAST if i == len(chunks) - 1 else 0)]) + c) for i, c in enumerate(chunks)]


class _Reader:
    def __init__(self, data: bytes) -> None:
        self.data = data
        self.pos = 0

    def take(self, w: str) -> int:
        n = WIDTHS[w]
        if self.pos + n > len(self.data):
            raise CanCodecError("message shorter than its layout")
        v = _unpack_int(self.data[self.pos:self.pos + n], w)
        self.pos += n
        return v


def _decode_fields(fields: list[dict[str, Any]], r: _Reader) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in fields:
        if f["type"] == "str":
            continue  # not carried on CAN
        if f["type"] == "list":
            n = r.take("u8")
            out[f["name"]] = [_decode_fields(f["item"], r) for _ in range(n)]
            continue
        w = _width(f)
        if w == "none":
            continue
        out[f["name"]] = _from_wire(f, [r.take(w) for _ in range(_count(f))])
    return out


def encode_fields(fields: list[dict[str, Any]], values: dict[str, Any]) -> bytes:
    """The body of a reply (after its status byte) or an event: the inverse of decoding."""
    out = b""
    for f in fields:
        if f["type"] == "str":
            continue
        if f["type"] == "list":
            items = values[f["name"]]
            out += bytes([len(items)]) + b"".join(encode_fields(f["item"], it) for it in items)
            continue
        w = _width(f)
        if w == "none":
            continue
        out += b"".join(_pack_int(v, w) for v in _to_wire(f, values[f["name"]]))
    return out


def decode_reply(cmd: str, data: bytes) -> dict[str, Any]:
    """A whole reply body -> the JSON-shaped reply: {"ok": True, ...} or {"ok": False, "error": ...}."""
    if not data:
        raise CanCodecError("empty reply")
    status = data[0]
    if status != 0:
        rep: dict[str, Any] = {"ok": False, "error": ERR_BY_CODE.get(status, f"code {status}")}
        if len(data) > 1 and data[1] != 0xFF:
            if rep["error"] == "unreachable" and data[1] < len(G.LIMITS):
                rep["limit"] = G.LIMITS[data[1]]
            elif rep["error"] == "bad_arg":
                args = G.COMMANDS[cmd]["args"]
                rep["arg"] = args[data[1]]["name"] if data[1] < len(args) else data[1]
        return rep
    spec = G.COMMANDS[cmd]
    if spec["can_layout"] == "keyvalue":
        if cmd == "config_get":
            key, servo = data[1], data[2]
            f = CONFIG_BY_KEY[key]
            raw = _unpack_int(data[3:7], "i32")
            return {"ok": True, "field": f["name"], "servo": servo, "value": config_value(f["name"], raw)}
        return {"ok": True}
    r = _Reader(data[1:])
    out = {"ok": True, **_decode_fields(spec["reply"], r)}
    return out


def decode_event(name: str, data: bytes) -> dict[str, Any]:
    return {"evt": name, **_decode_fields(G.EVENTS[name]["fields"], _Reader(data))}


@dataclass
class Message:
    """A reassembled reply or event."""

    node: int
    kind: str          # "reply" or "event"
    name: str          # command or event name
    body: dict[str, Any]


@dataclass
class ReplyAssembler:
    """Collects multi-frame replies and events per (node, type); frames must come in order."""

    parts: dict[tuple[int, int], bytearray] = field(default_factory=dict)
    expect: dict[tuple[int, int], int] = field(default_factory=dict)

    def feed(self, cid: int, data: bytes) -> Message | None:
        t, node = split_id(cid)
        if not data:
            raise CanCodecError("reply frame without header")
        if t in EVT_BY_TYPE:
            kind, name = "event", EVT_BY_TYPE[t]
        elif t - G.CAN_REPLY_BASE in CMD_BY_TYPE and t >= G.CAN_REPLY_BASE:
            kind, name = "reply", CMD_BY_TYPE[t - G.CAN_REPLY_BASE]
        else:
            return None  # a request (another master's) or an unknown type
        key = (node, t)
        idx, last = data[0] & 0x7F, bool(data[0] & LAST)
        if idx == 0:
            self.parts[key] = bytearray()
            self.expect[key] = 0
        if key not in self.parts or self.expect[key] != idx:
            self.parts.pop(key, None)
            raise CanCodecError(f"frame {idx} of {name} out of order")
        self.parts[key] += data[1:]
        self.expect[key] = idx + 1
        if not last:
            return None
        body = bytes(self.parts.pop(key))
        self.expect.pop(key, None)
        if kind == "event":
            return Message(node, kind, name, decode_event(name, body))
        return Message(node, kind, name, decode_reply(name, body))
