"""Rig files (hil_tests/rigs/*.toml) and the session a test gets: a connected client, the rig's
design, under --target sil the simulation behind it (None elsewhere), and on a simulated rig
its fault channel (miura.sim.faults; None on real hardware unless --faults URL names one)."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from miura.client import Client
from miura.model.design import KINDS, Design, load_design
from miura.sim.faults import Faults
from miura.sim.lockstep import LockstepSim
from miura.sim.world import World
from miura.trials.link import Link
from miura.trials.session import Setup

RIG_DIR = Path(__file__).parent / "rigs"
TIPS = ("sim", "prompt", "status", "none")
JUDGES = ("sim", "prompt", "none")
_KEYS = {"name", "kind", "design", "servo", "measures_tip", "fault_injection", "objects", "move_tol_mm", "tip", "judge"}


@dataclass(frozen=True)
class Rig:
    name: str
    kind: str
    design: str
    servo: str
    measures_tip: bool
    fault_injection: bool
    objects: tuple[str, ...]
    move_tol_mm: float
    tip: str  # the trials' tip source: sim | prompt | status | cmd:PROGRAM | none
    judge: str  # who judges held/slipped: sim | prompt | cmd:PROGRAM | none
    path: Path = field(compare=False)

    def load_design(self) -> Design:
        if self.design in KINDS:
            return load_design(None, kind=self.design)
        return load_design(self.path.parent / self.design)


def load_rig(path: Path) -> Rig:
    doc: dict[str, Any] = tomllib.loads(path.read_text())
    unknown = set(doc) - _KEYS
    missing = _KEYS - set(doc)
    if unknown or missing:
        raise ValueError(f"{path}: unknown keys {sorted(unknown)}, missing keys {sorted(missing)}")
    tip, judge = str(doc["tip"]), str(doc["judge"])
    if tip not in TIPS and not (tip.startswith("cmd:") and tip[4:].strip()):
        raise ValueError(f"{path}: tip = {tip!r}; expected one of {', '.join(TIPS)} or cmd:PROGRAM")
    if judge not in JUDGES and not (judge.startswith("cmd:") and judge[4:].strip()):
        raise ValueError(f"{path}: judge = {judge!r}; expected one of {', '.join(JUDGES)} or cmd:PROGRAM")
    if "sim" in (tip, judge) and not doc["measures_tip"]:
        raise ValueError(f"{path}: tip/judge 'sim' needs the simulator (measures_tip = true)")
    return Rig(doc["name"], doc["kind"], doc["design"], doc["servo"], bool(doc["measures_tip"]),
               bool(doc["fault_injection"]), tuple(doc["objects"]), float(doc["move_tol_mm"]), tip, judge, path)


@dataclass
class Session:
    rig: Rig
    design: Design
    client: Client
    sim: LockstepSim | None
    fault_channel: Faults | None = None
    link: str = "json"  # "json" (serial, sil, qemu, native) or "can"

    @property
    def faults(self) -> Faults:
        if self.fault_channel is None:
            pytest.skip(f"needs fault injection; {self.rig.name} has no fault channel "
                        "(run `miura sim --faults` and pass --faults URL)")
        return self.fault_channel

    def needs_json(self, what: str) -> None:
        """Skips, with the reason, when the link cannot carry `what` (CAN frames are fixed binary)."""
        if self.link == "can":
            pytest.skip(f"{what}: not expressible on CAN")

    @property
    def world(self) -> World:
        if self.sim is None:
            pytest.skip(f"needs the simulator's internals; {self.rig.name} is seen only through its link")
        return self.sim.world

    @property
    def simulated(self) -> bool:
        return self.sim is not None

    def go(self, far: bool, ms: int) -> int:
        """A plain motion of the first segment on either kind of rig: to a bent pose (far) or
        back near the rest pose; the planned ms."""
        if self.rig.kind == "continuum":
            return self.client.move(0, *((40.0, 140.0) if far else (0.0, 170.0)), ms=ms)
        return self.client.bend(0, -40.0 if far else -5.0, ms=ms)  # opening: clear of any object

    def first_servo(self) -> int:
        """The id of a servo that the first segment's motion drives."""
        return self.design.servo(0, 1 if self.rig.kind == "continuum" else 0).id

    def trial_setup(self, db: Path, seed: int = 0, need: str = "tip") -> Setup:
        """A trial on this session's link, with the rig's tip source or judge (`need`); skips
        when the rig has none."""
        source = self.rig.tip if need == "tip" else self.rig.judge
        if source == "none":
            pytest.skip(f"{self.rig.name} has no {need} source (rig file: {need} = \"none\")")
        link = Link(self.client, f"sim:{self.rig.kind}" if self.sim is not None else self.rig.name, self.sim)
        return Setup(db=db, url=link.url, seed=seed, tip=source if need == "tip" else None,
                     judge=source if need == "judge" else None, link=link,
                     rig_text=self.rig.path.read_text(encoding="utf-8"))

    def wait(self, seconds: float) -> None:
        self.client.t.wait(seconds)

    def status(self) -> dict[str, Any]:
        return self.client.status()
