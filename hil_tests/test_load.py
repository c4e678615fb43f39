"""The paper's load ladder through the trial library: the container from 115.8 g to 365.8 g in
50 g steps, 10 lifts a step, each held 10 s, judged by the rig's judge (the calibrated payload
model on a simulated rig). The simulated gripper must reproduce the prototype: every lift held up
to 265.8 g, about 85 % at 315.8 g, none at 365.8 g (docs/payload-calibration.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from miura.runlog import RunLog
from miura.trials import session
from miura.trials.kind import kind

from rig import Session
from trial_args import params_for


def test_load_ladder(open_rig: Any, run_db: Path, artifacts: Path) -> None:
    s: Session = open_rig("gripper", obj="prism")
    setup = s.trial_setup(run_db, seed=1, need="judge")
    params = params_for("load", s.design)  # the defaults are the paper's ladder
    assert params["masses_g"] == [115.8, 165.8, 215.8, 265.8, 315.8, 365.8] and params["reps"] == 10
    result = session.start("load", params, setup)
    assert result.outcome.status == "done", result.text
    out = result.summary
    with RunLog(run_db) as log:
        kind("load").plot(params, log.samples(out["run"]), artifacts / f"load-{out['run']}.png")
    rate = {lv["mass_g"]: lv["held"] / lv["reps"] for lv in out["levels"]}
    assert all(rate[m] == 1.0 for m in (115.8, 165.8, 215.8, 265.8)), out["levels"]
    assert 0.6 <= rate[315.8] < 1.0, out["levels"]  # about 85 %: 10 lifts of a binomial, seed 1 gives 7
    assert rate[365.8] == 0.0, out["levels"]
    assert (out["max_always_held_g"], out["failure_g"]) == (265.8, 365.8)
