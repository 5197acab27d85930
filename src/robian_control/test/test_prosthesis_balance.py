"""The prosthesis-aware balance (prosthesis.balance 1) on the robian16 model's kinematics:
plain Python, no walk (docs/prosthesis.md, 'The prosthesis-aware balance')."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robian_control.balance import (
    BalanceController,
    FootKinematics,
    LegStrategyGains,
    prosthesis_balance,
)
from robian_control.pattern.geometry import robian16_geometry
from robian_control.pattern.ik import hip_offset, leg_ik, rot_y
from robian_msgs_py import contract
from robian_sim import models
from robian_sim.params import ParameterError, load_params, validate_prosthesis
from robian_sim.prosthesis import balance_description, passive_ankle

UPRIGHT = np.array([1.0, 0.0, 0.0, 0.0])  # the IMU's (w, x, y, z)


class SwingPose:
    """A pattern at one instant: the pelvis at the origin, upright; the left foot flat,
    lifted in swing (knee bent), the right one standing; what toe_clearance reads of a
    balance.PatternReference."""

    def __init__(self):
        self.geometry = robian16_geometry()
        g = self.geometry
        self._ankles = {}
        for side, up in (("left", 0.06), ("right", 0.0)):
            hip = hip_offset(g, side)
            self._ankles[side] = hip + np.array([0.02, 0.0, -0.97 * (g.thigh + g.shank) + up])
        self.footsteps = []

    def pelvis(self, t):
        return np.zeros(3)

    def ankle(self, t, side):
        return self._ankles[side].copy()

    def pitch(self, t, side):
        return 0.0

    def legs(self, t):
        return np.concatenate(
            [
                leg_ik(self.geometry, s, np.zeros((1, 3)), np.eye(3)[None],
                       self._ankles[s][None], rot_y(np.array([0.0])))[0]
                for s in contract.SIDES
            ]
        )  # fmt: skip


@pytest.fixture(scope="module")
def kin():
    return FootKinematics(models.build_model("robian16"))


def _controller(kin, side="left") -> BalanceController:
    legs = LegStrategyGains(ankle_dcm=1.0, prosthesis_side=side)
    return BalanceController(kin, SwingPose(), strokes={}, dt=0.002, enabled=False, legs=legs)


def _lowest_sole_point(kin, q: np.ndarray, side: str) -> float:
    """The height [m] of side's lowest contact point, pelvis at the origin, for leg joints q."""
    kin.sole_poses(contract.LEG_JOINTS, q, UPRIGHT)
    m, d = kin.model, kin.data
    return min(
        float(d.geom_xpos[g][2])
        for g in range(m.ngeom)
        if (m.geom(g).name or "").startswith(f"{side}_contact_")
    )


@pytest.mark.parametrize("delta_deg", [20.0, -20.0])  # lacking dorsiflexion / plantarflexion
def test_the_swing_clearance_lifts_the_sole_the_ankle_drops(kin, delta_deg):
    """An ankle delta_deg off the plan (the passive ankle at its neutral while the plan
    dorsiflexes for clearance, or plantarflexes before landing) drops the sole's toe or heel
    (3.5 cm, 8 mm); the hip and knee offsets of toe_clearance put the lowest sole point back
    within a few millimetres of the plan's, where the intact controller leaves it low."""
    c = _controller(kin)
    plan = c.pattern.legs(0.0)
    i = contract.LEG_JOINTS.index("left_ankle_pitch")
    planned_low = _lowest_sole_point(kin, plan, "left")
    c._prosthetic_ankle = float(plan[i]) + math.radians(delta_deg)
    off = c.toe_clearance(0.0, "left")
    assert "left_ankle_pitch" not in off and off  # the passive ankle takes no command
    assert all(name.startswith("left_") for name in off)
    q = plan.copy()
    q[i] = c._prosthetic_ankle
    dropped = _lowest_sole_point(kin, q, "left")
    for name, v in off.items():
        q[contract.LEG_JOINTS.index(name)] += v
    lifted = _lowest_sole_point(kin, q, "left")
    assert planned_low - dropped > 0.005  # the drop is real: toe 3.5 cm, heel 8 mm
    assert abs(lifted - planned_low) < 0.1 * (planned_low - dropped)


def test_no_clearance_when_the_ankle_follows_the_plan(kin):
    c = _controller(kin)
    plan = c.pattern.legs(0.0)
    c._prosthetic_ankle = float(plan[contract.LEG_JOINTS.index("left_ankle_pitch")])
    assert c.toe_clearance(0.0, "left") == {}


def test_the_sound_ankle_takes_the_sagittal_share(kin):
    """Both feet loaded: the intact controller shares the ankle strategy by load; the
    prosthesis-aware one puts all of the sagittal share on the sound ankle, and the load's
    share back once the sound foot is in swing (none of it can act then)."""
    weights = {"left": 150.0, "right": 50.0}
    intact = BalanceController(
        kin, SwingPose(), {}, 0.002, enabled=False, legs=LegStrategyGains(ankle_dcm=1.0)
    )
    assert intact._pitch_shares(weights, 200.0, None) == {"left": 0.75, "right": 0.25}
    aware = _controller(kin)
    assert aware._pitch_shares(weights, 200.0, None) == {"left": 0.0, "right": 1.0}
    swing_right = ("right", 0.0, 0.4)
    assert aware._pitch_shares(weights, 200.0, swing_right) == {"left": 0.75, "right": 0.25}


def test_the_option_is_the_prosthesis_s_balance_parameter():
    data = load_params(None)
    assert prosthesis_balance(data) == {} and balance_description(data) is None
    data["prosthesis"] = passive_ankle("right", 25.0, -0.0878)
    assert prosthesis_balance(data) == {}  # absent: the intact controllers
    assert "intact controllers" in balance_description(data)
    data["prosthesis"]["balance"] = 1
    validate_prosthesis(data["prosthesis"])
    assert prosthesis_balance(data) == {"prosthesis_side": "right"}
    assert "sound left ankle" in balance_description(data)
    data["prosthesis"]["balance"] = 2
    with pytest.raises(ParameterError, match=r"prosthesis.balance = 2 must be 0 .* or 1"):
        validate_prosthesis(data["prosthesis"])
    with pytest.raises(ValueError, match="prosthesis_side must be None or one of"):
        _controller(FootKinematics(models.build_model("robian16")), side="middle")


def test_a_study_sets_the_balance_and_a_walk_needs_a_prosthesis_for_it():
    """`robian study --vary prosthesis.balance=0,1` varies it (absent, it is 0); robian walk's
    --prosthesis-balance without a prosthesis is refused before any walk."""
    from robian_control.cli_walk import parse_args, parse_body
    from robian_control.study import varied_point, with_prosthesis
    from robian_msgs_py.cli.common import UsageError

    data = with_prosthesis(load_params(None), "left:passive")
    assert "balance" not in data["prosthesis"]
    for v in (0, 1):
        out = varied_point(data, {"prosthesis.balance": v})
        assert out["prosthesis"]["balance"] == v
        assert prosthesis_balance(out) == ({"prosthesis_side": "left"} if v else {})
    with pytest.raises(ParameterError, match="prosthesis.balance = 3"):
        varied_point(data, {"prosthesis.balance": 3})
    with pytest.raises(UsageError, match="--prosthesis-balance: the run has no prosthesis"):
        parse_body(parse_args(["--prosthesis-balance"]))
    args = parse_args(["--prosthesis", "right:esr", "--prosthesis-balance"])
    assert parse_body(args)["prosthesis"]["balance"] == 1


def test_the_summary_says_which_balance_ran():
    from robian_control.prosthesis_gait import SideGait, prosthesis_figures, summary_lines

    nan = float("nan")
    none = SideGait(0, nan, nan, nan, nan, nan, nan, nan)
    fig = prosthesis_figures({"left": none, "right": none}, "left")
    assert not any("balance" in line for line in summary_lines(fig))  # a bag made before
    data = load_params(None)
    data["prosthesis"] = {**passive_ankle("left", 25.0, -0.0878), "balance": 1}
    fig["balance"] = balance_description(data)
    assert summary_lines(fig)[-1] == f"  balance        {fig['balance']}"
    assert summary_lines(fig)[-1].startswith("  balance        prosthesis-aware")
