"""``miura ik``, ``miura fk`` and ``miura finger``: one segment's kinematics, pure computation.

Degrees and mm at this interface. fk on a two-servo design also reports the servo angles that
hold the pose; finger maps a one-servo finger's bend to its folding angles, servo and tip.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from miura.cli.common import (
    EXIT_OK,
    UsageError,
    add_json_flag,
    angle_deg,
    beta_deg,
    check_seg,
    design_from_args,
    emit,
    length_mm,
)
from miura.model import gripper, tendon
from miura.model.kinematics import arc, check_betas, fk, ik


def _ik(args: argparse.Namespace) -> int:
    design = design_from_args(args)
    seg = check_seg(design, args.seg)
    b1, b2 = ik(design, args.x, args.y)
    s, theta = arc(design, b1, b2)
    result: dict[str, Any] = {
        "seg": seg,
        "x_mm": args.x,
        "y_mm": args.y,
        "beta1_deg": math.degrees(b1),
        "beta2_deg": math.degrees(b2),
        "theta_deg": math.degrees(theta),
        "s_mm": s,
    }
    text = (
        f"seg {seg}: target ({args.x:g}, {args.y:g}) mm\n"
        f"  beta1 = {math.degrees(b1):.6f} deg, beta2 = {math.degrees(b2):.6f} deg\n"
        f"  Theta = {math.degrees(theta):.6f} deg, s = {s:.6f} mm"
    )
    emit(args, result, text)
    return EXIT_OK


def _fk(args: argparse.Namespace) -> int:
    design = design_from_args(args)
    seg = check_seg(design, args.seg)
    b1, b2 = check_betas(design, math.radians(args.beta1), math.radians(args.beta2))
    tip = fk(design, b1, b2)
    result: dict[str, Any] = {
        "seg": seg,
        "beta1_deg": math.degrees(b1),
        "beta2_deg": math.degrees(b2),
        "x_mm": tip.x,
        "y_mm": tip.y,
        "theta_deg": math.degrees(tip.theta),
        "s_mm": tip.s,
        "kappa_per_mm": tip.kappa,
    }
    text = (
        f"seg {seg}: beta = ({math.degrees(b1):.6f}, {math.degrees(b2):.6f}) deg\n"
        f"  tip (x, y) = ({tip.x:.6f}, {tip.y:.6f}) mm\n"
        f"  Theta = {math.degrees(tip.theta):.6f} deg, s = {tip.s:.6f} mm, kappa = {tip.kappa:.6g} 1/mm"
    )
    if design.kind == "continuum" and design.servos:
        q = [tendon.servo_angle_deg(design, design.servo(seg, side), b) for side, b in ((1, b1), (2, b2))]
        result["servo_deg"] = q
        text += f"\n  servos = ({q[0]:.4f}, {q[1]:.4f}) deg"
    emit(args, result, text)
    return EXIT_OK


def _finger(args: argparse.Namespace) -> int:
    design = design_from_args(args)
    if design.kind != "gripper":
        raise UsageError(f"finger needs a gripper design; {design.name!r} is a {design.kind}")
    seg = check_seg(design, args.seg)
    theta = math.radians(args.theta)
    b1, b2 = gripper.finger_bend_pose(design, theta)
    tip = fk(design, b1, b2)
    tip_g = gripper.finger_tip_in_gripper(design, seg, tip.x, tip.y)
    lo, hi = gripper.bend_range(design)
    result: dict[str, Any] = {
        "seg": seg,
        "theta_deg": args.theta,
        "routing": design.routing,
        "beta1_deg": math.degrees(b1),
        "beta2_deg": math.degrees(b2),
        "x_mm": tip.x,
        "y_mm": tip.y,
        "s_mm": tip.s,
        "tip_gripper_mm": list(tip_g),
        "bend_range_deg": [math.degrees(lo), math.degrees(hi)],
    }
    text = (
        f"finger {seg} ({design.routing}) bent to Theta = {args.theta:g} deg "
        f"(range [{math.degrees(lo):.3f}, {math.degrees(hi):.3f}] deg)\n"
        f"  beta = ({math.degrees(b1):.6f}, {math.degrees(b2):.6f}) deg, s = {tip.s:.6f} mm\n"
        f"  tip: planar ({tip.x:.6f}, {tip.y:.6f}) mm, gripper frame "
        f"({tip_g[0]:.6f}, {tip_g[1]:.6f}, {tip_g[2]:.6f}) mm"
    )
    if design.servos:
        q = tendon.finger_servo_angle_deg(design, design.servo(seg, 0), theta)
        result["servo_deg"] = q
        text += f"\n  servo = {q:.4f} deg"
    emit(args, result, text)
    return EXIT_OK


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("ik", help="folding angles of a tip target (closed form)")
    p.add_argument("--x", type=length_mm, required=True, help="lateral tip coordinate, mm (+x toward side 1)")
    p.add_argument("--y", type=length_mm, required=True, help="axial tip coordinate, mm")
    p.add_argument("--seg", type=int, default=0, help="segment (finger) index, default 0")
    add_json_flag(p)
    p.set_defaults(func=_ik)

    p = subparsers.add_parser("fk", help="tip and arc parameters of folding angles")
    p.add_argument("--beta1", type=beta_deg, required=True, help="folding angle of side 1, deg")
    p.add_argument("--beta2", type=beta_deg, required=True, help="folding angle of side 2, deg")
    p.add_argument("--seg", type=int, default=0, help="segment (finger) index, default 0")
    add_json_flag(p)
    p.set_defaults(func=_fk)

    p = subparsers.add_parser("finger", help="folding angles, servo angle and tip of a one-servo finger's bend")
    p.add_argument("--theta", type=angle_deg, required=True, help="bend Theta, deg (positive closes the finger)")
    p.add_argument("--seg", type=int, default=0, help="finger index, default 0")
    add_json_flag(p)
    p.set_defaults(func=_finger)
