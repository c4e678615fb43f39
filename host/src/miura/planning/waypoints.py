"""Folding-angle waypoints of a sampled path: IK of every sample, refusing paths that leave the workspace.

Reachability is checked at the samples and, because the workspace is not convex, also on a finer
resampling of each stretch between two samples (CHECK_REFINE points per stretch), so that a
coarse path cannot cut through a gap between its samples unnoticed. The refusal names the first
failure along the path: the sample index (or the stretch that starts there), the point, and the
limit in the model's IkStatus names, with the model's own explanation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from miura.model.design import Design
from miura.model.kinematics import IkStatus, Unreachable, ik, ik_array
from miura.planning.paths import PathSamples

FloatArray = npt.NDArray[np.float64]

# Extra reachability checks per stretch between samples (linear in x, y: exact for a line path,
# a chord of at most (pi R / steps)^2 / (8 R) away from an arc).
CHECK_REFINE = 8


class PathUnreachable(Unreachable):
    """A path that leaves the workspace; index is the first failing sample (or stretch start).

    An Unreachable, so that whatever handles an unreachable target handles a path too.
    """

    def __init__(self, index: int, count: int, x: float, y: float, limit: str, between: bool, detail: str) -> None:
        where = f"between samples {index} and {index + 1}" if between else f"at sample {index}"
        where += f" (samples 0..{count - 1})"
        super().__init__(
            limit,
            f"path leaves the workspace {where}, at (x, y) = ({x:.6g}, {y:.6g}) mm: "
            f"{detail}",
        )
        self.index = index
        self.count = count
        self.x = x
        self.y = y
        self.limit = limit
        self.between = between


@dataclass(frozen=True)
class Waypoints:
    """Folding angles (rad) of each path sample."""

    beta1: FloatArray
    beta2: FloatArray


def _refuse(design: Design, path: PathSamples, index: int, x: float, y: float, status: int, between: bool) -> PathUnreachable:
    limit = IkStatus(status).name
    try:
        ik(design, x, y)
        detail = "within the boundary tolerance at this point"
    except Unreachable as exc:
        detail = str(exc).removeprefix(f"unreachable ({exc.limit}): ")
    return PathUnreachable(index, len(path), x, y, limit, between, detail)


def _refined(path: PathSamples) -> tuple[FloatArray, FloatArray]:
    """(CHECK_REFINE - 1) interior points of each stretch, row k for the stretch from sample k."""
    u = np.arange(1, CHECK_REFINE) / CHECK_REFINE
    x = path.x[:-1, None] + u * np.diff(path.x)[:, None]
    y = path.y[:-1, None] + u * np.diff(path.y)[:, None]
    return x, y


def solve_path(design: Design, path: PathSamples) -> Waypoints:
    """IK of every sample; raises PathUnreachable at the first point along the path that fails."""
    beta1, beta2, status = ik_array(design, path.x, path.y)
    bad_sample = np.flatnonzero(status)
    first_sample = int(bad_sample[0]) if bad_sample.size else len(path)
    if len(path) > 1:
        rx, ry = _refined(path)
        _, _, rstatus = ik_array(design, rx, ry)
        bad_rows = np.flatnonzero(np.any(rstatus != 0, axis=1))
        # A failing stretch before the first failing sample is the earlier failure along the path.
        if bad_rows.size and int(bad_rows[0]) < first_sample:
            k = int(bad_rows[0])
            j = int(np.flatnonzero(rstatus[k])[0])
            raise _refuse(design, path, k, float(rx[k, j]), float(ry[k, j]), int(rstatus[k, j]), True)
    if bad_sample.size:
        k = first_sample
        raise _refuse(design, path, k, float(path.x[k]), float(path.y[k]), int(status[k]), False)
    return Waypoints(beta1, beta2)
