"""Validation of the model a controller runs: tip targets through the controller's own IK, measured.

Each target is sent as ``move`` (so the controller's configured model, calibrated or not, turns
it into servo angles), and once the controller is idle and the tip has settled, the run's tip
source measures it. Measured tips are taken back into the model's base frame with the fitted
measuring frame (``AsBuilt`` frame_x/frame_y/frame_rot, identity if none was fitted), so the error
is the controller's alone, the same way before and after a calibration.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from miura.client import Client
from miura.model import as_built, kinematics
from miura.model.as_built import AsBuilt
from miura.model.design import Design
from miura.trials.tips import TipRequest, TipSource
from miura.sim.lockstep import LockstepSim

FloatArray = npt.NDArray[np.float64]
MOVE_MS = 400
IDLE_TIMEOUT_S = 20.0


def targets(design: Design, folding: FloatArray) -> FloatArray:
    """Tip targets (N, 2) of poses in folding angles (N, 2) rad, by the design's model."""
    fk = kinematics.fk(design, folding[:, 0], folding[:, 1])
    return np.stack([fk.x, fk.y], axis=1)


def measure_targets(client: Client, tip: TipSource, seg: int, goal: FloatArray, frame: AsBuilt,
                    sim: LockstepSim | None = None, settle_s: float = 0.3, ms: int = MOVE_MS) -> FloatArray:
    """The measured tips (N, 2), in the model's base frame, of `move` to each target."""
    out = np.empty_like(goal)
    for k, (x, y) in enumerate(goal):
        client.move(seg, float(x), float(y), ms=ms)
        client.wait_idle(timeout=IDLE_TIMEOUT_S + ms / 1000.0, poll=0.05)
        if settle_s > 0:
            client.t.wait(settle_s)
        m = tip.measure(TipRequest(seg=seg, predicted=(float(x), float(y)), index=k, status=client.status(), sim=sim))
        out[k] = as_built.from_measuring_frame(frame, np.array([m], dtype=np.float64))[0]
    return out
