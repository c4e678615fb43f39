"""Play a plan on a controller: to the start pose, then each timed command when the previous
one's planned time is up (Client.play: one request in flight, heartbeats in long gaps), with a
tip measurement after each command when a tip source is given, and a stop on Ctrl-C or on any
failure midway.

The tracking error of a step is the distance between the measured tip and the plan's waypoint
where that command ends (the plan's tip, not the controller's estimate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

from miura.client import Client
from miura.playback.plan_file import PlayablePlan

# (command index, the controller's status then) -> the measured tip, mm
Measure = Callable[[int, dict[str, Any]], tuple[float, float]]
START_TIMEOUT_S = 30.0


@dataclass
class PlayReport:
    commands: int
    planned_ms: int
    done: int = 0
    interrupted: bool = False
    elapsed_s: float = 0.0
    errors_mm: list[float] = field(default_factory=list)
    final_status: dict[str, Any] | None = None

    def tracking(self) -> dict[str, float] | None:
        """max, mean and rms of the tracking error, mm (None without measurements)."""
        e = self.errors_mm
        if not e:
            return None
        return {"samples": float(len(e)), "max_mm": max(e), "mean_mm": sum(e) / len(e),
                "rms_mm": math.sqrt(sum(v * v for v in e) / len(e))}


def play(client: Client, plan: PlayablePlan, on_step: Callable[[int], None] | None = None,
         measure: Measure | None = None) -> PlayReport:
    """Play `plan`; on KeyboardInterrupt the controller is told to stop and the report says so."""
    report = PlayReport(len(plan.commands), plan.planned_ms)
    t0 = client.t.now()

    def done(index: int) -> None:
        report.done = index + 1
        if measure is not None:
            st = client.status()
            mx, my = measure(index, st)
            if plan.tips is not None:
                px, py = plan.tips[index]
                report.errors_mm.append(math.hypot(mx - px, my - py))
        if on_step is not None:
            on_step(index)

    try:
        if plan.start is not None:
            client.request(str(plan.start["cmd"]), **{k: v for k, v in plan.start.items() if k != "cmd"})
            client.wait_settled(timeout=START_TIMEOUT_S)
        t0 = client.t.now()
        client.play(plan.commands, on_done=done)
        report.final_status = client.wait_settled(timeout=START_TIMEOUT_S)
    except KeyboardInterrupt:
        report.interrupted = True
        client.stop()
        report.final_status = client.status()
    except Exception:
        # A failed measurement or a refused command: nothing more is sent, so stop what is running.
        try:
            client.stop()
        except Exception:  # the link itself may be what failed; the first error is the one to see
            pass
        raise
    report.elapsed_s = client.t.now() - t0
    return report
