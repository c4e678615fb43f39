"""Scenarios run through the simulated controller and recorded: the grasp cycle on an object,
and a straight line on the continuum rig. The demo prints and plots them; tests may use them.

Each takes a connected Client (in-process lockstep, or a link to the real-time program), the
simulated plant behind it (read under `lock` when another thread runs it) and a `say` callback
that narrates the steps.
"""

from __future__ import annotations

import contextlib
import math
import threading
from dataclasses import dataclass, field
from typing import Any, Callable, ContextManager

import numpy as np

from miura.client import Client
from miura.model.design import Design
from miura.sim.plant import Plant

Say = Callable[[str], None]


@dataclass
class GraspRecord:
    t: list[float] = field(default_factory=list)
    theta_deg: list[list[float]] = field(default_factory=list)  # per sample, per finger
    contact: list[list[bool]] = field(default_factory=list)
    phases: list[tuple[float, str]] = field(default_factory=list)
    snapshots: dict[str, list[np.ndarray]] = field(default_factory=dict)  # label -> finger points
    contact_theta_deg: list[float | None] = field(default_factory=list)
    final_status: dict[str, Any] = field(default_factory=dict)


@dataclass
class LineRecord:
    start: tuple[float, float]
    end: tuple[float, float]
    waypoints: list[tuple[float, float]]
    t: list[float] = field(default_factory=list)
    tip: list[tuple[float, float]] = field(default_factory=list)
    max_dev_mm: float = 0.0
    planner: str = ""


def _guard(lock: threading.Lock | None) -> ContextManager[Any]:
    return lock if lock is not None else contextlib.nullcontext()


def grasp_cycle(client: Client, plant: Plant, say: Say, hold_s: float = 2.0,
                lock: threading.Lock | None = None) -> GraspRecord:
    t = client.t
    t0 = t.now()  # times are reported from the start of the scenario, whatever the clock
    rec = GraspRecord()
    if plant.contact_map is not None:
        rec.contact_theta_deg = [None if c is None else math.degrees(c) for c in plant.contact_map.contact_theta]

    def sample(now: float) -> None:
        with _guard(lock):
            segs = plant.segs
            rec.t.append(now - t0)
            rec.theta_deg.append([math.degrees(s.theta) for s in segs])
            rec.contact.append([s.contact for s in segs])

    def snapshot(label: str) -> None:
        with _guard(lock):
            rec.snapshots[label] = [plant.finger_points(j) for j in range(len(plant.segs))]

    def on_phase(e: dict[str, Any]) -> None:
        phase = str(e.get("phase"))
        rec.phases.append((t.now() - t0, phase))
        say(f"  t = {t.now() - t0:6.2f} s  grasp phase -> {phase}")

    client.on_event("grasp", on_phase)
    client.enable()
    say("enable: torque on, fingers in the open pose")
    t.wait(0.3)
    snapshot("open")
    say("grasp close: acquisition, then the secure grasp with all fingers flexing together")
    client.grasp("close")
    deadline = t.now() + 60.0
    while True:
        st = client.status()
        sample(t.now())
        if st["state"] not in ("moving", "grasping"):
            break
        if t.now() > deadline:
            raise TimeoutError("the grasp did not finish within 60 s")
        t.wait(0.02)
    snapshot("secured")
    contacts = [s["contact"] for s in st["segs"]]
    with _guard(lock):
        bends = ", ".join(f"{math.degrees(s.theta):.1f}" for s in plant.segs)
    say(f"  grasp done: contact per finger {contacts}; bends {bends} deg")
    end = t.now() + hold_s
    while t.now() < end:
        t.wait(0.05)
        client.heartbeat()
        sample(t.now())
    say(f"  held for {hold_s:.1f} s")
    client.grasp("open")
    say("grasp open: release and return to the open pose")
    deadline = t.now() + 60.0
    while True:
        st = client.status()
        sample(t.now())
        if st["state"] not in ("moving", "grasping") or t.now() > deadline:
            break
        t.wait(0.02)
    rec.final_status = st
    snapshot("released")
    return rec


def _line_commands(design: Design, start: tuple[float, float], end: tuple[float, float], steps: int) -> tuple[list[dict[str, Any]], list[tuple[float, float]], str]:
    try:
        from miura.planning import paths
        from miura.planning.plan import beta_commands, plan_path, tip_of

        plan = plan_path(design, paths.line(start, end, steps))
        xs, ys = tip_of(design, plan)
        return [c.request() for c in beta_commands(plan, seg=0)], list(zip(xs.tolist(), ys.tolist())), "miura.planning"
    except ImportError:
        pts = [(start[0] + (end[0] - start[0]) * k / steps, start[1] + (end[1] - start[1]) * k / steps) for k in range(steps + 1)]
        return [{"cmd": "move", "seg": 0, "x": x, "y": y, "ms": 150} for x, y in pts[1:]], pts, "plain IK waypoints"


def straight_line(client: Client, plant: Plant, say: Say, start: tuple[float, float] = (-50.0, 150.0),
                  end: tuple[float, float] = (50.0, 150.0), steps: int = 20,
                  lock: threading.Lock | None = None) -> LineRecord:
    t = client.t
    design = plant.design
    cmds, waypoints, planner = _line_commands(design, start, end, steps)
    rec = LineRecord(start, end, waypoints, planner=planner)
    client.enable()
    say(f"move to the start ({start[0]:g}, {start[1]:g}) mm")
    client.move(0, *start, ms=800)
    client.wait_idle(timeout=5.0)
    say(f"straight line to ({end[0]:g}, {end[1]:g}) mm: {len(cmds)} timed commands from {planner}")

    def sample(now: float) -> None:
        with _guard(lock):
            rec.t.append(now)
            rec.tip.append(plant.tip(0))

    client.play(cmds, sample=sample, period=0.01)
    client.wait_idle(timeout=5.0)
    sample(t.now())
    tip = np.array(rec.tip)
    d = np.array(end) - np.array(start)
    normal = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    rec.max_dev_mm = float(np.max(np.abs((tip - np.array(start)) @ normal)))
    say(f"  line done in {rec.t[-1] - rec.t[0]:.2f} s; largest deviation from the line {rec.max_dev_mm:.3f} mm")
    return rec
