"""Design variants for the sensitivity study (the paper's Fig. 6): one parameter at a time.

- fn: units per finger, the crease's m, with every unit unchanged (the finger grows with m).
- fL: finger length at full deployment, H(beta_max) = 2 m h sin(beta_max/2), set through h with
  m and the outer edge (so r_d) unchanged: the inner edge becomes e_in = e_out - 2 h tan(theta0/2),
  and a1, b1 follow from a0 - a1 = b1 - b0 = h tan(theta0/2) (model.md section 1).
- fr: finger radius r_d, through the outer edge e_out = 2 r_d sin(theta0/2) with h unchanged; the
  unit's length a0 + b0 scales with e_out, which keeps every length positive.
- bR: the base circumradius.

Variants carry no servos: a servo layout that covered the prototype's tendon travel need not cover
a longer finger's, and geometry does not need one. A value the crease cannot realise raises
DesignError naming the parameter (e.g. h so large that e_in <= 0).
"""

from __future__ import annotations

import math

from miura.model.design import Design, DesignError

PARAMS = ("fn", "fL", "fr", "bR")
UNITS = {"fn": "", "fL": "mm", "fr": "mm", "bR": "mm"}
LABELS = {
    "fn": "fn, units per finger m",
    "fL": "fL, finger length H(beta_max) (mm)",
    "fr": "fr, finger radius r_d (mm)",
    "bR": "bR, base circumradius (mm)",
}


def current(design: Design, param: str) -> float:
    """The design's own value of a sensitivity parameter."""
    if param == "fn":
        return float(design.crease.m)
    if param == "fL":
        return design.tube_length(design.beta_max)
    if param == "fr":
        return design.r_d
    if param == "bR":
        return design.base_radius
    raise ValueError(f"unknown sensitivity parameter {param!r}; known: {', '.join(PARAMS)}")


def with_value(design: Design, param: str, value: float) -> Design:
    """The design with one sensitivity parameter set to ``value`` (and no servos)."""
    base = design.replace(servos=())
    c = design.crease
    half_tan = math.tan(design.theta0 / 2.0)
    if param == "fn":
        if value != int(value):
            raise DesignError("m", f"fn is a whole number of units, got {value}")
        return base.replace(m=int(value))
    if param == "fL":
        if not value > 0.0:
            raise DesignError("h", f"fL must be positive, got {value} mm")
        h = value / (2.0 * c.m * math.sin(design.beta_max / 2.0))
        shift = h * half_tan
        if shift >= c.a0 or shift >= (c.a0 - c.b0) / 2.0:
            raise DesignError(
                "h",
                f"fL = {value:.6g} mm needs h = {h:.6g} mm, beyond what the outer edge "
                f"e_out = {design.e_out:.6g} mm allows ({design.e_out / (2.0 * half_tan):.6g} mm)",
            )
        return base.replace(a1=c.a0 - shift, b1=c.b0 + shift)
    if param == "fr":
        if not value > 0.0:
            raise DesignError("e_out", f"fr must be positive, got {value} mm")
        e_out = 2.0 * value * math.sin(design.theta0 / 2.0)
        length = (c.a0 + c.b0) * e_out / design.e_out
        shift = design.h * half_tan
        a0 = (length + e_out) / 2.0
        b0 = (length - e_out) / 2.0
        return base.replace(a0=a0, b0=b0, a1=a0 - shift, b1=b0 + shift)
    if param == "bR":
        return base.replace(base_radius=float(value))
    raise ValueError(f"unknown sensitivity parameter {param!r}; known: {', '.join(PARAMS)}")


def default_values(design: Design, param: str, count: int = 7) -> list[float]:
    """A sweep around the design's own value that stays valid."""
    v = current(design, param)
    if param == "fn":
        first = max(1, int(v) - 4)
        return [float(m) for m in range(first, first + 9)]
    if param == "fL":
        # h is bounded by e_in > 0: h < e_out / (2 tan(theta0/2)).
        h_top = design.e_out / (2.0 * math.tan(design.theta0 / 2.0))
        top = 2.0 * design.crease.m * h_top * math.sin(design.beta_max / 2.0)
        hi = min(1.5 * v, 0.95 * top)
        return [float(x) for x in _spread(0.5 * v, hi, count)]
    if param == "fr":
        # r_d must exceed h / cos(theta0/2), or e_in would vanish.
        lo = max(0.5 * v, 1.1 * design.h / math.cos(design.theta0 / 2.0))
        return [float(x) for x in _spread(lo, 1.5 * v, count)]
    return [float(x) for x in _spread(max(0.5 * v, 1.0), 1.5 * v, count)]


def _spread(lo: float, hi: float, count: int) -> list[float]:
    return [lo + (hi - lo) * i / (count - 1) for i in range(count)]
