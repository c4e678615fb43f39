"""The simulated controller behind real links: lockstep on a pty, and the native program in real
time (both need the firmware built for the host; they build it through PlatformIO if needed)."""

from __future__ import annotations

import threading
from pathlib import Path
from collections.abc import Iterator

import pytest

from miura.client import Client, ControllerError
from miura.sim.link_server import LinkServer
from miura.sim.realtime import RealtimeSim
from miura.sim.world import WorldConfig
from miura.transport import open_transport


@pytest.fixture
def lockstep_server() -> Iterator[LinkServer]:
    server = LinkServer(WorldConfig(rig="continuum"), link="pty")
    worker = threading.Thread(target=server.serve, daemon=True)
    worker.start()
    yield server
    server.stop()
    worker.join(timeout=2)
    server.close()


def test_lockstep_link_time_passes_only_for_the_client(lockstep_server: LinkServer) -> None:
    t = open_transport("lockstep:" + lockstep_server.url)
    c = Client(t)
    try:
        assert c.connect().segments == 1
        c.enable()
        t0 = lockstep_server.sim.now
        c.move(0, 30.0, 150.0, ms=800)
        assert lockstep_server.sim.now - t0 < 0.1  # a request costs a step or two, not the motion
        st = c.wait_idle(timeout=5.0, poll=0.05)
        assert st["state"] == "idle"
        assert 0.8 <= t.now() - t0 < 2.0
        x, y = lockstep_server.sim.world.plant.tip(0)
        assert abs(x - 30.0) < 0.5 and abs(y - 150.0) < 0.5
    finally:
        t.close()


def test_lockstep_link_refuses_a_bad_advance(lockstep_server: LinkServer) -> None:
    t = open_transport(lockstep_server.url)
    try:
        t.send_line('{"sim":"advance","ms":-5}')
        line = t.recv_line(2.0)
        assert line is not None and '"error"' in line
    finally:
        t.close()


@pytest.mark.parametrize("link", ["pty", "tcp"])
def test_realtime_program_moves_the_plant(link: str) -> None:
    with RealtimeSim(WorldConfig(rig="continuum", servo="sts"), link=link) as rt:
        url = rt.start_background()
        assert url.startswith("/dev/") if link == "pty" else url.startswith("socket://127.0.0.1:")
        c = Client(open_transport(url))
        try:
            c.connect()
            c.wait_state(lambda s: all(sv["online"] for sv in s["servos"]), timeout=2.0)
            c.enable()
            c.move(0, -20.0, 160.0, ms=300)
            c.wait_idle(timeout=3.0)
            c.t.wait(0.2)
            with rt.lock:
                x, y = rt.world.plant.tip(0)
            assert abs(x + 20.0) < 0.5 and abs(y - 160.0) < 0.5
        finally:
            c.t.close()


def test_realtime_can_port_over_slcan() -> None:
    """The controller's CAN port through the program's slcan adapter, with python-can's slcan."""
    with RealtimeSim(WorldConfig(rig="continuum"), can="pty") as rt:
        rt.start_background()
        assert rt.can_url.startswith("/dev/")
        c = Client(open_transport("can:slcan:" + rt.can_url), timeout=1.0)
        try:
            h = c.connect()
            assert h.segments == 1 and h.raw["kind"] == "continuum"
            b1, b2 = c.ik(0, 30.0, 150.0)
            assert 60.0 < b1 < 80.0 and 80.0 < b2 < 100.0
            with pytest.raises(ControllerError) as e:
                c.ik(0, 500.0, 10.0)
            assert e.value.code == "unreachable"
            # The servos answer from this process on the wall clock; wait until they all have.
            c.wait_state(lambda s: all(sv["online"] for sv in s["servos"]), timeout=3.0)
            c.enable()
            c.move(0, 30.0, 150.0, ms=300)
            st = c.wait_settled(timeout=3.0)  # ZP feedback lags the trajectory by a bus round
            assert abs(st["segs"][0]["x"] - 30.0) < 0.5, st  # status: a multi-frame reply
        finally:
            c.t.close()


def test_program_keeps_saved_settings_in_its_storage_file(tmp_path: Path) -> None:
    image = tmp_path / "eeprom.bin"
    for run in range(2):
        with RealtimeSim(WorldConfig(rig="continuum"), storage=image) as rt:
            c = Client(open_transport(rt.start_background()))
            try:
                c.connect()
                if run == 0:
                    c.request("config_set", watchdog_ms=2500)
                    c.request("config_save")
                else:
                    st = c.status()
                    assert st["config_defaulted"] is False
                    assert c.request("watchdog")["ms"] == 2500
            finally:
                c.t.close()
        assert image.stat().st_size > 0
