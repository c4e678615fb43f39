"""One target syntax for ik, fk, move, beta, bend and finger: the segment first, then the target.

    miura ik 0 30 150            miura move 0 30 150          SEG X Y (mm)
    miura fk 0 30 60             miura beta 0 30 60           SEG BETA1 BETA2 (deg)
    miura finger 1 20            miura bend 1 20              SEG THETA (deg)

The flag spelling of earlier versions (`--x 30 --y 150 [--seg 0]`, `--beta1/--beta2`, `--theta`)
still works on every one of them; mixing the two is a usage error.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from typing import Callable

from miura.cli.common import UsageError, angle_deg, beta_deg, length_mm

Kind = str  # "point" (x, y mm), "betas" (beta1, beta2 deg) or "bend" (theta deg)

# kind -> the target's fields: (name, argument type, help)
FIELDS: dict[Kind, tuple[tuple[str, Callable[[str], float], str], ...]] = {
    "point": (("x", length_mm, "tip, lateral, mm (+x toward side 1)"),
              ("y", length_mm, "tip, along the base axis, mm")),
    "betas": (("beta1", beta_deg, "folding angle of side 1, deg (0..180)"),
              ("beta2", beta_deg, "folding angle of side 2, deg (0..180)")),
    "bend": (("theta", angle_deg, "bending angle Theta, deg (positive closes a finger)"),),
}


@dataclass(frozen=True)
class Target:
    seg: int
    values: tuple[float, ...]


def add_target(p: argparse.ArgumentParser, kind: Kind, seg_help: str = "segment (finger), counted from 0") -> None:
    """SEG and the target's fields as positionals, and the same as --seg/--FIELD flags."""
    p.add_argument("seg_pos", nargs="?", type=int, metavar="SEG", help=seg_help)
    for name, typ, help_ in FIELDS[kind]:
        p.add_argument(f"{name}_pos", nargs="?", type=typ, metavar=name.upper(), help=help_)
    flags = p.add_argument_group("the same as flags (older spelling)")
    flags.add_argument("--seg", type=int, dest="seg_flag", metavar="SEG", help="segment (default 0)")
    for name, typ, help_ in FIELDS[kind]:
        flags.add_argument(f"--{name}", type=typ, dest=f"{name}_flag", metavar=name.upper(), help=f"{help_} ({name.upper()})")
    p.set_defaults(target_kind=kind)


def target_of(args: argparse.Namespace) -> Target:
    """The target given either way; UsageError when it is incomplete or given both ways."""
    kind: Kind = args.target_kind
    names = [name for name, _, _ in FIELDS[kind]]
    spelled = " ".join(n.upper() for n in names)
    pos = [args.seg_pos] + [getattr(args, f"{n}_pos") for n in names]
    flag = [getattr(args, f"{n}_flag") for n in names]
    given_pos = [v is not None for v in pos]
    if any(given_pos):
        if args.seg_flag is not None or any(v is not None for v in flag):
            raise UsageError(f"give the target as SEG {spelled} or as flags, not both")
        if not all(given_pos):
            raise UsageError(f"the target is SEG {spelled}: {len(pos)} numbers, got {sum(given_pos)}")
        return Target(int(pos[0]), tuple(float(v) for v in pos[1:]))
    missing = [f"--{n}" for n, v in zip(names, flag) if v is None]
    if missing:
        raise UsageError(f"the target is SEG {spelled} (or {' '.join('--' + n + ' ' + n.upper() for n in names)}); "
                         f"missing {', '.join(missing)}")
    return Target(0 if args.seg_flag is None else int(args.seg_flag), tuple(float(v) for v in flag))
