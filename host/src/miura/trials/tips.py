"""Where a trial's measured tip comes from: ``--tip SOURCE``.

=================  ===========================================================================
``sim``            the simulator's measured tip (its seeded imperfections and measurement noise);
                   only on an in-process simulated rig (``--port sim:...``)
``prompt``         the operator types the measured ``x y`` in mm; the prediction is shown first
``cmd:PROGRAM``    PROGRAM runs once per sample; its stdout's first line holds ``x y`` in mm (the
                   bridge to a camera, a tracker, calipers with a serial readout)
``status``         the controller's own tip estimate: no external measurement (``external`` is
                   False and reports say so)
=================  ===========================================================================

Use::

    source = make_tip_source("cmd:./read_tracker", simulated=False)
    x, y = source.measure(TipRequest(seg=0, predicted=(51.7, 85.9), index=3, status=st, sim=None))

PROGRAM is split like a shell line (shlex) and run without a shell, with the environment
variables MIURA_TIP_INDEX, MIURA_TIP_SEG, MIURA_TIP_PRED_X_MM and MIURA_TIP_PRED_Y_MM set; it has
``CMD_TIMEOUT_S`` to answer. Every failure raises TipError, which ends a trial as aborted.
"""

from __future__ import annotations

import math
import os
import re
import shlex
import subprocess
import sys
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    from miura.sim.lockstep import LockstepSim

SOURCES = ("sim", "prompt", "cmd:PROGRAM", "status")
CMD_TIMEOUT_S = 30.0
PROMPT_TRIES = 5
_PAIR = re.compile(r"^\s*([-+0-9.eE]+)[\s,;]+([-+0-9.eE]+)\s*$")


class TipError(RuntimeError):
    """No measurement could be had (the run ends as aborted; resume continues it)."""


@dataclass(frozen=True)
class TipRequest:
    seg: int
    predicted: tuple[float, float]  # the model's tip for what was commanded, mm
    index: int  # the sample's run index
    status: dict[str, Any] | None = None  # the controller's status at the measurement
    sim: LockstepSim | None = None  # the in-process simulation, when there is one


def parse_pair(text: str) -> tuple[float, float]:
    """``x y`` (or ``x, y``) as two finite numbers; ValueError otherwise."""
    m = _PAIR.match(text)
    if not m:
        raise ValueError(f"expected two numbers 'x y', got {text.strip()!r}")
    x, y = float(m.group(1)), float(m.group(2))
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ValueError(f"not finite: {text.strip()!r}")
    return x, y


class TipSource(ABC):
    spec: str = ""
    external: bool = True  # False: the controller measures itself

    @abstractmethod
    def measure(self, req: TipRequest) -> tuple[float, float]:
        """The measured tip (x, y) in mm."""


class SimTip(TipSource):
    spec = "sim"

    def measure(self, req: TipRequest) -> tuple[float, float]:
        if req.sim is None:
            raise TipError("tip source 'sim' needs an in-process simulated rig (--port sim:RIG)")
        x, y = req.sim.world.plant.measure_tip(req.seg)
        return float(x), float(y)


class PromptTip(TipSource):
    spec = "prompt"

    def __init__(self, inp: TextIO | None = None, out: TextIO | None = None) -> None:
        self.inp, self.out = inp, out

    def measure(self, req: TipRequest) -> tuple[float, float]:
        inp, out = self.inp or sys.stdin, self.out or sys.stderr
        px, py = req.predicted
        for _ in range(PROMPT_TRIES):
            out.write(f"sample {req.index}: predicted tip ({px:.2f}, {py:.2f}) mm; measured x y in mm: ")
            out.flush()
            line = inp.readline()
            if not line:
                raise TipError("no answer on the terminal (end of input)")
            try:
                return parse_pair(line)
            except ValueError as exc:
                out.write(f"  {exc}\n")
        raise TipError(f"no valid measurement after {PROMPT_TRIES} tries")


class CmdTip(TipSource):
    def __init__(self, program: str) -> None:
        self.argv = shlex.split(program)
        if not self.argv:
            raise ValueError("cmd: needs a program, e.g. cmd:./read_tracker")
        self.spec = f"cmd:{program}"

    def measure(self, req: TipRequest) -> tuple[float, float]:
        out = run_program(self.argv, {"MIURA_TIP_INDEX": str(req.index), "MIURA_TIP_SEG": str(req.seg),
                                      "MIURA_TIP_PRED_X_MM": repr(req.predicted[0]),
                                      "MIURA_TIP_PRED_Y_MM": repr(req.predicted[1])})
        try:
            return parse_pair(out.splitlines()[0] if out.strip() else "")
        except ValueError as exc:
            raise TipError(f"{self.argv[0]}: {exc}") from None


class StatusTip(TipSource):
    spec = "status"
    external = False

    def measure(self, req: TipRequest) -> tuple[float, float]:
        try:
            seg = (req.status or {})["segs"][req.seg]
            return float(seg["x"]), float(seg["y"])
        except (KeyError, IndexError, TypeError, ValueError):
            raise TipError(f"the controller's status has no tip for seg {req.seg}") from None


def run_program(argv: list[str], env: dict[str, str]) -> str:
    """Run a measurement program once; its stdout. TipError when it fails or takes too long."""
    try:
        done = subprocess.run(argv, capture_output=True, text=True, timeout=CMD_TIMEOUT_S,
                              env={**os.environ, **env}, check=False)
    except FileNotFoundError:
        raise TipError(f"{argv[0]}: no such program") from None
    except subprocess.TimeoutExpired:
        raise TipError(f"{argv[0]}: no answer within {CMD_TIMEOUT_S:g} s") from None
    except OSError as exc:
        raise TipError(f"{argv[0]}: {exc}") from None
    if done.returncode != 0:
        raise TipError(f"{argv[0]} exited with {done.returncode}: {done.stderr.strip()[:200]}")
    return done.stdout


def make_tip_source(spec: str, simulated: bool) -> TipSource:
    """The source for ``--tip SPEC``; ValueError for an unknown one, or ``sim`` without a simulator."""
    if spec == "sim":
        if not simulated:
            raise ValueError("--tip sim needs a simulated rig (--port sim:RIG); on hardware use prompt, cmd:PROGRAM or status")
        return SimTip()
    if spec == "prompt":
        return PromptTip()
    if spec == "status":
        return StatusTip()
    if spec.startswith("cmd:"):
        return CmdTip(spec[4:])
    raise ValueError(f"unknown tip source {spec!r}; known: {', '.join(SOURCES)}")
