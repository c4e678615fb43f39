"""The planning pipeline: path -> folding-angle waypoints -> timing -> `beta` commands.

Limits are per joint in folding-angle space (deg/s, deg/s^2 at this interface), optionally also
in tendon space (mm/s, mm/s^2 of each tendon's length L_i = H(beta_i), model.md section 3): the
timing then meets both, the tendon rows being stacked beside the folding-angle rows.

The commands follow protocol-core.md's `beta`: {"cmd": "beta", "seg", "beta": [beta1, beta2] in
degrees, "ms"}. Command k moves from waypoint k-1 to waypoint k; the first waypoint is where the
segment must already be (``include_start`` prepends a command to it with no ms, which the
controller times by its own limits). ms is each segment's duration rounded up, so that no joint
runs faster than planned; the commands' total can exceed the plan's duration by under 1 ms a step.

Only a two-servo (continuum) segment can follow an (x, y) path: a one-servo finger has one degree
of freedom (model.md section 5), so a gripper design is refused rather than driven off its path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from miura.model.design import Design
from miura.model.kinematics import fk
from miura.planning.paths import PathSamples
from miura.protocol.generated import PROTO_MS_MAX
from miura.planning.timing import time_scale
from miura.planning.waypoints import solve_path

FloatArray = npt.NDArray[np.float64]


class PlanError(ValueError):
    """A plan request that is invalid whatever the path (design kind, segment, limits)."""


@dataclass(frozen=True)
class Limits:
    """Per-joint limits; tendon limits apply only when both are given."""

    vmax_deg_s: float = 45.0
    amax_deg_s2: float = 90.0
    tendon_vmax_mm_s: float | None = None
    tendon_amax_mm_s2: float | None = None

    def __post_init__(self) -> None:
        for name in ("vmax_deg_s", "amax_deg_s2", "tendon_vmax_mm_s", "tendon_amax_mm_s2"):
            value = getattr(self, name)
            if value is None and name.startswith("tendon"):
                continue
            if value is None or not (math.isfinite(value) and value > 0.0):
                raise PlanError(f"limit {name} must be positive and finite, got {value!r}")
        if (self.tendon_vmax_mm_s is None) != (self.tendon_amax_mm_s2 is None):
            raise PlanError("tendon limits need both tendon_vmax_mm_s and tendon_amax_mm_s2")

    @property
    def tendon(self) -> bool:
        return self.tendon_vmax_mm_s is not None


@dataclass(frozen=True)
class BetaCommand:
    """One `beta` request: move seg to (beta1, beta2) degrees in ms (None: the controller's own timing)."""

    seg: int
    beta1_deg: float
    beta2_deg: float
    ms: int | None

    def request(self) -> dict[str, Any]:
        req: dict[str, Any] = {"cmd": "beta", "seg": self.seg, "beta": [self.beta1_deg, self.beta2_deg]}
        if self.ms is not None:
            req["ms"] = self.ms
        return req


@dataclass(frozen=True)
class Plan:
    """Timed waypoints: folding angles (rad) at times t (s); tau are the N-1 segment durations."""

    path: PathSamples
    beta1: FloatArray
    beta2: FloatArray
    tau: FloatArray
    limits: Limits

    @property
    def t(self) -> FloatArray:
        return np.concatenate([[0.0], np.cumsum(self.tau)])

    @property
    def duration(self) -> float:
        return float(np.sum(self.tau))

    def joints(self, design: Design) -> FloatArray:
        """The rows that were timed: (beta1, beta2) and, with tendon limits, (L1, L2)."""
        return _joints(design, self.beta1, self.beta2, self.limits)


def _joints(design: Design, beta1: FloatArray, beta2: FloatArray, limits: Limits) -> FloatArray:
    cols = [beta1, beta2]
    if limits.tendon:
        cols += [design.tube_length(beta1), design.tube_length(beta2)]
    return np.column_stack(cols)


def _joint_limits(limits: Limits) -> tuple[FloatArray, FloatArray]:
    vmax = [math.radians(limits.vmax_deg_s)] * 2
    amax = [math.radians(limits.amax_deg_s2)] * 2
    if limits.tendon_vmax_mm_s is not None and limits.tendon_amax_mm_s2 is not None:
        vmax += [limits.tendon_vmax_mm_s] * 2
        amax += [limits.tendon_amax_mm_s2] * 2
    return np.asarray(vmax), np.asarray(amax)


def check_plannable(design: Design, seg: int = 0) -> None:
    if design.kind != "continuum":
        raise PlanError(
            f"design {design.name!r} is a {design.kind}: its one-servo fingers have one degree of "
            "freedom and cannot follow an (x, y) path; plan with a continuum design"
        )
    if not 0 <= seg < design.segments:
        raise PlanError(f"seg {seg} is out of range: design {design.name!r} has segments 0..{design.segments - 1}")


def plan_path(design: Design, path: PathSamples, limits: Limits | None = None) -> Plan:
    """Waypoints of every sample, timed; raises PathUnreachable where the path leaves the workspace."""
    check_plannable(design)
    lim = limits if limits is not None else Limits()
    wp = solve_path(design, path)
    vmax, amax = _joint_limits(lim)
    tau = time_scale(_joints(design, wp.beta1, wp.beta2, lim), vmax, amax)
    return Plan(path, wp.beta1, wp.beta2, tau, lim)


def beta_commands(plan: Plan, seg: int = 0, include_start: bool = False) -> list[BetaCommand]:
    """The `beta` requests that play the plan on segment seg."""
    b1 = np.degrees(plan.beta1).tolist()
    b2 = np.degrees(plan.beta2).tolist()
    # The 1e-9 keeps an exact millisecond from rounding up to the next one through float noise.
    ms = [int(v) for v in np.ceil(plan.tau * 1000.0 - 1e-9)]
    if ms and max(ms) > PROTO_MS_MAX:
        k = ms.index(max(ms))
        raise PlanError(f"step {k} takes {ms[k]} ms, beyond the protocol's {PROTO_MS_MAX} ms: raise the limits or add steps")
    out = [BetaCommand(seg, b1[0], b2[0], None)] if include_start else []
    out += [BetaCommand(seg, b1[k + 1], b2[k + 1], max(ms[k], 1)) for k in range(len(ms))]
    return out


def tip_of(design: Design, plan: Plan) -> tuple[FloatArray, FloatArray]:
    """FK of the waypoints: where the tip is at each of them."""
    tip = fk(design, plan.beta1, plan.beta2)
    return tip.x, tip.y


def plan_to_dict(design: Design, plan: Plan, seg: int = 0) -> dict[str, Any]:
    """JSON-ready description of a plan: waypoints (degrees, mm, s) and the commands."""
    t = plan.t.tolist()
    ms = [0] + [c.ms or 0 for c in beta_commands(plan, seg)]
    waypoints = [
        {"i": i, "t_s": t[i], "x_mm": x, "y_mm": y, "beta1_deg": b1, "beta2_deg": b2, "ms": ms[i]}
        for i, (x, y, b1, b2) in enumerate(
            zip(plan.path.x.tolist(), plan.path.y.tolist(), np.degrees(plan.beta1).tolist(), np.degrees(plan.beta2).tolist())
        )
    ]
    lim = plan.limits
    return {
        "ok": True,
        "design": design.name,
        "seg": seg,
        "path": {"kind": plan.path.kind, "samples": len(plan.path), "length_mm": plan.path.length},
        "limits": {
            "vmax_deg_s": lim.vmax_deg_s,
            "amax_deg_s2": lim.amax_deg_s2,
            "tendon_vmax_mm_s": lim.tendon_vmax_mm_s,
            "tendon_amax_mm_s2": lim.tendon_amax_mm_s2,
        },
        "duration_s": plan.duration,
        "commands_ms_total": sum(ms),
        "waypoints": waypoints,
        "commands": [c.request() for c in beta_commands(plan, seg)],
    }
