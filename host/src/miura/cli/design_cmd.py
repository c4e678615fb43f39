"""``miura design show``: the design's derived geometry (model.md sections 1, 2, 4 and 5)."""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from miura.cli.common import EXIT_OK, add_json_flag, design_from_args, emit
from miura.model import tendon
from miura.model.design import Design

# Points of the H(beta) table over the folding range.
H_TABLE_POINTS = 6


def summary(design: Design) -> dict[str, Any]:
    """Everything `design show` reports, in mm and degrees."""
    c = design.crease
    betas = np.linspace(design.beta_min, design.beta_max, H_TABLE_POINTS)
    out: dict[str, Any] = {
        "name": design.name,
        "kind": design.kind,
        "segments": design.segments,
        "crease": {"n": c.n, "m": c.m, "a0_mm": c.a0, "b0_mm": c.b0, "a1_mm": c.a1, "b1_mm": c.b1},
        "theta0_deg": math.degrees(design.theta0),
        "e_out_mm": design.e_out,
        "e_in_mm": design.e_in,
        "h_mm": design.h,
        "mh_mm": design.mh,
        "alpha_deg": math.degrees(design.alpha),
        "r1_mm": design.r1,
        "r_d_mm": design.r_d,
        "beta_min_deg": math.degrees(design.beta_min),
        "beta_max_deg": math.degrees(design.beta_max),
        "beta_rest_deg": math.degrees(design.beta_rest),
        "facet_rotation_deg": {
            "at_beta_min": math.degrees(design.facet_rotation(design.beta_min)),
            "at_beta_max": math.degrees(design.facet_rotation(design.beta_max)),
        },
        "tube_length_mm": [
            {"beta_deg": math.degrees(float(b)), "H_mm": design.tube_length(float(b))} for b in betas
        ],
        "stowage_ratio": design.stowage_ratio,
        "theta_max_deg": math.degrees(design.theta_max),
        "tendon_travel_mm": design.tube_length(design.beta_max) - design.tube_length(design.beta_min),
        "base_radius_mm": design.base_radius,
        "pulley_radius_mm": design.pulley_radius,
        "servo_bus": design.servo_bus,
        "routing": design.routing,
        "servos": [
            {
                "seg": s.seg,
                "side": s.side,
                "id": s.id,
                "zero_deg": s.zero_deg,
                "sign": s.sign,
                "range_deg": [s.min_deg, s.max_deg],
                "needed_deg": list(tendon.servo_travel_deg(design, s)),
            }
            for s in design.servos
        ],
    }
    if design.kind == "gripper":
        lo, hi = tendon.finger_bend_range(design)
        out["finger_bend_range_deg"] = [math.degrees(lo), math.degrees(hi)]
    return out


def _text(d: dict[str, Any]) -> str:
    c = d["crease"]
    lines = [
        f"design {d['name']!r}: {d['kind']}, {d['segments']} segment(s)",
        f"  crease      n = {c['n']}, m = {c['m']}, a0 = {c['a0_mm']:g}, b0 = {c['b0_mm']:g}, "
        f"a1 = {c['a1_mm']:g}, b1 = {c['b1_mm']:g} mm",
        f"  polygon     theta0 = {d['theta0_deg']:.4f} deg, e_out = {d['e_out_mm']:.4f} mm, e_in = {d['e_in_mm']:.4f} mm",
        f"  facet       h = {d['h_mm']:.4f} mm (m h = {d['mh_mm']:.4f} mm), alpha = {d['alpha_deg']:.4f} deg",
        f"  radii       r1 = {d['r1_mm']:.4f} mm, r_d = {d['r_d_mm']:.4f} mm",
        f"  folding     beta in [{d['beta_min_deg']:g}, {d['beta_max_deg']:g}] deg, rest {d['beta_rest_deg']:g} deg",
        f"  theta(beta) {d['facet_rotation_deg']['at_beta_min']:.4f} deg at beta_min, "
        f"{d['facet_rotation_deg']['at_beta_max']:.4f} deg at beta_max",
        "  H(beta)     " + ", ".join(f"{r['H_mm']:.2f} mm @ {r['beta_deg']:g} deg" for r in d["tube_length_mm"]),
        f"  stowage     ratio {d['stowage_ratio']:.4f}, tendon travel {d['tendon_travel_mm']:.3f} mm",
        f"  Theta_max   {d['theta_max_deg']:.4f} deg",
    ]
    if "finger_bend_range_deg" in d:
        lo, hi = d["finger_bend_range_deg"]
        lines.append(f"  finger      {d['routing']} routing, bend in [{lo:.4f}, {hi:.4f}] deg")
    lines.append(f"  rig         base radius {d['base_radius_mm']:g} mm, pulley {d['pulley_radius_mm']:g} mm, bus {d['servo_bus']}")
    for s in d["servos"]:
        lo, hi = s["needed_deg"]
        lines.append(
            f"  servo {s['id']:>3}   seg {s['seg']} side {s['side']}, zero {s['zero_deg']:g} deg, sign {s['sign']:+d}, "
            f"range [{s['range_deg'][0]:g}, {s['range_deg'][1]:g}] deg, needs [{lo:.2f}, {hi:.2f}] deg"
        )
    return "\n".join(lines)


def _show(args: argparse.Namespace) -> int:
    d = summary(design_from_args(args))
    emit(args, d, _text(d))
    return EXIT_OK


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("design", help="inspect the design (--design FILE)")
    sub = p.add_subparsers(dest="design_command", metavar="SUBCOMMAND", required=True)
    show = sub.add_parser("show", help="derived geometry of the design")
    add_json_flag(show)
    show.set_defaults(func=_show)
