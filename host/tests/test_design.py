"""Design loading, validation and derived quantities (model.md sections 1, 2, 5 and 8)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import pytest

from miura.model import tendon
from miura.model.design import (
    RECTANGLE_TOL_MM,
    Crease,
    Design,
    DesignError,
    ServoSpec,
    default_design_text,
    load_design,
)


@pytest.fixture(scope="module")
def gripper() -> Design:
    return load_design()


@pytest.fixture(scope="module")
def continuum() -> Design:
    return load_design(kind="continuum")


def test_default_derived_quantities(gripper: Design) -> None:
    assert gripper.kind == "gripper" and gripper.segments == 3
    assert gripper.h == pytest.approx(15.0, abs=1e-8)
    assert gripper.mh == pytest.approx(120.0, abs=1e-7)
    assert math.degrees(gripper.alpha) == pytest.approx(60.0, abs=1e-12)
    assert math.degrees(gripper.theta0) == pytest.approx(60.0, abs=1e-12)
    assert gripper.e_out == pytest.approx(42.5, abs=1e-12)
    assert gripper.r_d == pytest.approx(42.5, abs=1e-12)
    assert gripper.e_in == pytest.approx(25.1795, abs=1e-4)
    assert gripper.r1 == pytest.approx(gripper.e_in, rel=1e-12)
    assert math.degrees(gripper.theta_max) == pytest.approx(133.0, abs=0.1)
    # The unit reading of model.md s.1: h = (a0 - a1) tan(alpha).
    c = gripper.crease
    assert gripper.h == pytest.approx((c.a0 - c.a1) * math.tan(gripper.alpha), rel=1e-12)


def test_tube_length_and_stowage(gripper: Design) -> None:
    lo, hi = math.radians(5.0), math.radians(120.0)
    assert gripper.tube_length(hi) == pytest.approx(2 * 120.0 * math.sin(math.radians(60.0)), rel=1e-9)
    assert gripper.stowage_ratio == pytest.approx(math.sin(hi / 2) / math.sin(lo / 2), rel=1e-12)
    # The "about 197 mm" of tendon travel in model.md s.5.
    travel = gripper.tube_length(gripper.beta_max) - gripper.tube_length(gripper.beta_min)
    assert travel == pytest.approx(197.0, abs=1.0)
    assert math.degrees(gripper.facet_rotation(math.pi)) == pytest.approx(0.0, abs=1e-12)
    assert math.degrees(gripper.facet_rotation(0.0)) == pytest.approx(60.0, abs=1e-12)


def test_continuum_layout(continuum: Design) -> None:
    assert continuum.kind == "continuum" and continuum.segments == 1
    assert {(s.seg, s.side) for s in continuum.servos} == {(0, 1), (0, 2)}
    assert continuum.servo(0, 2).id == 2
    with pytest.raises(DesignError):
        continuum.servo(0, 0)


def test_load_from_path_equals_packaged(tmp_path: Path, gripper: Design) -> None:
    p = tmp_path / "g.toml"
    p.write_text(default_design_text("gripper"))
    assert load_design(p) == gripper
    assert load_design(str(p)) == gripper


def _shrunk_servo(design: Design, **changes: Any) -> tuple[ServoSpec, ...]:
    first = dataclasses.replace(design.servos[0], **changes)
    return (first, *design.servos[1:])


BAD_CHANGES: list[tuple[dict[str, Any], str]] = [
    ({"n": 2}, "n"),
    ({"m": 0}, "m"),
    ({"a0": -51.25}, "a0"),
    ({"b0": 0.0}, "b0"),
    ({"a1": 0.0}, "a1"),
    ({"b1": -1.0}, "b1"),
    ({"a0": 52.0}, "b1"),  # a0 + b0 != a1 + b1
    ({"a0": 30.0, "b0": 30.0}, "e_out"),  # e_out = 0 <= e_in
    ({"a1": 30.0, "b1": 30.0}, "e_in"),
    ({"n": 7.5}, "n"),
    ({"beta_min": 0.0}, "beta_min"),
    ({"beta_max": math.pi}, "beta_max"),
    ({"beta_min": 1.5, "beta_max": 1.0, "beta_rest": 1.2}, "beta_max"),
    ({"beta_rest": math.radians(130.0)}, "beta_rest"),
    ({"beta_rest": math.radians(5.0)}, "beta_rest"),  # an antagonistic finger at a limit cannot bend
    ({"kind": "arm"}, "kind"),
    ({"segments": 0}, "segments"),
    ({"base_radius": 0.0}, "base_radius"),
    ({"pulley_radius": 0.0}, "pulley_radius"),
    ({"servo_bus": "can"}, "servo_bus"),
    ({"routing": "pulley"}, "routing"),
    ({"name": ""}, "name"),
    ({"segments": 2}, "servos"),
    ({"kind": "continuum"}, "servos"),
    ({"bogus": 1}, "bogus"),
]


@pytest.mark.parametrize(("changes", "param"), BAD_CHANGES)
def test_validation_names_the_parameter(gripper: Design, changes: dict[str, Any], param: str) -> None:
    with pytest.raises(DesignError) as err:
        gripper.replace(**changes)
    assert err.value.param == param
    assert param in str(err.value)


@pytest.mark.parametrize(
    ("changes", "param"),
    [({"sign": 0}, "sign"), ({"id": 254}, "id"), ({"min_deg": 10.0}, "zero_deg"), ({"max_deg": -200.0}, "max_deg")],
)
def test_servo_spec_validation(gripper: Design, changes: dict[str, Any], param: str) -> None:
    with pytest.raises(DesignError) as err:
        dataclasses.replace(gripper.servos[0], **changes)
    assert err.value.param == param


def test_duplicate_servo_ids(gripper: Design) -> None:
    with pytest.raises(DesignError) as err:
        gripper.replace(servos=_shrunk_servo(gripper, id=2))
    assert err.value.param == "id"


@pytest.mark.parametrize("kind", ["gripper", "continuum"])
def test_servo_range_must_cover_tendon_travel(kind: str) -> None:
    design = load_design(kind=kind)
    servo = design.servos[0]
    lo, hi = tendon.servo_travel_deg(design, servo)
    # Just enough range passes, a hair less on either end is refused naming that end.
    design.replace(servos=_shrunk_servo(design, min_deg=lo - 1e-6, max_deg=hi + 1e-6))
    for end, changes in (("max_deg", {"max_deg": hi - 1e-3}), ("min_deg", {"min_deg": lo + 1e-3})):
        with pytest.raises(DesignError) as err:
            design.replace(servos=_shrunk_servo(design, **changes))
        assert err.value.param == end


def test_servo_travel_matches_model(continuum: Design) -> None:
    # q_i = q0 + sign (L0 - L)/r_p over the folding range, independently of the tendon module.
    mh, rp = continuum.mh, continuum.pulley_radius
    length = [2 * mh * math.sin(b / 2) for b in (continuum.beta_min, continuum.beta_max, continuum.beta_rest)]
    for servo in continuum.servos:
        ends = [servo.zero_deg + servo.sign * math.degrees((length[2] - L) / rp) for L in length[:2]]
        assert tendon.servo_travel_deg(continuum, servo) == pytest.approx((min(ends), max(ends)), abs=1e-9)


def test_large_pulley_radius_shrinks_travel(gripper: Design) -> None:
    # More tendon per degree needs a smaller pulley's larger turn: a tiny pulley is refused.
    with pytest.raises(DesignError) as err:
        gripper.replace(pulley_radius=20.0)
    assert err.value.param in ("min_deg", "max_deg")
    gripper.replace(pulley_radius=80.0)


def test_replace_crease_fields_and_geometry_only(gripper: Design) -> None:
    taller = gripper.replace(m=10, servos=())
    assert taller.crease.m == 10 and gripper.crease.m == 8
    assert taller.mh == pytest.approx(150.0, abs=1e-7)
    assert taller.servos == ()
    wider = gripper.replace(crease=Crease(6, 8, 60.0, 10.0, 51.339745962, 18.660254038), servos=())
    assert wider.r_d == pytest.approx(50.0)


def _toml_with(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new, 1)


@pytest.mark.parametrize(
    ("old", "new", "param"),
    [
        ("n = 6 ", "n = 6\nq = 1 ", "crease.q"),
        ("[folding]", "[folding]\nbeta_rest_deg = 3", "folding.beta_rest_deg"),
        ("beta_max_deg = 120.0", "", "folding.beta_max_deg"),
        ('name = "prototype-gripper"', 'name = "x"\ncolour = "red"', "colour"),
        ("sign = 1", "sign = 1\nspeed = 3", "servo.speed"),
        ("min_deg = -135.0", "", "servo.min_deg"),
        ("m = 8 ", "m = 8.0 ", "m"),
        ("beta_min_deg = 5.0", 'beta_min_deg = "5"', "beta_min"),
        ("beta_min_deg = 5.0", "beta_min_deg = 0.0", "beta_min"),
        ("n = 6 ", "n = = 6", "toml"),
    ],
)
def test_toml_errors(tmp_path: Path, old: str, new: str, param: str) -> None:
    p = tmp_path / "bad.toml"
    p.write_text(_toml_with(default_design_text("gripper"), old, new))
    with pytest.raises(DesignError) as err:
        load_design(p)
    assert err.value.param == param


def test_toml_without_servos_is_refused(tmp_path: Path) -> None:
    text = default_design_text("continuum")
    p = tmp_path / "noservo.toml"
    p.write_text(text[: text.index("[[servo]]")])
    with pytest.raises(DesignError) as err:
        load_design(p)
    assert err.value.param == "servo"


def test_rectangle_tolerance(gripper: Design) -> None:
    c = gripper.crease
    gripper.replace(a0=c.a0 + 0.5 * RECTANGLE_TOL_MM)
    with pytest.raises(DesignError) as err:
        gripper.replace(a0=c.a0 + 2 * RECTANGLE_TOL_MM)
    assert err.value.param == "b1"
