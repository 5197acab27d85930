"""The prosthetist's figures on synthetic gait data whose answers are known by construction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robian_control.prosthesis_gait import (
    FOOTPRINT_M,
    MIN_SWING_S,
    complete_stances,
    fall_direction,
    footprints,
    prosthesis_figures,
    side_gait,
    summary_lines,
    symmetry_index,
)

RATE = 500.0  # [Hz]
WEIGHT = 245.0  # [N]


def test_symmetry_index_is_robinsons():
    assert symmetry_index(1.0, 1.0) == 0.0
    assert symmetry_index(1.1, 0.9) == pytest.approx(20.0)  # 0.2 / 1.0
    assert symmetry_index(0.9, 1.1) == pytest.approx(-20.0)
    assert symmetry_index(0.0, 0.0) is None
    assert symmetry_index(float("nan"), 1.0) is None


def test_only_complete_stances_count():
    # loaded at the start (initial double stance), two stances, loaded at the end
    load = np.array([1, 1, 0] + [0] * 3 + [1] * 8 + [0] * 4 + [1] * 6 + [0, 1] + [0] * 3 + [1] * 9)
    assert complete_stances(load, 0.5) == [(6, 14), (18, 24)]  # the 1-sample blip is none


def _gait(stance_s: float, peak_bw: float, lead_m: float, push_w: float, n: int = 4):
    """Stances of stance_s [s] every 1 s (a half-sine vertical load of peak_bw body weights),
    the sole landing lead_m ahead of the other, an ankle of +-10 deg whose power is push_w [W]
    during the stance's last 0.1 s (positive work push_w * 0.1 J per stance)."""
    t = np.arange(0.0, n + 1.0, 1.0 / RATE)
    fz = np.zeros_like(t)
    x = np.zeros_like(t)
    other = np.zeros_like(t)
    power = np.zeros_like(t)
    for i in range(n):
        t0 = 0.5 + i
        s = (t >= t0) & (t <= t0 + stance_s)
        fz[s] = peak_bw * WEIGHT * np.maximum(np.sin(math.pi * (t[s] - t0) / stance_s), 0.1)
        x[s] = i + lead_m  # a new footprint each stance, lead_m ahead of the other foot
        other[s] = i
        power[(t >= t0 + stance_s - 0.1) & (t < t0 + stance_s)] = push_w
    ankle = np.radians(10.0) * np.sin(2 * math.pi * t)
    velocity = np.ones_like(t)  # power = effort x velocity: effort carries it
    return side_gait(t, fz, x, other, ankle, velocity, power, WEIGHT)


def test_side_figures_and_their_symmetry():
    sound = _gait(0.60, 1.10, 0.30, 20.0)
    pros = _gait(0.54, 0.99, 0.27, 5.0)
    assert sound.stances == 4
    assert sound.stance_time_s == pytest.approx(0.60, abs=2.5 / RATE)
    # the peak of the 20 ms mean: a 0.6 s half-sine's top loses (pi 0.02 / 0.6)^2 / 24
    assert sound.grf_peak_bw == pytest.approx(1.10, rel=1e-3)
    assert sound.impact_peak_bw == pytest.approx(1.10, rel=1e-4)  # its largest sample
    assert sound.step_length_m == pytest.approx(0.30)
    assert sound.ankle_min_deg == pytest.approx(-10.0, abs=0.01)
    assert sound.ankle_range_deg == pytest.approx(20.0, abs=0.02)
    assert sound.push_off_work_j == pytest.approx(2.0, rel=0.02)  # 20 W for 0.1 s
    assert pros.peak_ankle_power_w == pytest.approx(5.0)
    fig = prosthesis_figures({"left": pros, "right": sound}, "left")
    si = fig["symmetry_pct"]
    assert si["stance_time_s"] == pytest.approx(100 * (0.54 - 0.60) / 0.57, abs=0.5)
    assert si["grf_peak_bw"] == pytest.approx(100 * (0.99 - 1.10) / 1.045, abs=0.05)
    assert si["step_length_m"] == pytest.approx(100 * (0.27 - 0.30) / 0.285)
    assert si["ankle_range_deg"] == pytest.approx(0.0, abs=0.2)
    lines = summary_lines(fig)
    assert lines[0].startswith("prosthesis       left: 4 stances (sound 4)")
    assert any("GRF peak       0.99 / 1.10 BW, -10.5 %" in line for line in lines)


def test_a_side_without_stance_has_no_figures():
    t = np.arange(0.0, 1.0, 1.0 / RATE)
    g = side_gait(t, np.full_like(t, WEIGHT), t, t, t, t, t, WEIGHT)  # loaded throughout
    assert g.stances == 0 and math.isnan(g.stance_time_s)
    fig = prosthesis_figures({"right": g, "left": g}, "right")
    assert fig["symmetry_pct"]["grf_peak_bw"] is None
    assert summary_lines(fig)[1] == "  no complete stance on either side"
    one = prosthesis_figures({"right": g, "left": _gait(0.6, 1.1, 0.3, 20.0)}, "right")
    assert "n/a" in summary_lines(one)[2]  # the side without a stance has no figure
    with pytest.raises(ValueError, match="prosthetic side 'up'"):
        prosthesis_figures({"right": g, "left": g}, "up")


def test_fall_direction_from_the_pelvis_orientation():
    # pitched 30 deg about +y: the pelvis's up axis leans to +x (forward)
    a = math.radians(30.0)
    forward = fall_direction((math.cos(a / 2), 0.0, math.sin(a / 2), 0.0), "left")
    assert forward["forward_deg"] == pytest.approx(30.0)
    assert forward["towards"].startswith("forward")
    # rolled 40 deg about +x: the up axis leans to -y (right), the sound side of a left one
    rolled = fall_direction((math.cos(0.35), math.sin(0.35), 0.0, 0.0), "left")
    assert rolled["left_deg"] == pytest.approx(-40.1, abs=0.1)
    assert rolled["towards"].startswith("to the sound side (right)")


def test_a_landing_bounce_does_not_split_a_stance():
    load = np.array([0] * 3 + [1] * 10 + [0] * 3 + [1] * 30 + [0] * 10 + [1] * 20 + [0] * 5)
    x = np.zeros(len(load))
    x[56:] = 0.3  # the second footprint, 0.3 m ahead
    spans = complete_stances(load, 0.5)
    assert spans == [(3, 13), (16, 46), (56, 76)]
    assert footprints(spans, x) == [(3, 46), (56, 76)]


def test_the_grf_peak_is_the_loading_peak_not_a_one_tick_impact():
    """The heel strike of a rigid sole is a spike of one tick: the GRF peak reads the 20 ms
    mean's (the loading), the impact peak the spike; two landings whose spikes differ
    (2.25 and 3.65 BW, the ideal check's sound side) give the same GRF peak."""
    peaks = []
    for spike in (2.25, 3.65):
        t = np.arange(0.0, 3.0, 1.0 / RATE)
        fz = np.zeros_like(t)
        s = (t >= 1.0) & (t <= 1.75)
        fz[s] = 1.2 * WEIGHT * np.sin(math.pi * (t[s] - 1.0) / 0.75) + 0.1 * WEIGHT
        fz[np.argmax(s)] = spike * WEIGHT  # the touchdown's tick
        x = np.zeros_like(t)
        g = side_gait(t, fz, x, x, x, x, x, WEIGHT)
        assert g.stances == 1 and g.impact_peak_bw == pytest.approx(spike)
        peaks.append(g.grf_peak_bw)
    assert peaks[0] == pytest.approx(1.3, abs=0.01)  # the half-sine's top and its offset
    assert peaks[1] == pytest.approx(peaks[0], rel=1e-9)


def _stance_trace(gaps: list[tuple[float, float, float]], t_end: float = 4.0):
    """A foot's vertical load [N] and sole x [m] at RATE: loaded (0.8 BW) from 0.5 s to 3.0 s
    but over gaps [(start [s], length [s], sole x after it [m])], unloaded around that."""
    t = np.arange(0.0, t_end, 1.0 / RATE)
    fz = np.where((t >= 0.5) & (t < 3.0), 0.8 * WEIGHT, 0.0)
    x = np.zeros_like(t)
    for start, length, x_after in gaps:
        fz[(t >= start) & (t < start + length)] = 0.0
        x[t >= start + length] = x_after
    return t, fz, x


def _stances(t: np.ndarray, fz: np.ndarray, x: np.ndarray):
    g = side_gait(t, fz, x, np.zeros_like(t), t, t, t, WEIGHT)
    return g.stances, g.stance_time_s


def test_a_dip_shorter_than_the_minimum_swing_does_not_split_a_stance():
    """human25's intact launching: the load dips under 5 % BW for 64 ms while the sole
    slides 2.6 cm (more than FOOTPRINT_M): one stance, not two."""
    assert 0.064 < MIN_SWING_S and FOOTPRINT_M < 0.026
    t, fz, x = _stance_trace([(1.5, 0.064, -0.026)])
    n, stance = _stances(t, fz, x)
    assert n == 1
    assert stance == pytest.approx(2.5, abs=2.5 / RATE)  # the dip is inside the stance
    # two dips and a short touch between them: still one stance
    t, fz, x = _stance_trace([(1.2, 0.05, 0.03), (1.3, 0.04, 0.06)])
    fz[(t >= 1.27) & (t < 1.274)] = 0.8 * WEIGHT
    assert _stances(t, fz, x)[0] == 1


def test_a_real_swing_splits_stances():
    """An unload at least MIN_SWING_S long with the foot landing elsewhere is a swing: a
    stance ends and a new one starts, however short the swing is past the minimum."""
    for swing_s in (MIN_SWING_S + 0.004, 0.35):
        t, fz, x = _stance_trace([(1.5, swing_s, 0.3)])
        n, stance = _stances(t, fz, x)
        assert n == 2
        assert stance == pytest.approx((2.5 - swing_s) / 2, abs=2.5 / RATE)


def test_the_minimum_swing_applies_to_the_record_s_ends_as_stances():
    """A dip in the initial double stance (loaded from the first sample) does not make what
    follows a complete stance, and no unloaded end of the record is bridged."""
    t = np.arange(0.0, 3.0, 1.0 / RATE)
    fz = np.where(t < 1.0, WEIGHT, 0.0)  # initial double stance until 1.0 s
    fz[(t >= 0.6) & (t < 0.65)] = 0.0  # a 50 ms dip in it
    fz[(t >= 1.5) & (t < 2.2)] = WEIGHT  # one gait stance, a step ahead
    assert _stances(t, fz, np.where(t >= 1.2, 0.3, 0.0))[0] == 1
    load = np.array([0] * 3 + [1] * 10 + [0] * 5)
    assert complete_stances(load, 0.5, min_swing_samples=5) == [(3, 13)]
    # unloaded for less than the minimum swing when the record ends: no known end
    assert complete_stances(load[:-1], 0.5, min_swing_samples=5) == []
    with pytest.raises(ValueError, match="min_swing_samples -1"):
        complete_stances(load, 0.5, min_swing_samples=-1)


def test_a_landing_bounce_is_bridged_by_the_minimum_swing_as_by_the_footprint():
    """The landing bounce of test_a_landing_bounce_does_not_split_a_stance at 500 Hz: its
    3-sample unload is shorter than MIN_SWING_S, one stance either way."""
    load = np.array([0] * 3 + [1] * 10 + [0] * 3 + [1] * 30 + [0] * 60 + [1] * 20 + [0] * 50)
    assert complete_stances(load, 0.5, min_swing_samples=round(MIN_SWING_S * RATE)) == [
        (3, 46),
        (106, 126),
    ]


def test_a_foot_set_down_again_on_its_last_footprint_is_in_the_final_double_stance():
    """human25's closing step: the foot lands (0.13 s), lifts for a real swing (0.36 s) and
    is set down again on its footprint (1.2 cm back) to stand until the record's end. One
    footprint, loaded at the end: the final double stance, no gait stance; the gait stance
    before it still counts."""
    t = np.arange(0.0, 7.0, 1.0 / RATE)
    fz = np.zeros_like(t)
    x = np.zeros_like(t)
    fz[(t >= 4.0) & (t < 4.9)] = WEIGHT  # a gait stance
    fz[(t >= 5.36) & (t < 5.49)] = WEIGHT  # the closing step's first contact
    fz[t >= 5.85] = WEIGHT  # set down again, standing to the end
    x[t >= 5.0] = 1.058
    x[t >= 5.6] = 1.046
    n, stance = _stances(t, fz, x)
    assert n == 1 and stance == pytest.approx(0.9, abs=2.5 / RATE)
    x[t >= 5.6] = 1.3  # set down a step further on: the closing contact was a stance
    assert _stances(t, fz, x)[0] == 2


def test_a_stance_the_fall_ends_is_no_complete_stance():
    """A walk is read until its fall: the foot the body tips off loses its load a few ticks
    before the record ends. That stance has no known end (its swing never lasted
    MIN_SWING_S), so it is not counted; the same stance with a real swing after it is."""
    t = np.arange(0.0, 3.0, 1.0 / RATE)
    fz = np.zeros_like(t)
    x = np.where(t >= 1.2, 0.3, 0.0)
    fz[(t >= 0.5) & (t < 1.0)] = WEIGHT  # a gait stance with a real swing after it
    fz[(t >= 1.5) & (t < 2.2)] = WEIGHT  # the last stance before the fall
    cut = int(np.searchsorted(t, 2.2 + 0.5 * MIN_SWING_S))  # fell 50 ms after it unloaded
    n, stance = _stances(t[:cut], fz[:cut], x[:cut])
    assert n == 1 and stance == pytest.approx(0.5, abs=2.5 / RATE)
    cut = int(np.searchsorted(t, 2.2 + MIN_SWING_S + 0.01))  # fell after a real swing
    assert _stances(t[:cut], fz[:cut], x[:cut])[0] == 2
