"""The trials' figures (PNG): Fig. 8b for repeatability, a bar chart for the load ladder, the
success per rep for grasps, and measured against predicted waypoints for the line."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from miura.runlog import Sample  # noqa: E402


def _save(fig: Any, out: Path) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def repeatability_figure(params: dict[str, Any], samples: list[Sample], out: Path) -> None:
    """Like the paper's Fig. 8b: measured x and y per run against the theoretical lines."""
    idx = np.array([s.index + 1 for s in samples])
    xy = np.array([[s.measured["x_mm"], s.measured["y_mm"]] for s in samples], dtype=float).reshape(-1, 2)
    theo = params["theoretical_mm"]
    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for ax, k, name in ((axes[0], 0, "x"), (axes[1], 1, "y")):
        ax.plot(idx, xy[:, k], "o-", ms=4, label=f"measured {name}")
        ax.axhline(theo[k], color="r", ls="--", label=f"theoretical {name} = {theo[k]:.4f} mm")
        ax.set_ylabel(f"{name} (mm)")
        ax.legend(loc="best", fontsize=8)
        ax.grid(alpha=0.3)
    axes[1].set_xlabel("run")
    axes[0].set_title("repeated positioning")
    _save(fig, out)


def load_figure(stats: dict[str, Any], out: Path) -> None:
    levels = stats["levels"]
    masses = [lv["mass_g"] for lv in levels]
    rates = [100 * lv["success_rate"] for lv in levels]
    fig, ax = plt.subplots(figsize=(7, 4))
    bars = ax.bar([f"{m:.1f}" for m in masses], rates, color="tab:blue")
    for b, lv in zip(bars, levels):
        ax.text(b.get_x() + b.get_width() / 2, b.get_height() + 1, f"{lv['held']}/{lv['reps']}", ha="center", fontsize=8)
    ax.set_ylim(0, 110)
    ax.set_xlabel("payload mass (g)")
    ax.set_ylabel("success rate (%)")
    ax.set_title("load ladder")
    ax.grid(axis="y", alpha=0.3)
    _save(fig, out)


def grasp_figure(params: dict[str, Any], samples: list[Sample], out: Path) -> None:
    ok = np.array([bool(s.measured["success"]) for s in samples])
    idx = np.array([s.index + 1 for s in samples])
    fig, ax = plt.subplots(figsize=(7, 3))
    ax.bar(idx, np.ones_like(idx), color=np.where(ok, "tab:green", "tab:red"))
    rate = 100 * ok.mean() if ok.size else 0.0
    ax.set_title(f"grasp {params['object']}: {int(ok.sum())}/{ok.size} ({rate:.1f} %)")
    ax.set_xlabel("rep")
    ax.set_yticks([])
    _save(fig, out)


def line_figure(params: dict[str, Any], samples: list[Sample], out: Path) -> None:
    m = np.array([[s.measured["x_mm"], s.measured["y_mm"]] for s in samples], dtype=float).reshape(-1, 2)
    p = np.array(params["predicted_mm"], dtype=float)
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.plot(p[:, 0], p[:, 1], "k.--", label="predicted")
    ax.plot(m[:, 0], m[:, 1], "o", color="tab:orange", label="measured")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.legend()
    ax.grid(alpha=0.3)
    ax.set_title("straight line")
    _save(fig, out)
