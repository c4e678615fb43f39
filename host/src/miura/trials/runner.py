"""The one trial runner: every kind's samples go through ``execute``.

    log = RunLog(db)
    run_id = begin(log, kind, params, ctx, ...)        # the run row, status 'running'
    announce(run_id)                                  # e.g. print("run: N", flush=True)
    outcome = execute(log, run_id, kind, ctx, start=0, progress=True)

Each sample is committed (one transaction) before the next motion starts. Ctrl-C, a lost or
refusing link, or a tip source or judge that cannot answer ends the run as 'aborted' with every
committed sample kept; ``resume`` continues it from its next index with the stored parameters,
on whatever link it is given, and records the resume.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any

from tqdm import tqdm

from miura.client import ClientError
from miura.runlog import Run, RunLog, Sample
from miura.trials.kind import TrialContext, TrialKind, kind
from miura.trials.tips import TipError
from miura.transport import TransportError

log = logging.getLogger(__name__)

# What ends a run as aborted rather than as a crash: the operator, the link, the measurement.
ABORTS: tuple[type[BaseException], ...] = (KeyboardInterrupt, ClientError, TransportError, TipError, OSError)


@dataclass
class Outcome:
    run_id: int
    status: str  # 'done' or 'aborted'
    reason: str | None = None  # why it was aborted


def begin(runlog: RunLog, trial: TrialKind, params: dict[str, Any], ctx: TrialContext, *,
          design_text: str | None, rig_text: str | None = None, note: str | None = None,
          record_path: str | None = None) -> int:
    """The run row for a new trial; its id."""
    hello = ctx.link.client.hello_info.raw if ctx.link.client.hello_info else None
    return runlog.create_run(trial.name, params, link=ctx.link.url, hello=hello, design_text=design_text,
                             rig_text=rig_text, seed=ctx.seed, tip_source=_source(ctx), note=note,
                             record_path=record_path)


def reopen(runlog: RunLog, run_id: int, ctx: TrialContext) -> int:
    """Take an aborted run back for `ctx`'s link; the index it continues from."""
    hello = ctx.link.client.hello_info.raw if ctx.link.client.hello_info else None
    return runlog.reopen(run_id, link=ctx.link.url, hello=hello)


def execute(runlog: RunLog, run_id: int, trial: TrialKind, ctx: TrialContext, start: int = 0,
            progress: bool = False) -> Outcome:
    total = trial.count(ctx.params)
    bar = tqdm(total=total, initial=start, desc=f"run {run_id} {trial.name}", unit="sample", disable=not progress,
               leave=False)
    try:
        trial.start(ctx)
        for index in range(start, total):
            t0 = time.time()
            res = trial.sample(ctx, index)
            runlog.add_sample(run_id, index, res.target, res.measured, status=res.status, t_start=t0, t_end=time.time())
            log.info("run %d sample %d: %s", run_id, index, res.measured)
            bar.update(1)
        trial.end(ctx)
    except ABORTS as exc:
        reason = "interrupted" if isinstance(exc, KeyboardInterrupt) else f"{type(exc).__name__}: {exc}"
        runlog.finish(run_id, "aborted")
        log.info("run %d aborted: %s", run_id, reason)
        return Outcome(run_id, "aborted", reason)
    except BaseException:
        runlog.finish(run_id, "aborted")  # a bug, not the operator or the link: keep the samples, then fail
        raise
    finally:
        bar.close()
    runlog.finish(run_id, "done")
    return Outcome(run_id, "done")


def summarize(run: Run, samples: list[Sample]) -> dict[str, Any]:
    """The run's statistics recomputed from its samples (what a trial prints and `log show` shows)."""
    return {"run": run.id, "kind": run.kind, "status": run.status, "samples": len(samples),
            "source": run.tip_source, **kind(run.kind).stats(run.params, samples)}


def _source(ctx: TrialContext) -> str | None:
    if ctx.tip is not None:
        return ctx.tip.spec
    if ctx.judge is not None:
        return ctx.judge.spec
    return None
