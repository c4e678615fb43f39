"""Tendon lengths and servo angles (model.md section 5)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.constants import BOUNDARY_TOL_RAD
from miura.model import tendon
from miura.model.design import Design, load_design
from miura.model.gripper import finger_bend_pose
from miura.model.kinematics import fk


@pytest.fixture(scope="module")
def bench() -> Design:
    return load_design(kind="continuum")


@pytest.fixture(scope="module")
def finger() -> Design:
    return load_design()


def test_length_is_the_lateral_edge(bench: Design) -> None:
    b = np.linspace(bench.beta_min, bench.beta_max, 7)
    for beta in b:
        assert tendon.tendon_length(bench, float(beta)) == pytest.approx(2 * bench.mh * math.sin(beta / 2), rel=1e-15)
        assert tendon.beta_from_length(bench, tendon.tendon_length(bench, float(beta))) == pytest.approx(beta, abs=1e-12)


@pytest.mark.parametrize("side", [1, 2])
def test_two_servo_angles(bench: Design, side: int) -> None:
    servo = bench.servo(0, side)
    assert tendon.servo_angle_deg(bench, servo, bench.beta_rest) == servo.zero_deg
    for beta in np.linspace(bench.beta_min, bench.beta_max, 11):
        q = tendon.servo_angle_deg(bench, servo, float(beta))
        assert servo.min_deg <= q <= servo.max_deg
        assert tendon.beta_from_servo_deg(bench, servo, q) == pytest.approx(beta, abs=1e-12)
    # Folding tighter shortens the tendon, which turns the servo by +sign.
    q_tight = tendon.servo_angle_deg(bench, servo, bench.beta_rest - 0.1)
    assert math.copysign(1.0, q_tight - servo.zero_deg) == servo.sign
    dq = tendon.servo_angle_deg(bench, servo, bench.beta_min) - tendon.servo_angle_deg(bench, servo, bench.beta_max)
    travel = bench.tube_length(bench.beta_max) - bench.tube_length(bench.beta_min)
    assert dq == pytest.approx(servo.sign * math.degrees(travel / bench.pulley_radius), rel=1e-12)


def test_slack_and_over_folded_servo_readings(bench: Design) -> None:
    servo = bench.servo(0, 1)
    q_open = tendon.servo_angle_deg(bench, servo, bench.beta_max)
    q_tight = tendon.servo_angle_deg(bench, servo, bench.beta_min)
    away = math.copysign(1.0, q_open - q_tight)
    with pytest.raises(tendon.TendonError) as err:
        tendon.beta_from_servo_deg(bench, servo, q_open + away * 1.0)
    assert err.value.limit == "slack"
    with pytest.raises(tendon.TendonError) as err:
        tendon.beta_from_servo_deg(bench, servo, q_tight - away * 1.0)
    assert err.value.limit == "beyond_fold"
    # Within the boundary tolerance the estimate is clamped onto the limit.
    q_edge = tendon.servo_angle_deg(bench, servo, bench.beta_max + 0.5 * BOUNDARY_TOL_RAD)
    assert tendon.beta_from_servo_deg(bench, servo, q_edge) == bench.beta_max


def test_antagonistic_finger(finger: Design) -> None:
    servo = finger.servo(1, 0)
    lo, hi = tendon.finger_bend_range(finger)
    assert lo == -hi and hi > 0
    s0 = 2 * finger.mh * math.sin(finger.beta_rest / 2)
    for theta in np.linspace(lo, hi, 9):
        l1, l2 = tendon.finger_tendon_lengths(finger, float(theta))
        assert l1 + l2 == pytest.approx(2 * s0, rel=1e-14)
        q = tendon.finger_servo_angle_deg(finger, servo, float(theta))
        assert q == pytest.approx(servo.zero_deg + servo.sign * math.degrees(theta * finger.r_d / finger.pulley_radius))
        assert tendon.finger_theta_from_servo_deg(finger, servo, q) == pytest.approx(theta, abs=1e-12)
        b1, b2 = finger_bend_pose(finger, float(theta))
        f = fk(finger, b1, b2)
        assert f.s == pytest.approx(s0, rel=1e-12) and f.theta == pytest.approx(theta, abs=1e-12)
    # The bend range ends where one side reaches a folding limit.
    b1, b2 = finger_bend_pose(finger, hi)
    assert min(abs(b1 - finger.beta_min), abs(b2 - finger.beta_max)) < 1e-12
    with pytest.raises(tendon.TendonError) as err:
        tendon.finger_servo_angle_deg(finger, servo, hi + 0.01)
    assert err.value.limit == "bend_range"


def test_single_tendon_finger(finger: Design) -> None:
    single = finger.replace(routing="single")
    servo = single.servo(0, 0)
    lo, hi = tendon.finger_bend_range(single)
    assert lo == 0.0
    l0 = single.tube_length(single.beta_rest)
    assert hi == pytest.approx((l0 - single.tube_length(single.beta_min)) / (2 * single.r_d))
    for theta in np.linspace(0.0, hi, 7):
        l1, l2 = tendon.finger_tendon_lengths(single, float(theta))
        assert l2 == l0
        q = tendon.finger_servo_angle_deg(single, servo, float(theta))
        # L1 = L0 - r_p (q - q0) for sign +1.
        assert l1 == pytest.approx(l0 - single.pulley_radius * math.radians(q - servo.zero_deg), rel=1e-12)
        assert tendon.finger_theta_from_servo_deg(single, servo, q) == pytest.approx(theta, abs=1e-12)
        b1, b2 = finger_bend_pose(single, float(theta))
        assert b2 == pytest.approx(single.beta_rest, abs=1e-12)
        assert fk(single, b1, b2).theta == pytest.approx(theta, abs=1e-12)
    for call in (
        lambda: tendon.finger_tendon_lengths(single, -0.1),
        lambda: tendon.finger_servo_angle_deg(single, servo, -0.1),
        lambda: tendon.finger_theta_from_servo_deg(single, servo, servo.zero_deg - servo.sign * 5.0),
    ):
        with pytest.raises(tendon.TendonError) as err:
            call()
        assert err.value.limit == "slack"
