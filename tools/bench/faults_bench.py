"""A seeded campaign of random faults during moves and grasps on the lockstep bench (run it
through tools/bench/faults).

Each trial is a fresh simulated controller (miura.sim.lockstep, 1 ms steps): a continuum move or
a gripper grasp cycle is under way when one fault goes in through the fault channel's requests
(miura.sim.faults: no_reply, garbled, stall, reset on one servo, or the bus cut). From then on
the bench steps the simulation itself, 1 ms at a time, sends `status` every POLL_MS (which also
feeds the watchdog) and one `move` or `grasp` once the fault is reported (which must be
refused), and records:

- the detection latency: from the injection to the controller's fault event, in servo ticks
  (the loop period, 1000 / loop_hz ms); no event within WINDOW_TICKS is "undetected";
- whether motion stopped: no servo's commanded goal changes from HOLD_TICKS after the event to
  the end of the window, and no request after the fault started a motion;
- whether every request got exactly one reply.

Junk bytes between frames are a seventh kind, which the controller must survive: they count as
false alarms if they trip a fault, never as undetected.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
from collections import Counter
from dataclasses import asdict, dataclass
from typing import Any

from tqdm import tqdm

from miura.client import Client
from miura.sim.faults import LocalFaults
from miura.sim.lockstep import LockstepSim
from miura.sim.world import WorldConfig
from miura.transport.inproc import InprocTransport

KINDS = ("no_reply", "garbled", "stall", "reset", "link_loss", "junk")
# Past the default stall_ms (1500 ms = 150 ticks at 100 Hz): a jam must be seen within the window.
WINDOW_TICKS = 250
HOLD_TICKS = 2
POLL_MS = 100
LEAD_STEP_MS = 200
# Continuum moves from (0, 175) mm: each servo travels a different amount in each.
MOVE_TARGETS = ((50.0, 125.0), (-45.0, 140.0), (60.0, 110.0), (30.0, 150.0))  # the lead-in feeds the watchdog this often, as a host would
GOAL_EPS_DEG = 0.05


@dataclass
class Trial:
    index: int
    scenario: str  # "move" (continuum) or "grasp" (gripper)
    servo_family: str
    kind: str
    servo: int  # -1 for a bus-wide fault
    inject_ms: int  # into the motion
    detected: bool
    latency_ticks: float  # -1 when undetected
    reason: str
    motion_stopped: bool
    requests: int
    unanswered: int
    duplicated: int


def _lines(data: bytes) -> list[dict[str, Any]]:
    out = []
    for ln in data.split(b"\n"):
        ln = ln.strip()
        if ln:
            try:
                out.append(json.loads(ln))
            except ValueError:
                out.append({"unparsed": ln.decode(errors="replace")})
    return out


def run_trial(i: int, rng: random.Random) -> Trial:
    scenario = rng.choice(("move", "grasp"))
    family = rng.choice(("zp", "sts"))
    kind = rng.choice(KINDS)
    cfg = WorldConfig(rig="continuum" if scenario == "move" else "gripper", servo=family,
                      obj="sphere" if scenario == "grasp" else None, seed=i)
    sim = LockstepSim(cfg)
    t = InprocTransport(sim)
    c = Client(t, timeout=2.0)
    try:
        c.connect()
        tick_ms = 1000.0 / float(c.request("config_get")["loop_hz"])
        c.enable()
        if scenario == "move":
            c.move(0, 0.0, 175.0, ms=300)
            c.wait_idle(timeout=3.0)
            c.move(0, *rng.choice(MOVE_TARGETS), ms=1500)
            inject_ms = rng.randrange(50, 1200)
        else:
            c.grasp("close")
            inject_ms = rng.randrange(50, 1500)
        for _ in range(inject_ms // LEAD_STEP_MS):
            sim.advance(LEAD_STEP_MS / 1000.0)
            c.heartbeat()
        sim.advance((inject_ms % LEAD_STEP_MS) / 1000.0)
        sim.read_link()  # events so far belong to the set-up
        servos = sorted(sim.world.bus.servos)
        sid = rng.choice(servos)
        faults = LocalFaults(sim.world)
        if kind == "link_loss":
            faults.link_loss(WINDOW_TICKS * int(tick_ms) * 2)
            sid = -1
        elif kind == "junk":
            faults.junk(rng.randrange(1, 24))
            sid = -1
        else:
            faults.inject(sid, kind)
        return _observe(i, sim, scenario, family, kind, sid, inject_ms, tick_ms, rng)
    finally:
        t.close()


def _observe(i: int, sim: LockstepSim, scenario: str, family: str, kind: str, sid: int, inject_ms: int,
             tick_ms: float, rng: random.Random) -> Trial:
    t0 = sim.now
    window_ms = int(WINDOW_TICKS * tick_ms)
    sent: dict[int, str] = {}
    replies: Counter[int] = Counter()
    next_id = 1000
    detected_at: float | None = None
    reason = ""
    goals_at_hold: dict[int, float] | None = None
    motion_after = False
    probe_sent = False

    def send(cmd: str, **args: Any) -> None:
        nonlocal next_id
        next_id += 1
        sent[next_id] = cmd
        sim.feed_link(json.dumps({"id": next_id, "cmd": cmd, **args}).encode() + b"\n")

    for ms in range(window_ms + 200):  # a little past the window: late replies still count
        if ms % POLL_MS == 0 and ms < window_ms:
            send("status")
        sim.step()
        now_ms = (sim.now - t0) * 1000.0
        for msg in _lines(sim.read_link()):
            if "evt" in msg:
                if msg["evt"] == "fault" and detected_at is None:
                    detected_at, reason = now_ms, str(msg.get("reason"))
                continue
            rid = msg.get("id")
            if isinstance(rid, int):
                replies[rid] += 1
                if sent.get(rid) in ("move", "grasp") and msg.get("ok"):
                    motion_after = True  # a motion request after the fault was accepted
        if detected_at is not None and not probe_sent:
            probe_sent = True
            if scenario == "move":
                send("move", seg=0, x=0.0, y=175.0, ms=300)
            else:
                send("grasp", action=rng.choice(("close", "open")))
        if detected_at is not None and goals_at_hold is None and now_ms >= detected_at + HOLD_TICKS * tick_ms:
            goals_at_hold = {s.sid: s.goal for s in sim.world.bus.servos.values()}
    stopped = detected_at is not None and goals_at_hold is not None and not motion_after and all(
        abs(s.goal - goals_at_hold[s.sid]) <= GOAL_EPS_DEG for s in sim.world.bus.servos.values())
    latency = -1.0 if detected_at is None or detected_at > window_ms else detected_at / tick_ms
    return Trial(i, scenario, family, kind, sid, inject_ms, latency >= 0, round(latency, 2), reason, stopped,
                 len(sent), sum(1 for r in sent if replies[r] == 0), sum(1 for r in sent if replies[r] > 1))


def summarise(trials: list[Trial]) -> dict[str, Any]:
    faults = [t for t in trials if t.kind != "junk"]
    junk = [t for t in trials if t.kind == "junk"]
    by_kind: dict[str, dict[str, Any]] = {}
    for kind in KINDS:
        ts = [t for t in trials if t.kind == kind]
        lat = sorted(t.latency_ticks for t in ts if t.detected)
        by_kind[kind] = {
            "count": len(ts), "detected": len(lat),
            "within_3_ticks": sum(1 for v in lat if v <= 3.0),
            "median_ticks": lat[len(lat) // 2] if lat else None, "worst_ticks": lat[-1] if lat else None,
            "reasons": dict(Counter(t.reason for t in ts if t.detected)),
            "undetected_by_scenario": dict(Counter(t.scenario for t in ts if not t.detected)),
            "not_stopped": sum(1 for t in ts if t.detected and not t.motion_stopped),
        }
    detected = [t for t in faults if t.detected]
    return {
        "trials": len(trials), "faults": len(faults),
        "undetected": sum(1 for t in faults if not t.detected),
        "over_3_ticks": sum(1 for t in detected if t.latency_ticks > 3.0),
        "worst_latency_ticks": max((t.latency_ticks for t in detected), default=None),
        "motion_not_stopped": sum(1 for t in detected if not t.motion_stopped),
        "requests": sum(t.requests for t in trials),
        "unanswered": sum(t.unanswered for t in trials),
        "duplicated": sum(t.duplicated for t in trials),
        "junk_false_alarms": sum(1 for t in junk if t.detected),
        "by_kind": by_kind,
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faults", type=int, default=1000, help="trials (default 1000)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", metavar="FILE", help="also write every trial and the summary as JSON")
    args = ap.parse_args()
    rng = random.Random(args.seed)
    trials = [run_trial(i, rng) for i in tqdm(range(args.faults), desc="faults", unit="fault")]
    s = summarise(trials)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"summary": s, "trials": [asdict(t) for t in trials]}, f, indent=1)
    for kind, k in s["by_kind"].items():
        print(f"{kind:10s} {k['count']:4d} injected, {k['detected']:4d} detected, {k['within_3_ticks']:4d} within 3 ticks, "
              f"median {k['median_ticks']} worst {k['worst_ticks']} ticks, {k['not_stopped']} moved after; "
              f"reasons {k['reasons']}; undetected {k['undetected_by_scenario']}")
    print(f"faults_requests {s['requests']} count")
    print(f"faults_unanswered {s['unanswered']} count")
    print(f"faults_duplicated_replies {s['duplicated']} count")
    print(f"faults_motion_not_stopped {s['motion_not_stopped']} count")
    print(f"faults_junk_false_alarms {s['junk_false_alarms']} count")
    print(f"faults_over_3_ticks {s['over_3_ticks']} count")
    print(f"faults_worst_latency {s['worst_latency_ticks']} ticks")
    print(f"faults_undetected {s['undetected']} count")
    return 0


if __name__ == "__main__":
    sys.exit(main())
