"""``miura mesh``: the tube folded to a folding angle, as STL or OBJ (and a PNG preview)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from miura.cli.common import EXIT_OK, UsageError, add_json_flag, beta_deg, design_from_args, emit
from miura.fabrication.folded_mesh import folded_tube
from miura.fabrication.mesh_topology import boundary_edges, signed_volume

FORMATS = (".stl", ".obj")


def _handler(args: argparse.Namespace) -> int:
    suffix = Path(args.out).suffix.lower()
    if suffix not in FORMATS:
        raise UsageError(f"--out must end in .stl or .obj, got {args.out!r}")
    if args.ascii and suffix != ".stl":
        raise UsageError("--ascii applies to STL only")
    design = design_from_args(args)
    mesh = folded_tube(design, math.radians(args.beta), caps=args.caps)
    from miura.fabrication.mesh_io import write_obj, write_stl

    if suffix == ".stl":
        write_stl(mesh, args.out, ascii=args.ascii, name=design.name)
    else:
        write_obj(mesh, args.out, name=design.name)
    if args.png:
        from miura.fabrication.preview import mesh_png

        mesh_png(mesh, args.png, title=f"{design.name} at beta = {args.beta:g} deg")
    open_edges = int(len(boundary_edges(mesh.faces)))
    height = float(mesh.vertices[:, 2].max() - mesh.vertices[:, 2].min())
    result: dict[str, Any] = {
        "design": design.name,
        "beta_deg": args.beta,
        "file": args.out,
        "vertices": int(len(mesh.vertices)),
        "triangles": int(len(mesh.faces)),
        "height_mm": height,
        "open_edges": open_edges,
        "volume_mm3": signed_volume(mesh.vertices, mesh.faces) if args.caps else None,
    }
    ends = "watertight" if open_edges == 0 else f"open at both ends ({open_edges} boundary edges)"
    text = (
        f"{design.name} at beta = {args.beta:g} deg: {len(mesh.faces)} triangles, height {height:.3f} mm, "
        f"{ends}\n  wrote {args.out}" + (f"\n  wrote {args.png}" if args.png else "")
    )
    emit(args, result, text)
    return EXIT_OK


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("mesh", help="folded tube at a folding angle as STL or OBJ")
    p.add_argument("--beta", type=beta_deg, required=True, metavar="DEG", help="folding angle of every unit (deg)")
    p.add_argument("--out", required=True, metavar="F.stl|F.obj", help="output file; the suffix picks the format")
    p.add_argument("--ascii", action="store_true", help="ASCII STL instead of binary")
    p.add_argument("--caps", action="store_true", help="close both ends: a watertight solid")
    p.add_argument("--png", metavar="FILE", help="write a PNG preview")
    p.add_argument("--design", metavar="FILE", default=argparse.SUPPRESS, help="design TOML (default: the gripper)")
    add_json_flag(p)
    p.set_defaults(func=_handler)
