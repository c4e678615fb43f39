"""``miura play PLAN.json``: play a plan of `miura plan ... --json` on a controller.

    miura plan line --from=-40,150 --to 40,150 --json > line.json
    miura --port /dev/ttyUSB0 play line.json --enable --tip cmd:./read_tracker
    miura --port sim:continuum plan line --from=-40,150 --to 40,150 --play --enable --tip sim

The segment first goes to the plan's start pose, then each timed command is sent when the
previous one's planned time is up (one request in flight; heartbeats feed the watchdog), with a
progress bar on stderr (none under --json). Ctrl-C stops the controller (exit 130). With --tip
SOURCE (the tip sources of `miura trial`: sim, prompt, cmd:PROGRAM, status) the tip is measured
after each command and the tracking error against the plan's waypoints is reported.
"""

from __future__ import annotations

import argparse
from typing import Any

from miura.cli.common import EXIT_INTERRUPTED, UsageError, fail, wants_json
from miura.cli.link import Body, run, without_id
from miura.cli.remote_cmd import add_command
from miura.client import Client
from miura.playback import plan_file, player


def _measure(spec: str, client: Client, plan: plan_file.PlayablePlan) -> player.Measure:
    try:
        from miura.trials.tips import TipError, TipRequest, make_tip_source
    except ImportError:
        raise UsageError("--tip needs the tip sources of miura.trials, which this installation lacks") from None
    sim = getattr(client.t, "sim", None)
    try:
        source = make_tip_source(spec, simulated=sim is not None)
    except ValueError as exc:
        raise UsageError(str(exc)) from None

    def measure(index: int, status: dict[str, Any]) -> tuple[float, float]:
        predicted = plan.tips[index] if plan.tips is not None else (0.0, 0.0)
        try:
            x, y = source.measure(TipRequest(seg=plan.seg, predicted=predicted, index=index, status=status, sim=sim))
        except TipError as exc:
            raise UsageError(f"tip source {spec}: {exc}") from None
        return float(x), float(y)
    return measure


def play_body(args: argparse.Namespace, plan: plan_file.PlayablePlan, interrupted: list[player.PlayReport]) -> Body:
    """The body that plays `plan`; a report of an interrupted play lands in `interrupted`."""
    if args.tip is not None and plan.tips is None:
        raise UsageError("--tip needs the plan's waypoints (a plan written by miura plan ... --json)")

    def body(c: Client) -> tuple[dict[str, Any], str]:
        if args.enable:
            c.enable()
        measure = _measure(args.tip, c, plan) if args.tip is not None else None
        from tqdm import tqdm

        with tqdm(total=len(plan.commands), unit="cmd", desc="play", disable=wants_json(args)) as bar:
            rep = player.play(c, plan, on_step=lambda _: bar.update(1), measure=measure)
        result: dict[str, Any] = {"commands": rep.commands, "done": rep.done, "planned_ms": rep.planned_ms,
                                  "elapsed_s": rep.elapsed_s, "tracking": rep.tracking(), "tip": args.tip,
                                  "status": without_id(rep.final_status) if rep.final_status else None}
        if rep.interrupted:
            interrupted.append(rep)
            result = {**result, "ok": False, "error": "interrupted", "msg": "stopped by Ctrl-C; the controller stopped"}
        text = (f"played {rep.done} of {rep.commands} commands on seg {plan.seg}: {rep.elapsed_s:.3f} s "
                f"for {rep.planned_ms / 1000.0:.3f} s planned")
        track = rep.tracking()
        if track is not None:
            text += (f"\ntracking error ({args.tip}, {int(track['samples'])} samples): max {track['max_mm']:.3f} mm, "
                     f"mean {track['mean_mm']:.3f} mm, rms {track['rms_mm']:.3f} mm")
        return result, text
    return body


def play_plan(args: argparse.Namespace, plan: plan_file.PlayablePlan) -> int:
    """Play on the controller of --port/--can and print the outcome (exit 130 after Ctrl-C)."""
    interrupted: list[player.PlayReport] = []
    code = run(args, play_body(args, plan, interrupted))
    if interrupted and code == 0:
        if not wants_json(args):
            return fail(args, "interrupted", "stopped by Ctrl-C; the controller stopped", EXIT_INTERRUPTED)
        return EXIT_INTERRUPTED
    return code


def _load(args: argparse.Namespace) -> plan_file.PlayablePlan:
    try:
        return plan_file.load(args.plan)
    except plan_file.PlanFileError as exc:
        raise UsageError(str(exc)) from None


def _play(args: argparse.Namespace) -> Body:
    """The console's play (its Ctrl-C stops the controller itself)."""
    return play_body(args, _load(args), [])


def add_play_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--enable", action="store_true", help="enable the controller (torque on) before playing")
    p.add_argument("--tip", metavar="SOURCE",
                   help="measure the tip after each command and report the tracking error: sim (--port sim:...), "
                        "prompt, cmd:PROGRAM or status (as miura trial --tip)")


def _handler(args: argparse.Namespace) -> int:
    return play_plan(args, _load(args))


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = add_command(subparsers, "play", "play a plan file (miura plan ... --json) on the controller, paced as planned",
                    _play, "miura plan line --from=-40,150 --to 40,150 --json > line.json",
                    "miura --port /dev/ttyUSB0 play line.json --enable",
                    "miura --port sim:continuum play line.json --enable --tip sim")
    p.add_argument("plan", metavar="PLAN.json", help="the plan, as miura plan line|arc ... --json writes it")
    add_play_options(p)
    p.set_defaults(func=_handler)
