"""Tendons and servos (model.md section 5): beta <-> tendon length <-> servo angle.

Two-servo segment (sides 1 and 2): servo i winds tendon i on a pulley of radius r_p,

    q_i = q0_i + sign_i * (L0 - L_i) / r_p,   L0 = L(beta_rest),  q0_i = ServoSpec.zero_deg

One-servo finger (side 0), commanded by its bend Theta:

- antagonistic: both tendons on one pulley, L1 + L2 constant, so s stays s0 = L(beta_rest) and
  Theta = sign * r_p * (q - q0) / r_d;
- single: only side 1 is pulled, side 2 stays at L0, L1 = L0 - sign * r_p * (q - q0), so
  Theta = (L0 - L1) / (2 r_d) >= 0: a negative bend would need the tendon to push.

Servo angles are in degrees (as ServoSpec gives them), everything else in mm and radians. A pose
that needs a slack tendon, or a folding angle outside the folding range by more than the boundary
tolerance, raises ``TendonError``; within the tolerance it is clamped onto the limit.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, TypeVar

import numpy as np
import numpy.typing as npt

from miura.constants import BOUNDARY_TOL_RAD

if TYPE_CHECKING:
    from miura.model.design import Design, ServoSpec
    from miura.model.kinematics import ArcGeometry

FloatArray = npt.NDArray[np.float64]
T = TypeVar("T", float, FloatArray)

TENDON_LIMITS = ("slack", "beyond_fold", "bend_range")


class TendonError(ValueError):
    """A tendon pose that cannot be commanded; ``limit`` is one of TENDON_LIMITS."""

    def __init__(self, limit: str, message: str) -> None:
        super().__init__(f"{limit}: {message}")
        self.limit = limit


def tendon_length(design: Design, beta: float) -> float:
    """Length of a lateral edge whose units fold to beta: the tube-length formula H(beta)."""
    return design.tube_length(beta)


def rest_length(design: Design) -> float:
    """L0 = L(beta_rest): both tendons' length at the rest pose, where q = q0."""
    return design.tube_length(design.beta_rest)


def unchecked_beta(design: Design, length: float) -> float:
    """beta with L(beta) = length, the argument clipped to asin's domain; no range check."""
    return 2.0 * math.asin(min(max(length / (2.0 * design.mh), -1.0), 1.0))


def unchecked_betas(geometry: ArcGeometry, lengths: FloatArray) -> FloatArray:
    """unchecked_beta of many lengths, for any geometry with an m*h (a Design or an as-built rig)."""
    return 2.0 * np.arcsin(np.clip(lengths / (2.0 * geometry.mh), -1.0, 1.0))


def wound(q_deg: T, zero_deg: T | float, sign: T | float, pulley_radius: T | float) -> T:
    """Tendon wound onto a pulley (mm) at servo angle q_deg: sign * (q - q0) * r_p, q in degrees.

    Floats or arrays (per-servo zeros, signs and radii broadcast); L = L0 - wound for a side.
    """
    if isinstance(q_deg, np.ndarray):
        return np.asarray(sign * np.radians(q_deg - zero_deg) * pulley_radius, dtype=np.float64)
    return float(sign) * math.radians(q_deg - float(zero_deg)) * float(pulley_radius)


def beta_from_length(design: Design, length: float) -> float:
    """Inverse of tendon_length within the folding range (clamped within the tolerance).

    A length above L(beta_max) means the tube is fully extended and the tendon slack; one below
    L(beta_min) would fold the units past their limit.
    """
    lo = design.tube_length(max(design.beta_min - BOUNDARY_TOL_RAD, 0.0))
    hi = design.tube_length(min(design.beta_max + BOUNDARY_TOL_RAD, math.pi))
    if length > hi:
        raise TendonError(
            "slack",
            f"tendon length {length:.6g} mm exceeds {hi:.6g} mm, the tube's length at beta_max: "
            f"the tendon would be slack by {length - hi:.6g} mm",
        )
    if length < lo:
        raise TendonError(
            "beyond_fold",
            f"tendon length {length:.6g} mm is {lo - length:.6g} mm below the length at beta_min",
        )
    return min(max(unchecked_beta(design, length), design.beta_min), design.beta_max)


def servo_angle_deg(design: Design, servo: ServoSpec, beta: float) -> float:
    """Angle of a two-servo segment's servo (side 1 or 2) that holds its side at beta."""
    travel = (rest_length(design) - tendon_length(design, beta)) / design.pulley_radius
    return servo.zero_deg + servo.sign * math.degrees(travel)


def beta_from_servo_deg(design: Design, servo: ServoSpec, q_deg: float) -> float:
    """Folding angle of the servo's side from its angle; valid only while the tendon is taut."""
    length = rest_length(design) - wound(q_deg, servo.zero_deg, servo.sign, design.pulley_radius)
    return beta_from_length(design, length)


def finger_bend_range(design: Design) -> tuple[float, float]:
    """(Theta_lo, Theta_hi) of a one-servo finger: the bends whose folding angles stay in range."""
    l_min = design.tube_length(design.beta_min)
    l_max = design.tube_length(design.beta_max)
    l0 = rest_length(design)
    if design.routing == "antagonistic":
        half = min(l0 - l_min, l_max - l0) / design.r_d
        return -half, half
    return 0.0, (l0 - l_min) / (2.0 * design.r_d)


def finger_tendon_lengths(design: Design, theta: float) -> tuple[float, float]:
    """(L1, L2) of a one-servo finger bent to Theta, for its routing; refuses slack poses."""
    l0 = rest_length(design)
    if design.routing == "antagonistic":
        return l0 - design.r_d * theta, l0 + design.r_d * theta
    if theta < 0.0:
        raise TendonError(
            "slack",
            f"a single-tendon finger only bends inward: Theta = {math.degrees(theta):.6g} deg "
            "would need the tendon to push",
        )
    return l0 - 2.0 * design.r_d * theta, l0


def finger_servo_angle_deg(design: Design, servo: ServoSpec, theta: float) -> float:
    """Servo angle of a one-servo finger bent to Theta (rad)."""
    lo, hi = finger_bend_range(design)
    if not lo - BOUNDARY_TOL_RAD <= theta <= hi + BOUNDARY_TOL_RAD:
        limit = "slack" if design.routing == "single" and theta < 0.0 else "bend_range"
        raise TendonError(
            limit,
            f"Theta = {math.degrees(theta):.6g} deg lies outside the finger's bend range "
            f"[{math.degrees(lo):.6g}, {math.degrees(hi):.6g}] deg",
        )
    per_rad = design.r_d / design.pulley_radius
    if design.routing == "single":
        per_rad *= 2.0
    return servo.zero_deg + servo.sign * math.degrees(theta * per_rad)


def finger_theta_from_servo_deg(design: Design, servo: ServoSpec, q_deg: float) -> float:
    """Bend Theta (rad) of a one-servo finger from its servo angle; refuses slack poses."""
    per_rad = design.pulley_radius / design.r_d
    if design.routing == "single":
        per_rad /= 2.0
    theta = servo.sign * math.radians(q_deg - servo.zero_deg) * per_rad
    lo, hi = finger_bend_range(design)
    if design.routing == "single" and theta < -BOUNDARY_TOL_RAD:
        raise TendonError("slack", f"servo {servo.id} at {q_deg:.6g} deg pays out past the rest pose")
    if not lo - BOUNDARY_TOL_RAD <= theta <= hi + BOUNDARY_TOL_RAD:
        raise TendonError(
            "bend_range",
            f"servo {servo.id} at {q_deg:.6g} deg means Theta = {math.degrees(theta):.6g} deg, "
            f"outside the bend range [{math.degrees(lo):.6g}, {math.degrees(hi):.6g}] deg",
        )
    return min(max(theta, lo), hi)


def servo_travel_deg(design: Design, servo: ServoSpec) -> tuple[float, float]:
    """The servo angles (lowest, highest) needed to cover the folding range (or bend range)."""
    if servo.side == 0:
        ends = [finger_servo_angle_deg(design, servo, t) for t in finger_bend_range(design)]
    else:
        ends = [servo_angle_deg(design, servo, b) for b in (design.beta_min, design.beta_max)]
    return min(ends), max(ends)
