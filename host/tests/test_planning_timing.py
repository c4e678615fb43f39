"""Time scaling under velocity and acceleration limits, checked by finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.planning.timing import TimingError, time_scale

RTOL = 1e-7


def fd(q: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocities of the segments and accelerations at the waypoints, from rest to rest.

    Written out here rather than taken from the module, so that the test does not trust it.
    """
    v = np.diff(q, axis=0) / tau[:, None]
    vv = np.vstack([np.zeros((1, q.shape[1])), v, np.zeros((1, q.shape[1]))])
    tt = np.concatenate([[0.0], tau, [0.0]])
    acc = np.diff(vv, axis=0) / (0.5 * (tt[:-1] + tt[1:]))[:, None]
    return v, acc


def assert_within(q: np.ndarray, tau: np.ndarray, vmax: list[float], amax: list[float]) -> None:
    v, acc = fd(q, tau)
    assert np.all(tau > 0.0)
    assert np.all(np.abs(v) <= np.asarray(vmax) * (1 + RTOL))
    assert np.all(np.abs(acc) <= np.asarray(amax) * (1 + RTOL))


def test_straight_line_is_a_near_optimal_trapezoid() -> None:
    # One joint over 1 rad with vmax 0.5, amax 1: the continuous optimum is 0.5 + 1.5 + 0.5 = 2.5 s.
    q = np.linspace(0.0, 1.0, 201)[:, None]
    tau = time_scale(q, [0.5], [1.0])
    assert_within(q, tau, [0.5], [1.0])
    assert 2.5 * 0.99 <= tau.sum() <= 2.5 * 1.02
    v, _ = fd(q, tau)
    assert np.isclose(v.max(), 0.5, rtol=1e-6)  # it does cruise at the limit
    # accelerate, cruise, brake: segment speed rises then falls, never the other way round
    dv = np.diff(v[:, 0])
    peak = int(np.argmax(v[:, 0]))
    assert np.all(dv[:peak] >= -1e-12) and np.all(dv[np.flatnonzero(v[:, 0] >= 0.5 - 1e-9)[-1]:] <= 1e-12)


def test_curved_joint_path_meets_both_limits_without_crawling() -> None:
    th = np.linspace(0.0, math.pi, 200)
    q = np.column_stack([np.cos(th), np.sin(th)])
    tau = time_scale(q, [1.0, 1.0], [2.0, 2.0])
    assert_within(q, tau, [1.0, 1.0], [2.0, 2.0])
    # The turn in joint space caps the speed near sqrt(amax r); no segment crawls (the failure
    # mode of fixing one side of a junction through its far branch).
    assert tau[1:-1].max() < 5.0 * np.median(tau)
    assert tau.sum() < 4.0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_random_walks_in_four_joints(seed: int) -> None:
    q = np.random.default_rng(seed).normal(size=(300, 4)).cumsum(axis=0)
    vmax, amax = [1.0, 0.5, 2.0, 3.0], [2.0, 1.0, 5.0, 0.5]
    tau = time_scale(q, vmax, amax)
    assert_within(q, tau, vmax, amax)


def test_velocity_limit_is_what_binds_on_a_long_slow_move() -> None:
    q = np.linspace(0.0, 10.0, 101)[:, None] * np.array([1.0, -2.0])
    tau = time_scale(q, [1.0, 1.0], [100.0, 100.0])
    v, _ = fd(q, tau)
    assert np.isclose(np.abs(v[:, 1]).max(), 1.0)  # joint 2 moves twice as far: it sets the pace
    assert np.isclose(tau.sum(), 20.0, rtol=0.02)


def test_single_waypoint_takes_no_time() -> None:
    assert time_scale(np.zeros((1, 2)), [1.0, 1.0], [1.0, 1.0]).shape == (0,)


def test_invalid_limits_and_waypoints_are_refused() -> None:
    q = np.zeros((3, 2))
    with pytest.raises(TimingError, match="vmax"):
        time_scale(q, [1.0, 0.0], [1.0, 1.0])
    with pytest.raises(TimingError, match="amax"):
        time_scale(q, [1.0, 1.0], [1.0])
    with pytest.raises(TimingError, match="finite"):
        time_scale(np.array([[0.0, np.nan]]), [1.0, 1.0], [1.0, 1.0])
