"""Bad input (malformed, oversized, out of range, ill-typed) is answered with an error, one reply a
line, and nothing moves."""

from __future__ import annotations

import json
from typing import Any

import pytest

from rig import Session

BAD = [
    (b"{not json}\n", "parse_error"),
    (b"[1, 2]\n", "parse_error"),
    (b'{"id": 5, "cmd": "move", "seg": 0, "x": 1, "y": 2\n', "parse_error"),
    (b'{"id": 6, "cmd": "teleport"}\n', "unknown_cmd"),
    (b'{"id": 7, "cmd": 42}\n', "bad_arg"),
    (b'{"id": 8, "cmd": "move", "seg": 0, "x": 1e9, "y": 100}\n', "bad_arg"),
    (b'{"id": 9, "cmd": "move", "seg": 0, "x": "ten", "y": 100}\n', "bad_arg"),
    (b'{"id": 10, "cmd": "move", "seg": 0, "x": 10, "y": 100, "ms": 1.5}\n', "bad_arg"),
    (b'{"id": 11, "cmd": "move", "seg": 0, "x": 10, "y": 100, "z": 3}\n', "bad_arg"),
    (b'{"id": 12, "cmd": "move", "seg": 0, "x": 10, "x": 11, "y": 100}\n', "bad_arg"),
    (b'{"id": 13, "cmd": "move", "seg": 5, "x": 10, "y": 100}\n', "bad_arg"),
    (b'{"id": 14, "cmd": "move", "seg": 0, "y": 100}\n', "bad_arg"),
    (b'{"id": 15, "cmd": "beta", "seg": 0, "beta": [200, 60]}\n', "bad_arg"),
    (b'{"id": 16, "cmd": "beta", "seg": 0, "beta": [60]}\n', "bad_arg"),
    (b'{"id": 17, "cmd": "move", "seg": 0, "x": 0, "y": 0}\n', "unreachable"),  # a gripper: bad_arg
    (b'{"id": 18, "cmd": "move", "seg": 0, "x": 500, "y": 10}\n', "unreachable"),
    (b'{"id": -1, "cmd": "hello"}\n', "bad_arg"),
]


def snapshot(s: Session) -> list[float]:
    """Target, estimated tip and (simulated) true tip: what must not change."""
    st = s.client.status()
    seg = st["segs"][0]
    plant = list(s.world.plant.tip(0)) if s.simulated else []
    return [*seg["target"], seg["x"], seg["y"], *plant]


def unchanged(a: list[float], b: list[float]) -> bool:
    return len(a) == len(b) and all(abs(u - v) < 0.05 for u, v in zip(a, b))


def next_reply(s: Session) -> dict[str, Any]:
    while True:
        line = s.client.t.recv_line(1.0)
        assert line is not None, "no reply"
        msg = json.loads(line)
        if "evt" not in msg:
            return dict(msg)


@pytest.fixture
def ready(any_rig: Session) -> Session:
    any_rig.needs_json("JSON line framing (CAN frames are checked by the firmware's CAN tests)")
    any_rig.client.enable()
    any_rig.go(far=False, ms=300)
    any_rig.client.wait_idle(timeout=3.0)
    any_rig.wait(0.5)  # the servos settle after the setpoint arrives
    return any_rig


@pytest.mark.parametrize("line,code", BAD, ids=[c + ":" + l[:28].decode(errors="replace") for l, c in BAD])
def test_bad_request_is_refused_without_motion(ready: Session, line: bytes, code: str) -> None:
    if ready.rig.kind == "gripper" and code == "unreachable":
        code = "bad_arg"  # a finger has no (x, y) target: move itself is refused
    before = snapshot(ready)
    ready.client.t.send_raw(line)
    r = next_reply(ready)
    assert r["ok"] is False and r["error"] == code, r
    assert isinstance(r.get("msg"), str)
    req_id = json.loads(line).get("id") if code != "parse_error" and b'"id": -1' not in line else None
    if isinstance(req_id, int):
        assert r.get("id") == req_id
    ready.wait(0.3)
    assert unchanged(snapshot(ready), before), (snapshot(ready), before)


def test_oversized_line_is_discarded_and_the_link_goes_on(ready: Session) -> None:
    limit = ready.client.hello_info.max_line if ready.client.hello_info else 256
    before = snapshot(ready)
    pad = "x" * (limit + 100)
    ready.client.t.send_raw(b'{"id": 20, "cmd": "move", "seg": 0, "x": 50, "y": 120, "pad": "' + pad.encode() + b'"}\n')
    r = next_reply(ready)
    assert r["ok"] is False and r["error"] == "line_too_long"
    assert ready.client.request("hello")["ok"] is True
    assert unchanged(snapshot(ready), before), (snapshot(ready), before)


def test_empty_lines_get_no_reply(ready: Session) -> None:
    ready.client.t.send_raw(b"\n   \r\n\n")
    assert ready.client.request("hello")["ok"] is True
    assert ready.client.stale_replies == 0
