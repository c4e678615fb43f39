"""The controller's representation of a design's numbers: THE one place the host rounds them.

The firmware holds every length in Q16.16 mm and every angle in Q3.28 rad (docs/ARCHITECTURE.md),
and it gets them from decimal text (the protocol's config_set, proto_num.cpp) or from the
generated header (codegen.py, which calls this module). A host that evaluated the decimal design
instead would disagree with the firmware about targets on the reachability boundary: rounding a1
and b1 of the default design to 1/65536 mm moves m*h by ~1e-4 mm and beta near 120 deg by about two
boundary tolerances (model.md s.4). So the host rounds a design to these values when it builds one
(model/design.py) and both sides evaluate the same numbers.

Rounding is to nearest, ties away from zero, computed exactly (``fractions.Fraction``) on the value
given: a float's exact binary value, or a ``decimal.Decimal``'s exact decimal value (design files
are parsed with Decimal, so a file's literal is rounded as proto_num_to_fixed rounds the same
literal). Degrees are converted with the parser's own constant DEG_TO_QANG_K = round(pi/180 * 2^60):
a degree value D becomes round(D * K / 2^32) in Q3.28, bit for bit what the firmware computes.
Every rounded value k / 2^16 or k / 2^28 is a float64 exactly, so rounding is idempotent: a rounded
design rebuilt (``Design.replace``) or sent to the firmware as a repr() decimal stays the same.
"""

from __future__ import annotations

import math
from decimal import Decimal
from fractions import Fraction

Q16_ONE = 1 << 16  # lengths: Q16.16 mm
QANG_ONE = 1 << 28  # angles: Q3.28 rad
# proto_num_to_fixed's degree scale: value_deg * K / 2^32 is the angle in Q3.28 rad.
DEG_TO_QANG_K = 20122276272436452
INT32 = (-(1 << 31), (1 << 31) - 1)

Real = int | float | Decimal | Fraction


def round_half_away(v: Fraction) -> int:
    """Nearest integer, ties away from zero (proto_num_to_fixed, codegen)."""
    mag = math.floor(abs(v) + Fraction(1, 2))
    return -mag if v < 0 else mag


def _exact(v: Real, what: str) -> Fraction:
    if isinstance(v, float) and not math.isfinite(v) or isinstance(v, Decimal) and not v.is_finite():
        raise ValueError(f"{what} = {v!r} is not finite")
    return Fraction(v)


def q16_raw(mm: Real) -> int:
    """A length in mm as the raw Q16.16 integer the firmware holds."""
    return round_half_away(_exact(mm, "length") * Q16_ONE)


def qang_raw(rad: Real) -> int:
    """An angle in rad as the raw Q3.28 integer."""
    return round_half_away(_exact(rad, "angle") * QANG_ONE)


def qang_raw_deg(deg: Real) -> int:
    """An angle in degrees as the raw Q3.28 integer, as the firmware's decimal parser converts it."""
    return round_half_away(_exact(deg, "angle") * DEG_TO_QANG_K / (1 << 32))


def length(mm: Real) -> float:
    """A length (mm) rounded to the controller's 1/65536 mm."""
    return q16_raw(mm) / Q16_ONE


def angle(rad: Real) -> float:
    """An angle (rad) rounded to the controller's 2^-28 rad."""
    return qang_raw(rad) / QANG_ONE


def angle_of_deg(deg: Real) -> float:
    """An angle given in degrees, rounded to 2^-28 rad as the firmware parses it; result in rad."""
    return qang_raw_deg(deg) / QANG_ONE


def angle_deg(deg: Real) -> float:
    """An angle in degrees rounded to 2^-28 rad, expressed in degrees again (servo angles).

    math.degrees of k / 2^28 is within a few ulps of the exact value, so converting it back
    (qang_raw_deg or qang_raw(radians(.))) gives k again.
    """
    return math.degrees(angle_of_deg(deg))
