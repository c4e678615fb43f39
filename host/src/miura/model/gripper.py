"""The three-finger gripper (model.md section 6): finger frames and the one-servo finger bend.

Finger j (segment j) stands on the base at radius bR and azimuth psi_j = 360 deg * j / segments
(0, 120, 240 deg for three fingers), bending in its own radial plane with side 1 facing the
gripper's axis, so a positive bend (x > 0) closes the finger.
"""

from __future__ import annotations

import math
from typing import overload

import numpy as np
import numpy.typing as npt

from miura.model import tendon
from miura.model.design import Design, DesignError
from miura.model.kinematics import check_betas

FloatArray = npt.NDArray[np.float64]


def finger_azimuth(design: Design, j: int) -> float:
    """psi_j (rad) of finger j."""
    if not 0 <= j < design.segments:
        raise DesignError("seg", f"design {design.name!r} has fingers 0..{design.segments - 1}, not {j}")
    return 2.0 * math.pi * j / design.segments


def finger_azimuths(design: Design) -> tuple[float, ...]:
    return tuple(finger_azimuth(design, j) for j in range(design.segments))


@overload
def finger_rho(design: Design, x: float) -> float: ...


@overload
def finger_rho(design: Design, x: FloatArray) -> FloatArray: ...


def finger_rho(design: Design, x: float | FloatArray) -> float | FloatArray:
    """rho = bR - x: a finger's planar lateral tip coordinate x as distance from the gripper's axis
    in its radial plane (negative once the tip has crossed the axis); the plane's other coordinate is y."""
    return design.base_radius - x


@overload
def finger_tip_in_gripper(design: Design, j: int, x: float, y: float) -> tuple[float, float, float]: ...


@overload
def finger_tip_in_gripper(
    design: Design, j: int, x: FloatArray, y: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]: ...


def finger_tip_in_gripper(
    design: Design, j: int, x: float | FloatArray, y: float | FloatArray
) -> tuple[float, float, float] | tuple[FloatArray, FloatArray, FloatArray]:
    """Tip of finger j in the gripper frame from its planar tip (x, y): ((bR - x) cos psi, (bR - x) sin psi, y)."""
    psi = finger_azimuth(design, j)
    radial = finger_rho(design, x)
    return radial * math.cos(psi), radial * math.sin(psi), y  # type: ignore[return-value]


def bend_range(design: Design) -> tuple[float, float]:
    """(Theta_lo, Theta_hi) in rad of a finger for the design's routing."""
    return tendon.finger_bend_range(design)


def finger_bend_pose(design: Design, theta: float) -> tuple[float, float]:
    """(beta1, beta2) of a one-servo finger bent to Theta (rad) with the configured routing.

    Raises TendonError for a slack pose and Unreachable for folding angles beyond the range.
    """
    l1, l2 = tendon.finger_tendon_lengths(design, theta)
    # check_betas, not beta_from_length, so that the error names the side like IK does.
    return check_betas(design, tendon.unchecked_beta(design, l1), tendon.unchecked_beta(design, l2))
