"""The CAN codec against the golden frames of protocol/vectors/can.json (which the firmware test
answers byte for byte) and against the layout rules of protocol/can.md."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from miura.protocol import generated as G
from miura.protocol.can_codec import (
    CanCodecError,
    ReplyAssembler,
    can_id,
    config_raw,
    config_value,
    encode_fields,
    encode_request,
    frames_of,
    reply_type,
    split_id,
)

ROOT = Path(__file__).resolve().parents[2]
VECTORS = json.loads((ROOT / "protocol" / "vectors" / "can.json").read_text())["vectors"]


def parse(text: str) -> tuple[int, bytes]:
    cid, data = text.split(":")
    return int(cid, 16), bytes.fromhex(data.replace(" ", ""))


def close(a: Any, b: Any, tol: float) -> bool:
    if isinstance(a, dict):
        return set(a) == set(b) and all(close(a[k], b[k], tol) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(close(x, y, tol) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        return abs(float(a) - float(b)) <= tol
    return bool(a == b)


@pytest.mark.parametrize("v", [v for v in VECTORS if v.get("cmd")], ids=lambda v: v["name"])
def test_requests_encode_to_the_golden_bytes(v: dict[str, Any]) -> None:
    assert encode_request(1, v["cmd"], v["args"]) == parse(v["request"])


@pytest.mark.parametrize("v", [v for v in VECTORS if "decoded" in v], ids=lambda v: v["name"])
def test_golden_replies_decode(v: dict[str, Any]) -> None:
    asm = ReplyAssembler()
    msgs = [m for m in (asm.feed(*parse(f)) for f in v["reply"]) if m is not None]
    assert len(msgs) == 1 and msgs[0].kind == "reply" and msgs[0].node == 1
    assert close(v["decoded"], msgs[0].body, 1e-3), msgs[0].body


def test_every_request_fits_one_frame_and_every_type_is_in_its_range() -> None:
    for name, c in G.COMMANDS.items():
        assert 0 < c["can"] < G.CAN_EVENT_BASE - G.CAN_REPLY_BASE, name
        if c["can_layout"] == "keyvalue":
            continue
        args = {}
        for a in c["args"]:
            if a.get("can") == "none":
                continue
            args[a["name"]] = {"int": a.get("min", 0), "mm": 1.0, "deg": 1.0, "deg2": [10.0, 20.0], "bool": True,
                               "enum": (a.get("values") or [""])[0]}[a["type"]]
        cid, data = encode_request(3, name, args)
        assert split_id(cid) == (c["can"], 3) and len(data) <= 8, name
    for e in G.EVENTS.values():
        assert G.CAN_EVENT_BASE <= e["can"] < 0x80


def test_absent_optionals_carry_the_sentinel_and_json_only_fields_are_refused() -> None:
    _, data = encode_request(1, "bend", {"seg": 1, "theta": 10.0})
    assert data[-3:] == b"\xff\xff\xff"
    _, data = encode_request(1, "move", {"seg": 0, "x": 0, "y": 120, "ms": 2500})
    assert data[-1] == 25  # units of 100 ms
    with pytest.raises(CanCodecError):
        encode_request(1, "grasp", {"action": "close", "open": 10.0})
    with pytest.raises(CanCodecError):
        encode_request(1, "ik", {"seg": 0, "x": 1})
    with pytest.raises(CanCodecError):
        encode_request(1, "ik", {"seg": 0, "x": 1, "y": 2, "z": 3})
    with pytest.raises(CanCodecError):
        encode_request(16, "hello")


def test_status_round_trips_through_frames() -> None:
    seg = {"beta": [60.0, 61.5], "target": [70.0, 80.0], "x": -12.5, "y": 150.25, "contact": True, "moving": False}
    srv = {"id": 7, "pos": -30.0, "load": -120, "fault": "stalled", "online": True, "err": 0x24}
    st = {"state": "grasping", "fault": "none", "phase": "secure", "enabled": True, "config_defaulted": False,
          "uptime_ms": 123456789, "overruns": 3, "bus_stale": 70000, "bus_junk": 5, "evt_dropped": 2,
          "segs": [seg, seg, seg], "servos": [srv, srv, srv]}
    body = b"\x00" + encode_fields(G.COMMANDS["status"]["reply"], st)
    frames = frames_of(reply_type("status"), 2, body)
    assert len(frames) == (len(body) + 6) // 7 > 1
    asm = ReplyAssembler()
    out = [m for m in (asm.feed(*f) for f in frames) if m is not None]
    assert len(out) == 1 and close({"ok": True, **st}, out[0].body, 1e-3)
    # A lost frame is detected, not glued over.
    asm = ReplyAssembler()
    asm.feed(*frames[0])
    with pytest.raises(CanCodecError):
        asm.feed(*frames[2])


def test_events_decode_and_config_values_keep_their_fixed_point() -> None:
    cid = can_id(G.EVENTS["grasp"]["can"], 1)
    m = ReplyAssembler().feed(cid, bytes([0x80, 2]))
    assert m is not None and m.kind == "event" and m.body == {"evt": "grasp", "phase": "acquire"}
    assert config_raw("pulley_r", 48.0) == 48 * 65536
    assert config_value("q0", config_raw("q0", -12.25)) == pytest.approx(-12.25, abs=1e-6)
    assert config_value("kind", config_raw("kind", "continuum")) == "continuum"
    _, data = encode_request(1, "config_set", {"servo": 2, "q0": 1.5})
    assert data[:2] == bytes([68, 2]) and len(data) == 6
