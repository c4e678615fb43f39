"""Occupancy grids: map points to flat cell indices and turn occupied cells into area or volume.

A grid is axis-aligned with cubic (square) cells of side ``cell`` mm. Points are binned with a
handful of in-place ufuncs into a preallocated float buffer and one integer cast, so that the
Monte Carlo kernels never allocate per chunk.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]
Occ = NDArray[np.uint8]


class GridError(ValueError):
    """A grid that cannot be built (non-positive cell, empty or absurdly large extent)."""


# A uint8 grid per thread: beyond this the grids stop fitting anywhere useful, and a typo in
# --grid (0.001 instead of 1) should be refused instead of swapping the machine to death.
MAX_CELLS = 400_000_000


@dataclass(frozen=True)
class Grid:
    """An axis-aligned grid of ``shape`` cells (C order, last axis = first coordinate).

    ``lo`` is the low corner per coordinate (x, y) or (x, y, z); ``shape`` is (ny, nx) or
    (nz, ny, nx), so that the flat index is ``((iz*ny) + iy)*nx + ix``.
    """

    lo: tuple[float, ...]
    cell: float
    shape: tuple[int, ...]

    @property
    def ndim(self) -> int:
        return len(self.shape)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    @property
    def cell_measure(self) -> float:
        """Area (2-D) or volume (3-D) of one cell, mm^2 or mm^3."""
        return float(self.cell**self.ndim)

    def span(self, axis: int) -> tuple[float, float]:
        """Low and high edge of the grid along coordinate ``axis`` (0 = x, 1 = y, 2 = z)."""
        return self.lo[axis], self.lo[axis] + self.shape[self.ndim - 1 - axis] * self.cell

    def centres(self, axis: int) -> F64:
        """Cell-centre coordinates along coordinate ``axis`` (0 = x, 1 = y, 2 = z)."""
        n = self.shape[self.ndim - 1 - axis]
        return self.lo[axis] + (np.arange(n, dtype=np.float64) + 0.5) * self.cell

    def flat_index_into(
        self,
        coords: tuple[F64, ...],
        fbuf: F64,
        tbuf: F64,
        out: NDArray[np.intp],
    ) -> None:
        """Write the flat cell index of each point into ``out``; no allocation.

        ``coords`` are same-length arrays (x, y[, z]); ``fbuf`` and ``tbuf`` are float scratch of
        that length. Points outside the grid raise IndexError later, at the scatter, rather than
        being clipped onto the edge: the grid is built with a margin, so that is a bug.
        """
        inv = 1.0 / self.cell
        # Accumulate from the slowest axis down, flooring each partial index: the float holds
        # integers far below 2**53, so the sum is exact and a single cast ends it.
        first = True
        for axis in range(self.ndim - 1, -1, -1):
            c = coords[axis]
            target = fbuf if first else tbuf
            np.multiply(c, inv, out=target)
            np.subtract(target, self.lo[axis] * inv, out=target)
            if axis > 0:
                np.floor(target, out=target)
            if not first:
                np.multiply(fbuf, self.shape[self.ndim - 1 - axis], out=fbuf)
                np.add(fbuf, tbuf, out=fbuf)
            first = False
        # Truncation equals floor here: every partial index is non-negative inside the grid.
        np.copyto(out, fbuf, casting="unsafe")


def grid_around(lo: tuple[float, ...], hi: tuple[float, ...], cell: float, margin: int = 2) -> Grid:
    """The grid of side ``cell`` covering the box [lo, hi] with ``margin`` spare cells each side."""
    if not (cell > 0.0 and math.isfinite(cell)):
        raise GridError(f"grid cell must be a positive number of mm, got {cell}")
    if len(lo) != len(hi) or len(lo) not in (2, 3):
        raise GridError("grid needs 2 or 3 coordinates")
    start: list[float] = []
    counts: list[int] = []
    for a, b in zip(lo, hi):
        if not (math.isfinite(a) and math.isfinite(b) and b >= a):
            raise GridError(f"bad grid extent [{a}, {b}]")
        i0 = math.floor(a / cell) - margin
        i1 = math.floor(b / cell) + margin + 1
        start.append(i0 * cell)
        counts.append(i1 - i0)
    shape = tuple(reversed(counts))
    if math.prod(shape) > MAX_CELLS:
        raise GridError(
            f"grid of {cell} mm cells would need {math.prod(shape):,} cells (limit {MAX_CELLS:,}); "
            "use a coarser --grid"
        )
    return Grid(lo=tuple(start), cell=cell, shape=shape)


def boundary_mask(occ: Occ, grid: Grid) -> NDArray[np.bool_]:
    """Occupied cells with at least one empty neighbour, diagonals included (8 or 26 of them).

    Diagonals count because a cell that the boundary crosses at a corner has all its face
    neighbours occupied; with face neighbours only, such cells count as inner and the corrected
    measure keeps a bias of about 0.19 x boundary length x cell (measured); with all neighbours it
    drops to a few hundredths in 2-D.
    """
    full = occ.reshape(grid.shape).astype(bool)
    padded = np.pad(full, 1)
    inner = full.copy()
    for off in itertools.product((-1, 0, 1), repeat=full.ndim):
        if any(off):
            inner &= padded[tuple(slice(1 + o, 1 + o + n) for o, n in zip(off, full.shape))]
    mask: NDArray[np.bool_] = full & ~inner
    return mask


def boundary_cells(occ: Occ, grid: Grid) -> int:
    """How many cells boundary_mask marks."""
    return int(np.count_nonzero(boundary_mask(occ, grid)))


@dataclass(frozen=True)
class Measure:
    """Area (2-D grid) or volume (3-D grid) of an occupancy grid, two ways."""

    occupied: int
    boundary: int
    raw: float
    corrected: float


def measure(occ: Occ, grid: Grid) -> Measure:
    """Occupied measure, raw and edge-corrected.

    The raw figure (occupied cells times cell measure) converges to the region plus a band of
    about half a cell around its boundary (measured: 0.5-0.7 x boundary measure x cell). A boundary
    cell is on average half inside, so the corrected figure counts boundary cells at one half; it is
    the one to compare with exact areas.
    """
    occupied = int(np.count_nonzero(occ))
    edge = boundary_cells(occ, grid)
    cm = grid.cell_measure
    return Measure(occupied, edge, occupied * cm, (occupied - 0.5 * edge) * cm)
