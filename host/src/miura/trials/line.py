"""The straight-line positioning test (the paper's Table 3): waypoints evenly spaced on a line,
each converted to folding angles by the host's IK, played as ``beta``, the tip measured at each
with the run's tip source, and the error against the model's prediction per waypoint.

The paper does not list its line's end points; the default is the demo's line (-50, 150) ->
(50, 150) mm on the continuum bench, 11 points (``--from X Y --to X Y --points N``).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from miura.model import kinematics
from miura.model.design import Design
from miura.runlog import Sample
from miura.trials import stats as st
from miura.trials.kind import SampleResult, TrialContext, TrialKind, register
from miura.trials.repeatability import command, measure

DEFAULT_FROM = (-50.0, 150.0)
DEFAULT_TO = (50.0, 150.0)


class Line(TrialKind):
    name = "line"
    help = "straight-line positioning: measured error per waypoint"
    rig = "continuum"
    uses_tip = True

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--from", dest="start", type=float, nargs=2, metavar=("X", "Y"), default=list(DEFAULT_FROM),
                       help=f"line start, mm (default {DEFAULT_FROM[0]:g} {DEFAULT_FROM[1]:g})")
        p.add_argument("--to", dest="end", type=float, nargs=2, metavar=("X", "Y"), default=list(DEFAULT_TO),
                       help=f"line end, mm (default {DEFAULT_TO[0]:g} {DEFAULT_TO[1]:g})")
        p.add_argument("--points", type=int, default=11, help="waypoints including both ends (default 11)")
        p.add_argument("--seg", type=int, default=0, help="segment (default 0)")
        p.add_argument("--settle-s", type=float, default=0.5, help="wait after idle before measuring (default 0.5 s)")
        p.add_argument("--ms", type=int, default=400, help="duration of each step (default 400 ms)")

    def params(self, args: argparse.Namespace, design: Design) -> dict[str, Any]:
        if design.kind == "gripper":
            raise ValueError("the line trial needs a continuum design (x/y targets)")
        if not 2 <= args.points <= 10_000:
            raise ValueError("--points must be 2..10000")
        if not 0 <= args.seg < design.segments:
            raise ValueError(f"--seg {args.seg}: design {design.name!r} has segments 0..{design.segments - 1}")
        if not (math.isfinite(args.settle_s) and 0 <= args.settle_s <= 600) or not 1 <= args.ms <= 60_000:
            raise ValueError("--settle-s must be 0..600 s and --ms 1..60000")
        s = np.linspace(0.0, 1.0, args.points)
        a, b = np.array(args.start, dtype=float), np.array(args.end, dtype=float)
        pts = a + s[:, None] * (b - a)
        betas, predicted = [], []
        for x, y in pts:
            b1, b2 = kinematics.ik(design, float(x), float(y))  # Unreachable names the waypoint's limit
            tip = kinematics.fk(design, b1, b2)
            betas.append([math.degrees(b1), math.degrees(b2)])
            predicted.append([float(tip.x), float(tip.y)])
        return {"from": list(args.start), "to": list(args.end), "points": args.points, "seg": args.seg,
                "waypoints_mm": pts.tolist(), "beta_deg": betas, "predicted_mm": predicted,
                "settle_s": args.settle_s, "ms": args.ms}

    def count(self, params: dict[str, Any]) -> int:
        return int(params["points"])

    def sample(self, ctx: TrialContext, index: int) -> SampleResult:
        p = ctx.params
        beta = p["beta_deg"][index]
        command(ctx, "beta", p["seg"], beta, beta, p["ms"])
        pred = (float(p["predicted_mm"][index][0]), float(p["predicted_mm"][index][1]))
        (x, y), status = measure(ctx, p["seg"], pred, index, p["settle_s"])
        return SampleResult({"x_mm": pred[0], "y_mm": pred[1], "beta_deg": beta}, {"x_mm": x, "y_mm": y}, status)

    def stats(self, params: dict[str, Any], samples: list[Sample]) -> dict[str, Any]:
        m = np.array([[s.measured["x_mm"], s.measured["y_mm"]] for s in samples], dtype=np.float64).reshape(-1, 2)
        p = np.array([[s.target["x_mm"], s.target["y_mm"]] for s in samples], dtype=np.float64).reshape(-1, 2)
        return st.tracking(m, p)

    def text(self, params: dict[str, Any], stats: dict[str, Any]) -> str:
        if not stats["points"]:
            return "line: no samples"
        lines = [f"line ({params['from'][0]:g}, {params['from'][1]:g}) -> ({params['to'][0]:g}, {params['to'][1]:g}) mm, "
                 f"{stats['points']} of {params['points']} waypoints measured"]
        lines += [f"  {i:3d}  error {e:.3f} mm" for i, e in enumerate(stats["error_mm"])]
        lines.append(f"  max error {stats['max_error_mm']:.3f} mm, mean {stats['mean_error_mm']:.3f} mm")
        return "\n".join(lines)

    def plot(self, params: dict[str, Any], samples: list[Sample], out: Path) -> None:
        from miura.trials.plots import line_figure

        line_figure(params, samples, out)


register(Line())
