"""``miura pattern``: the design's flat crease pattern as SVG and/or DXF (and a PNG preview)."""

from __future__ import annotations

import argparse
from typing import Any

from miura.cli.common import EXIT_OK, UsageError, add_json_flag, design_from_args, emit
from miura.fabrication.crease_pattern import LineKind, crease_pattern


def _handler(args: argparse.Namespace) -> int:
    if not (args.svg or args.dxf or args.png):
        raise UsageError("miura pattern needs at least one of --svg FILE, --dxf FILE, --png FILE")
    design = design_from_args(args)
    try:
        cp = crease_pattern(design, args.tab)
    except ValueError as exc:
        raise UsageError(str(exc)) from exc
    files: list[str] = []
    if args.svg:
        from miura.fabrication.svg_writer import write_pattern_svg

        write_pattern_svg(design, cp, args.svg)
        files.append(args.svg)
    if args.dxf:
        from miura.fabrication.dxf_writer import write_pattern_dxf

        write_pattern_dxf(design, cp, args.dxf)
        files.append(args.dxf)
    if args.png:
        from miura.fabrication.preview import pattern_png

        pattern_png(cp, args.png, title=f"{design.name}: crease pattern")
        files.append(args.png)
    counts = {k.name: int((cp.kind == int(k)).sum()) for k in LineKind}
    result: dict[str, Any] = {
        "design": design.name,
        "n": design.crease.n,
        "m": design.crease.m,
        "sheet_mm": [cp.width, cp.height],
        "tab_mm": cp.tab,
        "lines": counts,
        "files": files,
    }
    text = (
        f"{design.name}: {design.crease.n} x {design.crease.m} units, sheet {cp.width:.3f} x {cp.height:.3f} mm "
        f"+ {cp.tab:.3f} mm glue tabs; {counts['MOUNTAIN']} mountain, {counts['VALLEY']} valley, "
        f"{counts['CUT']} cut lines\n" + "".join(f"  wrote {f}\n" for f in files)
    )
    emit(args, result, text)
    return EXIT_OK


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("pattern", help="flat crease pattern as SVG / DXF (mountain, valley, cut)")
    p.add_argument("--svg", metavar="FILE", help="write the pattern as SVG (mm units, with a legend)")
    p.add_argument("--dxf", metavar="FILE", help="write the pattern as DXF (layers MOUNTAIN, VALLEY, CUT)")
    p.add_argument("--png", metavar="FILE", help="write a PNG preview")
    p.add_argument("--tab", type=float, metavar="MM", help="glue-tab width in mm (default 0.4 h)")
    p.add_argument("--design", metavar="FILE", default=argparse.SUPPRESS, help="design TOML (default: the gripper)")
    add_json_flag(p)
    p.set_defaults(func=_handler)
