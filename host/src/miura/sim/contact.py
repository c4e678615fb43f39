"""Where each finger of the gripper first meets an object, as a finger bend Theta.

A finger is a stack of m unit rows; each row is nearly rigid, so its inner surface (side 1, the
side facing the gripper's axis) is a polyline through the row boundaries. The boundary after k
rows is the tip of the same tube cut to k rows (a design with m = k and the same folding angles),
so all the geometry comes from miura.model's FK. The end face closes the finger. The map is
computed once per object: the bends at which any point of the finger enters the object.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from miura.model import gripper, kinematics
from miura.model.design import Design
from miura.sim.objects import SimObject

FloatArray = npt.NDArray[np.float64]

GRID = 721  # bends sampled between the open pose and the finger's limit
SUBDIV = 4  # points per unit row on the inner line
END_FACE_POINTS = SUBDIV + 1  # the last points of `points`: the end face, inner edge to backbone


class ObjectTooBig(ValueError):
    pass


class ContactMap:
    def __init__(self, design: Design, obj: SimObject) -> None:
        self.design = design
        self.obj = obj
        _, hi = gripper.bend_range(design)
        self.thetas = np.linspace(0.0, hi, GRID)
        poses = [gripper.finger_bend_pose(design, float(t)) for t in self.thetas]
        self._b1 = np.array([p[0] for p in poses])
        self._b2 = np.array([p[1] for p in poses])
        self._planar = self._inner_points(self._b1, self._b2)  # (GRID, P, 2)
        self.contact_theta: list[float | None] = [self._first_contact(j) for j in range(design.segments)]

    def _inner_points(self, b1: FloatArray, b2: FloatArray) -> FloatArray:
        d = self.design
        m = d.crease.m
        rows = [np.stack([np.full_like(b1, d.r_d), np.zeros_like(b1)], axis=-1)]
        tip = rows[0]
        for k in range(1, m + 1):
            sub = d.replace(m=k, servos=())
            fk = kinematics.fk(sub, b1, b2)
            tip = np.stack([fk.x, fk.y], axis=-1)
            inner = tip + d.r_d * np.stack([np.cos(fk.theta), -np.sin(fk.theta)], axis=-1)
            rows.append(inner)
        pts = []
        for a, b in zip(rows[:-1], rows[1:]):
            for f in np.arange(SUBDIV) / SUBDIV:
                pts.append(a + f * (b - a))
        for f in np.linspace(0.0, 1.0, SUBDIV + 1):  # the end face, inner edge to backbone
            pts.append(rows[-1] + f * (tip - rows[-1]))
        return np.stack(pts, axis=1)

    def _in_gripper(self, j: int, planar: FloatArray) -> FloatArray:
        x, y, z = gripper.finger_tip_in_gripper(self.design, j, planar[..., 0], planar[..., 1])
        return np.stack([x, y, z], axis=-1)

    def _first_contact(self, j: int) -> float | None:
        dist = self.obj.sdf(self._in_gripper(j, self._planar)).min(axis=1)
        inside = np.nonzero(dist < 0.0)[0]
        if inside.size == 0:
            return None
        i = int(inside[0])
        if i == 0:
            raise ObjectTooBig(
                f"{self.obj.describe()} overlaps finger {j} in the open pose; choose a smaller size"
            )
        # Linear interpolation of the signed distance between the last clear and first touching bend.
        d0, d1 = float(dist[i - 1]), float(dist[i])
        f = d0 / (d0 - d1)
        return float(self.thetas[i - 1] + f * (self.thetas[i] - self.thetas[i - 1]))

    def points(self, j: int, theta: float) -> FloatArray:
        """Contact points of finger j bent to theta, in the gripper frame (for plots)."""
        b1, b2 = gripper.finger_bend_pose(self.design, theta)
        planar = self._inner_points(np.array([b1]), np.array([b2]))[0]
        return self._in_gripper(j, planar)
