"""The flat crease pattern of a design (model.md section 1), as line segments in sheet coordinates.

Sheet coordinates: mm, origin at the top-left corner, x to the right (around the tube), y down
(along its axis). The sheet is n units wide and m units tall, W = n (a0 + b0) by H = 2 m h.
Unit (i, j) occupies x in [i w, (i+1) w], y in [2 h j, 2 h (j+1)], w = a0 + b0. Its outer edge
runs along its top (and, mirrored, its bottom, shared with the next row); its centre line lies h
below. In each half the inclined crease joins the point a0 along the outer edge to the point a1
along the centre line, so it rises at alpha from the horizontal; the half is thereby split into
two right-angled trapezoids, (a0 over a1) on the left and (b0 over b1) on the right.

Mountain/valley assignment, seen from the printed side, which is the outside of the tube:

- outer-edge pieces a0: MOUNTAIN (the bellows ridges on the outer polygon, radius r_d);
- centre-line pieces a1: VALLEY (the bellows valleys on the inner polygon, radius r1);
- inclined creases: VALLEY; outer-edge pieces b0: VALLEY; centre-line pieces b1: MOUNTAIN;
- unit edges (x = i w), including the seam where the sheet closes: MOUNTAIN.

Why: the horizontal lines and the inclined creases meet at Miura vertices, with sector angles
(alpha, alpha, pi - alpha, pi - alpha). At such a vertex the two inclined creases fold alike and
the straight line changes kind at the vertex, the piece between the two alpha sectors being the
odd one out (Maekawa: M - V = +-2). At an outer-edge vertex that odd piece is a0, at a centre-line
vertex b1; with the a0 ridge a mountain this fixes every other kind above. The unit edges then
cross the horizontal lines where those change kind (b0|a0, b1|a1), a straight crossing, which
folds only if the unit edge keeps one kind along its length; MOUNTAIN pairs with the inclined
VALLEY into the pleat that tucks the b part under the a part, so that each unit adds
a0 - b0 = e_out to the outer polygon. Every interior vertex satisfies Maekawa's theorem
(checked in the tests).

Cut lines: the sheet's top, bottom and left edges, and the outline of the glue tabs on the right.
The right edge is the seam: the last unit edge, folded (MOUNTAIN) so that the tabs go under the
first unit and are glued there. There is one tab per half-row, so that no tab spans a horizontal
crease and the seam folds with the tube; each is a trapezoid of width ``tab`` chamfered at 45 deg.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

import numpy as np
import numpy.typing as npt

from miura.model.design import Design

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


class LineKind(IntEnum):
    MOUNTAIN = 0
    VALLEY = 1
    CUT = 2


# What each line is, for tests and for anyone post-processing the pattern.
ROLES = ("a0", "b0", "a1", "b1", "inclined", "unit_edge", "seam", "outline", "tab")

# Glue-tab width as a fraction of h: narrow enough that its 45 deg chamfers leave a flat top.
TAB_FRACTION = 0.4


@dataclass(frozen=True)
class CreasePattern:
    """Line segments p -> q (K x 2 each) with their kind and role; sheet size without tabs."""

    width: float
    height: float
    tab: float
    p: FloatArray
    q: FloatArray
    kind: IntArray
    role: tuple[str, ...]

    def select(self, *, kind: LineKind | None = None, role: str | None = None) -> tuple[FloatArray, FloatArray]:
        mask = np.ones(len(self.role), dtype=bool)
        if kind is not None:
            mask &= self.kind == int(kind)
        if role is not None:
            mask &= np.asarray(self.role) == role
        return self.p[mask], self.q[mask]

    @property
    def lengths(self) -> FloatArray:
        return np.asarray(np.hypot(*(self.q - self.p).T))


class _Builder:
    def __init__(self) -> None:
        self.p: list[FloatArray] = []
        self.q: list[FloatArray] = []
        self.kind: list[int] = []
        self.role: list[str] = []

    def add(self, p: FloatArray, q: FloatArray, kind: LineKind, role: str) -> None:
        p2, q2 = np.atleast_2d(p), np.atleast_2d(q)
        self.p.append(p2)
        self.q.append(q2)
        self.kind += [int(kind)] * len(p2)
        self.role += [role] * len(p2)


def _pts(x: npt.ArrayLike, y: npt.ArrayLike) -> FloatArray:
    xx, yy = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
    return np.column_stack([xx.ravel(), yy.ravel()])


def crease_pattern(design: Design, tab: float | None = None) -> CreasePattern:
    """The pattern of ``design``; ``tab`` is the glue-tab width in mm (default TAB_FRACTION h)."""
    c = design.crease
    n, m, h = c.n, c.m, design.h
    w = c.a0 + c.b0
    width, height = n * w, 2.0 * m * h
    tab_w = TAB_FRACTION * h if tab is None else float(tab)
    if not 0.0 < tab_w < h / 2.0:
        raise ValueError(f"glue tab width must lie in (0, h/2) = (0, {h / 2:.6g}) mm, got {tab_w!r}")
    x0 = (np.arange(n) * w)[None, :]  # unit left edges, broadcast against rows below
    b = _Builder()

    y_outer = (np.arange(1, m) * 2.0 * h)[:, None]  # interior outer edges (the ends are cut)
    b.add(_pts(x0, y_outer), _pts(x0 + c.a0, y_outer), LineKind.MOUNTAIN, "a0")
    b.add(_pts(x0 + c.a0, y_outer), _pts(x0 + w, y_outer), LineKind.VALLEY, "b0")
    y_centre = (np.arange(m) * 2.0 * h + h)[:, None]
    b.add(_pts(x0, y_centre), _pts(x0 + c.a1, y_centre), LineKind.VALLEY, "a1")
    b.add(_pts(x0 + c.a1, y_centre), _pts(x0 + w, y_centre), LineKind.MOUNTAIN, "b1")
    # Upper and lower halves of each row: outer edge (a0) to centre line (a1) and back.
    b.add(_pts(x0 + c.a0, y_centre - h), _pts(x0 + c.a1, y_centre), LineKind.VALLEY, "inclined")
    b.add(_pts(x0 + c.a1, y_centre), _pts(x0 + c.a0, y_centre + h), LineKind.VALLEY, "inclined")

    # Unit edges in pieces of one half-row, so that the creases form a graph whose vertices are
    # exactly the points where creases meet (what a fold-simulator or a Maekawa check reads).
    y_half = (np.arange(2 * m) * h)[:, None]
    xe = (np.arange(1, n) * w)[None, :]
    b.add(_pts(xe, y_half), _pts(xe, y_half + h), LineKind.MOUNTAIN, "unit_edge")
    b.add(_pts(np.full(1, width), y_half), _pts(np.full(1, width), y_half + h), LineKind.MOUNTAIN, "seam")

    corners = np.array([[width, 0.0], [0.0, 0.0], [0.0, height], [width, height]])
    b.add(corners[:-1], corners[1:], LineKind.CUT, "outline")
    y0 = y_half.ravel()
    y1 = y0 + h
    xt = np.full_like(y0, width + tab_w)
    xs = np.full_like(y0, width)
    # Corners of each tab in order along its outline, so that its three cut lines are consecutive.
    tab_corners = np.stack([_pts(xs, y0), _pts(xt, y0 + tab_w), _pts(xt, y1 - tab_w), _pts(xs, y1)], axis=1)
    b.add(tab_corners[:, :-1].reshape(-1, 2), tab_corners[:, 1:].reshape(-1, 2), LineKind.CUT, "tab")

    return CreasePattern(
        width=width,
        height=height,
        tab=tab_w,
        p=np.vstack(b.p),
        q=np.vstack(b.q),
        kind=np.asarray(b.kind, dtype=np.int64),
        role=tuple(b.role),
    )
