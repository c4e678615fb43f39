"""A Miura-ori tube design: crease pattern, folding range, rig and servo layout.

A ``Design`` is immutable and always valid: construction validates it (model.md sections 1, 5
and 8) and refuses a bad one with a ``DesignError`` naming the offending parameter. Angles are
radians inside the dataclass; the TOML files give them in degrees.

Geometry-only designs: ``servos=()`` is accepted (the servo checks then have nothing to check),
so that sensitivity studies can vary m, h or r_d without a servo layout that no longer covers
the new tendon travel. Such a design cannot be configured on a controller, so the controller's
bending-range limit (constants.THETA_MAX_LIMIT_DEG, the firmware's DesignError::theta_max) is
checked only for designs with servos: workspace studies may bend beyond it (even beyond a full
turn). TOML files must always list their servos.

Every design is held as the controller holds it: construction rounds each length (a0, b0, a1, b1,
base_radius, pulley_radius) to the nearest 1/65536 mm and each angle (beta_min, beta_max,
beta_rest, the servos' zero/min/max) to the nearest 2^-28 rad, ties away from zero, exactly as the
firmware's decimal parser rounds the same numbers (model/quantize.py, the one place this happens;
design files are read with exact decimals for it). Why: reachability at the folding limits is
decided with a tolerance of 1e-4 deg on both sides (model.md s.4), and the unrounded default design
(a1 = 42.589745962 mm) differs from the firmware's by up to 7.6e-6 mm in a1, b1, which moves m*h by
~1e-4 mm and beta near 120 deg by about two tolerances. On the same rounded design the two differ
only by the firmware's arithmetic (~1e-6 deg). So the default's h is 14.99998920 mm, not 15 mm.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from decimal import Decimal
from importlib import resources
from pathlib import Path
from typing import Any, overload

import numpy as np
import numpy.typing as npt

from miura.constants import BOUNDARY_TOL_RAD, RECTANGLE_TOL_Q16, THETA_MAX_LIMIT_DEG, THETA_MAX_LIMIT_TEXT
from miura.model import quantize, tendon

# a0 + b0 = a1 + b1 (the unit is a rectangle) is checked on the rounded lengths, to the firmware's
# tolerance (constants.RECTANGLE_TOL_Q16 LSB of Q16.16).
RECTANGLE_TOL_MM = RECTANGLE_TOL_Q16 / quantize.Q16_ONE
# The bending-range limit as the firmware compares it (rounded to Q3.28), in rad.
THETA_MAX_LIMIT_RAD = quantize.angle_of_deg(THETA_MAX_LIMIT_DEG)

KINDS = ("gripper", "continuum")
ROUTINGS = ("antagonistic", "single")
SERVO_BUSES = ("zp", "sts")
# Both buses reserve 0xFE (254) for broadcast; 255 is not an id either.
SERVO_ID_MAX = 253

FloatArray = npt.NDArray[np.float64]


class DesignError(ValueError):
    """An invalid design; ``param`` names the offending parameter."""

    def __init__(self, param: str, message: str) -> None:
        super().__init__(f"invalid design parameter {param!r}: {message}")
        self.param = param


def _require_int(param: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise DesignError(param, f"must be an integer, got {value!r}")
    return value


def _require_real(param: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DesignError(param, f"must be a number, got {value!r}")
    if not math.isfinite(value):
        raise DesignError(param, f"must be finite, got {value!r}")
    return float(value)


def _require_positive(param: str, value: object, unit: str = "mm") -> float:
    v = _require_real(param, value)
    if v <= 0.0:
        raise DesignError(param, f"must be positive, got {v!r} {unit}")
    return v


def _set(obj: object, name: str, value: float) -> None:
    """Stores the rounded value in a frozen dataclass during its own validation."""
    object.__setattr__(obj, name, value)


def _require_choice(param: str, value: object, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise DesignError(param, f"must be one of {', '.join(choices)}; got {value!r}")
    return value


@dataclass(frozen=True)
class Crease:
    """One unit of the crease pattern (model.md section 1), lengths in mm."""

    n: int
    m: int
    a0: float
    b0: float
    a1: float
    b1: float

    def __post_init__(self) -> None:
        if _require_int("n", self.n) < 3:
            raise DesignError("n", f"the tube needs at least 3 units around it, got n = {self.n}")
        if _require_int("m", self.m) < 1:
            raise DesignError("m", f"the tube needs at least 1 unit row, got m = {self.m}")
        raw = {}
        for name in ("a0", "b0", "a1", "b1"):
            given = _require_positive(name, getattr(self, name))
            raw[name] = quantize.q16_raw(given)
            if raw[name] <= 0:
                raise DesignError(name, f"{given!r} mm rounds to 0 at the controller's 1/65536 mm")
            _set(self, name, raw[name] / quantize.Q16_ONE)
        if abs(raw["a0"] + raw["b0"] - raw["a1"] - raw["b1"]) > RECTANGLE_TOL_Q16:
            raise DesignError(
                "b1",
                f"the unit must be a rectangle: a0 + b0 = {self.a0 + self.b0!r} mm but a1 + b1 = "
                f"{self.a1 + self.b1!r} mm (tolerance {RECTANGLE_TOL_MM} mm)",
            )
        e_out, e_in = self.a0 - self.b0, self.a1 - self.b1
        if e_in <= 0.0:
            raise DesignError("e_in", f"e_in = a1 - b1 = {e_in!r} mm must be positive")
        if e_out <= e_in:
            raise DesignError(
                "e_out", f"e_out = a0 - b0 = {e_out!r} mm must exceed e_in = a1 - b1 = {e_in!r} mm"
            )


@dataclass(frozen=True)
class ServoSpec:
    """One servo: side 0 drives a one-servo finger, side 1/2 the tendon of a two-servo segment.

    zero_deg is the servo angle q0 at the rest pose (beta_i = beta_rest); min_deg/max_deg is the
    servo's own range; sign says which way it turns to shorten its tendon.
    """

    seg: int
    side: int
    id: int
    zero_deg: float
    sign: int
    min_deg: float
    max_deg: float

    def __post_init__(self) -> None:
        if _require_int("seg", self.seg) < 0:
            raise DesignError("seg", f"must be >= 0, got {self.seg}")
        if _require_int("side", self.side) not in (0, 1, 2):
            raise DesignError("side", f"must be 0 (finger), 1 or 2, got {self.side}")
        if not 0 <= _require_int("id", self.id) <= SERVO_ID_MAX:
            raise DesignError("id", f"must be in 0..{SERVO_ID_MAX}, got {self.id}")
        if _require_int("sign", self.sign) not in (-1, 1):
            raise DesignError("sign", f"must be +1 or -1, got {self.sign}")
        lo = quantize.angle_deg(_require_real("min_deg", self.min_deg))
        hi = quantize.angle_deg(_require_real("max_deg", self.max_deg))
        _set(self, "min_deg", lo)
        _set(self, "max_deg", hi)
        if lo >= hi:
            raise DesignError("max_deg", f"servo {self.id}: max_deg {hi!r} must exceed min_deg {lo!r}")
        q0 = quantize.angle_deg(_require_real("zero_deg", self.zero_deg))
        _set(self, "zero_deg", q0)
        if not lo <= q0 <= hi:
            raise DesignError(
                "zero_deg", f"servo {self.id}: zero_deg {q0!r} lies outside its range [{lo!r}, {hi!r}]"
            )


@dataclass(frozen=True)
class Design:
    """A validated design. Angles in radians, lengths in mm."""

    name: str
    crease: Crease
    beta_min: float
    beta_max: float
    kind: str
    segments: int
    base_radius: float
    pulley_radius: float
    servo_bus: str
    routing: str
    beta_rest: float
    servos: tuple[ServoSpec, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise DesignError("name", "must be a non-empty string")
        if not isinstance(self.crease, Crease):
            raise DesignError("crease", f"must be a Crease, got {type(self.crease).__name__}")
        lo = quantize.angle(_require_real("beta_min", self.beta_min))
        hi = quantize.angle(_require_real("beta_max", self.beta_max))
        _set(self, "beta_min", lo)
        _set(self, "beta_max", hi)
        if not 0.0 < lo < math.pi:
            raise DesignError("beta_min", f"must lie in (0, 180) deg, got {math.degrees(lo)!r} deg")
        if not 0.0 < hi < math.pi:
            raise DesignError("beta_max", f"must lie in (0, 180) deg, got {math.degrees(hi)!r} deg")
        if lo >= hi:
            raise DesignError(
                "beta_max",
                f"the folding range is empty: beta_max {math.degrees(hi)!r} deg <= "
                f"beta_min {math.degrees(lo)!r} deg",
            )
        _require_choice("kind", self.kind, KINDS)
        if _require_int("segments", self.segments) < 1:
            raise DesignError("segments", f"must be >= 1, got {self.segments}")
        br = quantize.length(_require_real("base_radius", self.base_radius))
        _set(self, "base_radius", br)
        if br < 0.0 or (self.kind == "gripper" and br == 0.0):
            raise DesignError("base_radius", f"must be positive for a gripper, >= 0 otherwise; got {br!r}")
        rp = quantize.length(_require_positive("pulley_radius", self.pulley_radius))
        if rp <= 0.0:
            raise DesignError("pulley_radius", f"{self.pulley_radius!r} mm rounds to 0 at the controller's 1/65536 mm")
        _set(self, "pulley_radius", rp)
        _require_choice("servo_bus", self.servo_bus, SERVO_BUSES)
        _require_choice("routing", self.routing, ROUTINGS)
        rest = quantize.angle(_require_real("beta_rest", self.beta_rest))
        _set(self, "beta_rest", rest)
        if not lo <= rest <= hi:
            raise DesignError(
                "beta_rest",
                f"{math.degrees(rest)!r} deg lies outside the folding range "
                f"[{math.degrees(lo)!r}, {math.degrees(hi)!r}] deg",
            )
        if self.kind == "gripper":
            b_lo, b_hi = tendon.finger_bend_range(self)
            if b_hi <= b_lo:
                raise DesignError(
                    "beta_rest",
                    f"a {self.routing} finger resting at {math.degrees(rest)!r} deg cannot bend",
                )
        self._validate_servos()

    def _validate_servos(self) -> None:
        if not isinstance(self.servos, tuple) or not all(isinstance(s, ServoSpec) for s in self.servos):
            raise DesignError("servos", "must be a tuple of ServoSpec")
        if not self.servos:
            return
        # A design with servos is one a controller can run: its IK's domain bounds the bending range.
        if self.theta_lim > THETA_MAX_LIMIT_RAD:
            raise DesignError(
                "beta_max",
                f"{THETA_MAX_LIMIT_TEXT}: Theta_max = {math.degrees(self.theta_max):.6g} deg "
                f"({math.degrees(self.theta_lim):.6g} deg with the boundary tolerance)",
            )
        ids = [s.id for s in self.servos]
        dup = sorted({i for i in ids if ids.count(i) > 1})
        if dup:
            raise DesignError("id", f"servo ids must be unique; repeated: {dup}")
        sides = (0,) if self.kind == "gripper" else (1, 2)
        want = sorted((seg, side) for seg in range(self.segments) for side in sides)
        have = sorted((s.seg, s.side) for s in self.servos)
        if have != want:
            raise DesignError(
                "servos",
                f"a {self.kind} with {self.segments} segment(s) needs exactly one servo per "
                f"(seg, side) in {want}; the design has {have}",
            )
        for s in self.servos:
            q_lo, q_hi = tendon.servo_travel_deg(self, s)
            if q_lo < s.min_deg:
                raise DesignError(
                    "min_deg",
                    f"servo {s.id} (seg {s.seg}, side {s.side}) must reach {q_lo:.3f} deg to cover "
                    f"the tendon travel of the folding range, but min_deg is {s.min_deg!r}",
                )
            if q_hi > s.max_deg:
                raise DesignError(
                    "max_deg",
                    f"servo {s.id} (seg {s.seg}, side {s.side}) must reach {q_hi:.3f} deg to cover "
                    f"the tendon travel of the folding range, but max_deg is {s.max_deg!r}",
                )

    # Derived quantities (model.md sections 1, 2 and 4).

    @property
    def theta0(self) -> float:
        """Central angle of the polygon (rad)."""
        return 2.0 * math.pi / self.crease.n

    @property
    def e_out(self) -> float:
        return self.crease.a0 - self.crease.b0

    @property
    def e_in(self) -> float:
        return self.crease.a1 - self.crease.b1

    @property
    def h(self) -> float:
        """Facet height; the paper prints the difference the other way round (negative)."""
        return abs(self.e_out - self.e_in) / (2.0 * math.tan(self.theta0 / 2.0))

    @property
    def alpha(self) -> float:
        """Inclined crease angle (rad)."""
        return (math.pi - self.theta0) / 2.0

    @property
    def r1(self) -> float:
        """Circumradius of the inner polygon."""
        return self.e_in / (2.0 * math.sin(self.theta0 / 2.0))

    @property
    def r_d(self) -> float:
        """Circumradius of the outer polygon: where the tendons run."""
        return self.e_out / (2.0 * math.sin(self.theta0 / 2.0))

    @property
    def mh(self) -> float:
        return self.crease.m * self.h

    @property
    def theta_max(self) -> float:
        """Largest |Theta| (rad): the pose beta1 = beta_min, beta2 = beta_max."""
        return self.mh * (math.sin(self.beta_max / 2.0) - math.sin(self.beta_min / 2.0)) / self.r_d

    @property
    def theta_lim(self) -> float:
        """|Theta| above which IK refuses first: Theta of the tolerance-widened extreme pose."""
        lo = max(self.beta_min - BOUNDARY_TOL_RAD, 0.0)
        hi = min(self.beta_max + BOUNDARY_TOL_RAD, math.pi)
        return self.mh * (math.sin(hi / 2.0) - math.sin(lo / 2.0)) / self.r_d

    @overload
    def tube_length(self, beta: float) -> float: ...

    @overload
    def tube_length(self, beta: FloatArray) -> FloatArray: ...

    def tube_length(self, beta: float | FloatArray) -> float | FloatArray:
        """H(beta) = 2 m h sin(beta/2): the tube's length, and a lateral edge's (tendon) length."""
        if isinstance(beta, np.ndarray):
            return 2.0 * self.mh * np.sin(0.5 * beta)
        return 2.0 * self.mh * math.sin(0.5 * beta)

    @property
    def stowage_ratio(self) -> float:
        return self.tube_length(self.beta_max) / self.tube_length(self.beta_min)

    def facet_rotation(self, beta: float) -> float:
        """theta(beta) = 2 pi cos(beta/2) / n: rotation of each trapezoidal facet (rad)."""
        return 2.0 * math.pi * math.cos(beta / 2.0) / self.crease.n

    def servo(self, seg: int, side: int) -> ServoSpec:
        """The servo of (seg, side); side 0 for a one-servo finger."""
        for s in self.servos:
            if s.seg == seg and s.side == side:
                return s
        raise DesignError("servos", f"design {self.name!r} has no servo for seg {seg}, side {side}")

    def replace(self, **changes: Any) -> Design:
        """A validated copy with some fields changed; crease fields (n, m, a0, ...) are accepted too."""
        crease_names = {f.name for f in dataclasses.fields(Crease)}
        design_names = {f.name for f in dataclasses.fields(Design)}
        crease_changes = {k: v for k, v in changes.items() if k in crease_names}
        unknown = sorted(set(changes) - crease_names - design_names)
        if unknown:
            raise DesignError(unknown[0], "no such design parameter")
        rest = {k: v for k, v in changes.items() if k in design_names}
        if crease_changes:
            rest["crease"] = dataclasses.replace(rest.get("crease", self.crease), **crease_changes)
        return dataclasses.replace(self, **rest)


# TOML schema: section -> key -> Design/Crease field name (angles converted from degrees).
_SCHEMA: dict[str, dict[str, str]] = {
    "crease": {k: k for k in ("n", "m", "a0", "b0", "a1", "b1")},
    "folding": {"beta_min_deg": "beta_min", "beta_max_deg": "beta_max"},
    "rig": {
        "kind": "kind",
        "segments": "segments",
        "base_radius_mm": "base_radius",
        "pulley_radius_mm": "pulley_radius",
        "servo_bus": "servo_bus",
    },
    "finger": {"routing": "routing", "beta_rest_deg": "beta_rest"},
}
# A calibrated design's record of how it was fitted (miura.calibration.design_file); the design
# itself is the ordinary sections, so the table is carried along and not read here.
CALIBRATION_TABLE = "calibration"
_SERVO_KEYS = tuple(f.name for f in dataclasses.fields(ServoSpec))
# Real-valued keys, by how the controller rounds them (everything else is an int or a string).
_LENGTH_FIELDS = ("a0", "b0", "a1", "b1", "base_radius", "pulley_radius")
_SERVO_DEG_KEYS = ("zero_deg", "min_deg", "max_deg")
_ROUNDED_FIELDS = (*_LENGTH_FIELDS, *_SERVO_DEG_KEYS, "beta_min", "beta_max", "beta_rest")


def _from_toml(field: str, value: object, deg_to_rad: bool = False) -> Any:
    """A TOML value for a field; exact Decimals of lengths and angles are rounded here, from the
    literal, as the firmware rounds it. Anything else is left for the field's validation."""
    if isinstance(value, Decimal):
        if not value.is_finite() or field not in _ROUNDED_FIELDS:
            return float(value)
        try:
            if field in _LENGTH_FIELDS:
                return quantize.length(value)
            return quantize.angle_of_deg(value) if deg_to_rad else quantize.angle_deg(value)
        except OverflowError:  # beyond float64 (1e400): let validation say so
            return float(value)
    if deg_to_rad:
        return math.radians(_require_real(field, value))
    return value


def _section(doc: dict[str, Any], name: str) -> dict[str, Any]:
    sec = doc.get(name)
    if not isinstance(sec, dict):
        raise DesignError(name, f"missing [{name}] section")
    keys = _SCHEMA[name]
    unknown = sorted(set(sec) - set(keys))
    if unknown:
        raise DesignError(f"{name}.{unknown[0]}", f"unknown key in [{name}]; known: {', '.join(keys)}")
    missing = [k for k in keys if k not in sec]
    if missing:
        raise DesignError(f"{name}.{missing[0]}", f"missing key in [{name}]")
    return sec


def design_from_dict(doc: dict[str, Any]) -> Design:
    """Build a Design from a parsed TOML document (the layout of designs/*.toml).

    Reals may be floats or, as load_design parses them, exact Decimals (rounded from the literal).
    """
    top = set(doc) - {"name", "servo", CALIBRATION_TABLE, *_SCHEMA}
    if top:
        raise DesignError(sorted(top)[0], "unknown top-level key")
    if not isinstance(doc.get(CALIBRATION_TABLE, {}), dict):
        raise DesignError(CALIBRATION_TABLE, f"[{CALIBRATION_TABLE}] must be a table")
    fields: dict[str, Any] = {"name": doc.get("name")}
    for name, keys in _SCHEMA.items():
        sec = _section(doc, name)
        for key, field in keys.items():
            fields[field] = _from_toml(field, sec[key], deg_to_rad=key.endswith("_deg"))
    raw_servos = doc.get("servo")
    if not isinstance(raw_servos, list) or not raw_servos:
        raise DesignError("servo", "a design file must list its servos as [[servo]] tables")
    servos = []
    for entry in raw_servos:
        if not isinstance(entry, dict):
            raise DesignError("servo", "each [[servo]] must be a table")
        unknown = sorted(set(entry) - set(_SERVO_KEYS))
        if unknown:
            raise DesignError(f"servo.{unknown[0]}", f"unknown key; known: {', '.join(_SERVO_KEYS)}")
        missing = [k for k in _SERVO_KEYS if k not in entry]
        if missing:
            raise DesignError(f"servo.{missing[0]}", "missing key in [[servo]]")
        servos.append(ServoSpec(**{k: _from_toml(k, v) for k, v in entry.items()}))
    crease = Crease(**{k: fields.pop(k) for k in _SCHEMA["crease"]})
    return Design(crease=crease, servos=tuple(servos), **fields)


def default_design_text(kind: str = "gripper") -> str:
    """The packaged default TOML for a rig kind."""
    _require_choice("kind", kind, KINDS)
    return resources.files("miura").joinpath("designs", f"{kind}.toml").read_text(encoding="utf-8")


def load_design(path: str | Path | None = None, kind: str = "gripper") -> Design:
    """Load and validate a design file; None loads the packaged default for ``kind``.

    ``kind`` only picks the packaged file: a given file says its own kind. A missing or
    unreadable file raises OSError; a malformed or invalid one DesignError.
    """
    if path is None:
        text = default_design_text(kind)
    else:
        text = Path(path).read_text(encoding="utf-8")
    try:
        doc = tomllib.loads(text, parse_float=Decimal)
    except tomllib.TOMLDecodeError as exc:
        raise DesignError("toml", f"{path or kind}: {exc}") from exc
    return design_from_dict(doc)
