"""The `miura sim` program in a child process, for the tests that drive it from outside."""

from __future__ import annotations

import select
import subprocess
import sys
from typing import Any


def start_sim(*argv: str, timeout: float = 60.0, **popen: Any) -> tuple[subprocess.Popen[str], str]:
    """Starts `python -m miura ARGV...` and waits for its first line, which must be `port: URL`;
    returns the process and the URL. Keyword arguments go to Popen (stderr, env)."""
    popen.setdefault("stderr", subprocess.PIPE)
    proc = subprocess.Popen([sys.executable, "-m", "miura", *argv], stdout=subprocess.PIPE, text=True, **popen)
    assert proc.stdout is not None
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    first = proc.stdout.readline().strip() if ready else ""
    if not first.startswith("port: "):
        gone = proc.poll() is not None and proc.stderr is not None
        proc.kill()
        raise AssertionError((first, proc.stderr.read() if gone and proc.stderr else ""))
    return proc, first[len("port: "):]
