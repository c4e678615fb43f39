"""The build's own record of what it built: build_id.json next to the image (tools/build_id.py)."""

from __future__ import annotations

import importlib.util
import json
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from miura.sim.native import repo_root

ARTIFACT = "build_id.json"


class ArtifactError(RuntimeError):
    pass


@dataclass(frozen=True)
class Build:
    image: Path   # what the upload tool takes (.hex, .elf, .bin)
    build: str    # build id
    version: str
    env: str


def read_build(image: Path) -> Build:
    """The build id of `image`, from the artifact the same build wrote beside it."""
    path = image.parent / ARTIFACT
    try:
        data = json.loads(path.read_text())
        bid, version, env = str(data["build"]), str(data["version"]), str(data["env"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise ArtifactError(f"no build id for {image}: {path} is missing or unreadable ({exc})") from exc
    if not image.is_file():
        raise ArtifactError(f"{image} is missing (its build id file {path} is there)")
    return Build(image, bid, version, env)


def build_id_tool() -> ModuleType:
    """tools/build_id.py, the one formula of build ids and versions (the builds run it too)."""
    path = repo_root() / "tools" / "build_id.py"
    spec = importlib.util.spec_from_file_location("miura_build_id", path)
    if spec is None or spec.loader is None:
        raise ArtifactError(f"cannot load {path}")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod

