"""Fit data: which segment each sample measured, the servo angles it commanded, the tip it measured.

Whatever logs the samples (the trial runner's run log, a CSV of your own), a ``SampleReader``
turns one run into ``Samples``; the fit sees nothing else. Commanded folding angles or bends are
turned into servo angles with the design the controller ran, which is exactly what the
controller commanded (model/tendon.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

from miura.model import tendon
from miura.model.design import Design

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int64]
# Servo angles closer than this (deg) are the same pose when counting distinct poses.
POSE_RESOLUTION_DEG = 1e-3


class SampleError(ValueError):
    """Runs that cannot be fitted together (another design, no samples)."""


@dataclass(frozen=True)
class Samples:
    """N samples of one design: seg (N,), q_deg (N, len(design.servos)), tip (N, 2) measured, mm."""

    design: Design
    seg: IntArray
    q_deg: FloatArray
    tip: FloatArray
    runs: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        n = len(self.seg)
        if self.q_deg.shape != (n, len(self.design.servos)) or self.tip.shape != (n, 2):
            raise SampleError(f"samples disagree in shape: seg {self.seg.shape}, q {self.q_deg.shape}, "
                              f"tip {self.tip.shape} for {len(self.design.servos)} servos")
        if n and not (0 <= int(self.seg.min()) and int(self.seg.max()) < self.design.segments):
            raise SampleError(f"a sample names a segment outside 0..{self.design.segments - 1}")

    def __len__(self) -> int:
        return len(self.seg)

    def distinct_poses(self) -> int:
        """Samples at different servo angles (repeats of one pose add no information on the model)."""
        key = np.round(self.q_deg / POSE_RESOLUTION_DEG).astype(np.int64)
        return len({(int(s), *row) for s, row in zip(self.seg, key.tolist())})


class SampleReader(Protocol):
    """Reads the samples of one logged run (a path or a run id)."""

    def read(self, run: str) -> Samples: ...


def concat(parts: list[Samples]) -> Samples:
    """The samples of several runs of one design."""
    if not parts:
        raise SampleError("no runs given")
    d = parts[0].design
    for p in parts[1:]:
        if p.design != d:
            raise SampleError(f"runs {p.runs} used design {p.design.name!r}, not {d.name!r} as {parts[0].runs}: "
                              "fit the runs of one design together")
    return Samples(d, np.concatenate([p.seg for p in parts]), np.concatenate([p.q_deg for p in parts]),
                   np.concatenate([p.tip for p in parts]), tuple(r for p in parts for r in p.runs))


def servo_angles(design: Design, seg: int, beta: tuple[float, float] | None = None,
                 theta: float | None = None) -> FloatArray:
    """Servo angles (deg, every servo of the design) that command segment `seg` to folding angles
    beta (rad, two-servo segment) or bend theta (rad, finger); the other servos at their zeros."""
    q = np.array([s.zero_deg for s in design.servos], dtype=np.float64)
    for i, s in enumerate(design.servos):
        if s.seg != seg:
            continue
        if s.side == 0:
            if theta is None:
                raise SampleError(f"segment {seg} is a finger: give its bend theta")
            q[i] = tendon.finger_servo_angle_deg(design, s, theta)
        else:
            if beta is None:
                raise SampleError(f"segment {seg} has two servos: give its folding angles beta")
            q[i] = tendon.servo_angle_deg(design, s, beta[s.side - 1])
    return q
