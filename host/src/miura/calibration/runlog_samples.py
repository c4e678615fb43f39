"""Fit data from the run log (miura.runlog): the SampleReader of logged trials.

Any tip trial serves (calibration-sweep, repeatability, line): each sample's ``target`` holds
the commanded folding angles [beta1, beta2] in deg (``beta_deg``, or ``command`` as repeatability
logs them), a finger's bend ``bend_deg`` (else recovered from the angles), and its ``seg`` (else
the run's parameters say it); ``measured`` holds ``x_mm`` and ``y_mm``.
The design is the run's own (``design_text``), the one the controller ran. A run whose tips are
the controller's own estimate (tip source ``status``) measured nothing and is refused.
"""

from __future__ import annotations

import math
import tomllib
from decimal import Decimal
from pathlib import Path

import numpy as np

from miura.calibration.samples import SampleError, Samples, servo_angles
from miura.model import kinematics
from miura.model.design import design_from_dict
from miura.runlog import RunLog, RunLogError, SchemaTooNew


class RunLogReader:
    """Reads runs by id from a run log file."""

    def __init__(self, db: str | Path) -> None:
        if not Path(db).exists():
            raise SampleError(f"no run log at {db}")
        self.db = Path(db)

    def read(self, run: str) -> Samples:
        try:
            run_id = int(run)
        except ValueError:
            raise SampleError(f"run {run!r}: a run is given by its id in the run log") from None
        try:
            with RunLog(self.db) as log:
                row = log.run(run_id)
                stored = log.samples(run_id)
        except (RunLogError, SchemaTooNew) as exc:  # the run log names the missing run or its version
            raise SampleError(f"run {run_id}: {exc}") from exc
        if row.tip_source == "status":
            raise SampleError(f"run {run_id} ({row.kind}) took its tips from the controller's own estimate: "
                              "nothing was measured, there is nothing to calibrate against")
        if not row.design_text:
            raise SampleError(f"run {run_id} ({row.kind}) did not log its design")
        design = design_from_dict(tomllib.loads(row.design_text, parse_float=Decimal))
        seg, q, tip = [], [], []
        for s in stored:
            cmd, meas = s.target.get("beta_deg", s.target.get("command")), s.measured
            if not isinstance(cmd, list) or len(cmd) != 2 or "x_mm" not in meas or "y_mm" not in meas:
                continue
            j = int(s.target.get("seg", row.params.get("seg", 0)))
            b1, b2 = math.radians(float(cmd[0])), math.radians(float(cmd[1]))
            if design.kind == "gripper":
                bend = s.target.get("bend_deg")
                theta = math.radians(float(bend)) if bend is not None else float(kinematics.arc(design, b1, b2)[1])
                q.append(servo_angles(design, j, theta=theta))
            else:
                q.append(servo_angles(design, j, beta=(b1, b2)))
            seg.append(j)
            tip.append((float(meas["x_mm"]), float(meas["y_mm"])))
        if not seg:
            raise SampleError(f"run {run_id} ({row.kind}) has no samples with a commanded pose and a measured tip")
        return Samples(design, np.asarray(seg, dtype=np.int64), np.asarray(q, dtype=np.float64),
                       np.asarray(tip, dtype=np.float64), (str(run_id),))
