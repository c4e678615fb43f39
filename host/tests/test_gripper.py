"""Gripper geometry (model.md section 6)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.model import gripper as g
from miura.model.design import Design, DesignError, load_design
from miura.model.kinematics import Unreachable, fk


@pytest.fixture(scope="module")
def d() -> Design:
    return load_design()


def test_azimuths(d: Design) -> None:
    assert [math.degrees(p) for p in g.finger_azimuths(d)] == pytest.approx([0.0, 120.0, 240.0])
    with pytest.raises(DesignError):
        g.finger_azimuth(d, 3)


def test_tip_in_gripper_frame(d: Design) -> None:
    x, y = 12.0, 150.0
    for j in range(3):
        X, Y, Z = g.finger_tip_in_gripper(d, j, x, y)
        psi = math.radians(120.0 * j)
        assert (X, Y, Z) == pytest.approx(((60.0 - x) * math.cos(psi), (60.0 - x) * math.sin(psi), y))
        assert math.hypot(X, Y) == pytest.approx(d.base_radius - x)
    xs = np.array([0.0, 60.0, 80.0])
    ax, ay, az = g.finger_tip_in_gripper(d, 1, xs, xs + 1)
    np.testing.assert_allclose(np.hypot(ax, ay), np.abs(60.0 - xs), atol=1e-12)
    np.testing.assert_array_equal(az, xs + 1)


def test_positive_bend_closes_the_finger(d: Design) -> None:
    rest = g.finger_bend_pose(d, 0.0)
    assert rest == pytest.approx((d.beta_rest, d.beta_rest), abs=1e-15)
    b1, b2 = g.finger_bend_pose(d, math.radians(40.0))
    assert b2 > b1
    f = fk(d, b1, b2)
    for j in range(3):
        X, Y, _ = g.finger_tip_in_gripper(d, j, f.x, f.y)
        assert math.hypot(X, Y) < d.base_radius


def test_bend_beyond_range(d: Design) -> None:
    lo, hi = g.bend_range(d)
    with pytest.raises(Unreachable) as err:
        g.finger_bend_pose(d, hi + 0.01)
    assert err.value.limit in ("beta1_below_min", "beta2_above_max")
    with pytest.raises(Unreachable):
        g.finger_bend_pose(d, lo - 0.01)
