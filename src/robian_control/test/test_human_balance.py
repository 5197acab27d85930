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


def test_balanced_setup_outlasts_the_ankle_dcm_strategy_alone_and_stands_the_schedule():
    # measured: ankle DCM 1.5 alone falls sideways at 3.41 s (the narrow foot rolls onto its
    # outer edge in the first step); the balanced setup walks the whole schedule (7.0 s:
    # positioning, launching, two cycles, stopping, standing) and ends upright over its feet
    from robian_control.human_walk import run_human_walk
    from robian_sim.gait import load_gait

    dcm = run_human_walk("retargeted", duration=3.6, ankle_dcm=1.5)
    assert dcm.fell_at_s is not None and dcm.fell_at_s < 3.6
    bal = run_human_walk("retargeted", setup=BALANCED)
    assert bal.fell_at_s is None, f"fell at {bal.fell_at_s} s"
    assert bal.sim_time_s == pytest.approx(load_gait("normative").duration, abs=1e-9)
    # the plan's feet end 1.125 m ahead (the closing step beside the last one)
    assert 0.9 < bal.distance_m < 1.2 and bal.max_tilt_deg < 10.0


def test_upper_swing_is_a_pure_function_of_time():
    from robian_control.human_balance import UpperSwing
    from robian_sim.gait import load_gait

    gait = load_gait("normative")
    swing = UpperSwing.for_gait(0.5, gait)
    names = list(gait.joint_names)
    idx = [names.index(n) for n in contract.UPPER_JOINTS]

    def laws(t):
        q, qd, qdd = (np.asarray(a)[idx] for a in gait.evaluate(t))
        return q, qd, qdd

    t1, t2 = swing.t_from + 0.3, swing.t_from + 0.7
    late = swing.apply(t2, *laws(t2))
    swing.apply(t1, *laws(t1))  # asked in another order: the same answer
    again = swing.apply(t2, *laws(t2))
    for a, b in zip(late, again, strict=True):
        assert np.array_equal(a, b)
    q, qd, qdd = laws(t2)
    assert np.allclose(late[0], swing.q0 + 0.5 * (q - swing.q0))
    assert np.allclose(late[1], 0.5 * qd) and np.allclose(late[2], 0.5 * qdd)
    # continuous at the launching stage's start; the human laws before it
    assert np.allclose(swing.q0, laws(swing.t_from)[0])
    before = laws(swing.t_from - 0.1)
    assert swing.apply(swing.t_from - 0.1, *before)[0] is before[0]


def test_human_controller_adds_foot_roll_and_holds_through_a_bounce():
    # zmp_controller's core for human25: the leg strategies of the setup plus the foot roll
    # compensation in one leg correction; with both feet unloaded (a landing's rebound) the
    # last loaded tick's answer stands instead of an estimate from no foot at all
    from robian_control.human_balance import human_controller

    core = human_controller(BALANCED)
    assert core.legs.ankle_dcm == BALANCED.ankle_dcm and not core.enabled
    names = contract.LEG_JOINTS
    q = core.inner.pattern.legs(0.0)
    quat = _tilted(math.radians(-2.0))
    half = np.array([0.0, 0.0, 122.6, 0.0, 0.0, 0.0])
    feet = {"left": half, "right": half}
    out = core.update(0.0, names, q, quat, feet)
    assert out.zmp is not None
    # the sole rolls with the pelvis: each loaded ankle gets half the foot-roll share of it
    # on top of the leg strategies' roll (the pelvis attitude acts on the hips only)
    roll = core.feet.offsets(names, q, quat, {"left": 122.6, "right": 122.6})
    assert roll["left_ankle_roll"] == pytest.approx(BALANCED.foot_roll * 0.5 * math.radians(-2))
    inner_only = out.leg_offsets["left_ankle_roll"] - roll["left_ankle_roll"]
    assert abs(inner_only) < abs(roll["left_ankle_roll"])  # the DCM share: ~0 at rest
    assert out.leg_offsets["left_hip_roll"] != 0.0  # pelvis attitude
    air = {"left": np.zeros(6), "right": np.zeros(6)}
    assert core.update(0.002, names, q, quat, air) is out
    again = core.update(0.004, names, q, quat, feet)
    assert again is not out and again.leg_offsets.keys() == out.leg_offsets.keys()


def test_kinematic_com_velocity_ignores_where_the_feet_are_and_follows_the_legs(kinematics):
    # The CoM velocity seen from the loaded soles: a load moving from one foot to the other
    # with the legs still is no motion (the planned-foothold odometry's CoM jumps then by
    # the feet's offsets from the plan), a bending knee under a loaded foot is.
    from robian_control.human_balance import KinematicComVelocity

    dt = 0.002
    names = contract.LEG_JOINTS
    q = np.zeros(len(names))
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    vel = KinematicComVelocity(cutoff_hz=1e4, dt=dt)  # low-pass nearly open
    for k, left in enumerate((240.0, 200.0, 120.0, 40.0, 0.0)):
        kinematics.sole_poses(names, q, quat)
        kinematics.com_offset()
        v = vel.update(kinematics, {"left": [0, 0, left], "right": [0, 0, 240.0 - left]})
        assert np.allclose(v, 0.0, atol=1e-9), (k, v)
    # the right knee bends under the right foot alone: the CoM moves relative to that sole
    before = kinematics.sole_poses(names, q, quat)
    rel0 = kinematics.com_offset() - before["right"][0]
    q2 = q.copy()
    q2[names.index("right_knee_pitch")] = 0.01
    after = kinematics.sole_poses(names, q2, quat)
    rel1 = kinematics.com_offset() - after["right"][0]
    v = vel.update(kinematics, {"left": [0, 0, 0.0], "right": [0, 0, 240.0]})
    assert np.linalg.norm(v) > 0.1 * np.linalg.norm((rel1 - rel0) / dt) > 0.0
    assert float(np.dot(v, rel1 - rel0)) > 0.0


def test_standing_leg_length_shortens_the_leg_away_from_the_lateral_dcm_error():
    # after the stop's closing step, a DCM error to the right (-y) raises the left ankle
    # against the planned pelvis (the load goes onto the right foot), bounded; none before
    # the closing step has landed
    from dataclasses import replace

    from robian_control.balance import LEG_SUFFIXES
    from robian_control.human_balance import StandingLegLength, human_controller
    from robian_control.pattern.ik import leg_fk

    stand = StandingLegLength(gain=0.1, limit=0.005)
    assert stand.rise(-0.02) == ("left", pytest.approx(0.002))
    assert stand.rise(0.2) == ("right", pytest.approx(0.005))
    assert stand.rise(0.0) is None
    with pytest.raises(ValueError, match="gain"):
        StandingLegLength(gain=-1.0)
    with pytest.raises(ValueError, match="stand_leg_length"):
        HumanWalkSetup(stand_leg_length=2.0)
    core = human_controller(replace(BALANCED, stand_leg_length=0.1))
    ref = core.inner.pattern
    t_land = ref.pattern.footsteps[-1].t_land
    err = np.array([0.0, -0.03])
    assert stand.offsets(ref, t_land - 0.01, err) == {}  # the closing step still in the air
    t = t_land + 0.5
    off = stand.offsets(ref, t, err)
    assert {n.split("_", 1)[0] for n in off} == {"left"}
    plan_q = ref.legs(t)[:6]
    q = plan_q + np.array([off[f"left_{s}"] for s in LEG_SUFFIXES])
    base = ref.pelvis(t)[None]
    a0 = leg_fk(ref.geometry, "left", base, np.eye(3)[None], plan_q[None])[0][0]
    a1 = leg_fk(ref.geometry, "left", base, np.eye(3)[None], q[None])[0][0]
    assert a1 - a0 == pytest.approx([0.0, 0.0, 0.003], abs=1e-6)
    assert core.stand is not None and core.stand.gain == 0.1


def test_the_ankle_strategy_takes_the_servo_stiffness_the_body_has():
    # the ankle DCM law turns its torque into a target offset by the servo's kp: the body's
    # (joint_control.leg_kp x m h / (25 kg x 1.10 m)), not the file's 1000 N m/rad, for both
    # controllers (the pattern is not evaluated here: any object stands for it)
    from robian_control.balance import controller_for
    from robian_control.human_balance import human_controller
    from robian_control.walk_params import body_params

    adult = body_params(None, mass=75.0, height=1.78)
    kp = 1000.0 * 75.0 * 1.78 / (25.0 * 1.1)
    assert human_controller(BALANCED, leg_laws=object()).legs.servo_kp == 1000.0
    core = human_controller(BALANCED, params=adult, leg_laws=object())
    assert core.legs.servo_kp == pytest.approx(kp, rel=1e-12)
    assert controller_for(adult, object(), 0.002).legs.servo_kp == pytest.approx(kp, rel=1e-12)


def test_the_closing_step_lifts_off_only_once_the_other_foot_carries_the_load():
    # the closing foot (left) still loaded at its planned lift-off: its clock stops there
    # until the right foot carries the share, at most hold_max; loaded right at the planned
    # time, the pattern's timing is left exactly as it is
    from robian_control.human_balance import LoadedLiftOff
    from robian_control.pattern.footsteps import Footstep

    step = Footstep("left", 0.875, 0.07, 1.125, 0.07, t_lift=4.92, t_land=5.40)
    on_time = LoadedLiftOff(step, share=0.9, hold_max=0.12)
    assert on_time.update(4.90, {"left": 200.0, "right": 40.0}) == 0.0  # before: no rule
    assert on_time.update(4.92, {"left": 10.0, "right": 230.0}) == 0.0
    assert on_time.released and not on_time.holding()
    assert on_time.update(4.95, {"left": 240.0, "right": 0.0}) == 0.0  # decided once
    assert on_time.leg_time(5.0, "left") == 5.0

    late = LoadedLiftOff(step, share=0.9, hold_max=0.12)
    dt = 0.002
    t = 4.92
    for k in range(30):  # 60 ms on both feet, the right one taking the load
        right = 120.0 + 3.0 * k  # 90 % of 240 N at k = 32
        late.update(t + k * dt, {"left": 240.0 - right, "right": right})
        assert late.holding()
        assert late.leg_time(t + k * dt, "left") == pytest.approx(t)  # the leg's clock held
        assert late.leg_time(t + k * dt, "right") == t + k * dt  # the other leg's runs
    for k in range(30, 40):
        right = 120.0 + 3.0 * k
        late.update(t + k * dt, {"left": 240.0 - right, "right": right})
    assert late.released and late.delay == pytest.approx(32 * dt)
    assert late.leg_time(5.2, "left") == pytest.approx(5.2 - 32 * dt)

    bounce = LoadedLiftOff(step, share=0.9, hold_max=0.12)  # both feet up: nothing to wait for
    assert bounce.update(4.92, {"left": 0.0, "right": 0.0}) == 0.0 and bounce.released

    never = LoadedLiftOff(step, share=0.9, hold_max=0.12)
    for k in range(100):
        never.update(t + k * dt, {"left": 240.0, "right": 0.0})
    assert never.released and never.delay == pytest.approx(0.12)  # bounded

    with pytest.raises(ValueError, match=r"share must be in \(0, 1\], got 1.5"):
        LoadedLiftOff(step, share=1.5, hold_max=0.12)
    with pytest.raises(ValueError, match="lift_load_share"):
        HumanWalkSetup(lift_load_share=-0.1)


def test_the_held_closing_foot_stays_where_its_clock_stopped():
    # in the controller the held leg's correction keeps its planned ankle at the held time
    # against the planned pelvis at the pattern's time, the odometry and the ankle strategy
    # take the held foot as standing, and the swing lands the delay later
    from dataclasses import replace

    from robian_control.balance import LEG_SUFFIXES, PatternReference
    from robian_control.human_balance import human_controller
    from robian_control.pattern.ik import hip_offset, leg_fk, rot_y

    core = human_controller(replace(BALANCED, lift_load_share=0.9))
    ref, lift = core.inner.pattern, core.lift
    step = ref.pattern.footsteps[-1]
    assert lift is not None and lift.step == step
    names = contract.LEG_JOINTS
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    side, i0 = step.side, 0 if step.side == "left" else 6
    loaded = {s: np.array([0.0, 0.0, 120.0, 0.0, 0.0, 0.0]) for s in contract.SIDES}
    t0 = step.t_lift
    t = t0
    for _ in range(25):  # 50 ms with the closing foot carrying half the load
        out = core.update(t, names, ref.legs(t), quat, loaded)
        t += 0.002
    t -= 0.002
    assert lift.holding() and ref.swing(t) is None
    # the held foot is loaded: the ankle strategy and the odometry count it as a support
    assert f"{side}_ankle_pitch" in out.leg_offsets
    held = ref.held_offsets(t)
    q = ref.legs(t)[i0 : i0 + 6] + np.array([held[f"{side}_{s}"] for s in LEG_SUFFIXES])
    base = ref.pelvis(t)[None]
    ankle, foot = leg_fk(ref.geometry, side, base, np.eye(3)[None], q[None])
    # (0.1 mm: the played legs are a spline through the plan's IK, exact on its grid only)
    assert ankle[0] == pytest.approx(ref.ankle(t, side), abs=1e-4)
    sole = ankle[0] + foot[0] @ ref.sole_from_ankle[side]
    assert ref.foot_positions(t)[side] == pytest.approx(sole, abs=1e-4)
    ankle, foot = ref.ankle(t, side), rot_y(np.array(ref.pitch(t, side)))
    # the held foot turns about its pivot on the floor (the toe), which stays where the
    # plan had it at the held time, while the plan's foot has moved on
    arm = ref._pivot_arm(t0)
    toe = ankle - foot @ arm
    a0, th0 = PatternReference.ankle(ref, t0, side), PatternReference.pitch(ref, t0, side)
    toe0 = a0 - rot_y(np.array(th0)) @ arm
    assert toe == pytest.approx(toe0, abs=1e-6) and toe0[2] == pytest.approx(0.0, abs=1e-9)
    assert np.linalg.norm(PatternReference.ankle(ref, t, side) - a0) > 1e-3
    assert ref.pitch(t, side) > th0 + 0.01  # the heel has risen further
    # and its leg keeps the length it had at the held time (in reach)
    hip = hip_offset(ref.geometry, side)
    length = np.linalg.norm(ref.pelvis(t0) + hip - a0)
    assert np.linalg.norm(ref.pelvis(t) + hip - ankle) == pytest.approx(length, abs=1e-6)
    stance = "right" if side == "left" else "left"
    shifted = {side: np.zeros(6), stance: np.array([0.0, 0.0, 240.0, 0.0, 0.0, 0.0])}
    core.update(t + 0.002, names, ref.legs(t), quat, shifted)
    d = lift.delay
    assert lift.released and d == pytest.approx(t + 0.002 - t0)
    assert ref.swing(step.t_land + 0.5 * d) == (side, step.t_lift + d, step.t_land + d)
    assert ref.swing(step.t_land + 1.5 * d) is None and ref.held_offsets(step.t_land + d) == {}
