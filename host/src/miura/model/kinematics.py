"""Forward and inverse kinematics of one segment (model.md sections 3 and 4), numpy-vectorized.

Forward: S_i = sin(beta_i/2), s = m h (S1 + S2), Theta = m h (S2 - S1) / r_d, and with
u = Theta/2 the chord c = s sin(u)/u gives the tip

    x = c sin(u) = s (1 - cos Theta) / Theta,   y = c cos(u) = s sin(Theta) / Theta,

which needs no series at Theta = 0. The code evaluates these through tan half-angle identities
(numpy vectorizes tan, not sin or cos: _sines_into and fk_xy_into say how), with one 0/0 at
u = 0 replaced by its limit without a mask. Sign: x > 0 exactly when beta2 > beta1.

Inverse: Theta = 2 atan2(x, y), s = hypot(x, y) u / sin(u) = (x^2 + y^2) u / x (ik_solve),
S_{1,2} = (s -+ r_d Theta)/(2 m h).

Reachability, checked in the order of ``IkStatus`` (the firmware's enum class, same names and
codes) and reported as the first that fails:

1. origin: (0, 0); 2. behind_base: x = 0, y < 0;
3. theta_max: |Theta| above the Theta of the tolerance-widened extreme pose
   (beta1, beta2) = (beta_min - tol, beta_max + tol), before anything divides;
4-7. S1 or S2 outside [0, 1];
8-11. beta1 or beta2 outside [beta_min - tol, beta_max + tol], tol = BOUNDARY_TOL_DEG.

A folding angle within tol outside the range is clamped onto the limit: the returned beta then
lies exactly on the limit, and FK of it differs from the target by at most ~tol * m h.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from enum import IntEnum
from typing import Generic, NamedTuple, Protocol, TypeVar, overload

import numpy as np
import numpy.typing as npt

from miura.constants import BOUNDARY_TOL_RAD
from miura.model.design import Design

FloatArray = npt.NDArray[np.float64]
T = TypeVar("T", float, FloatArray)

# fk_xy_into and ik_solve need this many float64 scratch rows of the output's shape.
FK_SCRATCH_ROWS = 4
IK_SCRATCH_ROWS = 7
# fk and ik_array run batches larger than this in chunks of it: the FK kernel's nine float64
# arrays of 16 Ki values (1.2 MB) stay in one core's L2 (1.25 MiB here); 64 Ki chunks spill to
# L3 and ran ~1.4x slower.
CHUNK = 16384
# Batches of at least this many poses run their chunks on threads; below it one thread is faster
# than starting threads.
PARALLEL_MIN = 131072
# Each thread's scratch rows, reused by every chunk it runs (a fresh 128 KiB array per chunk
# costs page faults).
_local = threading.local()


def _rows_for(like: FloatArray, name: str, rows: int) -> FloatArray | None:
    """This thread's scratch rows shaped like ``like``; None (the callee allocates) past CHUNK."""
    if like.size > CHUNK:
        return None
    buf: FloatArray | None = getattr(_local, name, None)
    if buf is None:
        buf = np.empty((rows, CHUNK))
        setattr(_local, name, buf)
    return buf[:, : like.size].reshape(rows, *like.shape)


class ArcGeometry(Protocol):
    """What forward kinematics reads of a segment: a Design, or an as-built rig (model/as_built.py)."""

    @property
    def mh(self) -> float: ...

    @property
    def r_d(self) -> float: ...


class IkStatus(IntEnum):
    """Result of IK; names, order and codes match the firmware's enum class IkStatus."""

    ok = 0
    origin = 1
    behind_base = 2
    theta_max = 3
    s1_below_0 = 4
    s1_above_1 = 5
    s2_below_0 = 6
    s2_above_1 = 7
    beta1_below_min = 8
    beta1_above_max = 9
    beta2_below_min = 10
    beta2_above_max = 11


class Unreachable(ValueError):
    """A target outside the workspace; ``limit`` is the IkStatus name it crosses."""

    def __init__(self, limit: str, message: str) -> None:
        super().__init__(f"unreachable ({limit}): {message}")
        self.limit = limit


class FK(NamedTuple, Generic[T]):
    """Tip (x, y) in mm, bending angle theta (rad), arc length s (mm), curvature kappa (1/mm)."""

    x: T
    y: T
    theta: T
    s: T
    kappa: T


def _sines_into(beta1: FloatArray, beta2: FloatArray, ssum: FloatArray, sdif: FloatArray, work: FloatArray) -> None:
    """ssum = (S1 + S2)/4 and sdif = (S2 - S1)/4, S_i = sin(beta_i/2); work: 4 scratch rows.

    The sum-to-product forms S1 + S2 = 2 sin A cos B and S2 - S1 = 2 cos A sin B, with
    A = (beta1 + beta2)/4 and B = (beta2 - beta1)/4, give sdif exactly the sign of
    beta2 - beta1 and no cancellation near the diagonal. The sines and cosines come from
    p = tan(A/2), q = tan(B/2), P = 1 + p^2, Q = 1 + q^2 (sin = 2p/P, cos = (2 - P)/P):
    ssum = p (2 - Q)/(P Q), sdif = q (2 - P)/(P Q). numpy's float64 tan is vectorized and its sin
    and cos are not (about 5 against 25 ns a value here), so two tans beat four sines and cosines;
    2 - P is exact (P lies in [1, 2] for |A| <= pi/2), so nothing is lost to it.
    """
    pq, big = work[0:2, ...], work[2:4, ...]  # (p, q) and (P, Q), then (2 - P, 2 - Q)
    np.add(beta1, beta2, out=pq[0, ...])
    np.subtract(beta2, beta1, out=pq[1, ...])
    np.multiply(pq, 0.125, out=pq)
    np.tan(pq, out=pq)
    np.multiply(pq, pq, out=big)
    np.add(big, 1.0, out=big)
    np.multiply(big[0, ...], big[1, ...], out=ssum)  # P Q
    np.subtract(2.0, big, out=big)
    np.divide(pq[1, ...], ssum, out=sdif)
    np.multiply(sdif, big[0, ...], out=sdif)
    np.divide(pq[0, ...], ssum, out=ssum)
    np.multiply(ssum, big[1, ...], out=ssum)


def fk_xy_into(
    design: ArcGeometry,
    beta1: FloatArray,
    beta2: FloatArray,
    x_out: FloatArray,
    y_out: FloatArray,
    scratch: FloatArray | None = None,
    theta_out: FloatArray | None = None,
    s_out: FloatArray | None = None,
) -> None:
    """Tip (x, y) of many poses, written into preallocated float64 buffers.

    beta1, beta2, x_out and y_out share one shape; scratch, if given, is a float64 array of
    shape (FK_SCRATCH_ROWS, *shape), reused so that nothing is allocated per call. Meant for
    cache-sized chunks of a Monte Carlo run; ``fk`` is the convenient form. theta_out and s_out,
    if given, receive the arc parameters, bit for bit those of ``arc``.

    The tip x = c sin u, y = c cos u, c = s sin(u)/u, u = Theta/2, in terms of t = tan(u/2)
    and g = t/(u/2): sin u = 2t/(1 + t^2), cos u = (1 - t^2)/(1 + t^2) and
    sin(u)/u = g/(1 + t^2), so with G = g s / (1 + t^2)^2 it is x = 2 t G, y = (1 - t^2) G.
    g >= 1 everywhere (tan z >= z), and its one 0/0 at u = 0 is replaced by that limit
    (``fmax(., 1)``, no mask).
    """
    if scratch is None:
        scratch = np.empty((FK_SCRATCH_ROWS, *x_out.shape))
    a, b = scratch[0, ...], scratch[1, ...]
    mh, rd = design.mh, design.r_d
    _sines_into(beta1, beta2, x_out, y_out, scratch)
    s = x_out if s_out is None else s_out
    np.multiply(x_out, 4.0 * mh, out=s)
    if theta_out is not None:
        np.multiply(y_out, 4.0 * mh / rd, out=theta_out)
    np.multiply(y_out, mh / rd, out=a)  # u / 2, bit for bit Theta / 4
    np.tan(a, out=b)  # t
    with np.errstate(invalid="ignore", divide="ignore"):
        np.divide(b, a, out=a)  # 2 h
    np.fmax(a, 1.0, out=a)
    np.multiply(a, s, out=a)
    np.multiply(b, b, out=y_out)  # t^2
    np.add(y_out, 1.0, out=x_out)
    np.multiply(x_out, x_out, out=x_out)
    np.divide(a, x_out, out=a)  # G
    np.subtract(1.0, y_out, out=y_out)
    np.multiply(y_out, a, out=y_out)  # y = (1 - t^2) G
    np.add(b, b, out=b)
    np.multiply(b, a, out=x_out)  # x = 2 t G


def arc(design: ArcGeometry, beta1: T, beta2: T) -> tuple[T, T]:
    """Arc parameters (s, Theta) of the folding angles (the paper's f2), as fk_xy_into has them."""
    b1, b2 = np.broadcast_arrays(np.asarray(beta1, dtype=np.float64), np.asarray(beta2, dtype=np.float64))
    shape: tuple[int, ...] = b1.shape
    ssum, sdif = np.empty(shape), np.empty(shape)
    _sines_into(b1, b2, ssum, sdif, np.empty((FK_SCRATCH_ROWS, *shape)))
    s = np.multiply(ssum, 4.0 * design.mh)
    theta = np.multiply(sdif, 4.0 * design.mh / design.r_d)
    if np.ndim(beta1) == 0 and np.ndim(beta2) == 0:
        return float(s), float(theta)  # type: ignore[return-value]
    return s, theta  # type: ignore[return-value]


@overload
def fk(design: ArcGeometry, beta1: float, beta2: float) -> FK[float]: ...


@overload
def fk(design: ArcGeometry, beta1: FloatArray, beta2: FloatArray) -> FK[FloatArray]: ...


def fk(design: ArcGeometry, beta1: float | FloatArray, beta2: float | FloatArray) -> FK[float] | FK[FloatArray]:
    """Tip and arc parameters of folding angles (rad); arrays broadcast, floats give floats.

    Batches of more than CHUNK poses run in cache-sized chunks, from PARALLEL_MIN on every core
    (miura.workspace.engine.map_chunks), with the same element-wise operations: the same bits.
    """
    b1, b2 = np.broadcast_arrays(np.asarray(beta1, dtype=np.float64), np.asarray(beta2, dtype=np.float64))
    out = [np.empty(b1.shape) for _ in range(5)]  # x, y, theta, s, kappa
    if b1.size > CHUNK:
        fb1, fb2 = b1.reshape(-1), b2.reshape(-1)  # views unless broadcast
        flat = [o.reshape(-1) for o in out]

        def body(lo: int, hi: int) -> None:
            _fk_chunk(design, fb1[lo:hi], fb2[lo:hi], [f[lo:hi] for f in flat])

        _map_chunks(b1.size, body)
    else:
        _fk_chunk(design, b1, b2, out)
    x, y, theta, s, kappa = out
    if np.ndim(beta1) == 0 and np.ndim(beta2) == 0:
        return FK(float(x), float(y), float(theta), float(s), float(kappa))
    return FK(x, y, theta, s, kappa)


def _fk_chunk(design: ArcGeometry, b1: FloatArray, b2: FloatArray, out: list[FloatArray]) -> None:
    x, y, theta, s, kappa = out
    fk_xy_into(design, b1, b2, x, y, _rows_for(x, "fk", FK_SCRATCH_ROWS), theta_out=theta, s_out=s)
    with np.errstate(invalid="ignore", divide="ignore"):
        np.divide(theta, s, out=kappa)


def _map_chunks(n: int, body: Callable[[int, int], None]) -> None:
    # Imported here: the workspace package builds on this module.
    from miura.workspace.engine import map_chunks

    map_chunks(n, body, threads=None if n >= PARALLEL_MIN else 1, chunk=CHUNK)


def theta_limit(design: Design) -> float:
    """|Theta| above which IK refuses first: Theta of the tolerance-widened extreme pose.

    Design.theta_lim, where design validation also bounds it (constants.THETA_MAX_LIMIT_DEG).
    """
    return design.theta_lim


class IkSolution(NamedTuple):
    """Everything IK computes before the checks: arc parameters, sines, unclamped betas, status."""

    theta: FloatArray
    s: FloatArray
    s1: FloatArray
    s2: FloatArray
    beta1: FloatArray  # before clamping
    beta2: FloatArray
    status: npt.NDArray[np.int8]


def ik_solve(design: Design, x: FloatArray, y: FloatArray, work: FloatArray | None = None) -> IkSolution:
    """The closed-form IK of model.md s.4 for arrays of targets, with every intermediate.

    work, if given, is a float64 array of shape (IK_SCRATCH_ROWS, *shape) that the solution's
    arrays are views of (the chunked ik_array reuses one per thread).

    With u = atan2(x, y) and r^2 = x^2 + y^2, sin u = x / r, so s = r u / sin(u) = r^2 / q with
    q = x / u = r sin(u)/u: no sin, no hypot (both unvectorized in numpy, 25 and 45 ns a value
    here, against 6 for atan2). q >= y = r cos u everywhere (sin(u)/u >= cos u), and its one 0/0,
    on the axis (u = 0), is replaced by its limit y there (``fmax(q, y)``, no mask).
    """
    x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
    if work is None:
        work = np.empty((IK_SCRATCH_ROWS, *x.shape))
    u, theta, s, q, s2, beta1, beta2 = (work[i, ...] for i in range(IK_SCRATCH_ROWS))
    np.arctan2(x, y, out=u)
    np.add(u, u, out=theta)
    np.multiply(x, x, out=s)
    np.multiply(y, y, out=q)
    np.add(s, q, out=s)  # r^2
    with np.errstate(invalid="ignore", divide="ignore"):
        np.divide(x, u, out=q)
        np.fmax(q, y, out=q)
        np.divide(s, q, out=s)
    rt = np.multiply(u, 2.0 * design.r_d, out=u)  # r_d Theta
    k = 1.0 / (2.0 * design.mh)
    s1 = np.subtract(s, rt, out=q)
    np.multiply(s1, k, out=s1)
    np.add(s, rt, out=s2)
    np.multiply(s2, k, out=s2)
    with np.errstate(invalid="ignore"):
        np.arcsin(s1, out=beta1)
        np.arcsin(s2, out=beta2)
    np.add(beta1, beta1, out=beta1)
    np.add(beta2, beta2, out=beta2)
    on_axis = x == 0.0
    # Later conditions overwrite earlier ones, so that the first failing one in IkStatus order wins.
    status = beta_status(design, beta1, beta2)
    checks = (
        (IkStatus.s2_above_1, s2 > 1.0),
        (IkStatus.s2_below_0, s2 < 0.0),
        (IkStatus.s1_above_1, s1 > 1.0),
        (IkStatus.s1_below_0, s1 < 0.0),
        (IkStatus.theta_max, np.abs(theta) > theta_limit(design)),
        (IkStatus.behind_base, on_axis & (y < 0.0)),
        # A NaN coordinate is no target at all; the protocol refuses it as bad_arg before IK.
        (IkStatus.origin, (on_axis & (y == 0.0)) | np.isnan(x) | np.isnan(y)),
    )
    for code, cond in checks:
        status[cond] = code
    return IkSolution(theta, s, s1, s2, beta1, beta2, status)


def ik_array(design: Design, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray, npt.NDArray[np.int8]]:
    """(beta1, beta2, status) of many targets; betas are NaN where status != IkStatus.ok.

    Batches run in chunks, on every core from PARALLEL_MIN targets, as ``fk``'s do.
    """
    xa, ya = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
    beta1, beta2 = np.empty(xa.shape), np.empty(xa.shape)
    status = np.empty(xa.shape, dtype=np.int8)
    if xa.size > CHUNK:
        fx, fy = xa.reshape(-1), ya.reshape(-1)
        f1, f2, fs = beta1.reshape(-1), beta2.reshape(-1), status.reshape(-1)

        def body(lo: int, hi: int) -> None:
            _ik_chunk(design, fx[lo:hi], fy[lo:hi], f1[lo:hi], f2[lo:hi], fs[lo:hi])

        _map_chunks(xa.size, body)
    else:
        _ik_chunk(design, xa, ya, beta1, beta2, status)
    return beta1, beta2, status


def _ik_chunk(
    design: Design, x: FloatArray, y: FloatArray, b1: FloatArray, b2: FloatArray, status: npt.NDArray[np.int8]
) -> None:
    sol = ik_solve(design, x, y, _rows_for(x, "ik", IK_SCRATCH_ROWS))
    np.clip(sol.beta1, design.beta_min, design.beta_max, out=b1)
    np.clip(sol.beta2, design.beta_min, design.beta_max, out=b2)
    bad = sol.status != 0
    b1[bad] = np.nan
    b2[bad] = np.nan
    status[...] = sol.status


def _deg(v: float) -> str:
    return f"{math.degrees(v):.6g} deg"


def _explain(design: Design, x: float, y: float, sol: IkSolution, code: IkStatus) -> str:
    theta, s1, s2 = float(sol.theta), float(sol.s1), float(sol.s2)
    b = {1: float(sol.beta1), 2: float(sol.beta2)}
    sv = {1: s1, 2: s2}
    target = f"target ({x:.6g}, {y:.6g}) mm"
    if code is IkStatus.origin:
        return f"{target} is the base itself (or not a number)"
    if code is IkStatus.behind_base:
        return f"{target} lies on the axis behind the base, {-y:.6g} mm below it"
    if code is IkStatus.theta_max:
        lim = theta_limit(design)
        return (
            f"{target} needs |Theta| = {_deg(abs(theta))}, {_deg(abs(theta) - lim)} beyond "
            f"Theta_max = {_deg(lim)}"
        )
    name = code.name
    i = int(name[1]) if name[0] == "s" else int(name[4])
    if name.startswith("s"):
        if name.endswith("below_0"):
            return f"{target} needs S{i} = {sv[i]:.6g}, {-sv[i]:.6g} below 0"
        return f"{target} needs S{i} = {sv[i]:.6g}, {sv[i] - 1.0:.6g} above 1"
    if name.endswith("below_min"):
        return f"{target} needs beta{i} = {_deg(b[i])}, {_deg(design.beta_min - b[i])} below beta_min = {_deg(design.beta_min)}"
    return f"{target} needs beta{i} = {_deg(b[i])}, {_deg(b[i] - design.beta_max)} above beta_max = {_deg(design.beta_max)}"


def ik(design: Design, x: float, y: float) -> tuple[float, float]:
    """(beta1, beta2) in rad of a tip target (mm); raises Unreachable naming the limit."""
    xa, ya = np.asarray(float(x)), np.asarray(float(y))
    sol = ik_solve(design, xa, ya)
    code = IkStatus(int(sol.status))
    if code is not IkStatus.ok:
        raise Unreachable(code.name, _explain(design, float(x), float(y), sol, code))
    b1 = min(max(float(sol.beta1), design.beta_min), design.beta_max)
    b2 = min(max(float(sol.beta2), design.beta_min), design.beta_max)
    return b1, b2


def beta_status(design: Design, beta1: FloatArray, beta2: FloatArray) -> npt.NDArray[np.int8]:
    """IkStatus of folding angles against the folding range (ok or beta{1,2}_below_min/_above_max).

    The vectorized form of check_betas: the first failing limit in IkStatus order wins.
    """
    b1, b2 = np.broadcast_arrays(np.asarray(beta1, dtype=np.float64), np.asarray(beta2, dtype=np.float64))
    lo = design.beta_min - BOUNDARY_TOL_RAD
    hi = design.beta_max + BOUNDARY_TOL_RAD
    status = np.zeros(b1.shape, dtype=np.int8)
    for code, cond in (
        (IkStatus.beta2_above_max, b2 > hi),
        (IkStatus.beta2_below_min, ~(b2 >= lo)),
        (IkStatus.beta1_above_max, b1 > hi),
        (IkStatus.beta1_below_min, ~(b1 >= lo)),
    ):
        status[cond] = code
    return status


def check_betas(design: Design, beta1: float, beta2: float) -> tuple[float, float]:
    """Folding angles checked against the folding range with the tolerance, clamped onto it.

    Raises Unreachable(beta{i}_below_min / _above_max) like IK does for the same angles.
    """
    code = IkStatus(int(beta_status(design, np.asarray(float(beta1)), np.asarray(float(beta2)))))
    if code is not IkStatus.ok:
        i = int(code.name[4])
        b = beta1 if i == 1 else beta2
        if code.name.endswith("below_min"):
            why = f"{_deg(design.beta_min - b)} below beta_min = {_deg(design.beta_min)}"
        else:
            why = f"{_deg(b - design.beta_max)} above beta_max = {_deg(design.beta_max)}"
        raise Unreachable(code.name, f"beta{i} = {_deg(b)} is {why}")
    return (
        min(max(beta1, design.beta_min), design.beta_max),
        min(max(beta2, design.beta_min), design.beta_max),
    )
