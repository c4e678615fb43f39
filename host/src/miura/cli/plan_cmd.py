"""``miura plan line|arc``: a timed folding-angle plan of a path in the bending plane.

Without --design the continuum bench is planned (the gripper's one-servo fingers cannot follow
an (x, y) path). A point is X,Y in mm; write a negative one as --from=-20,150. With --play the
plan is played on the controller of --port/--can at once (as `miura play`, miura.cli.play_cmd)
and the outcome is the play's.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys

from miura.cli.common import EXIT_INVALID, EXIT_OK, UsageError, add_json_flag, design_from_args, length_mm, wants_json
from miura.model.design import Design, load_design
from miura.planning import paths
from miura.planning.paths import PathError, PathSamples
from miura.planning.plan import Limits, PlanError, beta_commands, check_plannable, plan_path, plan_to_dict
from miura.planning.timing import TimingError
from miura.planning.waypoints import PathUnreachable

# Warn when whole-ms rounding of the steps lengthens the plan by more than this fraction.
ROUNDING_WARN = 0.05


def point(text: str) -> tuple[float, float]:
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"a point is X,Y in mm, got {text!r}")
    return length_mm(parts[0]), length_mm(parts[1])


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (value > 0.0 and value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be positive and finite, got {text!r}")
    return value


def _steps(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"steps must be >= 1, got {value}")
    return value


def _design(args: argparse.Namespace) -> Design:
    if getattr(args, "design", None) is None:
        return load_design(None, kind="continuum")
    return design_from_args(args)


def _path(args: argparse.Namespace) -> PathSamples:
    if args.shape == "line":
        return paths.line(args.start, args.end, args.steps)
    if args.through is not None:
        if args.start is None or args.end is None or args.center is not None:
            raise UsageError("plan arc --through needs --from and --to, and no --center")
        return paths.arc_through(args.start, args.through, args.end, args.steps)
    options = {"center": "--center", "radius": "--radius", "start_deg": "--start", "end_deg": "--end"}
    missing = [opt for name, opt in options.items() if getattr(args, name) is None]
    if missing:
        raise UsageError(f"plan arc needs --center, --radius, --start and --end (or --from/--through/--to); missing {', '.join(missing)}")
    return paths.arc(args.center, args.radius, args.start_deg, args.end_deg, args.steps)


def _refuse(args: argparse.Namespace, exc: PathUnreachable) -> int:
    sys.stderr.write(f"miura: error: {exc}\n")
    if wants_json(args):
        result = {
            "ok": False,
            "error": "unreachable",
            "limit": exc.limit,
            "index": exc.index,
            "between": exc.between,
            "x_mm": exc.x,
            "y_mm": exc.y,
            "msg": str(exc),
        }
        sys.stdout.write(json.dumps(result) + "\n")
    return EXIT_INVALID


def _handler(args: argparse.Namespace) -> int:
    design = _design(args)
    try:
        check_plannable(design, args.seg)
        limits = Limits(args.vmax, args.amax, args.tendon_vmax, args.tendon_amax)
        path = _path(args)
        plan = plan_path(design, path, limits)
    except (PlanError, PathError, TimingError) as exc:
        raise UsageError(str(exc)) from exc
    except PathUnreachable as exc:
        return _refuse(args, exc)
    if args.plot:
        from miura.planning.plot import plot_plan  # matplotlib only when a plot is asked for

        plot_plan(design, plan, args.plot, title=f"{design.name}: plan {args.shape}")
    result = plan_to_dict(design, plan, args.seg)
    if args.play:
        from miura.cli.play_cmd import play_plan
        from miura.playback.plan_file import from_dict

        return play_plan(args, from_dict(result))
    stretch = result["commands_ms_total"] / 1000.0 - plan.duration
    if plan.duration > 0.0 and stretch > ROUNDING_WARN * plan.duration:
        sys.stderr.write(
            f"miura: warning: rounding each step up to whole ms adds {stretch:.3f} s to the {plan.duration:.3f} s plan; "
            "fewer --steps keeps the commands closer to it\n"
        )
    if wants_json(args):
        sys.stdout.write(json.dumps(result) + "\n")
    elif args.csv:
        writer = csv.writer(sys.stdout, lineterminator="\n")
        keys = ["i", "t_s", "x_mm", "y_mm", "beta1_deg", "beta2_deg", "ms"]
        writer.writerow(keys)
        for w in result["waypoints"]:
            writer.writerow([w[k] if isinstance(w[k], int) else f"{w[k]:.9g}" for k in keys])
    else:
        cmds = beta_commands(plan, args.seg)
        lines = [
            f"{design.name}: {path.kind} of {path.length:.3f} mm in {len(path)} samples, "
            f"{plan.duration:.3f} s (vmax {limits.vmax_deg_s:g} deg/s, amax {limits.amax_deg_s2:g} deg/s^2)",
            f"start at beta = ({result['waypoints'][0]['beta1_deg']:.4f}, {result['waypoints'][0]['beta2_deg']:.4f}) deg",
        ]
        lines += [f"  beta seg {c.seg}: ({c.beta1_deg:9.4f}, {c.beta2_deg:9.4f}) deg in {c.ms} ms" for c in cmds]
        sys.stdout.write("\n".join(lines) + "\n")
    return EXIT_OK


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--steps", type=_steps, default=50, help="segments between samples (default 50)")
    p.add_argument("--vmax", type=_positive, default=45.0, metavar="DEG_S", help="max |dbeta/dt| per joint (default 45)")
    p.add_argument("--amax", type=_positive, default=90.0, metavar="DEG_S2", help="max |d2beta/dt2| per joint (default 90)")
    p.add_argument("--tendon-vmax", type=_positive, metavar="MM_S", help="also limit each tendon's rate (with --tendon-amax)")
    p.add_argument("--tendon-amax", type=_positive, metavar="MM_S2", help="also limit each tendon's acceleration")
    p.add_argument("--seg", type=int, default=0, help="segment the commands address (default 0)")
    p.add_argument("--design", metavar="FILE", default=argparse.SUPPRESS, help="design TOML (default: the continuum bench)")
    add_json_flag(p)
    p.add_argument("--csv", action="store_true", help="print the waypoints as CSV")
    p.add_argument("--plot", metavar="F.png", help="write a PNG: path in the workspace, beta against time")
    p.add_argument("--play", action="store_true", help="play the plan on the controller of --port/--can (see miura play)")
    p.add_argument("--timeout", type=float, default=1.0, help="with --play: seconds to wait for each reply")
    from miura.cli.play_cmd import add_play_options

    add_play_options(p)
    p.set_defaults(func=_handler)


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    plan = subparsers.add_parser("plan", help="timed folding-angle plan of a line or arc path", description=__doc__)
    shapes = plan.add_subparsers(dest="shape", metavar="SHAPE", required=True)
    fmt = argparse.RawDescriptionHelpFormatter
    line = shapes.add_parser("line", help="straight line from --from to --to", formatter_class=fmt,
                             epilog="examples:\n  miura plan line --from=-40,150 --to 40,150 --steps 20 --json > line.json\n"
                                    "  miura --port sim:continuum plan line --from=-40,150 --to 40,150 --play --enable")
    line.add_argument("--from", dest="start", type=point, required=True, metavar="X,Y", help="start (mm); negative: --from=-20,150")
    line.add_argument("--to", dest="end", type=point, required=True, metavar="X,Y", help="end (mm)")
    _common(line)
    arc = shapes.add_parser("arc", help="arc by --center/--radius/--start/--end, or --from/--through/--to",
                            formatter_class=fmt,
                            epilog="examples:\n  miura plan arc --center 0,100 --radius 40 --start 30 --end 150\n"
                                   "  miura plan arc --from=-30,140 --through 0,155 --to 30,140 --plot arc.png")
    arc.add_argument("--center", type=point, metavar="X,Y", help="centre of the arc (mm)")
    arc.add_argument("--radius", type=length_mm, metavar="R", help="radius (mm)")
    arc.add_argument("--start", dest="start_deg", type=float, metavar="DEG", help="angle from +x toward +y")
    arc.add_argument("--end", dest="end_deg", type=float, metavar="DEG", help="counterclockwise when above --start")
    arc.add_argument("--from", dest="start", type=point, metavar="X,Y", help="start point (mm), with --through/--to")
    arc.add_argument("--through", type=point, metavar="X,Y", help="a point the arc passes through (mm)")
    arc.add_argument("--to", dest="end", type=point, metavar="X,Y", help="end point (mm)")
    _common(arc)
