"""A seeded campaign of random faults during moves and grasps on the lockstep bench (run it
through tools/bench/faults).

Each trial is a fresh simulated controller (miura.sim.lockstep, 1 ms steps): a continuum move or
a gripper grasp cycle is under way when one fault goes in through the fault channel's requests
(miura.sim.faults: no_reply, garbled, stall, reset on one servo, or the bus cut). From then on
the bench steps the simulation itself, 1 ms at a time, sends `status` every POLL_MS (which also
feeds the watchdog) and one `move` or `grasp` once the fault is reported (which must be
refused), and records:

- the detection latency: from the fault's onset to the controller's fault event, in servo ticks
  (the loop period, 1000 / loop_hz ms); no event within WINDOW_TICKS is "undetected". The onset
  of a fault of the link or of a servo's electronics (no reply, garbled, reset, the bus cut) is its
  injection. A jam (stall) has an onset only once it shows in what the servo can tell: on STS the
  servo's overload bit (the simulated servo sets it once its goal is 0.5 degree from where it is
  jammed); on ZP, which reports only its position, once the goal it was sent is more than
  EVIDENCE_DEG from where it stands, and in a grasp only outside the phases where a finger is
  meant to stop at the object (acquire, secure, hold): closing onto a jam is closing onto an
  object, position for position. A jam that never shows within the window is counted apart
  ("no evidence"), neither detected nor undetected;
- the latency from the first query of the faulted servo after the injection (of any servo, for
  the bus cut): what the controller could know at the earliest, so that the bus' own read
  interval (ZP: ~40 ms per servo, platform-notes.md) shows apart from the detection's cost;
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
# A ZP reading is 0.135 degree a step and a real one's pot is noisy by a degree or two.
EVIDENCE_DEG = 2.0
# A jam must show this long before the window ends to be judged in it.
EVIDENCE_MARGIN_TICKS = 50


@dataclass
class Trial:
    index: int
    scenario: str  # "move" (continuum) or "grasp" (gripper)
    servo_family: str
    kind: str
    servo: int  # -1 for a bus-wide fault
    inject_ms: int  # into the motion
    evident: bool  # False: a jam that never showed (see above); not a fault the controller could see
    onset_ms: float  # after the injection
    detected: bool
    latency_ticks: float  # from the onset; -1 when undetected
    query_latency_ticks: float  # from the first query after the injection; -1 when undetected or none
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
    phase = ["none"]  # the grasp phase, from its events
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
            c.on_event("grasp", lambda e: phase.__setitem__(0, str(e.get("phase"))))
            c.grasp("close")
            inject_ms = rng.randrange(50, 1500)
        for _ in range(inject_ms // LEAD_STEP_MS):
            sim.advance(LEAD_STEP_MS / 1000.0)
            c.heartbeat()
        sim.advance((inject_ms % LEAD_STEP_MS) / 1000.0)
        for msg in _lines(sim.read_link()):  # events so far belong to the set-up
            if msg.get("evt") == "grasp":
                phase[0] = str(msg.get("phase"))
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
        return _observe(i, sim, scenario, family, kind, sid, inject_ms, tick_ms, rng, phase)
    finally:
        t.close()


def _read_frames(family: str, sid: int) -> list[bytes]:
    """The position-read frames of servo sid (every servo's for -1) as the controller sends them."""
    ids = range(0, 254) if sid < 0 else (sid,)
    if family == "zp":
        return [b"#%03dPRAD!" % i for i in ids]
    return [bytes([0xFF, 0xFF, i, 4, 2, 56, 6, (~(i + 4 + 2 + 56 + 6)) & 0xFF]) for i in ids]


# Grasp phases in which a finger is meant to stop at the object.
CONTACT_PHASES = ("acquire", "secure", "hold")


def _jam_showing(sim: LockstepSim, family: str, sid: int, jam_deg: float, phase: str) -> bool:
    s = sim.world.bus.servos[sid]
    if family == "sts":
        return s.stalled  # what sets its overload bit
    return abs(s.goal - jam_deg) > EVIDENCE_DEG and phase not in CONTACT_PHASES


def _observe(i: int, sim: LockstepSim, scenario: str, family: str, kind: str, sid: int, inject_ms: int,
             tick_ms: float, rng: random.Random, phase: list[str]) -> Trial:
    t0 = sim.now
    jam_deg = sim.world.bus.servos[sid].angle if kind == "stall" else 0.0
    onset_ms: float | None = None if kind == "stall" else 0.0
    reads = _read_frames(family, sid)
    first_query_ms: float | None = None
    sim.bus_log = []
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
        if first_query_ms is None and kind != "junk":
            for _, way, data in sim.bus_log:
                if way == "tx" and any(f in data for f in reads):
                    first_query_ms = now_ms
                    break
        sim.bus_log.clear()
        if onset_ms is None and ms < window_ms - EVIDENCE_MARGIN_TICKS * tick_ms and \
                _jam_showing(sim, family, sid, jam_deg, phase[0]):
            onset_ms = now_ms
        for msg in _lines(sim.read_link()):
            if "evt" in msg:
                if msg["evt"] == "grasp":
                    phase[0] = str(msg.get("phase"))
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
    sim.bus_log = None
    evident = onset_ms is not None
    start = onset_ms if onset_ms is not None else 0.0
    ok = detected_at is not None and detected_at <= window_ms
    latency = max(0.0, detected_at - start) / tick_ms if ok and detected_at is not None else -1.0
    q_latency = -1.0
    if ok and detected_at is not None and first_query_ms is not None and kind != "stall":
        q_latency = max(0.0, detected_at - first_query_ms) / tick_ms
    return Trial(i, scenario, family, kind, sid, inject_ms, evident, round(start, 1), latency >= 0,
                 round(latency, 2), round(q_latency, 2), reason, stopped,
                 len(sent), sum(1 for r in sent if replies[r] == 0), sum(1 for r in sent if replies[r] > 1))


def summarise(trials: list[Trial]) -> dict[str, Any]:
    faults = [t for t in trials if t.kind != "junk" and t.evident]
    junk = [t for t in trials if t.kind == "junk"]
    by_kind: dict[str, dict[str, Any]] = {}
    for kind in KINDS:
        ts = [t for t in trials if t.kind == kind and (t.evident or kind == "junk")]
        lat = sorted(t.latency_ticks for t in ts if t.detected)
        qlat = sorted(t.query_latency_ticks for t in ts if t.query_latency_ticks >= 0)
        by_kind[kind] = {
            "count": len(ts), "detected": len(lat),
            "no_evidence": sum(1 for t in trials if t.kind == kind and not t.evident),
            "within_3_ticks": sum(1 for v in lat if v <= 3.0),
            "by_family": {f: {"median_ticks": _median([t.latency_ticks for t in ts if t.detected and t.servo_family == f]),
                              "worst_ticks": max((t.latency_ticks for t in ts if t.detected and t.servo_family == f),
                                                 default=None)}
                          for f in ("zp", "sts")},
            "worst_after_query_ticks": qlat[-1] if qlat else None,
            "median_ticks": lat[len(lat) // 2] if lat else None, "worst_ticks": lat[-1] if lat else None,
            "reasons": dict(Counter(t.reason for t in ts if t.detected)),
            "undetected_by_scenario": dict(Counter(t.scenario for t in ts if not t.detected)),
            "not_stopped": sum(1 for t in ts if t.detected and not t.motion_stopped),
        }
    detected = [t for t in faults if t.detected]
    queried = [t for t in detected if t.query_latency_ticks >= 0]
    return {
        "trials": len(trials), "faults": len(faults),
        "no_evidence": sum(1 for t in trials if not t.evident),
        "over_3_ticks_after_query": sum(1 for t in queried if t.query_latency_ticks > 3.0),
        "worst_after_query_ticks": max((t.query_latency_ticks for t in queried), default=None),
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


def _median(v: list[float]) -> float | None:
    return sorted(v)[len(v) // 2] if v else None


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
        fam = ", ".join(f"{f} median {v['median_ticks']} worst {v['worst_ticks']}" for f, v in k["by_family"].items())
        print(f"{kind:10s} {k['count']:4d} injected, {k['detected']:4d} detected, {k['within_3_ticks']:4d} within 3 ticks, "
              f"median {k['median_ticks']} worst {k['worst_ticks']} ticks ({fam}), "
              f"worst after the first query {k['worst_after_query_ticks']}, {k['not_stopped']} moved after; "
              f"reasons {k['reasons']}; undetected {k['undetected_by_scenario']}; no evidence {k['no_evidence']}")
    print(f"faults_requests {s['requests']} count")
    print(f"faults_unanswered {s['unanswered']} count")
    print(f"faults_duplicated_replies {s['duplicated']} count")
    print(f"faults_motion_not_stopped {s['motion_not_stopped']} count")
    print(f"faults_junk_false_alarms {s['junk_false_alarms']} count")
    print(f"faults_no_evidence {s['no_evidence']} count")
    print(f"faults_over_3_ticks_after_query {s['over_3_ticks_after_query']} count")
    print(f"faults_worst_latency_after_query {s['worst_after_query_ticks']} ticks")
    print(f"faults_over_3_ticks {s['over_3_ticks']} count")
    print(f"faults_worst_latency {s['worst_latency_ticks']} ticks")
    print(f"faults_undetected {s['undetected']} count")
    return 0


if __name__ == "__main__":
    sys.exit(main())
