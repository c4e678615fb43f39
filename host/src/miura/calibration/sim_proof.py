"""The calibration loop end to end on a simulated rig that is not its design (tools/bench/calibration, tests).

1. The rig: the packaged continuum bench built as sim/as_built.seeded(seed) says (m*h and r_d a
   few percent off, zeros a degree or two, tendon stretch, a shifted measuring frame), with seeded
   tip measurement noise; the controller (lockstep) runs the nominal design.
2. A calibration-sweep trial into a run log, the sim tip source measuring.
3. The fit of the run's samples, read back from the log; the calibrated design (the stretch only
   recorded: a controller cannot hold it).
4. Validation on fresh poses (another Latin hypercube): ``move`` to each target through the
   controller's IK and measure, with the nominal design, then pushed the calibrated one, again.

The result holds every figure: the fit, the plant's truth in the fit's terms and each
parameter's distance from it in standard errors, and the RMS tip error before and after.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from miura.calibration import design_file, params, poses, truth, validation
from miura.calibration.fit import FitResult, fit, rms
from miura.calibration.runlog_samples import RunLogReader
from miura.client import Client
from miura.config_sync import push_design
from miura.model.as_built import AsBuilt
from miura.model.design import Design, default_design_text, load_design
from miura.runlog import RunLog
from miura.sim.as_built import seeded
from miura.sim.plant import Imperfections
from miura.sim.world import WorldConfig
from miura.trials.kind import TrialContext, kind
from miura.trials.link import Link
from miura.trials.runner import begin, execute
from miura.trials.tips import SimTip
from miura.transport.inproc import InprocTransport

FloatArray = npt.NDArray[np.float64]
PARAMS = "r_d,zero,pulley,stretch,frame"
NOISE_MM = 0.1
VALIDATION_MARGIN = 0.15  # fresh poses keep clear of the limits, where a changed model could not reach
ONLINE_TIMEOUT_S = 2.0


@dataclass(frozen=True)
class Proof:
    design: Design  # the nominal design the rig was built to
    calibrated: Design
    truth: AsBuilt
    fit: FitResult
    truth_values: FloatArray  # the plant's truth in the fit's parameters
    z: FloatArray  # (fitted - truth) / standard error, per parameter
    sweep_run: int
    targets: FloatArray  # validation targets (N, 2), mm
    before: FloatArray  # measured tips, base frame, nominal design on the controller
    after: FloatArray  # the same with the calibrated design

    @property
    def rms_before(self) -> float:
        return rms(np.hypot(*(self.before - self.targets).T))

    @property
    def rms_after(self) -> float:
        return rms(np.hypot(*(self.after - self.targets).T))

    @property
    def ratio(self) -> float:
        return self.rms_after / self.rms_before


def _wait_online(client: Client) -> None:
    """A reconfigured controller polls its servos afresh; enable once every one answers."""
    client.wait_state(lambda st: all(s.get("online") for s in st.get("servos", [])), timeout=ONLINE_TIMEOUT_S)
    client.clear()
    client.enable()


def run(db: Path, seed: int = 1, sweep_poses: int = 40, validation_poses: int = 30, plist: str = PARAMS,
        noise_mm: float = NOISE_MM, progress: bool = False) -> Proof:
    design = load_design(kind="continuum")
    rig = seeded(design, seed)
    cfg = WorldConfig(rig="continuum", imperfections=Imperfections(noise_mm=noise_mm, seed=seed), seed=seed,
                      as_built=rig)
    inproc = InprocTransport(cfg=cfg)
    client = Client(inproc)
    try:
        client.connect()
        link = Link(client, "sim:continuum", inproc.sim)
        sweep = kind("calibration-sweep")
        sweep_params = sweep.params(argparse.Namespace(poses=sweep_poses, method="lhs", pose_seed=seed,
                                                       margin=poses.MARGIN, seg=None, settle_s=0.1, ms=300), design)
        ctx = TrialContext(link, design, sweep_params, seed=seed, tip=SimTip())
        with RunLog(db) as log:
            run_id = begin(log, sweep, sweep_params, ctx, design_text=default_design_text("continuum"),
                           note=f"sim_proof seed {seed}")
            outcome = execute(log, run_id, sweep, ctx, progress=progress)
        if outcome.status != "done":
            raise RuntimeError(f"the calibration sweep was aborted: {outcome.reason}")
        samples = RunLogReader(db).read(str(run_id))
        names = params.parse(design, plist)
        result = fit(samples, names)
        record = frozenset(design_file.unheld(names))
        calibrated = design_file.calibrated_design(design, result, record)
        fresh = poses.sweep(design, validation_poses, "lhs", seed=seed + 1_000_003, margin=VALIDATION_MARGIN)
        goal = validation.targets(design, fresh)
        tip, sim = SimTip(), inproc.sim
        before = validation.measure_targets(client, tip, 0, goal, result.rig, sim)
        client.disable()
        push_design(client, calibrated)
        _wait_online(client)
        after = validation.measure_targets(client, tip, 0, goal, result.rig, sim)
    finally:
        inproc.close()
    want = np.asarray(truth.truth_values(design, rig, names), dtype=np.float64)
    return Proof(design=design, calibrated=calibrated, truth=rig, fit=result, truth_values=want,
                 z=(result.value - want) / result.se, sweep_run=run_id, targets=goal, before=before, after=after)
