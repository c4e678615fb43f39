"""Benchmark of miura.workspace's planar Monte Carlo (run it through tools/bench/workspace).

A sample is one uniform (beta1, beta2) draw on the folding box, mapped to the tip (x, y) and
marked in the occupancy grid. The library does it with numpy in cache-sized chunks on every
core; the reference loop does the same thing one sample at a time with the random and math
modules, in the order of miura.model.kinematics.fk_xy_into, and is checked against the model's
FK on the same angles before it is timed, so the two sides compute the same thing.
"""

from __future__ import annotations

import argparse
import math
import os
import random
import sys
import time

import numpy as np

from miura.model.design import load_design
from miura.model.kinematics import fk
from miura.workspace import montecarlo
from miura.workspace.engine import default_threads
from miura.workspace.grid import Grid


def loop_tip(mh: float, k: float, b1: float, b2: float) -> tuple[float, float]:
    """fk_xy_into for one pose, scalar: S_i = sin(beta_i/2), u = Theta/2, chord c = s sin(u)/u."""
    s1 = math.sin(0.5 * b1)
    s2 = math.sin(0.5 * b2)
    u = (s2 - s1) * k
    su = math.sin(u)
    cu = math.cos(u)
    sinc = min(su / u, 1.0) if u != 0.0 else 1.0
    c = (s1 + s2) * sinc * mh
    return c * su, c * cu


def loop_run(design_mh: float, k: float, lo: float, span: float, grid: Grid, n: int, seed: int) -> tuple[bytearray, float]:
    """n samples one at a time into a bytearray grid; returns the grid and the seconds taken."""
    rnd = random.Random(seed)
    r = rnd.random
    sin, cos, floor = math.sin, math.cos, math.floor
    occ = bytearray(grid.size)
    inv = 1.0 / grid.cell
    ox = grid.lo[0] * inv
    oy = grid.lo[1] * inv
    nx = grid.shape[1]
    mh = design_mh
    t0 = time.perf_counter()
    for _ in range(n):
        b1 = lo + span * r()
        b2 = lo + span * r()
        s1 = sin(0.5 * b1)
        s2 = sin(0.5 * b2)
        u = (s2 - s1) * k
        su = sin(u)
        sinc = min(su / u, 1.0) if u != 0.0 else 1.0
        c = (s1 + s2) * sinc * mh
        x = c * su
        y = c * cos(u)
        occ[floor(y * inv - oy) * nx + int(x * inv - ox)] = 1
    return occ, time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=40_000_000, help="library samples per repeat")
    ap.add_argument("--loop-samples", type=int, default=400_000, help="pure-Python loop samples per repeat")
    ap.add_argument("--grid", type=float, default=0.5, help="cell size, mm")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--threads", type=int, default=default_threads())
    a = ap.parse_args()
    if a.samples < 1 or a.loop_samples < 1 or a.repeats < 1 or a.threads < 1 or not a.grid > 0:
        print("workspace bench: samples, loop-samples, repeats, threads and grid must be positive", file=sys.stderr)
        return 2

    design = load_design(None)
    mh, k = design.mh, 0.5 * design.mh / design.r_d

    # Same math: the loop's tip against the model's FK on the same angles.
    rng = np.random.default_rng(1)
    b = design.beta_min + (design.beta_max - design.beta_min) * rng.random((2, 1000))
    ref = fk(design, b[0], b[1])
    got = np.array([loop_tip(mh, k, float(p), float(q)) for p, q in zip(b[0], b[1])])
    err = float(max(np.abs(got[:, 0] - ref.x).max(), np.abs(got[:, 1] - ref.y).max()))
    if err > 1e-9:
        print(f"workspace bench: the loop disagrees with the model's FK by {err:g} mm", file=sys.stderr)
        return 1

    print(f"# cpus {os.cpu_count()} threads {a.threads} grid {a.grid} mm load {os.getloadavg()[0]:.2f}")
    # Alternate the two sides so that both see the same share of a busy machine.
    lib_rates: list[float] = []
    loop_rates: list[float] = []
    for i in range(a.repeats):
        run = montecarlo.planar(design, a.samples, a.grid, seed=i, threads=a.threads)
        lib_rates.append(run.samples / run.seconds)
        print(f"# library  {run.samples:>11,d} samples {run.seconds:7.3f} s  {lib_rates[-1] / 1e6:7.2f} M/s  "
              f"area {run.value:.1f} mm^2 (outline {run.reference:.1f})")
        occ, secs = loop_run(mh, k, design.beta_min, design.beta_max - design.beta_min, run.grid, a.loop_samples, i)
        loop_rates.append(a.loop_samples / secs)
        print(f"# loop     {a.loop_samples:>11,d} samples {secs:7.3f} s  {loop_rates[-1] / 1e6:7.3f} M/s  "
              f"occupied {sum(occ):,d} cells")
    # The loop's cells must be a subset of the library's full run: same map, same grid.
    loop_cells = np.frombuffer(bytes(occ), dtype=np.uint8)
    outside = int(np.count_nonzero(loop_cells & ~run.occ.astype(bool).view(np.uint8)))
    print(f"# loop cells the library never hit: {outside}")
    best_lib, best_loop = max(lib_rates), max(loop_rates)
    print(f"workspace_loop_samples_per_s {best_loop:.0f} samples/s")
    print(f"workspace_samples_per_s {best_lib:.0f} samples/s")
    print(f"workspace_speedup_vs_loop {best_lib / best_loop:.1f} x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
