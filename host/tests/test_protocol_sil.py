"""The firmware's own replies, through the simulated controller (libmiura_sil.so in lockstep):
every stateless golden vector answered as stated, and every reply and event the controller
writes valid against its JSON Schema - the schemas describe what the firmware really sends."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Iterator

import pytest

from miura.protocol.schema import validate, validate_event, validate_reply
from miura.sim.lockstep import LockstepSim

ROOT = Path(__file__).resolve().parents[2]
DOC = json.loads((ROOT / "protocol" / "vectors" / "stateless.json").read_text())
TOL = min(DOC["tolerance"]["mm"], DOC["tolerance"]["deg"])


@pytest.fixture(scope="module")
def sim() -> Iterator[LockstepSim]:
    with LockstepSim() as s:
        yield s


def exchange(sim: LockstepSim, line: str, events: list[dict[str, Any]]) -> dict[str, Any]:
    """Sends one line; returns its reply, collecting any events that come before it."""
    sim.feed_link(line.encode() + b"\n")
    buf = b""
    for _ in range(200):
        buf += sim.advance_until_output(0.05)
        while b"\n" in buf:
            raw, buf = buf.split(b"\n", 1)
            msg = json.loads(raw)
            if "evt" in msg:
                events.append(msg)
                continue
            complete = buf[: buf.rfind(b"\n") + 1]  # a partial line after the reply can only be an event
            for rest in complete.splitlines():  # anything after the reply may only be events
                later = json.loads(rest)
                assert "evt" in later, f"a second reply to {line}: {later}"
                events.append(later)
            return msg  # type: ignore[no-any-return]
    raise AssertionError(f"no reply to {line}")


def same(want: Any, got: Any, ignore: set[str]) -> bool:
    if isinstance(want, dict):
        keys = set(want) - ignore - {"msg"}
        return isinstance(got, dict) and keys == set(got) - ignore - {"msg"} and all(
            same(want[k], got[k], set()) for k in keys)
    if isinstance(want, list):
        return isinstance(got, list) and len(want) == len(got) and all(same(a, b, set()) for a, b in zip(want, got))
    if isinstance(want, (int, float)) and not isinstance(want, bool):
        return isinstance(got, (int, float)) and not isinstance(got, bool) and abs(want - got) <= TOL
    return bool(want == got)


def test_stateless_vectors_through_the_simulated_controller(sim: LockstepSim) -> None:
    events: list[dict[str, Any]] = []
    for v in DOC["vectors"]:
        got = exchange(sim, v["request"], events)
        want = json.loads(v["reply"])
        assert same(want, got, set(v.get("ignore", []))), (v["name"], got)
        for s in v.get("msg_has", []):
            assert s in got["msg"], (v["name"], got)
        for k in v.get("absent", []):
            assert k not in got, (v["name"], got)
        try:
            cmd = json.loads(v["request"]).get("cmd")
        except (json.JSONDecodeError, AttributeError):
            cmd = None
        if got["ok"]:
            validate_reply(cmd, got)
        else:
            validate("error.reply", got)


def test_replies_and_events_of_a_session_fit_their_schemas(sim: LockstepSim) -> None:
    events: list[dict[str, Any]] = []
    session: list[dict[str, Any]] = [
        {"cmd": "hello"}, {"cmd": "status"}, {"cmd": "config_get"}, {"cmd": "watchdog"},
        {"cmd": "telemetry", "ms": 50}, {"cmd": "enable"}, {"cmd": "heartbeat"},
        {"cmd": "bend", "seg": 0, "theta": 10, "ms": 300}, {"cmd": "status"},
        {"cmd": "grasp", "action": "open"}, {"cmd": "scan"}, {"cmd": "stop"}, {"cmd": "disable"},
        {"cmd": "telemetry", "ms": 0}, {"cmd": "calibrate", "seg": 1},
    ]
    for i, req in enumerate(session):
        req = {"id": i, **req}
        got = exchange(sim, json.dumps(req), events)
        assert got.get("id") == i
        validate_reply(str(req["cmd"]), got)
        sim.advance(0.2)
    sim.advance(3.0)
    events.extend(json.loads(line) for line in sim.read_link().splitlines() if line.strip())
    kinds = {e["evt"] for e in events}
    assert "status" in kinds, kinds
    for e in events:
        validate_event(e)
