"""What a recording holds: messages per channel, the time span, the errors the controller sent."""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from mcap.reader import make_reader

MAX_ERRORS_LISTED = 20


def messages(path: Path) -> Iterator[tuple[int, str, dict[str, Any]]]:
    """Every message of a recording: (log time in ns, topic, body), in file order."""
    with path.open("rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages():
            yield message.log_time, channel.topic, json.loads(message.data)


def summarize_file(path: Path) -> dict[str, Any]:
    counts: Counter[str] = Counter()
    errors: Counter[str] = Counter()
    faults: Counter[str] = Counter()
    first = last = None
    for t, topic, body in messages(path):
        counts[topic] += 1
        first = t if first is None else min(first, t)
        last = t if last is None else max(last, t)
        if topic in ("/link/reply", "/telemetry"):
            if body.get("ok") is False:
                errors[str(body.get("error", "?"))] += 1
            if body.get("state") == "fault":
                faults[str(body.get("fault", "?"))] += 1
    return {"file": str(path), "messages": sum(counts.values()),
            "channels": [{"topic": t, "count": n} for t, n in sorted(counts.items())],
            "start_ns": first, "end_ns": last,
            "span_s": 0.0 if first is None or last is None else (last - first) / 1e9,
            "errors": sum(errors.values()),
            "error_codes": [f"{code}: {n}" for code, n in errors.most_common(MAX_ERRORS_LISTED)],
            "fault_states": dict(faults)}
