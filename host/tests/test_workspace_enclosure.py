"""The largest object the fingers can enclose or touch (miura.workspace.enclosure)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.model.design import Design, load_design
from miura.model.kinematics import fk
from miura.workspace.boundary import outline_figures
from miura.workspace.enclosure import Enclosure, backbone, largest_sphere, servo_poses
from miura.workspace.variants import with_value


@pytest.fixture(scope="module")
def design() -> Design:
    return load_design(None)


def _polyline_distance(rho: np.ndarray, z: np.ndarray, zc: float) -> float:
    """Distance from (0, zc) to a polyline, densely resampled (independent of the module's)."""
    t = np.linspace(0.0, 1.0, 2001)
    best = math.inf
    for k in range(len(rho) - 1):
        px = rho[k] + t * (rho[k + 1] - rho[k])
        pz = z[k] + t * (z[k + 1] - z[k])
        best = min(best, float(np.hypot(px, pz - zc).min()))
    return best


def _pose_backbone(design: Design, e: Enclosure) -> tuple[np.ndarray, np.ndarray]:
    b = np.radians([[e.beta1_deg], [e.beta2_deg]])
    rho, z = backbone(design, b[0], b[1])
    return rho[:, 0], z[:, 0]


def test_backbone_runs_from_the_base_to_the_fk_tip(design: Design) -> None:
    b1, b2 = np.radians([30.0, 90.0]), np.radians([80.0, 40.0])
    rho, z = backbone(design, b1, b2)
    assert rho.shape == (design.crease.m + 1, 2)
    assert np.allclose(rho[0], design.base_radius) and np.allclose(z[0], 0.0)
    tip = fk(design, b1, b2)
    assert np.allclose(rho[-1], design.base_radius - tip.x)
    assert np.allclose(z[-1], tip.y)
    # Equal unit rows: consecutive boundary points are equally spaced along a circular arc.
    steps = np.hypot(np.diff(rho, axis=0), np.diff(z, axis=0))
    assert np.allclose(steps, steps[0])


@pytest.mark.parametrize("w", [0.0, 42.5])
def test_caged_sphere_is_valid(design: Design, w: float) -> None:
    e = largest_sphere(design, "cage", w, resolution=41, levels=3)
    assert e.radius > 0.0
    rho, z = _pose_backbone(design, e)
    # No penetration of fingers or palm.
    assert _polyline_distance(rho, z, e.centre_z) >= e.radius + w - 1e-6
    assert e.radius <= e.centre_z + 1e-9
    # Overhang: some finger point above the centre is nearer the axis than R + w.
    above = z > e.centre_z
    assert np.any(rho[above] - w < e.radius)


def test_cage_is_bounded_by_the_base_circle(design: Design) -> None:
    # Inward-bending fingers pass every height below their top at rho <= bR, so no caged sphere
    # can be wider than bR - w; long fingers nearly straight come within a hair of it.
    for w in (0.0, 20.0):
        r = largest_sphere(design, "cage", w, resolution=41, levels=3).radius
        assert r <= design.base_radius - w + 1e-6
        assert r >= 0.98 * (design.base_radius - w)


def test_a_finger_too_short_to_overhang_cages_nothing(design: Design) -> None:
    # One unit row: the tip never comes nearer the axis than it rises (bR - x_max > y_max), and a
    # caged sphere would need R > rho_tip and R <= zc < z_tip at once.
    short = with_value(design, "fn", 1)
    f = outline_figures(short)
    assert short.base_radius - f.x_max > f.y_max
    e = largest_sphere(short, "cage", 0.0, resolution=41, levels=3)
    assert e.radius == 0.0 and e.limited_by == "none"
    # Three rows already reach over a base-sized sphere.
    assert largest_sphere(with_value(design, "fn", 3), "cage", 0.0, resolution=41, levels=3).radius > 0.0


def test_tips_sphere_touches_at_the_tips_above_the_equator(design: Design) -> None:
    e = largest_sphere(design, "tips", 0.0, resolution=41, levels=3)
    rho, z = _pose_backbone(design, e)
    assert math.hypot(rho[-1], z[-1] - e.centre_z) == pytest.approx(e.radius, abs=1e-6)
    assert z[-1] >= e.centre_z - 1e-9
    assert _polyline_distance(rho, z, e.centre_z) >= e.radius - 1e-6


def test_wider_fingers_enclose_less(design: Design) -> None:
    radii = [largest_sphere(design, "cage", w, resolution=31, levels=2).radius for w in (0.0, 10.0, 30.0)]
    assert radii[0] > radii[1] > radii[2]


def test_tubes_that_collide_at_the_base_enclose_nothing(design: Design) -> None:
    # Half-width 60 mm on a 60 mm base circle: neighbouring tubes overlap standing straight.
    e = largest_sphere(design, "cage", 60.0, resolution=21, levels=1)
    assert e.radius == 0.0 and e.limited_by == "none"


def test_servo_poses_are_a_subset_of_the_box(design: Design) -> None:
    b1, b2 = servo_poses(design, 201)
    assert b1.size > 100
    assert np.all((b1 >= design.beta_min - 1e-9) & (b1 <= design.beta_max + 1e-9))
    # Antagonistic routing keeps s fixed: S1 + S2 is the same for every pose.
    s = np.sin(b1 / 2) + np.sin(b2 / 2)
    assert np.ptp(s) < 1e-9
    box = largest_sphere(design, "cage", 0.0, "box", resolution=41, levels=3).radius
    servo = largest_sphere(design, "cage", 0.0, "servo").radius
    assert servo <= box + 1e-6


def test_bad_arguments_are_refused(design: Design) -> None:
    with pytest.raises(ValueError):
        largest_sphere(design, "hug")
    with pytest.raises(ValueError):
        largest_sphere(design, "cage", -1.0)
    with pytest.raises(ValueError):
        largest_sphere(design, "cage", 0.0, "sometimes")
