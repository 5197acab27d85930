"""robian_control.prosthesis_check: the verdicts against the tolerance and the RMS of two
walks' differences, on plain numbers (the bags' side is test_report's)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robian_control.prosthesis_check import FIGS, rms_differences, verdicts, within


def _walk(fell, distance, **per_side):
    nan = math.nan
    side = {k: per_side.get(k, nan) for k in FIGS}
    return {"fell_at_s": fell, "distance_m": distance,
            "pros": {"prosthetic": dict(side), "sound": dict(side)}}  # fmt: skip


def test_verdicts_follow_the_tolerance_and_name_what_is_outside():
    intact = _walk(None, 1.188, push_off_work_j=0.947, grf_peak_bw=3.643, stance_time_s=0.75)
    ideal = _walk(None, 1.192, push_off_work_j=1.334, grf_peak_bw=3.90, stance_time_s=0.79)
    v = {(x["figure"], x["side"]): x for x in verdicts(intact, ideal)}
    assert v[("outcome", "")]["within"] is True
    assert v[("distance_m", "")]["within"] is True  # 4 mm of 5 cm
    push = v[("push_off_work_j", "prosthetic")]
    assert push["within"] is False and push["relative"] == pytest.approx(0.4087, abs=1e-4)
    assert push["tolerance"] == "25 %" and push["label"] == "push-off work [J]"
    assert v[("grf_peak_bw", "sound")]["within"] is True  # +7 % of 10 %
    assert v[("stance_time_s", "sound")]["within"] is True  # 0.04 s of 0.05 s
    assert v[("step_length_m", "sound")]["within"] is None  # neither walk has it
    ok, off = within(intact, ideal)
    assert not ok and off == ["prosthetic push_off_work_j 0.947 -> 1.33",
                              "sound push_off_work_j 0.947 -> 1.33"]  # fmt: skip
    assert within(intact, ideal, readable=True)[1][0].startswith("prosthetic push-off work")
    fell = _walk(3.5, 0.42, push_off_work_j=0.947)
    ok, off = within(intact, fell)
    assert off[:2] == ["fell", "distance_m 1.19 -> 0.42"]
    # a figure one walk has and the other has not is outside
    assert "prosthetic stance_time_s n/a" in within(intact, fell)[1]


def test_rms_differences_pair_the_shared_stamps_until_the_first_fall():
    t_a = np.arange(0, 10) * 2_000_000  # 500 Hz stamps [ns]
    a = np.zeros((10, 2))
    t_b = t_a[2:]  # b starts two ticks later
    b = np.column_stack([np.ones(8), np.arange(8.0)])
    rms = rms_differences(t_a, a, t_b, b, None)
    assert rms[0] == 1.0 and rms[1] == pytest.approx(math.sqrt(np.mean(np.arange(8.0) ** 2)))
    # until 0.008 s: the stamps 4, 6, 8 ms are shared
    assert rms_differences(t_a, a, t_b, b, 0.008)[1] == pytest.approx(math.sqrt(5 / 3))
    assert np.isnan(rms_differences(t_a, a, t_b + 1, b, None)).all()  # no shared stamp
