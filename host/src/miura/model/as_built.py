"""The rig as built: a design plus the few numbers by which a real rig differs from it.

A design says what the rig should be; the built rig has its own effective unit height m*h and
tendon offset r_d, servos whose true zero (the angle at the rest pose) and effective pulley radius
differ from the design's, tendons that stretch under load, and it is measured in a frame that is
not exactly the model's. ``AsBuilt`` holds those numbers; ``tips`` maps servo angles to measured
tips through the design's own formulas (model/tendon.py, model/kinematics.py). It is what the
calibration fits (miura.calibration) and what the simulated rig can be built as (miura.sim.as_built).

The chain, per segment, servo angle q (deg) of each side:

- wound tendon w = sign (q - q0) r_p k (tendon.wound, k the servo's pulley scale);
- commanded lengths: a two-servo segment has L_i = L0 - w_i; a one-servo finger has
  (L0 - w, L0 + w) when antagonistic and (L0 - max(w, 0), L0) with a single tendon; L0 is the
  rest length of the as-built tube, H(beta_rest) with its own m*h;
- stretch: bending the tube takes tension in the tendon on the inner side, in proportion to the
  bend (a tube with linear bending stiffness), and that tendon stretches by ``stretch * |Theta|``
  (mm per rad: its compliance per unit tension times the tension per rad of bend); the other
  tendon carries no more than its pretension. With Theta = (L2 - L1) / (2 r_d) that gives, in
  closed form, Theta = (L2c - L1c) / (2 r_d + stretch) and the arc s = (L1c + L2c)/2 + stretch |Theta|/2.
  Unlike a pulley scale or a zero it couples the two sides and lengthens the arc, so a fit can tell it apart;
- folding angles beta_i from L_i = s -+ r_d Theta (tendon.unchecked_betas), held at the folding
  limits (the tube cannot fold further), then the planar tip (kinematics.fk);
- the measuring frame: (x, y) rotated by ``frame_rot`` and shifted by (frame_x, frame_y).

The nominal rig (``AsBuilt.nominal(design)``) reproduces the design's own tendon model exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from miura.model import kinematics, tendon
from miura.model.design import Design

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class AsBuilt:
    """The numbers of a built rig; servo entries follow ``design.servos`` order."""

    mh: float  # effective unit height times rows, mm
    r_d: float  # tendon offset from the axis, mm
    zero_deg: tuple[float, ...]  # each servo's angle at the rest pose
    scale: tuple[float, ...]  # each servo's effective pulley radius / the design's
    stretch: float = 0.0  # elongation of the loaded tendon per rad of bend, mm/rad
    frame_x: float = 0.0  # measuring frame: origin of the model's base in it, mm
    frame_y: float = 0.0
    frame_rot: float = 0.0  # rotation of the model's axes in the measuring frame, rad

    @staticmethod
    def nominal(design: Design) -> AsBuilt:
        """The rig exactly as designed."""
        return AsBuilt(mh=design.mh, r_d=design.r_d, zero_deg=tuple(s.zero_deg for s in design.servos),
                       scale=tuple(1.0 for _ in design.servos))

    def rest_length(self, design: Design) -> float:
        """L0 of the as-built tube: H(beta_rest) is proportional to m*h."""
        return tendon.rest_length(design) * self.mh / design.mh


def segment_servos(design: Design, seg: int) -> list[int]:
    """Indices into design.servos of a segment's servos: (side 1, side 2) or (side 0,)."""
    sides = (0,) if design.kind == "gripper" else (1, 2)
    index = {(s.seg, s.side): i for i, s in enumerate(design.servos)}
    return [index[(seg, side)] for side in sides]


def commanded_lengths(design: Design, rig: AsBuilt, seg: int, q_deg: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(L1c, L2c) before stretch of segment `seg` for servo angles q_deg (N, len(design.servos))."""
    l0 = rig.rest_length(design)
    w = []
    for i in segment_servos(design, seg):
        s = design.servos[i]
        w.append(tendon.wound(q_deg[:, i], rig.zero_deg[i], float(s.sign), design.pulley_radius * rig.scale[i]))
    if design.kind != "gripper":
        return l0 - w[0], l0 - w[1]
    if design.routing == "antagonistic":
        return l0 - w[0], l0 + w[0]
    return l0 - np.maximum(w[0], 0.0), np.full_like(w[0], l0)


def segment_betas(design: Design, rig: AsBuilt, seg: int, q_deg: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Folding angles (rad) of segment `seg` at servo angles q_deg (N, len(design.servos))."""
    l1c, l2c = commanded_lengths(design, rig, seg, q_deg)
    theta = (l2c - l1c) / (2.0 * rig.r_d + rig.stretch)
    s = 0.5 * (l1c + l2c) + 0.5 * rig.stretch * np.abs(theta)
    b1 = tendon.unchecked_betas(rig, s - rig.r_d * theta)
    b2 = tendon.unchecked_betas(rig, s + rig.r_d * theta)
    return np.clip(b1, design.beta_min, design.beta_max), np.clip(b2, design.beta_min, design.beta_max)


def tips(design: Design, rig: AsBuilt, seg: IntArray, q_deg: FloatArray, measured: bool = True) -> FloatArray:
    """Planar tips (N, 2) in mm of samples measuring segment seg[k] at servo angles q_deg[k, :].

    measured=True gives them in the measuring frame, else in the model's base frame.
    """
    q = np.asarray(q_deg, dtype=np.float64).reshape(len(seg), len(design.servos))
    out = np.empty((len(seg), 2))
    for j in np.unique(seg):
        rows = seg == j
        b1, b2 = segment_betas(design, rig, int(j), q[rows])
        fk = kinematics.fk(rig, b1, b2)
        out[rows, 0], out[rows, 1] = fk.x, fk.y
    return to_measuring_frame(rig, out) if measured else out


def to_measuring_frame(rig: AsBuilt, xy: FloatArray) -> FloatArray:
    """Base-frame points (N, 2) as the measuring system sees them."""
    c, s = math.cos(rig.frame_rot), math.sin(rig.frame_rot)
    x, y = xy[:, 0], xy[:, 1]
    return np.stack([rig.frame_x + c * x - s * y, rig.frame_y + s * x + c * y], axis=1)


def from_measuring_frame(rig: AsBuilt, xy: FloatArray) -> FloatArray:
    """Measured points (N, 2) back in the model's base frame."""
    c, s = math.cos(rig.frame_rot), math.sin(rig.frame_rot)
    x, y = xy[:, 0] - rig.frame_x, xy[:, 1] - rig.frame_y
    return np.stack([c * x + s * y, -s * x + c * y], axis=1)
