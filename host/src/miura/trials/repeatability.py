"""The paper's repeated positioning test (Fig. 8): one actuation held N times, the tip measured
each time, against the theoretical point.

Target: ``--x X --y Y`` (host IK, then ``beta`` to the controller), ``--beta B1 B2`` (deg), or
``--bend THETA`` (deg, a one-servo finger); default the paper's point (51.7449, 85.8737) mm.
Each run goes home (``--home X Y``, default the straight pose beta1 = beta2 = beta_rest) first,
waits for idle, goes to the target, waits for idle and ``--settle-s``, then measures.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from miura.model import gripper, kinematics
from miura.model.design import Design
from miura.runlog import Sample
from miura.trials import stats as st
from miura.trials.kind import SampleResult, TrialContext, TrialKind, register
from miura.trials.tips import TipRequest

PAPER_POINT_MM = (51.7449, 85.8737)
MOVE_MS = 600
IDLE_TIMEOUT_S = 20.0
SAME_POSE_DEG = 0.01


def _pose(design: Design, mode: str, value: list[float]) -> tuple[list[float], tuple[float, float]]:
    """(the folding angles in deg, the theoretical tip) of a target given as x y, beta or bend."""
    if mode == "bend":
        b1, b2 = gripper.finger_bend_pose(design, math.radians(value[0]))
    elif mode == "xy":
        b1, b2 = kinematics.ik(design, value[0], value[1])
    else:
        b1, b2 = kinematics.check_betas(design, math.radians(value[0]), math.radians(value[1]))
    tip = kinematics.fk(design, b1, b2)
    return [math.degrees(b1), math.degrees(b2)], (float(tip.x), float(tip.y))


def command(ctx: TrialContext, mode: str, seg: int, value: list[float], beta_deg: list[float], ms: int) -> None:
    """Send one pose (``bend`` with value [THETA], else ``beta`` with beta_deg) and wait until
    the controller is idle again. A pose the segment already holds is not sent: the controller
    never ends a zero-length motion right after enable (it stays 'moving')."""
    c = ctx.link.client
    seg_st = c.status()["segs"][seg]
    if not seg_st.get("moving") and all(abs(float(b) - w) < SAME_POSE_DEG for b, w in zip(seg_st["beta"], beta_deg)):
        return
    if mode == "bend":
        c.bend(seg, value[0], ms=ms)
    else:
        c.beta(seg, beta_deg[0], beta_deg[1], ms=ms)
    # Idle and the servos' feedback caught up: on ZP it lags the trajectory by a bus round.
    c.wait_settled(timeout=IDLE_TIMEOUT_S + ms / 1000.0, poll=0.05)


def measure(ctx: TrialContext, seg: int, predicted: tuple[float, float], index: int,
            settle_s: float) -> tuple[tuple[float, float], dict[str, Any]]:
    """Settle, read the controller's status, measure the tip with the run's source."""
    c = ctx.link.client
    if settle_s > 0:
        c.t.wait(settle_s)
    status = c.status()
    assert ctx.tip is not None
    tip = ctx.tip.measure(TipRequest(seg=seg, predicted=predicted, index=index, status=status, sim=ctx.link.sim))
    return tip, status


class Repeatability(TrialKind):
    name = "repeatability"
    help = "the paper's repeated positioning test: one pose N times, the tip measured each time"
    rig = "continuum"
    uses_tip = True

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        g = p.add_mutually_exclusive_group()
        g.add_argument("--x", type=float, help="target tip x, mm (with --y): host IK, then beta")
        g.add_argument("--beta", type=float, nargs=2, metavar=("B1", "B2"), help="target folding angles, deg")
        g.add_argument("--bend", type=float, metavar="THETA", help="target bend of a one-servo finger, deg")
        p.add_argument("--y", type=float, help="target tip y, mm (with --x)")
        p.add_argument("--seg", type=int, default=0, help="segment / finger (default 0)")
        p.add_argument("--runs", type=int, default=30, help="repetitions (default 30)")
        p.add_argument("--home", type=float, nargs=2, metavar=("X", "Y"),
                       help="pose between runs, mm (default the straight pose)")
        p.add_argument("--settle-s", type=float, default=0.5, help="wait after idle before measuring (default 0.5 s)")
        p.add_argument("--ms", type=int, default=MOVE_MS, help=f"duration of each motion (default {MOVE_MS} ms)")

    def params(self, args: argparse.Namespace, design: Design) -> dict[str, Any]:
        if (args.x is None) != (args.y is None):
            raise ValueError("--x and --y go together")
        if args.bend is not None:
            mode, value = "bend", [args.bend]
        elif args.beta is not None:
            mode, value = "beta", list(args.beta)
        else:
            mode, value = "xy", list(PAPER_POINT_MM if args.x is None else (args.x, args.y))
        if not 0 <= args.seg < design.segments:
            raise ValueError(f"--seg {args.seg}: design {design.name!r} has segments 0..{design.segments - 1}")
        if design.kind == "gripper" and mode != "bend":
            raise ValueError("a one-servo finger takes --bend THETA")
        if design.kind != "gripper" and mode == "bend":
            raise ValueError("--bend is for a one-servo finger; this design is a continuum (use --x/--y or --beta)")
        if not 1 <= args.runs <= 100_000:
            raise ValueError("--runs must be 1..100000")
        if not (math.isfinite(args.settle_s) and 0 <= args.settle_s <= 600):
            raise ValueError("--settle-s must be 0..600 s")
        if not 1 <= args.ms <= 60_000:
            raise ValueError("--ms must be 1..60000")
        cmd, theo = _pose(design, mode, value)
        if args.home is not None:
            home_mode, home_value = "xy", list(args.home)
        elif mode == "bend":
            home_mode, home_value = "bend", [0.0]
        else:
            rest = math.degrees(design.beta_rest)
            home_mode, home_value = "beta", [rest, rest]
        if mode == "bend" and home_mode != "bend":
            raise ValueError("--home X Y is for a continuum; a finger goes home to bend 0")
        home_cmd, _ = _pose(design, home_mode, home_value)
        return {"seg": args.seg, "mode": mode, "target": value, "command": cmd, "theoretical_mm": list(theo),
                "home_mode": home_mode, "home": home_value, "home_command": home_cmd,
                "runs": args.runs, "settle_s": args.settle_s, "ms": args.ms}

    def count(self, params: dict[str, Any]) -> int:
        return int(params["runs"])

    def sample(self, ctx: TrialContext, index: int) -> SampleResult:
        p = ctx.params
        cmd_mode = "bend" if p["mode"] == "bend" else "beta"
        command(ctx, cmd_mode, p["seg"], p["home"], p["home_command"], p["ms"])
        command(ctx, cmd_mode, p["seg"], p["target"], p["command"], p["ms"])
        theo = (float(p["theoretical_mm"][0]), float(p["theoretical_mm"][1]))
        (x, y), status = measure(ctx, p["seg"], theo, index, p["settle_s"])
        return SampleResult({"mode": p["mode"], "command": p["command"], "x_mm": theo[0], "y_mm": theo[1]},
                            {"x_mm": x, "y_mm": y}, status)

    def stats(self, params: dict[str, Any], samples: list[Sample]) -> dict[str, Any]:
        pts = np.array([[s.measured["x_mm"], s.measured["y_mm"]] for s in samples], dtype=np.float64).reshape(-1, 2)
        theo = params["theoretical_mm"]
        return st.positioning(pts, (float(theo[0]), float(theo[1])))

    def text(self, params: dict[str, Any], stats: dict[str, Any]) -> str:
        tx, ty = stats["theoretical_mm"]
        if not stats["runs"]:
            return f"repeatability: no samples (theoretical ({tx:.4f}, {ty:.4f}) mm)"
        def pair(key: str, fmt: str = "{:.3f}") -> str:
            return " / ".join("n/a" if v is None else fmt.format(v) for v in stats[key])
        return "\n".join([
            f"repeatability: {stats['runs']} runs at theoretical ({tx:.4f}, {ty:.4f}) mm",
            f"  mean            {pair('mean_mm', '{:.4f}')} mm (x / y)",
            f"  mean offset     {pair('mean_offset_mm', '{:+.4f}')} mm",
            f"  std (sample)    {pair('std_mm', '{:.4f}')} mm",
            f"  max |dev|       {pair('max_abs_dev_mm')} mm",
            f"  relative error  {pair('relative_error_pct', '{:.2f}')} %",
        ])

    def plot(self, params: dict[str, Any], samples: list[Sample], out: Path) -> None:
        from miura.trials.plots import repeatability_figure

        repeatability_figure(params, samples, out)


register(Repeatability())
