"""``miura ik``, ``miura fk`` and ``miura finger``: one segment's kinematics, pure computation.

Degrees and mm at this interface; targets as in miura.cli.targets (SEG X Y, SEG BETA1 BETA2,
SEG THETA). ik and fk ask the controller when --port or --can is given (its fixed-point
kinematics on its configured design) and the host model otherwise; `source` in the result
("controller" or "model") and the text's last line say which answered. fk on a two-servo design
also reports the servo angles that hold the pose (model only); finger maps a one-servo finger's
bend to its folding angles, servo and tip.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

from miura.cli import link
from miura.cli.common import EXIT_OK, UsageError, add_json_flag, check_seg, design_from_args, emit
from miura.cli.targets import add_target, target_of
from miura.client import Client
from miura.model import gripper, tendon
from miura.model.kinematics import arc, check_betas, fk, ik


def _answered(args: argparse.Namespace, c: Client | None, design_name: str) -> str:
    if c is None:
        return f"  answered by the host model (design {design_name!r})"
    fw = c.hello_info.fw if c.hello_info is not None else "?"
    return f"  answered by the {link.link_name(args)} (firmware {fw})"


def _ik_body(args: argparse.Namespace) -> link.Body:
    t = target_of(args)
    x, y = t.values

    def body(c: Client) -> tuple[dict[str, Any], str]:
        b1, b2 = c.ik(t.seg, x, y)
        result = {"source": "controller", "seg": t.seg, "x_mm": x, "y_mm": y, "beta1_deg": b1, "beta2_deg": b2}
        text = (f"seg {t.seg}: target ({x:g}, {y:g}) mm\n  beta1 = {b1:.6f} deg, beta2 = {b2:.6f} deg\n"
                + _answered(args, c, ""))
        return result, text
    return body


def _fk_body(args: argparse.Namespace) -> link.Body:
    t = target_of(args)
    b1, b2 = t.values

    def body(c: Client) -> tuple[dict[str, Any], str]:
        r = c.fk(t.seg, b1, b2)
        result = {"source": "controller", "seg": t.seg, "beta1_deg": b1, "beta2_deg": b2,
                  "x_mm": r["x"], "y_mm": r["y"], "theta_deg": r["theta"], "s_mm": r["s"]}
        text = (f"seg {t.seg}: beta = ({b1:.6f}, {b2:.6f}) deg\n"
                f"  tip (x, y) = ({r['x']:.6f}, {r['y']:.6f}) mm\n"
                f"  Theta = {r['theta']:.6f} deg, s = {r['s']:.6f} mm\n" + _answered(args, c, ""))
        return result, text
    return body


def _ik(args: argparse.Namespace) -> int:
    if link.has_link(args):
        return link.run(args, _ik_body(args))
    design = design_from_args(args)
    t = target_of(args)
    seg = check_seg(design, t.seg)
    x, y = t.values
    b1, b2 = ik(design, x, y)
    s, theta = arc(design, b1, b2)
    result: dict[str, Any] = {
        "source": "model",
        "seg": seg,
        "x_mm": x,
        "y_mm": y,
        "beta1_deg": math.degrees(b1),
        "beta2_deg": math.degrees(b2),
        "theta_deg": math.degrees(theta),
        "s_mm": s,
    }
    text = (
        f"seg {seg}: target ({x:g}, {y:g}) mm\n"
        f"  beta1 = {math.degrees(b1):.6f} deg, beta2 = {math.degrees(b2):.6f} deg\n"
        f"  Theta = {math.degrees(theta):.6f} deg, s = {s:.6f} mm\n" + _answered(args, None, design.name)
    )
    emit(args, result, text)
    return EXIT_OK


def _fk(args: argparse.Namespace) -> int:
    if link.has_link(args):
        return link.run(args, _fk_body(args))
    design = design_from_args(args)
    t = target_of(args)
    seg = check_seg(design, t.seg)
    b1, b2 = check_betas(design, math.radians(t.values[0]), math.radians(t.values[1]))
    tip = fk(design, b1, b2)
    result: dict[str, Any] = {
        "source": "model",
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
    emit(args, result, text + "\n" + _answered(args, None, design.name))
    return EXIT_OK


def _finger(args: argparse.Namespace) -> int:
    design = design_from_args(args)
    if design.kind != "gripper":
        raise UsageError(f"finger needs a gripper design; {design.name!r} is a {design.kind}")
    t = target_of(args)
    seg = check_seg(design, t.seg)
    theta_deg = t.values[0]
    theta = math.radians(theta_deg)
    b1, b2 = gripper.finger_bend_pose(design, theta)
    tip = fk(design, b1, b2)
    tip_g = gripper.finger_tip_in_gripper(design, seg, tip.x, tip.y)
    lo, hi = gripper.bend_range(design)
    result: dict[str, Any] = {
        "seg": seg,
        "theta_deg": theta_deg,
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
        f"finger {seg} ({design.routing}) bent to Theta = {theta_deg:g} deg "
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
    fmt = argparse.RawDescriptionHelpFormatter
    p = subparsers.add_parser(
        "ik", help="folding angles of a tip target (host model, or the controller with --port/--can)",
        formatter_class=fmt,
        epilog="examples:\n  miura ik 0 30 150                         # the host model\n"
               "  miura --port sim:continuum --json ik 0 30 150   # the controller's own IK")
    add_target(p, "point")
    add_json_flag(p)
    p.add_argument("--timeout", type=float, default=1.0, help="with a controller: seconds to wait for its reply")
    p.set_defaults(func=_ik, body=_ik_body)

    p = subparsers.add_parser(
        "fk", help="tip and arc of folding angles (host model, or the controller with --port/--can)",
        formatter_class=fmt,
        epilog="examples:\n  miura fk 0 30 60\n  miura --port sim:continuum fk 0 30 60")
    add_target(p, "betas")
    add_json_flag(p)
    p.add_argument("--timeout", type=float, default=1.0, help="with a controller: seconds to wait for its reply")
    p.set_defaults(func=_fk, body=_fk_body)

    p = subparsers.add_parser("finger", help="folding angles, servo angle and tip of a one-servo finger's bend",
                              formatter_class=fmt, epilog="example:\n  miura finger 1 20")
    add_target(p, "bend", seg_help="finger, counted from 0")
    add_json_flag(p)
    p.set_defaults(func=_finger)
