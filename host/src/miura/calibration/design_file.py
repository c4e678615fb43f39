"""The calibrated design: the fitted rig written as an ordinary design TOML a controller can hold.

What a controller holds (protocol/commands.toml, config scope and servo) decides what a fit can
put into a design: the crease (so m*h and r_d), each servo's zero ``q0`` and one ``pulley_r`` for
every servo. Fitted m*h and r_d become crease lengths with the same n, m and a0 + b0:

    e_out = 2 r_d sin(theta0/2),  e_in = e_out - 2 (m h / m) tan(theta0/2),
    a0, b0 = (a0 + b0 +- e_out) / 2,  a1, b1 = (a0 + b0 +- e_in) / 2

(the inverse of Design.r_d and Design.h). A per-servo pulley scale and the tendon stretch have no
place in a controller's configuration: they are refused by name unless the caller lists them as
recorded only, in which case the [calibration] table keeps them and the controller runs without
them. The measuring frame is the measuring system's, never the rig's: it is kept in the table.
"""

from __future__ import annotations

import dataclasses
import json
import math
import tomllib
from pathlib import Path
from typing import Any

from miura.calibration.fit import FitResult
from miura.calibration.params import FRAME, ParamError
from miura.model.design import CALIBRATION_TABLE, Design, Crease

# Fitted parameters no controller configuration can hold.
UNHELD_PREFIXES = ("scale:", "stretch")


def unheld(names: tuple[str, ...]) -> list[str]:
    return [n for n in names if n.startswith(UNHELD_PREFIXES)]


def calibrated_design(design: Design, result: FitResult, record: frozenset[str] = frozenset()) -> Design:
    """`design` with the fitted values it can hold; ParamError names a fitted parameter that the
    controller cannot hold and that `record` does not accept as recorded only."""
    refused = [n for n in unheld(result.names) if n not in record]
    if refused:
        n = refused[0]
        what = ("the controller holds one pulley_r for every servo (fit 'pulley' instead)" if n.startswith("scale:")
                else "the controller has no tendon-stretch parameter")
        raise ParamError(n, f"cannot be held by a controller: {what}; refit without it, or accept it as "
                            f"recorded in [{CALIBRATION_TABLE}] only (--record {n})")
    rig, fitted = result.rig, set(result.names)
    changes: dict[str, Any] = {"name": f"{design.name}-calibrated"}
    if fitted & {"mh", "r_d"}:
        changes["crease"] = _crease(design, rig.mh, rig.r_d)
    if "pulley" in fitted:
        changes["pulley_radius"] = design.pulley_radius * rig.scale[0]
    changes["servos"] = tuple(
        dataclasses.replace(s, zero_deg=rig.zero_deg[i]) if f"zero:{s.id}" in fitted else s
        for i, s in enumerate(design.servos))
    return dataclasses.replace(design, **changes)


def _crease(design: Design, mh: float, r_d: float) -> Crease:
    c = design.crease
    half = design.theta0 / 2.0
    e_out = 2.0 * r_d * math.sin(half)
    e_in = e_out - 2.0 * (mh / c.m) * math.tan(half)
    total = c.a0 + c.b0
    return Crease(n=c.n, m=c.m, a0=(total + e_out) / 2, b0=(total - e_out) / 2, a1=(total + e_in) / 2,
                  b1=(total - e_in) / 2)


def calibration_table(result: FitResult, runs: tuple[str, ...], source: Design,
                      record: frozenset[str] = frozenset()) -> dict[str, Any]:
    """The [calibration] table: where the fit came from and its figures."""
    params = result.as_dict()["params"]
    return {
        "from_design": source.name,
        "runs": list(runs),
        "loss": result.loss,
        "samples": result.samples,
        "poses": result.poses,
        "rms_before_mm": result.before["rms_mm"], "max_before_mm": result.before["max_mm"],
        "rms_after_mm": result.after["rms_mm"], "max_after_mm": result.after["max_mm"],
        "held": [n for n in result.names if n not in unheld(result.names) and n not in FRAME],
        "recorded": [n for n in result.names if n in record or n in FRAME],
        "fit": {n: {"value": p["value"], "se": p["se"], "unit": p["unit"]} for n, p in params.items()},
    }


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{json.dumps(k)} = {_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"no TOML form for {v!r}")


def design_toml(design: Design, calibration: dict[str, Any] | None = None) -> str:
    """A design file (the layout of designs/*.toml) that load_design reads back as `design`.

    Numbers are repr() of the held (rounded) values, which the loader rounds to the same values."""
    c = design.crease
    lines = [f"name = {_value(design.name)}", "", "[crease]"]
    lines += [f"{k} = {_value(getattr(c, k))}" for k in ("n", "m", "a0", "b0", "a1", "b1")]
    lines += ["", "[folding]", f"beta_min_deg = {math.degrees(design.beta_min)!r}",
              f"beta_max_deg = {math.degrees(design.beta_max)!r}", "", "[rig]", f"kind = {_value(design.kind)}",
              f"segments = {design.segments}", f"base_radius_mm = {design.base_radius!r}",
              f"pulley_radius_mm = {design.pulley_radius!r}", f"servo_bus = {_value(design.servo_bus)}", "",
              "[finger]", f"routing = {_value(design.routing)}", f"beta_rest_deg = {math.degrees(design.beta_rest)!r}"]
    for s in design.servos:
        lines += ["", "[[servo]]"] + [f"{f.name} = {_value(getattr(s, f.name))}" for f in dataclasses.fields(s)]
    if calibration:
        flat = {k: v for k, v in calibration.items() if not isinstance(v, dict)}
        lines += ["", f"[{CALIBRATION_TABLE}]"] + [f"{k} = {_value(v)}" for k, v in flat.items()]
        for k, table in calibration.items():
            if isinstance(table, dict):
                lines += ["", f"[{CALIBRATION_TABLE}.{k}]"] + [f"{json.dumps(n)} = {_value(v)}" for n, v in table.items()]
    return "\n".join(lines) + "\n"


def read_calibration(path: str | Path) -> dict[str, Any] | None:
    """The [calibration] table of a design file, None if it has none."""
    table = tomllib.loads(Path(path).read_text(encoding="utf-8")).get(CALIBRATION_TABLE)
    return table if isinstance(table, dict) else None
