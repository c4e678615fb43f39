"""A Design as the controller's configuration: the one mapping, the push and its check.

`design_to_config` gives the protocol's config fields (commands.toml, scope config and servo)
that a design determines: crease, folding range, rig kind and layout, pulley and base radius,
routing, beta_rest, servo bus and each servo. `push_design` sends them with config_set and then
reads config_get back: the controller must hold exactly the design's values (the design is
already rounded as the controller rounds it, model/quantize.py), else `ConfigSyncError` names
the first field that differs or that the controller refused. Used by `miura sim --design FILE`
and `miura --port URL config push --design FILE`.

Numbers go out as repr() decimals, which the controller rounds back to the same fixed-point
values. config_get reports them in millionths (mm, deg): lengths are compared as Q16.16 values
(1e-6 mm resolves 1/65536 mm), angles to the reply's resolution (half a millionth of a degree,
coarser than Q3.28's 2e-7 deg: an angle cannot be read back more exactly).
"""

from __future__ import annotations

import math
from typing import Any

from miura.client import Client, ClientError, ControllerError
from miura.model import quantize
from miura.model.design import SERVO_ID_MAX, Design

# The config fields a design sets, by how they compare after the round trip.
LENGTH_FIELDS = ("a0", "b0", "a1", "b1", "pulley_r", "base_radius")
ANGLE_FIELDS = ("beta_min", "beta_max", "beta_rest")
SERVO_ANGLE_FIELDS = ("q0", "q_min", "q_max")
# config_get's decimals are millionths; an angle read back is the held one to within this.
ANGLE_READBACK_TOL_DEG = 0.5e-6 + 1e-12


class ConfigSyncError(ClientError):
    """The controller refused a field of the design, or holds another value; ``field`` names it."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"config field {field!r}: {message}")
        self.field = field


def design_to_config(design: Design) -> dict[str, Any]:
    """The config fields of `design` (units of the protocol: mm, deg), servos as a `servos` list
    in the order of config_get (index = `servo` of config_set)."""
    c = design.crease
    return {
        "n": c.n, "m": c.m, "a0": c.a0, "b0": c.b0, "a1": c.a1, "b1": c.b1,
        "beta_min": math.degrees(design.beta_min), "beta_max": math.degrees(design.beta_max),
        "kind": design.kind, "nseg": design.segments, "nservo": len(design.servos),
        "pulley_r": design.pulley_radius, "base_radius": design.base_radius,
        "routing": design.routing, "beta_rest": math.degrees(design.beta_rest),
        "bus": design.servo_bus,
        "servos": [
            {"servo_id": s.id, "seg": s.seg, "side": s.side, "sign": s.sign,
             "q0": s.zero_deg, "q_min": s.min_deg, "q_max": s.max_deg}
            for s in design.servos
        ],
    }


def _same(field: str, want: Any, got: Any) -> bool:
    if field in LENGTH_FIELDS:
        return isinstance(got, (int, float)) and quantize.q16_raw(float(got)) == quantize.q16_raw(float(want))
    if field in ANGLE_FIELDS or field in SERVO_ANGLE_FIELDS:
        return isinstance(got, (int, float)) and abs(float(got) - float(want)) <= ANGLE_READBACK_TOL_DEG
    return bool(got == want) and type(got) is type(want)


def _held_servos(got: dict[str, Any]) -> list[Any]:
    held = got.get("servos")
    return held if isinstance(held, list) else []


def _differences(want: dict[str, Any], got: dict[str, Any]) -> tuple[dict[str, Any], list[tuple[int, dict[str, Any]]]]:
    """The top-level fields, and per servo index the servo fields, of `want` that `got` does not hold."""
    top = {k: v for k, v in want.items() if k != "servos" and not _same(k, v, got.get(k))}
    held_list = _held_servos(got)
    servos: list[tuple[int, dict[str, Any]]] = []
    for i, sv in enumerate(want.get("servos", [])):
        have = held_list[i] if i < len(held_list) and isinstance(held_list[i], dict) else {}
        diff = {k: v for k, v in sv.items() if not _same(k, v, have.get(k))}
        if diff:
            servos.append((i, diff))
    return top, servos


def config_mismatches(want: dict[str, Any], got: dict[str, Any]) -> list[tuple[str, Any, Any]]:
    """(field, wanted, held) for every design field that config_get reply `got` does not hold."""
    top, servos = _differences(want, got)
    out: list[tuple[str, Any, Any]] = [(k, v, got.get(k)) for k, v in top.items()]
    held_list = _held_servos(got)
    for i, diff in servos:
        have = held_list[i] if i < len(held_list) and isinstance(held_list[i], dict) else {}
        out.extend((f"servos[{i}].{k}", v, have.get(k)) for k, v in diff.items())
    return out


def _park_an_id(client: Client, refused: list[dict[str, Any]], want: dict[str, Any], held: list[Any],
                parked: set[int]) -> bool:
    """Servo ids that trade places (1 <-> 2) are each refused while the other holds the id: move
    one refused servo to an id that neither side uses, once per servo. True if one moved."""
    used = {s.get("servo_id") for s in held if isinstance(s, dict)} | {s["servo_id"] for s in want["servos"]}
    free = next((i for i in range(SERVO_ID_MAX, -1, -1) if i not in used), None)
    for req in refused:
        i = req.get("servo")
        if "servo_id" in req and isinstance(i, int) and i not in parked and free is not None:
            parked.add(i)
            try:
                client.request("config_set", servo=i, servo_id=free)
            except ControllerError:
                continue
            return True
    return False


def push_design(client: Client, design: Design) -> dict[str, Any]:
    """Configure the connected controller as `design` (not saved: config_save makes it stay) and
    check it with config_get; returns the config_get reply. ConfigSyncError names the field.

    The controller validates every config_set as a whole, so an intermediate state (the new
    crease with the old servo ranges, two servos briefly sharing an id) can be refused; the
    requests that are refused are retried after the others until none makes progress (servos
    that swap ids go through a free id)."""
    want = design_to_config(design)
    before = client.request("config_get")
    top, servos = _differences(want, before)
    pending: list[dict[str, Any]] = ([top] if top else []) + [{"servo": i, **diff} for i, diff in servos]
    held_list = _held_servos(before)
    last: ControllerError | None = None
    parked: set[int] = set()
    while pending:
        refused: list[dict[str, Any]] = []
        for req in pending:
            try:
                client.request("config_set", **req)
            except ControllerError as exc:
                refused.append(req)
                last = exc
        if len(refused) == len(pending) and not _park_an_id(client, refused, want, held_list, parked):
            assert last is not None
            fields = [k for k in refused[0] if k != "servo"]
            named = next((f for f in fields if f in last.msg), fields[0])
            where = f"servo {refused[0]['servo']}: " if "servo" in refused[0] else ""
            raise ConfigSyncError(named, f"{where}the controller refused the design's value "
                                         f"{refused[0][named]!r}: {last.code}: {last.msg}")
        pending = refused
    after = client.request("config_get")
    diffs = config_mismatches(want, after)
    if diffs:
        field, v, h = diffs[0]
        raise ConfigSyncError(field, f"the controller holds {h!r} after config_set, the design says {v!r}")
    return after
