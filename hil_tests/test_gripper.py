"""The gripper's fingers get the coverage the continuum bench has: refusal until enabled, bend
accuracy per finger from servo feedback, stop, disable during a grasp, the watchdog on link
loss, bad input during a grasp, a servo fault during a grasp, and the settings round trip.
Through the controller's link only, so a real gripper runs them (the simulator adds the plant's
true bend where it is in this process)."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest

from miura.client import ControllerError
from miura.model.tendon import finger_theta_from_servo_deg
from miura.sim.servo import Fault

from rig import Session

# Opening bends (negative Theta): clear of any object held between the fingers on a real rig.
BENDS_DEG = [-40.0, -20.0, -5.0]
BEND_TOL_DEG = 1.0
SETTLE_S = 0.4  # a servo arrives a little after the last setpoint leaves (its own move time)


def feedback_theta_deg(s: Session, st: dict[str, Any], finger: int) -> float:
    """The finger's bend from its servo's reported position (status servos[].pos)."""
    spec = s.design.servo(finger, 0)
    pos = next(sv["pos"] for sv in st["servos"] if sv["id"] == spec.id)
    return math.degrees(finger_theta_from_servo_deg(s.design, spec, float(pos)))


def wait_phase(s: Session, phase: str, timeout: float = 20.0) -> dict[str, Any]:
    return s.client.wait_state(lambda st: st["phase"] == phase, timeout=timeout, poll=0.02)


def test_bend_is_refused_until_enabled(gripper: Session) -> None:
    with pytest.raises(ControllerError) as e:
        gripper.client.bend(0, -10.0)
    assert e.value.code == "disabled"
    with pytest.raises(ControllerError) as e:
        gripper.client.grasp("close")
    assert e.value.code == "disabled"


@pytest.mark.parametrize("servo", ["zp", "sts"])
def test_bend_accuracy_per_finger_from_servo_feedback(open_rig: Any, servo: str) -> None:
    s: Session = open_rig("gripper", servo=servo)
    c = s.client
    c.enable()
    for finger in range(s.design.segments):
        for theta in BENDS_DEG:
            planned = c.bend(finger, theta, ms=300)
            assert c.wait_idle(timeout=planned / 1000.0 + 3.0)["state"] == "idle"
            s.wait(SETTLE_S)
            st = c.status()
            got = feedback_theta_deg(s, st, finger)
            assert abs(got - theta) < BEND_TOL_DEG, (finger, theta, got)
            if s.simulated:
                true = math.degrees(s.world.plant.segs[finger].theta)
                assert abs(true - theta) < BEND_TOL_DEG, (finger, theta, true)


def test_stop_holds_mid_bend(gripper: Session) -> None:
    c = gripper.client
    c.enable()
    c.bend(1, -5.0, ms=300)
    c.wait_idle(timeout=3.0)
    c.bend(1, -60.0, ms=2000)
    gripper.wait(0.6)
    c.stop()
    gripper.wait(0.3)
    a = feedback_theta_deg(gripper, c.status(), 1)
    gripper.wait(0.5)
    st = c.status()
    b = feedback_theta_deg(gripper, st, 1)
    assert st["state"] == "idle" and not any(seg["moving"] for seg in st["segs"]), st
    assert b == pytest.approx(a, abs=0.5), "it holds where it stopped"
    assert -55.0 < b < -10.0, b  # on the way, not at either end


def test_disable_during_a_grasp_releases_the_fingers(open_rig: Any) -> None:
    s: Session = open_rig("gripper", obj="sphere")
    c = s.client
    c.enable()
    c.grasp("close")
    wait_phase(s, "acquire")
    s.wait(0.3)
    c.disable()
    st = c.status()
    assert st["state"] == "disabled" and st["phase"] == "none" and not st["enabled"], st
    with pytest.raises(ControllerError) as e:
        c.grasp("close")
    assert e.value.code == "disabled"
    if s.simulated:
        s.wait(0.2)  # the torque-off frames are on the bus
        assert not any(sv.torque for sv in s.world.bus.servos.values()), "every servo limp"


def test_watchdog_on_link_loss_during_a_grasp(open_rig: Any) -> None:
    s: Session = open_rig("gripper", obj="sphere")
    c = s.client
    c.enable()
    c.grasp("close")
    wait_phase(s, "acquire")
    # The host falls silent mid-grasp: no request for well over watchdog_ms (1000 ms).
    s.wait(1.8)
    st = c.status()
    assert st["state"] == "fault" and st["fault"] == "watchdog", st
    assert st["phase"] != "acquire", "the closing sweep stopped"
    with pytest.raises(ControllerError) as e:
        c.grasp("close")
    assert e.value.code == "fault"
    c.clear()
    assert c.status()["state"] != "fault"


BAD_DURING_GRASP = [
    (b"{not json}\n", "parse_error"),
    (b'{"id": 31, "cmd": "teleport"}\n', "unknown_cmd"),
    (b'{"id": 32, "cmd": "bend", "seg": 7, "theta": 10}\n', "bad_arg"),
    (b'{"id": 33, "cmd": "bend", "seg": 0, "theta": "ten"}\n', "bad_arg"),
    (b'{"id": 34, "cmd": "grasp", "action": "squeeze"}\n', "bad_arg"),
    (b'{"id": 35, "cmd": "grasp", "action": "close", "ms": -4}\n', "bad_arg"),
    (b'{"id": 36, "cmd": "config_set", "grasp_ms": 0}\n', "bad_arg"),
]


def test_bad_input_during_a_grasp_leaves_it_running(open_rig: Any) -> None:
    s: Session = open_rig("gripper", obj="sphere")
    s.needs_json("JSON line framing")
    c = s.client
    phases: list[str] = []
    c.on_event("grasp", lambda e: phases.append(str(e.get("phase"))))
    c.enable()
    c.grasp("close")
    wait_phase(s, "acquire")
    for line, code in BAD_DURING_GRASP:
        c.t.send_raw(line)
        while True:
            got = c.t.recv_line(1.0)
            assert got is not None, ("no reply", line)
            r = json.loads(got)
            if "evt" not in r:
                break
            if r["evt"] == "grasp":
                phases.append(str(r.get("phase")))
        assert r["ok"] is False and r["error"] == code, (line, r)
    st = c.wait_idle(timeout=30.0, poll=0.05)
    assert st["state"] == "idle" and st["phase"] == "hold", st
    assert [seg["contact"] for seg in st["segs"]] == [True, True, True]
    assert "secure" in phases, phases


# As in test_faults.py, a garbled reply may be a cut-short one. (A reset is left to test_faults.py:
# on a slow emulated board its silent spell can end before two reads miss.)
DURING_GRASP = {Fault.NO_REPLY: {"servo_no_reply"}, Fault.GARBLED: {"servo_garbled", "servo_no_reply"}}


@pytest.mark.parametrize("fault", list(DURING_GRASP), ids=lambda f: f.value)
def test_servo_fault_during_a_grasp_stops_it(open_rig: Any, fault: Fault) -> None:
    s: Session = open_rig("gripper", obj="sphere")
    faults = s.faults  # skips without a fault channel
    c = s.client
    events: list[dict[str, Any]] = []
    c.on_event("fault", events.append)
    c.enable()
    c.grasp("close")
    wait_phase(s, "acquire")
    sid = s.design.servo(2, 0).id
    faults.inject(sid, fault)
    st = c.wait_state(lambda x: x["state"] == "fault", timeout=3.0, poll=0.05)
    assert st["fault"] in DURING_GRASP[fault], st
    assert any(e.get("servo") == sid for e in events), events
    with pytest.raises(ControllerError) as e:
        c.grasp("close")
    assert e.value.code == "fault"


@pytest.mark.parametrize("kind", ["gripper", "continuum"])
def test_settings_round_trip(open_rig: Any, kind: str) -> None:
    """config_set, config_save, a change, config_load: the saved values come back; then the
    original settings are restored and saved again (a real rig keeps them)."""
    s: Session = open_rig(kind)
    c = s.client
    keys = ("grasp_ms", "stall_ms")

    def get() -> dict[str, Any]:
        if s.link == "can":  # a CAN config_get frame asks for one field
            return {k: c.request("config_get", field=k)["value"] for k in keys}
        return {k: v for k, v in c.request("config_get").items() if k != "id"}

    def put(values: dict[str, Any]) -> None:
        for k, v in values.items():  # one field a request: what a CAN config_set frame carries
            c.request("config_set", **{k: v})

    before = get()
    saved = {"grasp_ms": before["grasp_ms"] + 500, "stall_ms": before["stall_ms"] + 100}
    try:
        put(saved)
        c.request("config_save")
        put({k: before[k] for k in keys})
        assert {k: get()[k] for k in keys} != saved
        c.request("config_load")
        got = get()
        assert {k: got[k] for k in keys} == saved
        assert {k: v for k, v in got.items() if k not in keys} == {k: v for k, v in before.items() if k not in keys}
    finally:
        put({k: before[k] for k in keys})
        c.request("config_save")
