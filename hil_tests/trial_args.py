"""Trial parameters from command-line words, exactly as `miura trial KIND ...` builds them."""

from __future__ import annotations

import argparse
from typing import Any

from miura.model.design import Design
from miura.trials.kind import kind


def params_for(kind_name: str, design: Design, *words: str) -> dict[str, Any]:
    trial = kind(kind_name)
    parser = argparse.ArgumentParser(prog=f"trial {kind_name}")
    trial.add_arguments(parser)
    return trial.params(parser.parse_args(list(words)), design)
