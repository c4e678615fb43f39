"""A run's samples as CSV or JSON, one row per sample, and back (exactly).

CSV header: ``index, t_start, t_end``, then every key of the samples' ``measured`` objects
(``x_mm``, ``y_mm`` for tip trials; ``mass_g``, ``held`` for load), then every key of
``target`` prefixed ``target_``, then ``status`` (the controller's status). Every cell after
``index`` is a JSON value (numbers printed so that they read back to the same float, true/false,
"strings" quoted), and a key a sample lacks is an empty cell.

JSON: ``{"run": {...run row...}, "samples": [{"index", "t_start", "t_end", "target", "measured",
"status"}, ...]}``.
"""

from __future__ import annotations

import csv
import dataclasses
import json
from pathlib import Path
from typing import Any

from miura.runlog.store import Run, Sample

FIXED = ("index", "t_start", "t_end")


def columns(samples: list[Sample]) -> list[str]:
    measured: dict[str, None] = {}
    target: dict[str, None] = {}
    for s in samples:
        measured.update(dict.fromkeys(s.measured))
        target.update(dict.fromkeys(s.target))
    return [*FIXED, *measured, *(f"target_{k}" for k in target), "status"]


def _cell(value: Any) -> str:
    return json.dumps(value, sort_keys=True, allow_nan=False)


def write_csv(samples: list[Sample], out: Path) -> list[str]:
    cols = columns(samples)
    with out.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for s in samples:
            row = [str(s.index), _cell(s.t_start), _cell(s.t_end)]
            for c in cols[len(FIXED):-1]:
                src, key = (s.target, c[len("target_"):]) if c.startswith("target_") else (s.measured, c)
                row.append(_cell(src[key]) if key in src else "")
            row.append("" if s.status is None else _cell(s.status))
            w.writerow(row)
    return cols


def read_csv(path: Path) -> list[Sample]:
    """The samples of a CSV written by write_csv."""
    with path.open(newline="") as f:
        r = csv.reader(f)
        cols = next(r)
        out = []
        for row in r:
            cells = dict(zip(cols, row))
            measured = {c: json.loads(v) for c, v in cells.items()
                        if c not in (*FIXED, "status") and not c.startswith("target_") and v != ""}
            target = {c[len("target_"):]: json.loads(v) for c, v in cells.items() if c.startswith("target_") and v != ""}
            status = json.loads(cells["status"]) if cells.get("status") else None
            out.append(Sample(int(cells["index"]), target, status, measured,
                              float(json.loads(cells["t_start"])), float(json.loads(cells["t_end"]))))
    return out


def to_json(run: Run, samples: list[Sample]) -> dict[str, Any]:
    return {"run": dataclasses.asdict(run), "samples": [dataclasses.asdict(s) for s in samples]}


def write_json(run: Run, samples: list[Sample], out: Path) -> None:
    out.write_text(json.dumps(to_json(run, samples), indent=1, sort_keys=True, allow_nan=False) + "\n")


def read_json(path: Path) -> tuple[dict[str, Any], list[Sample]]:
    doc = json.loads(path.read_text())
    return doc["run"], [Sample(**s) for s in doc["samples"]]
