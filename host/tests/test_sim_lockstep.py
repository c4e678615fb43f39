"""Lockstep runs of the controller library: deterministic, and faster than real time."""

from __future__ import annotations

import time

from miura.client import Client
from miura.sim.lockstep import LockstepSim
from miura.sim.world import WorldConfig
from miura.transport.inproc import InprocTransport


def scripted_run() -> tuple[list[tuple[float, str, bytes]], list[str]]:
    sim = LockstepSim(WorldConfig(rig="gripper", obj="irregular"))
    sim.bus_log = []
    t = InprocTransport(sim)
    c = Client(t)
    replies: list[str] = []
    c.on_event("*", lambda e: replies.append(str(e)))
    c.connect()
    c.enable()
    c.grasp("close")
    replies.append(str(c.wait_idle(timeout=30.0)))
    t.close()
    return sim.bus_log, replies


def test_same_requests_same_bytes() -> None:
    a, b = scripted_run(), scripted_run()
    assert a[0] == b[0] and len(a[0]) > 100
    assert a[1] == b[1]


def test_faster_than_real_time() -> None:
    with InprocTransport(cfg=WorldConfig(rig="continuum")) as t:
        t0 = time.perf_counter()
        t.wait(5.0)
        wall = time.perf_counter() - t0
        simulated = t.now()
    assert simulated >= 5.0 and wall < 2.5


def test_servo_bus_timing_follows_the_wire() -> None:
    """A ZP query and its reply are separated by the servo's latency plus the bytes' wire time."""
    sim = LockstepSim(WorldConfig(rig="continuum"))
    sim.bus_log = []
    sim.advance(0.1)
    tx = next(e for e in sim.bus_log if e[1] == "tx" and e[2].endswith(b"PRAD!"))
    rx = next(e for e in sim.bus_log if e[1] == "rx" and e[0] > tx[0])
    assert 0.003 <= rx[0] - tx[0] <= 0.006  # 3 ms latency + 10 bytes at 115200 baud
    sim.close()


def test_a_reader_that_falls_behind_loses_events_not_its_reply() -> None:
    """Status events fill the controller's link while nobody reads it; a request sent then still
    gets its reply (events keep room for one), and the refused events are counted."""
    import json

    with LockstepSim(WorldConfig(rig="gripper")) as sim:
        sim.feed_link(b'{"id":1,"cmd":"telemetry","ms":20}\n')
        sim.advance(0.05)
        assert b'"id":1,"ok":true' in sim.read_link()
        pump = sim._pump_link
        sim._pump_link = lambda: None  # type: ignore[method-assign]  # the host stops reading
        try:
            sim.advance(1.0)  # about 50 status events of ~700 bytes: far more than the link holds
            sim.feed_link(b'{"id":2,"cmd":"status"}\n')
            sim.advance(0.05)
        finally:
            sim._pump_link = pump  # type: ignore[method-assign]
        sim._pump_link()
        lines = [json.loads(x) for x in sim.read_link().decode().splitlines() if x.strip()]
        replies = [m for m in lines if m.get("id") == 2]
        assert len(replies) == 1 and replies[0]["ok"] is True, [m.get("evt", m.get("id")) for m in lines]
        assert replies[0]["evt_dropped"] > 0, (len(lines), replies[0])
