"""How the workspace changes with fn, fL, fr or bR, one at a time (the paper's Fig. 6).

For each value: the planar area (Monte Carlo occupancy), the volume of the spatial workspace
(the planar occupancy revolved about the base axis), the reach (farthest tip from the base), the
finger length H(beta_max), the heights at which the fingertips can meet on the gripper axis
(NaN when they cannot reach it), and the largest enclosed sphere (cage mode, backbone and tube
half-widths) with the largest sphere the three tips can touch.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

from miura.model.design import Design
from miura.workspace import montecarlo
from miura.workspace.boundary import outline, vertical_crossings
from miura.workspace.enclosure import largest_sphere
from miura.workspace.engine import want_progress
from miura.workspace.variants import current, default_values, with_value

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class Point:
    """Workspace figures of one variant (mm, mm^2, mm^3)."""

    value: float
    area: float
    area_outline: float
    volume: float
    reach: float
    finger_length: float
    r_d: float
    base_radius: float
    pinch_z_low: float
    pinch_z_high: float
    cage_radius: float
    cage_radius_tube: float
    tips_radius: float


@dataclass
class Sweep:
    param: str
    baseline: float
    points: list[Point]
    outlines: list[tuple[F64, F64]]

    def rows(self) -> list[dict[str, float]]:
        return [asdict(p) for p in self.points]


def sweep(
    design: Design,
    param: str,
    values: list[float] | None = None,
    *,
    samples: int = 4_000_000,
    cell: float = 0.5,
    seed: int | None = 0,
    threads: int | None = None,
    progress: bool = False,
    enclosure_resolution: int = 41,
) -> Sweep:
    """Workspace figures of the design with ``param`` set to each of ``values``."""
    base = current(design, param)
    vals = default_values(design, param) if values is None else list(values)
    if not vals:
        raise ValueError("no values to sweep")
    variants = [with_value(design, param, v) for v in vals]  # refuse bad values before any work
    points: list[Point] = []
    outlines: list[tuple[F64, F64]] = []
    for v, d in tqdm(list(zip(vals, variants)), desc=f"sensitivity {param}", disable=not want_progress(not progress)):
        run = montecarlo.planar(d, samples, cell, seed=seed, threads=threads)
        ox, oy = outline(d, 512)
        pinch = vertical_crossings(ox, oy, d.base_radius) or (math.nan, math.nan)
        points.append(
            Point(
                value=float(v),
                area=run.value,
                area_outline=run.reference,
                volume=montecarlo.revolved_volume(run.occ, run.grid),
                reach=run.outline.reach,
                finger_length=d.tube_length(d.beta_max),
                r_d=d.r_d,
                base_radius=d.base_radius,
                pinch_z_low=pinch[0],
                pinch_z_high=pinch[1],
                cage_radius=largest_sphere(d, "cage", 0.0, resolution=enclosure_resolution, levels=3).radius,
                cage_radius_tube=largest_sphere(d, "cage", d.r_d, resolution=enclosure_resolution, levels=3).radius,
                tips_radius=largest_sphere(d, "tips", 0.0, resolution=enclosure_resolution, levels=3).radius,
            )
        )
        outlines.append((d.base_radius - ox, oy))
    return Sweep(param, base, points, outlines)
