"""Every injected servo fault is detected and reported; the watchdog catches a silent link."""

from __future__ import annotations

from typing import Any

import pytest

from miura.client import ControllerError
from miura.sim.servo import Fault

from rig import Session

# The fault each injection must produce (a reset is a silent spell, then a limp servo: any
# servo fault is a correct diagnosis of it).
EXPECTED = {
    Fault.NO_REPLY: {"servo_no_reply"},
    Fault.GARBLED: {"servo_garbled"},
    Fault.STALL: {"servo_stalled"},
    Fault.RESET: {"servo_no_reply", "servo_stalled", "servo_garbled", "servo_out_of_range"},
}


def wait_fault(s: Session, seconds: float) -> dict[str, Any]:
    return s.client.wait_state(lambda st: st["state"] == "fault", timeout=seconds, poll=0.05)


@pytest.mark.parametrize("servo", ["zp", "sts"])
@pytest.mark.parametrize("fault", list(EXPECTED), ids=lambda f: f.value)
def test_injected_fault_is_reported(open_rig: Any, fault: Fault, servo: str) -> None:
    s: Session = open_rig("continuum", servo=servo)
    s.world  # skips on hardware
    c = s.client
    events: list[dict[str, Any]] = []
    c.on_event("fault", events.append)
    c.enable()
    c.move(0, 0.0, 170.0, ms=300)
    c.wait_idle(timeout=3.0)
    sid = s.design.servo(0, 1).id
    s.world.inject(sid, fault)
    c.move(0, 40.0, 140.0, ms=800)  # the stalled servo must fail to follow
    st = wait_fault(s, 3.0)
    assert st["fault"] in EXPECTED[fault], st
    bad = [sv for sv in st["servos"] if sv["id"] == sid]
    assert bad and bad[0]["fault"] != "none", st["servos"]  # the culprit is named ...
    announced = [{k: ev.get(k) for k in ("evt", "reason", "servo")} for ev in events]
    assert {"evt": "fault", "reason": st["fault"], "servo": sid} in announced, events  # ... and announced
    with pytest.raises(ControllerError) as e:
        c.move(0, 0.0, 170.0)
    assert e.value.code == "fault"


def test_fault_clears_once_the_cause_is_gone(open_rig: Any) -> None:
    s: Session = open_rig("continuum")
    s.world
    c = s.client
    c.enable()
    sid = s.design.servo(0, 2).id
    s.world.inject(sid, Fault.NO_REPLY)
    wait_fault(s, 3.0)
    s.world.inject(sid, Fault.NONE)
    s.wait(0.3)
    c.clear()
    st = c.wait_state(lambda st: st["state"] != "fault", timeout=2.0)
    assert st["state"] in ("idle", "disabled")
    c.enable()
    c.move(0, 0.0, 170.0, ms=300)
    assert c.wait_idle(timeout=3.0)["state"] == "idle"


def test_watchdog_on_link_loss(continuum: Session) -> None:
    c = continuum.client
    events: list[dict[str, Any]] = []
    c.on_event("fault", events.append)
    c.enable()
    c.move(0, 0.0, 180.0, ms=300)
    c.wait_idle(timeout=3.0)
    c.move(0, 60.0, 110.0, ms=3000)
    # The host falls silent (cable pulled, host hung): no request for well over 1000 ms.
    continuum.wait(0.2)
    continuum.wait(1.6)
    st = c.status()
    assert st["state"] == "fault" and st["fault"] == "watchdog", st
    # The trip says how to avoid it: heartbeats, or a longer watchdog.
    trips = [ev for ev in events if ev.get("reason") == "watchdog"]
    assert trips and "heartbeat" in trips[0]["hint"] and "watchdog" in trips[0]["hint"], events
    if continuum.simulated:
        x_then = continuum.world.plant.tip(0)[0]
        continuum.wait(1.0)
        assert continuum.world.plant.tip(0)[0] == pytest.approx(x_then, abs=0.2), "motion stopped"
        assert x_then < 55.0
    with pytest.raises(ControllerError) as e:
        c.move(0, 0.0, 180.0)
    assert e.value.code == "fault"
    c.clear()
    st = c.status()
    assert st["state"] != "fault", st


def test_heartbeat_keeps_the_watchdog_quiet(continuum: Session) -> None:
    c = continuum.client
    c.enable()
    for _ in range(6):
        continuum.wait(0.5)
        c.heartbeat()
    assert c.status()["state"] != "fault"
