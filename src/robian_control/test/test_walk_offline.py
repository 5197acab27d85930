"""The main walk figure on the cores, without ROS: the default walk stands (real MuJoCo).

The same data flow as `robian walk` (robian_control.walk_offline); about 20 s on one core.
"""

from __future__ import annotations

from robian_control.walk_offline import run_offline_walk
from robian_sim.params import load_params, rppp_params


def test_default_walk_stands_the_whole_schedule_and_stops():
    r = run_offline_walk()
    assert r.duration_s >= 7.0 - 1e-6  # the whole schedule: stopping and standing included
    assert r.fell_at_s is None, f"fell at {r.fell_at_s:.2f} s"
    assert r.max_tilt_deg <= 30.0 and r.min_height_ratio >= 0.8
    assert r.distance_m >= 1.0
    assert r.final_speed_mps < 0.05
    # 'Stability criteria': >= 90 % of the established cycles (measured 94 %)
    assert r.zmp_margin_share_cycles >= 0.9
    # the swinging legs copy the human hip and knee laws (pattern.WALK_OPTIONS; the plain
    # retargeting: hip r 0.85, 10 deg RMS, knee r 0.52, 16 deg; measured 0.952, 6.6 deg and
    # 0.91, 7.3 deg): the knee r at least the 0.85 the walk's goals ask; the hip r within
    # 0.01 of its 0.95 (measured 0.952: a bound 0.002 under the figure would fail on a CPU
    # whose last bits move the walk, and the note tracks the goal)
    hl = r.human_likeness
    assert hl["hip_pitch"]["corr"] >= 0.94 and hl["hip_pitch"]["rms_deg"] <= 8.0, hl
    assert hl["knee_pitch"]["corr"] >= 0.85 and hl["knee_pitch"]["rms_deg"] <= 9.0, hl
    # the swinging ankle copies the human's where the sole clears the ground, the heel rising
    # to 30 deg (the IK's ankle, 20 deg: r -0.03, 15 deg RMS; measured 0.30, 11.0 deg; the
    # goal, 0.70, is not met)
    assert hl["ankle_pitch"]["corr"] >= 0.25 and hl["ankle_pitch"]["rms_deg"] <= 12.0, hl
    # the stroke-aware law keeps the commands inside the strokes (a saturating law: 62 %
    # of the 3,500 ticks clamped; measured 0): at most 2 %
    assert r.clamped_ticks <= 0.02 * 3500, r.clamped_ticks
    rp = rppp_params(load_params())
    strokes = {
        "rppp_slide_x": rp.stroke_x,
        "rppp_slide_y": rp.stroke_y,
        "rppp_slide_z": rp.stroke_z,
    }
    for j, stroke in strokes.items():
        lo, hi = r.rppp_range[j]
        assert -stroke <= lo and hi <= stroke, (j, lo, hi, stroke)


def test_the_moving_masses_alone_stand_the_whole_schedule():
    """The paper's configuration (`robian walk --no-ankle`): no leg strategy, the masses'
    stroke-aware law alone (a saturating law fell at 5.31 s, while stopping)."""
    r = run_offline_walk(ankle=False)
    assert r.duration_s >= 7.0 - 1e-6
    assert r.fell_at_s is None, f"fell at {r.fell_at_s:.2f} s"
    assert r.distance_m >= 1.0  # measured 1.21 m
    assert r.final_speed_mps < 0.05  # measured 0.016 m/s
    assert r.clamped_ticks <= 0.02 * 3500, r.clamped_ticks
