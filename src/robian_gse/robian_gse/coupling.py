"""The two coupling relations of the upper body's wrench (paper III.A, eq. 1).

In the paper's axes (x forward, y up, z lateral, right-handed so z points
right) the upper part's wrench at the embedding point satisfies, "in a first
approximation",

    Mx = k1 Fz   (k1 > 0)        Mz = k2 Fx   (k2 < 0)

so four of the six components are independent and a 4-DOF mechanism suffices.
This module fits both relations by least squares, with an intercept (the
static moment of an upper body whose centre of mass is not exactly above the
embedding point), and reports the slope, intercept, R^2 and residual RMS. The
signs are reported as found, never forced.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from robian_msgs_py.axes import wrench_ros_to_paper


@dataclass(frozen=True)
class LinearFit:
    """y = k x + c fitted by least squares."""

    k: float
    intercept: float
    r2: float
    residual_rms: float
    n: int

    def to_dict(self) -> dict:
        """Plain dict for JSON."""
        return asdict(self)


def fit_line(x: np.ndarray, y: np.ndarray) -> LinearFit:
    """Least-squares y = k x + c; R^2 against the mean of y.

    x, y: samples of equal length (>= 3).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(f"x and y must be 1-D of equal length, got {x.shape} and {y.shape}")
    if len(x) < 3:
        raise ValueError(f"a fit needs at least 3 samples, got {len(x)}")
    a = np.c_[x, np.ones_like(x)]
    (k, c), *_ = np.linalg.lstsq(a, y, rcond=None)
    res = y - (k * x + c)
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res**2)) / ss_tot if ss_tot > 0 else 0.0
    return LinearFit(float(k), float(c), r2, float(np.sqrt(np.mean(res**2))), len(x))


@dataclass(frozen=True)
class CouplingResult:
    """Both coupling fits, paper axes: Mx = k1 Fz + c1 and Mz = k2 Fx + c2."""

    k1_fit: LinearFit
    k2_fit: LinearFit

    @property
    def paper_signs_hold(self) -> bool:
        """k1 > 0 and k2 < 0, as the paper reports."""
        return self.k1_fit.k > 0 and self.k2_fit.k < 0

    def to_dict(self) -> dict:
        """Plain dict for JSON."""
        return {
            "k1": self.k1_fit.to_dict(),
            "k2": self.k2_fit.to_dict(),
            "paper_signs_hold": self.paper_signs_hold,
        }


def coupling(wrench_ros: np.ndarray) -> CouplingResult:
    """Fit both coupling relations on N x 6 wrenches [Fx Fy Fz Mx My Mz] in REP-103 axes."""
    w = wrench_ros_to_paper(np.asarray(wrench_ros, dtype=float))
    fx, fz, mx, mz = w[:, 0], w[:, 2], w[:, 3], w[:, 5]
    return CouplingResult(fit_line(fz, mx), fit_line(fx, mz))


def coupling_by_stage(
    t: np.ndarray, wrench_ros: np.ndarray, stages: list[tuple[str, float, float]]
) -> dict[str, CouplingResult]:
    """coupling() over the whole run ("all") and over each (name, t0, t1) stage [s]."""
    t = np.asarray(t, dtype=float)
    out = {"all": coupling(wrench_ros)}
    for name, t0, t1 in stages:
        sel = (t >= t0) & (t < t1)
        if sel.sum() >= 3:
            out[name] = coupling(np.asarray(wrench_ros)[sel])
    return out
