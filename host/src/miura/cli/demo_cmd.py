"""`miura demo --out DIR` (what `make demo` runs): the simulated gripper grasps an object, the
simulated continuum bench draws a straight line; every step is printed and plotted to DIR."""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import threading
from collections.abc import Iterator
from pathlib import Path

from miura.cli.common import add_json_flag, wants_json
from miura.client import Client
from miura.sim.world import World, WorldConfig
from miura.transport import open_transport
from miura.transport.inproc import InprocTransport


@contextlib.contextmanager
def _controller(cfg: WorldConfig, time: str) -> Iterator[tuple[Client, World, threading.Lock | None]]:
    """A connected client to a simulated controller, its world, and the lock guarding that world."""
    if time == "lockstep":
        with InprocTransport(cfg=cfg) as t:
            c = Client(t)
            c.connect()
            yield c, t.sim.world, None
        return
    from miura.sim.realtime import RealtimeSim

    with RealtimeSim(cfg) as rt:
        link = open_transport(rt.start_background())
        try:
            c = Client(link)
            c.connect()
            c.wait_state(lambda s: all(sv["online"] for sv in s["servos"]), timeout=3.0)
            yield c, rt.world, rt.lock
        finally:
            link.close()


def _demo(args: argparse.Namespace) -> int:
    from miura.sim import plots, scenarios

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    quiet = wants_json(args)

    def say(text: str) -> None:
        if not quiet:
            sys.stdout.write(text + "\n")
            sys.stdout.flush()

    summary: dict[str, object] = {"time": args.time}
    say(f"== gripper: three one-servo fingers, {args.servo} servos, object {args.object} ==")
    cfg = WorldConfig(rig="gripper", servo=args.servo, obj=args.object)
    with _controller(cfg, args.time) as (c, world, lock):
        h = c.hello_info
        assert h is not None
        say(f"controller {h.fw}, protocol {h.proto}, {h.segments} fingers (simulated, time {args.time})")
        rec = scenarios.grasp_cycle(c, world.plant, say, lock=lock)
        png = out / "grasp_sequence.png"
        plots.plot_grasp(rec, world.design, world.obj, png)
        say(f"wrote {png}")
        summary["grasp"] = {"object": world.obj.describe() if world.obj else None,
                            "contact_theta_deg": rec.contact_theta_deg,
                            "phases": [p for _, p in rec.phases], "plot": str(png)}

    say("== continuum: one segment, two servos ==")
    with _controller(WorldConfig(rig="continuum", servo=args.servo), args.time) as (c, world, lock):
        line = scenarios.straight_line(c, world.plant, say, lock=lock)
        png = out / "line_tracking.png"
        plots.plot_line(line, world.design, png)
        say(f"wrote {png}")
        summary["line"] = {"planner": line.planner, "max_dev_mm": line.max_dev_mm, "plot": str(png)}
    (out / "demo.json").write_text(json.dumps(summary, indent=2) + "\n")
    if quiet:
        sys.stdout.write(json.dumps(summary) + "\n")
    else:
        say(f"done: plots and demo.json in {out}/")
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("demo", help="grasp cycle and straight line on the simulated controller, with plots")
    add_json_flag(p)
    p.add_argument("--out", default="demo-out", help="folder for the PNGs (default demo-out)")
    p.add_argument("--servo", choices=("zp", "sts"), default="zp", help="servo family on the simulated bus (default zp)")
    p.add_argument("--time", choices=("lockstep", "real"), default="lockstep",
                   help="lockstep: the controller library in this process, deterministic and fast "
                        "(default); real: the miura_sil program over a pty, on the wall clock")
    p.add_argument("--object", default="irregular", help="sphere|prism|irregular[:SIZE_MM] (default irregular)")
    p.set_defaults(func=_demo)
