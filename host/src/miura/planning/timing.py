"""Time scaling of joint-space waypoints under per-joint velocity and acceleration limits.

The waypoints q[0..N-1] (N x J, any joint coordinates: folding angles, tendon lengths, or both
stacked) are fixed; only the durations tau[k] of the N-1 segments between them are chosen. The
limits are stated on the finite differences a host and a test can check:

    v[k]   = (q[k+1] - q[k]) / tau[k]                          segment velocity
    acc[k] = (v[k] - v[k-1]) / ((tau[k-1] + tau[k]) / 2)       at waypoint k, 1 <= k <= N-2
    acc[0] = v[0] / (tau[0] / 2),  acc[N-1] = -v[N-2] / (tau[N-2] / 2)   (start and end at rest)

|v| <= vmax and |acc| <= amax per joint. The start and end terms are what a constant acceleration
from rest over the first segment gives, so the motion starts and ends at rest.

Why this shape: the junction constraint |d/tau - v'| <= (amax/2)(tau + tau') between a segment
(displacement d, duration tau) and a fixed neighbour (velocity v', duration tau'), multiplied by
tau > 0, is the pair of quadratics

    (amax/2) tau^2 + ((amax/2) tau' + v') tau - d >= 0
    (amax/2) tau^2 + ((amax/2) tau' - v') tau + d >= 0

so the smallest feasible tau above a lower bound is that bound or one of their roots: no
iteration inside a junction, no tuning.

Durations start at the bounds that hold whatever the neighbours do (velocity; start and end at
rest) and only ever grow. Sweeps, alternately forward and backward, lengthen each violated
junction by the cheapest (in added time) of: the first segment alone, the second alone (both
exact, from the roots above), or the best pair. For a fixed ratio r of the pair's durations the
smallest common scale has a closed form, and r is searched; a pair is needed where the
joint-space direction turns and both segments must slow down together (the discrete centripetal
limit). A forward sweep settles an acceleration ramp, a backward one a braking ramp; two or three
sweeps suffice on smooth paths. A final uniform stretch guarantees the limits even if the sweeps
stop early. This is the discrete counterpart of the forward-backward integration of time-optimal
path parameterization: on a 180 deg arc of the bench it gives 2.0827 s at 200, 1000 and 5000
samples (45 deg/s, 90 deg/s^2), the same as a continuous phase-plane integration.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]

# Constraints are checked with this relative slack: the roots satisfy them with equality, up to
# a few ulps of rounding.
REL_TOL = 1e-9
# A segment that moves no joint (repeated waypoint) still gets a positive duration, so that the
# velocities of its neighbours stay defined.
MIN_TAU_S = 1e-9
# An acceleration ramp settles in one sweep and a braking ramp in the next; more are needed only
# where joint directions turn sharply between waypoints.
MAX_SWEEPS = 64
# Ratio samples, then golden-section steps, when searching the best lengthening of a junction's pair.
PAIR_GRID = 32
PAIR_REFINE = 24


class TimingError(ValueError):
    """Invalid waypoints or limits."""


def _feasible(tau: float, d: Sequence[float], v_prev: Sequence[float], tau_prev: float, amax: Sequence[float]) -> bool:
    for dj, vj, aj in zip(d, v_prev, amax):
        lhs = abs(dj / tau - vj)
        rhs = 0.5 * aj * (tau + tau_prev)
        if lhs > rhs * (1.0 + REL_TOL) + 1e-300:
            return False
    return True


def _positive_roots(a: float, b: float, c: float) -> list[float]:
    """Real positive roots of a t^2 + b t + c (a > 0), computed without cancellation."""
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return []
    sq = math.sqrt(disc)
    q = -0.5 * (b + math.copysign(sq, b))
    roots = [q / a]
    if q != 0.0:
        roots.append(c / q)
    return [r for r in roots if r > 0.0]


def smallest_feasible_tau(
    lower: float, d: Sequence[float], v_prev: Sequence[float], tau_prev: float, amax: Sequence[float]
) -> float:
    """Smallest tau >= lower meeting the junction constraint against a fixed neighbour.

    A neighbour at rest is v_prev = 0, tau_prev = 0 (then tau >= sqrt(2|d|/amax)).
    """
    lower = max(lower, MIN_TAU_S)
    candidates = [lower]
    for dj, vj, aj in zip(d, v_prev, amax):
        half = 0.5 * aj
        candidates += _positive_roots(half, half * tau_prev + vj, -dj)
        candidates += _positive_roots(half, half * tau_prev - vj, dj)
    for tau in sorted(c for c in candidates if c >= lower):
        if _feasible(tau, d, v_prev, tau_prev, amax):
            return tau
    # Unreachable in exact arithmetic (every constraint holds for large tau); rounding at a root
    # can reject it, so step just past the largest candidate, where all of them hold.
    tau = max(candidates) * (1.0 + 1e-6)
    while not _feasible(tau, d, v_prev, tau_prev, amax):
        tau *= 2.0
    return tau


def _check(q: FloatArray, vmax: FloatArray, amax: FloatArray) -> None:
    if q.ndim != 2 or q.shape[0] < 1:
        raise TimingError(f"waypoints must be an (N, J) array with N >= 1, got shape {q.shape}")
    if not np.all(np.isfinite(q)):
        raise TimingError("waypoints must be finite")
    for name, lim in (("vmax", vmax), ("amax", amax)):
        if lim.shape != (q.shape[1],):
            raise TimingError(f"{name} needs one limit per joint ({q.shape[1]}), got shape {lim.shape}")
        if not np.all(np.isfinite(lim) & (lim > 0.0)):
            raise TimingError(f"{name} must be positive and finite, got {lim.tolist()}")


def _lower_bounds(d: FloatArray, vmax: FloatArray, amax: FloatArray) -> list[float]:
    """Per-segment bounds that hold whatever the neighbours do: velocity, start and end at rest."""
    lower = np.maximum(np.max(np.abs(d) / vmax, axis=1), MIN_TAU_S)
    rest_bound = np.sqrt(2.0 * np.max(np.abs(d) / amax, axis=1))
    lower[0] = max(lower[0], rest_bound[0])
    lower[-1] = max(lower[-1], rest_bound[-1])
    return [float(t) for t in lower]


def _junction_ok(k: int, tau: list[float], dl: list[list[float]], al: list[float]) -> bool:
    v_next = [x / tau[k + 1] for x in dl[k + 1]]
    return _feasible(tau[k], dl[k], v_next, tau[k + 1], al)


def _pair_scale(r: FloatArray, t0: float, t1: float, d0: FloatArray, d1: FloatArray, amax: FloatArray) -> FloatArray:
    """Smallest lam per ratio r making (lam t0, lam r t0) feasible and no shorter than (t0, t1).

    With tau = (lam t0, lam r t0) the velocity jump is (d0 - d1/r)/(lam t0) and the span
    lam t0 (1 + r)/2, so the junction holds exactly when
    lam^2 >= 2 |d0 - d1/r| / (amax t0^2 (1 + r)) for every joint.
    """
    need = 2.0 * np.abs(d0[None, :] - d1[None, :] / r[:, None]) / (amax[None, :] * t0 * t0 * (1.0 + r[:, None]))
    lam = np.sqrt(np.max(need, axis=1)) * (1.0 + 2.0 * REL_TOL)
    return np.asarray(np.maximum(np.maximum(lam, 1.0), t1 / (r * t0)), dtype=np.float64)


def _pair_cost(r: float, t0: float, t1: float, d0: list[float], d1: list[float], amax: list[float]) -> tuple[float, float]:
    """(total duration, lam) of ratio r: the scalar form of _pair_scale, for the refinement."""
    need = max(2.0 * abs(a - b / r) / (aj * t0 * t0 * (1.0 + r)) for a, b, aj in zip(d0, d1, amax))
    lam = max(math.sqrt(need) * (1.0 + 2.0 * REL_TOL), 1.0, t1 / (r * t0))
    return (1.0 + r) * lam * t0, lam


def _best_pair(t0: float, t1: float, d0: list[float], d1: list[float], amax: list[float]) -> tuple[float, float]:
    """Feasible (tau0, tau1) >= (t0, t1) of least total duration, searched over their ratio."""
    ratios = [t1 / t0] + [b / a for a, b in zip(d0, d1) if a * b > 0.0]
    lo, hi = math.log(min(ratios) / 4.0), math.log(max(ratios) * 4.0)
    r = np.exp(np.linspace(lo, hi, PAIR_GRID))
    cost = (1.0 + r) * _pair_scale(r, t0, t1, np.asarray(d0), np.asarray(d1), np.asarray(amax))
    k = int(np.argmin(cost))
    # Golden-section refinement inside the grid cells around the best sample.
    a, b = math.log(float(r[max(k - 1, 0)])), math.log(float(r[min(k + 1, PAIR_GRID - 1)]))
    g = (math.sqrt(5.0) - 1.0) / 2.0
    c, e = b - g * (b - a), a + g * (b - a)
    fc, fe = _pair_cost(math.exp(c), t0, t1, d0, d1, amax)[0], _pair_cost(math.exp(e), t0, t1, d0, d1, amax)[0]
    for _ in range(PAIR_REFINE):
        if fc <= fe:
            b, e, fe = e, c, fc
            c = b - g * (b - a)
            fc = _pair_cost(math.exp(c), t0, t1, d0, d1, amax)[0]
        else:
            a, c, fc = c, e, fe
            e = a + g * (b - a)
            fe = _pair_cost(math.exp(e), t0, t1, d0, d1, amax)[0]
    best_r = min((float(r[k]), math.exp(c), math.exp(e)), key=lambda x: _pair_cost(x, t0, t1, d0, d1, amax)[0])
    lam = _pair_cost(best_r, t0, t1, d0, d1, amax)[1]
    return lam * t0, lam * best_r * t0


def _relax(k: int, tau: list[float], dl: list[list[float]], al: list[float]) -> None:
    """Make junction (k, k+1) feasible by the cheapest lengthening of its two segments.

    Candidates: either segment alone (exact, from the roots), and the best pair found by
    searching their ratio (needed where the joint-space direction turns and both must slow
    down together, the discrete centripetal limit). Lengthening one segment alone can always
    succeed through its far branch, a long crawling segment; comparing the added time keeps
    such fixes for where nothing cheaper exists.
    """
    v_next = [x / tau[k + 1] for x in dl[k + 1]]
    v_this = [x / tau[k] for x in dl[k]]
    options = [
        (smallest_feasible_tau(tau[k], dl[k], v_next, tau[k + 1], al), tau[k + 1]),
        (tau[k], smallest_feasible_tau(tau[k + 1], dl[k + 1], v_this, tau[k], al)),
        _best_pair(tau[k], tau[k + 1], dl[k], dl[k + 1], al),
    ]
    tau[k], tau[k + 1] = min(options, key=lambda o: o[0] + o[1])


def _uniform_margin(q: FloatArray, tau: FloatArray, vmax: FloatArray, amax: FloatArray) -> float:
    """Factor >= 1 by which stretching every duration meets every limit (v ~ 1/c, acc ~ 1/c^2)."""
    v_ratio = np.max(np.abs(segment_velocities(q, tau)) / vmax, initial=0.0)
    a_ratio = np.max(np.abs(waypoint_accelerations(q, tau)) / amax, initial=0.0)
    return max(1.0, float(v_ratio), math.sqrt(float(a_ratio)))


def time_scale(q: npt.ArrayLike, vmax: npt.ArrayLike, amax: npt.ArrayLike) -> FloatArray:
    """Durations tau (N-1,) of the segments between waypoints q (N, J); see the module docstring."""
    qa = np.asarray(q, dtype=np.float64)
    va = np.asarray(vmax, dtype=np.float64)
    aa = np.asarray(amax, dtype=np.float64)
    _check(qa, va, aa)
    d = np.diff(qa, axis=0)
    count = d.shape[0]
    if count == 0:
        return np.zeros(0)
    tau = _lower_bounds(d, va, aa)
    dl = d.tolist()
    al = aa.tolist()
    forward = list(range(count - 1))
    for sweep in range(MAX_SWEEPS):
        changed = False
        for k in forward if sweep % 2 == 0 else reversed(forward):
            if not _junction_ok(k, tau, dl, al):
                _relax(k, tau, dl, al)
                changed = True
        if not changed:
            break
    out: FloatArray = np.asarray(tau, dtype=np.float64)
    # Durations only grow, so the sweeps converge, but not always within MAX_SWEEPS; a uniform
    # stretch then settles what is left, so the result always meets the limits.
    stretched: FloatArray = out * _uniform_margin(qa, out, va, aa)
    return stretched


def segment_velocities(q: FloatArray, tau: FloatArray) -> FloatArray:
    """v (N-1, J): the finite-difference velocity of each segment."""
    return np.diff(q, axis=0) / tau[:, None]


def waypoint_accelerations(q: FloatArray, tau: FloatArray) -> FloatArray:
    """acc (N, J) at each waypoint, from rest before the first and to rest after the last."""
    v = segment_velocities(q, tau)
    zeros = np.zeros((1, q.shape[1]))
    vv = np.vstack([zeros, v, zeros])
    tt = np.concatenate([[0.0], tau, [0.0]])
    span = 0.5 * (tt[:-1] + tt[1:])
    with np.errstate(invalid="ignore", divide="ignore"):
        acc = np.diff(vv, axis=0) / span[:, None]
    return np.where(span[:, None] > 0.0, acc, 0.0)
