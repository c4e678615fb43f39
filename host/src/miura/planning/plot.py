"""PNG of a plan: the path in the segment's workspace, and beta1/beta2 and their rates against time."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402
import numpy.typing as npt  # noqa: E402

from miura.model.design import Design  # noqa: E402
from miura.model.kinematics import fk  # noqa: E402
from miura.planning.plan import Plan  # noqa: E402
from miura.planning.timing import segment_velocities  # noqa: E402

FloatArray = npt.NDArray[np.float64]

# Points per edge of the folding-angle box when tracing the workspace outline.
OUTLINE_POINTS = 200


def workspace_outline(design: Design) -> tuple[FloatArray, FloatArray]:
    """Image of the boundary of [beta_min, beta_max]^2: the outline of the planar workspace."""
    lo, hi = design.beta_min, design.beta_max
    u = np.linspace(lo, hi, OUTLINE_POINTS)
    b1 = np.concatenate([u, np.full_like(u, hi), u[::-1], np.full_like(u, lo)])
    b2 = np.concatenate([np.full_like(u, lo), u, np.full_like(u, hi), u[::-1]])
    tip = fk(design, b1, b2)
    return tip.x, tip.y


def plot_plan(design: Design, plan: Plan, out: str | Path, title: str = "") -> None:
    fig = plt.figure(figsize=(11.0, 5.5), constrained_layout=True)
    grid = fig.add_gridspec(2, 2, width_ratios=[1.0, 1.3])
    ax_ws = fig.add_subplot(grid[:, 0])
    ax_b = fig.add_subplot(grid[0, 1])
    ax_v = fig.add_subplot(grid[1, 1], sharex=ax_b)

    ox, oy = workspace_outline(design)
    ax_ws.fill(ox, oy, color="0.92", label="workspace")
    ax_ws.plot(ox, oy, color="0.6", lw=0.8)
    ax_ws.plot(plan.path.x, plan.path.y, "-", color="C3", lw=1.5, label="path")
    ax_ws.plot(plan.path.x, plan.path.y, ".", color="C3", ms=3)
    ax_ws.plot(plan.path.x[:1], plan.path.y[:1], "o", color="C2", label="start")
    ax_ws.plot(plan.path.x[-1:], plan.path.y[-1:], "s", color="C3", label="end")
    ax_ws.plot([0.0], [0.0], "k^", label="base")
    ax_ws.set_aspect("equal")
    ax_ws.set_xlabel("x (mm), toward side 1")
    ax_ws.set_ylabel("y (mm), along the base axis")
    ax_ws.set_title(f"{plan.path.kind}, {plan.path.length:.1f} mm, {len(plan.path)} samples")
    ax_ws.legend(loc="lower left", fontsize=8)

    t = plan.t
    ax_b.plot(t, np.degrees(plan.beta1), ".-", ms=3, label="beta1")
    ax_b.plot(t, np.degrees(plan.beta2), ".-", ms=3, label="beta2")
    for lim in (design.beta_min, design.beta_max):
        ax_b.axhline(np.degrees(lim), color="0.5", ls=":", lw=0.8)
    ax_b.set_ylabel("folding angle (deg)")
    ax_b.set_title(f"duration {plan.duration:.3f} s")
    ax_b.legend(fontsize=8)

    if len(plan.tau):
        q = np.degrees(np.column_stack([plan.beta1, plan.beta2]))
        v = segment_velocities(q, plan.tau)
        edges = np.concatenate([t[:1], t[1:]])
        for j, name in enumerate(("dbeta1/dt", "dbeta2/dt")):
            ax_v.stairs(v[:, j], edges, label=name, color=f"C{j}")
    vmax = plan.limits.vmax_deg_s
    for sign in (1.0, -1.0):
        ax_v.axhline(sign * vmax, color="k", ls="--", lw=0.8)
    ax_v.set_xlabel("time (s)")
    ax_v.set_ylabel("rate (deg/s)")
    ax_v.legend(fontsize=8, loc="upper left")
    if plan.limits.tendon_vmax_mm_s is not None and len(plan.tau):
        # With tendon limits the tendons may be what binds: show their rates against their limit.
        ax_l = ax_v.twinx()
        lengths = plan.joints(design)[:, 2:]
        vl = segment_velocities(lengths, plan.tau)
        for j, name in enumerate(("dL1/dt", "dL2/dt")):
            ax_l.stairs(vl[:, j], np.concatenate([t[:1], t[1:]]), label=name, color=f"C{j + 2}", ls=":")
        for sign in (1.0, -1.0):
            ax_l.axhline(sign * plan.limits.tendon_vmax_mm_s, color="C2", ls="-.", lw=0.8)
        ax_l.set_ylabel("tendon rate (mm/s)")
        ax_l.legend(fontsize=8, loc="lower right")
    if title:
        fig.suptitle(title)
    fig.savefig(out, dpi=110)
    plt.close(fig)
