"""Per-thread Monte Carlo workers: draw folding angles, map them with FK, bin the tips.

Every buffer is allocated once per worker; a step only slices views of them. The FK is
miura.model.kinematics.fk_xy_into, the allocation-free form of the model's FK.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from miura.model.design import Design
from miura.model.gripper import finger_tip_in_gripper
from miura.model.kinematics import FK_SCRATCH_ROWS, fk_xy_into
from miura.workspace.grid import Grid

F64 = NDArray[np.float64]


class _Base:
    """Buffers shared by all kernels: the two folding angles, the tip and the binning scratch."""

    def __init__(self, design: Design, grid: Grid, rng: np.random.Generator, chunk: int) -> None:
        self.design = design
        self.grid = grid
        self.rng = rng
        self.lo = design.beta_min
        self.span = design.beta_max - design.beta_min
        self.b1 = np.empty(chunk)
        self.b2 = np.empty(chunk)
        self.x = np.empty(chunk)
        self.y = np.empty(chunk)
        self.fk_scratch = np.empty((FK_SCRATCH_ROWS, chunk))
        # The binning scratch reuses the folding-angle buffers, dead once FK has run: fewer
        # buffers, more of them in cache.
        self.f = self.b1
        self.t = self.b2
        self.idx = np.empty(chunk, dtype=np.intp)
        self.occ = np.zeros(grid.size, dtype=np.uint8)

    def _tips(self, n: int) -> tuple[F64, F64]:
        """Draw n poses uniformly on the folding box and put their tips in x[:n], y[:n]."""
        b1, b2, x, y = self.b1[:n], self.b2[:n], self.x[:n], self.y[:n]
        self.rng.random(out=b1)
        self.rng.random(out=b2)
        np.multiply(b1, self.span, out=b1)
        np.add(b1, self.lo, out=b1)
        np.multiply(b2, self.span, out=b2)
        np.add(b2, self.lo, out=b2)
        fk_xy_into(self.design, b1, b2, x, y, self.fk_scratch[:, :n])
        return x, y


class PlanarWorker(_Base):
    """Bins tips in the bending plane (x lateral, y axial)."""

    def step(self, count: int) -> None:
        x, y = self._tips(count)
        idx = self.idx[:count]
        self.grid.flat_index_into((x, y), self.f[:count], self.t[:count], idx)
        self.occ[idx] = 1


class SpatialWorker(_Base):
    """Sweeps each tip's bending plane to a uniform azimuth phi and bins it in 3-D.

    The base axis is z here: the tip is (x cos phi, x sin phi, y).
    """

    def __init__(self, design: Design, grid: Grid, rng: np.random.Generator, chunk: int) -> None:
        super().__init__(design, grid, rng, chunk)
        # After FK only x and y are live: phi and its sine/cosine go to the FK scratch rows, the
        # swept tip to the folding-angle buffers, and the binning scratch back to the FK rows.
        self.phi = self.fk_scratch[0]
        self.trig = self.fk_scratch[1]
        self.px = self.b1
        self.py = self.b2
        self.f = self.fk_scratch[0]
        self.t = self.fk_scratch[1]

    def step(self, count: int) -> None:
        x, y = self._tips(count)
        phi, trig, px, py = self.phi[:count], self.trig[:count], self.px[:count], self.py[:count]
        self.rng.random(out=phi)
        np.multiply(phi, 2.0 * np.pi, out=phi)
        np.cos(phi, out=trig)
        np.multiply(x, trig, out=px)
        np.sin(phi, out=trig)
        np.multiply(x, trig, out=py)
        idx = self.idx[:count]
        self.grid.flat_index_into((px, py, y), self.f[:count], self.t[:count], idx)
        self.occ[idx] = 1


class GripperWorker(_Base):
    """Maps each pose to all three fingertips in the gripper frame and bins each in its plane.

    Finger j's plane is spanned by its radial unit vector e_j (towards its base point) and the
    gripper axis; the grid holds the three planes one after another (coordinates rho = tip . e_j
    and z). finger_tip_in_gripper allocates its results per chunk: the gripper run is slower for
    it, which keeps the finger-frame formula in miura.model.gripper alone.
    """

    def __init__(
        self, design: Design, grid: Grid, rng: np.random.Generator, chunk: int, radial: list[tuple[float, float]]
    ) -> None:
        super().__init__(design, grid, rng, chunk)
        self.radial = radial
        self.rho = np.empty(chunk)
        self.occ = np.zeros(grid.size * len(radial), dtype=np.uint8)

    def step(self, count: int) -> None:
        x, y = self._tips(count)
        idx = self.idx[:count]
        rho = self.rho[:count]
        for j, (ex, ey) in enumerate(self.radial):
            gx, gy, gz = finger_tip_in_gripper(self.design, j, x, y)
            np.multiply(gx, ex, out=rho)
            rho += np.multiply(gy, ey)
            self.grid.flat_index_into((rho, np.asarray(gz)), self.f[:count], self.t[:count], idx)
            np.add(idx, j * self.grid.size, out=idx)
            self.occ[idx] = 1
