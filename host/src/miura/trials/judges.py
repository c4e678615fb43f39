"""Who says whether a grasp held: ``--judge SOURCE`` for the load and grasp trials.

=================  ===========================================================================
``sim``            the simulator's payload model (only on an in-process simulated rig)
``prompt``         the operator answers ``h`` (held) or ``s`` (slipped); what to load is shown first
``cmd:PROGRAM``    PROGRAM runs once per rep (MIURA_JUDGE_INDEX, MIURA_JUDGE_MASS_G set); the first
                   word of its stdout is ``held``/``1`` or ``slipped``/``0``
=================  ===========================================================================

Failures raise JudgeError (the run ends as aborted and can be resumed).
"""

from __future__ import annotations

import shlex
import sys
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, TextIO

from miura.trials.tips import PROMPT_TRIES, TipError, run_program

if TYPE_CHECKING:
    from miura.sim.lockstep import LockstepSim

JUDGES = ("sim", "prompt", "cmd:PROGRAM")
_HELD = {"held": True, "h": True, "1": True, "yes": True, "y": True,
         "slipped": False, "s": False, "0": False, "no": False, "n": False, "dropped": False}


class JudgeError(TipError):
    """No judgement could be had."""


@dataclass(frozen=True)
class JudgeRequest:
    index: int
    mass_g: float | None  # the payload under test (load trial); None for a plain grasp
    label: str  # the object
    sim: LockstepSim | None = None


class Judge(ABC):
    spec: str = ""

    def before(self, req: JudgeRequest) -> None:
        """Called before the grasp closes (the operator loads the mass)."""

    @abstractmethod
    def held(self, req: JudgeRequest) -> bool:
        """After the hold: is the object still held?"""


class SimJudge(Judge):
    spec = "sim"

    def held(self, req: JudgeRequest) -> bool:
        payload = None if req.sim is None else req.sim.world.payload
        if payload is None:
            raise JudgeError("judge 'sim' needs an in-process simulated rig with a payload")
        return bool(payload.held)


class PromptJudge(Judge):
    spec = "prompt"

    def __init__(self, inp: TextIO | None = None, out: TextIO | None = None) -> None:
        self.inp, self.out = inp, out

    def _what(self, req: JudgeRequest) -> str:
        return req.label + ("" if req.mass_g is None else f" at {req.mass_g:.1f} g")

    def before(self, req: JudgeRequest) -> None:
        out = self.out or sys.stderr
        out.write(f"rep {req.index}: place {self._what(req)} between the fingers, then press Enter: ")
        out.flush()
        if not (self.inp or sys.stdin).readline():
            raise JudgeError("no answer on the terminal (end of input)")

    def held(self, req: JudgeRequest) -> bool:
        inp, out = self.inp or sys.stdin, self.out or sys.stderr
        for _ in range(PROMPT_TRIES):
            out.write(f"rep {req.index}: {self._what(req)} held or slipped? [h/s]: ")
            out.flush()
            line = inp.readline()
            if not line:
                raise JudgeError("no answer on the terminal (end of input)")
            answer = _HELD.get(line.strip().lower())
            if answer is not None:
                return answer
            out.write("  answer h (held) or s (slipped)\n")
        raise JudgeError(f"no valid answer after {PROMPT_TRIES} tries")


class CmdJudge(Judge):
    def __init__(self, program: str) -> None:
        self.argv = shlex.split(program)
        if not self.argv:
            raise ValueError("cmd: needs a program, e.g. cmd:./scale_check")
        self.spec = f"cmd:{program}"

    def held(self, req: JudgeRequest) -> bool:
        out = run_program(self.argv, {"MIURA_JUDGE_INDEX": str(req.index),
                                      "MIURA_JUDGE_MASS_G": "" if req.mass_g is None else repr(req.mass_g)})
        words = out.split()
        answer = _HELD.get(words[0].lower()) if words else None
        if answer is None:
            raise JudgeError(f"{self.argv[0]}: expected held/slipped (or 1/0), got {out.strip()[:80]!r}")
        return answer


def make_judge(spec: str, simulated: bool) -> Judge:
    if spec == "sim":
        if not simulated:
            raise ValueError("--judge sim needs a simulated rig (--port sim:gripper); on hardware use prompt or cmd:PROGRAM")
        return SimJudge()
    if spec == "prompt":
        return PromptJudge()
    if spec.startswith("cmd:"):
        return CmdJudge(spec[4:])
    raise ValueError(f"unknown judge {spec!r}; known: {', '.join(JUDGES)}")
