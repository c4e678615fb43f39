"""Servos that do not follow their goals, on the simulated STS bus: one that ignores them, one at
half speed, one that stops halfway. Each is a not_following fault naming the servo and its
error (the two that stand still as soon as their goals run 2 degrees on, by progress); the other fingers are held, and motion is refused until clear. A servo that follows is
left alone."""

from __future__ import annotations

from typing import Any

import pytest

from miura.client import ControllerError
from rig import Session

QUIRKS: dict[str, dict[str, Any]] = {
    "ignores_goals": {"ignore_goals": True},
    # The bend asks ~70 deg/s of the shaft: a 100 deg/s servo keeps up, at half speed it cannot.
    "half_speed": {"max_speed_dps": 100.0, "speed_scale": 0.5},
    "stops_halfway": {"stop_at_deg": 20.0},
}


def _bend_all(s: Session) -> None:
    for seg in range(3):
        s.client.bend(seg, 80.0)


@pytest.mark.parametrize("quirk", list(QUIRKS))
def test_a_servo_that_does_not_follow_is_a_fault(open_rig: Any, quirk: str) -> None:
    s: Session = open_rig("gripper", servo="sts")
    c = s.client
    faults: list[dict[str, Any]] = []
    c.on_event("fault", faults.append)
    c.enable()
    sid = s.design.servo(1, 0).id
    for k, v in QUIRKS[quirk].items():
        setattr(s.world.bus.servos[sid], k, v)
    _bend_all(s)
    st = c.wait_state(lambda x: x["state"] == "fault", timeout=10.0, poll=0.05)
    assert st["fault"] == "servo_not_following", st
    assert [sv["fault"] for sv in st["servos"] if sv["id"] == sid] == ["not_following"]
    # Standing while its goals run on is seen by progress, once they are 2 degrees away (spec.md);
    # a servo that moves, too slowly, only past follow_err (10 degrees).
    least = 10.0 if quirk == "half_speed" else 2.0
    assert faults and faults[0]["servo"] == sid and abs(faults[0]["error"]) > least, faults
    assert not any(seg["moving"] for seg in st["segs"])  # the others are held
    with pytest.raises(ControllerError) as e:
        c.bend(0, 10.0)
    assert e.value.code == "fault"
    c.clear()
    assert c.status()["state"] == "idle"


def test_servos_that_follow_are_left_alone(open_rig: Any) -> None:
    s: Session = open_rig("gripper", servo="sts")
    s.client.enable()
    sid = s.design.servo(1, 0).id
    s.world.bus.servos[sid].max_speed_dps = 100.0  # slower, but fast enough
    _bend_all(s)
    st = s.client.wait_idle(timeout=10.0, poll=0.05)
    assert st["fault"] == "none", st
