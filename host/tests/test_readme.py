"""The README's examples run: every `miura ...` line of a fenced block that talks to an in-process
simulated controller (`sim:`) is executed by the shell in a scratch folder and must exit 0."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"
FENCE = re.compile(r"^```[^\n]*\n(.*?)^```", re.M | re.S)


def strip_comment(line: str) -> str:
    """The line without its trailing `# ...` (none of the examples quote a #)."""
    return re.sub(r"\s+#.*$", "", line).strip()


def sim_examples() -> list[str]:
    lines: list[str] = []
    for block in FENCE.findall(README.read_text(encoding="utf-8")):
        for raw in block.splitlines():
            line = strip_comment(raw)
            if line.startswith("miura ") and re.search(r"--port[ =]sim(:|\s|$)", line):
                lines.append(line)
    return lines


def test_the_readme_has_sim_examples() -> None:
    examples = sim_examples()
    assert len(examples) >= 8, examples
    assert any(" ik 0 30 150" in e for e in examples)  # the example of issue 12 that used to fail


@pytest.mark.parametrize("line", sim_examples())
def test_readme_example_runs(line: str, tmp_path: Path) -> None:
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    env.pop("MIURA_DESIGN", None)
    r = subprocess.run(["bash", "-o", "pipefail", "-c", line], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=120, stdin=subprocess.DEVNULL)
    assert r.returncode == 0, f"{line}\nstdout: {r.stdout[-2000:]}\nstderr: {r.stderr[-2000:]}"
    assert r.stdout.strip(), line  # every example says something
