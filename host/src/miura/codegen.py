"""Writes the firmware's model constants header from constants.py and the default designs.

    python -m miura.codegen            write firmware/lib/miura_core/src/model_constants_gen.h
    python -m miura.codegen --check    exit 1 if the committed header differs from what it would write
    python -m miura.codegen --stdout   print it instead

Formats are those of docs/ARCHITECTURE.md: lengths Q16.16 mm (_Q16), angles Q3.28 rad (_QANG),
each rounded to nearest (half away from zero) by miura.model.quantize, the rounding the host's
designs and the firmware's decimal parser use too (the designs here are already rounded, so their
values are exact); so MIURA_BOUNDARY_TOL_QANG, 1e-4 deg = 468.508
qang, is 469, which widens the firmware's folding range by 1.8e-9 rad more than the host's: far
below the fixed-point IK's own error, and far inside the 0.5-tolerance margin at which the
reference vectors probe the boundary. Every value carries its decimal meaning in a comment. Designs: MIURA_DEFAULT_* is gripper.toml (the default design),
MIURA_CONTINUUM_* the two-servo bench of continuum.toml.
"""

from __future__ import annotations

import argparse
import difflib
import math
import sys
from pathlib import Path

from miura import constants
from miura.model import quantize
from miura.model.design import KINDS, ROUTINGS, SERVO_BUSES, THETA_MAX_LIMIT_RAD, Design, load_design
from miura.model.kinematics import IkStatus, theta_limit

HEADER_REL = Path("firmware/lib/miura_core/src/model_constants_gen.h")
Q16_ONE = quantize.Q16_ONE
QANG_ONE = quantize.QANG_ONE
INT32 = quantize.INT32
DESIGN_PREFIXES = (("DEFAULT", "gripper"), ("CONTINUUM", "continuum"))


def repo_root() -> Path:
    """The work tree this package lives in (host/src/miura/codegen.py -> the root)."""
    return Path(__file__).resolve().parents[3]


def _fits(q: int, value: float, name: str) -> int:
    if not INT32[0] <= q <= INT32[1]:
        raise ValueError(f"{name} = {value!r} does not fit its int32 fixed-point format")
    return q


def q16(mm: float, name: str = "value") -> int:
    return _fits(quantize.q16_raw(mm), mm, name)


def qang(rad: float, name: str = "value") -> int:
    return _fits(quantize.qang_raw(rad), rad, name)


class _Writer:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def define(self, name: str, value: int | str, comment: str) -> None:
        self.lines.append(f"#define {name:<40} {value}  /* {comment} */")

    def blank(self, comment: str = "") -> None:
        self.lines.append("")
        if comment:
            self.lines.append(f"/* {comment} */")


def _length(w: _Writer, name: str, mm: float) -> None:
    w.define(name, q16(mm, name), f"{mm!r} mm")


def _angle(w: _Writer, name: str, rad: float) -> None:
    w.define(name, qang(rad, name), f"{math.degrees(rad)!r} deg = {rad!r} rad")


def _design(w: _Writer, prefix: str, kind: str, design: Design) -> None:
    p = f"MIURA_{prefix}_"
    c = design.crease
    w.blank(f"{prefix.lower()} design {design.name!r} (designs/{kind}.toml)")
    w.define(p + "N", c.n, "units around the tube")
    w.define(p + "M", c.m, "unit rows along the axis")
    for field in ("a0", "b0", "a1", "b1"):
        _length(w, f"{p}{field.upper()}_Q16", getattr(c, field))
    _angle(w, p + "BETA_MIN_QANG", design.beta_min)
    _angle(w, p + "BETA_MAX_QANG", design.beta_max)
    _angle(w, p + "BETA_REST_QANG", design.beta_rest)
    _length(w, p + "PULLEY_Q16", design.pulley_radius)
    _length(w, p + "BASE_RADIUS_Q16", design.base_radius)
    w.define(p + "SEGMENTS", design.segments, "segments (fingers)")
    w.define(p + "RIG_KIND", f"MIURA_RIG_KIND_{design.kind.upper()}", design.kind)
    w.define(p + "ROUTING", f"MIURA_ROUTING_{design.routing.upper()}", design.routing)
    w.define(p + "SERVO_BUS", f"MIURA_SERVO_BUS_{design.servo_bus.upper()}", design.servo_bus)
    w.lines.append("/* derived (model.md s.1, s.4), for tests and static checks */")
    _length(w, p + "H_Q16", design.h)
    _length(w, p + "MH_Q16", design.mh)
    _length(w, p + "R_D_Q16", design.r_d)
    _angle(w, p + "THETA_MAX_QANG", design.theta_max)
    _angle(w, p + "THETA_LIMIT_QANG", theta_limit(design))
    w.lines.append("/* IK refuses |Theta| > THETA_LIMIT first: THETA_MAX widened by the boundary tolerance */")
    w.define(p + "SERVO_COUNT", len(design.servos), "servos of the layout below")
    w.lines.append(f"/* X(seg, side, id, zero_qang, sign, min_qang, max_qang); side 0 = one-servo finger */")
    w.lines.append(f"#define {p}SERVOS(X) \\")
    for s in design.servos:
        args = ", ".join(
            str(v)
            for v in (
                s.seg, s.side, s.id, qang(math.radians(s.zero_deg), "zero_deg"), s.sign,
                qang(math.radians(s.min_deg), "min_deg"), qang(math.radians(s.max_deg), "max_deg"),
            )
        )  # fmt: skip
        w.lines.append(
            f"    X({args}) /* id {s.id}: seg {s.seg} side {s.side}, zero {s.zero_deg!r} deg, "
            f"sign {s.sign:+d}, range [{s.min_deg!r}, {s.max_deg!r}] deg */ \\"
        )
    w.lines.append("    /* end */")


def render(designs: dict[str, Design] | None = None) -> str:
    """The header's full text for the given (default: packaged) designs, keyed by kind."""
    if designs is None:
        designs = {kind: load_design(None, kind=kind) for _, kind in DESIGN_PREFIXES}
    w = _Writer()
    w.lines += [
        "/* GENERATED by `python -m miura.codegen` from host/src/miura/constants.py and",
        " * host/src/miura/designs/{gripper,continuum}.toml. Do not edit: change those and regenerate;",
        " * the host test test_codegen.py fails while this file is stale.",
        " * Q16 = Q16.16 mm, QANG = Q3.28 rad. */",
        "#ifndef MIURA_MODEL_CONSTANTS_GEN_H",
        "#define MIURA_MODEL_CONSTANTS_GEN_H",
    ]
    w.blank("protocol and model constants (constants.py)")
    w.define("MIURA_PROTO_MAJOR", constants.PROTO_MAJOR, "protocol major version")
    tol = math.radians(constants.BOUNDARY_TOL_DEG)
    w.define("MIURA_BOUNDARY_TOL_QANG", qang(tol), f"{constants.BOUNDARY_TOL_DEG!r} deg = {tol!r} rad")
    _length(w, "MIURA_LENGTH_LIMIT_Q16", constants.LENGTH_LIMIT_MM)
    w.define("MIURA_RECT_TOL_Q16", constants.RECTANGLE_TOL_Q16, "a0 + b0 = a1 + b1 to this many LSB")
    _angle(w, "MIURA_THETA_MAX_LIMIT_QANG", THETA_MAX_LIMIT_RAD)
    text = constants.THETA_MAX_LIMIT_TEXT
    if '"' in text or "\\" in text or "*/" in text:
        raise ValueError(f"THETA_MAX_LIMIT_TEXT {text!r} cannot be a plain C string")
    w.define("MIURA_THETA_MAX_LIMIT_TEXT", f'"{text}"', "design refused as beta_max: Theta_lim > THETA_MAX_LIMIT")
    lo, hi = constants.BETA_ARG_RANGE_DEG
    _angle(w, "MIURA_BETA_ARG_MIN_QANG", math.radians(lo))
    _angle(w, "MIURA_BETA_ARG_MAX_QANG", math.radians(hi))
    w.blank("enumerations of the design files")
    for i, kind in enumerate(KINDS):
        w.define(f"MIURA_RIG_KIND_{kind.upper()}", i, f'kind = "{kind}"')
    for i, routing in enumerate(ROUTINGS):
        w.define(f"MIURA_ROUTING_{routing.upper()}", i, f'routing = "{routing}"')
    for i, bus in enumerate(SERVO_BUSES):
        w.define(f"MIURA_SERVO_BUS_{bus.upper()}", i, f'servo_bus = "{bus}"')
    w.blank("IK status codes (miura.model.kinematics.IkStatus): X(name, code)")
    w.lines.append("#define MIURA_IK_STATUSES(X) \\")
    for st in IkStatus:
        w.lines.append(f"    X({st.name}, {int(st)}) \\")
    w.lines.append("    /* end */")
    for prefix, kind in DESIGN_PREFIXES:
        _design(w, prefix, kind, designs[kind])
    w.blank()
    w.lines.append("#endif /* MIURA_MODEL_CONSTANTS_GEN_H */")
    return "\n".join(w.lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m miura.codegen", description="write the firmware's model constants header")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true", help="exit 1 if the header on disk is not what would be written")
    mode.add_argument("--stdout", action="store_true", help="print the header instead of writing it")
    ap.add_argument("--out", type=Path, default=None, help=f"header path (default: <repo>/{HEADER_REL})")
    args = ap.parse_args(argv)
    out: Path = args.out or repo_root() / HEADER_REL
    text = render()
    if args.stdout:
        sys.stdout.write(text)
        return 0
    return write_or_check(out, text, args.check, "codegen", "python -m miura.codegen", context=1, limit=60)


def write_or_check(out: Path, text: str, check: bool, tool: str, command: str, *, context: int, limit: int) -> int:
    """Write a generated file, or with ``check`` exit 1 (and show a diff) if the one on disk differs."""
    if check:
        current = out.read_text(encoding="utf-8") if out.exists() else ""
        if current == text:
            return 0
        diff = difflib.unified_diff(current.splitlines(), text.splitlines(), str(out), "generated", lineterm="", n=context)
        sys.stderr.write("\n".join(list(diff)[:limit]) + "\n")
        sys.stderr.write(f"{tool}: {out} is stale; run `{command}`\n")
        return 1
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    sys.stderr.write(f"{tool}: wrote {out}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
