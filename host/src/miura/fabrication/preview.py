"""PNG previews (matplotlib Agg): the crease pattern in its colours, the folded tube in 3-D."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

from miura.fabrication.crease_pattern import CreasePattern, LineKind  # noqa: E402
from miura.fabrication.folded_mesh import TriMesh  # noqa: E402

_STYLE = {
    LineKind.MOUNTAIN: ("#d62728", (0, (6, 1.5, 1, 1.5)), "mountain"),
    LineKind.VALLEY: ("#1f77b4", (0, (3, 1.5)), "valley"),
    LineKind.CUT: ("#000000", "solid", "cut"),
}


def pattern_png(cp: CreasePattern, out: str | Path, title: str = "") -> None:
    scale = 10.0 / max(cp.width + cp.tab, cp.height)
    fig, ax = plt.subplots(figsize=((cp.width + cp.tab) * scale + 1.0, cp.height * scale + 1.2), constrained_layout=True)
    for kind, (color, dash, label) in _STYLE.items():
        p, q = cp.select(kind=kind)
        segs = np.stack([p, q], axis=1)
        ax.add_collection(LineCollection(list(segs), colors=color, linestyles=dash, linewidths=0.9, label=label))
    tp, tq = cp.select(role="tab")
    for k in range(0, len(tp), 3):
        pts = np.array([tp[k], tq[k], tq[k + 1], tq[k + 2]])
        ax.fill(pts[:, 0], pts[:, 1], color="0.85", zorder=0)
    ax.set_xlim(-2.0, cp.width + cp.tab + 2.0)
    ax.set_ylim(cp.height + 2.0, -2.0)  # sheet y points down, as in the SVG
    ax.set_aspect("equal")
    ax.set_xlabel("mm (around the tube)")
    ax.set_ylabel("mm (along the axis)")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=3, fontsize=8)
    if title:
        ax.set_title(title, fontsize=9)
    fig.savefig(out, dpi=100)
    plt.close(fig)


def mesh_png(mesh: TriMesh, out: str | Path, title: str = "") -> None:
    fig = plt.figure(figsize=(6.0, 7.0), constrained_layout=True)
    ax = fig.add_subplot(projection="3d")
    tris = mesh.vertices[mesh.faces]
    normals = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    unit = np.divide(normals, norm, out=np.zeros_like(normals), where=norm > 0.0)
    light = np.array([0.4, -0.6, 0.7]) / np.linalg.norm([0.4, -0.6, 0.7])
    shade = 0.35 + 0.6 * np.clip(unit @ light, 0.0, 1.0)
    colors = np.column_stack([shade * 0.85, shade * 0.75, shade * 0.55, np.ones_like(shade)])
    ax.add_collection3d(Poly3DCollection(list(tris), facecolors=colors, edgecolors=(0, 0, 0, 0.25), linewidths=0.2))
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    half = 0.5 * float(np.max(hi - lo))
    mid = 0.5 * (lo + hi)
    ax.set_xlim(mid[0] - half, mid[0] + half)
    ax.set_ylim(mid[1] - half, mid[1] + half)
    ax.set_zlim(mid[2] - half, mid[2] + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    if title:
        ax.set_title(title, fontsize=9)
    fig.savefig(out, dpi=100)
    plt.close(fig)
