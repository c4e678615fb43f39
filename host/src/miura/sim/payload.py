"""Payload slip: does the grip hold a mass against gravity?

The grip force comes from the servo through the finger (docs/payload-calibration.md):

    tendon tension       T = tau_stall / r_p                       (servo torque, pulley radius)
    fingertip force      N = eta * T * r_d / (m h)                 (moment balance of the finger:
                                                                    tendon offset r_d, length m h)
    per finger in contact: N * penetration (0..1 of the contact compliance taken up)
    capacity             = mu * sum(N_j) / g                        (two fingers at least)

eta lumps what the model leaves out (tendon friction in its channels, the origami's own
stiffness taking part of the moment, the contact not at the very tip); it is the one fitted
parameter, fitted to the paper's load ladder. The friction coefficient mu is drawn afresh for
every grasp around MU_MEAN with relative spread MU_SPREAD (seeded), which makes the success rate
fall from 100 % to 0 over about 100 g, as the prototype's did.

A payload made with ``resting=True`` stands on the table until ``lift`` is called (the trial
lifts once the grasp reaches hold), so the fingers' settling while they close cannot drop it;
the default (lifted from the start) keeps the older behaviour of the plant tests.
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from miura.model.design import Design
    from miura.sim.plant import Plant

G = 9.81
# ZP20D-class bus servo: 20 kg.cm stall torque.
STALL_TORQUE_NM = 20.0 * G / 100.0
# Calibration against Liu et al., Fig. 12 (docs/payload-calibration.md).
MU_MEAN = 0.5
MU_SPREAD = 0.0369  # relative standard deviation of mu from grasp to grasp
ETA = 0.14834  # fingertip force / (tendon tension * r_d / (m h))
MU_CLIP = 4.0  # draws stay within +-4 standard deviations (no negative friction)


def finger_force_n(design: Design, stall_torque_nm: float = STALL_TORQUE_NM, eta: float = ETA) -> float:
    """Normal force of one finger at full stall, N."""
    tension = stall_torque_nm / (design.pulley_radius / 1000.0)
    return eta * tension * design.r_d / design.mh


def draw_mu(rng: random.Random, mean: float = MU_MEAN, spread: float = MU_SPREAD) -> float:
    z = max(-MU_CLIP, min(MU_CLIP, rng.gauss(0.0, 1.0)))
    return mean * (1.0 + spread * z)


@dataclass
class Payload:
    mass_g: float
    mu: float = MU_MEAN
    finger_force_n: float = 3.0  # normal force of one finger at full stall
    held: bool = False
    dropped: bool = False
    dropped_at: float | None = None
    resting: bool = False  # on the table, not yet lifted

    @staticmethod
    def calibrated(design: Design, mass_g: float, rng: random.Random | None = None, resting: bool = False) -> Payload:
        """A payload gripped by `design`'s fingers; with `rng`, this grasp's friction drawn from it."""
        mu = MU_MEAN if rng is None else draw_mu(rng)
        return Payload(mass_g, mu=mu, finger_force_n=finger_force_n(design), resting=resting)

    def capacity_g(self, plant: Plant) -> float:
        """The largest mass the grip holds now."""
        states = plant.contact_states()
        normal = sum(pen * self.finger_force_n for contact, pen in states if contact)
        fingers = sum(1 for contact, _ in states if contact)
        if fingers < 2:  # one finger only pushes the object aside
            return 0.0
        return 1000.0 * self.mu * normal / G

    def lift(self, now: float, plant: Plant) -> bool:
        """Lift the object off the table; whether the grip holds it."""
        self.resting = False
        if self.capacity_g(plant) >= self.mass_g:
            self.held = True
        else:  # too weak a grip: it slips out at once
            self.held, self.dropped, self.dropped_at = False, True, now
        return self.held

    def step(self, now: float, plant: Plant) -> None:
        if self.resting:
            return
        cap = self.capacity_g(plant)
        if self.held and cap < self.mass_g:
            self.held, self.dropped, self.dropped_at = False, True, now
        elif not self.held and not self.dropped and cap >= self.mass_g:
            self.held = True
        elif self.dropped and not any(plant.contacts()):
            self.dropped = False  # the fingers opened: a new grasp may pick it up again
