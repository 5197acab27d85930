"""Periodic joint laws as truncated Fourier series, evaluated with exact derivatives.

q(phi) = a0 + sum_k a_k cos(2 pi k phi) + b_k sin(2 pi k phi), phi = t / T.
The derivatives are the analytic ones of the same series, so position,
velocity and acceleration always agree (no finite differences).
"""

from __future__ import annotations

import numpy as np


def fit(phase: np.ndarray, values: np.ndarray, harmonics: int) -> np.ndarray:
    """Least-squares Fourier coefficients of samples over one cycle.

    phase: (S,) in [0, 1); values: (S,) or (S, J); harmonics: number K.
    Returns (J, 2K + 1) rows [a0, a1, b1, a2, b2, ...] (J = 1 for 1-D input).
    """
    v = np.asarray(values, dtype=float)
    v = v[:, None] if v.ndim == 1 else v
    A = design(np.asarray(phase, dtype=float), harmonics)
    coef, *_ = np.linalg.lstsq(A, v, rcond=None)
    return coef.T


def design(phase: np.ndarray, harmonics: int) -> np.ndarray:
    """(S, 2K+1) matrix [1, cos(2 pi phi), sin(2 pi phi), cos(4 pi phi), ...]."""
    cols = [np.ones_like(phase)]
    for k in range(1, harmonics + 1):
        w = 2.0 * np.pi * k * phase
        cols += [np.cos(w), np.sin(w)]
    return np.stack(cols, axis=-1)


def evaluate(coef: np.ndarray, t: np.ndarray, period: float, shift: np.ndarray | None = None):
    """Series values and exact time derivatives.

    coef: (J, 2K+1); t: (N,) [s]; period [s]; shift: (J,) phase shift per joint
    (law_j(t) = series_j(t / period + shift_j)). Returns q, qd, qdd, each (N, J),
    in the units of coef per s^0, s^-1, s^-2.
    """
    coef = np.asarray(coef, dtype=float)
    j, n = coef.shape
    kmax = (n - 1) // 2
    t = np.atleast_1d(np.asarray(t, dtype=float))
    phi = t[:, None] / period + (0.0 if shift is None else np.asarray(shift)[None, :])
    q = np.broadcast_to(coef[:, 0], (len(t), j)).copy()
    qd = np.zeros_like(q)
    qdd = np.zeros_like(q)
    for k in range(1, kmax + 1):
        w = 2.0 * np.pi * k / period
        c, s = np.cos(2.0 * np.pi * k * phi), np.sin(2.0 * np.pi * k * phi)
        a, b = coef[:, 2 * k - 1], coef[:, 2 * k]
        q += a * c + b * s
        qd += w * (-a * s + b * c)
        qdd += -(w**2) * (a * c + b * s)
    return q, qd, qdd
