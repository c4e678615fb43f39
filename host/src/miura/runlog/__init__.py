"""The run log: a durable SQLite record of trials (stdlib sqlite3, WAL, versioned schema).

Public API (stable; extend, do not rename)::

    from miura.runlog import RunLog, SchemaTooNew, RunLogError

    with RunLog(DEFAULT_PATH) as log:                  # "miura-runs.sqlite", the CLI's default          # creates or migrates; refuses a newer schema
        run_id = log.create_run("repeatability", {"runs": 30, ...}, link="sim:continuum",
                                hello=hello_reply, design_text=toml_text, seed=1, tip_source="sim",
                                note="first try", record_path="miura-runs-1.mcap")
        log.add_sample(run_id, 0, target={"x_mm": 51.7, "y_mm": 85.9},
                       measured={"x_mm": 51.5, "y_mm": 86.0}, status=status_reply,
                       t_start=t0, t_end=t1)           # one transaction, durable on return
        log.samples(run_id)    # [Sample(index, target, status, measured, t_start, t_end)], index order
        log.run(run_id)        # Run(id, kind, params, status, ..., samples=count)
        log.runs()             # newest first
        log.finish(run_id, "done" | "aborted")
        log.reopen(run_id, link=..., hello=...)   # resume: back to 'running', returns the next index
        log.resumes(run_id)    # [Resume(at, from_index, link, hello, pid, record_path)]
        log.set_record_path(run_id, "runs-run1.mcap")   # the run's (or its latest resume's) MCAP

``target``, ``measured`` and ``status`` are JSON objects whose keys belong to the trial kind
(miura.trials); sample indices are unique per run (a duplicate raises RunLogError).

The schema lives in schema.py as forward migrations on ``PRAGMA user_version``; a file of a newer
version raises ``SchemaTooNew`` and is not touched. Export to CSV/JSON is in export.py.
"""

from __future__ import annotations

from miura.runlog.schema import VERSION, SchemaTooNew
from miura.runlog.store import DEFAULT_PATH, Resume, Run, RunLog, RunLogError, Sample

__all__ = ["DEFAULT_PATH", "VERSION", "Resume", "Run", "RunLog", "RunLogError", "Sample", "SchemaTooNew"]
