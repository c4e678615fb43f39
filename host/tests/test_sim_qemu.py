"""Processor in the loop: the firmware image on each emulated Cortex-M3 (qemu-system-arm: qemu_m3
on the mps2-an385, qemu_lm3s on the lm3s6965evb), the servos and plant simulated in real time
behind its UART1 (miura.sim.emulated). Builds the images through PlatformIO when they are stale."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from miura.client import Client
from miura.flash.artifact import read_build
from miura.sim.emulated import MACHINES, QemuSim, qemu_path, wait_online
from miura.sim.native import locate
from miura.sim.world import WorldConfig
from miura.transport import open_transport
from miura.transport.inproc import InprocTransport

pytestmark = pytest.mark.skipif(qemu_path() is None, reason="qemu-system-arm is not installed (apt: qemu-system-arm)")


@pytest.fixture(params=sorted(MACHINES))
def board(request: pytest.FixtureRequest) -> Iterator[tuple[QemuSim, Client]]:
    sim = QemuSim(WorldConfig(rig="continuum"), machine=request.param)
    client = Client(open_transport(sim.start_background()), timeout=1.0)
    try:
        yield sim, client
    finally:
        client.t.close()
        sim.stop()


@pytest.mark.timeout(60)
def test_emulated_board_boots_solves_and_moves(board: tuple[QemuSim, Client]) -> None:
    sim, c = board
    h = c.connect()
    assert h.segments == 1 and h.raw.get("kind") == "continuum"  # the boot block's rig, not the default
    # It runs the image just built: the build id of the build's artifact, and its version.
    built = read_build(locate(sim.machine.image))
    assert (h.build, h.fw) == (built.build, built.version)
    assert built.env == {"mps2-an385": "qemu_m3", "lm3s6965evb": "qemu_lm3s"}[sim.machine.name]

    # The Cortex-M3 build and the host build of the same fixed-point code agree to the digit.
    native = Client(InprocTransport(cfg=WorldConfig(rig="continuum")))
    try:
        native.connect()
        for x, y in ((0.0, 150.0), (20.0, 150.0), (-35.0, 140.0)):
            assert c.ik(0, x, y) == native.ik(0, x, y)
    finally:
        native.t.close()

    wait_online(c)
    c.enable()
    assert c.move(0, 25.0, 150.0, ms=400) > 0
    st = c.wait_idle(timeout=5.0, poll=0.05)
    assert st["state"] == "idle" and st["fault"] == "none" and st["overruns"] == 0
    # Idle is the setpoint at its target; the estimate is the servos' feedback, which follows
    # within their own settling and a read round (once 0.6 mm short when idle came, in CI).
    st = c.wait_state(lambda s: abs(s["segs"][0]["x"] - 25.0) <= 0.5 and abs(s["segs"][0]["y"] - 150.0) <= 0.5,
                      timeout=2.0, poll=0.05)
    assert st["state"] == "idle" and st["fault"] == "none"
    with sim.lock:  # the simulated tube itself got there, not only the controller's estimate
        px, py = sim.world.plant.tip(0)
    assert px == pytest.approx(25.0, abs=0.5) and py == pytest.approx(150.0, abs=0.5)
