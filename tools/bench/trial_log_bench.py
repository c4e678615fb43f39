"""Sample commits per second into the run log, one transaction each (as a trial writes them),
with a repeatability-sized sample (target, measured tip, a full controller status).
Last line: trial_log_samples_per_s N 1/s (goal >= 2000)."""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "host" / "src"))

from miura.runlog import RunLog  # noqa: E402

STATUS = {"ok": True, "state": "idle", "fault": "none", "phase": "none", "enabled": True, "uptime_ms": 123456,
          "overruns": 0, "segs": [{"beta": [28.593551, 78.248539], "target": [28.58, 78.25], "x": 51.71, "y": 85.9,
                                   "contact": False, "moving": False}],
          "servos": [{"id": 1, "pos": 72.495, "load": 0, "fault": "none", "online": True},
                     {"id": 2, "pos": 37.53, "load": 0, "fault": "none", "online": True}]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--samples", type=int, default=3000)
    ap.add_argument("--dir", default=None, help="where the database goes (default a temporary directory)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        with RunLog(Path(tmp) / "bench.sqlite") as log:
            rid = log.create_run("repeatability", {"runs": args.samples})
            t0 = time.perf_counter()
            for i in tqdm(range(args.samples), desc="commits", unit="sample", disable=not sys.stderr.isatty()):
                log.add_sample(rid, i, {"x_mm": 51.7449, "y_mm": 85.8737}, {"x_mm": 51.3 + i * 1e-6, "y_mm": 86.1},
                               status=STATUS)
            dt = time.perf_counter() - t0
            assert log.run(rid).samples == args.samples
    print(f"samples {args.samples}, {dt:.3f} s, {1e6 * dt / args.samples:.1f} us per committed sample")
    print(f"trial_log_samples_per_s {args.samples / dt:.0f} 1/s")


if __name__ == "__main__":
    main()
