"""The grasp cycle on each object, with passive adaptation: each finger stops where it meets it."""

from __future__ import annotations

import math
from typing import Any

import pytest

from rig import Session

OBJECTS = ["sphere", "prism", "irregular"]


def close_grasp(s: Session) -> tuple[dict[str, Any], list[str]]:
    phases: list[str] = []
    s.client.on_event("grasp", lambda e: phases.append(str(e.get("phase"))))
    s.client.enable()
    s.client.grasp("close")
    st = s.client.wait_idle(timeout=30.0, poll=0.05)
    return st, phases


@pytest.mark.parametrize("servo", ["zp", "sts"])
@pytest.mark.parametrize("obj", OBJECTS)
def test_grasp_cycle_on_object(open_rig: Any, obj: str, servo: str) -> None:
    s: Session = open_rig("gripper", obj=obj, servo=servo)
    st, phases = close_grasp(s)
    assert st["state"] == "idle", st
    assert [seg["contact"] for seg in st["segs"]] == [True, True, True]
    assert "acquire" in phases and "secure" in phases, phases
    if s.simulated:
        cmap = s.world.plant.contact_map
        assert cmap is not None
        for j in range(3):
            theta = s.world.plant.segs[j].theta
            theta_c = cmap.contact_theta[j]
            assert theta_c is not None
            # Stopped at the object: at or a little past first touch (preload, compliance), not beyond.
            assert theta_c - math.radians(1.0) <= theta <= theta_c + math.radians(12.0), (j, theta, theta_c)
    s.client.grasp("open")
    st = s.client.wait_idle(timeout=30.0, poll=0.05)
    assert not any(seg["contact"] for seg in st["segs"])
    if s.simulated:
        assert all(abs(seg.theta) < math.radians(2.0) for seg in s.world.plant.segs)


def test_passive_adaptation_on_irregular_body(open_rig: Any) -> None:
    s: Session = open_rig("gripper", obj="irregular")
    st, _ = close_grasp(s)
    s.world  # skips on hardware: the bends need the plant
    bends = [s.world.plant.segs[j].theta for j in range(3)]
    contact = s.world.plant.contact_map.contact_theta  # type: ignore[union-attr]
    # Fingers that meet the body earlier stop earlier: the order of the bends is the order of contact.
    assert sorted(range(3), key=lambda j: bends[j]) == sorted(range(3), key=lambda j: contact[j] or 0.0)
    assert max(bends) - min(bends) > math.radians(0.5)


def test_grasp_without_object_closes_to_the_limit(open_rig: Any) -> None:
    s: Session = open_rig("gripper")
    s.world  # without an object only the simulator can offer an empty gripper
    s.world.plant.contact_map = None
    st, _ = close_grasp(s)
    assert st["state"] == "idle"
    assert not any(seg["contact"] for seg in st["segs"])


def test_payload_held_then_dropped_on_disable(open_rig: Any) -> None:
    s: Session = open_rig("gripper", obj="sphere", payload_g=115.8)  # the paper's container
    close_grasp(s)
    payload = s.world.payload
    assert payload is not None and payload.held
    s.wait(2.0)
    s.client.heartbeat()
    assert payload.held, "a secure grasp holds the container"
    s.client.disable()
    s.wait(1.5)
    assert not payload.held and payload.dropped_at is not None
