"""Straight lines and circular arcs in a segment's bending plane, sampled in (x, y).

Coordinates are model.md section 3's: x lateral (+x toward side 1), y along the base axis, mm.
Arc angles are measured from +x toward +y, in degrees at this interface; an arc runs from its
start angle to its end angle, counterclockwise when end > start. A path of zero length (the same
point twice, an arc of zero radius or zero sweep) is one sample: nothing to move.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
Point = tuple[float, float]

# Below this length (mm) a path is a single point; far below any servo's resolution.
ZERO_LENGTH_MM = 1e-9


class PathError(ValueError):
    """A path that cannot be built from its arguments (not a workspace question)."""


@dataclass(frozen=True)
class PathSamples:
    """Samples of a path: x, y (mm) and the arc length to each sample (mm)."""

    kind: str
    x: FloatArray
    y: FloatArray
    s: FloatArray

    @property
    def length(self) -> float:
        return float(self.s[-1])

    def __len__(self) -> int:
        return int(self.x.shape[0])


def _check_steps(steps: int) -> None:
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise PathError(f"steps must be an integer >= 1, got {steps!r}")


def _finite(name: str, *values: float) -> None:
    if not all(math.isfinite(v) for v in values):
        raise PathError(f"{name} must be finite, got {values}")


def _point(kind: str, p: Point) -> PathSamples:
    x, y = np.array([float(p[0])]), np.array([float(p[1])])
    return PathSamples(kind, x, y, np.zeros(1))


def line(start: Point, end: Point, steps: int) -> PathSamples:
    """steps + 1 evenly spaced samples from start to end (one sample if they coincide)."""
    _check_steps(steps)
    _finite("line end points", *start, *end)
    length = math.dist(start, end)
    if length <= ZERO_LENGTH_MM:
        return _point("line", start)
    u = np.linspace(0.0, 1.0, steps + 1)
    x = start[0] + u * (end[0] - start[0])
    y = start[1] + u * (end[1] - start[1])
    return PathSamples("line", x, y, u * length)


def arc(center: Point, radius: float, start_deg: float, end_deg: float, steps: int) -> PathSamples:
    """steps + 1 samples evenly spaced in angle on the circle (center, radius)."""
    _check_steps(steps)
    _finite("arc center, radius and angles", *center, radius, start_deg, end_deg)
    if radius < 0.0:
        raise PathError(f"arc radius must be >= 0, got {radius!r} mm")
    sweep = math.radians(end_deg - start_deg)
    phi0 = math.radians(start_deg)
    if radius * abs(sweep) <= ZERO_LENGTH_MM:
        return _point("arc", (center[0] + radius * math.cos(phi0), center[1] + radius * math.sin(phi0)))
    u = np.linspace(0.0, 1.0, steps + 1)
    phi = phi0 + u * sweep
    return PathSamples("arc", center[0] + radius * np.cos(phi), center[1] + radius * np.sin(phi), u * radius * abs(sweep))


def circle_through(start: Point, via: Point, end: Point) -> tuple[Point, float, float, float]:
    """(center, radius, start_deg, end_deg) of the arc from start through via to end.

    The returned angles sweep the way that passes via. Collinear points have no such circle.
    """
    _finite("arc points", *start, *via, *end)
    (ax, ay), (bx, by), (cx, cy) = start, via, end
    det = 2.0 * ((bx - ax) * (cy - ay) - (by - ay) * (cx - ax))
    scale = max(math.dist(start, via), math.dist(via, end), math.dist(start, end))
    if scale <= ZERO_LENGTH_MM or abs(det) <= 1e-12 * scale * scale:
        raise PathError(f"no circle passes through {start}, {via} and {end}: the points are collinear or coincide")
    a2, b2, c2 = ax * ax + ay * ay, bx * bx + by * by, cx * cx + cy * cy
    ux = (a2 * (by - cy) + b2 * (cy - ay) + c2 * (ay - by)) / det
    uy = (a2 * (cx - bx) + b2 * (ax - cx) + c2 * (bx - ax)) / det
    radius = math.hypot(ax - ux, ay - uy)
    ang = [math.degrees(math.atan2(py - uy, px - ux)) for px, py in (start, via, end)]
    ccw_end = ang[0] + (ang[2] - ang[0]) % 360.0
    # det > 0 exactly when start -> via -> end turns counterclockwise.
    end_deg = ccw_end if det > 0.0 else ccw_end - 360.0
    return (ux, uy), radius, ang[0], end_deg


def arc_through(start: Point, via: Point, end: Point, steps: int) -> PathSamples:
    """The arc from start through via to end, sampled like ``arc``."""
    center, radius, a0, a1 = circle_through(start, via, end)
    return arc(center, radius, a0, a1, steps)
