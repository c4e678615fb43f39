"""JSON Schema validation of protocol messages against protocol/schema/*.json.

    validate_request({"cmd": "ik", "seg": 0, "x": 1, "y": 120})
    validate_reply("ik", {"ok": True, "beta": [60, 60]})
    validate_event({"evt": "grasp", "phase": "acquire"})

Each raises SchemaError naming the first violation. The schemas cannot see how a number was
written: an integer field sent as 1.0 passes the schema but the controller refuses it.
Needs the jsonschema package (the host's dev extra).
"""
from __future__ import annotations

import json
import os
from functools import lru_cache
from pathlib import Path
from typing import Any

SCHEMA_ENV = "MIURA_PROTOCOL_DIR"


class SchemaError(ValueError):
    """A message that its schema refuses."""


def schema_dir() -> Path:
    """protocol/schema of this checkout (or of $MIURA_PROTOCOL_DIR)."""
    env = os.environ.get(SCHEMA_ENV)
    base = Path(env) if env else Path(__file__).resolve().parents[4] / "protocol"
    return base / "schema"


@lru_cache(maxsize=None)
def _validator(name: str) -> Any:
    import jsonschema  # dev extra, imported late: the host runs without it

    path = schema_dir() / f"{name}.json"
    if not path.exists():
        raise SchemaError(f"no schema {name}")
    schema = json.loads(path.read_text())
    cls = jsonschema.validators.validator_for(schema)
    cls.check_schema(schema)
    return cls(schema)


def validate(name: str, message: dict[str, Any]) -> None:
    """Validates against the schema of that name (e.g. "ik.request", "error.reply", "event.grasp")."""
    errors = sorted(_validator(name).iter_errors(message), key=lambda e: list(e.path))
    if errors:
        e = errors[0]
        where = "/".join(str(p) for p in e.path) or "(top)"
        raise SchemaError(f"{name}: {where}: {e.message}")


def validate_request(message: dict[str, Any]) -> None:
    cmd = message.get("cmd")
    if not isinstance(cmd, str):
        raise SchemaError("request: cmd must be a string")
    validate(f"{cmd}.request", message)


def validate_reply(cmd: str, message: dict[str, Any]) -> None:
    validate(f"{cmd}.reply" if message.get("ok") is True else "error.reply", message)


def validate_event(message: dict[str, Any]) -> None:
    validate(f"event.{message.get('evt')}", message)
