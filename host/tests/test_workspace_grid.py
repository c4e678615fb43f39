"""Occupancy grids and the threaded driver (miura.workspace.grid, miura.workspace.engine)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.workspace.engine import Pool, checkpoints, spawn_generators
from miura.workspace.grid import MAX_CELLS, GridError, boundary_cells, grid_around, measure


@pytest.mark.parametrize("dim", [2, 3])
def test_flat_index_matches_per_axis_floor(dim: int) -> None:
    rng = np.random.default_rng(7)
    lo = tuple(float(v) for v in rng.uniform(-50, 0, dim))
    hi = tuple(float(v) for v in rng.uniform(10, 60, dim))
    g = grid_around(lo, hi, 0.7)
    pts = tuple(rng.uniform(lo[a], hi[a], 5000) for a in range(dim))
    out = np.empty(5000, dtype=np.intp)
    g.flat_index_into(pts, np.empty(5000), np.empty(5000), out)
    # The slow way: one floor per axis, then C-order ravel.
    per_axis = [np.floor((pts[a] - g.lo[a]) / g.cell).astype(np.intp) for a in range(dim)]
    want = np.ravel_multi_index(tuple(reversed(per_axis)), g.shape)
    assert np.array_equal(out, want)


def test_grid_covers_extent_with_margin() -> None:
    g = grid_around((-10.2, 3.0), (10.2, 40.1), 0.5, margin=2)
    assert g.lo[0] <= -10.2 - 2 * 0.5 + 1e-12
    assert g.lo[0] + g.shape[1] * g.cell >= 10.2 + 2 * 0.5
    assert g.lo[1] + g.shape[0] * g.cell >= 40.1 + 2 * 0.5
    # Cell edges sit on multiples of the cell, so x = 0 is an edge (revolved volumes rely on it).
    assert math.isclose(g.lo[0] / g.cell, round(g.lo[0] / g.cell))


@pytest.mark.parametrize("cell", [0.0, -1.0, math.nan, math.inf])
def test_bad_cell_is_refused(cell: float) -> None:
    with pytest.raises(GridError):
        grid_around((0.0, 0.0), (1.0, 1.0), cell)


def test_huge_grid_is_refused_before_allocation() -> None:
    side = math.sqrt(MAX_CELLS) * 2.0
    with pytest.raises(GridError, match="coarser"):
        grid_around((0.0, 0.0), (side, side), 1.0)


def test_measure_of_a_filled_rectangle() -> None:
    g = grid_around((0.0, 0.0), (20.0, 10.0), 1.0)
    occ = np.zeros(g.size, dtype=np.uint8)
    img = occ.reshape(g.shape)
    img[3:8, 4:14] = 1  # 5 rows x 10 columns
    m = measure(occ, g)
    assert m.occupied == 50
    # The ring of a 5 x 10 block: 2*10 + 2*(5-2) cells.
    assert m.boundary == boundary_cells(occ, g) == 26
    assert m.raw == 50.0
    assert m.corrected == 50.0 - 13.0


def test_measure_in_3d_counts_every_neighbour() -> None:
    g = grid_around((0.0, 0.0, 0.0), (6.0, 6.0, 6.0), 2.0)
    occ = np.zeros(g.size, dtype=np.uint8)
    occ.reshape(g.shape)[2:5, 2:5, 2:5] = 1  # 3 x 3 x 3 block: only its centre is inner
    m = measure(occ, g)
    assert (m.occupied, m.boundary) == (27, 26)
    assert m.raw == 27 * 8.0


def test_checkpoints_double_and_end_on_total() -> None:
    c = checkpoints(100_000, first=10_000)
    assert c == [10_000, 20_000, 40_000, 80_000, 100_000]
    assert checkpoints(5) == [5]
    with pytest.raises(ValueError):
        checkpoints(0)


class _Counter:
    def __init__(self) -> None:
        self.occ = np.zeros(1, dtype=np.uint8)
        self.calls: list[int] = []

    def step(self, count: int) -> None:
        self.calls.append(count)


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_pool_draws_exactly_the_requested_samples(workers: int) -> None:
    ws = [_Counter() for _ in range(workers)]
    pool = Pool(ws, chunk=1000)
    pool.run(10_001)
    pool.run(2_500)
    assert sum(sum(w.calls) for w in ws) == 12_501 == pool.done
    assert max(max(w.calls) for w in ws) <= 1000


def test_pool_reraises_a_worker_error() -> None:
    class Boom(_Counter):
        def step(self, count: int) -> None:
            raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        Pool([_Counter(), Boom()]).run(10)


def test_spawned_generators_are_independent_and_reproducible() -> None:
    a = [g.random(4) for g in spawn_generators(3, 2)]
    b = [g.random(4) for g in spawn_generators(3, 2)]
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])
    assert not np.array_equal(a[0], a[1])


def test_a_corner_notch_makes_its_diagonal_neighbour_a_boundary_cell() -> None:
    g = grid_around((0.0, 0.0), (6.0, 6.0), 1.0)
    occ = np.zeros(g.size, dtype=np.uint8)
    img = occ.reshape(g.shape)
    img[2:5, 2:5] = 1
    img[2, 2] = 0  # the centre (3, 3) keeps its four face neighbours but loses a diagonal one
    assert boundary_cells(occ, g) == 8
