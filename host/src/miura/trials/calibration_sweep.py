"""Fit data for ``miura calibrate fit``: a spread of poses across the workspace, the tip measured at each.

Poses are drawn in folding angles (a finger's in its bend) by miura.calibration.poses: a Latin
hypercube (``--method lhs``, default, seeded by ``--pose-seed``) or a grid, ``--poses N`` of
them, spread over the segments (``--seg S`` for one only), each commanded as ``beta`` (``bend``
on a finger) with the run's tip source measuring it. ``--via move`` sends each pose's tip, by
the run's design, as a ``move`` target instead, so that the controller's own IK turns it into
servo angles: run it with fresh poses (another ``--pose-seed``) before and after pushing a
calibrated design, and it validates what the controller runs. The statistics are the error
against the design's model (what a calibration starts from, or what it achieved).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from miura.calibration import poses
from miura.calibration.fit import rms
from miura.model import gripper, kinematics
from miura.model.design import Design
from miura.runlog import Sample
from miura.trials import stats as st
from miura.trials.kind import SampleResult, TrialContext, TrialKind, register
from miura.trials.repeatability import command, measure

MAX_POSES = 100_000
VIA = ("beta", "move")
IDLE_TIMEOUT_S = 20.0


class CalibrationSweep(TrialKind):
    name = "calibration-sweep"
    help = "poses spread over the workspace (grid or Latin hypercube), the tip measured at each: fit data"
    rig = "continuum"
    uses_tip = True

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--poses", type=int, default=40, help="poses to visit (default 40)")
        p.add_argument("--method", choices=poses.METHODS, default="lhs",
                       help="lhs: Latin hypercube in folding angles (default); grid: evenly spaced")
        p.add_argument("--pose-seed", type=int, default=0, help="seed of the Latin hypercube (default 0)")
        p.add_argument("--margin", type=float, default=poses.MARGIN,
                       help=f"fraction of the folding range kept from its limits (default {poses.MARGIN})")
        p.add_argument("--via", choices=VIA, default="beta",
                       help="beta: command folding angles (bend on a finger; default); move: command the tip through "
                            "the controller's IK")
        p.add_argument("--seg", type=int, default=None, help="only this segment / finger (default: all, in turn)")
        p.add_argument("--settle-s", type=float, default=0.3, help="wait after idle before measuring (default 0.3 s)")
        p.add_argument("--ms", type=int, default=400, help="duration of each motion (default 400 ms)")

    def params(self, args: argparse.Namespace, design: Design) -> dict[str, Any]:
        if not 1 <= args.poses <= MAX_POSES:
            raise ValueError(f"--poses must be 1..{MAX_POSES}")
        if not (math.isfinite(args.margin) and 0.0 <= args.margin < 0.5):
            raise ValueError("--margin must be in [0, 0.5)")
        if args.seg is not None and not 0 <= args.seg < design.segments:
            raise ValueError(f"--seg {args.seg}: design {design.name!r} has segments 0..{design.segments - 1}")
        if not (math.isfinite(args.settle_s) and 0 <= args.settle_s <= 600) or not 1 <= args.ms <= 60_000:
            raise ValueError("--settle-s must be 0..600 s and --ms 1..60000")
        if args.via == "move" and design.kind == "gripper":
            raise ValueError("--via move needs a continuum design: a one-servo finger is commanded by its bend")
        segs = [args.seg] if args.seg is not None else list(range(design.segments))
        pts = poses.sweep(design, args.poses, args.method, seed=args.pose_seed, margin=args.margin)
        finger = design.kind == "gripper"
        seg_of, betas, bends, predicted = [], [], [], []
        for k, p in enumerate(pts):
            if finger:
                b1, b2 = gripper.finger_bend_pose(design, float(p[0]))
                bends.append(math.degrees(float(p[0])))
            else:
                b1, b2 = float(p[0]), float(p[1])
            tip = kinematics.fk(design, b1, b2)
            seg_of.append(segs[k % len(segs)])
            betas.append([math.degrees(b1), math.degrees(b2)])
            predicted.append([float(tip.x), float(tip.y)])
        return {"poses": args.poses, "method": args.method, "via": args.via, "pose_seed": args.pose_seed,
                "margin": args.margin,
                "segs": seg_of, "beta_deg": betas, "bend_deg": bends if finger else None,
                "predicted_mm": predicted, "settle_s": args.settle_s, "ms": args.ms}

    def count(self, params: dict[str, Any]) -> int:
        return int(params["poses"])

    def sample(self, ctx: TrialContext, index: int) -> SampleResult:
        p = ctx.params
        seg, beta = int(p["segs"][index]), p["beta_deg"][index]
        target: dict[str, Any] = {"seg": seg, "beta_deg": beta}
        pred = (float(p["predicted_mm"][index][0]), float(p["predicted_mm"][index][1]))
        if p.get("via") == "move":
            ctx.link.client.move(seg, pred[0], pred[1], ms=p["ms"])
            ctx.link.client.wait_settled(timeout=IDLE_TIMEOUT_S + p["ms"] / 1000.0, poll=0.05)
            target["via"] = "move"
        elif p["bend_deg"] is not None:
            bend = float(p["bend_deg"][index])
            command(ctx, "bend", seg, [bend], beta, p["ms"])
            target["bend_deg"] = bend
        else:
            command(ctx, "beta", seg, beta, beta, p["ms"])
        (x, y), status = measure(ctx, seg, pred, index, p["settle_s"])
        return SampleResult({**target, "x_mm": pred[0], "y_mm": pred[1]}, {"x_mm": x, "y_mm": y}, status)

    def stats(self, params: dict[str, Any], samples: list[Sample]) -> dict[str, Any]:
        m = np.array([[s.measured["x_mm"], s.measured["y_mm"]] for s in samples], dtype=np.float64).reshape(-1, 2)
        p = np.array([[s.target["x_mm"], s.target["y_mm"]] for s in samples], dtype=np.float64).reshape(-1, 2)
        out = st.tracking(m, p)
        err = np.asarray(out["error_mm"], dtype=np.float64)
        out["rms_error_mm"] = rms(err) if err.size else None
        return out

    def text(self, params: dict[str, Any], stats: dict[str, Any]) -> str:
        if not stats["points"]:
            return "calibration-sweep: no samples"
        return "\n".join([
            f"calibration-sweep: {stats['points']} of {params['poses']} poses ({params['method']}, "
            f"via {params.get('via', 'beta')}) measured",
            f"  tip against the design's model: RMS {stats['rms_error_mm']:.3f} mm, max {stats['max_error_mm']:.3f} mm",
            "  fit the model to it: miura calibrate fit RUN [--params LIST] [--out DESIGN.toml]",
        ])

    def plot(self, params: dict[str, Any], samples: list[Sample], out: Path) -> None:
        from miura.calibration.plots import sweep_figure

        m = np.array([[s.measured["x_mm"], s.measured["y_mm"]] for s in samples], dtype=np.float64).reshape(-1, 2)
        p = np.array([[s.target["x_mm"], s.target["y_mm"]] for s in samples], dtype=np.float64).reshape(-1, 2)
        sweep_figure(p, m, out)


register(CalibrationSweep())
