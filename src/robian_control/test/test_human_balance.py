"""human25's retargeted-walk balance measures on the cores (real MuJoCo, no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robian_control.balance import FootKinematics
from robian_control.human_balance import BALANCED, FootRollCompensation, HumanWalkSetup
from robian_msgs_py import contract


@pytest.fixture(scope="module")
def kinematics():
    from robian_sim.models.builder import build_model

    return FootKinematics(build_model("human25"))


def _tilted(roll: float) -> np.ndarray:
    return np.array([math.cos(roll / 2), math.sin(roll / 2), 0.0, 0.0])


def test_foot_roll_compensation_follows_the_loaded_soles_roll_by_load_share(kinematics):
    comp = FootRollCompensation(kinematics, gain=0.5)
    names = contract.LEG_JOINTS
    q = np.zeros(len(names))
    roll = math.radians(-3.0)  # straight legs: each sole rolls with the pelvis
    out = comp.offsets(names, q, _tilted(roll), {"left": 200.0, "right": 50.0})
    assert set(out) == {"left_ankle_roll", "right_ankle_roll"}
    assert out["left_ankle_roll"] == pytest.approx(0.5 * 0.8 * roll, rel=1e-6)
    assert out["right_ankle_roll"] == pytest.approx(0.5 * 0.2 * roll, rel=1e-6)
    # a foot in the air gets nothing; a body in the air neither
    assert set(comp.offsets(names, q, _tilted(roll), {"left": 240.0, "right": 0.0})) == {
        "left_ankle_roll"
    }
    assert comp.offsets(names, q, _tilted(roll), {"left": 5.0, "right": 5.0}) == {}
    # the ankle's roll turns the sole: a compensated leg (ankle at -roll) leaves no correction
    i = names.index("left_ankle_roll")
    q2 = q.copy()
    q2[i] = -roll
    out2 = comp.offsets(names, q2, _tilted(roll), {"left": 240.0, "right": 0.0})
    assert abs(out2["left_ankle_roll"]) < 1e-9
    big = comp.offsets(names, q, _tilted(math.radians(-40)), {"left": 240.0, "right": 0.0})
    assert big["left_ankle_roll"] == pytest.approx(-0.1)  # bounded


def test_setup_rejects_bad_gains():
    with pytest.raises(ValueError, match="foot_roll"):
        HumanWalkSetup(foot_roll=1.5)
    with pytest.raises(ValueError, match="upper_swing"):
        HumanWalkSetup(upper_swing=float("nan"))


def test_balanced_setup_outlasts_the_ankle_dcm_strategy_alone():
    # measured: ankle DCM 1.5 alone falls sideways at 3.41 s (the narrow foot rolls onto its
    # outer edge in the first step); the balanced setup is still walking at 3.6 s
    from robian_control.human_walk import run_human_walk

    dcm = run_human_walk("retargeted", duration=3.6, ankle_dcm=1.5)
    assert dcm.fell_at_s is not None and dcm.fell_at_s < 3.6
    bal = run_human_walk("retargeted", duration=3.6, setup=BALANCED)
    assert bal.fell_at_s is None, f"fell at {bal.fell_at_s} s"
    assert bal.distance_m > 0.2
