"""Fits the minimax polynomials of fixmath_poly.h and prints them as Q2.30 / Q3.29 literals.

Run: .venv/bin/python firmware/lib/miura_core/tools/fit_poly.py
Each polynomial is in t (the square of the reduced argument, scaled into [0, 1) Q2.30) and is
evaluated by fx_horner() exactly as emulated here, so the printed error is the fixed-point one.
Fit: Lawson's iteratively reweighted least squares on a Chebyshev grid (converges to minimax).
"""
from __future__ import annotations

import math

import numpy as np

Q30 = 1 << 30


def lawson(f, w, lo, hi, deg, iters=400):
    k = np.arange(4000)
    t = lo + (hi - lo) * (1 - np.cos(math.pi * (k + 0.5) / len(k))) / 2
    a = np.vander(t, deg + 1, increasing=True) * w(t)[:, None]
    b = f(t) * w(t)
    lw = np.full(len(t), 1.0 / len(t))
    for _ in range(iters):
        sw = np.sqrt(lw)
        c, *_ = np.linalg.lstsq(a * sw[:, None], b * sw, rcond=None)
        e = np.abs(a @ c - b)
        lw = lw * e
        lw /= lw.sum()
    return c


def horner_fixed(coef, t_raw):
    """Emulates fx_horner(): acc = c[k] + round(acc * t / 2^30), t in Q2.30."""
    acc = np.full(t_raw.shape, int(coef[-1]), dtype=object)
    for ck in coef[-2::-1]:
        acc = np.array([int(ck) + ((int(v) * int(tt) + (1 << 29)) >> 30) for v, tt in zip(acc, t_raw)], dtype=object)
    return acc


def fit(name, f, w, hi, deg, frac_bits, scale):
    """f(t) on t in [0, hi], f(0) = 1 kept exact (so a straight tube and tiny angles carry no
    polynomial error); stored polynomial is in x = t / scale (scale a power of two)."""
    g = lambda x: (f(x * scale) - 1.0) / np.maximum(x, 1e-300)
    c = lawson(g, w=lambda x: w(x * scale) * x, lo=1e-9, hi=hi / scale, deg=deg - 1)
    c = np.concatenate([[1.0], c])
    raw = [int(round(v * (1 << frac_bits))) for v in c]
    x = np.linspace(0, hi / scale, 3001)
    xr = np.array([int(round(v * Q30)) for v in x], dtype=object)
    got = np.array([int(v) for v in horner_fixed(raw, xr)], dtype=float) / (1 << frac_bits)
    ref = f(xr.astype(float) / Q30 * scale)
    err = np.max(np.abs((got - ref) * w(xr.astype(float) / Q30 * scale)))
    print(f"// {name}: degree {deg} in t/{scale}, Q{31 - frac_bits + 1}.{frac_bits}, weighted max error {err:.3g}")
    print("    " + ", ".join(str(v) for v in raw))
    return err


def main() -> None:
    one = lambda t: np.ones_like(t)
    sqrt_w = lambda t: np.sqrt(t)
    atan_g = lambda t: np.where(t > 0, np.arctan(np.sqrt(t)) / np.sqrt(np.maximum(t, 1e-300)), 1.0)
    asin_g = lambda t: np.where(t > 0, np.arcsin(np.sqrt(t)) / np.sqrt(np.maximum(t, 1e-300)), 1.0)
    sin_g = lambda t: np.where(t > 0, np.sin(np.sqrt(t)) / np.sqrt(np.maximum(t, 1e-300)), 1.0)
    cos_g = lambda t: np.cos(np.sqrt(t))
    usin = lambda t: np.where(t > 0, np.sqrt(t) / np.sin(np.sqrt(np.maximum(t, 1e-300))), 1.0)
    # name, f, weight, t range, degree (the chosen one), fraction bits, argument scale
    table = {
        "atan": ("atan(r)/r, t=r^2 in [0,1]", atan_g, one, 1.0, 9, 30, 1),
        "asin": ("asin(w)/w, t=w^2 in [0,1/4]", asin_g, sqrt_w, 0.25, 5, 30, 1),
        "sin": ("sin(r)/r, t=r^2 in [0,(pi/4)^2]", sin_g, sqrt_w, (math.pi / 4) ** 2, 4, 30, 1),
        "cos": ("cos(r), t=r^2 in [0,(pi/4)^2]", cos_g, one, (math.pi / 4) ** 2, 4, 30, 1),
        "usin": ("u/sin(u), t=u^2 in [0,4]", usin, lambda t: 1 / usin(t), 4.0, 9, 29, 4),
        "sinc": ("sin(u)/u, t=u^2 in [0,4]", sin_g, one, 4.0, 5, 30, 4),
    }
    import sys

    args = sys.argv[1:]
    scan = "--scan" in args  # print every degree 4..11 to choose from
    names = [a for a in args if a != "--scan"] or list(table)
    for key in names:
        name, f, w, hi, deg, fb, sc = table[key]
        for d in range(4, 12) if scan else [deg]:
            fit(name, f, w, hi, d, fb, sc)

if __name__ == "__main__":
    main()
