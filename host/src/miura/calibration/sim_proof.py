"""The calibration loop end to end on a simulated rig that is not its design (tools/bench/calibration, tests).

1. The rig: the packaged continuum bench built as sim/as_built.seeded(seed) says (m*h and r_d a
   few percent off, zeros a degree or two, tendon stretch, a shifted measuring frame), with seeded
   tip measurement noise; the controller (lockstep) runs the nominal design.
2. A calibration-sweep trial into a run log, the sim tip source measuring.
3. The fit of the run's samples, read back from the log; the calibrated design (the stretch only
   recorded: a controller cannot hold it).
4. Validation on fresh poses (another Latin hypercube, ``--via move``: each tip target through the
   controller's own IK), with the nominal design on the controller, then again after pushing the
   calibrated one. Measured tips are taken back into the model's base frame with the fitted
   measuring frame, the same way both times, so the error is the controller's model's alone.

The result holds every figure: the fit, the plant's truth in the fit's terms and each
parameter's distance from it in standard errors, and the RMS tip error before and after.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt

from miura.calibration import design_file, params, poses, truth
from miura.calibration.fit import FitResult, fit, rms
from miura.calibration.runlog_samples import RunLogReader
from miura.client import Client
from miura.config_sync import push_design
from miura.model import as_built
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
VALIDATION_SEED = 1_000_003
ONLINE_TIMEOUT_S = 2.0
MOVE_MS = 300


@dataclass(frozen=True)
class Validation:
    run: int
    target: FloatArray  # (N, 2) mm
    measured: FloatArray  # (N, 2) mm, the model's base frame

    @property
    def rms(self) -> float:
        return rms(np.hypot(*(self.measured - self.target).T))


@dataclass(frozen=True)
class Proof:
    design: Design  # the nominal design the rig was built to
    calibrated: Design
    truth: AsBuilt
    fit: FitResult
    truth_values: FloatArray  # the plant's truth in the fit's parameters
    z: FloatArray  # (fitted - truth) / standard error, per parameter
    sweep_run: int
    before: Validation  # nominal design on the controller
    after: Validation  # calibrated design on the controller

    @property
    def ratio(self) -> float:
        return self.after.rms / self.before.rms


def _wait_online(client: Client) -> None:
    """A reconfigured controller polls its servos afresh; enable once every one answers."""
    client.wait_state(lambda st: all(s.get("online") for s in st.get("servos", [])), timeout=ONLINE_TIMEOUT_S)
    client.clear()
    client.enable()


def _sweep(db: Path, link: Link, design: Design, n: int, seed: int, via: str, margin: float, progress: bool) -> int:
    """One calibration-sweep run on `link` with `design` on its controller; the run id."""
    trial = kind("calibration-sweep")
    p = trial.params(argparse.Namespace(poses=n, method="lhs", pose_seed=seed, margin=margin, seg=None, via=via,
                                        settle_s=0.1, ms=MOVE_MS), design)
    ctx = TrialContext(link, design, p, seed=seed, tip=SimTip())
    text = default_design_text("continuum") if design.name == "prototype-continuum" else design_file.design_toml(design)
    with RunLog(db) as log:
        run_id = begin(log, trial, p, ctx, design_text=text, note=f"sim_proof {via} seed {seed}")
        outcome = execute(log, run_id, trial, ctx, progress=progress)
    if outcome.status != "done":
        raise RuntimeError(f"calibration-sweep run {run_id} was aborted: {outcome.reason}")
    return run_id


def _validation(db: Path, run_id: int, frame: AsBuilt) -> Validation:
    with RunLog(db) as log:
        stored = log.samples(run_id)
    target = np.array([[s.target["x_mm"], s.target["y_mm"]] for s in stored], dtype=np.float64)
    measured = np.array([[s.measured["x_mm"], s.measured["y_mm"]] for s in stored], dtype=np.float64)
    return Validation(run_id, target, as_built.from_measuring_frame(frame, measured))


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
        run_id = _sweep(db, link, design, sweep_poses, seed, "beta", poses.MARGIN, progress)
        samples = RunLogReader(db).read(str(run_id))
        names = params.parse(design, plist)
        result = fit(samples, names)
        calibrated = design_file.calibrated_design(design, result, frozenset(design_file.unheld(names)))
        fresh = seed + VALIDATION_SEED
        before = _sweep(db, link, design, validation_poses, fresh, "move", VALIDATION_MARGIN, progress)
        client.disable()
        push_design(client, calibrated)
        _wait_online(client)
        after = _sweep(db, link, calibrated, validation_poses, fresh, "move", VALIDATION_MARGIN, progress)
    finally:
        inproc.close()
    want = np.asarray(truth.truth_values(design, rig, names), dtype=np.float64)
    return Proof(design=design, calibrated=calibrated, truth=rig, fit=result, truth_values=want,
                 z=(result.value - want) / result.se, sweep_run=run_id,
                 before=_validation(db, before, result.rig), after=_validation(db, after, result.rig))
