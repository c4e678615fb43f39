"""`miura sim`: the whole simulated controller (firmware built for the host, servos, plant).

The first stdout line is `port: <pyserial URL>` (with --can, the second is `can: slcan:<URL>`);
then it serves until SIGINT or SIGTERM.

    miura sim --rig gripper --servo sts --object prism:12
    miura --port /dev/pts/N status          # in another shell

--time real (default): the native miura_sil program on the wall clock.
--time lockstep: the controller library in this process; time only passes for the client (see
miura.sim.link_server: each request runs until its reply, {"sim":"advance","ms":N} lets N ms pass).
--target qemu: processor in the loop, the qemu_m3 firmware image on an emulated Cortex-M3
(qemu-system-arm, mps2-an385) in place of miura_sil; its link is QEMU's TCP port (miura.sim.emulated).
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from pathlib import Path
from types import FrameType

from miura.cli.common import UsageError
from miura.sim.contact import ObjectTooBig
from miura.sim.native import NativeBuildError
from miura.sim.objects import KINDS as OBJECT_KINDS
from miura.sim.plant import Imperfections
from miura.sim.realtime import SimStartError
from miura.sim.world import RIGS, SERVO_KINDS, WorldConfig


def _object(text: str) -> str:
    kind = text.partition(":")[0]
    if kind not in OBJECT_KINDS:
        raise argparse.ArgumentTypeError(f"unknown object {kind!r}; known: {', '.join(OBJECT_KINDS)}")
    return text


def world_config(args: argparse.Namespace) -> WorldConfig:
    design = getattr(args, "design", None)
    if design not in (None, "gripper", "continuum"):
        # The simulated firmware starts from the defaults generated from the packaged designs; a
        # plant of another design behind it would disagree with the controller about every pose.
        raise UsageError("miura sim runs the packaged designs (--rig gripper|continuum); load another "
                         "design into a controller with `miura --port URL config set ...`")
    path = None
    imp = Imperfections.realistic(args.seed) if args.imperfect else Imperfections(seed=args.seed)
    obj = args.object if args.object else ("sphere" if args.rig == "gripper" else None)
    if args.rig != "gripper" and args.object:
        raise UsageError("objects are for the gripper rig only")
    return WorldConfig(rig=args.rig, servo=args.servo, design_path=path, obj=obj, imperfections=imp, seed=args.seed)


def _serve(args: argparse.Namespace) -> int:
    cfg = world_config(args)
    stop = threading.Event()

    def on_signal(signum: int, frame: FrameType | None) -> None:
        stop.set()

    try:
        if args.target == "qemu":
            from miura.sim.emulated import QemuSim

            if args.time != "real" or args.can or args.storage:
                raise UsageError("--target qemu runs in real time, without --can or --storage (its settings live in RAM)")
            link = args.link or "tcp"
            if link != "tcp" and not link.startswith("tcp:"):
                raise UsageError("--target qemu serves its link on TCP (--link tcp[:PORT])")
            qs = QemuSim(cfg, link_port=int(link.partition(":")[2] or 0))
            url = qs.start()
            can_url = ""
            server_stop, serve, close = qs.stop, qs.serve, qs.stop
        elif args.time == "real":
            from miura.sim.realtime import RealtimeSim

            rt = RealtimeSim(cfg, link=args.link or "pty", can=args.can, storage=Path(args.storage) if args.storage else None)
            url = rt.start()
            can_url = rt.can_url
            server_stop, serve, close = rt.stop, rt.serve, rt.stop
        else:
            from miura.sim.link_server import LinkServer

            if args.can or args.storage:
                raise UsageError("--can and --storage need --time real")
            ls = LinkServer(cfg, link=args.link or "pty")
            url = ls.url
            can_url = ""
            server_stop, serve, close = ls.stop, ls.serve, ls.close
    except ObjectTooBig as exc:
        raise UsageError(str(exc)) from exc
    except (NativeBuildError, SimStartError) as exc:
        sys.stderr.write(f"miura sim: {exc}\n")
        return 1
    sys.stdout.write(f"port: {url}\n")
    if can_url:
        sys.stdout.write(f"can: slcan:{can_url}\n")  # as --can takes it
    sys.stdout.flush()
    desc = f"{cfg.rig} rig, {cfg.servo} servos, time {args.time}, target {args.target}"
    if cfg.obj:
        desc += f", object {cfg.obj}"
    sys.stderr.write(f"miura sim: {desc}; serving on {url} until interrupted\n")
    if args.time == "lockstep":
        sys.stderr.write(f"miura sim: simulated time passes for clients of --port lockstep:{url}\n")
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    worker = threading.Thread(target=serve, daemon=True)
    worker.start()
    while not stop.is_set() and worker.is_alive():
        stop.wait(0.2)
    server_stop()
    worker.join(timeout=2)
    close()
    return 0


def register(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = subparsers.add_parser("sim", help="run the simulated controller (prints 'port: URL' first)")
    p.add_argument("--rig", choices=RIGS, default="gripper", help="continuum: one segment, two servos; gripper: three fingers")
    p.add_argument("--servo", choices=SERVO_KINDS, default="zp", help="servo family on the bus (default zp)")
    p.add_argument("--time", choices=("real", "lockstep"), default="real", help="wall clock, or the client's clock")
    p.add_argument("--object", type=_object, help="sphere|prism|irregular[:SIZE_MM] (gripper; default sphere)")
    p.add_argument("--target", choices=("native", "qemu"), default="native",
                   help="native: the firmware built for this host (miura_sil, default); qemu: the Cortex-M3 "
                        "image in qemu-system-arm (processor in the loop)")
    p.add_argument("--link", default=None,
                   help="pty (default; qemu: tcp) or tcp[:PORT] for socket://127.0.0.1:PORT")
    p.add_argument("--can", nargs="?", const="pty", choices=("pty", "tcp"),
                   help="also serve the controller's CAN port (node 1) through an slcan adapter; "
                        "prints 'can: slcan:URL' as the second line")
    p.add_argument("--storage", metavar="FILE", help="keep the controller's settings (its EEPROM) in FILE across runs")
    p.add_argument("--imperfect", action="store_true", help="backlash, tendon stretch, settling error, noise")
    p.add_argument("--seed", type=int, default=0, help="seed of every random imperfection")
    p.set_defaults(func=_serve)
