"""The before/after figure of a calibration: where the tips were against where they should be.

Left: every validation target and the measured tip's error before (nominal model) and after
(calibrated; the same poses, so nearly the same targets), the error vectors magnified so that millimetres show on a workspace of decimetres. Right:
the distribution of the tip errors, before and after, with their RMS.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from matplotlib.figure import Figure

from miura.calibration.fit import rms

FloatArray = npt.NDArray[np.float64]


def _fit_limits(ax: Any, parts: list[FloatArray]) -> None:
    """Equal axes that hold every point and arrow end (quiver arrows do not autoscale)."""
    pts = np.concatenate(parts)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.06 * float(max(hi - lo))
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")


def error_figure(before: tuple[FloatArray, FloatArray], after: tuple[FloatArray, FloatArray], out: Path,
                 title: str, magnify: float = 10.0) -> None:
    """before, after: (targets, measured tips), each (N, 2) mm; writes a PNG."""
    err = [np.hypot(*(m - t).T) for t, m in (before, after)]
    fig = Figure(figsize=(11.0, 4.8), constrained_layout=True)
    ax, hx = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.4, 1.0]})
    ends = []
    for (t, m), colour, label in ((before, "C3", "before"), (after, "C2", "after")):
        d = (m - t) * magnify
        ax.plot(t[:, 0], t[:, 1], ".", color=colour, ms=4)
        ax.quiver(t[:, 0], t[:, 1], d[:, 0], d[:, 1], angles="xy", scale_units="xy", scale=1.0,
                  color=colour, width=0.003, label=f"target and error {label} (x{magnify:g})")
        ends += [t, t + d]
    _fit_limits(ax, ends)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title("tip error on the validation poses")
    ax.legend(fontsize=8, loc="best")
    bins = np.linspace(0.0, max(float(e.max()) for e in err) * 1.05, 25)
    hx.hist(err[0], bins=bins, color="C3", alpha=0.6, label=f"before: RMS {rms(err[0]):.2f} mm")
    hx.hist(err[1], bins=bins, color="C2", alpha=0.6, label=f"after: RMS {rms(err[1]):.2f} mm")
    hx.set_xlabel("tip error (mm)")
    hx.set_ylabel("poses")
    hx.set_title(f"after / before RMS = {rms(err[1]) / rms(err[0]):.3f}")
    hx.legend(fontsize=8)
    fig.suptitle(title)
    fig.savefig(out, dpi=110)


def sweep_figure(predicted: FloatArray, measured: FloatArray, out: Path, magnify: float = 10.0) -> None:
    """A calibration sweep: each pose's predicted tip and the measured one's error (magnified)."""
    err = np.hypot(*(measured - predicted).T)
    fig = Figure(figsize=(6.5, 5.0), constrained_layout=True)
    ax = fig.subplots()
    d = (measured - predicted) * magnify
    ax.plot(predicted[:, 0], predicted[:, 1], "k.", ms=4, label="predicted by the design")
    ax.quiver(predicted[:, 0], predicted[:, 1], d[:, 0], d[:, 1], angles="xy", scale_units="xy", scale=1.0,
              color="C3", width=0.003, label=f"measured - predicted (x{magnify:g})")
    _fit_limits(ax, [predicted, predicted + d])
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"calibration sweep: {len(err)} poses, RMS error {rms(err):.2f} mm")
    ax.legend(fontsize=8, loc="lower left")
    fig.savefig(out, dpi=110)
