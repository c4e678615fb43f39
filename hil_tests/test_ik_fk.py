"""IK and FK through the controller against the host model (float64), target by target."""

from __future__ import annotations

import math

import numpy as np
import pytest

from miura.client import ControllerError
from miura.model import kinematics

from rig import Session

TOL_DEG = 2e-3  # the golden vectors' tolerance (1e-3) with room for the decimal round trip
TOL_MM = 2e-3
CAN_MM_STEP = 1.0 / 256.0  # CAN carries lengths in 1/256 mm (protocol/commands.toml)


def tol_mm(target: str) -> float:
    return TOL_MM + (CAN_MM_STEP if target.startswith("can:") else 0.0)


def grid(session: Session, n: int = 7) -> list[tuple[float, float]]:
    xs = np.linspace(-120.0, 120.0, n)
    ys = np.linspace(-20.0, 215.0, n)
    return [(float(x), float(y)) for x in xs for y in ys]


def test_ik_matches_the_host_model(continuum: Session) -> None:
    d = continuum.design
    pts = grid(continuum)
    b1, b2, status = kinematics.ik_array(d, np.array([p[0] for p in pts]), np.array([p[1] for p in pts]))
    reachable = 0
    for (x, y), h1, h2, st in zip(pts, b1, b2, status):
        if st == 0:
            reachable += 1
            f1, f2 = continuum.client.ik(0, x, y)
            assert f1 == pytest.approx(math.degrees(h1), abs=TOL_DEG), (x, y)
            assert f2 == pytest.approx(math.degrees(h2), abs=TOL_DEG), (x, y)
        else:
            with pytest.raises(ControllerError) as e:
                continuum.client.ik(0, x, y)
            assert e.value.code == "unreachable", (x, y, e.value)
    assert 5 < reachable < len(pts)  # the grid straddles the workspace boundary


def test_fk_matches_the_host_model(continuum: Session, target: str) -> None:
    d = continuum.design
    lo, hi = math.degrees(d.beta_min), math.degrees(d.beta_max)
    for b1 in np.linspace(lo, hi, 6):
        for b2 in np.linspace(lo, hi, 6):
            r = continuum.client.fk(0, float(b1), float(b2))
            h = kinematics.fk(d, math.radians(b1), math.radians(b2))
            assert r["x"] == pytest.approx(h.x, abs=tol_mm(target))
            assert r["y"] == pytest.approx(h.y, abs=tol_mm(target))
            assert r["theta"] == pytest.approx(math.degrees(h.theta), abs=TOL_DEG)


def test_ik_then_fk_round_trip(continuum: Session, target: str) -> None:
    for x, y in ((0.0, 150.0), (40.0, 140.0), (-60.0, 120.0)):
        b1, b2 = continuum.client.ik(0, x, y)
        r = continuum.client.fk(0, b1, b2)
        assert (r["x"], r["y"]) == pytest.approx((x, y), abs=3e-3 + tol_mm(target))


def test_folding_range_outside_is_unreachable(continuum: Session) -> None:
    continuum.client.enable()
    lo, hi = math.degrees(continuum.design.beta_min), math.degrees(continuum.design.beta_max)
    for b1, b2 in ((lo - 3.0, 60.0), (60.0, hi + 3.0)):
        with pytest.raises(ControllerError) as e:
            continuum.client.beta(0, b1, b2)
        assert e.value.code == "unreachable", (b1, b2)
    st = continuum.client.status()
    assert st["state"] == "idle" and not st["segs"][0]["moving"]
