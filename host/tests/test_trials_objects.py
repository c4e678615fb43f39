"""The default gripper's simulated objects fit what the default design can enclose, and the slip
model's calibration (docs/payload-calibration.md) holds its numbers."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from miura.model.design import load_design
from miura.sim import payload as pl
from miura.sim.objects import DEFAULT_SIZE_MM, KINDS, make_object
from miura.workspace.enclosure import largest_sphere


def test_default_objects_fit_the_enclosure() -> None:
    design = load_design()
    radius = largest_sphere(design, "cage", design.r_d, poses="servo").radius  # tube bulk: the conservative cage
    assert radius == pytest.approx(design.base_radius - design.r_d, abs=0.05)
    rng = np.random.default_rng(0)
    d = rng.normal(size=(4000, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    for kind in KINDS:
        obj = make_object(kind)
        shell = obj.centre + radius * d  # every point of the enclosed ball's surface is outside the object
        assert float(obj.sdf(shell).min()) > 0.0, (kind, DEFAULT_SIZE_MM[kind], radius)


def test_calibration_reproduces_the_paper_probabilities() -> None:
    design = load_design()
    mean = 3 * pl.finger_force_n(design) * pl.MU_MEAN / pl.G * 1000
    sd = mean * pl.MU_SPREAD

    def p_held(m: float) -> float:
        return 0.5 * (1 - math.erf((m - mean) / sd / math.sqrt(2)))

    assert p_held(265.8) > 0.9999
    assert p_held(315.8) == pytest.approx(0.85, abs=0.005)
    assert p_held(365.8) < 0.002
    # The draws follow the model: 20,000 lifts at 315.8 g.
    rng = random.Random(5)
    held = sum(3 * pl.finger_force_n(design) * pl.draw_mu(rng) / pl.G * 1000 >= 315.8 for _ in range(20_000))
    assert held / 20_000 == pytest.approx(0.85, abs=0.01)
