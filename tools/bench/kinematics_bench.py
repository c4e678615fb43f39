"""Benchmark of miura.model.kinematics on large batches (run it through tools/bench/kinematics).

The library side is the public API: ``fk`` (tip, Theta, s, kappa) and ``ik_array`` (betas and
status) on N poses drawn uniformly on the default design's folding box; large batches run in
cache-sized chunks on every core (miura.workspace.engine.map_chunks). The reference loops do the
same math one pose at a time with the math module and are checked against the library on the
same poses before they are timed, so both sides compute the same thing. The FK loop evaluates
model.md's formulas directly (a sin per folding angle, sin and cos of Theta/2): the library's
tan half-angle identities pay only in numpy, and in Python would slow the loop down. The IK loop
uses the library's identity s = r^2 u / x, which is faster in Python too.

The loop rate is measured on its own, smaller batch (pure Python is ~1 M/s). Rounds interleave
the four measurements (FK loop, fk, IK loop, ik_array), so that a load that comes and goes hits
both sides alike, and each rate is the best of K rounds. The same rounds then run again with the
process pinned to one core (the library then runs one thread): the ``_1core`` figures, which
no co-runner's load can tilt towards the threads. Round trip: ik_array(fk(b)) against b over the
N poses, in degrees.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Callable

import numpy as np

from miura.constants import BOUNDARY_TOL_RAD
from miura.model.design import Design, load_design
from miura.model.kinematics import fk, ik_array
from miura.workspace.engine import default_threads

GOAL_SPEEDUP = 25.0
GOAL_ROUND_TRIP_DEG = 1e-9
Pose = tuple[float, float, float, float, float]


def loop_fk(d: Design, b1s: list[float], b2s: list[float]) -> list[Pose]:
    """fk for one pose at a time: x, y, Theta, s, kappa, model.md's formulas as written."""
    sin, cos = math.sin, math.cos
    mh, rd, k = d.mh, d.r_d, 0.5 * d.mh / d.r_d
    out = []
    for b1, b2 in zip(b1s, b2s):
        s1 = sin(b1 * 0.5)
        s2 = sin(b2 * 0.5)
        ssum = s1 + s2
        dif = s2 - s1
        s = ssum * mh
        theta = dif * mh / rd
        u = dif * k
        su = sin(u)
        cu = cos(u)
        sinc = min(su / u, 1.0) if u != 0.0 else 1.0
        c = ssum * sinc * mh
        out.append((c * su, cu * c, theta, s, theta / s))
    return out


def loop_ik(d: Design, xs: list[float], ys: list[float]) -> list[tuple[float, float, int]]:
    """ik_array for one target at a time: (beta1, beta2, status), the checks in IkStatus order."""
    atan2, asin = math.atan2, math.asin
    k = 1.0 / (2.0 * d.mh)
    rd, lim = d.r_d, d.theta_lim
    lo, hi = d.beta_min - BOUNDARY_TOL_RAD, d.beta_max + BOUNDARY_TOL_RAD
    bmin, bmax = d.beta_min, d.beta_max
    nan = math.nan
    out = []
    for x, y in zip(xs, ys):
        if x == 0.0 and y <= 0.0:
            out.append((nan, nan, 1 if y == 0.0 else 2))
            continue
        u = atan2(x, y)
        theta = 2.0 * u
        if abs(theta) > lim:
            out.append((nan, nan, 3))
            continue
        q = max(x / u, y) if u != 0.0 else y  # r sin(u)/u, as ik_solve has it
        s = (x * x + y * y) / q
        s1 = (s - rd * theta) * k
        s2 = (s + rd * theta) * k
        st = 4 if s1 < 0.0 else 5 if s1 > 1.0 else 6 if s2 < 0.0 else 7 if s2 > 1.0 else 0
        if st:
            out.append((nan, nan, st))
            continue
        b1 = 2.0 * asin(s1)
        b2 = 2.0 * asin(s2)
        st = 8 if b1 < lo else 9 if b1 > hi else 10 if b2 < lo else 11 if b2 > hi else 0
        if st:
            out.append((nan, nan, st))
            continue
        out.append((min(max(b1, bmin), bmax), min(max(b2, bmin), bmax), 0))
    return out


def best_rates(repeats: int, runs: dict[str, tuple[int, Callable[[], object]]]) -> dict[str, float]:
    """Items per second of each run, best of ``repeats`` rounds that take the runs in turn."""
    best = dict.fromkeys(runs, math.inf)
    for _ in range(repeats):
        for name, (_, run) in runs.items():
            t0 = time.perf_counter()
            run()
            best[name] = min(best[name], time.perf_counter() - t0)
    return {name: runs[name][0] / best[name] for name in runs}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--poses", type=int, default=1_000_000, help="poses per library call (default %(default)s)")
    ap.add_argument("--loop-poses", type=int, default=200_000, help="poses per loop run (default %(default)s)")
    ap.add_argument("--repeats", type=int, default=5, help="best of K rounds (default %(default)s)")
    ap.add_argument("--no-one-core", dest="one_core", action="store_false", help="skip the rounds pinned to one core")
    a = ap.parse_args()
    if a.poses < 1 or a.loop_poses < 1 or a.repeats < 1:
        print("kinematics bench: poses, loop-poses and repeats must be positive", file=sys.stderr)
        return 2
    d = load_design()
    rng = np.random.default_rng(11)
    b1 = d.beta_min + (d.beta_max - d.beta_min) * rng.random(a.poses)
    b2 = d.beta_min + (d.beta_max - d.beta_min) * rng.random(a.poses)
    tip = fk(d, b1, b2)
    r1, r2, status = ik_array(d, tip.x, tip.y)

    # Same math: the loops against the library on the loop's poses (the first loop_poses).
    m = min(a.loop_poses, a.poses)
    lb1, lb2 = b1[:m].tolist(), b2[:m].tolist()
    lx, ly = tip.x[:m].tolist(), tip.y[:m].tolist()
    got_fk = np.array(loop_fk(d, lb1, lb2))
    want_fk = np.stack([tip.x[:m], tip.y[:m], tip.theta[:m], tip.s[:m], tip.kappa[:m]], axis=1)
    got_ik = loop_ik(d, lx, ly)
    ik_b = np.array([(p, q) for p, q, _ in got_ik])
    ik_st = np.array([st for _, _, st in got_ik])
    fk_dev = float(np.max(np.abs(got_fk - want_fk)))
    ik_dev = float(np.nanmax(np.abs(ik_b - np.stack([r1[:m], r2[:m]], axis=1))))
    if fk_dev > 1e-9 or ik_dev > 1e-12 or not np.array_equal(ik_st, status[:m]):
        print(f"kinematics bench: the loops disagree with the library (fk {fk_dev:g}, ik {ik_dev:g})", file=sys.stderr)
        return 1

    runs = {
        "fk_loop": (m, lambda: loop_fk(d, lb1, lb2)),
        "fk": (a.poses, lambda: fk(d, b1, b2)),
        "ik_loop": (m, lambda: loop_ik(d, lx, ly)),
        "ik": (a.poses, lambda: ik_array(d, tip.x, tip.y)),
    }
    threads, load0 = default_threads(), os.getloadavg()[0]
    rate = best_rates(a.repeats, runs)
    one = None
    if a.one_core and hasattr(os, "sched_setaffinity"):
        cores = os.sched_getaffinity(0)
        os.sched_setaffinity(0, {min(cores)})
        try:
            one = best_rates(a.repeats, runs)
        finally:
            os.sched_setaffinity(0, cores)
    trip = float(np.degrees(np.max(np.maximum(np.abs(r1 - b1), np.abs(r2 - b2)))))
    fk_ratio, ik_ratio = rate["fk"] / rate["fk_loop"], rate["ik"] / rate["ik_loop"]

    print(f"# threads {threads}, load average {load0:.1f} before, {os.getloadavg()[0]:.1f} after")
    print(f"kinematics_poses {a.poses} poses")
    print(f"kinematics_loop_poses {m} poses")
    print(f"kinematics_ik_refused {int(np.count_nonzero(status))} poses")
    print(f"kinematics_loop_max_dev_fk {fk_dev:.3e} mm")
    print(f"kinematics_loop_max_dev_ik {ik_dev:.3e} rad")
    for name, r in rate.items():
        print(f"kinematics_{name}_per_s {r:.0f} poses/s")
    print(f"kinematics_ik_round_trip_max_err {trip:.3e} deg")
    if one is not None:
        for name, r in one.items():
            print(f"kinematics_{name}_per_s_1core {r:.0f} poses/s")
        print(f"kinematics_fk_speedup_vs_loop_1core {one['fk'] / one['fk_loop']:.1f} x")
        print(f"kinematics_ik_speedup_vs_loop_1core {one['ik'] / one['ik_loop']:.1f} x")
    print(f"kinematics_fk_speedup_vs_loop {fk_ratio:.1f} x")
    print(f"kinematics_ik_speedup_vs_loop {ik_ratio:.1f} x")
    ok = min(fk_ratio, ik_ratio) >= GOAL_SPEEDUP and trip <= GOAL_ROUND_TRIP_DEG and not np.any(status)
    print(f"# goals (>= {GOAL_SPEEDUP:g}x both, round trip <= {GOAL_ROUND_TRIP_DEG:g} deg) {'met' if ok else 'NOT met'}")
    print(f"kinematics_speedup_vs_loop {min(fk_ratio, ik_ratio):.1f} x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
