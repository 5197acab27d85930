"""Readers, axes, gaps and gait events on the real recordings in ../shared/data."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from robian_sim.gait import events as ev
from robian_sim.gait.readers import (
    MarkerGapError,
    MarkerSetError,
    fill_gaps,
    read_bmclab_forces,
    read_c3d,
    read_mot_forces,
    read_trc,
    to_rep103,
)

DATA = Path(__file__).resolve().parents[3] / ".." / "shared" / "data"
pytestmark = pytest.mark.skipif(
    not DATA.is_dir(), reason=f"recordings folder {DATA} absent (only CI and developers have it)"
)
RAJ = DATA / "opensim_rajagopal_walk"
BMC = DATA / "bmclab_walk1"
C3D = DATA / "c3d_cgm24_walking01" / "cgm24_walking01.c3d"
PEL = ["L.ASIS", "R.ASIS", "L.PSIS", "R.PSIS"]
SIDES = {"left_markers": ["L.ASIS"], "right_markers": ["R.ASIS"]}


def _check_rep103(m, lasi, rasi, lpsi):
    c = m.marker(lasi)
    assert np.all(np.isfinite(c)) and np.all(np.isfinite(m.marker(rasi)))
    # z up: the pelvis is 0.8-1.15 m above the lab floor (adults).
    assert 0.8 < np.median(c[:, 2]) < 1.15
    # x is the walking direction: the pelvis advances along +x.
    assert c[-1, 0] - c[0, 0] > 1.0
    # y left: the left ASIS is left of the right one, and in front of the PSIS.
    assert np.median(c[:, 1] - m.marker(rasi)[:, 1]) > 0.15
    assert np.median(c[:, 0] - m.marker(lpsi)[:, 0]) > 0.05


def test_trc_rajagopal_units_axes_and_mot_cop_units():
    m = read_trc(RAJ / "motion_capture_walk.trc")
    assert m.positions.shape == (238, 41, 3) and m.rate == 100.0
    f = read_mot_forces(RAJ / "grf_walk.mot")
    m, f, R = to_rep103(m, PEL, f, **SIDES)
    assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) > 0
    _check_rep103(m, "L.ASIS", "R.ASIS", "L.PSIS")
    # The .mot COP is in metres while the markers are in mm: after the reader,
    # the loaded COP lies under the stance foot (within a foot length).
    for pl, side in ((f.plates[0], "L"), (f.plates[1], "R")):
        assert pl.side == {"L": "left", "R": "right"}[side]
        k = np.where(pl.force[:, 2] > 500)[0]
        tk = f.time[k]
        j = np.searchsorted(m.time, tk).clip(0, len(m.time) - 1)
        mid = 0.5 * (m.marker(f"{side}.Heel")[j] + m.marker(f"{side}.Toe")[j])
        d = np.linalg.norm((pl.cop[k] - mid)[:, :2], axis=1)
        assert np.median(d) < 0.15, np.median(d)


def test_bmclab_mirrored_lab_frame_is_detected_and_fixed():
    m = read_trc(BMC / "walk1.trc")
    f = read_bmclab_forces(BMC / "walk1.forces")
    assert [p.name for p in f.plates] == ["FP3", "FP4", "FP5", "FP6"]
    m, f, R = to_rep103(m, PEL, f, **SIDES)
    assert "mirrored" in m.meta and np.linalg.det(R) < 0
    _check_rep103(m, "L.ASIS", "R.ASIS", "L.PSIS")
    # The anatomy agrees: on each foot the 5th metatarsal head is lateral of the 1st.
    assert np.median(m.marker("L.MT5")[:, 1] - m.marker("L.MT1")[:, 1]) > 0
    assert np.median(m.marker("R.MT5")[:, 1] - m.marker("R.MT1")[:, 1]) < 0


def test_c3d_is_z_up_and_events_match_the_files_own():
    m, f = read_c3d(C3D)
    assert "LHipAngles" not in m.names and "LASI" in m.names
    assert m.meta["mass"] == pytest.approx(77.625) and m.meta["height"] == pytest.approx(1.70)
    pel = ["LASI", "RASI", "LPSI", "RPSI"]
    heel, toe = {"left": "LHEE", "right": "RHEE"}, {"left": "LTOE", "right": "RTOE"}
    m = fill_gaps(m, markers=pel + list(heel.values()) + list(toe.values()))
    m, f, _ = to_rep103(m, pel, f, left_markers=["LASI"], right_markers=["RASI"])
    assert m.meta["up_detected"] == [0.0, 0.0, 1.0]  # the README says Y-up; the file is Z-up
    _check_rep103(m, "LASI", "RASI", "LPSI")
    found = ev.gait_events(m, pel, heel, toe, f)
    ref = m.meta["events"]
    kind = {"Foot Strike": ev.HEEL_STRIKE, "Foot Off": ev.TOE_OFF}
    for side, label, t in ref:
        cand = [e for e in found if e.side == side and e.kind == kind[label]]
        err = min(abs(e.time - t) for e in cand)
        # Zeni et al. (2008) report kinematic events within about one to a few
        # frames of force-plate events; overground and against Vicon's own
        # (velocity-based) events we allow 0.12 s (a tenth of a cycle).
        assert err < 0.12, (side, label, t, err)
    plate = [e for e in found if e.source.startswith("force plate")]
    assert plate and all(
        min(abs(e.time - t) for s, _, t in ref if s == e.side) < 0.011 for e in plate
    )


def test_rajagopal_events_are_the_readme_stance_phases():
    m = read_trc(RAJ / "motion_capture_walk.trc")
    f = read_mot_forces(RAJ / "grf_walk.mot")
    m, f, _ = to_rep103(m, PEL, f, **SIDES)
    e = ev.gait_events(
        m, PEL, {"left": "L.Heel", "right": "R.Heel"}, {"left": "L.Toe", "right": "R.Toe"}, f
    )
    hs_r = [x.time for x in e if x.side == "right" and x.kind == ev.HEEL_STRIKE]
    # README: right stance about 0.27-1.02 s and 1.41-2.17 s.
    assert hs_r[:2] == pytest.approx([0.27, 1.41], abs=0.01)
    assert ev.cycles(e, "right") == [pytest.approx((0.268, 1.412), abs=0.01)]


def test_short_gaps_are_filled_long_gaps_fail_naming_marker_and_frames():
    m = read_trc(RAJ / "motion_capture_walk.trc")
    pos = m.positions.copy()
    j = m.index("R.Knee")
    pos[100:106, j, :] = np.nan  # 6 frames = 0.06 s
    filled = fill_gaps(replace(m, positions=pos))
    assert np.all(np.isfinite(filled.positions))
    assert [(g.marker, g.first_frame, g.last_frame) for g in filled.gaps] == [("R.Knee", 100, 105)]
    # A cubic over 60 ms of walking stays within 3 mm of the measured path.
    assert np.max(np.abs(filled.positions[100:106, j] - m.positions[100:106, j])) < 3e-3
    pos[150:180, j, :] = np.nan
    with pytest.raises(MarkerGapError, match=r"R\.Knee: frames 150-179"):
        fill_gaps(replace(m, positions=pos))
    pos2 = m.positions.copy()
    pos2[:3, m.index("L.Toe"), :] = np.nan
    with pytest.raises(MarkerGapError, match=r"L\.Toe: frames 0-2 .*start"):
        fill_gaps(replace(m, positions=pos2))


def test_missing_markers_are_listed():
    m = read_trc(BMC / "walk1.trc")
    with pytest.raises(MarkerSetError, match="C7, R.Shoulder"):
        m.require(["L.ASIS", "C7", "R.Shoulder"])


def test_double_support_of_the_c3d_events_is_the_normative_constant():
    from robian_sim.gait.normative import DOUBLE_SUPPORT_FRACTION

    m, _ = read_c3d(C3D)
    kind = {"Foot Strike": ev.HEEL_STRIKE, "Foot Off": ev.TOE_OFF}
    e = [ev.GaitEvent(s, kind[k], t, "c3d") for s, k, t in m.meta["events"]]
    assert ev.double_support_fraction(e) == pytest.approx(DOUBLE_SUPPORT_FRACTION, abs=5e-4)
    assert ev.double_support_fraction(e[:2]) is None
