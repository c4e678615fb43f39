"""The modified Denavit-Hartenberg chain of one segment (model.md section 3): a cross-check only.

Joints R-P-R with rows (a_{i-1}, alpha_{i-1}, d_i, theta_i) =
(0, -pi/2, 0, theta1), (0, pi/2, d2, 0), (0, -pi/2, 0, theta3), where
theta1 = theta3 = (pi - Theta)/2 and d2 = (2/kappa) sin(Theta/2) is the chord. Frame 0 is rotated
against the bending plane: the chain's tip is (d2 sin theta1, 0, d2 cos theta1), whose first
component is the axial y and third the lateral x; the tip frame's x-axis points against the tip
tangent. The fast path is kinematics.fk; tests compare the two.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from miura.model.design import Design
from miura.model.kinematics import arc

FloatArray = npt.NDArray[np.float64]


def mdh_transform(a: FloatArray, alpha: FloatArray, d: FloatArray, theta: FloatArray) -> FloatArray:
    """Craig's link transform RotX(alpha) TransX(a) RotZ(theta) TransZ(d), shape (..., 4, 4)."""
    a, alpha, d, theta = np.broadcast_arrays(*(np.asarray(v, dtype=np.float64) for v in (a, alpha, d, theta)))
    ca, sa, ct, st = np.cos(alpha), np.sin(alpha), np.cos(theta), np.sin(theta)
    t = np.zeros((*a.shape, 4, 4))
    t[..., 0, 0], t[..., 0, 1], t[..., 0, 3] = ct, -st, a
    t[..., 1, 0], t[..., 1, 1], t[..., 1, 2], t[..., 1, 3] = st * ca, ct * ca, -sa, -sa * d
    t[..., 2, 0], t[..., 2, 1], t[..., 2, 2], t[..., 2, 3] = st * sa, ct * sa, ca, ca * d
    t[..., 3, 3] = 1.0
    return t


def dh_rows(design: Design, beta1: FloatArray, beta2: FloatArray) -> list[tuple[FloatArray, ...]]:
    """The chain's (a, alpha, d, theta) rows for folding angles (rad)."""
    s, big_theta = arc(design, np.asarray(beta1, dtype=np.float64), np.asarray(beta2, dtype=np.float64))
    kappa_form = np.abs(big_theta) > 1e-9
    with np.errstate(invalid="ignore", divide="ignore"):
        # d2 = (2/kappa) sin(Theta/2) as printed; its 0/0 at Theta = 0 is the straight tube, d2 = s.
        d2 = np.where(kappa_form, 2.0 * s / big_theta * np.sin(big_theta / 2.0), s)
    theta1 = (math.pi - big_theta) / 2.0
    zero = np.zeros_like(theta1)
    return [
        (zero, zero - math.pi / 2.0, zero, theta1),
        (zero, zero + math.pi / 2.0, d2, zero),
        (zero, zero - math.pi / 2.0, zero, theta1),
    ]


def chain(design: Design, beta1: FloatArray, beta2: FloatArray) -> FloatArray:
    """Base-to-tip homogeneous transform, shape (..., 4, 4)."""
    rows = dh_rows(design, beta1, beta2)
    t = mdh_transform(*rows[0])
    for row in rows[1:]:
        t = t @ mdh_transform(*row)
    return t


def tip_xy(design: Design, beta1: FloatArray, beta2: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Tip (x lateral, y axial) in the bending plane from the chain, undoing frame 0's rotation."""
    t = chain(design, beta1, beta2)
    return t[..., 2, 3], t[..., 0, 3]


def tip_tangent(design: Design, beta1: FloatArray, beta2: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Unit tip tangent (x, y) in the bending plane: minus the tip frame's x-axis."""
    t = chain(design, beta1, beta2)
    return -t[..., 2, 0], -t[..., 0, 0]
