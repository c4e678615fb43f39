"""Where a calibration sweep goes: a spread of poses over the folding range.

A two-servo segment's pose is (beta1, beta2), a finger's its bend Theta. ``grid`` spaces them
evenly (a square grid of ceil(sqrt(N)) per axis for two angles, cut to N), ``lhs`` is a Latin
hypercube (one pose in each of N strata per axis, seeded). Poses keep ``margin`` (a fraction of
the range) from the folding limits, where the tube stops folding and a fit learns nothing.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from miura.model import tendon
from miura.model.design import Design

FloatArray = npt.NDArray[np.float64]
METHODS = ("lhs", "grid")
MARGIN = 0.05


def _unit(method: str, n: int, dims: int, seed: int) -> FloatArray:
    """n points in [0, 1]^dims."""
    if method == "lhs":
        rng = np.random.default_rng(seed)
        cols = [(rng.permutation(n) + rng.uniform(0.0, 1.0, n)) / n for _ in range(dims)]
        return np.stack(cols, axis=1)
    if method == "grid":
        side = math.ceil(n ** (1.0 / dims) - 1e-9)
        axis = (np.arange(side) + 0.5) / side
        mesh = np.stack(np.meshgrid(*([axis] * dims), indexing="ij"), axis=-1).reshape(-1, dims)
        return mesh[np.linspace(0, len(mesh) - 1, n).round().astype(int)] if len(mesh) > n else mesh
    raise ValueError(f"unknown pose method {method!r}; known: {', '.join(METHODS)}")


def sweep(design: Design, n: int, method: str = "lhs", seed: int = 0, margin: float = MARGIN) -> FloatArray:
    """n poses of one segment, rad: (n, 2) folding angles, or (n, 1) bends of a finger."""
    if n < 1:
        raise ValueError(f"a sweep needs at least one pose, got {n}")
    if design.kind == "gripper":
        lo, hi = tendon.finger_bend_range(design)
        dims = 1
    else:
        lo, hi = design.beta_min, design.beta_max
        dims = 2
    pad = margin * (hi - lo)
    return np.asarray(lo + pad + _unit(method, n, dims, seed) * (hi - lo - 2 * pad), dtype=np.float64)
