"""The calibration loop end to end on a seeded simulated rig (miura.calibration.sim_proof).

Prints every fitted parameter with its standard error, the plant's true value in the fit's terms
and the distance in standard errors, the fit's residuals, the validation's RMS tip error before
and after the push, writes the before/after figure, and ends with the headline

    calibration_error_ratio R 1

Goals: R <= 0.5 and every fitted parameter within 3 standard errors of the truth; the exit code
is 1 when either is missed.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "host" / "src"))

from miura.calibration import params, sim_proof  # noqa: E402
from miura.calibration.plots import error_figure  # noqa: E402

GOAL_RATIO = 0.5
GOAL_SIGMAS = 3.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1, help="seed of the rig's perturbation and noise (default 1)")
    ap.add_argument("--poses", type=int, default=40, help="calibration sweep poses (default 40)")
    ap.add_argument("--validation", type=int, default=30, help="fresh validation poses (default 30)")
    ap.add_argument("--params", default=sim_proof.PARAMS, help=f"parameters to fit (default {sim_proof.PARAMS})")
    ap.add_argument("--plot", type=Path, default=ROOT / "build" / "bench" / "calibration.png", help="figure (PNG)")
    ap.add_argument("--json", action="store_true", help="a JSON line before the headline")
    args = ap.parse_args()

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        p = sim_proof.run(Path(tmp) / "runs.sqlite", seed=args.seed, sweep_poses=args.poses,
                          validation_poses=args.validation, plist=args.params, progress=sys.stderr.isatty())
    elapsed = time.perf_counter() - t0
    f = p.fit
    print(f"rig: {p.design.name} built as seed {args.seed}: m*h {p.truth.mh:.4f} mm (design {p.design.mh:.4f}), "
          f"r_d {p.truth.r_d:.4f} mm (design {p.design.r_d:.4f}), zeros "
          f"{', '.join(f'{z:+.3f}' for z in p.truth.zero_deg)} deg, stretch {p.truth.stretch:g} mm/rad")
    print(f"fit: {f.samples} samples of sweep run {p.sweep_run}, {len(f.names)} parameters, condition {f.condition:.3g}")
    print(f"  {'param':<10} {'fitted':>12} {'se':>9} {'truth':>12} {'z':>6}")
    for n, v, s, t, z in zip(f.names, f.value, f.se, p.truth_values, p.z):
        print(f"  {n:<10} {v:12.5f} {s:9.5f} {t:12.5f} {z:+6.2f}  {params.unit(n)}")
    print(f"fit residuals: RMS {f.before['rms_mm']:.3f} -> {f.after['rms_mm']:.3f} mm, "
          f"max {f.before['max_mm']:.3f} -> {f.after['max_mm']:.3f} mm")
    print(f"validation: runs {p.before.run} and {p.after.run}, {len(p.before.target)} fresh poses through the "
          f"controller's IK: RMS tip error {p.before.rms:.3f} mm (design) -> {p.after.rms:.3f} mm (calibrated)")
    args.plot.parent.mkdir(parents=True, exist_ok=True)
    error_figure((p.before.target, p.before.measured), (p.after.target, p.after.measured), args.plot,
                 f"{p.design.name}: validation before and after calibration (seed {args.seed})")
    print(f"figure: {args.plot}  ({elapsed:.1f} s)")
    worst = float(max(abs(p.z)))
    ok = p.ratio <= GOAL_RATIO and worst < GOAL_SIGMAS
    if args.json:
        print(json.dumps({"seed": args.seed, "ratio": p.ratio, "rms_before_mm": p.before.rms,
                          "rms_after_mm": p.after.rms, "max_abs_z": worst, "fit": f.as_dict(),
                          "truth": dict(zip(f.names, map(float, p.truth_values))), "seconds": elapsed}))
    print(f"goals: ratio <= {GOAL_RATIO}: {'met' if p.ratio <= GOAL_RATIO else 'MISSED'}; "
          f"max |z| {worst:.2f} < {GOAL_SIGMAS:g}: {'met' if worst < GOAL_SIGMAS else 'MISSED'}")
    print(f"calibration_error_ratio {p.ratio:.4f} 1")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
