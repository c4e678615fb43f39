"""Grasp success (the paper's 20 grasps of an irregular simulant): success = every finger in
contact when the grasp reaches hold and the object still held after ``--hold-s``; the rate with
its 95 % Wilson interval."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

import numpy as np

from miura.model.design import Design
from miura.runlog import Sample
from miura.trials import stats as st
from miura.trials.kind import SampleResult, TrialContext, TrialKind, register
from miura.trials.lift import grasp_rep


class Grasp(TrialKind):
    name = "grasp"
    help = "grasp success rate with a 95 % Wilson interval"
    rig = "gripper"
    uses_judge = True

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--object", default="irregular",
                       help="object on a simulated rig (sphere, prism, irregular[:SIZE]), or a label (default irregular)")
        p.add_argument("--reps", type=int, default=20, help="grasps (default 20)")
        p.add_argument("--hold-s", type=float, default=5.0, help="hold time before judging (default 5 s)")

    def params(self, args: argparse.Namespace, design: Design) -> dict[str, Any]:
        if design.kind != "gripper":
            raise ValueError("the grasp trial needs a gripper design")
        if not 1 <= args.reps <= 10_000:
            raise ValueError("--reps must be 1..10000")
        if not (math.isfinite(args.hold_s) and 0 <= args.hold_s <= 3600):
            raise ValueError("--hold-s must be 0..3600 s")
        return {"object": args.object, "reps": args.reps, "hold_s": args.hold_s}

    def count(self, params: dict[str, Any]) -> int:
        return int(params["reps"])

    def sample(self, ctx: TrialContext, index: int) -> SampleResult:
        p = ctx.params
        r = grasp_rep(ctx, index, None, str(p["object"]), float(p["hold_s"]))
        return SampleResult({"object": p["object"], "rep": index},
                            {"held": r.held, "all_contact": r.all_contact, "success": r.held and r.all_contact},
                            r.status)

    def stats(self, params: dict[str, Any], samples: list[Sample]) -> dict[str, Any]:
        return st.success(np.array([bool(s.measured["success"]) for s in samples], dtype=bool))

    def text(self, params: dict[str, Any], stats: dict[str, Any]) -> str:
        lo, hi = stats["wilson95"]
        rate = "n/a" if stats["success_rate"] is None else f"{100 * stats['success_rate']:.1f} %"
        return (f"grasp {params['object']}: {stats['successes']}/{stats['reps']} succeeded ({rate}); "
                f"95 % Wilson interval {100 * lo:.1f}-{100 * hi:.1f} %")

    def plot(self, params: dict[str, Any], samples: list[Sample], out: Path) -> None:
        from miura.trials.plots import grasp_figure

        grasp_figure(params, samples, out)


register(Grasp())
