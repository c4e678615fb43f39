"""The paper's repeatability trial through the trial library (miura.trials): one actuation held
30 times, the tip measured each time by the rig's tip source (the simulator's measured tip on a
simulated rig, with realistic seeded imperfections; the rig file's `tip` on hardware). The run
goes to the session's run log and its Fig. 8b plot beside it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from miura.runlog import RunLog
from miura.sim.plant import Imperfections
from miura.trials import session
from miura.trials.kind import kind

from rig import Session
from trial_args import params_for

RUNS = 30


def test_repeatability_30_runs(open_rig: Any, run_db: Path, artifacts: Path) -> None:
    s: Session = open_rig("continuum", imperfections=Imperfections.realistic(seed=30))
    setup = s.trial_setup(run_db, seed=30)
    params = params_for("repeatability", s.design, "--runs", str(RUNS))
    result = session.start("repeatability", params, setup)
    assert result.outcome.status == "done", result.text
    out = result.summary
    assert out["runs"] == RUNS and out["samples"] == RUNS
    with RunLog(run_db) as log:
        kind("repeatability").plot(params, log.samples(out["run"]), artifacts / f"repeatability-{out['run']}.png")
    # The paper's bench: max deviation under 3 mm in x and 2 mm in y (relative 5.8 % and 2.3 %).
    assert out["max_abs_dev_mm"][0] < 3.0 and out["max_abs_dev_mm"][1] < 2.0, out
    assert out["relative_error_pct"][0] < 5.8 and out["relative_error_pct"][1] < 2.3, out
    if setup.tip == "sim":
        assert out["std_mm"][0] > 0.0  # the imperfections do scatter the tip
