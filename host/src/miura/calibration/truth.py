"""A known rig (a simulated plant's) in the terms a fit can see, to check a fit against.

On a two-servo segment m*h enters the tip only through the rest length L0, exactly as both servo
zeros do (params.py). A fit that leaves m*h at the design's value therefore finds the zeros that
make up for the rest length: zero_i + sign_i (L0_true - L0_design) / (r_p k_i). That is the truth
to compare such a fit with, and it is what a controller holding the design's m*h needs.
"""

from __future__ import annotations

import dataclasses
import math

from miura.calibration.params import ParamSpace
from miura.model.as_built import AsBuilt
from miura.model.design import Design


def seen_by(design: Design, truth: AsBuilt, names: tuple[str, ...], start: AsBuilt | None = None) -> AsBuilt:
    """`truth` as a fit of parameters `names` from `start` (default: as designed) can find it."""
    start = start or AsBuilt.nominal(design)
    if "mh" in names or design.kind == "gripper":
        return truth
    gap = truth.rest_length(design) - start.rest_length(design)
    zeros = tuple(z + s.sign * math.degrees(gap / (design.pulley_radius * k))
                  for z, s, k in zip(truth.zero_deg, design.servos, truth.scale))
    return dataclasses.replace(truth, mh=start.mh, zero_deg=zeros)


def truth_values(design: Design, truth: AsBuilt, names: tuple[str, ...]) -> list[float]:
    """The values a perfect fit of `names` would report for `truth`."""
    space = ParamSpace(design, names, AsBuilt.nominal(design))
    return [float(v) for v in space.values(seen_by(design, truth, names))]
