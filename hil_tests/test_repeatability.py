"""The paper's repeatability trial: one actuation held 30 times, the tip measured each time.

The statistics (mean, std, max abs deviation, relative error) go to
build/hil-artifacts/repeatability.json and .csv. The paper's bench stayed under 3 mm in x and
2 mm in y; the simulated rig runs with realistic imperfections (backlash, stretch, settling
error, measurement noise; seeded) so that the trial measures something.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from miura.sim.plant import Imperfections

from rig import Session

RUNS = 30
HOME = (0.0, 180.0)
TARGET = (40.0, 140.0)


def stats(tips: np.ndarray, target: tuple[float, float]) -> dict[str, Any]:
    mean = tips.mean(axis=0)
    dev = np.abs(tips - mean)
    return {
        "runs": int(tips.shape[0]),
        "target_mm": list(target),
        "mean_mm": mean.tolist(),
        "std_mm": tips.std(axis=0, ddof=1).tolist(),
        "max_abs_dev_mm": dev.max(axis=0).tolist(),
        "mean_error_mm": (mean - np.array(target)).tolist(),
        "relative_error": float(np.linalg.norm(mean - np.array(target)) / np.linalg.norm(target)),
    }


def test_repeatability_30_runs(open_rig: Any, artifacts: Path) -> None:
    s: Session = open_rig("continuum", imperfections=Imperfections.realistic(seed=30))
    if not s.rig.measures_tip:
        pytest.skip(f"{s.rig.name} has no tip measurement")
    c = s.client
    c.enable()
    tips = []
    for _ in range(RUNS):
        c.move(0, *HOME, ms=400)
        c.wait_idle(timeout=3.0, poll=0.05)
        c.move(0, *TARGET, ms=400)
        c.wait_idle(timeout=3.0, poll=0.05)
        s.wait(0.1)
        tips.append(s.world.plant.measure_tip(0))
    arr = np.array(tips)
    result = stats(arr, TARGET)
    (artifacts / "repeatability.json").write_text(json.dumps(result, indent=2) + "\n")
    with (artifacts / "repeatability.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "x_mm", "y_mm"])
        for i, (x, y) in enumerate(tips):
            w.writerow([i, f"{x:.4f}", f"{y:.4f}"])
    assert result["max_abs_dev_mm"][0] < 3.0 and result["max_abs_dev_mm"][1] < 2.0, result
    assert 0.0 < result["std_mm"][0]  # the imperfections do scatter the tip
    assert result["relative_error"] < 0.05, result
