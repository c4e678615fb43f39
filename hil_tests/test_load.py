"""The paper's load test in simulation: a container from 115.8 g in 50 g steps, each grasped and
held for 10 s; the simulated grip must hold the paper's range and let a clearly heavier one slip.
Results go to build/hil-artifacts/load.csv."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

from rig import Session

MASSES_G = [115.8 + 50.0 * k for k in range(6)]  # 115.8 .. 365.8 g, as on the prototype
TOO_HEAVY_G = 800.0
HOLD_S = 10.0


def lift(open_rig: Any, mass_g: float) -> tuple[bool, float]:
    s: Session = open_rig("gripper", obj="sphere", payload_g=mass_g)
    payload = s.world.payload
    assert payload is not None
    s.client.enable()
    s.client.grasp("close")
    s.client.wait_idle(timeout=30.0, poll=0.05)
    t_end = s.client.t.now() + HOLD_S
    while s.client.t.now() < t_end:
        s.wait(0.5)
        s.client.heartbeat()
    return payload.held, payload.capacity_g(s.world.plant)


def test_load_steps(open_rig: Any, artifacts: Path) -> None:
    rows = []
    for m in [*MASSES_G, TOO_HEAVY_G]:
        held, cap = lift(open_rig, m)
        rows.append((m, held, cap))
    with (artifacts / "load.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["mass_g", "held_10s", "grip_capacity_g"])
        for m, held, cap in rows:
            w.writerow([f"{m:.1f}", int(held), f"{cap:.1f}"])
    assert all(held for m, held, _ in rows if m <= MASSES_G[-1]), rows
    assert not rows[-1][1], f"{TOO_HEAVY_G} g should slip: {rows[-1]}"
