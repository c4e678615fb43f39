"""The simulated rig without its controller: servos on their bus, the origami plant, an object.

A driver (lockstep.py in-process, realtime.py against the native program) hands the bytes that
the controller puts on the servo bus to `bus_feed` and delivers what `bus_take` returns back to
it. Time is whatever the driver says it is (seconds), so the same world runs in lockstep or in
real time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from miura.model.as_built import AsBuilt
from miura.model.design import Design, load_design
from miura.sim.bus import ServoBus
from miura.sim.bus_log import BusLog
from miura.sim.objects import SimObject, object_of
from miura.sim.payload import Payload
from miura.sim.plant import Imperfections, Plant
from miura.sim.servo import Fault, SimServo
from miura.sim.sts import StsBus
from miura.sim.zp import ZpBus

RIGS = ("continuum", "gripper")
SERVO_KINDS = ("zp", "sts")


@dataclass
class WorldConfig:
    rig: str = "gripper"
    servo: str = "zp"
    design_path: str | None = None
    # A design given as an object (miura sim --design FILE): the plant and servos are built from
    # it, and the controller must be configured to match (miura.config_sync.push_design).
    custom_design: Design | None = None
    obj: str | None = None  # "sphere", "prism:20", ... or "none" (gripper only)
    imperfections: Imperfections = field(default_factory=Imperfections)
    payload_g: float | None = None
    latency_s: float | None = None  # servo reply latency; None = the family's default
    seed: int = 0
    bus_log: str | None = None  # file for every byte on the servo bus (miura.sim.bus_log)
    as_built: AsBuilt | None = None  # the plant as built, when it differs from the design

    def design(self) -> Design:
        if self.rig not in RIGS:
            raise ValueError(f"unknown rig {self.rig!r}; known: {', '.join(RIGS)}")
        d = self.custom_design if self.custom_design is not None else load_design(self.design_path, kind=self.rig)
        if d.kind != self.rig:
            raise ValueError(f"design {d.name!r} is a {d.kind}, not a {self.rig}")
        return d


class World:
    def __init__(self, cfg: WorldConfig) -> None:
        if cfg.servo not in SERVO_KINDS:
            raise ValueError(f"unknown servo family {cfg.servo!r}; known: {', '.join(SERVO_KINDS)}")
        self.cfg = cfg
        self.design = cfg.design()
        self.servo_list = [
            SimServo(sid=s.id, min_deg=s.min_deg, max_deg=s.max_deg, angle=s.zero_deg, goal=s.zero_deg, torque=False)
            for s in self.design.servos
        ]
        self.bus: ServoBus
        if cfg.servo == "zp":
            self.bus = ZpBus(self.servo_list, seed=cfg.seed, **({} if cfg.latency_s is None else {"latency_s": cfg.latency_s}))
        else:
            self.bus = StsBus(self.servo_list, latency_s=cfg.latency_s, seed=cfg.seed)
        self.obj: SimObject | None = object_of(cfg.obj) if self.design.kind == "gripper" else None
        self.payload = Payload.calibrated(self.design, cfg.payload_g) if cfg.payload_g else None
        self.plant = Plant(self.design, self.bus.servos, cfg.imperfections, self.obj, self.payload,
                           as_built=cfg.as_built)
        self.now = 0.0
        self.log = BusLog(cfg.bus_log, cfg.servo) if cfg.bus_log else None

    def step(self, now: float) -> None:
        if now > self.now:
            self.now = now
            self.plant.step(now)

    def bus_feed(self, data: bytes, now: float) -> None:
        self.step(now)
        if self.log is not None:
            self.log.record(now, "tx", data)
        self.bus.feed(data, now)

    def bus_take(self, now: float) -> bytes:
        self.step(now)
        out = self.bus.take(now)
        if self.log is not None:
            self.log.record(now, "rx", out)
        return out

    def close(self) -> None:
        if self.log is not None:
            self.log.close()
            self.log = None

    def inject(self, sid: int, fault: Fault | str) -> None:
        self.bus.servos[sid].inject(Fault(fault), self.now)

    def servo(self, seg: int, side: int = 0) -> SimServo:
        return self.bus.servos[self.design.servo(seg, side).id]
