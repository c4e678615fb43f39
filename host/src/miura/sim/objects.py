"""Objects for the simulated gripper to grasp, as signed distance functions in the gripper frame.

The gripper frame has z along the base axis (the fingers' y) and the fingers at azimuths 0, 120
and 240 degrees around it. Every object stands on the gripper's axis at height `centre_z`; a
point is inside the object where `sdf < 0`. The irregular body is lopsided on purpose, so that
the three fingers meet it at different bends (passive adaptation).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Callable

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

KINDS = ("sphere", "prism", "irregular")
NONE = "none"  # an empty gripper: a closing meets nothing and every finger stops at its limit
# The largest size that each kind may take for the default gripper with its fingers open
# (inner tendon lines at bR - r_d = 17.5 mm from the axis) is about 34 mm; these leave a
# margin so that the fingers travel a visible way (10-20 deg of bend) before they meet it.
DEFAULT_SIZE_MM = {"sphere": 16.0, "prism": 12.0, "irregular": 18.0}
DEFAULT_CENTRE_Z_MM = 95.0


class SimObject(ABC):
    """A rigid object; `size_mm` is its characteristic size (diameter, side)."""

    kind: str = ""

    def __init__(self, size_mm: float, centre_z: float = DEFAULT_CENTRE_Z_MM, mass_g: float = 50.0) -> None:
        if not size_mm > 0:
            raise ValueError(f"object size must be positive, got {size_mm} mm")
        self.size_mm = size_mm
        self.centre = np.array([0.0, 0.0, centre_z])
        self.mass_g = mass_g

    @abstractmethod
    def sdf(self, p: FloatArray) -> FloatArray:
        """Signed distance (mm) of points p (..., 3) to the surface, negative inside."""

    def describe(self) -> str:
        return f"{self.kind} {self.size_mm:g} mm at z = {self.centre[2]:g} mm"


@dataclass(frozen=True)
class _Ball:
    centre: tuple[float, float, float]
    radius: float


class Sphere(SimObject):
    kind = "sphere"

    def sdf(self, p: FloatArray) -> FloatArray:
        d: FloatArray = np.linalg.norm(p - self.centre, axis=-1) - self.size_mm / 2.0
        return d


class Prism(SimObject):
    """A square prism standing upright, side `size_mm`, 1.5 times as tall as it is wide.

    Rotated 45 degrees so that finger 0 meets a vertical edge and fingers 1 and 2 meet faces at
    different distances: the three fingers stop at different bends.
    """

    kind = "prism"

    def sdf(self, p: FloatArray) -> FloatArray:
        q = p - self.centre
        c = np.cos(np.pi / 4)
        x = c * q[..., 0] + c * q[..., 1]
        y = -c * q[..., 0] + c * q[..., 1]
        half = np.array([self.size_mm / 2, self.size_mm / 2, 0.75 * self.size_mm])
        d = np.abs(np.stack([x, y, q[..., 2]], axis=-1)) - half
        outside = np.linalg.norm(np.maximum(d, 0.0), axis=-1)
        inside = np.minimum(np.max(d, axis=-1), 0.0)
        out: FloatArray = outside + inside
        return out


class Irregular(SimObject):
    """Three overlapping balls of different sizes, off the axis: a potato-like lump."""

    kind = "irregular"

    def __init__(self, size_mm: float, centre_z: float = DEFAULT_CENTRE_Z_MM, mass_g: float = 50.0) -> None:
        super().__init__(size_mm, centre_z, mass_g)
        r = size_mm / 2.0
        self.balls = (
            _Ball((0.15 * r, 0.0, 0.0), 0.85 * r),
            _Ball((-0.25 * r, 0.30 * r, 0.35 * r), 0.60 * r),
            _Ball((-0.20 * r, -0.35 * r, -0.30 * r), 0.55 * r),
        )

    def sdf(self, p: FloatArray) -> FloatArray:
        q = p - self.centre
        ds = [np.linalg.norm(q - np.array(b.centre), axis=-1) - b.radius for b in self.balls]
        out: FloatArray = np.minimum.reduce(ds)
        return out


def object_of(spec: str | None) -> SimObject | None:
    """The object of a world's spec: None for no spec or "none" (the empty gripper)."""
    if spec is None or spec == NONE:
        return None
    return make_object(spec)


def make_object(spec: str, centre_z: float = DEFAULT_CENTRE_Z_MM) -> SimObject:
    """An object from `kind[:SIZE_MM]`, e.g. "sphere", "prism:18", "irregular:24.5"."""
    kind, _, size = spec.partition(":")
    if kind not in KINDS:
        raise ValueError(f"unknown object {kind!r}; known: {', '.join(KINDS)}")
    try:
        size_mm = float(size) if size else DEFAULT_SIZE_MM[kind]
    except ValueError:
        raise ValueError(f"object size must be a number of mm, got {size!r}") from None
    makers: dict[str, Callable[[float, float], SimObject]] = {"sphere": Sphere, "prism": Prism, "irregular": Irregular}
    return makers[kind](size_mm, centre_z)
