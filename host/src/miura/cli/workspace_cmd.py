"""``miura workspace planar|spatial|gripper``: Monte Carlo workspaces (model.md section 7)."""

from __future__ import annotations

import argparse
import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

from miura.cli.common import EXIT_OK, UsageError, add_json_flag, design_from_args, emit, wants_json
from miura.model.design import Design
from miura.workspace import montecarlo
from miura.workspace.boundary import outline, vertical_crossings
from miura.workspace.enclosure import POSE_SETS, Enclosure, largest_sphere
from miura.workspace.engine import want_progress
from miura.workspace.grid import GridError

DEFAULTS = {"planar": (10_000_000, 0.5), "spatial": (50_000_000, 2.0), "gripper": (5_000_000, 0.5)}
UNITS = {"planar": ("area", "mm2", "mm^2"), "spatial": ("volume", "mm3", "mm^3"), "gripper": ("area", "mm2", "mm^2")}


def positive_int(text: str) -> int:
    try:
        value = int(text.replace("_", ""))
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def positive_mm(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (value > 0.0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a positive number of mm, got {text!r}")
    return value


def check_plot_path(path: str | None) -> None:
    """Refuse an unwritable --plot before the run, not after it."""
    if path is None:
        return
    parent = Path(path).resolve().parent
    if not parent.is_dir():
        raise UsageError(f"--plot {path!r}: directory {str(parent)!r} does not exist")
    if not path.lower().endswith(".png"):
        raise UsageError(f"--plot {path!r}: the figure is written as PNG; name it *.png")


def _run(args: argparse.Namespace, design: Design) -> montecarlo.Run:
    n_default, g_default = DEFAULTS[args.kind]
    samples = args.samples or n_default
    cell = args.grid or g_default
    kw: dict[str, Any] = {
        "seed": args.seed,
        "threads": args.threads,
        "convergence": args.convergence,
        "progress": want_progress(wants_json(args)),
    }
    try:
        if args.kind == "planar":
            return montecarlo.planar(design, samples, cell, **kw)
        if args.kind == "spatial":
            return montecarlo.spatial(design, samples, cell, **kw)
        return montecarlo.gripper(design, samples, cell, **kw)
    except GridError as exc:
        raise UsageError(str(exc)) from exc


def _gripper_extra(design: Design, poses: str) -> tuple[dict[str, Any], list[Enclosure], list[str]]:
    x, y = outline(design)
    axis = vertical_crossings(x, y, design.base_radius)
    closest = 0.0 if axis is not None else float(abs(design.base_radius - x).min())
    spheres = [
        largest_sphere(design, "cage", 0.0, poses),
        largest_sphere(design, "cage", design.r_d, poses),
        largest_sphere(design, "tips", 0.0, poses),
        largest_sphere(design, "tips", design.r_d, poses),
    ]
    keys = ["cage", "cage_tube", "tips", "tips_tube"]
    extra: dict[str, Any] = {
        "base_radius_mm": design.base_radius,
        "axis_reach_z_mm": None if axis is None else list(axis),
        "closest_to_axis_mm": closest,
        "enclosure": {k: asdict(e) for k, e in zip(keys, spheres)},
    }
    lines = [
        f"  fingertips reach the axis at z in [{axis[0]:.1f}, {axis[1]:.1f}] mm"
        if axis is not None
        else f"  fingertips come no closer than {closest:.1f} mm to the axis",
    ]
    for k, e in zip(keys, spheres):
        lines.append(
            f"  {k:9s}: R = {e.radius:7.2f} mm at z = {e.centre_z:7.2f} mm, pose ({e.beta1_deg:.2f}, "
            f"{e.beta2_deg:.2f}) deg, half-width {e.half_width:g} mm, touches {e.limited_by}"
        )
    return extra, spheres, lines


def _workspace(args: argparse.Namespace) -> int:
    design = design_from_args(args)
    check_plot_path(args.plot)
    if args.kind == "gripper" and design.kind != "gripper":
        raise UsageError(f"design {design.name!r} is a {design.kind}, not a gripper")
    run = _run(args, design)
    what, unit, pretty = UNITS[args.kind]
    o = run.outline
    result: dict[str, Any] = {
        "kind": args.kind,
        "design": design.name,
        "samples": run.samples,
        "grid_mm": run.grid.cell,
        "threads": run.threads,
        "seed": args.seed,
        "seconds": run.seconds,
        "samples_per_s": run.samples / run.seconds if run.seconds > 0 else None,
        f"{what}_{unit}": run.value,
        f"{what}_raw_{unit}": run.steps[-1].raw,
        f"{what}_reference_{unit}": run.reference,
        "reference": "pappus" if args.kind == "spatial" else "outline",
        "rel_error": run.rel_error,
        "extent_mm": {"x": [o.x_min, o.x_max], "y": [o.y_min, o.y_max]},
        "reach_mm": o.reach,
        "reference_exact": o.exact,
    }
    ref_name = "Pappus on the outline" if args.kind == "spatial" else "outline polygon"
    lines = [
        f"{args.kind} workspace of {design.name!r}: {run.samples:,} samples on {run.grid.cell:g} mm cells, "
        f"{run.threads} thread(s), {run.seconds:.2f} s",
        f"  {what} {run.value:,.1f} {pretty} (raw occupancy {run.steps[-1].raw:,.1f}); "
        f"{ref_name}: {run.reference:,.1f} {pretty}, error {100 * run.rel_error:+.3f} %",
        f"  planar extent x [{o.x_min:.1f}, {o.x_max:.1f}] mm, y [{o.y_min:.1f}, {o.y_max:.1f}] mm; reach {o.reach:.1f} mm",
    ]
    if not o.exact:
        lines.append("  note: the design bends more than a full turn; the outline reference is not exact")
    spheres: list[Enclosure] = []
    if args.kind == "gripper":
        result["finger_areas_mm2"] = run.extra["finger_areas"]
        extra, spheres, more = _gripper_extra(design, args.poses)
        result.update(extra)
        lines.append("  finger areas " + ", ".join(f"{a:,.1f}" for a in result["finger_areas_mm2"]) + " mm^2")
        lines.extend(more)
    if args.convergence:
        rows = run.table()
        result["convergence"] = rows
        lines.append(f"  {'samples':>12s} {what:>14s} {'rel change':>11s} {'rel error':>10s} {'s':>7s}")
        for r in rows:
            change = "" if math.isnan(r["rel_change"]) else f"{r['rel_change']:.2e}"
            lines.append(
                f"  {int(r['samples']):12,d} {r['value']:14,.1f} {change:>11s} {r['rel_error']:+10.2e} {r['seconds']:7.3f}"
            )
    if args.plot:
        from miura.workspace import plots

        if args.kind == "planar":
            plots.planar_figure(design, run, args.plot)
        elif args.kind == "spatial":
            plots.spatial_figure(design, run, args.plot)
        else:
            plots.gripper_figure(design, run, spheres, args.plot)
        lines.append(f"  plot: {args.plot}")
    result["plot"] = args.plot
    if args.convergence:
        # JSON has no NaN: the first row has no previous row to change from.
        result["convergence"] = [{k: (None if v != v else v) for k, v in r.items()} for r in rows]
    emit(args, result, "\n".join(lines))
    return EXIT_OK


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "workspace",
        help="Monte Carlo workspace: planar area, spatial volume, gripper tip sets and largest object",
        description="Sample the folding box uniformly, map with FK, and measure the occupied grid.",
        epilog="Areas and volumes count boundary cells at one half; the reference is exact (outline "
        "polygon, Pappus). gripper also reports the largest sphere on the axis that the fingers "
        "cage (overhang it, no penetration, no finger collision) and the largest their tips can touch "
        "at or above its equator, each with backbone fingers (w = 0) and tube fingers (w = r_d); "
        "see miura.workspace.enclosure.",
    )
    p.add_argument("kind", choices=tuple(DEFAULTS), help="which workspace")
    p.add_argument("--samples", type=positive_int, default=None, help="Monte Carlo samples (default: planar 10M, spatial 50M, gripper 5M)")
    p.add_argument("--grid", type=positive_mm, default=None, metavar="MM", help="cell size in mm (default: 0.5, spatial 2)")
    p.add_argument("--plot", metavar="F.png", default=None, help="write a PNG figure")
    p.add_argument("--convergence", action="store_true", help="measure at doubling sample counts (table, and plot panel)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0; a run is reproducible per seed and thread count)")
    p.add_argument("--threads", type=positive_int, default=None, help="worker threads (default: the cores available)")
    p.add_argument("--poses", choices=POSE_SETS, default="box", help="gripper: poses for the largest object (box, or servo: one-servo finger bends)")
    add_json_flag(p)
    p.set_defaults(func=_workspace)
