"""protocol/vectors/servos.json against the simulated servos: set up as each vector's `servo`
says, the simulator answers the vector's request with exactly its reply (or with nothing).

The firmware drivers are held to the same file (firmware/test/test_servo/test_servo_vectors.cpp),
so simulator and driver both answer to the vendors' documents instead of only to each other.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from miura.sim import sts, zp
from miura.sim.servo import SimServo

ROOT = Path(__file__).resolve().parents[2]
VECTORS: dict[str, Any] = json.loads((ROOT / "protocol" / "vectors" / "servos.json").read_text())
IDS = (0, 1, 2, 3, 12)


def _zp_bus(v: dict[str, Any]) -> zp.ZpBus:
    bus = zp.ZpBus([SimServo(sid=i) for i in IDS])
    cfg = v["servo"]
    for i in IDS:
        q = bus.quirks[i]
        q.crlf = bool(v.get("crlf", False))
        q.ack = bool(cfg.get("ack", False))
        q.version = cfg.get("version", q.version)
        bus.mode[i] = int(cfg.get("mode", 1))
        bus.servos[i].angle = float(cfg.get("angle_deg", 0.0))
    return bus


def _sts_bus(v: dict[str, Any]) -> sts.StsBus:
    bus = sts.StsBus([SimServo(sid=i) for i in IDS])
    cfg = v["servo"]
    for i in IDS:
        bus.servos[i].angle = float(cfg.get("angle_deg", 0.0))
        if "status" in cfg:
            bus.status_bits[i] = int(cfg["status"])
    return bus


def _case_ids(family: str) -> list[str]:
    return [v["name"] for v in VECTORS[family]]


@pytest.mark.parametrize("v", VECTORS["zp"], ids=_case_ids("zp"))
def test_zp_simulator_answers_as_the_vectors_say(v: dict[str, Any]) -> None:
    if not v["request"]:
        pytest.skip("a reply without a request: what the driver makes of stray bytes")
    bus = _zp_bus(v)
    t = 0.0
    after = v["servo"].get("after_move_ms")
    if after is not None:
        pulse = zp.deg_to_pulse(bus.servos[v["id"]].angle)
        bus.feed(b"#%03dP%04dT0000!" % (v["id"], pulse), 0.0)
        t = after / 1000.0
    bus.feed(v["request"].encode(), t)
    want = v["reply"].encode() + (b"\r\n" if v.get("crlf") and v["reply"] else b"")
    assert bus.take(t + 1.0) == want
    assert bus.frames_bad == 0
    if "moves_to_deg" in v["expect"]:
        bus.step(t + 2.0)
        assert bus.servos[v["id"]].angle == pytest.approx(v["expect"]["moves_to_deg"], abs=0.14)


@pytest.mark.parametrize("v", VECTORS["sts"], ids=_case_ids("sts"))
def test_sts_simulator_answers_as_the_vectors_say(v: dict[str, Any]) -> None:
    bus = _sts_bus(v)
    bus.feed(bytes.fromhex(v["request"]), 0.0)
    assert bus.take(1.0) == bytes.fromhex(v["reply"])
    assert bus.frames_bad == 0
    if v["op"] == "move":
        bus.step(2.0)
        for sid, deg in v["targets"]:
            assert bus.servos[sid].angle == pytest.approx(deg, abs=0.1)


def test_zp_dead_window_default_and_the_gap_that_avoids_it() -> None:
    bus = zp.ZpBus([SimServo(sid=1)])
    assert bus.quirks[1] == zp.ZpQuirks()  # the logged firmware by default
    bus.feed(b"#001P1500T0000!#001PRAD!", 0.0)  # the old burst: move, then read at once
    assert bus.take(1.0) == b""
    assert bus.missed == 1
    bus.feed(b"#001P1500T0000!", 1.0)
    bus.feed(b"#001PRAD!", 1.020)  # 20 ms later
    assert bus.take(2.0) == b"#001P1500!\r\n"


def test_sts_goal_speed_zero_depends_on_the_phase_register() -> None:
    goal = sts.packet(1, sts.WRITE, bytes([sts.REG_GOAL_POS]) + (3072).to_bytes(2, "little"))
    for phase, moved in ((0, False), (sts.PHASE_SPEED0_MAX, True)):
        bus = sts.StsBus([SimServo(sid=1)], phase=phase)
        bus.feed(goal, 0.0)
        bus.step(2.0)
        assert (bus.servos[1].angle > 80) == moved


def test_sts_replies_after_the_factory_return_delay() -> None:
    bus = sts.StsBus([SimServo(sid=1)])
    bus.feed(bytes.fromhex("FF FF 01 02 01 FB"), 0.0)
    reply = bytes.fromhex("FF FF 01 02 00 FC")
    assert bus.take(0.000499) == b""
    assert bus.take(0.0005 + len(reply) * 10e-6 + 1e-9) == reply
