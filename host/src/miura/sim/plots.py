"""PNGs of recorded scenarios: the grasp sequence and the straight-line tracking."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from miura.model.design import Design  # noqa: E402
from miura.sim.contact import END_FACE_POINTS  # noqa: E402
from miura.sim.objects import SimObject  # noqa: E402
from miura.sim.scenarios import GraspRecord, LineRecord  # noqa: E402


def plot_grasp(rec: GraspRecord, design: Design, obj: SimObject | None, out: Path) -> None:
    fig = plt.figure(figsize=(12.0, 4.8), constrained_layout=True)
    grid = fig.add_gridspec(1, 4, width_ratios=[1.0, 1.0, 1.0, 1.8])
    for k, label in enumerate(("open", "secured", "released")):
        ax = fig.add_subplot(grid[0, k])
        # Side view: the plane of finger 0 (x toward the finger, z up), fingers 1, 2 projected.
        if obj is not None:
            xs, zs = np.meshgrid(np.linspace(-60, 60, 241), np.linspace(0, 200, 401))
            pts = np.stack([xs, np.zeros_like(xs), zs], axis=-1)
            ax.contourf(xs, zs, obj.sdf(pts), levels=[-1e9, 0.0], colors=["#f2b134"])
        for j, p in enumerate(rec.snapshots.get(label, [])):
            if len(p):
                inner = p[:-END_FACE_POINTS]  # the inner tendon line: the side that meets the object
                ax.plot(inner[:, 0], inner[:, 2], "-", lw=2, color=f"C{j}", label=f"finger {j} (inner side)")
        ax.set_aspect("equal")
        ax.set_xlim(-70, 70)
        ax.set_ylim(0, 200)
        ax.set_title(label)
        ax.set_xlabel("x (mm)")
        if k == 0:
            ax.set_ylabel("z (mm)")
            ax.legend(fontsize=7, loc="lower left")
    ax = fig.add_subplot(grid[0, 3])
    th = np.array(rec.theta_deg)
    t = np.array(rec.t)
    for j in range(th.shape[1] if th.size else 0):
        ax.plot(t, th[:, j], color=f"C{j}", label=f"finger {j}")
        c = rec.contact_theta_deg[j] if j < len(rec.contact_theta_deg) else None
        if c is not None:
            ax.axhline(c, color=f"C{j}", ls=":", lw=0.8)
    top = ax.get_ylim()[1] if th.size else 1.0
    for k, (when, phase) in enumerate(rec.phases):
        ax.axvline(when, color="0.7", lw=0.8)
        ax.text(when, top * (0.98 - 0.12 * (k % 2)), phase, rotation=90, va="top", ha="right", fontsize=7)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("finger bend Theta (deg)")
    ax.set_title("grasp cycle (dotted: bend at first contact)")
    ax.legend(fontsize=8)
    fig.suptitle(f"{design.name}: grasp of {obj.describe() if obj else 'nothing'}")
    fig.savefig(out, dpi=110)
    plt.close(fig)


def plot_line(rec: LineRecord, design: Design, out: Path) -> None:
    from miura.workspace.boundary import outline

    fig, (ax, ax_e) = plt.subplots(1, 2, figsize=(11.0, 4.8), constrained_layout=True,
                                   gridspec_kw={"width_ratios": [1.0, 1.3]})
    ox, oy = outline(design, per_edge=400)
    ax.fill(ox, oy, color="0.92", label="workspace")
    ax.plot(ox, oy, color="0.6", lw=0.8)
    wp = np.array(rec.waypoints)
    tip = np.array(rec.tip)
    ax.plot(wp[:, 0], wp[:, 1], "o", ms=3, color="C3", label="waypoints")
    ax.plot(tip[:, 0], tip[:, 1], "-", color="C0", lw=1.2, label="tip (plant)")
    ax.plot([0.0], [0.0], "k^", label="base")
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title(f"{design.name}: straight line through the controller")
    d = np.array(rec.end) - np.array(rec.start)
    normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    dev = (tip - np.array(rec.start)) @ normal
    ax_e.plot(np.array(rec.t) - rec.t[0], dev, color="C0")
    ax_e.axhline(0.0, color="0.5", lw=0.8)
    ax_e.set_xlabel("time (s)")
    ax_e.set_ylabel("deviation from the line (mm)")
    ax_e.set_title(f"max |deviation| {rec.max_dev_mm:.3f} mm ({rec.planner})")
    fig.savefig(out, dpi=110)
    plt.close(fig)
