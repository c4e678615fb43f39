"""The modified D-H chain against the direct formulas (model.md section 3)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.model import dh
from miura.model.design import Design, load_design
from miura.model.kinematics import fk


@pytest.fixture(scope="module")
def d() -> Design:
    return load_design()


@pytest.fixture(scope="module")
def betas(d: Design) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(7)
    b = rng.uniform(d.beta_min, d.beta_max, (2, 2000))
    b[1, :100] = b[0, :100]  # straight tubes: the kappa form's 0/0
    return b[0], b[1]


def test_link_transform_is_rigid() -> None:
    rng = np.random.default_rng(3)
    a, alpha, dd, theta = rng.uniform(-3, 3, (4, 50))
    t = dh.mdh_transform(a, alpha, dd, theta)
    r = t[..., :3, :3]
    np.testing.assert_allclose(r @ np.swapaxes(r, -1, -2), np.broadcast_to(np.eye(3), r.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-14)
    np.testing.assert_array_equal(t[..., 3, :], np.broadcast_to([0.0, 0.0, 0.0, 1.0], (50, 4)))


def test_craig_convention() -> None:
    # A pure twist, then a pure offset: RotX(alpha) then TransZ(d) puts d along the rotated z.
    t = dh.mdh_transform(np.array(2.0), np.array(math.pi / 2), np.array(3.0), np.array(0.0))
    np.testing.assert_allclose(t[:3, 3], [2.0, -3.0, 0.0], atol=1e-15)


def test_chain_tip_equals_direct_fk(d: Design, betas: tuple[np.ndarray, np.ndarray]) -> None:
    b1, b2 = betas
    x, y = dh.tip_xy(d, b1, b2)
    ref = fk(d, b1, b2)
    np.testing.assert_allclose(x, ref.x, atol=1e-11)
    np.testing.assert_allclose(y, ref.y, atol=1e-11)
    # The chain's frame 0 leaves nothing out of the bending plane.
    np.testing.assert_allclose(dh.chain(d, b1, b2)[..., 1, 3], 0.0, atol=1e-12)


def test_tip_frame_points_against_the_tangent(d: Design, betas: tuple[np.ndarray, np.ndarray]) -> None:
    b1, b2 = betas
    tx, ty = dh.tip_tangent(d, b1, b2)
    theta = fk(d, b1, b2).theta
    np.testing.assert_allclose(tx, np.sin(theta), atol=1e-12)
    np.testing.assert_allclose(ty, np.cos(theta), atol=1e-12)


def test_joint_values(d: Design) -> None:
    rows = dh.dh_rows(d, np.array(0.4), np.array(1.2))
    f = fk(d, 0.4, 1.2)
    assert float(rows[0][3]) == pytest.approx((math.pi - f.theta) / 2)
    assert float(rows[2][3]) == float(rows[0][3])
    assert float(rows[1][2]) == pytest.approx(math.hypot(f.x, f.y), rel=1e-12)
