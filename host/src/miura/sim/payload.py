"""Payload slip: does the grip hold a mass against gravity?

Each finger in contact presses with a force that grows with how far its servo has driven past
first touch (the plant's penetration, 0..1 of the contact compliance) up to the finger's stall
force. Friction (coefficient mu) at the contacts must carry the weight; when it cannot, the
payload slips out and stays dropped until the fingers open.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from miura.sim.plant import Plant

G = 9.81


@dataclass
class Payload:
    mass_g: float
    mu: float = 0.5
    finger_force_n: float = 3.0  # normal force of one finger at full stall
    held: bool = False
    dropped: bool = False
    dropped_at: float | None = None

    def capacity_g(self, plant: Plant) -> float:
        """The largest mass the grip holds now."""
        states = plant.contact_states()
        normal = sum(pen * self.finger_force_n for contact, pen in states if contact)
        fingers = sum(1 for contact, _ in states if contact)
        if fingers < 2:  # one finger only pushes the object aside
            return 0.0
        return 1000.0 * self.mu * normal / G

    def step(self, now: float, plant: Plant) -> None:
        cap = self.capacity_g(plant)
        if self.held and cap < self.mass_g:
            self.held, self.dropped, self.dropped_at = False, True, now
        elif not self.held and not self.dropped and cap >= self.mass_g:
            self.held = True
        elif self.dropped and not any(plant.contacts()):
            self.dropped = False  # the fingers opened: a new grasp may pick it up again
