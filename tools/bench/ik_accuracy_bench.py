"""IK accuracy bench: the firmware core's fixed-point kin_ik against float64 reference vectors.

The targets and expected angles come from the host's one generator, ``python -m miura.refvectors``
(every pose of the default design's folding box that it emits: a grid with both ends, uniform
random poses, the straight diagonal and poses within 1e-6 / 1e-9 rad of it, each folding limit and
corner at 0, +-0.5 and +-2 boundary tolerances, a plane grid and special targets). The fixed-point
side is tools/bench/ik_accuracy_run.cpp, built here with g++ against firmware/lib/miura_core. The
tip error evaluates the host's float64 FK (miura.model.kinematics.fk) at the firmware's angles,
so the bench holds no copy of the model.

Both sides evaluate the packaged default design (designs/gripper.toml) as the controller holds
it: the host rounds every design to Q16.16 mm / Q3.28 rad when it loads it (miura.model.quantize),
and the firmware gets the same integers (model_constants_gen.h; passed explicitly to the runner
here). So the figures are the fixed-point arithmetic's own error, and the two sides must agree
about reachability on every case, the boundary probes included (ik_reachability_disagreements).

Prints `name value unit` lines; the last is ik_max_beta_error_deg. Goals: >= 100000 points,
0 reachability disagreements (ik and fk cases), <= 0.001 deg, <= 0.001 mm.
Usage: tools/bench/ik_accuracy [--count N] [--keep DIR]
"""
from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from miura.model import quantize
from miura.model.design import Design, load_design
from miura.model.kinematics import fk, ik_array

ROOT = Path(__file__).resolve().parents[2]
CORE = ROOT / "firmware" / "lib" / "miura_core" / "src"
RUNNER_SRC = ROOT / "tools" / "bench" / "ik_accuracy_run.cpp"
Q16 = quantize.Q16_ONE
DEFAULT_COUNT = 120_000
GOAL_DEG = 1e-3
GOAL_MM = 1e-3


def build(out: Path) -> Path:
    exe = out / "ik_accuracy_run"
    cmd = ["g++", "-std=c++17", "-O2", "-Wall", "-Wextra", "-Werror", "-fno-exceptions", f"-I{CORE}",
           str(RUNNER_SRC), *sorted(str(p) for p in CORE.glob("*.cpp")), "-o", str(exe)]
    subprocess.run(cmd, check=True)
    return exe


def read_csv(path: Path) -> list[list[str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    return rows[1:]


def fixed_params(design: Design) -> list[int]:
    """The runner's design arguments: n, m, a0, b0, a1, b1 (Q16.16), beta_min, beta_max (Q3.28).

    The design is already rounded, so these are exact, and equal the generated header's."""
    c = design.crease
    return [c.n, c.m, *(quantize.q16_raw(v) for v in (c.a0, c.b0, c.a1, c.b1)),
            quantize.qang_raw(design.beta_min), quantize.qang_raw(design.beta_max)]


def run(exe: Path, work: Path, count: int) -> dict[str, float]:
    """Generates the vectors for the packaged default design, runs the firmware on them, prints the figures."""
    design = load_design()
    ref_path, res_path = work / "refvectors.csv", work / "results.csv"
    subprocess.run([sys.executable, "-m", "miura.refvectors", "--out", str(ref_path), "--count", str(count)], check=True)
    subprocess.run([str(exe), str(ref_path), str(res_path), *map(str, fixed_params(design))], check=True)
    ref, res = read_csv(ref_path), read_csv(res_path)
    if len(ref) != len(res):
        raise SystemExit(f"ik_accuracy: {len(ref)} cases but {len(res)} results")

    ik = [(r, q) for r, q in zip(ref, res) if r[0] == "ik"]
    ref_st = np.array([int(r[7]) for r, _ in ik])
    fw_st = np.array([int(q[2]) for _, q in ik])
    both = (ref_st == 0) & (fw_st == 0)
    x = np.array([float(r[1]) for r, _ in ik])[both]
    y = np.array([float(r[2]) for r, _ in ik])[both]
    rb = np.array([[float(r[3]), float(r[4])] for r, _ in ik])[both]
    qb = np.array([[float(q[5]), float(q[6])] for _, q in ik])[both]
    beta_err = np.abs(qb - rb).max(axis=1)
    # The tip the reference solution reaches: the target itself, except within the tolerance band
    # outside the folding range, where the reference clamps its angles onto the limit, as the
    # firmware does, and the target moves by up to tol * m h.
    ref_tip = fk(design, np.radians(rb[:, 0]), np.radians(rb[:, 1]))
    tip = fk(design, np.radians(qb[:, 0]), np.radians(qb[:, 1]))
    tip_err = np.hypot(tip.x - ref_tip.x, tip.y - ref_tip.y)
    clamp_shift = np.hypot(ref_tip.x - x, ref_tip.y - y)
    # The algorithm alone: the host's IK at the target rounded to Q16.16, as the firmware sees it.
    xr, yr = np.round(x * Q16) / Q16, np.round(y * Q16) / Q16
    h1, h2, _ = ik_array(design, xr, yr)
    algo_err = np.degrees(np.maximum(np.abs(np.radians(qb[:, 0]) - h1), np.abs(np.radians(qb[:, 1]) - h2)))
    tags = np.array([r[8] for r, _ in ik])[both]

    fkc = [(r, q) for r, q in zip(ref, res) if r[0] == "fk"]
    fk_ok = np.array([int(r[7]) == 0 for r, _ in fkc])
    fk_err = np.hypot(np.array([float(q[3]) - float(r[1]) for r, q in fkc]),
                      np.array([float(q[4]) - float(r[2]) for r, q in fkc]))[fk_ok]
    fk_status_diff = sum(int(r[7]) != int(q[2]) for r, q in fkc)

    disagree = (ref_st != fw_st)
    ik_tags = np.array([r[8] for r, _ in ik])
    probe = np.isin(ik_tags, ("limit", "corner"))
    for i in np.flatnonzero(disagree)[:5]:
        r = ik[i][0]
        sys.stderr.write(f"ik_accuracy: status differs: x={r[1]} y={r[2]} ref={r[7]} fw={fw_st[i]} tag={r[8]}\n")
    for tag in sorted(set(tags.tolist())):
        m = tags == tag
        print(f"ik_max_beta_error_deg[{tag}] {beta_err[m].max():.3e} deg")
    print(f"ik_status_disagree {int(disagree.sum())} count")
    print(f"ik_boundary_probes {int(probe.sum())} count")
    print(f"ik_boundary_probe_disagree {int((disagree & probe).sum())} count")
    print(f"fk_points {fk_err.size} count")
    print(f"fk_status_disagree {fk_status_diff} count")
    print(f"fk_max_error_mm {fk_err.max():.3e} mm")
    print(f"ik_max_beta_error_rounded_target_deg {np.nanmax(algo_err):.3e} deg")
    print(f"ik_max_clamp_tip_shift_mm {clamp_shift.max():.3e} mm")
    print(f"ik_points {int(both.sum())} count")
    print(f"ik_max_tip_error_mm {tip_err.max():.3e} mm")
    disagreements = int(disagree.sum()) + fk_status_diff
    print(f"ik_reachability_disagreements {disagreements} count")
    return {"beta": float(beta_err.max()), "tip": float(tip_err.max()), "points": float(both.sum()),
            "disagree": float(disagreements)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=DEFAULT_COUNT, help="random poses (default %(default)s)")
    ap.add_argument("--keep", type=Path, help="keep the vector and result files in this folder")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        work = args.keep or Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        exe = build(work)
        got = run(exe, work, args.count)
    ok = got["beta"] <= GOAL_DEG and got["tip"] <= GOAL_MM and got["points"] >= 100_000 and got["disagree"] == 0
    sys.stderr.write(f"ik_accuracy: goals (>= 100000 points, 0 disagreements, <= {GOAL_DEG} deg, <= {GOAL_MM} mm) "
                     f"{'met' if ok else 'NOT met'}\n")
    print(f"ik_max_beta_error_deg {got['beta']:.3e} deg")
    return 0


if __name__ == "__main__":
    sys.exit(main())
