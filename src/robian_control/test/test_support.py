"""robian_control.support: the one hull, the one signed distance, the sole of the walker."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from robian_control.support import (
    ZMP_MARGIN_M,
    convex_hull,
    margin_share,
    polygon_margin,
    sole_outline,
    support_outline,
    zmp_margin,
)
from robian_control.zmp import FootWrench, LowPass
from robian_sim.models import build_model
from robian_sim.params import load_params, with_overrides

#: A known square: 0.2 m sides, corners at (0, 0) and (0.2, 0.2), CCW.
SQUARE = np.array([[0.0, 0.0], [0.2, 0.0], [0.2, 0.2], [0.0, 0.2]])


def test_hull_of_a_square_with_inner_and_collinear_points_is_its_four_corners_ccw():
    pts = np.vstack([SQUARE[::-1], [[0.1, 0.1], [0.1, 0.0], [0.05, 0.15]]])
    h = convex_hull(pts)
    assert len(h) == 4
    assert {tuple(p) for p in h} == {tuple(p) for p in SQUARE}
    x, y = h[:, 0], h[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(0.04)  # CCW


def test_margin_inside_is_the_distance_to_the_nearest_edge():
    assert polygon_margin(np.array([0.1, 0.1]), SQUARE) == pytest.approx(0.1)
    assert polygon_margin(np.array([0.19, 0.1]), SQUARE) == pytest.approx(0.01)
    assert polygon_margin(np.array([0.05, 0.02]), SQUARE) == pytest.approx(0.02)


def test_margin_on_the_edge_and_corner_is_zero():
    assert polygon_margin(np.array([0.2, 0.1]), SQUARE) == pytest.approx(0.0, abs=1e-15)
    assert polygon_margin(np.array([0.0, 0.0]), SQUARE) == pytest.approx(0.0, abs=1e-15)


def test_margin_outside_is_minus_the_euclidean_distance():
    assert polygon_margin(np.array([0.3, 0.1]), SQUARE) == pytest.approx(-0.1)
    # beyond a corner: the distance to the corner, not to an edge's line
    assert polygon_margin(np.array([0.23, 0.24]), SQUARE) == pytest.approx(-0.05)


def test_degenerate_supports_are_outside_everywhere():
    assert polygon_margin(np.array([0.0, 0.3]), np.array([[0.0, 0.0]])) == pytest.approx(-0.3)
    seg = np.array([[0.0, 0.0], [0.2, 0.0]])
    assert polygon_margin(np.array([0.2, 0.1]), seg) == pytest.approx(-0.1)
    assert polygon_margin(np.array([0.0, 0.0]), np.zeros((0, 2))) == -math.inf


def test_the_sole_outline_is_the_walking_models_foot():
    robot, human = sole_outline("robian16"), sole_outline("human25")
    assert np.ptp(robot[:, 1]) == pytest.approx(0.08, abs=1e-3)  # robian16's sole plate
    assert np.ptp(human[:, 1]) == pytest.approx(0.0605, abs=1e-4)  # 0.055 H, H = 1.10 m
    assert np.ptp(human[:, 0]) == pytest.approx(np.ptp(robot[:, 0]))  # the same foot length
    with pytest.raises(ValueError, match="'robian17'.*robian16, human25"):
        sole_outline("robian17")


def test_the_sole_outline_is_the_foot_of_the_body_of_the_parameter_file():
    # the paper's adult (1.78 m) against the shipped 1.10 m body: human25's foot is
    # 0.055 H wide, robian16's sole plate width_ratio x the foot's length, both longer
    adult = with_overrides(load_params(), body={"mass": 75.0, "height": 1.78})
    small = {k: sole_outline(k) for k in ("robian16", "human25")}
    big = {k: sole_outline(k, adult) for k in ("robian16", "human25")}
    assert np.ptp(big["human25"][:, 1]) == pytest.approx(0.055 * 1.78, abs=1e-9)
    ratio = adult["robot_foot"]["width_ratio"]
    assert np.ptp(big["robian16"][:, 1]) == pytest.approx(ratio * np.ptp(big["robian16"][:, 0]))
    for k in small:  # the foot grows with the body: length and width
        assert np.ptp(big[k][:, 0]) > np.ptp(small[k][:, 0])
        assert np.ptp(big[k][:, 1]) > np.ptp(small[k][:, 1])
    np.testing.assert_array_equal(sole_outline("human25", load_params()), small["human25"])


@pytest.mark.parametrize("kind", ["robian16", "human25"])
@pytest.mark.parametrize("body", [None, {"mass": 75.0, "height": 1.78}])
def test_the_sole_outline_is_where_the_built_models_contact_spheres_touch(kind, body):
    # the outline the margin is scored against is the edge of the simulated sole: laterally
    # the outermost contact spheres' edges (centre + radius), lengthwise around them all
    params = None if body is None else with_overrides(load_params(), body=body)
    model = build_model(kind, params=params)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    site = model.site("left_foot_sole").id
    rot, pos = data.site_xmat[site].reshape(3, 3), data.site_xpos[site]
    spheres = [g for g in range(model.ngeom) if model.geom(g).name.startswith("left_contact_")]
    assert len(spheres) >= 12
    local = np.array([rot.T @ (data.geom_xpos[g] - pos) for g in spheres])
    radius = model.geom_size[spheres, 0]
    outline = sole_outline(kind, params)
    assert np.max(np.abs(local[:, 1]) + radius) == pytest.approx(outline[0, 1], abs=1e-6)
    assert np.all(np.abs(local[:, 0]) + radius <= outline[0, 0] + 1e-9)


def _flat(x, y, fz, cop=(0.0, 0.0)):
    # a flat sole at (x, y) pressed with fz [N], its centre of pressure at cop from the site
    w = np.array([0.0, 0.0, fz, fz * cop[1], -fz * cop[0], 0.0])
    return FootWrench(np.array([x, y, 0.0]), np.eye(3), w)


def test_the_headline_margin_depends_on_the_walkers_sole_width():
    # single support, the ZMP 25 mm to the left of the sole's centre line
    feet = {"left": _flat(0.0, 0.1, 300.0, cop=(0.0, 0.025)), "right": _flat(0.5, -0.1, 0.0)}
    robot = zmp_margin(feet, 30.0, sole_outline("robian16"), LowPass(1e6, 1e-3))
    human = zmp_margin(feet, 30.0, sole_outline("human25"), LowPass(1e6, 1e-3))
    half = {k: sole_outline(k)[0, 1] for k in ("robian16", "human25")}  # half widths
    assert robot == pytest.approx(half["robian16"] - 0.025, abs=1e-6)  # 15 mm: inside
    assert human == pytest.approx(half["human25"] - 0.025, abs=1e-6)  # 5 mm: not
    assert robot >= ZMP_MARGIN_M > human
    # the unloaded foot is no support; nothing loaded: no outline, no margin
    assert len(support_outline(feet, 30.0, sole_outline("robian16"))) == 4
    idle = {"left": _flat(0.0, 0.1, 10.0), "right": _flat(0.5, -0.1, 10.0)}
    assert support_outline(idle, 30.0, sole_outline("robian16")) is None
    assert np.isnan(zmp_margin(idle, 30.0, sole_outline("robian16"), LowPass(10.0, 2e-3)))


def test_margin_share_counts_no_support_as_outside():
    t = np.array([1.0, 1.1, 1.2, 1.3, 2.0])
    m = np.array([0.02, np.nan, ZMP_MARGIN_M, 0.0099, 0.5])
    assert margin_share(t, m, (1.0, 1.5)) == 0.5
    assert margin_share(t, m, (3.0, 4.0)) is None
