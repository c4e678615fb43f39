"""``miura sensitivity --param fn|fL|fr|bR``: workspace against one design parameter (Fig. 6)."""

from __future__ import annotations

import argparse
from typing import Any

from miura.cli.common import EXIT_OK, UsageError, add_json_flag, design_from_args, emit, finite_number, wants_json
from miura.cli.workspace_cmd import check_plot_path, positive_int, positive_mm
from miura.workspace.engine import want_progress
from miura.workspace.grid import GridError
from miura.workspace.sensitivity import sweep
from miura.workspace.variants import PARAMS, UNITS


def _sensitivity(args: argparse.Namespace) -> int:
    design = design_from_args(args)
    check_plot_path(args.plot)
    if args.values is not None and len(args.values) < 2:
        raise UsageError("--values needs at least two values to show a trend")
    try:
        sw = sweep(
            design,
            args.param,
            args.values,
            samples=args.samples,
            cell=args.grid,
            seed=args.seed,
            threads=args.threads,
            progress=want_progress(wants_json(args)),
        )
    except GridError as exc:
        raise UsageError(str(exc)) from exc
    unit = UNITS[args.param]
    rows = sw.rows()
    result: dict[str, Any] = {
        "param": args.param,
        "unit": unit,
        "design": design.name,
        "baseline": sw.baseline,
        "samples": args.samples,
        "grid_mm": args.grid,
        # JSON has no NaN: a variant whose tips cannot reach the axis has no pinch heights.
        "points": [{k: (None if v != v else v) for k, v in r.items()} for r in rows],
    }
    head = (
        f"{'value':>9s} {'area mm^2':>11s} {'volume mm^3':>13s} {'reach':>7s} {'fL':>7s} "
        f"{'cage R':>7s} {'tube R':>7s} {'tips R':>7s}"
    )
    lines = [f"sensitivity of {design.name!r} to {args.param} (baseline {sw.baseline:.6g} {unit})", head]
    for r in rows:
        lines.append(
            f"{r['value']:9.4g} {r['area']:11,.0f} {r['volume']:13,.0f} {r['reach']:7.1f} {r['finger_length']:7.1f} "
            f"{r['cage_radius']:7.2f} {r['cage_radius_tube']:7.2f} {r['tips_radius']:7.2f}"
        )
    if args.plot:
        from miura.workspace.plots import sensitivity_figure

        sensitivity_figure(sw, args.plot)
        lines.append(f"plot: {args.plot}")
    result["plot"] = args.plot
    emit(args, result, "\n".join(lines))
    return EXIT_OK


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser(
        "sensitivity",
        help="workspace against fn, fL, fr or bR, one at a time (the paper's Fig. 6)",
        description="fn: units per finger m; fL: finger length H(beta_max) via h; fr: finger radius r_d; "
        "bR: base circumradius. Lengths in mm.",
    )
    p.add_argument("--param", choices=PARAMS, required=True, help="the parameter to vary")
    p.add_argument("--values", type=finite_number, nargs="+", default=None, help="values to try (default: a sweep around the design's own)")
    p.add_argument("--samples", type=positive_int, default=4_000_000, help="Monte Carlo samples per value (default 4M)")
    p.add_argument("--grid", type=positive_mm, default=0.5, metavar="MM", help="cell size in mm (default 0.5)")
    p.add_argument("--plot", metavar="F.png", default=None, help="write a PNG figure")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--threads", type=positive_int, default=None, help="worker threads (default: the cores available)")
    add_json_flag(p)
    p.set_defaults(func=_sensitivity)
