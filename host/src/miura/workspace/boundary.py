"""The exact outline of a planar workspace, and the areas, centroids and volumes it gives.

The FK map (beta1, beta2) -> (x, y) is one-to-one on the folding box while |Theta| < 2 pi (the
tip's polar angle atan2(x, y) is Theta/2 and its distance grows with s, model.md sections 3 and
4), so the workspace is a region whose boundary is the image of the box's four edges. Beyond
that (a design bending more than a full turn) the image folds over itself and the outline
figures are not exact: ``OutlineFigures.exact`` says which case holds. Tracing those edges
with FK gives a polygon whose shoelace area is an estimate independent of any Monte Carlo run;
the tests and the convergence tables measure the Monte Carlo against it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from miura.model.design import Design
from miura.model.kinematics import fk

F64 = NDArray[np.float64]


def box_edges(design: Design, per_edge: int) -> tuple[F64, F64]:
    """The boundary of [beta_min, beta_max]^2 walked once, counter-clockwise in (beta1, beta2)."""
    if per_edge < 2:
        raise ValueError(f"per_edge must be >= 2, got {per_edge}")
    lo, hi = design.beta_min, design.beta_max
    t = np.linspace(0.0, 1.0, per_edge, endpoint=False)
    up = lo + (hi - lo) * t
    down = hi - (hi - lo) * t
    b1 = np.concatenate([up, np.full(per_edge, hi), down, np.full(per_edge, lo)])
    b2 = np.concatenate([np.full(per_edge, lo), up, np.full(per_edge, hi), down])
    return b1, b2


def outline(design: Design, per_edge: int = 2048) -> tuple[F64, F64]:
    """The workspace boundary in the bending plane as a closed polygon (x, y), last != first."""
    b1, b2 = box_edges(design, per_edge)
    tip = fk(design, b1, b2)
    return np.asarray(tip.x, dtype=np.float64), np.asarray(tip.y, dtype=np.float64)


def polygon_area(x: F64, y: F64) -> float:
    """Shoelace area (unsigned) of a closed polygon."""
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def polygon_centroid(x: F64, y: F64) -> tuple[float, float, float]:
    """(area, cx, cy) of a simple closed polygon; the area is unsigned."""
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    a = 0.5 * float(cross.sum())
    if a == 0.0:
        raise ValueError("degenerate polygon")
    cx = float(((x + xn) * cross).sum()) / (6.0 * a)
    cy = float(((y + yn) * cross).sum()) / (6.0 * a)
    return abs(a), cx, cy


def clip_half_plane(x: F64, y: F64) -> tuple[F64, F64]:
    """The part of a closed polygon with x >= 0 (Sutherland-Hodgman against one line)."""
    xs: list[float] = []
    ys: list[float] = []
    n = len(x)
    for i in range(n):
        x0, y0, x1, y1 = float(x[i]), float(y[i]), float(x[(i + 1) % n]), float(y[(i + 1) % n])
        in0, in1 = x0 >= 0.0, x1 >= 0.0
        if in0:
            xs.append(x0)
            ys.append(y0)
        if in0 != in1:
            t = x0 / (x0 - x1)
            xs.append(0.0)
            ys.append(y0 + t * (y1 - y0))
    return np.array(xs), np.array(ys)


@dataclass(frozen=True)
class OutlineFigures:
    """What the exact outline says about a workspace (lengths mm, areas mm^2, volumes mm^3)."""

    area: float
    half_area: float
    half_centroid_x: float
    pappus_volume: float
    x_min: float
    x_max: float
    y_min: float
    y_max: float
    reach: float
    perimeter: float
    exact: bool


def outline_figures(design: Design, per_edge: int = 2048) -> OutlineFigures:
    """Area, Pappus volume of revolution about the base axis, extent and reach of the outline."""
    x, y = outline(design, per_edge)
    area = polygon_area(x, y)
    hx, hy = clip_half_plane(x, y)
    half_area, cx, _ = polygon_centroid(hx, hy)
    # Pappus: the solid swept by the x >= 0 half about the y axis. The region is symmetric in x
    # (swapping beta1 and beta2 mirrors it), so the other half sweeps the same solid.
    volume = 2.0 * math.pi * cx * half_area
    perimeter = float(np.hypot(np.diff(x, append=x[:1]), np.diff(y, append=y[:1])).sum())
    return OutlineFigures(
        area=area,
        half_area=half_area,
        half_centroid_x=cx,
        pappus_volume=volume,
        x_min=float(x.min()),
        x_max=float(x.max()),
        y_min=float(y.min()),
        y_max=float(y.max()),
        reach=float(np.hypot(x, y).max()),
        perimeter=perimeter,
        exact=design.theta_max < 2.0 * math.pi,
    )


def vertical_crossings(x: F64, y: F64, x0: float) -> tuple[float, float] | None:
    """Lowest and highest y where the closed polygon crosses the line x = x0, or None."""
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    hit = (x - x0) * (xn - x0) <= 0.0
    hit &= x != xn
    if not np.any(hit):
        return None
    t = (x0 - x[hit]) / (xn[hit] - x[hit])
    ys = y[hit] + t * (yn[hit] - y[hit])
    return float(ys.min()), float(ys.max())
