"""A whole trial from a link URL and a database path: what ``miura trial`` and hil_tests call.

    setup = Setup(db=Path("runs.sqlite"), url="sim:continuum", seed=1)
    result = start("repeatability", {"runs": 30}, setup)   # params: kind.params() output
    result = resume(run_id, setup)                          # same parameters, any link

``announce(run_id)`` is called once the run row exists and before the first motion (the CLI
prints ``run: N`` there). The design is ``setup.design_path`` if given, else the packaged one of
the simulated rig (``sim:RIG``), else the packaged one of the kind's rig; a resume uses the design
stored in the run row. ``setup.link`` hands over a link that is already open (hil_tests do, with
their rig's simulation behind it); it is left open.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from decimal import Decimal
from pathlib import Path
from typing import Any, Callable

from miura.client import ClientError
from miura.model.design import Design, default_design_text, design_from_dict
from miura.runlog import RunLog
from miura.sim.objects import KINDS as SIM_OBJECTS
from miura.traffic.recorder import Recorder
from miura.trials.judges import make_judge
from miura.trials.kind import TrialContext, TrialKind, kind
from miura.trials.link import Link, open_link, sim_rig
from miura.trials.runner import Outcome, begin, execute, reopen, summarize
from miura.trials.tips import make_tip_source


@dataclass
class Setup:
    db: Path
    url: str
    design_path: Path | None = None
    seed: int = 0
    tip: str | None = None  # --tip SPEC; default sim on a simulated rig, prompt otherwise
    judge: str | None = None  # --judge SPEC; the same defaults
    note: str | None = None
    rig_text: str | None = None
    progress: bool = False
    timeout: float = 1.0
    link: Link | None = None  # an open link to use (and leave open) instead of opening `url`
    record: Path | None = None  # MCAP file; None: beside the database (<db stem>-run<N>[-resume<K>].mcap)
    recording: bool = True  # False: no MCAP at all
    telemetry_ms: int = 100  # the controller's status stream into the recording (0: none)
    announce: Callable[[int], None] = field(default=lambda _run: None)
    say: Callable[[str], None] = field(default=lambda _msg: None)


@dataclass
class Result:
    outcome: Outcome
    summary: dict[str, Any]  # runner.summarize: run, kind, status, samples, statistics
    text: str  # the statistics for a person


def design_from_text(text: str) -> Design:
    return design_from_dict(tomllib.loads(text, parse_float=Decimal))


def design_for(trial: TrialKind, setup: Setup) -> tuple[Design, str]:
    """The design of a new run, and its TOML text (stored in the run row)."""
    if setup.design_path is not None:
        text = setup.design_path.read_text(encoding="utf-8")
    else:
        text = default_design_text(sim_rig(setup.url) or trial.rig)
    return design_from_text(text), text


def _sim_object(params: dict[str, Any], url: str) -> str | None:
    obj = params.get("object")
    if obj is None or sim_rig(url) is None:
        return None
    if str(obj).partition(":")[0] not in SIM_OBJECTS:
        raise ValueError(f"object {obj!r} is not a simulated object; known: {', '.join(SIM_OBJECTS)}[:SIZE_MM]")
    return str(obj)


def _context(trial: TrialKind, params: dict[str, Any], design: Design, setup: Setup, link: Link,
             tip: str | None, judge: str | None) -> TrialContext:
    default = "sim" if link.simulated else "prompt"
    return TrialContext(link, design, params, seed=setup.seed,
                        tip=make_tip_source(tip or default, link.simulated) if trial.uses_tip else None,
                        judge=make_judge(judge or default, link.simulated) if trial.uses_judge else None,
                        say=setup.say)


def _finish(runlog: RunLog, trial: TrialKind, run_id: int, outcome: Outcome) -> Result:
    run = runlog.run(run_id)
    summary = summarize(run, runlog.samples(run_id))
    text = trial.text(run.params, summary)
    if run.tip_source == "status":
        text += "\n  tip source 'status': the controller's own estimate, no external measurement"
    if outcome.status == "aborted":
        text += f"\nrun {run_id} aborted ({outcome.reason}); {summary['samples']} samples kept. Resume with: " \
                f"miura --port URL trial resume {run_id} --db {runlog.path}"
    return Result(outcome, summary, text)


def _record(runlog: RunLog, run_id: int, link: Link, setup: Setup, resumes: int) -> Recorder | None:
    """Start recording the link's traffic for this run (or resume), and the status stream."""
    if not setup.recording:
        return None
    if setup.record is not None:
        path = setup.record
    else:
        tail = f"-resume{resumes}" if resumes else ""
        path = setup.db.with_name(f"{setup.db.stem}-run{run_id}{tail}.mcap")
    rec = Recorder(path)
    if link.client.hello_info is not None:
        rec.write("/link/reply", link.client.hello_info.raw)  # the handshake came before the recording
    link.client.t.taps.append(rec.tap)
    runlog.set_record_path(run_id, str(path))
    if setup.telemetry_ms > 0:
        link.client.request("telemetry", ms=setup.telemetry_ms)
    return rec


def _stop_recording(link: Link, rec: Recorder | None, setup: Setup) -> None:
    if rec is None:
        return
    try:
        if setup.telemetry_ms > 0:
            link.client.request("telemetry", ms=0)
    except (ClientError, OSError):
        pass  # the link is gone: the recording shows how it ended
    if rec.tap in link.client.t.taps:
        link.client.t.taps.remove(rec.tap)
    rec.close()


def _recorded(runlog: RunLog, run_id: int, trial: TrialKind, ctx: TrialContext, start_index: int, link: Link,
              setup: Setup) -> Outcome:
    """Announce the run, then execute it from start_index with its link traffic recorded (a
    resumed run records to a file of its own, numbered by its resumes)."""
    setup.announce(run_id)
    rec = _record(runlog, run_id, link, setup, len(runlog.resumes(run_id)))
    try:
        return execute(runlog, run_id, trial, ctx, start_index, progress=setup.progress)
    finally:
        _stop_recording(link, rec, setup)


def start(kind_name: str, params: dict[str, Any], setup: Setup) -> Result:
    trial = kind(kind_name)
    design, text = design_for(trial, setup)
    with RunLog(setup.db) as runlog:
        link = setup.link or open_link(setup.url, design, seed=setup.seed, obj=_sim_object(params, setup.url),
                                       timeout=setup.timeout)
        try:
            ctx = _context(trial, params, design, setup, link, setup.tip, setup.judge)
            run_id = begin(runlog, trial, params, ctx, design_text=text, rig_text=setup.rig_text, note=setup.note)
            outcome = _recorded(runlog, run_id, trial, ctx, 0, link, setup)
        finally:
            if setup.link is None:
                link.close()
        return _finish(runlog, trial, run_id, outcome)


def resume(run_id: int, setup: Setup) -> Result:
    """Continue an aborted run (or one left running by a dead process) from its next index."""
    with RunLog(setup.db) as runlog:
        run = runlog.run(run_id)
        trial = kind(run.kind)
        design = design_from_text(run.design_text) if run.design_text else design_for(trial, setup)[0]
        link = setup.link or open_link(setup.url, design, seed=run.seed or 0, obj=_sim_object(run.params, setup.url),
                                       timeout=setup.timeout)
        try:
            source = setup.tip if trial.uses_tip else setup.judge
            if source is None and run.tip_source is not None and not (run.tip_source == "sim" and not link.simulated):
                source = run.tip_source
            setup = Setup(**{**setup.__dict__, "seed": run.seed or 0})
            ctx = _context(trial, run.params, design, setup, link, source, source)
            start_index = reopen(runlog, run_id, ctx)
            outcome = _recorded(runlog, run_id, trial, ctx, start_index, link, setup)
        finally:
            if setup.link is None:
                link.close()
        return _finish(runlog, trial, run_id, outcome)
