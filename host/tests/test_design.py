"""Design loading, validation and derived quantities (model.md sections 1, 2, 5 and 8)."""

from __future__ import annotations

import dataclasses
import math
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any

import pytest

from miura.constants import RECTANGLE_TOL_Q16, THETA_MAX_LIMIT_DEG, THETA_MAX_LIMIT_TEXT
from miura.model import quantize, tendon
from miura.model.design import (
    RECTANGLE_TOL_MM,
    THETA_MAX_LIMIT_RAD,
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
    # a1, b1 are held to 1/65536 mm as the controller holds them, which leaves h 1.1e-5 mm short.
    assert gripper.h == pytest.approx(15.0, abs=2e-5)
    assert gripper.mh == pytest.approx(120.0, abs=2e-4)
    assert gripper.h == pytest.approx((42.5 - (2791162 - 1140998) / 65536) / (2 * math.tan(math.pi / 6)), rel=1e-15)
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
    assert gripper.tube_length(hi) == pytest.approx(2 * 120.0 * math.sin(math.radians(60.0)), rel=1e-6)
    assert gripper.tube_length(gripper.beta_max) == pytest.approx(2 * gripper.mh * math.sin(gripper.beta_max / 2), rel=1e-15)
    assert gripper.stowage_ratio == pytest.approx(math.sin(hi / 2) / math.sin(lo / 2), rel=1e-7)
    ratio = math.sin(gripper.beta_max / 2) / math.sin(gripper.beta_min / 2)
    assert gripper.stowage_ratio == pytest.approx(ratio, rel=1e-12)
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
    assert taller.mh == pytest.approx(150.0, abs=2e-4)
    assert taller.mh == 10 * gripper.h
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


def test_designs_are_held_as_the_controller_holds_them(gripper: Design, continuum: Design) -> None:
    for d in (gripper, continuum):
        c = d.crease
        for v in (c.a0, c.b0, c.a1, c.b1, d.base_radius, d.pulley_radius):
            assert (Fraction(v) * 65536).denominator == 1, v
        for v in (d.beta_min, d.beta_max, d.beta_rest):
            assert (Fraction(v) * 2**28).denominator == 1, v
        for s in d.servos:
            for deg in (s.zero_deg, s.min_deg, s.max_deg):
                k = quantize.qang_raw(math.radians(deg))
                assert quantize.qang_raw_deg(deg) == k and math.degrees(k / 2**28) == deg
    # The default's decimal a1, b1 as the firmware header has them (MIURA_DEFAULT_A1_Q16, _B1_Q16).
    assert gripper.crease.a1 == 2791162 / 65536 and gripper.crease.b1 == 1140998 / 65536
    assert quantize.qang_raw(gripper.beta_max) == 562209904
    # Rounding is idempotent: a rebuilt design is the same design.
    assert gripper.replace() == gripper
    assert gripper.replace(a1=gripper.crease.a1, beta_max=gripper.beta_max) == gripper
    # Building from unrounded numbers rounds them.
    d = gripper.replace(a0=51.25 + 0.4 / 65536, beta_max=math.radians(119.5))
    assert d.crease.a0 == 51.25
    assert d.beta_max == round(math.radians(119.5) * 2**28) / 2**28


def test_rounding_is_that_of_the_firmware_parser() -> None:
    # proto_num_to_fixed: nearest, ties away from zero, on the exact decimal value.
    tie = Decimal(1) / 2**17  # exactly half an LSB
    assert quantize.q16_raw(tie) == 1 and quantize.q16_raw(-tie) == -1
    assert quantize.q16_raw(Decimal("0.00000762939453124999999999")) == 0
    assert quantize.q16_raw(float("0.00000762939453124999999999")) == 1  # the float is the tie itself
    assert quantize.qang_raw(-math.pi) == -quantize.qang_raw(math.pi)
    # Degrees go through the parser's constant round(pi/180 * 2^60) / 2^32.
    assert quantize.DEG_TO_QANG_K == round(Fraction(math.pi) / 180 * 2**60)
    for deg in ("5.0", "120.0", "60", "-135", "0.0001", "179.999999"):
        assert quantize.qang_raw_deg(Decimal(deg)) == round(math.radians(float(deg)) * 2**28)
    with pytest.raises(ValueError):
        quantize.q16_raw(float("nan"))


def test_design_files_are_rounded_from_their_literals(tmp_path: Path) -> None:
    # Half an LSB above 51.25 less 1e-26: the literal rounds down, its nearest float (the tie) up.
    text = _toml_with(default_design_text("gripper"), "a0 = 51.25 ", "a0 = 51.25000762939453124999999999 ")
    p = tmp_path / "g.toml"
    p.write_text(text)
    assert load_design(p).crease.a0 == 51.25
    assert quantize.length(51.25000762939453124999999999) == 51.25 + 1 / 65536


def test_rectangle_is_checked_as_the_firmware_checks_it(gripper: Design) -> None:
    c = gripper.crease
    lsb = 1 / 65536
    gripper.replace(a0=c.a0 + RECTANGLE_TOL_Q16 * lsb)
    with pytest.raises(DesignError) as err:
        gripper.replace(a0=c.a0 + (RECTANGLE_TOL_Q16 + 1) * lsb)
    assert err.value.param == "b1"


def test_theta_max_limit_is_the_firmware_one(gripper: Design) -> None:
    assert THETA_MAX_LIMIT_DEG == 229.0
    assert THETA_MAX_LIMIT_RAD == quantize.qang_raw_deg(THETA_MAX_LIMIT_DEG) / 2**28
    # m = 14 would bend 233 deg: refused, naming beta_max, with design.cpp's theta_max text.
    with pytest.raises(DesignError) as err:
        gripper.replace(m=14, pulley_radius=120.0)
    assert err.value.param == "beta_max" and THETA_MAX_LIMIT_TEXT in str(err.value)
    # Between 229 deg and the polynomial's 4 rad (229.18 deg): refused too, as on the firmware
    # (test_design.cpp uses the same two designs). The larger pulley keeps the servos in range.
    ok = gripper.replace(m=13, beta_max=math.radians(132.0), pulley_radius=80.0)
    assert math.degrees(ok.theta_lim) == pytest.approx(228.69, abs=0.01)
    with pytest.raises(DesignError) as err:
        gripper.replace(m=13, beta_max=math.radians(132.5), pulley_radius=80.0)
    assert err.value.param == "beta_max"
    assert "229.156 deg" in str(err.value)
    # Geometry-only designs cannot go to a controller: workspace studies may bend further.
    assert math.degrees(gripper.replace(m=14, servos=()).theta_max) == pytest.approx(232.8, abs=0.1)
