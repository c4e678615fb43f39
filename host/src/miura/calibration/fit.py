"""Nonlinear least squares of the as-built rig's parameters to measured tips.

The residuals are measured minus modelled tips (x and y of every sample, mm), the model being
model/as_built.py on the design's own formulas. Before fitting, and again at the solution, the
Jacobian (columns scaled to unit norm) must have full rank: a parameter that moves no tip, or whose
effect a combination of the others reproduces, is refused by name together with the parameters it
is confounded with, as are too few distinct poses. Standard errors come from the Jacobian at the
solution, cov = sigma^2 (J^T J)^-1 with sigma^2 the (loss-weighted) residual variance; with a robust
loss scipy's J is the loss-weighted one, so the errors are its Gauss-Newton approximation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
from scipy.optimize import least_squares

from miura.calibration.params import ParamError, ParamSpace, unit
from miura.calibration.samples import Samples
from miura.model import as_built
from miura.model.as_built import AsBuilt

FloatArray = npt.NDArray[np.float64]

LOSSES = ("linear", "soft_l1", "huber", "cauchy", "arctan")
# Smallest singular value of the column-scaled Jacobian, relative to the largest, that still
# determines every parameter: exact confounding leaves ~1e-9 (finite differences), the weakest
# genuinely determined parameter of the default lists ~1e-3.
RANK_TOL = 1e-6
# A parameter taking part in a null direction with at least this weight is named as confounded.
CONFOUND_WEIGHT = 0.2


class FitError(ParamError):
    """The data cannot determine a parameter, or the fit failed; ``param`` names it."""


def residuals(samples: Samples, rig: AsBuilt) -> FloatArray:
    """Per-sample tip error (N,), mm: |modelled - measured|."""
    d = as_built.tips(samples.design, rig, samples.seg, samples.q_deg) - samples.tip
    return np.asarray(np.hypot(d[:, 0], d[:, 1]))


def rms(err: FloatArray) -> float:
    """Root mean square of tip errors."""
    return float(np.sqrt(np.mean(np.square(err))))


def _stats(err: FloatArray) -> dict[str, float]:
    return {"rms_mm": rms(err), "max_mm": float(np.max(err))}


@dataclass(frozen=True)
class FitResult:
    names: tuple[str, ...]
    start: FloatArray
    value: FloatArray
    se: FloatArray
    corr: FloatArray  # (k, k)
    rig: AsBuilt
    before: dict[str, float]  # rms_mm, max_mm of the start rig
    after: dict[str, float]
    samples: int
    poses: int
    loss: str
    condition: float  # of the column-scaled Jacobian at the solution
    nfev: int

    def pairs(self) -> list[tuple[str, str, float]]:
        """(a, b, correlation) of every pair, strongest first."""
        k = len(self.names)
        out = [(self.names[i], self.names[j], float(self.corr[i, j])) for i in range(k) for j in range(i + 1, k)]
        return sorted(out, key=lambda p: -abs(p[2]))

    def as_dict(self) -> dict[str, Any]:
        return {
            "params": {n: {"value": float(v), "se": float(s), "start": float(a), "unit": unit(n)}
                       for n, v, s, a in zip(self.names, self.value, self.se, self.start)},
            "correlation": [{"a": a, "b": b, "r": r} for a, b, r in self.pairs()],
            "before": self.before, "after": self.after, "samples": self.samples, "poses": self.poses,
            "loss": self.loss, "condition": self.condition, "nfev": self.nfev,
        }


def _jacobian(fun: Any, v: FloatArray) -> FloatArray:
    """Central differences, for the check before the fit."""
    f0 = fun(v)
    jac = np.empty((len(f0), len(v)))
    for i in range(len(v)):
        h = 1e-6 * max(1.0, abs(float(v[i])))
        up, dn = v.copy(), v.copy()
        up[i] += h
        dn[i] -= h
        jac[:, i] = (fun(up) - fun(dn)) / (2.0 * h)
    return jac


def check_rank(names: tuple[str, ...], jac: FloatArray) -> float:
    """Refuses (FitError) a parameter the Jacobian cannot determine; returns its condition number."""
    norms = np.linalg.norm(jac, axis=0)
    for n, c in zip(names, norms):
        if not c > 0.0 or not math.isfinite(float(c)):
            raise FitError(n, "moves none of the measured tips: the samples cannot determine it "
                              "(no sample of its segment, or a pose where it has no effect)")
    sv, vt = np.linalg.svd(jac / norms, full_matrices=False)[1:]
    cond = float(sv[0] / sv[-1])
    if sv[-1] < RANK_TOL * sv[0]:
        null = vt[-1]
        order = np.argsort(-np.abs(null))
        worst = names[int(order[0])]
        partners = [names[int(i)] for i in order[1:] if abs(null[int(i)]) >= CONFOUND_WEIGHT]
        with_ = f" and {', '.join(partners)}" if partners else ""
        raise FitError(worst, f"not determined by these samples: {worst}{with_} move the tips the same way "
                              f"(condition number {cond:.3g}); drop one of them from --params, or measure "
                              f"poses that tell them apart")
    return cond


def _check_poses(samples: Samples, names: tuple[str, ...]) -> int:
    poses = samples.distinct_poses()
    k = len(names)
    if 2 * poses <= k:
        need = k // 2 + 1
        raise FitError(names[min(2 * poses, k - 1)],
                       f"{poses} distinct pose(s) give {2 * poses} equations, too few to determine {k} parameters "
                       f"({', '.join(names)}) with an error estimate: measure at least {need} distinct poses")
    segs_seen = set(samples.seg.tolist())
    for n in names:
        if ":" in n:
            sid = int(n.split(":")[1])
            seg = next(s.seg for s in samples.design.servos if s.id == sid)
            if seg not in segs_seen:
                raise FitError(n, f"no sample measures segment {seg}, which servo {sid} drives")
    return poses


def fit(samples: Samples, names: tuple[str, ...], start: AsBuilt | None = None, loss: str = "linear",
        f_scale_mm: float = 1.0) -> FitResult:
    """Fit parameters `names` (params.parse) of the rig to the samples, from `start` (default:
    the design as designed). `loss` is scipy's (robust: soft_l1, huber, cauchy, arctan), with
    residuals beyond f_scale_mm treated as outliers."""
    if loss not in LOSSES:
        raise FitError("loss", f"unknown loss {loss!r}; known: {', '.join(LOSSES)}")
    poses = _check_poses(samples, names)
    space = ParamSpace(samples.design, names, start or AsBuilt.nominal(samples.design))
    seg, q, tip, design = samples.seg, samples.q_deg, samples.tip, samples.design

    def fun(v: FloatArray) -> FloatArray:
        return np.asarray((as_built.tips(design, space.rig(v), seg, q) - tip).ravel())

    v0 = space.values(space.start)
    check_rank(names, _jacobian(fun, v0))
    res = least_squares(fun, v0, loss=loss, f_scale=f_scale_mm, x_scale="jac", method="trf",
                        ftol=1e-12, xtol=1e-12, gtol=1e-12)
    if not res.success or not np.all(np.isfinite(res.x)):
        raise FitError(names[0], f"the fit did not converge: {res.message}")
    jac = np.asarray(res.jac, dtype=np.float64)
    cond = check_rank(names, jac)
    dof = jac.shape[0] - jac.shape[1]
    sigma2 = 2.0 * float(res.cost) / dof
    cov = sigma2 * np.linalg.inv(jac.T @ jac)
    se = np.sqrt(np.diag(cov))
    corr = cov / np.outer(se, se)
    rig = space.rig(res.x)
    if rig.mh <= 0.0 or rig.r_d <= 0.0 or min(rig.scale) <= 0.0:
        raise FitError("mh" if rig.mh <= 0 else "r_d" if rig.r_d <= 0 else "scale",
                       "the fit went to a non-physical value (not positive): the samples do not support it")
    return FitResult(names=names, start=v0, value=np.asarray(res.x, dtype=np.float64), se=se, corr=corr, rig=rig,
                     before=_stats(residuals(samples, space.start)), after=_stats(residuals(samples, rig)),
                     samples=len(samples), poses=poses, loss=loss, condition=cond, nfev=int(res.nfev))
