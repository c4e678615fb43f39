"""The exact outline of the planar workspace (miura.workspace.boundary)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.model.design import Design, load_design
from miura.model.kinematics import fk
from miura.workspace.boundary import (
    clip_half_plane,
    outline,
    outline_figures,
    polygon_area,
    polygon_centroid,
    vertical_crossings,
)


@pytest.fixture(scope="module")
def design() -> Design:
    return load_design(None)


def test_shoelace_and_centroid_of_known_shapes() -> None:
    sq = (np.array([1.0, 3.0, 3.0, 1.0]), np.array([0.0, 0.0, 2.0, 2.0]))
    assert polygon_area(*sq) == pytest.approx(4.0)
    a, cx, cy = polygon_centroid(*sq)
    assert (a, cx, cy) == pytest.approx((4.0, 2.0, 1.0))
    # Clockwise order gives the same unsigned area and the same centroid.
    a2, cx2, cy2 = polygon_centroid(sq[0][::-1].copy(), sq[1][::-1].copy())
    assert (a2, cx2, cy2) == pytest.approx((4.0, 2.0, 1.0))


def test_clip_keeps_the_right_half() -> None:
    x = np.array([-2.0, 2.0, 2.0, -2.0])
    y = np.array([0.0, 0.0, 1.0, 1.0])
    hx, hy = clip_half_plane(x, y)
    a, cx, _ = polygon_centroid(hx, hy)
    assert a == pytest.approx(2.0)
    assert cx == pytest.approx(1.0)
    assert hx.min() >= 0.0


def _jacobian_area(design: Design, n: int) -> float:
    """Area as the integral of |det J| of FK over the box: independent of the outline."""
    lo, hi = design.beta_min, design.beta_max
    d = (hi - lo) / n
    c = lo + d * (np.arange(n) + 0.5)
    b1, b2 = np.meshgrid(c, c, indexing="ij")
    e = 1e-6
    p1, m1 = fk(design, b1 + e, b2), fk(design, b1 - e, b2)
    p2, m2 = fk(design, b1, b2 + e), fk(design, b1, b2 - e)
    det = ((p1.x - m1.x) * (p2.y - m2.y) - (p1.y - m1.y) * (p2.x - m2.x)) / (4 * e * e)
    return float(np.abs(det).sum() * d * d)


def test_outline_area_matches_the_jacobian_integral(design: Design) -> None:
    assert outline_figures(design).area == pytest.approx(_jacobian_area(design, 600), rel=2e-4)


def test_outline_is_mirror_symmetric(design: Design) -> None:
    # Swapping beta1 and beta2 mirrors the tip in x, so the region is symmetric about x = 0.
    f = outline_figures(design)
    assert f.x_min == pytest.approx(-f.x_max, rel=1e-9)
    assert f.half_area == pytest.approx(f.area / 2.0, rel=1e-6)


def test_outline_refines_smoothly(design: Design) -> None:
    coarse = outline_figures(design, 256).area
    fine = outline_figures(design, 4096).area
    assert abs(coarse - fine) / fine < 1e-3


def test_reach_is_the_straight_full_tube(design: Design) -> None:
    assert outline_figures(design).reach == pytest.approx(design.tube_length(design.beta_max), rel=1e-9)


def test_pappus_volume_matches_a_shell_integral(design: Design) -> None:
    # Shells: V = sum over the outline's interior of 2 pi x dA, evaluated with the Jacobian sum.
    lo, hi, n = design.beta_min, design.beta_max, 500
    d = (hi - lo) / n
    c = lo + d * (np.arange(n) + 0.5)
    b1, b2 = np.meshgrid(c, c, indexing="ij")
    e = 1e-6
    p1, m1 = fk(design, b1 + e, b2), fk(design, b1 - e, b2)
    p2, m2 = fk(design, b1, b2 + e), fk(design, b1, b2 - e)
    det = np.abs((p1.x - m1.x) * (p2.y - m2.y) - (p1.y - m1.y) * (p2.x - m2.x)) / (4 * e * e)
    x = fk(design, b1, b2).x
    shells = float((2 * math.pi * np.where(x > 0, x, 0.0) * det).sum() * d * d)
    assert outline_figures(design).pappus_volume == pytest.approx(shells, rel=1e-3)


def test_vertical_crossings_find_the_axis_heights(design: Design) -> None:
    x, y = outline(design)
    hit = vertical_crossings(x, y, 0.0)
    assert hit is not None
    lo, hi = hit
    # Straight tubes: x = 0 from the fully folded to the fully deployed length.
    assert lo == pytest.approx(design.tube_length(design.beta_min), rel=1e-3)
    assert hi == pytest.approx(design.tube_length(design.beta_max), rel=1e-6)
    assert vertical_crossings(x, y, 10 * design.tube_length(design.beta_max)) is None


def test_outline_is_exact_only_below_a_full_turn(design: Design) -> None:
    assert outline_figures(design).exact
    # Thin long fingers: Theta_max = m h (S_max - S_min) / r_d beyond 2 pi.
    curly = design.replace(m=40, servos=())
    assert curly.theta_max > 2 * math.pi
    assert not outline_figures(curly).exact
