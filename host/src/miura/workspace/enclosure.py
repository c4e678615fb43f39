"""The largest object the three fingers can enclose, and the largest their tips can touch.

The object is a sphere of radius R centred on the gripper axis at height zc above the base
(the palm, the plane z = 0). All three fingers take the same pose (beta1, beta2): a sphere on the
axis sees every finger alike, so one finger's radial plane (rho = distance from the axis along
its azimuth, z) decides. A finger is a body of half-width w around its backbone. Every mode asks

1. no penetration: R <= dist(centre, backbone) - w, and R <= zc (clear of the palm);
2. no finger collision: every backbone point keeps rho >= 2 w / sqrt(3) (neighbouring fingers
   at 120 deg then stay >= 2 w apart; with w = 0, the backbones do not cross the axis);

and then

- ``cage`` (the largest object the fingers can *enclose*): the fingers overhang the sphere, some
  backbone point above its centre (z > zc) lying nearer the axis than R + w, so that it cannot
  leave along the axis without pushing a finger open. R is the largest sphere that fits the cage
  of palm and fingers at that pose (it touches a finger or the palm).
- ``tips`` (the largest object the three fingertips can *touch* at once): the tip is the finger's
  point nearest the centre, it touches the sphere (R = dist(centre, tip) - w) and it is at or above
  the sphere's equator (z_tip >= zc), so that the three contact forces do not push the sphere out
  along the axis.

R is maximised over the poses (the folding box, or only the poses a one-servo finger can command)
and centres. w = 0 models the fingers by their backbones, as the kinematics does; w = r_d takes
the tube's outer circumradius as its half-width (an upper bound on its bulk, so a lower bound on
R). This is not a full caging analysis: escape between two fingers is not checked.

The backbone is sampled at its unit-row boundaries: the tip of the first k rows is the FK tip of
the same folding angles on a k-row tube (the model's own FK, nothing re-derived). The rows' chords
lie on the concave side of the arc, towards the sphere, so R is conservative by at most the arc's
sagitta over one row, (s/m)^2 kappa / 8.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from miura.model.design import Design
from miura.model.gripper import bend_range, finger_bend_pose, finger_rho
from miura.model.kinematics import Unreachable, fk
from miura.model.tendon import TendonError

F64 = NDArray[np.float64]

MODES = ("cage", "tips")
POSE_SETS = ("box", "servo")


@dataclass(frozen=True)
class Enclosure:
    """The largest sphere of one mode; lengths mm, angles deg.

    ``limited_by`` says what it touches: "fingers", "palm", or "none" when no pose qualifies.
    """

    mode: str
    poses: str
    half_width: float
    radius: float
    centre_z: float
    beta1_deg: float
    beta2_deg: float
    tip_rho: float
    tip_z: float
    limited_by: str


def backbone(design: Design, beta1: F64, beta2: F64) -> tuple[F64, F64]:
    """Backbone points (rho, z) in a finger's radial plane at the unit-row boundaries.

    Shapes (m + 1, *beta.shape); row 0 is the base (rho = bR, z = 0), row m the tip.
    """
    m = design.crease.m
    rho = np.empty((m + 1, *np.shape(beta1)))
    z = np.empty_like(rho)
    rho[0] = design.base_radius
    z[0] = 0.0
    for k in range(1, m + 1):
        sub = design if k == m else design.replace(m=k, servos=())
        tip = fk(sub, beta1, beta2)
        rho[k] = finger_rho(design, tip.x)
        z[k] = tip.y
    return rho, z


def _segment_distance(rho: F64, z: F64, zc: F64) -> F64:
    """Distance from (0, zc) to the backbone polyline; rho, z (K+1, P), zc (Z, P) -> (Z, P)."""
    best = np.full(zc.shape, np.inf)
    for k in range(rho.shape[0] - 1):
        ax, az = rho[k], z[k]
        dx, dz = rho[k + 1] - ax, z[k + 1] - az
        ll = np.where(dx * dx + dz * dz > 0.0, dx * dx + dz * dz, 1.0)
        # The centre's projection onto the segment, clamped to its ends.
        t = np.clip((-ax * dx + (zc - az) * dz) / ll, 0.0, 1.0)
        np.minimum(best, np.hypot(ax + t * dx, az + t * dz - zc), out=best)
    return best


@dataclass(frozen=True)
class _Best:
    radius: float
    centre_z: float
    clear: float
    beta1: float
    beta2: float
    tip_rho: float
    tip_z: float


def _pick(design: Design, b1: F64, b2: F64, w: float, nz: int, mode: str) -> _Best:
    """The best pose of the candidates b1, b2 (1-D) with centres on nz heights per pose."""
    rho, z = backbone(design, b1, b2)
    zt, rt = z[-1], rho[-1]
    ok = (rho.min(axis=0) >= 2.0 * w / math.sqrt(3.0)) & (zt > 0.0)
    # Centres from the palm to the tip's height: above the tip, neither mode can hold.
    zc = np.linspace(0.0, 1.0, nz)[:, None] * zt[None, :]
    clear = _segment_distance(rho, z, zc) - w
    if mode == "cage":
        r = np.minimum(clear, zc)
        overhang = np.full(zc.shape, np.inf)
        for k in range(1, rho.shape[0]):
            np.minimum(overhang, np.where(z[k][None, :] > zc, rho[k][None, :] - w, np.inf), out=overhang)
        r[overhang >= r] = -np.inf
    else:
        to_tip = np.hypot(rt[None, :], zt[None, :] - zc) - w
        # The tip must be the contact: no other backbone point nearer (to a hair), palm clear.
        r = np.where((to_tip <= clear + 1e-9) & (to_tip <= zc), to_tip, -np.inf)
    r[:, ~ok] = -np.inf
    flat = int(np.argmax(r))
    i, j = divmod(flat, r.shape[1])
    return _Best(float(r[i, j]), float(zc[i, j]), float(clear[i, j]), float(b1[j]), float(b2[j]), float(rt[j]), float(zt[j]))


def servo_poses(design: Design, count: int) -> tuple[F64, F64]:
    """Folding angles of a one-servo finger over its bend range (poses it cannot hold are skipped)."""
    t_lo, t_hi = bend_range(design)
    b1: list[float] = []
    b2: list[float] = []
    for theta in np.linspace(t_lo, t_hi, count):
        try:
            p, q = finger_bend_pose(design, float(theta))
        except (TendonError, Unreachable):
            continue
        b1.append(p)
        b2.append(q)
    return np.array(b1), np.array(b2)


def largest_sphere(
    design: Design,
    mode: str = "cage",
    half_width: float = 0.0,
    poses: str = "box",
    resolution: int = 81,
    levels: int = 4,
) -> Enclosure:
    """The largest sphere of ``mode`` (see the module docstring) by a coarse-to-fine pose search."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    if poses not in POSE_SETS:
        raise ValueError(f"poses must be one of {', '.join(POSE_SETS)}, got {poses!r}")
    if not half_width >= 0.0:
        raise ValueError(f"finger half-width must be >= 0 mm, got {half_width}")
    lo, hi = design.beta_min, design.beta_max
    nz = 65
    if poses == "box":
        g = np.linspace(lo, hi, resolution)
        b1, b2 = (a.ravel() for a in np.meshgrid(g, g, indexing="ij"))
        best = _pick(design, b1, b2, half_width, nz, mode)
        step = (hi - lo) / (resolution - 1)
        for _ in range(levels):
            # Zoom on the best pose; the window spans two coarse steps either side.
            g1 = np.clip(np.linspace(best.beta1 - 2 * step, best.beta1 + 2 * step, 21), lo, hi)
            g2 = np.clip(np.linspace(best.beta2 - 2 * step, best.beta2 + 2 * step, 21), lo, hi)
            b1, b2 = (a.ravel() for a in np.meshgrid(g1, g2, indexing="ij"))
            nz = 2 * nz - 1
            cand = _pick(design, b1, b2, half_width, nz, mode)
            if cand.radius >= best.radius:
                best = cand
            step /= 5.0
    else:
        b1, b2 = servo_poses(design, 2001)
        if b1.size == 0:
            raise ValueError(f"design {design.name!r}: a one-servo finger has no pose to command")
        best = _pick(design, b1, b2, half_width, 8 * nz + 1, mode)
    found = math.isfinite(best.radius) and best.radius > 0.0
    return Enclosure(
        mode=mode,
        poses=poses,
        half_width=half_width,
        radius=best.radius if found else 0.0,
        centre_z=best.centre_z if found else 0.0,
        beta1_deg=math.degrees(best.beta1),
        beta2_deg=math.degrees(best.beta2),
        tip_rho=best.tip_rho,
        tip_z=best.tip_z,
        limited_by=("fingers" if best.clear <= best.centre_z else "palm") if found else "none",
    )
