"""What a trial kind is, and the registry the runner and ``miura trial``/``miura log`` look in.

A kind is one module (repeatability.py, load.py, ...) defining a TrialKind subclass and calling
``register(TheKind())`` at import; ``KIND_MODULES`` lists the modules to import. Adding a kind is
one new module plus one line there.
"""

from __future__ import annotations

import argparse
import importlib
import random
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, ClassVar

from miura.model.design import Design
from miura.runlog import Sample
from miura.trials.judges import Judge
from miura.trials.link import Link
from miura.trials.tips import TipSource

KIND_MODULES = ("repeatability", "load", "grasp", "line", "calibration_sweep")


@dataclass
class SampleResult:
    """One measurement: what was commanded, what was measured or judged, the controller's status."""

    target: dict[str, Any]
    measured: dict[str, Any]
    status: dict[str, Any] | None = None


@dataclass
class TrialContext:
    link: Link
    design: Design
    params: dict[str, Any]
    seed: int = 0
    tip: TipSource | None = None
    judge: Judge | None = None
    say: Callable[[str], None] = field(default=lambda _msg: None)  # operator messages (stderr)

    def rng(self, index: int) -> random.Random:
        """A generator for sample `index` alone, so that a resumed run draws what the first would have."""
        return random.Random(self.seed * 1_000_003 + index)


class TrialKind(ABC):
    name: ClassVar[str]
    help: ClassVar[str]
    rig: ClassVar[str]  # the rig it runs on by default: "continuum" or "gripper"
    uses_tip: ClassVar[bool] = False
    uses_judge: ClassVar[bool] = False

    @abstractmethod
    def add_arguments(self, parser: argparse.ArgumentParser) -> None:
        """The kind's own options (the shared ones are added by the CLI)."""

    @abstractmethod
    def params(self, args: argparse.Namespace, design: Design) -> dict[str, Any]:
        """Validated parameters as a JSON object (stored in the run row; a resume reuses them).
        Raise ValueError for invalid input."""

    @abstractmethod
    def count(self, params: dict[str, Any]) -> int:
        """How many samples a complete run has."""

    def start(self, ctx: TrialContext) -> None:
        """Bring the controller into the trial's starting state (also on resume)."""
        ctx.link.client.clear()
        ctx.link.client.enable()

    @abstractmethod
    def sample(self, ctx: TrialContext, index: int) -> SampleResult:
        """Take sample `index`: the motions before it, then the measurement."""

    def end(self, ctx: TrialContext) -> None:
        """After the last sample (not after an abort)."""

    @abstractmethod
    def stats(self, params: dict[str, Any], samples: list[Sample]) -> dict[str, Any]:
        """The statistics, from stored samples only."""

    @abstractmethod
    def text(self, params: dict[str, Any], stats: dict[str, Any]) -> str:
        """The statistics for a person."""

    @abstractmethod
    def plot(self, params: dict[str, Any], samples: list[Sample], out: Path) -> None:
        """The trial's figure, as a PNG at `out`."""


KINDS: dict[str, TrialKind] = {}


def register(kind: TrialKind) -> TrialKind:
    KINDS[kind.name] = kind
    return kind


def kinds() -> dict[str, TrialKind]:
    """Every registered kind (imports the kind modules on first use)."""
    for mod in KIND_MODULES:
        importlib.import_module(f"miura.trials.{mod}")
    return KINDS


def kind(name: str) -> TrialKind:
    k = kinds().get(name)
    if k is None:
        raise ValueError(f"unknown trial kind {name!r}; known: {', '.join(sorted(KINDS))}")
    return k
