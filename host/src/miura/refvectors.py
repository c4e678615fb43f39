"""THE generator of float64 reference vectors for the firmware's accuracy tests and benchmark.

    python -m miura.refvectors --out FILE [--count N] [--seed S] [--grid G] [--plane P] [--design F] [--json]
    python -m miura.refvectors --firmware-sample [--check]

The second form writes (or, with --check, exits 1 when it is stale) the small sample that the
firmware's test_kinematics suite checks the fixed-point IK/FK against:
firmware/test/test_kinematics/refvectors_sample.h, the CSV below for the packaged default design
with the parameters of FIRMWARE_SAMPLE, inside a C++ raw string literal.

Format (stable; bump FORMAT_VERSION and say so here if it ever changes): a CSV file, comma
separated, no quoting, "\\n" line ends. The first line is the header

    case,x_mm,y_mm,beta1_deg,beta2_deg,theta_deg,s_mm,status,tag

and every other line is one case. Reals are printed with 17 significant digits (``%.17g``), so
that strtod reads back the exact double; "nan" marks a value that does not exist.

- case = ik: the inputs are x_mm, y_mm; the expected outputs are beta1_deg, beta2_deg (nan when
  status != 0), theta_deg = 2 atan2(x, y) and s_mm = c (Theta/2)/sin(Theta/2), the IK's own arc
  parameters (nan unless status is 0 or a beta limit).
- case = fk: the inputs are beta1_deg, beta2_deg; the expected outputs are x_mm, y_mm, theta_deg,
  s_mm. status is 0 when both angles are inside the folding range widened by the boundary
  tolerance, else the beta limit they cross (8..11), and then the x, y, theta, s are those of the
  raw formulas at the given angles. Angles within the tolerance outside the range are clamped onto
  the limit before FK, as the host and the protocol do.
- status: the integer IkStatus code (0 ok, 1 origin, 2 behind_base, 3 theta_max, 4 s1_below_0,
  5 s1_above_1, 6 s2_below_0, 7 s2_above_1, 8 beta1_below_min, 9 beta1_above_max,
  10 beta2_below_min, 11 beta2_above_max).
- tag: where the case comes from: grid (a regular grid over the folding box, both ends included,
  --grid points per axis),
  random (uniform over the box, --count of them, --seed), diagonal (beta1 = beta2 exactly),
  near_diagonal (beta2 - beta1 = +-1e-6 and +-1e-9 rad: Theta near 0), limit (each folding limit
  exactly, and 0.5 and 2 tolerances inside and outside it), corner (the four corners of the box and
  their tolerance neighbours), plane (targets on a grid over the plane around the workspace, mostly
  unreachable, --plane points per axis), special (one target per IkStatus limit).

Every pose of grid, random, diagonal, near_diagonal, limit and corner appears twice: as an fk case
at its angles and as an ik case at its FK tip. Angles are chosen in degrees and the model is
evaluated at exactly radians(the printed degrees), so that a reader that parses the file sees the
same inputs as the generator.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import numpy.typing as npt
from tqdm import tqdm

from miura.codegen import repo_root as repo_root  # the tests and tools reach it as refvectors.repo_root
from miura.codegen import write_or_check
from miura.constants import BOUNDARY_TOL_DEG
from miura.model.design import Design, DesignError, load_design
from miura.model.kinematics import IkStatus, beta_status, fk, ik_array, ik_solve

FORMAT_VERSION = 1
COLUMNS = ("case", "x_mm", "y_mm", "beta1_deg", "beta2_deg", "theta_deg", "s_mm", "status", "tag")
HEADER = ",".join(COLUMNS)
DEFAULT_COUNT = 4000
DEFAULT_SEED = 20240607
GRID_POINTS = 41  # per axis of the folding box
PLANE_POINTS = 61  # per axis of the plane grid
NEAR_DIAGONAL_RAD = (1e-6, -1e-6, 1e-9, -1e-9)
PROGRESS_MIN_ROWS = 100_000
LIMIT_OTHERS = 9  # angles of the other side at each folding-limit probe
# The firmware test's sample: every kind of case, boundary probes in full, few grid points.
FIRMWARE_SAMPLE_REL = Path("firmware/test/test_kinematics/refvectors_sample.h")
FIRMWARE_SAMPLE = {"count": 40, "seed": DEFAULT_SEED, "grid": 5, "plane": 11}
# How far a sample's real may be from what this machine computes (see csv_drift).
SAMPLE_ULPS = 16
# Offsets from a limit in tolerances, positive = outward.
LIMIT_STEPS = (0.0, 0.5, 2.0, -0.5, -2.0)

FloatArray = npt.NDArray[np.float64]


@dataclass
class Poses:
    """Folding-angle poses in degrees with their tags."""

    b1: list[FloatArray]
    b2: list[FloatArray]
    tags: list[str]

    def add(self, b1: FloatArray, b2: FloatArray, tag: str) -> None:
        b1, b2 = np.broadcast_arrays(np.asarray(b1, dtype=np.float64), np.asarray(b2, dtype=np.float64))
        self.b1.append(b1.ravel())
        self.b2.append(b2.ravel())
        self.tags.extend([tag] * b1.size)


def _poses(design: Design, count: int, seed: int, grid: int) -> Poses:
    lo, hi = math.degrees(design.beta_min), math.degrees(design.beta_max)
    p = Poses([], [], [])
    g = np.linspace(lo, hi, grid)
    g1, g2 = np.meshgrid(g, g)
    p.add(g1, g2, "grid")
    rng = np.random.default_rng(seed)
    p.add(rng.uniform(lo, hi, count), rng.uniform(lo, hi, count), "random")
    diag = np.linspace(lo, hi, 2 * grid - 1)
    p.add(diag, diag, "diagonal")
    for off in NEAR_DIAGONAL_RAD:
        inner = diag[1:-1]
        p.add(inner, inner + math.degrees(off), "near_diagonal")
    others = np.linspace(lo, hi, LIMIT_OTHERS)
    for limit, outward in ((lo, -1.0), (hi, 1.0)):
        for step in LIMIT_STEPS:
            b = np.full_like(others, limit + outward * step * BOUNDARY_TOL_DEG)
            p.add(b, others, "limit")
            p.add(others, b, "limit")
    for c1 in (lo, hi):
        for c2 in (lo, hi):
            for step in LIMIT_STEPS:
                d1 = c1 + (-1.0 if c1 == lo else 1.0) * step * BOUNDARY_TOL_DEG
                d2 = c2 + (-1.0 if c2 == lo else 1.0) * step * BOUNDARY_TOL_DEG
                p.add(np.array([d1]), np.array([d2]), "corner")
    return p


def _special_targets(design: Design) -> tuple[FloatArray, FloatArray]:
    """One target per IkStatus limit, and the protocol's length extremes."""
    u45, u30 = math.radians(45.0), math.radians(30.0)
    c30 = (2 * design.mh - 20.0) * math.sin(u30) / u30
    far = 10000.0
    pts = [
        (0.0, 0.0), (0.0, -5.0), (0.0, -far), (-100.0, -10.0), (far, far), (-far, 0.0),
        (30 * math.sin(u45), 30 * math.cos(u45)), (0.0, 2.5 * design.mh),
        (-30 * math.sin(u45), 30 * math.cos(u45)), (c30 * math.sin(u30), c30 * math.cos(u30)),
        (0.0, 0.5 * design.tube_length(design.beta_min)), (0.0, 1.9 * design.mh),
    ]  # fmt: skip
    arr = np.array(pts)
    return arr[:, 0], arr[:, 1]


def _fmt(v: float) -> str:
    return "nan" if math.isnan(v) else format(v, ".17g")


def _rows(case: str, cols: list[FloatArray], status: npt.NDArray[np.int8], tags: list[str]) -> list[str]:
    out = []
    table = np.column_stack(cols).tolist()
    codes = status.tolist()
    # Formatting is the slow part (~8 us a case): show progress for large --count.
    for vals, code, tag in tqdm(
        zip(table, codes, tags, strict=True),
        total=len(tags),
        desc=f"{case} cases",
        unit="case",
        disable=len(tags) < PROGRESS_MIN_ROWS,
    ):
        out.append(f"{case},{','.join(_fmt(v) for v in vals)},{code},{tag}")
    return out


def generate(
    design: Design,
    count: int = DEFAULT_COUNT,
    seed: int = DEFAULT_SEED,
    grid: int = GRID_POINTS,
    plane: int = PLANE_POINTS,
) -> list[str]:
    """All lines of the file, header first."""
    p = _poses(design, count, seed, grid)
    b1_deg, b2_deg = np.concatenate(p.b1), np.concatenate(p.b2)
    b1, b2 = np.radians(b1_deg), np.radians(b2_deg)
    status = beta_status(design, b1, b2)
    ok = status == 0
    c1 = np.where(ok, np.clip(b1, design.beta_min, design.beta_max), b1)
    c2 = np.where(ok, np.clip(b2, design.beta_min, design.beta_max), b2)
    tip = fk(design, c1, c2)
    lines = [HEADER]
    lines += _rows("fk", [tip.x, tip.y, b1_deg, b2_deg, np.degrees(tip.theta), tip.s], status, p.tags)

    # IK at the FK tips of the same poses (of the raw angles, so that outside poses stay outside).
    raw = fk(design, b1, b2)
    tags = list(p.tags)
    xs, ys = [raw.x], [raw.y]
    px, py = np.meshgrid(np.linspace(-1.1, 1.1, plane) * 2 * design.mh, np.linspace(-0.5, 1.1, plane) * 2 * design.mh)
    xs.append(px.ravel())
    ys.append(py.ravel())
    tags += ["plane"] * px.size
    sx, sy = _special_targets(design)
    xs.append(sx)
    ys.append(sy)
    tags += ["special"] * sx.size
    x, y = np.concatenate(xs), np.concatenate(ys)
    r1, r2, ik_status = ik_array(design, x, y)
    sol = ik_solve(design, x, y)
    arc_ok = (ik_status == 0) | (ik_status >= IkStatus.beta1_below_min)
    theta = np.where(arc_ok, np.degrees(sol.theta), np.nan)
    s = np.where(arc_ok, sol.s, np.nan)
    lines += _rows("ik", [x, y, np.degrees(r1), np.degrees(r2), theta, s], ik_status, tags)
    return lines


def _cross_check(design: Design, lines: list[str]) -> None:
    """The ik cases of ok rows must round-trip through FK: a cheap guard against a broken model."""
    rows = [ln.split(",") for ln in lines[1:] if ln.startswith("ik,") and ln.split(",")[7] == "0"]
    x = np.array([float(r[1]) for r in rows])
    y = np.array([float(r[2]) for r in rows])
    b1 = np.radians([float(r[3]) for r in rows])
    b2 = np.radians([float(r[4]) for r in rows])
    back = fk(design, b1, b2)
    err = float(np.max(np.hypot(back.x - x, back.y - y)))
    # Clamping within the tolerance moves the tip by up to ~tol * m h; allow a little more.
    limit = 2.0 * math.radians(BOUNDARY_TOL_DEG) * design.mh
    if err > limit:
        raise AssertionError(f"reference vectors fail their own FK(IK) check: {err} mm > {limit} mm")


def firmware_sample(design: Design | None = None) -> str:
    """The text of FIRMWARE_SAMPLE_REL: the sample's CSV inside a C++ raw string literal."""
    design = design or load_design()
    lines = generate(design, **FIRMWARE_SAMPLE)
    _cross_check(design, lines)
    args = " ".join(f"--{k} {v}" for k, v in FIRMWARE_SAMPLE.items())
    head = [
        "/* GENERATED by `python -m miura.refvectors --firmware-sample` (host/src/miura/refvectors.py,",
        f" * format {FORMAT_VERSION}) for the packaged default design {design.name!r}, {args}.",
        " * Do not edit: regenerate; the host test test_refvectors.py fails while this file is stale.",
        f" * {len(lines) - 1} cases: the CSV format documented in refvectors.py, one case a line. */",
        "#ifndef MIURA_REFVECTORS_SAMPLE_H",
        "#define MIURA_REFVECTORS_SAMPLE_H",
        "",
        "static const char kRefVectorsCsv[] = R\"csv(" + lines[0],
    ]
    return "\n".join([*head, *lines[1:], ')csv";', "", "#endif /* MIURA_REFVECTORS_SAMPLE_H */", ""])


def sample_csv(text: str) -> list[str]:
    """The CSV lines inside a firmware sample's raw string literal."""
    return text.split('R"csv(', 1)[1].split(')csv"', 1)[0].splitlines()


def csv_drift(committed: list[str], generated: list[str]) -> list[str]:
    """Where two sample CSVs differ by more than the last bits of a real: one message a line.

    numpy's vectorized tan and arctan2 are not correctly rounded, and which SIMD kernel runs
    depends on the CPU and the numpy release: the same model printed with %.17g differs in its
    last bits between machines (4 ulp seen between two x86-64 machines). Cases, statuses, tags and
    NaNs must match exactly; a real may move SAMPLE_ULPS ulp, 10 orders below the firmware's own
    tolerance, so that a sample goes stale only when the model or the cases change."""
    out: list[str] = []
    if len(committed) != len(generated):
        out.append(f"{len(committed)} lines committed, {len(generated)} generated")
    for n, (a, b) in enumerate(zip(committed, generated, strict=False), start=1):
        fa, fb = a.split(","), b.split(",")
        if n == 1 or len(fa) != len(COLUMNS) or len(fb) != len(COLUMNS):
            if a != b:
                out.append(f"line {n}: {a!r} != {b!r}")
            continue
        if (fa[0], fa[7], fa[8]) != (fb[0], fb[7], fb[8]):
            out.append(f"line {n}: case/status/tag {a!r} != {b!r}")
            continue
        for col, u, v in zip(COLUMNS[1:7], fa[1:7], fb[1:7], strict=True):
            x, y = float(u), float(v)
            if math.isnan(x) and math.isnan(y):
                continue
            if not abs(x - y) <= SAMPLE_ULPS * math.ulp(max(abs(x), abs(y))):
                out.append(f"line {n}: {col} {u} != {v}")
    return out


def _firmware_sample_main(check: bool) -> int:
    out = repo_root() / FIRMWARE_SAMPLE_REL
    cmd = "python -m miura.refvectors --firmware-sample"
    text = firmware_sample()
    if not check or not out.exists():
        return write_or_check(out, text, check, "refvectors", cmd, context=0, limit=20)
    drift = csv_drift(sample_csv(out.read_text(encoding="utf-8")), sample_csv(text))
    if drift:
        sys.stderr.write("\n".join(drift[:20]) + "\n")
        sys.stderr.write(f"refvectors: {out} is stale; run `{cmd}`\n")
        return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m miura.refvectors", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, help="CSV file to write ('-' for stdout); required without --firmware-sample")
    ap.add_argument("--count", type=int, default=DEFAULT_COUNT, help=f"random poses in the folding box (default {DEFAULT_COUNT})")
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED, help="seed of the random poses")
    ap.add_argument("--grid", type=int, default=GRID_POINTS, help=f"grid points per axis of the folding box (default {GRID_POINTS})")
    ap.add_argument("--plane", type=int, default=PLANE_POINTS, help=f"points per axis of the plane grid (default {PLANE_POINTS})")
    ap.add_argument("--firmware-sample", action="store_true", help=f"write {FIRMWARE_SAMPLE_REL} (the firmware test's sample)")
    ap.add_argument("--check", action="store_true", help="with --firmware-sample: exit 1 if the committed sample is stale")
    ap.add_argument("--design", metavar="FILE", help="design TOML (default: the packaged gripper design)")
    ap.add_argument("--json", action="store_true", help="print a JSON summary of what was written")
    args = ap.parse_args(argv)
    if args.firmware_sample:
        return _firmware_sample_main(args.check)
    if args.check:
        ap.error("--check needs --firmware-sample")
    if args.out is None:
        ap.error("--out is required")
    if args.count < 0:
        ap.error("--count must be >= 0")
    if args.grid < 2 or args.plane < 2:
        ap.error("--grid and --plane must be >= 2")
    try:
        design = load_design(args.design)
    except (DesignError, OSError) as exc:
        sys.stderr.write(f"refvectors: {exc}\n")
        return 2
    lines = generate(design, args.count, args.seed, args.grid, args.plane)
    _cross_check(design, lines)
    text = "\n".join(lines) + "\n"
    if str(args.out) == "-":
        sys.stdout.write(text)
    else:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text, encoding="utf-8")
    counts: dict[str, int] = {}
    for ln in lines[1:]:
        key = ln.split(",", 1)[0]
        counts[key] = counts.get(key, 0) + 1
    summary = {"out": str(args.out), "design": design.name, "format": FORMAT_VERSION, "cases": counts}
    if args.json:
        sys.stdout.write(json.dumps(summary) + "\n")
    elif str(args.out) != "-":
        sys.stderr.write(f"refvectors: wrote {sum(counts.values())} cases ({counts}) to {args.out}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
