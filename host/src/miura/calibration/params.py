"""The parameters a calibration can fit, by name, and their vector <-> AsBuilt mapping.

Names (units as reported):

- ``mh`` effective unit height times rows (mm), ``r_d`` tendon offset (mm);
- ``zero:ID`` servo ID's angle at the rest pose (deg); ``scale:ID`` its effective pulley radius
  over the design's (1); ``pulley`` one scale shared by every servo (1), which is what a
  controller's single ``pulley_r`` can hold;
- ``stretch`` elongation of the loaded tendon per rad of bend (mm/rad, model/as_built.py);
- ``frame_x``, ``frame_y`` (mm), ``frame_rot`` (deg): the measuring frame.

Groups in a ``--params`` list expand: ``zero`` and ``scale`` to every servo, ``frame`` to its
three. Why the defaults differ by kind: on a two-servo segment the tip depends on m*h only
through the rest length L0, which shifts both tendons as the two zeros do, so ``mh`` and both
zeros cannot be fitted together (the fit refuses it); on a one-servo finger only the ratio of
pulley radius to r_d appears, so ``pulley`` and ``r_d`` cannot.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from miura.model.as_built import AsBuilt
from miura.model.design import Design

FloatArray = npt.NDArray[np.float64]

DEFAULTS = {"continuum": "r_d,zero,pulley,stretch", "gripper": "mh,r_d,zero,stretch"}
GROUPS = ("mh", "r_d", "zero", "scale", "pulley", "stretch", "frame")
FRAME = ("frame_x", "frame_y", "frame_rot")
UNITS = {"mh": "mm", "r_d": "mm", "zero": "deg", "scale": "1", "pulley": "1", "stretch": "mm/rad",
         "frame_x": "mm", "frame_y": "mm", "frame_rot": "deg"}


class ParamError(ValueError):
    """A parameter list that cannot be fitted; ``param`` names the parameter."""

    def __init__(self, param: str, message: str) -> None:
        super().__init__(f"{param}: {message}")
        self.param = param


def unit(name: str) -> str:
    return UNITS[name.split(":")[0]]


def parse(design: Design, text: str | None) -> tuple[str, ...]:
    """The parameter names of a comma-separated list (None: the kind's default), groups expanded."""
    ids = [s.id for s in design.servos]
    out: list[str] = []
    for item in (text if text is not None else DEFAULTS[design.kind]).split(","):
        item = item.strip()
        if not item:
            continue
        base, _, sid = item.partition(":")
        if item in ("zero", "scale"):
            out.extend(f"{item}:{i}" for i in ids)
        elif item == "frame":
            out.extend(FRAME)
        elif base in ("zero", "scale") and sid:
            if not sid.isdigit() or int(sid) not in ids:
                raise ParamError(item, f"design {design.name!r} has no servo {sid}; its servos: {ids}")
            out.append(f"{base}:{int(sid)}")
        elif item in GROUPS or item in FRAME:
            out.append(item)
        else:
            raise ParamError(item, f"not a calibration parameter; known: {', '.join(GROUPS)}, "
                                   f"{', '.join(FRAME)}, zero:ID, scale:ID")
    dup = sorted({n for n in out if out.count(n) > 1})
    if dup:
        raise ParamError(dup[0], "given twice")
    if "pulley" in out and any(n.startswith("scale:") for n in out):
        raise ParamError("pulley", "is one scale for every servo; fit it or per-servo scale:ID, not both")
    if not out:
        raise ParamError("params", "the list is empty")
    return tuple(out)


@dataclass(frozen=True)
class ParamSpace:
    """Chosen parameters of a design; everything else stays at ``start``'s value."""

    design: Design
    names: tuple[str, ...]
    start: AsBuilt

    def _servo(self, name: str) -> int:
        sid = int(name.split(":")[1])
        return next(i for i, s in enumerate(self.design.servos) if s.id == sid)

    def values(self, rig: AsBuilt) -> FloatArray:
        """The parameter vector of a rig (reporting units)."""
        out = []
        for n in self.names:
            if n.startswith("zero:"):
                out.append(rig.zero_deg[self._servo(n)])
            elif n.startswith("scale:"):
                out.append(rig.scale[self._servo(n)])
            elif n == "pulley":
                out.append(float(np.mean(rig.scale)))
            elif n == "frame_rot":
                out.append(math.degrees(rig.frame_rot))
            else:
                out.append(float(getattr(rig, n)))
        return np.asarray(out, dtype=np.float64)

    def rig(self, v: FloatArray) -> AsBuilt:
        """``start`` with the chosen parameters set to v."""
        zero, scale = list(self.start.zero_deg), list(self.start.scale)
        changes: dict[str, float] = {}
        for n, x in zip(self.names, v):
            if n.startswith("zero:"):
                zero[self._servo(n)] = float(x)
            elif n.startswith("scale:"):
                scale[self._servo(n)] = float(x)
            elif n == "pulley":
                scale = [float(x)] * len(scale)
            elif n == "frame_rot":
                changes[n] = math.radians(float(x))
            else:
                changes[n] = float(x)
        return dataclasses.replace(self.start, zero_deg=tuple(zero), scale=tuple(scale), **changes)
