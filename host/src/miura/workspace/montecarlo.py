"""Monte Carlo workspaces (model.md section 7): planar, spatial and gripper, with convergence.

Each run samples the folding box [beta_min, beta_max]^2 uniformly (and, for the spatial
workspace, the bending plane's azimuth phi uniformly in [0, 2 pi)), maps the samples with the
model's FK and marks the grid cells they land in. The reachable area (volume) is the occupied
measure, edge-corrected (see grid.measure). A run grows its sample through a list of
checkpoints and measures the grid at each, so the convergence table costs one run, not many.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from miura.model.design import Design
from miura.model.gripper import finger_azimuths, finger_rho, finger_tip_in_gripper
from miura.model.kinematics import fk_xy_into
from miura.workspace.boundary import OutlineFigures, outline_figures
from miura.workspace.engine import CHUNK, Pool, Worker, checkpoints, default_threads, progress_bar, spawn_generators
from miura.workspace.grid import Grid, Measure, boundary_mask, grid_around, measure
from miura.workspace.kernels import GripperWorker, PlanarWorker, SpatialWorker

Occ = NDArray[np.uint8]


@dataclass(frozen=True)
class Step:
    """The estimate after ``samples`` samples."""

    samples: int
    value: float
    raw: float
    seconds: float


@dataclass
class Run:
    """A finished run: final occupancy, its grid, the convergence steps and the exact reference."""

    kind: str
    grid: Grid
    occ: Occ
    steps: list[Step]
    reference: float
    outline: OutlineFigures
    threads: int
    seconds: float
    extra: dict[str, object] = field(default_factory=dict)

    @property
    def samples(self) -> int:
        return self.steps[-1].samples

    @property
    def value(self) -> float:
        return self.steps[-1].value

    @property
    def rel_error(self) -> float:
        return (self.value - self.reference) / self.reference

    def table(self) -> list[dict[str, float]]:
        """Convergence rows: estimate, change against the previous row, error against the reference."""
        rows = []
        prev: float | None = None
        for st in self.steps:
            rows.append(
                {
                    "samples": st.samples,
                    "value": st.value,
                    "raw": st.raw,
                    "rel_change": math.nan if prev is None else abs(st.value - prev) / prev,
                    "rel_error": (st.value - self.reference) / self.reference,
                    "seconds": st.seconds,
                }
            )
            prev = st.value
        return rows


def _drive(
    pool: Pool,
    samples: int,
    convergence: bool,
    progress: bool,
    desc: str,
    measure_fn: Callable[[Occ], Measure],
) -> tuple[list[Step], Occ, float]:
    marks = checkpoints(samples) if convergence else [samples]
    bar = progress_bar(samples, desc, progress)
    steps: list[Step] = []
    t0 = time.perf_counter()
    try:
        for mark in marks:
            pool.run(mark - pool.done, None if bar is None else bar.update)
            occ = pool.union()
            m = measure_fn(occ)
            steps.append(Step(mark, m.corrected, m.raw, time.perf_counter() - t0))
    finally:
        if bar is not None:
            bar.close()
    return steps, occ, time.perf_counter() - t0


def _check(samples: int, cell: float) -> None:
    if samples < 1:
        raise ValueError(f"--samples must be >= 1, got {samples}")
    if not (cell > 0.0 and math.isfinite(cell)):
        raise ValueError(f"--grid must be a positive cell size in mm, got {cell}")


def _pool(make: Callable[[np.random.Generator], Worker], seed: int | None, threads: int | None, chunk: int) -> tuple[Pool, int]:
    """One worker per thread (``threads`` or the default), each on its own spawned generator."""
    k = threads or default_threads()
    return Pool([make(g) for g in spawn_generators(seed, k)], chunk), k


def planar(
    design: Design,
    samples: int = 10_000_000,
    cell: float = 0.5,
    *,
    seed: int | None = 0,
    threads: int | None = None,
    convergence: bool = False,
    progress: bool = False,
    chunk: int = CHUNK,
) -> Run:
    """Area (mm^2) of the planar workspace of one segment by grid occupancy."""
    _check(samples, cell)
    ref = outline_figures(design)
    grid = grid_around((ref.x_min, ref.y_min), (ref.x_max, ref.y_max), cell)
    pool, k = _pool(lambda g: PlanarWorker(design, grid, g, chunk), seed, threads, chunk)
    steps, occ, secs = _drive(pool, samples, convergence, progress, "planar", lambda o: measure(o, grid))
    return Run("planar", grid, occ, steps, ref.area, ref, k, secs)


def revolved_volume(occ: Occ, grid: Grid) -> float:
    """Volume (mm^3) swept by the occupied planar cells with x > 0 about the y axis.

    A cheap stand-in for a spatial run where only the figure is wanted (sensitivity sweeps):
    each cell contributes 2 pi x_c dA, boundary cells at one half as in measure().
    """
    full = occ.reshape(grid.shape).astype(np.float64)
    full -= 0.5 * boundary_mask(occ, grid)
    xc = grid.centres(0)
    ring = np.where(xc > 0.0, 2.0 * np.pi * xc, 0.0)
    return float((full.sum(axis=0) * ring).sum() * grid.cell**2)


def spatial(
    design: Design,
    samples: int = 50_000_000,
    cell: float = 2.0,
    *,
    seed: int | None = 0,
    threads: int | None = None,
    convergence: bool = False,
    progress: bool = False,
    chunk: int = CHUNK,
) -> Run:
    """Volume (mm^3) of the spatial workspace (bending plane swept through phi) by voxel occupancy."""
    _check(samples, cell)
    ref = outline_figures(design)
    r = max(abs(ref.x_min), abs(ref.x_max))
    grid = grid_around((-r, -r, ref.y_min), (r, r, ref.y_max), cell)
    pool, k = _pool(lambda g: SpatialWorker(design, grid, g, chunk), seed, threads, chunk)
    steps, occ, secs = _drive(pool, samples, convergence, progress, "spatial", lambda o: measure(o, grid))
    return Run("spatial", grid, occ, steps, ref.pappus_volume, ref, k, secs)


def gripper(
    design: Design,
    samples: int = 10_000_000,
    cell: float = 0.5,
    *,
    seed: int | None = 0,
    threads: int | None = None,
    convergence: bool = False,
    progress: bool = False,
    chunk: int = CHUNK,
) -> Run:
    """The three fingertips' workspaces in the gripper frame, each binned in its radial plane.

    The value is the total area of the three tip sets (mm^2); ``extra["finger_areas"]`` has each.
    A plane's coordinates are rho (distance from the axis along the finger's azimuth; negative
    once the tip has crossed the axis) and z (height above the base).
    """
    _check(samples, cell)
    ref = outline_figures(design)
    grid = grid_around((finger_rho(design, ref.x_max), ref.y_min), (finger_rho(design, ref.x_min), ref.y_max), cell)
    radial = [(math.cos(p), math.sin(p)) for p in finger_azimuths(design)]
    nf = len(radial)
    pool, k = _pool(lambda g: GripperWorker(design, grid, g, chunk, radial), seed, threads, chunk)

    def total(o: Occ) -> Measure:
        parts = [measure(o[j * grid.size : (j + 1) * grid.size], grid) for j in range(nf)]
        return Measure(
            sum(p.occupied for p in parts),
            sum(p.boundary for p in parts),
            sum(p.raw for p in parts),
            sum(p.corrected for p in parts),
        )

    steps, occ, secs = _drive(pool, samples, convergence, progress, "gripper", total)
    areas = [measure(occ[j * grid.size : (j + 1) * grid.size], grid).corrected for j in range(nf)]
    run = Run("gripper", grid, occ, steps, nf * ref.area, ref, k, secs)
    run.extra["finger_areas"] = areas
    return run


def sample_tips(design: Design, n: int, seed: int | None = 0) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """n planar tips of uniform poses on the folding box (for point clouds, not for measures)."""
    rng = np.random.default_rng(seed)
    b = design.beta_min + (design.beta_max - design.beta_min) * rng.random((2, n))
    x = np.empty(n)
    y = np.empty(n)
    fk_xy_into(design, b[0], b[1], x, y)
    return x, y


def gripper_tips(design: Design, n: int, seed: int | None = 0) -> NDArray[np.float64]:
    """Tips of n uniform poses for every finger in the gripper frame, shape (fingers, n, 3)."""
    x, y = sample_tips(design, n, seed)
    out = np.empty((design.segments, n, 3))
    for j in range(design.segments):
        gx, gy, gz = finger_tip_in_gripper(design, j, x, y)
        out[j, :, 0], out[j, :, 1], out[j, :, 2] = gx, gy, gz
    return out
