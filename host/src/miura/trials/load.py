"""The paper's load ladder (Fig. 12): masses A:B:STEP g, N lifts each, every lift held S seconds.

Sample order: every rep of the lightest mass, then the next mass, ... (index = level * reps +
rep), so that an operator adds weights only between levels. Judged by the payload model on a
simulated rig, by the operator (``prompt``) or by ``cmd:PROGRAM`` on hardware.
"""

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

DEFAULT_MASSES = "115.8:365.8:50"
MAX_LEVELS = 1000


def parse_masses(text: str) -> list[float]:
    """``A:B:STEP`` (inclusive, g) or a comma list; ValueError otherwise."""
    try:
        if ":" in text:
            a, b, step = (float(v) for v in text.split(":"))
            if not (step > 0 and 0 < a <= b and math.isfinite(b)):
                raise ValueError
            n = int(math.floor((b - a) / step + 1e-9)) + 1
            out = [round(a + k * step, 6) for k in range(n)]
        else:
            out = [float(v) for v in text.split(",")]
    except ValueError:
        raise ValueError(f"--masses: expected A:B:STEP or M1,M2,... in g, got {text!r}") from None
    if not out or len(out) > MAX_LEVELS or not all(math.isfinite(m) and 0 < m <= 100_000 for m in out):
        raise ValueError(f"--masses {text!r}: 1..{MAX_LEVELS} masses, each 0 < m <= 100000 g")
    return out


class Load(TrialKind):
    name = "load"
    help = "the paper's load ladder: success rate per payload mass"
    rig = "gripper"
    uses_judge = True

    def add_arguments(self, p: argparse.ArgumentParser) -> None:
        p.add_argument("--masses", default=DEFAULT_MASSES, help=f"A:B:STEP or M1,M2,... g (default {DEFAULT_MASSES})")
        p.add_argument("--reps", type=int, default=10, help="lifts per mass (default 10)")
        p.add_argument("--hold-s", type=float, default=10.0, help="hold time of each lift (default 10 s)")
        p.add_argument("--object", default="prism", help="object on a simulated rig, or a label (default prism: the "
                       "paper's polyhedral container)")

    def params(self, args: argparse.Namespace, design: Design) -> dict[str, Any]:
        if design.kind != "gripper":
            raise ValueError("the load trial needs a gripper design")
        if not 1 <= args.reps <= 10_000:
            raise ValueError("--reps must be 1..10000")
        if not (math.isfinite(args.hold_s) and 0 <= args.hold_s <= 3600):
            raise ValueError("--hold-s must be 0..3600 s")
        return {"masses_g": parse_masses(args.masses), "reps": args.reps, "hold_s": args.hold_s, "object": args.object}

    def count(self, params: dict[str, Any]) -> int:
        return len(params["masses_g"]) * int(params["reps"])

    def sample(self, ctx: TrialContext, index: int) -> SampleResult:
        p = ctx.params
        level, rep = divmod(index, int(p["reps"]))
        mass = float(p["masses_g"][level])
        if rep == 0:
            step = "" if level == 0 else f": add {mass - float(p['masses_g'][level - 1]):.1f} g"
            ctx.say(f"load level {level + 1}/{len(p['masses_g'])}, {mass:.1f} g in all{step}")
        r = grasp_rep(ctx, index, mass, str(p["object"]), float(p["hold_s"]))
        return SampleResult({"mass_g": mass, "rep": rep, "level": level},
                            {"mass_g": mass, "held": r.held, "all_contact": r.all_contact}, r.status)

    def stats(self, params: dict[str, Any], samples: list[Sample]) -> dict[str, Any]:
        m = np.array([s.measured["mass_g"] for s in samples], dtype=np.float64)
        h = np.array([bool(s.measured["held"]) for s in samples], dtype=bool)
        return st.ladder(m, h)

    def text(self, params: dict[str, Any], stats: dict[str, Any]) -> str:
        lines = ["load ladder:", "  mass_g  held/reps  success"]
        for lv in stats["levels"]:
            lines.append(f"  {lv['mass_g']:7.1f}  {lv['held']:4d}/{lv['reps']:<4d}  {100 * lv['success_rate']:6.1f} %")
        def g(v: float | None) -> str:
            return "none" if v is None else f"{v:.1f} g"
        lines.append(f"  held in every rep up to {g(stats['max_always_held_g'])}; first slip at "
                     f"{g(stats['first_slip_g'])}; held in no rep from {g(stats['failure_g'])}")
        return "\n".join(lines)

    def plot(self, params: dict[str, Any], samples: list[Sample], out: Path) -> None:
        from miura.trials.plots import load_figure

        load_figure(self.stats(params, samples), out)


register(Load())
