"""ZMP estimation, low-pass filter and the moving-mass law (plain Python, no DDS)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robian_control.zmp import (
    FootWrench,
    LowPass,
    MovingMassCorrection,
    convex_hull,
    slider_offsets,
    support_margin,
    zmp_from_feet,
)


def _point_loads(points: np.ndarray, forces: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """The wrench about ref of vertical point forces (world-aligned)."""
    w = np.zeros(6)
    for p, fz in zip(points, forces, strict=True):
        f = np.array([0.0, 0.0, fz])
        w[:3] += f
        w[3:] += np.cross(p - ref, f)
    return w


def test_zmp_is_the_centre_of_pressure_of_distributed_points():
    rng = np.random.default_rng(1)
    pts_l = np.c_[rng.uniform(-0.05, 0.1, 8), rng.uniform(0.04, 0.12, 8), np.zeros(8)]
    pts_r = np.c_[rng.uniform(0.2, 0.35, 8), rng.uniform(-0.12, -0.04, 8), np.zeros(8)]
    f_l, f_r = rng.uniform(1, 20, 8), rng.uniform(1, 20, 8)
    ref_l, ref_r = np.array([0.02, 0.08, 0.01]), np.array([0.27, -0.08, 0.01])
    feet = {
        "left": FootWrench(ref_l, np.eye(3), _point_loads(pts_l, f_l, ref_l)),
        "right": FootWrench(ref_r, np.eye(3), _point_loads(pts_r, f_r, ref_r)),
    }
    zmp, fz = zmp_from_feet(feet, z=0.0)
    pts = np.vstack([pts_l, pts_r])
    f = np.r_[f_l, f_r]
    assert fz == pytest.approx(f.sum())
    np.testing.assert_allclose(zmp[:2], (pts[:, :2] * f[:, None]).sum(0) / f.sum(), atol=1e-12)


def test_zmp_in_a_rotated_sole_frame_and_with_one_foot_in_the_air():
    yaw = 0.7
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    ref = np.array([0.3, 0.1, 0.0])
    pts = np.array([[0.35, 0.12, 0.0], [0.28, 0.05, 0.0]])
    world = _point_loads(pts, np.array([30.0, 10.0]), ref)
    local = np.r_[rot.T @ world[:3], rot.T @ world[3:]]
    feet = {
        "left": FootWrench(ref, rot, local),
        "right": FootWrench(np.array([0.0, -0.1, 0.0]), np.eye(3), np.zeros(6)),
    }
    zmp, _ = zmp_from_feet(feet)
    np.testing.assert_allclose(zmp[:2], (30 * pts[0, :2] + 10 * pts[1, :2]) / 40, atol=1e-12)


def test_no_zmp_in_the_air():
    feet = {"left": FootWrench(np.zeros(3), np.eye(3), np.array([0, 0, 1.0, 0, 0, 0]))}
    zmp, fz = zmp_from_feet(feet, min_normal_force=5.0)
    assert zmp is None and fz == pytest.approx(1.0)


def test_lowpass_step_response_matches_first_order_system():
    fc, dt = 5.0, 0.002
    lp = LowPass(fc, dt)
    lp(np.zeros(2))
    n = 100
    for _ in range(n):
        y = lp(np.ones(2))
    expected = 1.0 - math.exp(-2 * math.pi * fc * dt * n)
    np.testing.assert_allclose(y, expected, rtol=1e-12)
    with pytest.raises(ValueError, match="cut-off"):
        LowPass(0.0, dt)


def test_mass_law_pushes_against_the_zmp_error_and_recentres():
    corr = MovingMassCorrection(0.002)
    a = corr.update(np.array([0.01, -0.02]))
    # ZMP ahead of / right of the reference: accelerate the mass forward / right,
    # whose reaction moves the ZMP back (DESIGN 7.1).
    assert a[0] > 0 and a[1] < 0
    for _ in range(5000):
        corr.update(np.zeros(2))
    assert np.all(np.abs(corr.p) < 1e-6) and np.all(np.abs(corr.v) < 1e-6)


def test_slider_offsets_rotate_world_vectors_into_the_platform():
    v = np.array([1.0, 0.0])
    np.testing.assert_allclose(slider_offsets(v, 0.0), [1.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(slider_offsets(v, math.pi / 2), [0.0, -1.0], atol=1e-15)
    np.testing.assert_allclose(slider_offsets(v, 0.2, -0.2), [1.0, 0.0], atol=1e-15)


def test_support_margin_of_a_sole():
    sole = convex_hull(np.array([[0, 0], [0.16, 0], [0.16, 0.08], [0, 0.08], [0.05, 0.04]]))
    assert len(sole) == 4
    assert support_margin(np.array([0.08, 0.04]), sole) == pytest.approx(0.04)
    assert support_margin(np.array([0.15, 0.04]), sole) == pytest.approx(0.01)
    assert support_margin(np.array([0.2, 0.04]), sole) == pytest.approx(-0.04)
