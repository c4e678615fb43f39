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
