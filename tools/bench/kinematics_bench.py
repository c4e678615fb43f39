"""Benchmark of miura.model.kinematics on large batches (run it through tools/bench/kinematics).

The library side is the public API: ``fk`` (tip, Theta, s, kappa) and ``ik_array`` (betas and
status) on N poses drawn uniformly on the default design's folding box; large batches run in
chunks on every core (miura.workspace.engine.map_chunks). The reference loops do the same math
one pose at a time with the math module, in the order of the model's code, and are checked
against the library on the same poses before they are timed, so both sides compute the same
thing. The loop rate is measured on its own, smaller batch (pure Python is ~1 M/s), and the ratio
is of the rates, best of K repeats each, all in this one run. Round trip: ik_array(fk(b)) against
b over the N poses, in degrees.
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
    """fk for one pose at a time: x, y, Theta, s, kappa in fk_xy_into's order of operations."""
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
    atan2, sin, hypot, asin = math.atan2, math.sin, math.hypot, math.asin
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
        su = sin(u)
        ratio = min(su / u, 1.0) if u != 0.0 else 1.0
        s = hypot(x, y) / ratio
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


def best_rate(n: int, repeats: int, run: Callable[[], object]) -> float:
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - t0)
    return n / best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--poses", type=int, default=1_000_000, help="poses per library call (default %(default)s)")
    ap.add_argument("--loop-poses", type=int, default=200_000, help="poses per loop run (default %(default)s)")
    ap.add_argument("--repeats", type=int, default=3, help="best of K runs each (default %(default)s)")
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

    fk_lib = best_rate(a.poses, a.repeats, lambda: fk(d, b1, b2))
    fk_loop = best_rate(m, a.repeats, lambda: loop_fk(d, lb1, lb2))
    ik_lib = best_rate(a.poses, a.repeats, lambda: ik_array(d, tip.x, tip.y))
    ik_loop = best_rate(m, a.repeats, lambda: loop_ik(d, lx, ly))
    trip = float(np.degrees(np.max(np.maximum(np.abs(r1 - b1), np.abs(r2 - b2)))))
    fk_ratio, ik_ratio = fk_lib / fk_loop, ik_lib / ik_loop

    print(f"# threads {default_threads()}, load average {os.getloadavg()[0]:.1f}")
    print(f"kinematics_poses {a.poses} poses")
    print(f"kinematics_loop_poses {m} poses")
    print(f"kinematics_ik_refused {int(np.count_nonzero(status))} poses")
    print(f"kinematics_loop_max_dev_fk {fk_dev:.3e} mm")
    print(f"kinematics_fk_per_s {fk_lib:.0f} poses/s")
    print(f"kinematics_fk_loop_per_s {fk_loop:.0f} poses/s")
    print(f"kinematics_ik_per_s {ik_lib:.0f} poses/s")
    print(f"kinematics_ik_loop_per_s {ik_loop:.0f} poses/s")
    print(f"kinematics_ik_round_trip_max_err {trip:.3e} deg")
    print(f"kinematics_fk_speedup_vs_loop {fk_ratio:.1f} x")
    print(f"kinematics_ik_speedup_vs_loop {ik_ratio:.1f} x")
    ok = min(fk_ratio, ik_ratio) >= GOAL_SPEEDUP and trip <= GOAL_ROUND_TRIP_DEG and not np.any(status)
    print(f"# goals (>= {GOAL_SPEEDUP:g}x both, round trip <= {GOAL_ROUND_TRIP_DEG:g} deg) {'met' if ok else 'NOT met'}")
    print(f"kinematics_speedup_vs_loop {min(fk_ratio, ik_ratio):.1f} x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
