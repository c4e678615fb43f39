"""The origami plant: servo angles to tips through miura.model, objects, imperfections, payload."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.model import gripper, kinematics, tendon
from miura.sim.contact import ObjectTooBig
from miura.sim.objects import make_object
from miura.sim.plant import Imperfections
from miura.sim.world import World, WorldConfig


def settle(w: World, seconds: float = 1.5) -> None:
    t = w.now
    for i in range(int(seconds * 1000)):
        w.step(t + (i + 1) * 0.001)


def close_fingers(w: World, theta_deg: float, ms: int) -> None:
    """Command every finger's servo to bend it to theta_deg in ms milliseconds, from time 0."""
    d = w.design
    for j in range(d.segments):
        spec = d.servo(j, 0)
        w.bus.servos[spec.id].command_move(tendon.finger_servo_angle_deg(d, spec, math.radians(theta_deg)), ms, 0.0)


def test_continuum_plant_matches_the_model() -> None:
    w = World(WorldConfig(rig="continuum"))
    d = w.design
    b1, b2 = kinematics.ik(d, 30.0, 150.0)
    for side, b in ((1, b1), (2, b2)):
        spec = d.servo(0, side)
        w.bus.servos[spec.id].command_move(tendon.servo_angle_deg(d, spec, b), 500, 0.0)
    settle(w)
    x, y = w.plant.tip(0)
    assert x == pytest.approx(30.0, abs=1e-6) and y == pytest.approx(150.0, abs=1e-6)


def test_finger_plant_bend_and_tip() -> None:
    w = World(WorldConfig(rig="gripper"))
    d = w.design
    theta = math.radians(40.0)
    spec = d.servo(1, 0)
    w.bus.servos[spec.id].command_move(tendon.finger_servo_angle_deg(d, spec, theta), 300, 0.0)
    settle(w)
    b1, b2 = gripper.finger_bend_pose(d, theta)
    fk = kinematics.fk(d, b1, b2)
    assert w.plant.segs[1].theta == pytest.approx(theta, abs=1e-9)
    assert w.plant.tip(1) == pytest.approx((fk.x, fk.y))


@pytest.mark.parametrize("kind", ["sphere", "prism", "irregular"])
def test_objects_stop_fingers_at_contact(kind: str) -> None:
    w = World(WorldConfig(rig="gripper", obj=kind))
    cmap = w.plant.contact_map
    assert cmap is not None and all(t is not None and t > 0 for t in cmap.contact_theta)
    close_fingers(w, 80, 1000)
    settle(w, 2.0)
    for j in range(3):
        st = w.plant.segs[j]
        assert st.contact and w.servo(j).stalled
        theta_c = cmap.contact_theta[j]
        assert theta_c is not None and theta_c <= st.theta < theta_c + math.radians(10)
        # The finger touches the surface: its closest point lies within a millimetre of it.
        assert abs(float(w.obj.sdf(cmap.points(j, theta_c)).min())) < 1.0  # type: ignore[union-attr]


def test_irregular_object_gives_passive_adaptation() -> None:
    w = World(WorldConfig(rig="gripper", obj="irregular"))
    thetas = w.plant.contact_map.contact_theta  # type: ignore[union-attr]
    assert len({round(t or 0, 3) for t in thetas}) == 3


def test_object_too_big_is_refused() -> None:
    with pytest.raises(ObjectTooBig):
        World(WorldConfig(rig="gripper", obj="sphere:60"))
    with pytest.raises(ValueError):
        make_object("cube")


def test_imperfections_are_seeded_and_scatter() -> None:
    def trial(seed: int) -> list[tuple[float, float]]:
        w = World(WorldConfig(rig="continuum", imperfections=Imperfections.realistic(seed)))
        d = w.design
        tips = []
        for k in range(5):
            for side, b in zip((1, 2), kinematics.ik(d, 25.0 if k % 2 else 0.0, 150.0)):
                spec = d.servo(0, side)
                w.bus.servos[spec.id].command_move(tendon.servo_angle_deg(d, spec, b), 300, w.now)
            settle(w, 0.6)
            tips.append(w.plant.measure_tip(0))
        return tips

    a, b = trial(1), trial(1)
    assert a == b
    odd = np.array(a[1::2])
    assert 0 < np.ptp(odd[:, 0]) < 3.0  # they scatter, within the paper's 3 mm
    assert trial(2) != a


def test_payload_holds_then_slips_when_torque_goes() -> None:
    w = World(WorldConfig(rig="gripper", obj="sphere", payload_g=150))
    close_fingers(w, 60, 500)
    settle(w, 1.0)
    assert w.payload is not None and w.payload.held
    for s in w.servo_list:
        s.set_torque(False)
    settle(w, 1.0)
    assert w.payload.dropped_at is not None and not w.payload.held


def test_heavy_payload_slips() -> None:
    w = World(WorldConfig(rig="gripper", obj="sphere", payload_g=5000))
    close_fingers(w, 60, 500)
    settle(w, 1.0)
    assert w.payload is not None and not w.payload.held
