"""``miura log``: what the run log holds.

    miura log list [--db FILE] [--json]               runs, newest first
    miura log show RUN [--db FILE] [--json]           parameters and statistics (recomputed)
    miura log export RUN --csv OUT | --json OUT       one row per sample (header: miura.runlog.export)
    miura log plot RUN [--out PNG]                    the trial's figure
    miura log compare RUN RUN... [--json]             statistics side by side
    miura log traffic FILE.mcap [--json]              a recording's channels, span and errors
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import sys
from pathlib import Path
from typing import Any

from miura.cli.common import UsageError, add_json_flag, emit
from miura.runlog import DEFAULT_PATH, RunLog, RunLogError, SchemaTooNew
from miura.runlog.store import Run, Sample
from miura.runlog import export as rexport
from miura.trials.kind import kind
from miura.trials.runner import summarize



def _open(args: argparse.Namespace) -> RunLog:
    path = Path(args.db)
    if not path.exists():
        raise UsageError(f"no run log at {path} (give --db FILE)")
    try:
        return RunLog(path)
    except SchemaTooNew as exc:
        raise UsageError(str(exc)) from None


def _run_samples(args: argparse.Namespace) -> tuple[Run, list[Sample]]:
    """The run args.run of the log and its samples (UsageError for a run that is not there)."""
    with _open(args) as log:
        try:
            run = log.run(args.run)
        except RunLogError as exc:
            raise UsageError(str(exc)) from None
        return run, log.samples(args.run)


def _when(t: float | None) -> str:
    return "-" if t is None else dt.datetime.fromtimestamp(t, dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S")


def _list(args: argparse.Namespace) -> int:
    with _open(args) as log:
        runs = log.runs()
    rows = [{"run": r.id, "kind": r.kind, "status": r.status, "samples": r.samples, "started": _when(r.started_at),
             "note": r.note} for r in runs]
    text = "\n".join([f"{'run':>5}  {'kind':<14} {'status':<8} {'samples':>7}  {'started (UTC)':<19}  note"] +
                     [f"{r['run']:>5}  {r['kind']:<14} {r['status']:<8} {r['samples']:>7}  {r['started']:<19}  "
                      f"{r['note'] or ''}" for r in rows])
    emit(args, {"runs": rows}, text)
    return 0


def _summary(log: RunLog, run_id: int) -> tuple[dict[str, Any], str, dict[str, Any]]:
    try:
        run = log.run(run_id)
    except RunLogError as exc:
        raise UsageError(str(exc)) from None
    samples = log.samples(run_id)
    summary = summarize(run, samples)
    return summary, kind(run.kind).text(run.params, summary), {
        "params": run.params, "link": run.link, "started": _when(run.started_at), "ended": _when(run.ended_at),
        "host_version": run.host_version, "hello": run.hello, "design_sha256": run.design_sha256,
        "seed": run.seed, "tip_source": run.tip_source, "note": run.note, "record_path": run.record_path,
        "resumes": [{"at": _when(r.at), "from_index": r.from_index, "link": r.link} for r in log.resumes(run_id)]}


def _show(args: argparse.Namespace) -> int:
    with _open(args) as log:
        summary, text, meta = _summary(log, args.run)
    head = [f"run {summary['run']}: {summary['kind']}, {summary['status']}, {summary['samples']} samples",
            f"  link {meta['link']}, started {meta['started']}, ended {meta['ended']}, seed {meta['seed']}, "
            f"tip/judge {meta['tip_source']}",
            f"  params {json.dumps(meta['params'])}"]
    if meta["note"]:
        head.append(f"  note: {meta['note']}")
    for r in meta["resumes"]:
        head.append(f"  resumed {r['at']} from index {r['from_index']} on {r['link']}")
    emit(args, {**summary, **meta}, "\n".join(head) + "\n" + text)
    return 0


def _export(args: argparse.Namespace) -> int:
    if (args.csv is None) == (args.json_out is None):
        raise UsageError("give exactly one of --csv FILE or --json FILE")
    run, samples = _run_samples(args)
    if args.csv is not None:
        cols = rexport.write_csv(samples, Path(args.csv))
        sys.stderr.write(f"{len(samples)} samples of run {run.id} -> {args.csv} (columns: {', '.join(cols)})\n")
    else:
        rexport.write_json(run, samples, Path(args.json_out))
        sys.stderr.write(f"{len(samples)} samples of run {run.id} -> {args.json_out}\n")
    return 0


def _plot(args: argparse.Namespace) -> int:
    run, samples = _run_samples(args)
    out = Path(args.out or f"run-{run.id}-{run.kind}.png")
    kind(run.kind).plot(run.params, samples, out)
    emit(args, {"run": run.id, "plot": str(out)}, f"wrote {out}")
    return 0


def _flat(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list) and all(isinstance(v, (int, float)) or v is None for v in value):
        return " / ".join(_flat(v) if v is not None else "n/a" for v in value)
    return json.dumps(value) if isinstance(value, (list, dict)) else str(value)


def _compare(args: argparse.Namespace) -> int:
    with _open(args) as log:
        summaries = [_summary(log, r)[0] for r in args.runs]
    keys: dict[str, None] = {}
    for s in summaries:
        keys.update(dict.fromkeys(k for k in s if k not in ("levels", "error_mm")))
    width = max(len(k) for k in keys)
    lines = [" " * width + "".join(f"  {('run ' + str(s['run'])):>22}" for s in summaries)]
    for k in keys:
        lines.append(f"{k:<{width}}" + "".join(f"  {_flat(s.get(k, '')):>22}" for s in summaries))
    emit(args, {"runs": summaries}, "\n".join(lines))
    return 0


def _traffic(args: argparse.Namespace) -> int:
    from miura.traffic.summary import messages, summarize_file

    path = Path(args.file)
    if not path.exists():
        raise UsageError(f"no such recording: {path}")
    if args.messages:
        start = None
        for t, topic, body in messages(path):
            start = t if start is None else start
            if getattr(args, "json", False):
                sys.stdout.write(json.dumps({"t_ns": t, "topic": topic, "msg": body}) + "\n")
            else:
                sys.stdout.write(f"{(t - start) / 1e9:10.6f}  {topic:<15} {json.dumps(body)}\n")
        return 0
    summary = summarize_file(path)
    lines = [f"{path}: {summary['messages']} messages over {summary['span_s']:.3f} s"]
    for ch in summary["channels"]:
        lines.append(f"  {ch['topic']:<20} {ch['count']:>8}")
    lines.append(f"  errors: {summary['errors']}" + "".join(f"\n    {e}" for e in summary["error_codes"]))
    emit(args, summary, "\n".join(lines))
    return 0


def _db(p: argparse.ArgumentParser) -> None:
    p.add_argument("--db", default=DEFAULT_PATH, metavar="FILE", help=f"run log (default {DEFAULT_PATH})")
    add_json_flag(p)


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = subparsers.add_parser("log", help="the run log: list, show, export, plot, compare runs; MCAP traffic")
    sub = p.add_subparsers(dest="log_cmd", metavar="ACTION", required=True)
    q = sub.add_parser("list", help="runs, newest first")
    _db(q)
    q.set_defaults(func=_list)
    q = sub.add_parser("show", help="a run's parameters and statistics (recomputed from its samples)")
    q.add_argument("run", type=int, help="run id (miura log list)")
    _db(q)
    q.set_defaults(func=_show)
    q = sub.add_parser("export", help="one row per sample as CSV or JSON")
    q.add_argument("run", type=int, help="run id (miura log list)")
    q.add_argument("--csv", metavar="FILE", help="write CSV (columns: index, t_start, t_end, measured keys, "
                   "target_* keys, status; every cell after index a JSON value)")
    q.add_argument("--json", dest="json_out", metavar="FILE", help="write JSON {run, samples}")
    q.add_argument("--db", default=DEFAULT_PATH, metavar="FILE", help=f"run log (default {DEFAULT_PATH})")
    q.set_defaults(func=_export)
    q = sub.add_parser("plot", help="the trial's figure as PNG")
    q.add_argument("run", type=int, help="run id (miura log list)")
    q.add_argument("--out", metavar="PNG", help="output (default run-N-KIND.png)")
    _db(q)
    q.set_defaults(func=_plot)
    q = sub.add_parser("compare", help="statistics of several runs side by side")
    q.add_argument("runs", type=int, nargs="+", help="run ids (miura log list)")
    _db(q)
    q.set_defaults(func=_compare)
    q = sub.add_parser("traffic", help="summarize an MCAP recording (--record), or print its messages")
    q.add_argument("file", help="the MCAP file that --record FILE.mcap wrote")
    q.add_argument("--messages", action="store_true", help="print every message (seconds from the first, topic, "
                   "body; with --json one object a line)")
    add_json_flag(q)
    q.set_defaults(func=_traffic)
