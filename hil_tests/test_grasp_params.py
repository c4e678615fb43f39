"""Per-grasp overrides of grasp close: the closing speed and the contact threshold, for that
cycle only. Through the controller's own link, so the same test runs on a real rig; skipped on
CAN, whose grasp frame carries no overrides."""

from __future__ import annotations

from typing import Any

import pytest

from miura.client import ControllerError

from rig import Session


class Stamps:
    """Times (on the link's clock) of the grasp phase events and of the first contact event."""

    def __init__(self, s: Session) -> None:
        self.s = s
        self.at: dict[str, float] = {}
        s.client.on_event("grasp", self._phase)
        s.client.on_event("contact", self._contact)

    def _phase(self, e: dict[str, Any]) -> None:
        self.at.setdefault(str(e.get("phase")), self.s.client.t.now())

    def _contact(self, e: dict[str, Any]) -> None:
        if e.get("contact"):
            self.at.setdefault("contact", self.s.client.t.now())


def timed_close(s: Session, stamps: Stamps, **params: Any) -> tuple[dict[str, Any], float, float]:
    """Closes with these overrides; returns the final status, the seconds from the acquire event
    to the secure event (the closing sweep), and from acquire to the first contact event."""
    stamps.at.clear()
    s.client.grasp("close", **params)
    st = s.client.wait_idle(timeout=60.0, poll=0.02)
    at = stamps.at
    assert "acquire" in at and "secure" in at, at
    return st, at["secure"] - at["acquire"], at.get("contact", float("inf")) - at["acquire"]


def reopen(s: Session) -> None:
    s.client.grasp("open")
    st = s.client.wait_state(lambda x: x.get("phase") == "open" and x.get("state") == "idle", timeout=60.0)
    assert not any(seg["contact"] for seg in st["segs"])


def test_closing_speed_paces_the_sweep_for_that_cycle_only(open_rig: Any) -> None:
    s: Session = open_rig("gripper")
    s.needs_json("grasp overrides")
    cfg = s.client.request("config_get")
    s.world.plant.contact_map = None  # nothing to meet: every finger sweeps to its limit (sim only)
    stamps = Stamps(s)
    s.client.enable()
    sweeps = {}
    for speed in (40.0, 20.0):
        st, sweeps[speed], _ = timed_close(s, stamps, speed=speed)
        assert st["state"] == "idle" and st["phase"] == "hold", st
        reopen(s)
    # The sweep's folding-angle change is the same, so half the speed takes about twice as long
    # (a little less: the acceleration ramps at both ends take less time at the lower speed).
    assert 1.7 < sweeps[20.0] / sweeps[40.0] < 2.05, sweeps
    # Without a speed the sweep takes its 50 % share of the cycle (config grasp_ms), as before.
    _, plain, _ = timed_close(s, stamps)
    assert abs(plain - cfg["grasp_ms"] / 1000.0 * 0.5) < 0.15, plain
    after = s.client.request("config_get")
    assert (after["vel_max"], after["grasp_ms"]) == (cfg["vel_max"], cfg["grasp_ms"])


# The sweep speed sets the time between the two crossings: an STS load saturates within ~40 ms of
# contact at 15 deg/s, a margin that a real-time target under load ate; at 5 deg/s it is ~150 ms.
# (A ZP error of 16 deg at 5 deg/s outlasts the sweep's phase: it keeps 15.)
@pytest.mark.parametrize(("servo", "tight", "loose", "speed"), [("zp", 3.0, 16.0, 15.0), ("sts", 150, 850, 5.0)])
def test_contact_threshold_tighter_sees_the_object_sooner(open_rig: Any, servo: str, tight: float,
                                                          loose: float, speed: float) -> None:
    firsts = {}
    for thr in (tight, loose):
        s: Session = open_rig("gripper", obj="sphere", servo=servo)
        s.needs_json("grasp overrides")
        cfg = s.client.request("config_get")
        stamps = Stamps(s)
        s.client.enable()
        st, _, firsts[thr] = timed_close(s, stamps, speed=speed, threshold=thr)
        assert st["state"] == "idle", st
        assert [seg["contact"] for seg in st["segs"]] == [True, True, True]
        field = "contact_err" if servo == "zp" else "contact_load"
        assert s.client.request("config_get")[field] == cfg[field]  # the configuration kept its own
        s.client.disable()
    # The error (ZP) or the load (STS) grows as the setpoint runs on past the object: the smaller
    # threshold is crossed first.
    assert firsts[tight] < firsts[loose], firsts


def test_overrides_refused_change_nothing(open_rig: Any) -> None:
    s: Session = open_rig("gripper")
    s.needs_json("grasp overrides")
    cfg = s.client.request("config_get")
    s.client.enable()
    field, other = ("contact_err", "contact_load") if cfg["bus"] == "zp" else ("contact_load", "contact_err")
    bad = [
        ({"speed": cfg["vel_max"] + 1}, "vel_max"),       # above the limit: refused, not clamped
        ({"speed": -5}, "speed"),
        ({other: 3}, other),                              # the other servo family's threshold
        ({field: 0}, field),
    ]
    for params, needle in bad:
        with pytest.raises(ControllerError) as e:
            s.client.request("grasp", action="close", **params)
        assert e.value.code == "bad_arg" and needle in e.value.msg, (params, e.value.msg)
    with pytest.raises(ControllerError) as e:
        s.client.request("grasp", action="open", speed=10)
    assert e.value.code == "bad_arg" and "close" in e.value.msg
    st = s.client.status()
    assert st["state"] == "idle" and st["phase"] == "none"
    assert not any(seg["moving"] for seg in st["segs"])
