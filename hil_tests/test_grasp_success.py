"""Grasp success through the trial library (the paper's 20 grasps of an irregular simulant):
success = every finger in contact at hold and the object still held after the hold."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from miura.trials import session

from rig import Session
from trial_args import params_for


def test_grasp_success_rate(open_rig: Any, run_db: Path) -> None:
    s: Session = open_rig("gripper", obj="irregular")
    setup = s.trial_setup(run_db, seed=2, need="judge")
    params = params_for("grasp", s.design, "--object", "irregular", "--reps", "20", "--hold-s", "3")
    result = session.start("grasp", params, setup)
    assert result.outcome.status == "done", result.text
    out = result.summary
    assert out["reps"] == 20 and 0 <= out["successes"] <= 20
    lo, hi = out["wilson95"]
    assert lo <= out["success_rate"] <= hi
    # The simulant weighs 50 g, far below the grip's capacity: the model holds it every time.
    if setup.judge == "sim":
        assert out["successes"] == 20, out
