"""A simulated rig that is not quite its design: a seeded model/as_built.AsBuilt for the plant.

What a calibration has to find, drawn from a seeded RNG so that a bench or a test can compare the
fit with the truth: m*h and r_d a few percent off, every servo's zero a degree or two off, a
tendon that stretches under load, and a measuring frame slightly shifted and turned. The plant
(sim/plant.py, ``Plant.as_built``) then maps servo angles to tips through it; measurement noise
is the plant's own (``Imperfections.noise_mm``).
"""

from __future__ import annotations

import math
import random

from miura.model.as_built import AsBuilt
from miura.model.design import Design


def seeded(design: Design, seed: int = 0, length_pct: float = 3.0, zero_deg: tuple[float, float] = (1.0, 2.0),
           stretch: float = 0.5, frame_mm: float = 0.5, frame_deg: float = 0.3) -> AsBuilt:
    """m*h and r_d off by +-length_pct/2..length_pct %, each zero by +-zero_deg[0]..zero_deg[1] deg,
    `stretch` mm/rad, the frame shifted up to frame_mm per axis and turned up to frame_deg."""
    rng = random.Random(seed)

    def off(lo: float, hi: float) -> float:
        return rng.choice((-1.0, 1.0)) * rng.uniform(lo, hi)

    return AsBuilt(
        mh=design.mh * (1.0 + off(length_pct / 2, length_pct) / 100.0),
        r_d=design.r_d * (1.0 + off(length_pct / 2, length_pct) / 100.0),
        zero_deg=tuple(s.zero_deg + off(*zero_deg) for s in design.servos),
        scale=tuple(1.0 for _ in design.servos),
        stretch=stretch,
        frame_x=rng.uniform(-frame_mm, frame_mm),
        frame_y=rng.uniform(-frame_mm, frame_mm),
        frame_rot=math.radians(rng.uniform(-frame_deg, frame_deg)),
    )
