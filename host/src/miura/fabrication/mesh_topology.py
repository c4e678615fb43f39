"""Welding a triangle soup and counting edge use: the checks that say a mesh is closed.

STL stores every triangle with its own three corners, so a reader gets a soup; welding merges
corners that coincide (within a tolerance) into shared vertices. Then, for a surface closed
around its circumference and open at its ends, every edge is shared by exactly two triangles
except the boundary edges, used once; a watertight mesh has none of those.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]

# Corners closer than this (mm) are one vertex: far below the mesh's edge lengths, far above
# the float32 rounding of an STL file (about 1e-5 mm at 100 mm).
WELD_TOL_MM = 1e-3


def weld(triangles: FloatArray, tol: float = WELD_TOL_MM) -> tuple[FloatArray, IntArray]:
    """(vertices, faces) from an (F, 3, 3) soup, merging corners within tol (grid-snapped)."""
    corners = triangles.reshape(-1, 3)
    keys = np.round(corners / tol).astype(np.int64)
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    return corners[first], inverse.reshape(-1, 3).astype(np.int64)


def undirected_edges(faces: IntArray) -> tuple[IntArray, IntArray]:
    """(edges (E, 2) sorted pairs, count of faces using each)."""
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    e.sort(axis=1)
    edges, counts = np.unique(e, axis=0, return_counts=True)
    return edges, counts


def boundary_edges(faces: IntArray) -> IntArray:
    edges, counts = undirected_edges(faces)
    return np.asarray(edges[counts == 1], dtype=np.int64)


def consistently_oriented(faces: IntArray) -> bool:
    """Each directed edge used at most once: neighbouring faces wind the same way."""
    e = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    return bool(np.unique(e, axis=0).shape[0] == e.shape[0])


def signed_volume(vertices: FloatArray, faces: IntArray) -> float:
    """Volume enclosed by a closed mesh (positive when normals point outward)."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)
