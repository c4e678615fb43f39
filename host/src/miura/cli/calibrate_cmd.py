"""`miura calibrate`: fit the model to measured tips, and set servo zeros on a controller.

    miura calibrate fit 3 4 --params r_d,zero,pulley,stretch,frame --record stretch --out cal.toml
    miura --port /dev/ttyUSB0 disable && miura --port /dev/ttyUSB0 --design cal.toml config push
    miura --port /dev/ttyUSB0 calibrate zeros --seg 0     # the pose held now is the rest pose

fit: the runs' samples (run ids in the run log, --db) through miura.calibration: each parameter
with its standard error, the strongest correlations, the tip residuals before and after; exit 2
when the samples cannot determine a parameter, naming it. --out writes the calibrated design
(a design TOML with a [calibration] table); a fitted parameter a controller cannot hold (a
per-servo pulley scale, the tendon stretch) is refused by name unless --record lists it.
zeros: the protocol's `calibrate` command, then the servo zeros the controller now holds.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from miura.calibration import design_file, params
from miura.calibration.fit import LOSSES, FitError, FitResult, fit
from miura.calibration.runlog_samples import RunLogReader
from miura.calibration.samples import SampleError, concat
from miura.cli.common import UsageError, add_json_flag, emit
from miura.cli.link import run as _run
from miura.cli.link import without_id as _reply
from miura.client import Client
from miura.runlog import DEFAULT_PATH

SHOWN_PAIRS = 5


def _fit_text(result: FitResult, runs: list[str], out: str | None, record: frozenset[str]) -> str:
    lines = [f"fit of {len(result.names)} parameters to {result.samples} samples ({result.poses} distinct poses) "
             f"of run(s) {', '.join(runs)}, loss {result.loss}:"]
    for n, a, v, s in zip(result.names, result.start, result.value, result.se):
        note = "  (recorded only)" if n in record else ""
        lines.append(f"  {n:<10} {v:14.6g} +- {s:<10.3g} {params.unit(n):<6} (was {a:.6g}){note}")
    strong = [p for p in result.pairs() if abs(p[2]) >= 0.5][:SHOWN_PAIRS]
    if strong:
        lines.append("strongest correlations: " + ", ".join(f"{a}/{b} {r:+.2f}" for a, b, r in strong))
    b, a = result.before, result.after
    lines.append(f"tip residuals: RMS {b['rms_mm']:.3f} -> {a['rms_mm']:.3f} mm, max {b['max_mm']:.3f} -> "
                 f"{a['max_mm']:.3f} mm")
    if out:
        lines.append(f"calibrated design written to {out} (push: miura --port URL --design {out} config push)")
    return "\n".join(lines)


def _fit(args: argparse.Namespace) -> int:
    try:
        src = RunLogReader(args.db)
        samples = concat([src.read(r) for r in args.runs])
        names = params.parse(samples.design, args.params)
        record = frozenset(params.parse(samples.design, args.record)) if args.record else frozenset()
        result = fit(samples, names, loss=args.loss, f_scale_mm=args.f_scale)
        text_out: str | None = None
        if args.out:
            cal = design_file.calibrated_design(samples.design, result, record)
            table = design_file.calibration_table(result, samples.runs, samples.design, record)
            Path(args.out).write_text(design_file.design_toml(cal, table), encoding="utf-8")
            text_out = args.out
    except (SampleError, params.ParamError) as exc:
        kind = "cannot fit" if isinstance(exc, FitError) else "invalid input"
        raise UsageError(f"calibrate fit: {kind}: {exc}") from exc
    body: dict[str, Any] = {"runs": list(samples.runs), **result.as_dict(), "out": text_out,
                            "recorded": sorted(record)}
    emit(args, body, _fit_text(result, list(samples.runs), text_out, record))
    return 0


def _zeros(args: argparse.Namespace) -> int:
    def body(c: Client) -> tuple[dict[str, Any], str]:
        r = c.request("calibrate", **({} if args.seg is None else {"seg": args.seg}))
        held = c.request("config_get").get("servos", [])
        zeros = [{"servo_id": s.get("servo_id"), "seg": s.get("seg"), "q0": s.get("q0")}
                 for s in held if isinstance(s, dict) and (args.seg is None or s.get("seg") == args.seg)]
        text = "\n".join([f"calibrate: the pose of {'every segment' if args.seg is None else f'segment {args.seg}'} "
                          "is now the rest pose (not saved: config save)"]
                         + [f"  servo {z['servo_id']} (seg {z['seg']}): zero {z['q0']} deg" for z in zeros])
        return {**_reply(r), "zeros": zeros}, text
    return _run(args, body)


def _finite_positive(text: str) -> float:
    v = float(text)
    if not (math.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return v


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("calibrate", help="fit the model to measured tips; set servo zeros on a controller")
    sub = p.add_subparsers(dest="calibrate_op", metavar="OP", required=True)

    f = sub.add_parser("fit", help="fit model parameters to the measured tips of logged runs")
    add_json_flag(f)
    f.add_argument("runs", nargs="+", metavar="RUN", help="run ids in the run log")
    f.add_argument("--db", default=DEFAULT_PATH, metavar="FILE", help=f"run log (default {DEFAULT_PATH})")
    f.add_argument("--params", metavar="LIST",
                   help="comma-separated: mh, r_d, zero (every servo) or zero:ID, scale or scale:ID, pulley, "
                        f"stretch, frame or frame_x/frame_y/frame_rot (default {params.DEFAULTS['continuum']} "
                        f"for a continuum, {params.DEFAULTS['gripper']} for a gripper)")
    f.add_argument("--loss", choices=LOSSES, default="linear", help="least-squares loss; robust: soft_l1, huber, "
                   "cauchy, arctan (default linear)")
    f.add_argument("--f-scale", dest="f_scale", type=_finite_positive, default=1.0, metavar="MM",
                   help="robust loss: residuals beyond this many mm count as outliers (default 1)")
    f.add_argument("--out", metavar="DESIGN.toml", help="write the calibrated design")
    f.add_argument("--record", metavar="LIST",
                   help="fitted parameters a controller cannot hold, kept in [calibration] only (e.g. stretch)")
    f.set_defaults(func=_fit)

    z = sub.add_parser("zeros", help="[controller] take the pose held now as the rest pose (servo zeros)")
    add_json_flag(z)
    z.add_argument("--seg", type=int, help="only this segment (default all)")
    z.add_argument("--timeout", type=float, default=1.0, help="seconds to wait for each reply (default 1)")
    z.set_defaults(func=_zeros)
