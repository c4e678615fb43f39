"""The fault channel (miura.sim.faults): its requests on a world, and `miura sim --faults`."""

from __future__ import annotations

import select
import signal
import subprocess
import sys

import pytest

from miura.client import Client
from miura.sim.faults import FaultClient, FaultError, LocalFaults, apply
from miura.sim.servo import Fault
from miura.sim.world import World, WorldConfig
from miura.transport import open_transport


def test_requests_change_the_world() -> None:
    w = World(WorldConfig(rig="continuum"))
    f = LocalFaults(w)
    st = f.inject(2, Fault.STALL)
    assert st["servos"] == {"1": "none", "2": "stall"} and w.bus.servos[2].fault is Fault.STALL
    assert f.link_loss(250)["cut_ms"] == 250
    assert w.bus.take(0.1) == b""  # nothing passes a cut wire ...
    w.bus.feed(b"#001PRAD!", 0.1)
    w.step(0.3)
    assert w.bus.take(0.3) == b""  # ... either way
    f.link_loss(0)
    data = w.bus.inject_junk(5, w.now)
    assert len(data) == 5 and w.bus.take(w.now + 0.01) == data
    assert f.heal()["servos"] == {"1": "none", "2": "none"}


@pytest.mark.parametrize("msg", [
    {"fault": "melt", "servo": 1},
    {"fault": "stall", "servo": 9},
    {"fault": "stall"},
    {"fault": "stall", "servo": True},
    {"fault": "junk", "bytes": 0},
    {"fault": "junk", "bytes": 5000},
    {"fault": "link_loss", "ms": -1},
    {"fault": "stall", "servo": 1, "ms": 3},
    [1, 2],
])
def test_a_refused_request_changes_nothing(msg: object) -> None:
    w = World(WorldConfig(rig="continuum"))
    with pytest.raises(FaultError):
        apply(w, msg)
    assert all(s.fault is Fault.NONE for s in w.bus.servos.values()) and w.bus.cut_until == 0.0


def test_miura_sim_faults_channel_reaches_the_controller() -> None:
    """`miura sim --time lockstep --faults`: a stall injected over the channel is a controller fault."""
    proc = subprocess.Popen([sys.executable, "-m", "miura", "sim", "--rig", "continuum", "--time", "lockstep",
                             "--faults"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        ready, _, _ = select.select([proc.stdout], [], [], 60)
        assert ready, "miura sim printed nothing"
        lines = [proc.stdout.readline().strip() for _ in range(2)]  # one flush: both are buffered
        assert lines[0].startswith("port: ") and lines[1].startswith("faults: socket://"), lines
        faults = FaultClient(lines[1][len("faults: "):])
        with pytest.raises(FaultError, match="no servo 7"):
            faults.inject(7, Fault.STALL)
        c = Client(open_transport("lockstep:" + lines[0][len("port: "):]))
        c.connect()
        c.enable()
        c.move(0, 0.0, 170.0, ms=300)
        c.wait_idle(timeout=3.0)
        assert faults.inject(1, Fault.STALL)["servos"]["1"] == "stall"
        c.move(0, 40.0, 140.0, ms=800)
        st = c.wait_state(lambda s: s["state"] == "fault", timeout=3.0)
        assert st["fault"] == "servo_stalled", st
        c.t.close()
        faults.close()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=10)
    assert proc.returncode == 0
