"""The origami plant: servo shafts -> pulleys -> tendon lengths -> folding angles -> tips.

Every formula comes from miura.model; this module only adds what a real rig adds on top of the
model: backlash between shaft and pulley, tendon stretch, a hidden per-move settling error, tip
measurement noise (all seeded, so a repeatability trial is reproducible and still scatters), the
tube's elastic return when the servo goes limp, and objects that stop the fingers. A rig built off
its design (``as_built``: model/as_built.py, seeded by sim/as_built.py) replaces the design's own
servo -> tip map and adds its measuring frame.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field

import numpy as np

from miura.model import as_built, gripper, kinematics, tendon
from miura.model.as_built import AsBuilt
from miura.model.design import Design, ServoSpec
from miura.model.tendon import TendonError
from miura.sim.contact import ContactMap
from miura.sim.objects import SimObject
from miura.sim.payload import Payload
from miura.sim.servo import SimServo


@dataclass(frozen=True)
class Imperfections:
    """What makes the simulated rig differ from the model; all zero = the ideal model."""

    backlash_deg: float = 0.0  # dead band between servo shaft and pulley
    stretch: float = 0.0  # fraction of the wound tendon length lost to elastic stretch
    jitter_deg: float = 0.0  # std of the pulley's settling error, drawn anew for every move
    noise_mm: float = 0.0  # std of the tip measurement (the "motion capture")
    seed: int = 0

    @staticmethod
    def realistic(seed: int = 0) -> Imperfections:
        """Values of the order of the paper's bench (tip scatter of a few mm at most)."""
        return Imperfections(backlash_deg=0.4, stretch=0.01, jitter_deg=0.25, noise_mm=0.2, seed=seed)


@dataclass
class _Drive:
    spec: ServoSpec
    servo: SimServo
    pulley: float  # pulley angle, deg, after backlash
    jitter: float = 0.0
    last_goal: float = math.nan


@dataclass
class SegmentState:
    beta: tuple[float, float] = (math.nan, math.nan)  # rad
    tip: tuple[float, float] = (math.nan, math.nan)  # planar (x, y), mm
    theta: float = 0.0  # bend Theta, rad
    contact: bool = False
    penetration: float = 0.0  # 0..1 of the contact compliance taken up


@dataclass
class Plant:
    design: Design
    servos: dict[int, SimServo]
    imperfections: Imperfections = field(default_factory=Imperfections)
    obj: SimObject | None = None
    payload: Payload | None = None
    compliance_deg: float = 2.0  # servo travel from first touch to a full stall
    # The rig as built, when it differs from the design (sim/as_built.py); None = as designed.
    as_built: AsBuilt | None = None

    def __post_init__(self) -> None:
        self._rng = random.Random(self.imperfections.seed)
        self._drives: dict[int, _Drive] = {}
        for spec in self.design.servos:
            s = self.servos[spec.id]
            s.rest_angle = spec.zero_deg
            self._drives[spec.id] = _Drive(spec, s, s.angle)
        self._segs = [SegmentState() for _ in range(self.design.segments)]
        self._seg_drives = [
            [self._drives[sp.id] for sp in self.design.servos if sp.seg == seg] for seg in range(self.design.segments)
        ]
        self._seg_keys: list[tuple[float, ...] | None] = [None] * self.design.segments
        # Servo angle at a finger's contact bend, per (servo, contact Theta): constant for a
        # design, and `constraint` runs twice per servo on every step.
        self._contact_q: dict[tuple[int, float], float] = {}
        self.contact_map: ContactMap | None = None
        if self.obj is not None and self.design.kind == "gripper":
            self.contact_map = ContactMap(self.design, self.obj)
        self.update()

    # -- servo side ------------------------------------------------------------------------------
    def _effective(self, d: _Drive, pulley: float) -> float:
        """The angle the tendon sees: pulley angle less stretch, plus the move's settling error."""
        q0 = d.spec.zero_deg
        return q0 + (pulley - q0) * (1.0 - self.imperfections.stretch) + d.jitter

    def _shaft_for_effective(self, d: _Drive, q_eff: float) -> float:
        """The shaft angle that, pressing in the closing direction, gives q_eff at the tendon."""
        q0 = d.spec.zero_deg
        pulley = q0 + (q_eff - d.jitter - q0) / (1.0 - self.imperfections.stretch)
        return pulley + d.spec.sign * self.imperfections.backlash_deg / 2.0

    def constraint(self, sid: int) -> tuple[float, float] | None:
        """(contact shaft angle, closing sign) of a finger's servo stopped by the object."""
        d = self._drives[sid]
        if self.contact_map is None or d.spec.side != 0:
            return None
        theta_c = self.contact_map.contact_theta[d.spec.seg]
        if theta_c is None:
            return None
        key = (sid, theta_c)
        q_eff = self._contact_q.get(key)
        if q_eff is None:
            q_eff = self._contact_q[key] = tendon.finger_servo_angle_deg(self.design, d.spec, theta_c)
        return self._shaft_for_effective(d, q_eff), float(d.spec.sign)

    def step(self, now: float) -> None:
        """Move every shaft to `now` against the objects, then update the tube."""
        for sid, d in self._drives.items():
            c = self.constraint(sid)
            if c is None:
                d.servo.step(now)
            else:
                q_c, sign = c
                q_lim = q_c + sign * self.compliance_deg

                def stop(cur: float, want: float, q_lim: float = q_lim, sign: float = sign) -> float:
                    return q_lim if sign * (want - q_lim) > 0 else want

                d.servo.step(now, stop)
                pen = sign * (d.servo.angle - q_c) / self.compliance_deg
                if pen > 0 and d.servo.torque:
                    d.servo.load = sign * min(1.0, pen)
            if d.servo.goal != d.last_goal:
                d.last_goal = d.servo.goal
                d.jitter = self._rng.gauss(0.0, self.imperfections.jitter_deg) if self.imperfections.jitter_deg else 0.0
        self.update()
        if self.payload is not None:
            self.payload.step(now, self)

    # -- tube side -------------------------------------------------------------------------------
    def update(self) -> None:
        bl = self.imperfections.backlash_deg / 2.0
        for d in self._drives.values():
            # The pulley follows the shaft only once the shaft has crossed the dead band.
            d.pulley = min(max(d.pulley, d.servo.angle - bl), d.servo.angle + bl)
        for seg, st in enumerate(self._segs):
            if self.design.kind == "gripper":
                self._update_contact(seg, st)

    @property
    def segs(self) -> list[SegmentState]:
        """Every segment's state now. FK runs only for segments whose pulleys have moved."""
        for seg, st in enumerate(self._segs):
            key = tuple(self._effective(d, d.pulley) for d in self._seg_drives[seg])
            if key != self._seg_keys[seg]:
                self._seg_keys[seg] = key
                if self.design.kind == "gripper":
                    self._update_finger(seg, st)
                else:
                    self._update_segment(seg, st)
        return self._segs

    def _update_as_built(self, seg: int, st: SegmentState, rig: AsBuilt) -> None:
        q = np.array([[self._effective(d, d.pulley) for d in self._drives.values()]])
        b1, b2 = as_built.segment_betas(self.design, rig, seg, q)
        fk = kinematics.fk(rig, float(b1[0]), float(b2[0]))
        st.beta, st.tip, st.theta = (float(b1[0]), float(b2[0])), (fk.x, fk.y), fk.theta

    def _update_finger(self, seg: int, st: SegmentState) -> None:
        if self.as_built is not None:
            self._update_as_built(seg, st, self.as_built)
            return
        d = self._drives[self.design.servo(seg, 0).id]
        q_eff = self._effective(d, d.pulley)
        try:
            theta = tendon.finger_theta_from_servo_deg(self.design, d.spec, q_eff)
        except TendonError:
            # Past the bend range the tube sits at its fold limit (lo is 0 for a single tendon,
            # which then goes slack): the end of the range the servo has turned towards.
            lo, hi = gripper.bend_range(self.design)
            theta = hi if d.spec.sign * (q_eff - d.spec.zero_deg) > 0 else lo
        st.theta = theta
        st.beta = gripper.finger_bend_pose(self.design, theta)
        fk = kinematics.fk(self.design, st.beta[0], st.beta[1])
        st.tip = (fk.x, fk.y)

    def _update_contact(self, seg: int, st: SegmentState) -> None:
        d = self._seg_drives[seg][0]
        c = self.constraint(d.spec.id)
        if c is None:
            st.contact, st.penetration = False, 0.0
        else:
            q_c, sign = c
            pen = sign * (d.servo.angle - q_c) / self.compliance_deg
            st.contact = pen > -0.05
            st.penetration = min(1.0, max(0.0, pen))

    def _update_segment(self, seg: int, st: SegmentState) -> None:
        if self.as_built is not None:
            self._update_as_built(seg, st, self.as_built)
            return
        betas = []
        for side in (1, 2):
            d = self._drives[self.design.servo(seg, side).id]
            q_eff = self._effective(d, d.pulley)
            try:
                b = tendon.beta_from_servo_deg(self.design, d.spec, q_eff)
            except TendonError as e:
                b = self.design.beta_max if e.limit == "slack" else self.design.beta_min
            betas.append(b)
        st.beta = (betas[0], betas[1])
        fk = kinematics.fk(self.design, betas[0], betas[1])
        st.tip = (fk.x, fk.y)
        st.theta = fk.theta

    # -- what a test can observe -----------------------------------------------------------------
    def tip(self, seg: int) -> tuple[float, float]:
        """True planar tip of a segment (mm)."""
        return self.segs[seg].tip

    def measure_tip(self, seg: int) -> tuple[float, float]:
        """The tip as a measuring system sees it: true tip plus seeded noise."""
        x, y = self.segs[seg].tip
        if self.as_built is not None:
            x, y = (float(v) for v in as_built.to_measuring_frame(self.as_built, np.array([[x, y]]))[0])
        n = self.imperfections.noise_mm
        if n:
            x, y = x + self._rng.gauss(0.0, n), y + self._rng.gauss(0.0, n)
        return x, y

    def tip_in_gripper(self, seg: int) -> tuple[float, float, float]:
        x, y = self.segs[seg].tip
        return gripper.finger_tip_in_gripper(self.design, seg, x, y)

    def contacts(self) -> list[bool]:
        return [s.contact for s in self._segs]

    def contact_states(self) -> list[tuple[bool, float]]:
        """(contact, penetration) of every segment, without running FK."""
        return [(s.contact, s.penetration) for s in self._segs]

    def finger_points(self, seg: int) -> np.ndarray:
        """Contact points (inner tendon line and end face) of a finger now, gripper frame."""
        if self.contact_map is None:
            return np.empty((0, 3))
        return self.contact_map.points(seg, self.segs[seg].theta)
