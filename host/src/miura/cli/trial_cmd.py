"""``miura trial KIND``: the paper's experiments on any controller, logged to SQLite.

    miura --port sim:continuum trial repeatability --runs 30 --seed 1
    miura --port /dev/ttyUSB0 --design bench.toml trial repeatability --x 51.7449 --y 85.8737 --tip cmd:./tracker
    miura --port sim:gripper trial load --json
    miura --port sim:gripper trial grasp --object irregular --reps 20
    miura --port sim:continuum trial line --from -40 140 --to 40 140 --points 9
    miura --port sim:continuum trial resume 3 --db miura-runs.sqlite

The first line is ``run: N`` (flushed before the first motion); under --json one JSON object.
Exit codes: 0 done; 1 aborted (samples kept; resume continues); 2 invalid input; 3 no link.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Callable

from miura.cli.common import UsageError, add_json_flag, wants_json
from miura.client import ClientError
from miura.runlog import DEFAULT_PATH, RunLog, RunLogError, SchemaTooNew
from miura.trials import session
from miura.trials.kind import kinds
from miura.transport import TransportError

EXIT_ABORTED = 1
EXIT_LINK = 3


def link_url(args: argparse.Namespace) -> str:
    port, can = getattr(args, "port", None), getattr(args, "can", None)
    if port and can:
        raise UsageError("give --port or --can, not both")
    if not port and not can:
        raise UsageError("a trial talks to a controller: give --port URL (sim:continuum, sim:gripper, a serial "
                         "device, socket://HOST:PORT) or --can INTERFACE:CHANNEL")
    return str(port) if port else f"can:{can}"


def _setup(args: argparse.Namespace) -> session.Setup:
    quiet = wants_json(args)

    def announce(run_id: int) -> None:
        if not quiet:
            sys.stdout.write(f"run: {run_id}\n")
            sys.stdout.flush()

    def say(msg: str) -> None:
        if not quiet:
            sys.stderr.write(msg + "\n")

    design = getattr(args, "design", None)
    try:
        rig_text = Path(args.rig).read_text(encoding="utf-8") if args.rig else None
    except OSError as exc:
        raise UsageError(f"cannot read rig file {args.rig!r}: {exc.strerror or exc}") from None
    return session.Setup(db=Path(args.db), url=link_url(args), design_path=Path(design) if design else None,
                         seed=args.seed, tip=getattr(args, "tip", None), judge=getattr(args, "judge", None),
                         note=args.note, rig_text=rig_text, progress=not quiet and sys.stderr.isatty(), announce=announce,
                         say=say, record=Path(args.record) if getattr(args, "record", None) else None, recording=not args.no_record,
                         telemetry_ms=args.telemetry_ms)


def _report(args: argparse.Namespace, result: session.Result) -> int:
    run_id = result.summary["run"]
    if wants_json(args):
        sys.stdout.write(json.dumps(result.summary) + "\n")
        if result.outcome.status == "aborted":
            sys.stderr.write(f"miura: run {run_id} aborted ({result.outcome.reason}); resume with: "
                             f"miura --port URL trial resume {run_id} --db {args.db}\n")
    else:
        sys.stdout.write(result.text.rstrip("\n") + "\n")
    if args.plot:
        with RunLog(Path(args.db)) as log:
            run = log.run(run_id)
            kinds()[run.kind].plot(run.params, log.samples(run_id), Path(args.plot))
        if not wants_json(args):
            sys.stdout.write(f"plot: {args.plot}\n")
    return 0 if result.outcome.status == "done" else EXIT_ABORTED


def _guard(args: argparse.Namespace, body: Callable[[], session.Result]) -> int:
    try:
        return _report(args, body())
    except (SchemaTooNew, RunLogError) as exc:
        raise UsageError(str(exc)) from None
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    except (TransportError, ClientError, OSError) as exc:
        sys.stderr.write(f"miura: error: cannot reach the controller: {exc}\n")
        return EXIT_LINK


def _handler(kind_name: str) -> Callable[[argparse.Namespace], int]:
    def handler(args: argparse.Namespace) -> int:
        trial = kinds()[kind_name]
        setup = _setup(args)
        design, _ = session.design_for(trial, setup)
        try:
            params = trial.params(args, design)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
        return _guard(args, lambda: session.start(kind_name, params, setup))
    return handler


def _resume(args: argparse.Namespace) -> int:
    return _guard(args, lambda: session.resume(args.run, _setup(args)))


def _telemetry_ms(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not 0 <= value <= 60_000:
        raise argparse.ArgumentTypeError("--telemetry-ms must be 0..60000")
    return value


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--db", default=DEFAULT_PATH, metavar="FILE", help=f"run log (default {DEFAULT_PATH})")
    p.add_argument("--seed", type=int, default=0, help="seed of the simulated rig's imperfections (default 0)")
    p.add_argument("--note", default=None, help="operator note kept with the run")
    p.add_argument("--rig", metavar="FILE", default=None, help="rig file describing the setup (kept with the run)")
    p.add_argument("--plot", metavar="PNG", default=None, help="also write the trial's figure (as miura log plot)")
    p.add_argument("--record", metavar="FILE.mcap", default=argparse.SUPPRESS,
                   help="record the link's traffic here (default beside the database: DB-runN.mcap)")
    p.add_argument("--no-record", action="store_true", help="no MCAP recording")
    p.add_argument("--telemetry-ms", type=_telemetry_ms, default=100,
                   help="period of the controller's status stream in the recording (default 100 ms; 0 = none)")
    add_json_flag(p)


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = subparsers.add_parser("trial", help="run the paper's experiments (repeatability, load, grasp, line), logged")
    sub = p.add_subparsers(dest="trial", metavar="KIND", required=True)
    for name, trial in sorted(kinds().items()):
        q = sub.add_parser(name, help=trial.help)
        trial.add_arguments(q)
        if trial.uses_tip:
            q.add_argument("--tip", default=None, metavar="SOURCE",
                           help="tip source: sim | prompt | cmd:PROGRAM | status (default sim on a simulated rig, else prompt)")
        if trial.uses_judge:
            q.add_argument("--judge", default=None, metavar="SOURCE",
                           help="who judges held/slipped: sim | prompt | cmd:PROGRAM (default sim on a simulated rig, else prompt)")
        _common(q)
        q.set_defaults(func=_handler(name))
    r = sub.add_parser("resume", help="continue an aborted run from its last committed sample")
    r.add_argument("run", type=int, help="run id")
    r.add_argument("--tip", default=None, metavar="SOURCE", help="tip source (default the run's own)")
    r.add_argument("--judge", default=None, metavar="SOURCE", help="judge (default the run's own)")
    _common(r)
    r.set_defaults(func=_resume)
