"""Every injected servo fault is detected and reported; the watchdog catches a silent link.

Faults go in through the simulator's fault channel (Session.faults, miura.sim.faults), so every
case runs on every simulated target (sil, native, qemu) and against `miura sim --faults`."""

from __future__ import annotations

from typing import Any

import pytest

from miura.client import ControllerError
from miura.sim.servo import Fault

from rig import Session

# The fault each injection must produce (a reset is a silent spell, then a limp servo: any
# servo fault is a correct diagnosis of it; a garbled reply that lost its last bytes cannot be
# told from a missing one).
EXPECTED = {
    Fault.NO_REPLY: {"servo_no_reply"},
    Fault.GARBLED: {"servo_garbled", "servo_no_reply"},
    # A jammed STS servo's own overload protection trips first (status bit 5): servo_status.
    Fault.STALL: {"servo_stalled", "servo_status"},
    Fault.RESET: {"servo_no_reply", "servo_stalled", "servo_garbled", "servo_out_of_range"},
}


def wait_fault(s: Session, seconds: float) -> dict[str, Any]:
    return s.client.wait_state(lambda st: st["state"] == "fault", timeout=seconds, poll=0.05)


@pytest.mark.parametrize("servo", ["zp", "sts"])
@pytest.mark.parametrize("fault", list(EXPECTED), ids=lambda f: f.value)
def test_injected_fault_is_reported(open_rig: Any, rig_kind: str, fault: Fault, servo: str) -> None:
    s: Session = open_rig(rig_kind, servo=servo)
    faults = s.faults  # skips without a fault channel
    c = s.client
    events: list[dict[str, Any]] = []
    c.on_event("fault", events.append)
    c.enable()
    s.go(far=False, ms=300)
    c.wait_idle(timeout=3.0)
    sid = s.first_servo()
    faults.inject(sid, fault)
    s.go(far=True, ms=800)  # a jammed shaft stays behind the setpoint past stall_ms
    st = wait_fault(s, 3.0)
    assert st["fault"] in EXPECTED[fault], st
    if fault is Fault.STALL:
        assert st["fault"] == ("servo_stalled" if servo == "zp" else "servo_status"), st
    bad = [sv for sv in st["servos"] if sv["id"] == sid]
    assert bad and bad[0]["fault"] != "none", st["servos"]  # the culprit is named ...
    announced = [{k: e[k] for k in ("evt", "reason", "servo")} for e in events]
    assert {"evt": "fault", "reason": st["fault"], "servo": sid} in announced, events  # ... and announced
    with pytest.raises(ControllerError) as e:
        s.go(far=False, ms=300)
    assert e.value.code == "fault"


def test_fault_clears_once_the_cause_is_gone(open_rig: Any, rig_kind: str) -> None:
    s: Session = open_rig(rig_kind)
    faults = s.faults
    c = s.client
    c.enable()
    sid = s.design.servos[-1].id
    faults.inject(sid, Fault.NO_REPLY)
    wait_fault(s, 3.0)
    faults.inject(sid, Fault.NONE)
    s.wait(0.3)
    c.clear()
    st = c.wait_state(lambda st: st["state"] != "fault", timeout=2.0)
    assert st["state"] in ("idle", "disabled")
    c.enable()
    s.go(far=False, ms=300)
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


def test_heartbeat_keeps_the_watchdog_quiet(any_rig: Session) -> None:
    c = any_rig.client
    c.enable()
    for _ in range(6):
        any_rig.wait(0.5)
        c.heartbeat()
    assert c.status()["state"] != "fault"


def test_cut_bus_is_a_fault_of_every_servo(open_rig: Any, rig_kind: str) -> None:
    """The servo bus wire cut mid-move: no servo answers, the controller faults and holds."""
    s: Session = open_rig(rig_kind)
    faults = s.faults
    c = s.client
    c.enable()
    s.go(far=False, ms=300)
    c.wait_idle(timeout=3.0)
    s.go(far=True, ms=1500)
    s.wait(0.2)
    faults.link_loss(2000)
    st = wait_fault(s, 3.0)
    assert st["fault"] == "servo_no_reply", st
    with pytest.raises(ControllerError) as e:
        s.go(far=False, ms=300)
    assert e.value.code == "fault"
    faults.link_loss(0)
    s.wait(0.3)
    c.clear()
    st = c.wait_state(lambda st: st["state"] != "fault", timeout=2.0)
    assert st["state"] in ("idle", "disabled"), st


@pytest.mark.parametrize("servo", ["zp", "sts"])
def test_junk_between_frames_is_survived(open_rig: Any, rig_kind: str, servo: str) -> None:
    """Junk bytes on an idle bus (noise, a babbling servo) are flushed: no fault, moves go on."""
    s: Session = open_rig(rig_kind, servo=servo)
    faults = s.faults
    c = s.client
    c.enable()
    s.go(far=False, ms=300)
    c.wait_idle(timeout=3.0)
    for _ in range(5):
        faults.junk(3)
        s.wait(0.1)
    s.go(far=True, ms=300)
    st = c.wait_idle(timeout=3.0)
    assert st["state"] == "idle" and st["fault"] == "none", st
