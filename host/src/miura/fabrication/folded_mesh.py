"""The tube folded to a uniform folding angle beta, as a triangle mesh (mm, z along the axis).

Vertex construction (this project's reading of model.md sections 1 and 2):

- outer rings j = 0..m: the outer n-gon, circumradius r_d, vertices at angles 2 pi i / n, at
  height z = j dz, with dz = H(beta)/m = 2 h sin(beta/2) the axial width of one unit row
  (model.tube_length). Vertex i = 0 lies on +x, where the tendon of side 1 runs, so the two
  lateral edges of the bending plane are vertex lines of the mesh;
- inner rings j = 0..m-1: the inner n-gon, circumradius r1, at the centre line of each row,
  z = (j + 1/2) dz, turned about the axis by the facet rotation theta(beta) = 2 pi cos(beta/2)/n
  (model.facet_rotation) against the outer rings, so vertex i is at 2 pi i/n + theta(beta).
  The rotation is the same in every row: facets turn back and forth, the tube does not twist.

Each facet between an outer edge (O_i, O_i+1) and the inner edge (I_i, I_i+1) of the same index
is split into two triangles along the diagonal O_i+1 - I_i, the short one for a positive turn;
the same for the facets between an inner ring and the outer ring above it. Ring indices wrap
modulo n, so the mesh closes around the circumference by construction: the last facet of a ring
shares its edge with the first. Triangles are wound counterclockwise seen from outside (normals
point outward). ``caps=True`` closes both ends with a fan over the outer n-gon, which makes the
mesh watertight (every edge shared by exactly two triangles), for printing or volume checks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from miura.model.design import Design
from miura.model.kinematics import Unreachable, check_betas

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]


@dataclass(frozen=True)
class TriMesh:
    vertices: FloatArray  # (V, 3) mm
    faces: IntArray  # (F, 3) indices into vertices, counterclockwise seen from outside

    @property
    def triangles(self) -> FloatArray:
        """(F, 3, 3): the corner coordinates of each face."""
        return self.vertices[self.faces]


def outer_index(n: int, j: int | IntArray, i: int | IntArray) -> IntArray:
    """Index of vertex i of outer ring j (rings interleave: outer j, inner j, outer j+1, ...)."""
    return np.asarray(2 * n * np.asarray(j) + np.mod(i, n), dtype=np.int64)


def inner_index(n: int, j: int | IntArray, i: int | IntArray) -> IntArray:
    return np.asarray(2 * n * np.asarray(j) + n + np.mod(i, n), dtype=np.int64)


def _ring(radius: float, angles: FloatArray, z: float) -> FloatArray:
    return np.column_stack([radius * np.cos(angles), radius * np.sin(angles), np.full_like(angles, z)])


def folded_tube(design: Design, beta: float, caps: bool = False) -> TriMesh:
    """Mesh of the tube with every unit folded to beta (rad, inside the folding range)."""
    try:
        b, _ = check_betas(design, beta, beta)
    except Unreachable as exc:
        # check_betas speaks of beta1; here one angle folds every unit.
        limit = exc.limit.replace("beta1", "beta")
        raise Unreachable(limit, str(exc).split(": ", 1)[1].replace("beta1", "beta")) from exc
    n, m = design.crease.n, design.crease.m
    dz = design.tube_length(b) / m
    turn = design.facet_rotation(b)
    phi = 2.0 * np.pi * np.arange(n) / n
    rings = []
    for row in range(m + 1):
        rings.append(_ring(design.r_d, phi, row * dz))
        if row < m:
            rings.append(_ring(design.r1, phi + turn, (row + 0.5) * dz))
    vertices = np.vstack(rings)

    i = np.arange(n)[None, :]
    j = np.arange(m)[:, None]
    o0, o1 = outer_index(n, j, i), outer_index(n, j, i + 1)
    c0, c1 = inner_index(n, j, i), inner_index(n, j, i + 1)
    u0, u1 = outer_index(n, j + 1, i), outer_index(n, j + 1, i + 1)
    faces = [
        np.stack([o0, o1, c0], axis=-1),  # lower facet: outer ring j up to inner ring j
        np.stack([o1, c1, c0], axis=-1),
        np.stack([c0, c1, u1], axis=-1),  # upper facet: inner ring j up to outer ring j+1
        np.stack([c0, u1, u0], axis=-1),
    ]
    tri = np.concatenate([f.reshape(-1, 3) for f in faces])
    if caps:
        k = np.arange(1, n - 1)
        bottom = np.column_stack([outer_index(n, 0, 0) + 0 * k, outer_index(n, 0, k + 1), outer_index(n, 0, k)])
        top = np.column_stack([outer_index(n, m, 0) + 0 * k, outer_index(n, m, k), outer_index(n, m, k + 1)])
        tri = np.concatenate([tri, bottom, top])
    return TriMesh(vertices, tri.astype(np.int64))
