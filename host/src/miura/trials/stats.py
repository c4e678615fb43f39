"""The statistics of the paper's experiments, from stored samples only (numpy, vectorized).

One function per quantity; the trial kinds call them, and so does ``miura log show``, through
``miura.trials.summary.summarize``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
WILSON_Z95 = 1.959963984540054  # the 97.5 % quantile of the standard normal


def positioning(measured: FloatArray, theoretical: tuple[float, float]) -> dict[str, Any]:
    """Repeated positioning as the paper reports it (Fig. 8), per axis [x, y]:

    mean, sample std (ddof 1; 0 for one sample), max |measured - theoretical|, relative error
    = that max / |theoretical| in % (None where the theoretical coordinate is 0), and the mean
    offset mean - theoretical."""
    pts = np.asarray(measured, dtype=np.float64).reshape(-1, 2)
    theo = np.asarray(theoretical, dtype=np.float64)
    n = pts.shape[0]
    if n == 0:
        return {"runs": 0, "theoretical_mm": theo.tolist(), "mean_mm": None, "std_mm": None,
                "max_abs_dev_mm": None, "relative_error_pct": None, "mean_offset_mm": None}
    mean = pts.mean(axis=0)
    std = pts.std(axis=0, ddof=1) if n > 1 else np.zeros(2)
    dev = np.abs(pts - theo).max(axis=0)
    rel = [None if t == 0 else float(100.0 * d / abs(t)) for d, t in zip(dev, theo)]
    return {"runs": int(n), "theoretical_mm": theo.tolist(), "mean_mm": mean.tolist(), "std_mm": std.tolist(),
            "max_abs_dev_mm": dev.tolist(), "relative_error_pct": rel, "mean_offset_mm": (mean - theo).tolist()}


def tracking(measured: FloatArray, predicted: FloatArray) -> dict[str, Any]:
    """Per-waypoint error |measured - predicted| (mm), its max and mean, and the per-axis max."""
    m = np.asarray(measured, dtype=np.float64).reshape(-1, 2)
    p = np.asarray(predicted, dtype=np.float64).reshape(-1, 2)
    if m.shape[0] == 0:
        return {"points": 0, "error_mm": [], "max_error_mm": None, "mean_error_mm": None, "max_abs_dev_mm": None}
    err = np.hypot(*(m - p).T)
    return {"points": int(m.shape[0]), "error_mm": err.tolist(), "max_error_mm": float(err.max()),
            "mean_error_mm": float(err.mean()), "max_abs_dev_mm": np.abs(m - p).max(axis=0).tolist()}


def wilson(successes: int, n: int, z: float = WILSON_Z95) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95 % by default); (0, 1) for n = 0."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def ladder(masses_g: FloatArray, held: npt.NDArray[np.bool_]) -> dict[str, Any]:
    """The load ladder: per mass (ascending) reps and held counts, the largest mass held in every
    rep of it and of every lighter mass, the first mass that slipped at least once, and the first
    mass held in no rep (the failure boundary)."""
    m = np.asarray(masses_g, dtype=np.float64)
    h = np.asarray(held, dtype=bool)
    levels_m, inverse = np.unique(np.round(m, 6), return_inverse=True)
    reps = np.bincount(inverse, minlength=levels_m.size)
    held_n = np.bincount(inverse, weights=h.astype(np.float64), minlength=levels_m.size).astype(int)
    levels = [{"mass_g": float(mg), "reps": int(r), "held": int(k), "success_rate": float(k / r)}
              for mg, r, k in zip(levels_m, reps, held_n)]
    all_held = held_n == reps
    broken = np.flatnonzero(~all_held)
    safe = levels_m[: broken[0]] if broken.size else levels_m
    none = np.flatnonzero(held_n == 0)
    return {"levels": levels, "reps": int(h.size), "held": int(h.sum()),
            "max_always_held_g": float(safe[-1]) if safe.size else None,
            "first_slip_g": float(levels_m[broken[0]]) if broken.size else None,
            "failure_g": float(levels_m[none[0]]) if none.size else None}


def success(outcomes: npt.NDArray[np.bool_]) -> dict[str, Any]:
    """Reps, successes, success rate and its 95 % Wilson interval."""
    o = np.asarray(outcomes, dtype=bool)
    n, k = int(o.size), int(o.sum())
    lo, hi = wilson(k, n)
    return {"reps": n, "successes": k, "success_rate": (k / n) if n else None, "wilson95": [lo, hi]}
