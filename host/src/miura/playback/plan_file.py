"""A plan as `miura plan ... --json` writes it, read back for playing.

What is used: "commands" (the timed requests, each {"cmd": "beta"|"move"|"bend", "seg": N, ...,
"ms": N}), "seg", and "waypoints" (each with x_mm, y_mm, beta1_deg, beta2_deg; waypoint 0 is the
start, waypoint k + 1 where command k ends). Anything else is ignored. Every defect is a
PlanFileError naming what is wrong.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

MOTION_CMDS = ("beta", "move", "bend")


class PlanFileError(ValueError):
    pass


@dataclass(frozen=True)
class PlayablePlan:
    seg: int
    commands: list[dict[str, Any]]
    start: dict[str, Any] | None  # the request that brings the segment to waypoint 0
    tips: list[tuple[float, float]] | None  # planned tip where each command ends, mm

    @property
    def planned_ms(self) -> int:
        return sum(int(c.get("ms", 0)) for c in self.commands)


def _number(v: Any, what: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise PlanFileError(f"{what} is not a finite number: {v!r}")
    return float(v)


def from_dict(doc: Any) -> PlayablePlan:
    if not isinstance(doc, dict):
        raise PlanFileError("a plan is one JSON object (miura plan ... --json)")
    cmds = doc.get("commands")
    if not isinstance(cmds, list) or not cmds:
        raise PlanFileError("the plan has no \"commands\" list")
    for i, c in enumerate(cmds):
        if not isinstance(c, dict) or c.get("cmd") not in MOTION_CMDS:
            raise PlanFileError(f"command {i} is not a {'/'.join(MOTION_CMDS)} request: {c!r}")
        ms = c.get("ms")
        if isinstance(ms, bool) or not isinstance(ms, int) or ms < 0:
            raise PlanFileError(f"command {i} has no whole-ms \"ms\": {c!r}")
    seg = doc.get("seg", cmds[0].get("seg", 0))
    if isinstance(seg, bool) or not isinstance(seg, int) or seg < 0:
        raise PlanFileError(f"\"seg\" is not a segment index: {seg!r}")
    start: dict[str, Any] | None = None
    tips: list[tuple[float, float]] | None = None
    wps = doc.get("waypoints")
    if wps is not None:
        if not isinstance(wps, list) or len(wps) != len(cmds) + 1 or not all(isinstance(w, dict) for w in wps):
            raise PlanFileError(f"\"waypoints\" must hold one more entry than the {len(cmds)} commands")
        w0 = wps[0]
        start = {"cmd": "beta", "seg": seg,
                 "beta": [_number(w0.get("beta1_deg"), "waypoint 0 beta1_deg"),
                          _number(w0.get("beta2_deg"), "waypoint 0 beta2_deg")]}
        tips = [(_number(w.get("x_mm"), f"waypoint {k} x_mm"), _number(w.get("y_mm"), f"waypoint {k} y_mm"))
                for k, w in enumerate(wps[1:], start=1)]
    return PlayablePlan(seg, [dict(c) for c in cmds], start, tips)


def load(path: str | Path) -> PlayablePlan:
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise PlanFileError(f"cannot read plan {str(path)!r}: {exc.strerror or exc}") from exc
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PlanFileError(f"{path}: not JSON: {exc}") from exc
    return from_dict(doc)
