"""The ZP bus gap against the simulated servos' dead window (a query right after a move is not
answered): with the default gap the controller follows a move; without it, it latches
servo_no_reply within a fraction of a second. And a servo in the wrong mode is refused."""

from __future__ import annotations

import pytest

from miura.client import Client, ControllerError
from miura.sim.world import WorldConfig
from miura.transport.inproc import InprocTransport


def _bend(gap_us: int | None) -> dict[str, object]:
    with InprocTransport(cfg=WorldConfig(rig="gripper", servo="zp")) as t:
        c = Client(t)
        c.connect()
        if gap_us is not None:
            c.request("config_set", bus_gap_us=gap_us)
        c.enable()
        c.bend(0, 60.0, ms=1000)
        t.wait(0.4)
        return c.status()


def test_zp_moves_run_through_with_the_default_gap() -> None:
    st = _bend(None)
    assert st["fault"] == "none", st


def test_zp_without_the_gap_the_reads_after_moves_go_unanswered() -> None:
    st = _bend(0)
    assert st["fault"] == "servo_no_reply", st


def test_enable_refuses_a_zp_servo_in_another_mode() -> None:
    with InprocTransport(cfg=WorldConfig(rig="gripper", servo="zp")) as t:
        c = Client(t)
        c.connect()
        t.sim.world.bus.mode[2] = 3  # 180 degrees
        t.wait(3.5)  # while disabled, one servo's mode is asked again every second
        with pytest.raises(ControllerError) as e:
            c.enable()
        assert e.value.code == "fault" and "mode" in e.value.msg
        assert [s["fault"] for s in c.status()["servos"]] == ["none", "mode", "none"]
        t.sim.world.bus.mode[2] = 1
        t.wait(3.5)
        c.enable()
