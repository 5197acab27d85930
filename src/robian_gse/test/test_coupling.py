"""Coupling fits of paper eq. (1) on synthetic wrenches with known slopes."""

from __future__ import annotations

import numpy as np
import pytest

from robian_gse.coupling import coupling, coupling_by_stage, fit_line
from robian_msgs_py.axes import wrench_paper_to_ros


def _wrench(k1: float, k2: float, noise: float, n: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 4.8, n)
    fx = 8 * np.sin(2 * np.pi * t / 1.2)
    fz = 5 * np.sin(2 * np.pi * t / 0.6 + 0.3)
    p = np.zeros((n, 6))
    p[:, 0], p[:, 1], p[:, 2] = fx, 120.0 + 3 * np.cos(t), fz
    p[:, 3] = k1 * fz + 0.05 + noise * rng.standard_normal(n)
    p[:, 4] = 0.4 * np.sin(2 * np.pi * t / 1.2)
    p[:, 5] = k2 * fx - 0.02 + noise * rng.standard_normal(n)
    return t, wrench_paper_to_ros(p)


def test_recovers_known_slopes_in_paper_axes_from_ros_wrenches():
    t, w = _wrench(0.21, -0.17, 0.0)
    r = coupling(w)
    assert r.k1_fit.k == pytest.approx(0.21, abs=1e-12)
    assert r.k2_fit.k == pytest.approx(-0.17, abs=1e-12)
    assert r.k1_fit.intercept == pytest.approx(0.05, abs=1e-12)
    assert r.k1_fit.r2 == pytest.approx(1.0) and r.paper_signs_hold


def test_signs_are_reported_as_found_and_noise_lowers_r2():
    t, w = _wrench(-0.1, 0.1, 0.3)
    r = coupling(w)
    assert not r.paper_signs_hold
    assert 0.0 < r.k1_fit.r2 < 0.95 and r.k1_fit.residual_rms == pytest.approx(0.3, rel=0.1)
    stages = coupling_by_stage(t, w, [("cycles", 2.4, 4.8)])
    assert set(stages) == {"all", "cycles"} and stages["cycles"].k1_fit.n < r.k1_fit.n


def test_fit_rejects_bad_input():
    with pytest.raises(ValueError, match="at least 3"):
        fit_line(np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="equal length"):
        fit_line(np.zeros(4), np.zeros(5))
