"""One simulated bus servo: position, timed moves, torque, limits, stall and injected faults.

The servo knows nothing of its wire protocol (zp.py and sts.py speak those) nor of the tendons
it pulls (plant.py). Angles are servo-shaft degrees, 0 at the centre of the servo's range.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Callable


class Fault(str, Enum):
    """Faults a test can inject into one servo."""

    NONE = "none"
    NO_REPLY = "no_reply"  # the servo ignores every frame (wire cut, dead servo)
    GARBLED = "garbled"  # replies arrive with corrupted bytes
    STALL = "stall"  # the shaft is jammed where it is: it draws load and does not move
    RESET = "reset"  # the servo reboots: silent for a while, then torque off at power-on state


# A constraint maps (current angle, wanted angle) to the angle the shaft can actually reach,
# e.g. a finger stopped by an object. Returning `wanted` means no obstacle.
Constraint = Callable[[float, float], float]

RESET_SILENT_S = 0.3  # how long a rebooting servo answers nothing (a bus servo boots in a few 100 ms)


@dataclass
class SimServo:
    """State and motion of one servo; `step` integrates it over simulated time."""

    sid: int
    min_deg: float = -135.0
    max_deg: float = 135.0
    max_speed_dps: float = 300.0  # the unloaded shaft speed of a small bus servo
    angle: float = 0.0
    torque: bool = True
    fault: Fault = Fault.NONE
    # A timed move: from `start_angle` at `t0` to `goal` at `t0 + duration` (linear, speed-capped).
    goal: float = 0.0
    start_angle: float = 0.0
    t0: float = 0.0
    duration: float = 0.0
    speed_dps: float = 0.0  # 0 = as fast as the servo can (STS goal speed 0)
    paused: bool = False
    stalled: bool = False
    load: float = 0.0  # -1..1 of the stall torque, sign = direction pushed
    silent_until: float = 0.0
    reset_count: int = 0
    rest_angle: float = 0.0  # where the tube's elastic return pulls a limp shaft
    limp_rate_dps: float = 60.0
    # Quirks of a servo that does not follow (the not_following fault): it accepts goals and
    # never moves, moves at a fraction of its speed, or stops for good at an angle it reaches.
    ignore_goals: bool = False
    speed_scale: float = 1.0
    stop_at_deg: float | None = None
    _last_t: float = field(default=0.0, repr=False)

    def clamp(self, deg: float) -> float:
        return min(self.max_deg, max(self.min_deg, deg))

    def command_move(self, deg: float, ms: float, now: float) -> None:
        """A move to `deg` taking `ms` milliseconds (stretched if faster than the servo can go)."""
        if self.fault is Fault.STALL or self.ignore_goals:
            # A jammed servo still accepts the command; it just cannot follow it.
            self.goal = self.clamp(deg)
            return
        self.torque = True
        self.goal = self.clamp(deg)
        self.start_angle = self.angle
        self.t0 = now
        travel = abs(self.goal - self.start_angle)
        speed = self.max_speed_dps * self.speed_scale
        self.duration = max(ms / 1000.0, travel / speed) if speed > 0 else float("inf")
        self.speed_dps = 0.0
        self.paused = False

    def command_speed_move(self, deg: float, speed_dps: float, now: float) -> None:
        """A move at a given shaft speed (STS goal speed; 0 = full speed)."""
        speed = self.max_speed_dps if speed_dps <= 0 else min(speed_dps, self.max_speed_dps)
        travel = abs(self.clamp(deg) - self.angle)
        self.command_move(deg, 1000.0 * travel / speed, now)

    def stop(self) -> None:
        """Hold where the shaft is now."""
        self.goal = self.angle
        self.start_angle = self.angle
        self.duration = 0.0

    def set_torque(self, on: bool) -> None:
        self.torque = on
        if on:
            self.stop()

    def inject(self, fault: Fault, now: float) -> None:
        self.fault = fault
        if fault is Fault.RESET:
            self.silent_until = now + RESET_SILENT_S
            self.reset_count += 1
            self.torque = False
            self.stop()
            self.paused = False

    def responsive(self, now: float) -> bool:
        if self.fault is Fault.NO_REPLY:
            return False
        if self.fault is Fault.RESET:
            if now < self.silent_until:
                return False
            self.fault = Fault.NONE  # rebooted: from now on an ordinary servo with torque off
        return True

    def wanted(self, now: float) -> float:
        if self.duration <= 0.0 or now >= self.t0 + self.duration:
            return self.goal
        f = (now - self.t0) / self.duration
        return self.start_angle + f * (self.goal - self.start_angle)

    def step(self, now: float, constraint: Constraint | None = None) -> None:
        """Advance the shaft to time `now` (seconds)."""
        dt = max(0.0, now - self._last_t)
        self._last_t = now
        if self.fault is Fault.STALL:
            self.stalled = abs(self.goal - self.angle) > 0.5 and self.torque
            self.load = (1.0 if self.goal > self.angle else -1.0) if self.stalled else 0.0
            return
        if not self.torque:
            # Limp: the tube's elastic return drags the shaft back toward its rest angle.
            delta = self.rest_angle - self.angle
            step = min(abs(delta), self.limp_rate_dps * dt)
            want = self.angle + (step if delta > 0 else -step)
            self.angle = constraint(self.angle, want) if constraint else want
            self.stalled, self.load = False, 0.0
            return
        if self.paused:
            self.t0 += dt  # a paused move resumes where it left off
            return
        if self.ignore_goals:
            self.stalled, self.load = False, 0.0  # holds where it is, pushing on nothing
            return
        want = self.wanted(now)
        stop = self.stop_at_deg
        if stop is not None and min(self.angle, want) <= stop <= max(self.angle, want):
            # Reaches the angle where it gives up (a slipping horn): there for good, no load.
            self.angle, self.goal, self.duration = stop, stop, 0.0
            self.ignore_goals = True
            self.stalled, self.load = False, 0.0
            return
        got = constraint(self.angle, want) if constraint else want
        self.stalled = abs(got - want) > 0.05
        self.load = 0.0 if not self.stalled else (1.0 if want > got else -1.0)
        if not self.stalled and self.duration > 0:
            self.load = 0.15 if want > self.angle else -0.15 if want < self.angle else 0.0
        self.angle = got

    @property
    def moving(self) -> bool:
        return self.torque and not self.stalled and abs(self.goal - self.angle) > 0.05
