"""Path sampling in the bending plane."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.planning.paths import PathError, arc, arc_through, circle_through, line


def test_line_samples_are_evenly_spaced_on_the_segment() -> None:
    p = line((10.0, 100.0), (40.0, 140.0), 10)
    assert len(p) == 11
    assert (p.x[0], p.y[0], p.x[-1], p.y[-1]) == (10.0, 100.0, 40.0, 140.0)
    steps = np.hypot(np.diff(p.x), np.diff(p.y))
    assert np.allclose(steps, 5.0)
    assert math.isclose(p.length, 50.0)
    assert np.allclose(np.diff(p.s), steps)
    # collinear: the cross product with the direction vanishes
    assert np.allclose((p.x - 10.0) * 40.0 - (p.y - 100.0) * 30.0, 0.0)


def test_arc_samples_lie_on_the_circle_and_run_counterclockwise() -> None:
    p = arc((0.0, 120.0), 30.0, 0.0, 90.0, 9)
    assert np.allclose(np.hypot(p.x, p.y - 120.0), 30.0)
    assert np.allclose(np.degrees(np.arctan2(p.y - 120.0, p.x)), np.linspace(0.0, 90.0, 10))
    assert math.isclose(p.length, 30.0 * math.pi / 2.0)
    back = arc((0.0, 120.0), 30.0, 90.0, 0.0, 9)
    assert np.allclose(back.x, p.x[::-1]) and np.allclose(back.y, p.y[::-1])


@pytest.mark.parametrize(
    "pts",
    [((30.0, 120.0), (0.0, 150.0), (-30.0, 120.0)), ((30.0, 120.0), (0.0, 90.0), (-30.0, 120.0)), ((10.0, 100.0), (30.0, 120.0), (0.0, 150.0))],
)
def test_arc_through_passes_its_three_points(pts: tuple[tuple[float, float], ...]) -> None:
    (cx, cy), r, _, _ = circle_through(*pts)
    for x, y in pts:
        assert math.isclose(math.hypot(x - cx, y - cy), r, rel_tol=1e-12)
    p = arc_through(pts[0], pts[1], pts[2], 400)
    assert math.isclose(p.x[0], pts[0][0], abs_tol=1e-9) and math.isclose(p.y[-1], pts[2][1], abs_tol=1e-9)
    gap = np.min(np.hypot(p.x - pts[1][0], p.y - pts[1][1]))
    assert gap < p.length / 400  # via lies on the sampled arc, not on the other side of the circle


def test_zero_length_paths_are_one_sample() -> None:
    for p in (line((5.0, 100.0), (5.0, 100.0), 20), arc((0.0, 100.0), 0.0, 0.0, 90.0, 20), arc((0.0, 100.0), 10.0, 45.0, 45.0, 5)):
        assert len(p) == 1 and p.length == 0.0
    assert math.isclose(arc((0.0, 100.0), 10.0, 45.0, 45.0, 5).x[0], 10.0 * math.cos(math.radians(45.0)))


def test_bad_paths_are_refused() -> None:
    with pytest.raises(PathError, match="collinear"):
        arc_through((0.0, 100.0), (0.0, 110.0), (0.0, 120.0), 10)
    with pytest.raises(PathError, match="steps"):
        line((0.0, 100.0), (1.0, 100.0), 0)
    with pytest.raises(PathError, match="radius"):
        arc((0.0, 100.0), -1.0, 0.0, 90.0, 10)
    with pytest.raises(PathError, match="finite"):
        line((0.0, math.inf), (1.0, 100.0), 3)
