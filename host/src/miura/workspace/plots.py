"""PNG figures comparable to the paper's Figs. 5 (workspaces) and 6 (sensitivity).

Figures are built on matplotlib.figure.Figure, which renders through Agg without touching pyplot's
global state, so plotting works headless and from threads.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib import colormaps
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

from miura.model.design import Design
from miura.workspace.boundary import outline
from miura.workspace.enclosure import Enclosure
from miura.workspace.grid import Grid
from miura.workspace.montecarlo import Occ, Run, gripper_tips, sample_tips
from miura.workspace.sensitivity import Sweep
from miura.workspace.variants import LABELS

F64 = NDArray[np.float64]
CLOUD = 20_000
FINGER_COLOURS = ("tab:blue", "tab:orange", "tab:green")


def _convergence(fig: Figure, spec: Any, run: Run, unit: str, ref_label: str) -> None:
    """Two stacked panels: the estimate against samples, and its relative change and error."""
    rows = run.table()
    n = [r["samples"] for r in rows]
    top = fig.add_subplot(spec[0])
    top.semilogx(n, [r["value"] for r in rows], "o-", label="edge-corrected occupancy")
    top.semilogx(n, [r["raw"] for r in rows], ".--", alpha=0.6, label="raw occupancy")
    top.axhline(run.reference, color="k", lw=0.8, label=ref_label)
    top.set_ylabel(unit)
    top.set_title(f"convergence, {run.grid.cell:g} mm cells")
    top.legend(fontsize=8)
    low = fig.add_subplot(spec[1], sharex=top)
    low.loglog(n[1:], [r["rel_change"] for r in rows[1:]], "o-", label="|change| from the previous row")
    low.loglog(n, [abs(r["rel_error"]) for r in rows], "s--", label=f"|error| against the {ref_label}")
    low.set_xlabel("samples")
    low.set_ylabel("relative")
    low.legend(fontsize=8)


def _occupancy_image(ax: Axes, img: Occ, g: Grid, axes: tuple[int, int] = (0, 1)) -> None:
    """Occupied cells of the 2-D image ``img`` over the grid's coordinates ``axes`` (horizontal, vertical)."""
    extent = (*g.span(axes[0]), *g.span(axes[1]))
    ax.imshow(img, origin="lower", extent=extent, cmap="Blues", vmin=0, vmax=1.5, interpolation="nearest")


def planar_figure(design: Design, run: Run, path: str | Path) -> None:
    """Occupied cells with the exact outline, and the convergence of the area when measured."""
    conv = len(run.steps) > 1
    fig = Figure(figsize=(11 if conv else 6, 5.5))
    grid = fig.add_gridspec(2, 2 if conv else 1)
    ax = fig.add_subplot(grid[:, 0])
    _occupancy_image(ax, run.occ.reshape(run.grid.shape), run.grid)
    x, y = outline(design)
    ax.plot(np.append(x, x[0]), np.append(y, y[0]), "k-", lw=0.8, label="image of the box edges")
    ax.plot([0.0], [0.0], "r^", label="base")
    ax.set_aspect("equal")
    ax.set_xlabel("x, lateral (mm)")
    ax.set_ylabel("y, along the base axis (mm)")
    ax.set_title(f"planar workspace: {run.value:,.0f} mm$^2$ ({run.samples:,} samples)")
    ax.legend(fontsize=8, loc="lower left")
    if conv:
        _convergence(fig, (grid[0, 1], grid[1, 1]), run, "area (mm$^2$)", "outline area")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def spatial_figure(design: Design, run: Run, path: str | Path) -> None:
    """A point cloud of the swept workspace, its half-section, and the convergence of the volume."""
    conv = len(run.steps) > 1
    cols = 3 if conv else 2
    fig = Figure(figsize=(5.2 * cols, 5.2))
    grid = fig.add_gridspec(2, cols)
    ax3 = fig.add_subplot(grid[:, 0], projection="3d")
    x, y = sample_tips(design, CLOUD)
    phi = np.random.default_rng(1).random(CLOUD) * 2.0 * math.pi
    ax3.scatter(x * np.cos(phi), x * np.sin(phi), y, c=y, s=1, cmap="viridis", alpha=0.5)
    ax3.set_xlabel("X (mm)")
    ax3.set_ylabel("Y (mm)")
    ax3.set_zlabel("Z (mm)")
    ax3.set_title(f"spatial workspace: {run.value / 1e6:.3f} L ({run.samples:,} samples)")
    ax = fig.add_subplot(grid[:, 1])
    g = run.grid
    occ = run.occ.reshape(g.shape)
    # The section through the axis at phi = 0: voxels of the middle Y layer.
    mid = g.shape[1] // 2
    _occupancy_image(ax, occ[:, mid, :], g, (0, 2))
    ox, oy = outline(design)
    ax.plot(np.append(ox, ox[0]), np.append(oy, oy[0]), "k-", lw=0.8, label="planar outline")
    ax.set_aspect("equal")
    ax.set_xlabel("X (mm)")
    ax.set_ylabel("Z (mm)")
    ax.set_title("section Y = 0: voxels and outline")
    ax.legend(fontsize=8, loc="lower left")
    if conv:
        _convergence(fig, (grid[0, 2], grid[1, 2]), run, "volume (mm$^3$)", "Pappus volume")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def _sphere(ax: Axes, e: Enclosure, colour: str) -> None:
    u, v = np.meshgrid(np.linspace(0, 2 * math.pi, 24), np.linspace(0, math.pi, 12))
    ax.plot_wireframe(  # type: ignore[attr-defined]
        e.radius * np.cos(u) * np.sin(v),
        e.radius * np.sin(u) * np.sin(v),
        e.centre_z + e.radius * np.cos(v),
        color=colour,
        lw=0.4,
        alpha=0.6,
    )


def gripper_figure(design: Design, run: Run, spheres: list[Enclosure], path: str | Path) -> None:
    """The three fingertip sets in the gripper frame, and one finger's plane with the spheres."""
    conv = len(run.steps) > 1
    cols = 3 if conv else 2
    fig = Figure(figsize=(6 * cols, 5.5))
    grid = fig.add_gridspec(2, cols)
    ax3 = fig.add_subplot(grid[:, 0], projection="3d")
    for j, tips in enumerate(gripper_tips(design, CLOUD // 2)):
        ax3.scatter(tips[:, 0], tips[:, 1], tips[:, 2], s=1, alpha=0.4, color=FINGER_COLOURS[j % 3], label=f"finger {j}")
    t = np.linspace(0, 2 * math.pi, 100)
    ax3.plot(design.base_radius * np.cos(t), design.base_radius * np.sin(t), 0 * t, "k-", lw=0.8)
    if spheres:
        _sphere(ax3, spheres[0], "crimson")
    ax3.set_xlabel("X (mm)")
    ax3.set_ylabel("Y (mm)")
    ax3.set_zlabel("Z (mm)")
    ax3.set_title(f"gripper workspace: 3 x {run.reference / 3:,.0f} mm$^2$ tip sets")
    ax3.legend(fontsize=8, markerscale=6)
    ax = fig.add_subplot(grid[:, 1])
    g = run.grid
    _occupancy_image(ax, run.occ[: g.size].reshape(g.shape), g)
    ax.axvline(0.0, color="k", lw=0.6, ls=":", label="gripper axis")
    styles = ("crimson", "darkorange", "purple", "teal")
    for e, colour in zip(spheres, styles):
        circle = np.linspace(0, 2 * math.pi, 200)
        ax.plot(
            e.radius * np.cos(circle),
            e.centre_z + e.radius * np.sin(circle),
            color=colour,
            lw=1,
            label=f"{e.mode}, w = {e.half_width:g} mm: R = {e.radius:.1f} mm",
        )
    ax.set_aspect("equal")
    ax.set_xlabel("rho, distance from the axis along finger 0 (mm)")
    ax.set_ylabel("z, height above the base (mm)")
    ax.set_title("finger 0's plane: tip set and largest spheres")
    ax.legend(fontsize=7, loc="upper right")
    if conv:
        _convergence(fig, (grid[0, 2], grid[1, 2]), run, "total area (mm$^2$)", "outline area x 3")
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def sensitivity_figure(sweep: Sweep, path: str | Path) -> None:
    """Outlines per value in a finger's radial plane, and the figures against the value."""
    fig = Figure(figsize=(12, 9))
    label = LABELS[sweep.param]
    vals = [p.value for p in sweep.points]
    ax = fig.add_subplot(2, 2, 1)
    lo, hi = min(vals), max(vals)
    cm = colormaps["viridis"]
    for v, (rho, z) in zip(vals, sweep.outlines):
        c = cm(0.0 if hi == lo else (v - lo) / (hi - lo))
        ax.plot(np.append(rho, rho[0]), np.append(z, z[0]), color=c, lw=1, label=f"{v:.4g}")
    ax.axvline(0.0, color="k", lw=0.6, ls=":")
    ax.set_aspect("equal")
    ax.set_xlabel("rho, distance from the gripper axis (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_title(f"finger workspace outline vs {sweep.param}")
    ax.legend(fontsize=7, title=sweep.param, ncol=2)

    base = min(range(len(vals)), key=lambda i: abs(vals[i] - sweep.baseline))
    ax = fig.add_subplot(2, 2, 2)
    pts = sweep.points
    ax.plot(vals, [p.area / pts[base].area for p in pts], "o-", label="planar area")
    ax.plot(vals, [p.volume / pts[base].volume for p in pts], "s-", label="spatial volume")
    ax.axvline(sweep.baseline, color="grey", lw=0.6, ls="--")
    ax.set_xlabel(label)
    ax.set_ylabel(f"relative to {sweep.param} = {vals[base]:g}")
    ax.set_title("workspace size")
    ax.legend(fontsize=8)

    ax = fig.add_subplot(2, 2, 3)
    ax.plot(vals, [p.reach for p in pts], "o-", label="reach (farthest tip)")
    ax.plot(vals, [p.finger_length for p in pts], "--", label="fL = H(beta_max)")
    ax.fill_between(vals, [p.pinch_z_low for p in pts], [p.pinch_z_high for p in pts], alpha=0.25,
                    color="tab:green", label="heights where the tips meet on the axis")
    ax.axvline(sweep.baseline, color="grey", lw=0.6, ls="--")
    ax.set_xlabel(label)
    ax.set_ylabel("mm")
    ax.set_title("reach and pinch heights")
    ax.legend(fontsize=8)

    ax = fig.add_subplot(2, 2, 4)
    ax.plot(vals, [p.cage_radius for p in pts], "o-", label="enclosed sphere, backbone fingers")
    ax.plot(vals, [p.cage_radius_tube for p in pts], "s-", label="enclosed sphere, tube fingers (w = r_d)")
    ax.plot(vals, [p.tips_radius for p in pts], "^--", label="sphere the tips can touch")
    ax.axvline(sweep.baseline, color="grey", lw=0.6, ls="--")
    ax.set_xlabel(label)
    ax.set_ylabel("radius (mm)")
    ax.set_title("largest object")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
