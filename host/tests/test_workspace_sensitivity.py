"""Design variants and the sensitivity sweep (miura.workspace.variants, .sensitivity)."""

from __future__ import annotations

import math

import pytest

from miura.model.design import Design, DesignError, load_design
from miura.workspace.sensitivity import sweep
from miura.workspace.variants import PARAMS, current, default_values, with_value


@pytest.fixture(scope="module")
def design() -> Design:
    return load_design(None)


def test_variants_set_exactly_their_parameter(design: Design) -> None:
    d = with_value(design, "fn", 11)
    assert d.crease.m == 11 and d.h == pytest.approx(design.h) and d.r_d == pytest.approx(design.r_d)
    d = with_value(design, "fL", 250.0)
    assert d.tube_length(d.beta_max) == pytest.approx(250.0)
    assert d.crease.m == design.crease.m and d.r_d == pytest.approx(design.r_d)
    d = with_value(design, "fr", 30.0)
    assert d.r_d == pytest.approx(30.0) and d.h == pytest.approx(design.h) and d.crease.m == design.crease.m
    d = with_value(design, "bR", 75.0)
    assert d.base_radius == 75.0 and d.mh == pytest.approx(design.mh)
    assert all(current(with_value(design, p, current(design, p)), p) == pytest.approx(current(design, p)) for p in PARAMS)


def test_variants_drop_the_servo_layout(design: Design) -> None:
    # Twice the units need twice the tendon travel: the prototype's servos could not cover it.
    assert with_value(design, "fn", 16).servos == ()


def test_impossible_values_name_the_parameter(design: Design) -> None:
    with pytest.raises(DesignError) as exc:
        with_value(design, "fL", 1000.0)  # h would exceed e_out / (2 tan 30 deg)
    assert exc.value.param == "h"
    with pytest.raises(DesignError) as exc:
        with_value(design, "fn", 2.5)
    assert exc.value.param == "m"
    with pytest.raises(DesignError):
        with_value(design, "fr", 10.0)  # e_in = e_out - 2 h tan 30 deg < 0
    with pytest.raises(ValueError):
        with_value(design, "colour", 1.0)


@pytest.mark.parametrize("param", PARAMS)
def test_default_sweeps_are_valid_and_bracket_the_design(design: Design, param: str) -> None:
    vals = default_values(design, param)
    assert min(vals) < current(design, param) <= max(vals) + 1e-9
    for v in vals:
        with_value(design, param, v)


@pytest.fixture(scope="module")
def sweeps(design: Design) -> dict[str, list[dict[str, float]]]:
    values: dict[str, list[float]] = {"fn": [4, 6, 8, 10], "fL": [120.0, 160.0, 200.0, 240.0], "fr": [25.0, 35.0, 45.0, 55.0], "bR": [40.0, 60.0, 80.0]}
    return {
        p: sweep(design, p, vals, samples=600_000, cell=1.0, enclosure_resolution=25).rows()
        for p, vals in values.items()
    }


def _increasing(xs: list[float]) -> bool:
    return all(b > a for a, b in zip(xs, xs[1:]))


def test_more_units_or_longer_fingers_reach_farther(sweeps: dict[str, list[dict[str, float]]]) -> None:
    for p in ("fn", "fL"):
        rows = sweeps[p]
        assert _increasing([r["area"] for r in rows])
        assert _increasing([r["volume"] for r in rows])
        assert _increasing([r["reach"] for r in rows])


def test_wider_fingers_bend_less(sweeps: dict[str, list[dict[str, float]]]) -> None:
    # Theta = m h (S2 - S1) / r_d: a larger radius turns the same folding into less bending.
    rows = sweeps["fr"]
    assert _increasing([-r["area"] for r in rows])
    assert _increasing([-r["cage_radius_tube"] for r in rows])
    reach = [r["reach"] for r in rows]
    assert max(reach) - min(reach) < 1e-6 * max(reach)  # the straight finger does not care


def test_base_radius_moves_the_fingers_not_their_workspace(sweeps: dict[str, list[dict[str, float]]]) -> None:
    rows = sweeps["bR"]
    areas = [r["area"] for r in rows]
    assert max(areas) - min(areas) < 1e-9 * max(areas)  # same seed, same samples, same cells
    assert _increasing([r["cage_radius"] for r in rows])
    # A wider base leaves the axis farther for the tips: they meet it over a shorter stretch.
    spans = [r["pinch_z_high"] - r["pinch_z_low"] for r in rows]
    assert _increasing([-s for s in spans])


def test_area_tracks_the_exact_outline(sweeps: dict[str, list[dict[str, float]]]) -> None:
    for rows in sweeps.values():
        for r in rows:
            assert r["area"] == pytest.approx(r["area_outline"], rel=0.02)
            assert math.isfinite(r["volume"]) and r["volume"] > 0
