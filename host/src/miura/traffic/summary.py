"""What a recording holds: messages per channel, the time span, the errors the controller sent."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

from mcap.reader import make_reader

MAX_ERRORS_LISTED = 20


def summarize_file(path: Path) -> dict[str, Any]:
    counts: Counter[str] = Counter()
    errors: Counter[str] = Counter()
    faults: Counter[str] = Counter()
    first = last = None
    with path.open("rb") as f:
        for _schema, channel, message in make_reader(f).iter_messages():
            counts[channel.topic] += 1
            t = message.log_time
            first = t if first is None else min(first, t)
            last = t if last is None else max(last, t)
            if channel.topic in ("/link/reply", "/telemetry"):
                body = json.loads(message.data)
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
